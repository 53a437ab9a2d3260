"""The one writer of ``dexlang.plan/1``: a :class:`~dexlang.plan.records.Plan` as JSON.

:func:`write_plan` streams a plan to a file; :func:`plan_to_json` gives it as plain JSON data
(the same text parsed back).  The steps are written from the blocks' arrays, never as one dict
per step: per block one template holds the keys and the contacts' constants, and each column
of numbers (a field of a contact, a row of a rotation) is formatted for a chunk of
:data:`CHUNK_ROWS` steps by one ``orjson`` call (shortest round-trip floats, ten times faster
than ``json``'s) and split at the rows; a chunk's steps are then one ``%`` formatting each.
A 100,000-step plan is thus never in memory as text or dicts, only as its arrays and one
chunk.  Both refuse to write a NaN or an infinity: every number of a plan must be finite (a
move without steps has a ``least_margin`` of ``null``).  The format is documented in
``docs/plan-format.md``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from typing import IO, Any

import numpy as np
import orjson
from msgspec.structs import asdict

from dexlang.compiled.ir import to_jsonable
from dexlang.plan.records import PLAN_FORMAT, Event, MoveRecord, Plan, StepBlock

__all__ = [
    "plan_to_json",
    "write_plan",
    "move_json",
    "check_finite",
    "NonFiniteError",
    "CHUNK_ROWS",
    "WRITE_PIECE",
]


class NonFiniteError(RuntimeError):
    """A NaN or an infinity was about to be written into a plan: a bug in dexlang."""


def _finite(value: Any) -> Any:
    """Move aggregates: an infinite ``least_margin`` (no steps) is ``null``; NaN never passes."""
    if isinstance(value, float) and not np.isfinite(value):
        if np.isnan(value):
            raise NonFiniteError("NaN in a plan's move record")
        return None
    return value


def _check_block(block: StepBlock, first: int) -> None:
    for name in (
        "t", "object_position", "object_rotation", "joints", "fingertip_position", "fingertip_rotation",
        "point", "normal", "tip_center", "eta", "xi", "gamma", "gap", "frame", "force",
        "force_manipulation", "torque_normal", "external_wrench", "margin", "joint_torques", "insertion",
    ):  # fmt: skip
        array = getattr(block, name)
        if array.size and not np.isfinite(array).all():
            bad = np.argwhere(~np.isfinite(array))[0]
            raise NonFiniteError(f"non-finite {name} at plan step {first + int(bad[0])}")
    lam = block.lam
    if lam.size:
        mask = np.arange(lam.shape[1])[None, :] < block.lam_size[:, None]
        if not np.isfinite(np.where(mask, lam, 0.0)).all():
            raise NonFiniteError(f"non-finite lambda in the steps from {first}")


def check_finite(plan: Plan) -> None:
    """Raise :class:`NonFiniteError` if a step of ``plan`` holds a NaN or an infinity, as the
    writer would (for readers of the records that write no JSON, e.g. a sweep's rows)."""
    first = 0
    for block in plan.blocks:
        _check_block(block, first)
        first += len(block)
    for move in plan.moves:
        _finite(move.least_margin)


def event_json(event: Event) -> dict[str, Any]:
    return {
        "kind": event.kind,
        "t": event.t,
        "step": event.step,
        "message": event.message,
        **_plain(event.data),
    }


def move_json(move: MoveRecord) -> dict[str, Any]:
    """A move's record as plan JSON."""
    return {
        "index": move.index,
        "kind": move.kind,
        "grasp": move.grasp,
        "line": move.line,
        "t_start": move.t_start,
        "t_end": move.t_end,
        "first_step": move.first_step,
        "last_step": move.last_step,
        "events": [event_json(e) for e in move.events],
        "least_margin": _finite(move.least_margin),
        "max_abs_torque": move.max_abs_torque,
        "max_gap": move.max_gap,
        "lambda_basis": move.lambda_basis,
        "closest_joint_limit": None
        if move.closest_joint_limit is None
        else dict(zip(("finger", "joint", "margin"), move.closest_joint_limit, strict=True)),
        "infeasible_steps": move.infeasible_steps,
        "worst_step": move.worst_step,
        "advice": list(move.advice),
        "sensor": _plain(to_jsonable(move.sensor)),
        "force_area": _plain(move.force_area),
    }


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float):  # plain floats (a Physical is one with a unit to show)
        return _finite(float(value))
    return value


