"""The one reader of ``dexlang.plan/1``: plan JSON back into :mod:`dexlang.plan.records`.

:func:`read_plan` takes a file path or the parsed JSON data and returns the same typed
:class:`~dexlang.plan.records.Plan` the runtime builds (steps grouped into blocks by grasp).
It refuses other major versions of the format.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from dexlang.compiled.ir import BoolOp, Comparison, SensorExpr, SensorRef, SensorSpec
from dexlang.errors import DexError, SourceSpan
from dexlang.plan.records import (
    PLAN_FORMAT,
    ContactInfo,
    Event,
    FingerInfo,
    HandInfo,
    MoveRecord,
    Plan,
    StepBlock,
    Verdict,
    Violation,
)

__all__ = ["read_plan", "PlanFormatError"]

_EVENT_KEYS = ("kind", "t", "step", "message")


class PlanFormatError(DexError):
    """A file that is not a ``dexlang.plan/1`` plan."""


def _check_format(data: Any) -> None:
    fmt = str(data.get("format", "")) if isinstance(data, dict) else ""
    name, _, version = fmt.partition("/")
    if name != "dexlang.plan" or version.split(".")[0] != PLAN_FORMAT.split("/")[1]:
        raise PlanFormatError(f"not a plan in format {PLAN_FORMAT} (found {fmt or 'no format'!r})")


def _hand(data: dict[str, Any]) -> HandInfo:
    fingers = tuple(
        FingerInfo(
            f["name"],
            tuple(f["joints"]),
            float(f["tip_radius"]),
            np.asarray(data["joint_limits"][i], dtype=float).reshape(-1, 2),
            np.asarray(data["torque_limits"][i], dtype=float).reshape(-1, 2),
        )
        for i, f in enumerate(data["fingers"])
    )
    return HandInfo(data["name"], fingers, dict(data.get("sources", {})))


def _move(data: dict[str, Any], program: str) -> MoveRecord:
    limit = data.get("closest_joint_limit")
    least = data.get("least_margin")
    return MoveRecord(
        index=int(data["index"]),
        kind=data["kind"],
        grasp=data.get("grasp", ""),
        span=SourceSpan(program, int(data["line"]), 1) if data.get("line") else None,
        t_start=float(data["t_start"]),
        t_end=float(data["t_end"]),
        first_step=int(data["first_step"]),
        last_step=int(data["last_step"]),
        events=[
            Event(
                e["kind"],
                float(e["t"]),
                int(e["step"]),
                e["message"],
                {k: v for k, v in e.items() if k not in _EVENT_KEYS},
            )
            for e in data.get("events", [])
        ],
        least_margin=float("inf") if least is None else float(least),
        max_abs_torque=float(data.get("max_abs_torque", 0.0)),
        max_gap=float(data.get("max_gap", 0.0)),
        lambda_basis=data.get("lambda_basis"),
        closest_joint_limit=None
        if limit is None
        else (limit["finger"], int(limit["joint"]), float(limit["margin"])),
        infeasible_steps=int(data.get("infeasible_steps", 0)),
        worst_step=data.get("worst_step"),
        advice=tuple(data.get("advice", ())),
        sensor=None if data.get("sensor") is None else _sensor(data["sensor"]),
        force_area=data.get("force_area"),
    )


def _span(data: dict[str, Any] | None) -> SourceSpan | None:
    return None if data is None else SourceSpan(**data)


def _condition(data: dict[str, Any]) -> SensorExpr:
    """A guard's condition: a comparison ``{sensor, op, threshold, text, span}`` or ``{op,
    operands}`` (the compiled form's :class:`~dexlang.compiled.ir.SensorExpr`)."""
    if "sensor" in data:
        ref = data["sensor"]
        return Comparison(
            SensorRef(ref["kind"], ref["field"], ref.get("finger"), ref.get("joint"), _span(ref.get("span"))),
            data["op"],
            float(data["threshold"]),
            data["text"],
            _span(data.get("span")),
        )
    return BoolOp(data["op"], tuple(_condition(d) for d in data["operands"]))


def _sensor(data: dict[str, Any]) -> SensorSpec:
    timeout = data.get("timeout")
    return SensorSpec(
        _condition(data["condition"]),
        None if timeout is None else float(timeout),
        bool(data.get("accept_miss", False)),
    )


def _block(steps: list[dict[str, Any]], hand: HandInfo, lambda_basis: str) -> StepBlock:
    """Consecutive steps with the same contacts as one block."""
    first = steps[0]
    contacts = tuple(
        ContactInfo(c["finger"], c["model"], float(c["mu"]), float(c.get("mu_n", 0.0)), float(c["fmax"]))
        for c in first["contacts"]
    )
    names = [f.name for f in hand.fingers]
    fingers = tuple(names.index(c.finger) for c in contacts)

    def contact_field(key: str, width: tuple[int, ...]) -> np.ndarray:
        out = np.array([[c[key] for c in s["contacts"]] for s in steps], dtype=float)
        return out.reshape((len(steps), len(contacts), *width))

    lams = [s.get("lambda") or [] for s in steps]
    size = max((len(x) for x in lams), default=0)
    lam = np.zeros((len(steps), size))
    for k, x in enumerate(lams):
        lam[k, : len(x)] = x
    torques = np.zeros((len(steps), hand.nq))
    for k, s in enumerate(steps):
        for sl, tau in zip(hand.joint_slices, s.get("joint_torques") or [], strict=False):
            if tau is not None:
                torques[k, sl] = tau
    insertion_keys = ("depth", "fx", "fz", "my", "tilt", "lateral")
    binding = [s.get("binding") or {} for s in steps]
    contact_index = {c.finger: i for i, c in enumerate(contacts)}
    return StepBlock(
        contacts=contacts,
        contact_fingers=fingers,
        lambda_basis=lambda_basis,
        t=np.array([s["t"] for s in steps], dtype=float),
        move=np.array([s["move"] for s in steps], dtype=int),
        object_position=np.array([s["object_pose"]["position"] for s in steps], dtype=float).reshape(-1, 3),
        object_rotation=np.array([s["object_pose"]["rotation"] for s in steps], dtype=float).reshape(
            -1, 3, 3
        ),
        joints=np.array([[q for j in s["joints"] for q in j] for s in steps], dtype=float).reshape(
            len(steps), hand.nq
        ),
        fingertip_position=np.array([[f["position"] for f in s["fingertips"]] for s in steps], dtype=float),
        fingertip_rotation=np.array([[f["rotation"] for f in s["fingertips"]] for s in steps], dtype=float),
        point=contact_field("point", (3,)),
        normal=contact_field("normal", (3,)),
        tip_center=contact_field("tip_center", (3,)),
        eta=contact_field("eta", (2,)),
        xi=contact_field("xi", (2,)),
        gamma=contact_field("gamma", ()),
        gap=contact_field("gap", ()),
        frame=contact_field("frame", (3, 3)),
        force=contact_field("force", (3,)),
        force_manipulation=contact_field("force_manipulation", (3,)),
        torque_normal=contact_field("torque_normal", ()),
        external_wrench=np.array([s["external_wrench"] for s in steps], dtype=float).reshape(-1, 6),
        lam=lam,
        lam_size=np.array([len(x) for x in lams], dtype=int),
        margin=np.array([s["margin"] for s in steps], dtype=float),
        feasible=np.array([s.get("feasible", s["margin"] >= 0) for s in steps], dtype=bool),
        binding_contact=np.array([contact_index.get(b.get("finger", ""), 0) for b in binding], dtype=int),
        binding_row=np.array([b.get("row", 0) for b in binding], dtype=int),
        binding_vertex=np.array([b.get("vertex", 0) for b in binding], dtype=int),
        binding_name=np.array([b.get("row_name", "") for b in binding], dtype=object),
        joint_torques=torques,
        phase=np.array([s.get("phase") for s in steps], dtype=object),
        insertion=np.array(
            [[(s.get("insertion") or {}).get(key, 0.0) for key in insertion_keys] for s in steps], dtype=float
        ),
        has_insertion=np.array([s.get("insertion") is not None for s in steps], dtype=bool),
        violations={
            k: tuple(Violation(**v) for v in s["violations"])
            for k, s in enumerate(steps)
            if s.get("violations")
        },
    )


def read_plan(source: str | Path | dict[str, Any]) -> Plan:
    """A plan from a JSON file or from its parsed data."""
    if isinstance(source, dict):
        data = source
    else:
        try:
            data = json.loads(Path(source).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise PlanFormatError(f"cannot read the plan {source}: {exc}") from None
    _check_format(data)
    hand = _hand(data["hand"])
    program = data.get("program", "")
    moves = [_move(m, program) for m in data.get("moves", [])]
    steps = data.get("steps", [])
    blocks: list[StepBlock] = []
    start = 0
    for k in range(1, len(steps) + 1):
        if k == len(steps) or _contact_key(steps[k]) != _contact_key(steps[start]):
            basis = next((m.lambda_basis for m in moves if m.index == steps[start]["move"]), None)
            blocks.append(_block(steps[start:k], hand, basis or "orthonormal"))
            start = k
    verdict = data.get("verdict")
    return Plan(
        program=program,
        method=data.get("method", "lp"),
        hand=hand,
        object=data.get("object", {}),
        environment=list(data.get("environment", [])),
        moves=moves,
        blocks=blocks,
        error=data.get("error"),
        complete=bool(data.get("complete", True)),
        manipulation_inverse=data.get("manipulation_inverse", "weighted"),
        verdict=None if verdict is None else Verdict(**verdict),
        grasp_choice=data.get("grasp_choice"),
    )


def _contact_key(step: dict[str, Any]) -> tuple[tuple[Any, ...], ...]:
    """What a block shares: its contacts, with their models and parameters (a regrasp with the
    same fingers but another ``fmax`` starts a new block, as in the runtime)."""
    return tuple(
        (c["finger"], c["model"], c["mu"], c.get("mu_n", 0.0), c["fmax"]) for c in step.get("contacts", [])
    )
