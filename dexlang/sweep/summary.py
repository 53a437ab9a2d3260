"""The summary of a sweep that ``dex sweep`` prints: outcomes, margins, the worst points.

It reads the rows as columns of a :class:`pyarrow.Table` and shows parameter values in the
units the user wrote them in (``err_x = -2.5 mm``); margins are in N.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from dexlang.sweep.point import OUTCOMES, outcome
from dexlang.sweep.space import ParamRange

__all__ = ["summary", "outcomes", "FAILURES_SHOWN"]

#: How many distinct failure messages the summary lists.
FAILURES_SHOWN = 3


def outcomes(table: Any) -> np.ndarray:
    """Each row's outcome (:data:`~dexlang.sweep.point.OUTCOMES`)."""
    status = table.column("status").to_pylist()
    insertion = table.column("insertion").to_pylist()
    return np.array([outcome(s, i) for s, i in zip(status, insertion, strict=True)], dtype=object)


def _column(table: Any, name: str) -> np.ndarray:
    return np.array(table.column(name).to_pylist(), dtype=float)


def _where(table: Any, k: int, ranges: list[ParamRange]) -> str:
    return ", ".join(f"{r.name} = {r.shown(float(table.column(r.name)[k].as_py()))}" for r in ranges)


def _margins(margin: np.ndarray) -> str:
    known = margin[np.isfinite(margin)]
    if not len(known):
        return f"{'-':>11}{'-':>10}{'-':>10}"
    return f"{known.min():>11.4f}{np.median(known):>10.4f}{known.max():>10.4f}"


def _binding(table: Any, k: int) -> str:
    row = {
        n: table.column(n)[k].as_py()
        for n in ("binding_move", "binding_step", "binding_finger", "binding_constraint")
    }
    return (
        f"move {row['binding_move']}, step {row['binding_step']}, finger {row['binding_finger']}, "
        f"{row['binding_constraint']}"
    )


def summary(table: Any, ranges: list[ParamRange], out: str) -> str:
    """The text printed at the end of a sweep over ``ranges`` whose rows are ``table``."""
    n = table.num_rows
    if n == 0:
        return f"no points in {out}"
    kinds = outcomes(table)
    margin = _column(table, "least_margin")
    wall = _column(table, "wall_time")
    lines = [
        f"{n} points in {out}; planning took {wall.sum():.1f} s in all, {wall.mean():.3f} s per point",
        f"{'outcome':<11}{'points':>7}{'margin min':>11}{'median':>10}{'max':>10}  (least margin per point, N)",
    ]
    for kind in OUTCOMES:
        mine = kinds == kind
        lines.append(f"{kind:<11}{int(mine.sum()):>7}{_margins(margin[mine])}")
    status = Counter(table.column("status").to_pylist())
    lines.append("status: " + ", ".join(f"{s} {c}" for s, c in status.most_common()))
    insertion = Counter(i or "none" for i in table.column("insertion").to_pylist())
    lines.append("insertion: " + ", ".join(f"{s} {c}" for s, c in insertion.most_common()))
    if np.isfinite(margin).any():
        k = int(np.nanargmin(margin))
        lines.append(f"least margin {margin[k]:.4g} N at {_where(table, k, ranges)} ({_binding(table, k)})")
    ratio = _column(table, "torque_ratio")
    if np.isfinite(ratio).any():
        k = int(np.nanargmax(ratio))
        lines.append(f"largest torque ratio {ratio[k]:.3g} (1 = at the limit) at {_where(table, k, ranges)}")
    errors = Counter(
        (e or "").splitlines()[0]
        for e, kind in zip(table.column("error").to_pylist(), kinds, strict=True)
        if kind == "failed"
    )
    for message, count in errors.most_common(FAILURES_SHOWN):
        lines.append(f"failed: {count} x {message}")
    if len(errors) > FAILURES_SHOWN:
        lines.append(
            f"failed: ... and {len(errors) - FAILURES_SHOWN} other message(s) (see the 'error' column)"
        )
    return "\n".join(lines)