#: Steps formatted at once: the text of a chunk is one bytes object, so that memory stays
#: bounded for any plan length.
CHUNK_ROWS = 2048

_INSERTION_KEYS = ("depth", "fx", "fz", "my", "tilt", "lateral")


def _json(value: Any) -> bytes:
    return orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY)


def _pieces(array: np.ndarray) -> list[list[bytes]]:
    """The JSON texts of ``array`` (S, L, d) as L columns of S texts ``x,y,z`` (no brackets):
    one ``orjson`` call for the whole array, split at the rows."""
    s_count, lead, width = array.shape
    flat = np.ascontiguousarray(array).reshape(s_count * lead, width)
    if not flat.size and width:
        return [[] for _ in range(lead)]
    texts = _json(flat)[2:-2].split(b"],[")
    return [texts[j::lead] for j in range(lead)]


def _matrices(array: np.ndarray) -> list[list[bytes]]:
    """The JSON texts of ``array`` (S, L, 3, 3) as L columns of S texts ``a,b,c],[d,e,f],[g,h,i``
    (a matrix without its outer brackets): one ``orjson`` call, split at the matrices."""
    s_count, lead = array.shape[:2]
    if not s_count:
        return [[] for _ in range(lead)]
    texts = _json(np.ascontiguousarray(array).reshape(s_count * lead, 3, 3))[3:-3].split(b"]],[[")
    return [texts[j::lead] for j in range(lead)]


def _scalars(array: np.ndarray) -> list[list[bytes]]:
    """The JSON texts of ``array`` (S, L) as L columns of S numbers."""
    lead = array.shape[1]
    texts = _json(np.ascontiguousarray(array).reshape(-1))[1:-1].split(b",")
    return [texts[j::lead] for j in range(lead)]


def _mapped(values: list[Any]) -> list[bytes]:
    """The JSON texts of a column of a few distinct values (strings, None)."""
    texts = {v: _json(v) for v in set(values)}
    return [texts[v] for v in values]


