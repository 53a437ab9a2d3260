"""What a grasp search says: the ranking table on the terminal, and every candidate as JSON.

The table lists the top ``K`` (full plans): rank, task margin (N), the plan's status, where the
margin binds (move, step, finger, constraint), the joint closest to a limit and the joint torque
closest to its limit (rad and N·m of room, as ``dex run`` says them), and each candidate's
contacts as program text to paste into a grasp (``side(117.1 deg, 3.522 mm)``: the language's
units, as diagnostics quote the program); then how many candidates each stage rejected, with
the most frequent reason.  Everything in the JSON is SI.

The JSON (``dexlang.grasps/1``): ``program``, ``method``, ``settings``, ``space`` (the choices and
the ranges, SI), ``ranking`` (candidate indices, best first), ``rejections`` (per stage),
``timings`` (per stage ``{wall, cpu}`` s) and ``candidates``: every candidate evaluated, each
``{index, origin, status, stage, text, contacts, margin, binding, joint_limit, torque_limit,
rejected, move, step, screen, rolling}`` (``contacts``: :meth:`GraspSpace.describe`;
``screen``/``rolling``: what those stages found, ``{margin, binding, rejected, move, step}``).
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from dexlang.grasps.screen import Screened
from dexlang.grasps.search import STAGES, CandidateResult, SearchResult

__all__ = ["GRASPS_FORMAT", "ranking_table", "search_to_json", "binding_text"]

GRASPS_FORMAT = "dexlang.grasps/1"


def binding_text(binding: dict[str, Any] | None) -> str:
    """``move 2 step 399: f1 fmax`` (empty without a binding)."""
    if not binding:
        return ""
    return f"move {binding['move']} step {binding['step']}: {binding['finger']} {binding['constraint']}"


def _joint_text(limit: dict[str, Any] | None) -> str:
    if not limit:
        return "-"
    return f"{limit['finger']} {limit['joint']} {limit['margin']:.3g} rad (move {limit['move']})"


def _torque_text(limit: dict[str, Any] | None) -> str:
    if not limit:
        return "-"
    return f"{limit['finger']} {limit['joint']} {limit['margin']:.3g} N·m (step {limit['step']})"


def ranking_table(result: SearchResult, top: int) -> str:
    """The ranking of the ``top`` best (full plans) and the rejections per stage."""
    job = result.job
    settings = result.settings
    planned = [r for r in result.candidates if r.planned is not None]
    lines = [
        f"{job.program.file}: {settings['candidates']} candidates (seed {settings['seed']}), "
        f"{len(result.candidates)} evaluated, {len(planned)} planned in full, method {settings['method']}",
        f"{'rank':>4} {'task margin':>12}  {'status':<10} {'binds at':<30} {'closest joint limit':<26} "
        "closest torque limit",
        "-" * 110,
    ]
    for rank, r in enumerate(result.top(top), start=1):
        assert r.planned is not None
        margin = f"{r.planned.margin:.4g} N" if r.planned.margin is not None else "-"
        lines.append(
            f"{rank:>4} {margin:>12}  {r.planned.status:<10} {binding_text(r.planned.binding):<30} "
            f"{_joint_text(r.planned.joint_limit):<26} {_torque_text(r.planned.torque_limit)}"
        )
        lines.append(f"{'':>6}{r.text or 'the program as written'}  [{r.candidate.origin}]")
        if r.planned.rejected:
            lines.append(f"{'':>6}{r.planned.rejected}")
    lines.append(_rejection_line(result))
    return "\n".join(lines)


def _rejection_line(result: SearchResult) -> str:
    parts = []
    for stage in STAGES:
        count = result.rejections.get(stage, 0)
        if not count:
            continue
        reasons = Counter(
            _reason_kind(r.rejected) for r in result.candidates if r.rejected and r.stage == stage
        )
        reason, _ = reasons.most_common(1)[0]
        pursued = "not pursued; " if stage == "screen" else ""  # the screen approximates: see its doc
        parts.append(f"{stage} {count} ({pursued}most: {reason})")
    return "rejected: " + ("; ".join(parts) if parts else "none")


def _reason_kind(reason: str | None) -> str:
    """A rejection without its finger and numbers, to count alike ones together."""
    text = (reason or "").split(": ", 1)[-1]
    return text.split(" (")[0].split(" at step")[0]


def _screened(found: Screened | None) -> dict[str, Any] | None:
    if found is None:
        return None
    return {
        "margin": found.margin,
        "binding": found.binding,
        "rejected": found.rejected,
        "move": found.move,
        "step": found.step,
    }


def _candidate(result: SearchResult, r: CandidateResult) -> dict[str, Any]:
    planned, last = r.planned, r.deepest
    return {
        "index": r.index,
        "origin": r.candidate.origin,
        "status": r.status,
        "stage": r.stage,
        "text": r.text,
        "contacts": result.job.space.describe(r.candidate),
        "margin": r.margin,
        "binding": last.binding if last is not None else None,
        "joint_limit": planned.joint_limit if planned else None,
        "torque_limit": planned.torque_limit if planned else None,
        "rejected": r.rejected,
        "move": last.move if last is not None else None,
        "step": last.step if last is not None else None,
        "screen": _screened(r.screen),
        "rolling": _screened(r.rolling),
    }


def search_to_json(result: SearchResult) -> dict[str, Any]:
    """The whole search as JSON data (``dexlang.grasps/1``, SI; every number finite)."""
    space = result.job.space
    data = {
        "format": GRASPS_FORMAT,
        "units": "SI",
        "program": result.job.program.file,
        "method": result.job.method,
        "settings": dict(result.settings),
        "space": {
            "choices": [list(c) for c in space.choices],
            "ranges": [
                {
                    "grasp": rg.grasp,
                    "finger": rg.finger,
                    "parameter": rg.index,
                    "lo": rg.lo,
                    "hi": rg.hi,
                    "quantity": rg.quantity,
                }
                for rg in space.ranges
            ],
        },
        "ranking": [r.index for r in result.ranking],
        "rejections": dict(result.rejections),
        "timings": {k: {"wall": w, "cpu": c} for k, (w, c) in result.timings.items()},
        "candidates": [_candidate(result, r) for r in result.candidates],
    }
    return _finite(data)


def _finite(value: Any) -> Any:
    """``value`` with non-finite floats as None (JSON has no infinity) and numpy scalars as floats."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        number = float(value)
        return number if math.isfinite(number) else None
    return value
