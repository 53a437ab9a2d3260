"""What would make an infeasible move feasible, verified before it is said.

For the steps of a move that a method found infeasible, :func:`advise` computes three factors,
each for **the whole move** (every step, every force-area vertex and the actual wrench):

* ``friction``: the least factor on every contact's ``mu`` and ``mu_n``;
* ``force``: the least factor on every contact's ``f_max``;
* ``area``: the largest scale of the force area about its centre (the actual wrench stays what
  it is: a smaller area cannot make the load itself smaller).

Each is found per step by bisection on the exact robust LP (feasibility is monotone in each
factor: more friction or force enlarges every feasible set, a smaller area shrinks what must be
held), the move's factor is the worst step's, rounded to two significant digits in the safe
direction (up for friction and force, down for the area), and then **verified** by solving
every infeasible step again with the move's own method and the rounded factor; when that still
fails the factor is stepped by 10 % and verified again.  A factor that does not make the move
feasible up to :data:`MAX_FACTOR` is reported as such ("no friction factor up to x20 suffices").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from msgspec import Struct

from dexlang.forces.batch import StepBatch
from dexlang.forces.robust_lp import solve_maxmin
from dexlang.forces.solve import solve_batch

__all__ = ["MAX_FACTOR", "MIN_AREA", "Advice", "advise", "round_up", "round_down"]

#: The largest friction or force factor considered.
MAX_FACTOR = 20.0
#: The smallest force-area scale considered.
MIN_AREA = 0.01
_BISECTIONS = 30


def round_up(x: float, digits: int = 2) -> float:
    """``x`` rounded up to ``digits`` significant digits (3.6873 -> 3.7)."""
    if x <= 0:
        return x
    e = math.floor(math.log10(x)) - digits + 1
    return math.ceil(round(x / 10.0**e, 9)) * 10.0**e


def round_down(x: float, digits: int = 2) -> float:
    """``x`` rounded down to ``digits`` significant digits (0.4571 -> 0.45)."""
    if x <= 0:
        return 0.0
    e = math.floor(math.log10(x)) - digits + 1
    return math.floor(round(x / 10.0**e, 9)) * 10.0**e


class Advice(Struct, frozen=True):
    """Verified factors for a whole move (``None``: no such factor suffices)."""

    friction: float | None
    force: float | None
    area: float | None
    frictionless: bool  # every contact has mu = 0: friction cannot be scaled up
    torque_rows: tuple[str, ...]  # binding joint-torque rows ("finger 'f1' joint 2")

    def phrases(self) -> list[str]:
        """The advice in words, for messages."""
        out = []
        if self.frictionless:
            out.append("friction (the contacts have mu = 0: give them friction)")
        elif self.friction is not None:
            out.append(f"more friction (every mu x{self.friction:g})")
        else:
            out.append(f"no friction factor up to x{MAX_FACTOR:g} suffices")
        out.append(
            f"more force (every f_max x{self.force:g})"
            if self.force is not None
            else f"no f_max factor up to x{MAX_FACTOR:g} suffices"
        )
        if self.area is not None and self.area > 0:
            out.append(f"a smaller force area (x{self.area:g} about its centre)")
        else:
            out.append("a smaller force area does not suffice (the actual wrench itself cannot be held)")
        out.extend(f"or a higher torque limit on {row}" for row in self.torque_rows)
        return out


#: One move's steps in groups of equal grip rank (:func:`~dexlang.forces.batch.prepare_by_rank`).
Groups = list[StepBatch]


def _lp_feasible(groups: Groups) -> bool:
    """Whether the exact robust LP holds every step of ``groups``."""
    tol = 1e-9 * max(s.f_max for s in groups[0].layout.specs)
    return all(
        bool((solve_maxmin(b.system.a, np.where(b.system.finite, b.system.b, -np.inf)).t >= -tol).all())
        for b in groups
    )


def _bisect(make: Callable[[float], Groups], lo: float, hi: float, grows: bool) -> float | None:
    """The least (``grows``: feasibility grows with the factor) or largest factor in ``[lo, hi]``
    at which the LP holds every step; ``None`` when even the far end does not."""
    if not _lp_feasible(make(hi if grows else lo)):
        return None
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if _lp_feasible(make(mid)) == grows:
            hi = mid
        else:
            lo = mid
    return hi if grows else lo


def _verify(
    make: Callable[[float], Groups], factor: float, method: str, options: dict[str, Any], grows: bool
) -> float | None:
    """The first factor from ``factor`` on (stepping 10 %) at which ``method`` holds every step."""
    while (factor <= MAX_FACTOR) if grows else (factor >= MIN_AREA):
        if all(r.feasible for b in make(factor) for r in solve_batch(b, method, **options)):
            return factor
        factor = round_up(factor * 1.1) if grows else round_down(factor * 0.9)
    return None


def advise(batches: StepBatch | Sequence[StepBatch], method: str = "lp", **options: Any) -> Advice:
    """Verified advice for the (infeasible) steps of one move, solved with ``method``: one
    batch, or the move's steps in groups of equal grip rank (a batch holds one rank), every
    factor found and verified for all groups at once."""
    groups = [batches] if isinstance(batches, StepBatch) else list(batches)
    specs = groups[0].layout.specs
    areas = [b.vertices[:, : b.area_count] for b in groups]
    centres = [a.mean(axis=1, keepdims=True) for a in areas]
    makers: dict[str, tuple[Callable[[float], Groups], bool]] = {
        "friction": (lambda x: [b.with_specs([s.scaled(friction=x) for s in specs]) for b in groups], True),
        "force": (lambda x: [b.with_specs([s.scaled(force=x) for s in specs]) for b in groups], True),
        "area": (
            lambda x: [b.with_area(c + x * (a - c)) for b, a, c in zip(groups, areas, centres, strict=True)],
            False,
        ),
    }
    frictionless = all(s.mu == 0.0 for s in specs)
    found: dict[str, float | None] = {}
    for name, (make, grows) in makers.items():
        if name == "friction" and frictionless:
            found[name] = None
            continue
        exact = _bisect(make, 1.0, MAX_FACTOR, True) if grows else _bisect(make, 0.0, 1.0, False)
        if exact is None:
            found[name] = None
            continue
        start = round_up(exact) if grows else round_down(exact)
        found[name] = _verify(make, start, method, options, grows)
    layout = groups[0].layout
    torque_rows = tuple(
        sorted(
            {
                f"finger '{specs[int(layout.row_finger[r])].finger}' joint {layout.row_names[r].split('j')[-1]}"
                for b in groups
                for r in _binding_rows(b)
                if layout.row_names[r].startswith("tau")
            }
        )
    )
    return Advice(found["friction"], found["force"], found["area"], frictionless, torque_rows)


def _binding_rows(batch: StepBatch) -> set[int]:
    """The rows that bind the exact optimum at some step."""
    sys = batch.system
    sol = solve_maxmin(sys.a, np.where(sys.finite, sys.b, -np.inf))
    margins = np.where(sys.finite, np.einsum("srn,sn->sr", sys.a, sol.lam) - sys.b, np.inf)
    return {int(r) for r in margins.argmin(axis=1)}