class _StepText:
    """The JSON text of a block's steps: one template per block (keys, contact constants): its
    constant texts between slots, the slots filled for a chunk of rows at a time from columns
    made of the block's arrays (``texts[0] slot[0] texts[1] ... slot[m-1] texts[m]``)."""

    def __init__(self, plan: Plan, block: StepBlock) -> None:
        self.block = block
        self.slices = plan.hand.joint_slices
        self.has = block.has_contact(len(self.slices)).tolist()
        self.texts: list[bytes] = [b""]
        self.slots: list[tuple[str, int]] = []
        self._layout()

    def _text(self, text: str) -> None:
        self.texts[-1] += text.encode()

    def _slot(self, name: str, j: int = 0, before: str = "", after: str = "") -> None:
        self._text(before)
        self.slots.append((name, j))
        self.texts.append(b"")
        self._text(after)

    def _rotation(self, name: str, k: int) -> None:
        self._slot(name, k, "[[", "]]")

    def _layout(self) -> None:
        """The template: ``docs/plan-format.md``'s step, key by key."""
        block = self.block
        self._slot("t", 0, '{"t":')
        self._slot("move", 0, ',"move":')
        self._slot("object_position", 0, ',"object_pose":{"position":[', '],"rotation":')
        self._rotation("object_rotation", 0)
        self._text('},"joints":[')
        for f in range(len(self.slices)):
            self._slot(f"joints{f}", 0, "," * (f > 0) + "[", "]")
        self._text('],"fingertips":[')
        for f in range(block.fingertip_position.shape[1]):
            self._slot("fingertip_position", f, "," * (f > 0) + '{"position":[', '],"rotation":')
            self._rotation("fingertip_rotation", f)
            self._text("}")
        self._text('],"contacts":[')
        for i, c in enumerate(block.contacts):
            self._text("," * (i > 0) + '{"finger":' + orjson.dumps(c.finger).decode())
            for name in ("point", "normal", "tip_center", "eta", "xi"):
                self._slot(name, i, f',"{name}":[', "]")
            self._slot("gamma", i, ',"gamma":')
            self._slot("gap", i, ',"gap":')
            self._text(',"frame":')
            self._rotation("frame", i)
            for name in ("force", "force_manipulation", "force_grasp"):
                self._slot(name, i, f',"{name}":[', "]")
            constants = {"model": c.model, "mu": c.mu, "mu_n": c.mu_n, "fmax": c.fmax}
            self._text("," + orjson.dumps(constants).decode()[1:-1])
            self._slot("torque_normal", i, ',"torque_normal":', "}")
        self._slot("external_wrench", 0, '],"external_wrench":[', "]")
        self._slot("lambda", 0, ',"lambda":[', "]")
        self._slot("margin", 0, ',"margin":')
        self._slot("feasible", 0, ',"feasible":')
        self._slot("binding_finger", 0, ',"binding":{"finger":')
        self._slot("binding_row", 0, ',"row":')
        self._slot("binding_name", 0, ',"row_name":')
        self._slot("binding_vertex", 0, ',"vertex":', "}")
        self._slot("violations", 0, ',"violations":')
        self._text(',"joint_torques":[')
        for f, has in enumerate(self.has):
            if has:
                self._slot(f"joint_torques{f}", 0, "," * (f > 0) + "[", "]")
            else:
                self._text("," * (f > 0) + "null")
        self._slot("phase", 0, '],"phase":')
        self._slot("insertion", 0, ',"insertion":', "}")

    def _columns(self, rows: slice) -> dict[str, list[list[bytes]]]:
        b = self.block
        cols: dict[str, list[list[bytes]]] = {}
        for name in ("t", "move", "margin", "feasible", "binding_row", "binding_vertex"):
            cols[name] = _scalars(getattr(b, name)[rows, None])
        for name in ("gamma", "gap", "torque_normal"):
            cols[name] = _scalars(getattr(b, name)[rows])
        for name in ("object_position", "external_wrench"):
            cols[name] = _pieces(getattr(b, name)[rows, None])
        for name in ("object_rotation", "fingertip_rotation", "frame"):
            value = getattr(b, name)[rows]
            cols[name] = _matrices(value.reshape(len(value), -1, 3, 3))
        for name in ("fingertip_position", "point", "normal", "tip_center", "eta", "xi", "force"):
            cols[name] = _pieces(getattr(b, name)[rows])
        cols["force_manipulation"] = _pieces(b.force_manipulation[rows])
        cols["force_grasp"] = _pieces(b.force[rows] - b.force_manipulation[rows])
        for f, s in enumerate(self.slices):
            cols[f"joints{f}"] = _pieces(b.joints[rows, None, s])
            if self.has[f]:
                cols[f"joint_torques{f}"] = _pieces(b.joint_torques[rows, None, s])
        cols["lambda"] = [self._lambda(rows)]
        names = [c.finger for c in b.contacts]
        cols["binding_finger"] = [
            _mapped([names[i] if names else None for i in b.binding_contact[rows].tolist()])
        ]
        cols["binding_name"] = [_mapped(b.binding_name[rows].tolist())]
        cols["phase"] = [_mapped(b.phase[rows].tolist())]
        cols["violations"] = [self._violations(rows)]
        cols["insertion"] = [self._insertion(rows)]
        return cols

    def _lambda(self, rows: slice) -> list[bytes]:
        lam, size = self.block.lam[rows], self.block.lam_size[rows]
        texts = _pieces(lam[:, None])[0]
        for k in np.flatnonzero(size < lam.shape[1]):
            texts[k] = _json(lam[k, : size[k]])[1:-1]
        return texts

    def _violations(self, rows: slice) -> list[bytes]:
        start = rows.start or 0
        texts = [b"[]"] * (rows.stop - start)
        for k, found in self.block.violations.items():
            if start <= k < rows.stop:
                texts[k - start] = _json([asdict(v) for v in found])
        return texts

    def _insertion(self, rows: slice) -> list[bytes]:
        values = _scalars(self.block.insertion[rows])
        shape = ("{" + ",".join(f'"{key}":%b' for key in _INSERTION_KEYS) + "}").encode()
        return [
            shape % tuple(parts) if has else b"null"
            for has, *parts in zip(self.block.has_insertion[rows].tolist(), *values, strict=True)
        ]

    def chunks(self) -> Iterator[bytes]:
        """The steps' texts, ``,``-separated, a chunk of rows at a time: the template's texts
        and the slots' columns interleaved into one list (a slice assignment each), joined."""
        texts, width = self.texts, 2 * len(self.slots) + 1
        for lo in range(0, len(self.block), CHUNK_ROWS):
            hi = min(lo + CHUNK_ROWS, len(self.block))
            cols = self._columns(slice(lo, hi))
            flat = [b""] * ((hi - lo) * width)
            for j, text in enumerate(texts[:-1]):
                flat[2 * j :: width] = [text] * (hi - lo)
            for j, (name, k) in enumerate(self.slots):
                flat[2 * j + 1 :: width] = cols[name][k]
            flat[width - 1 :: width] = [texts[-1] + b","] * (hi - lo)
            flat[-1] = texts[-1]
            yield b"".join(flat)


def _head(plan: Plan) -> dict[str, Any]:
    error = plan.error_info()
    verdict = None if plan.verdict is None else asdict(plan.verdict)
    return {
        "format": PLAN_FORMAT,
        "program": plan.program,
        "units": "SI",
        "frame": "hand",
        "method": plan.method,
        "manipulation_inverse": plan.manipulation_inverse,
        "lambda_basis": plan.lambda_basis,
        "hand": {
            "name": plan.hand.name,
            "fingers": [
                {"name": f.name, "joints": list(f.joints), "tip_radius": f.tip_radius}
                for f in plan.hand.fingers
            ],
            "torque_limits": [f.torque_limits.tolist() for f in plan.hand.fingers],
            "joint_limits": [f.joint_limits.tolist() for f in plan.hand.fingers],
            "sources": dict(plan.hand.sources),
        },
        "object": _plain(plan.object),
        "environment": _plain(plan.environment),
        "moves": [move_json(m) for m in plan.moves],
        "status": plan.status,
        "complete": plan.complete,
        "verdict": _plain(verdict),
        "error": _plain(error),
        "grasp_choice": _plain(plan.grasp_choice),
    }


def _step_chunks(plan: Plan) -> Iterator[bytes]:
    """Every step's JSON text, chunk by chunk (each a ``,``-separated run of step objects)."""
    first = 0
    for block in plan.blocks:
        _check_block(block, first)
        yield from _StepText(plan, block).chunks()
        first += len(block)


def plan_to_json(plan: Plan) -> dict[str, Any]:
    """The whole plan as plain JSON data (the written text parsed back, chunk by chunk)."""
    data = _head(plan)
    data["steps"] = [step for chunk in _step_chunks(plan) for step in orjson.loads(b"[" + chunk + b"]")]
    return data


def write_plan(plan: Plan, out: IO[str], *, indent: int | None = None) -> None:
    """Write the plan as JSON to ``out``: compact, the steps streamed a chunk at a time (or,
    with ``indent``, indented as by ``json.dump``)."""
    if indent is not None:
        json.dump(plan_to_json(plan), out, indent=indent, allow_nan=False)
        out.write("\n")
        return
    buffer = _utf8_buffer(out)
    if buffer is None:
        for text in _plan_texts(plan):
            _write_pieces(out.write, text.decode())
    else:
        out.flush()
        for text in _plan_texts(plan):
            _write_pieces(buffer.write, memoryview(text))
    out.write("\n")  # the one line end, through the stream's own newline translation


def _plan_texts(plan: Plan) -> Iterator[bytes]:
    """The compact JSON text of ``plan`` (without its line end), in pieces: the head, then the
    steps chunk by chunk."""
    yield _json(_head(plan))[:-1] + b',"steps":['
    for k, chunk in enumerate(_step_chunks(plan)):
        if k:
            yield b","
        yield chunk
    yield b"]}"


#: The most bytes (or characters) handed to one ``write`` call.  A chunk of steps is about 9 MB
#: of text; on this project's VM (ext4, Linux 6.18) a new file took 0.46 s for the 44 MB of a
#: 10,000-step plan written a chunk per call, 0.20 s in pieces of 1 MiB, the formatting alone
#: 0.18 s (``benchmarks/runtime/bench_file_writes.py``).
WRITE_PIECE = 1 << 20


def _write_pieces(write: Callable[[Any], Any], data: str | memoryview) -> None:
    """``write(data)`` in pieces of at most :data:`WRITE_PIECE`."""
    for start in range(0, len(data), WRITE_PIECE):
        write(data[start : start + WRITE_PIECE])


def _utf8_buffer(out: IO[str]) -> IO[bytes] | None:
    """The binary buffer under a UTF-8 text stream (the JSON text is UTF-8 bytes already: no
    decoding and encoding again; it holds no line end), or None."""
    buffer = getattr(out, "buffer", None)
    encoding = (getattr(out, "encoding", None) or "").lower().replace("-", "").replace("_", "")
    return buffer if buffer is not None and encoding == "utf8" else None
