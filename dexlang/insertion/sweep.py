"""Tolerance sweeps: the spectrum of reaction wrenches over a box of initial errors.

The report (sec. 7) runs the force simulator "according to positional and orientational
tolerances between peg and hole" and takes the box of the resulting external wrenches as the
force area of the insertion (``2^k`` vertices for ``k`` non-degenerate components).
:func:`tolerance_sweep` does this with one vectorised batch (numpy across all runs and depths,
:func:`~dexlang.insertion.simulator.simulate_batch`).

Runs
----
``runs`` is either an int ``n`` -- the box's ``2^k`` corners first, then ``n - 2^k``
pseudo-random points (seeded, reproducible) inside it; or a dict ``{axis: points}`` -- a full
grid with that many evenly spaced values per axis (axes not named, or with a degenerate
interval, get one point).  Only the samples the peg actually reaches count (``valid``; a jam
or wedge ends a run at its event, whose state is included).
"""

from __future__ import annotations

import math

import numpy as np
from msgspec import Struct

from dexlang.boxes import box_corners, wide_axes
from dexlang.errors import PhysicsError
from dexlang.insertion.geometry import Compliance, PegHoleGeometry, Phase
from dexlang.insertion.simulator import BatchResult, _wrench6, simulate_batch

__all__ = [
    "SweepResult",
    "tolerance_sweep",
    "AXES",
    "SEC7_BOX",
    "SEC7_H_MOMENT",
    "SEC7_REPORT_BOX",
    "sec7_geometry",
    "sec7_compliance",
    "sec7_depths",
    "sec7_sweep",
]

AXES = ("lateral", "tilt", "axial")
"""Names of the error axes of a sweep box: ``lateral`` [m], ``tilt`` [rad], ``axial`` [m]."""


class SweepResult(Struct):
    """The wrench spectrum of a tolerance sweep.

    Attributes
    ----------
    spectrum:
        ``(M, 6)`` wrenches ``[fx, fy, fz, mx, my, mz]`` [N, N m] of the hole on the peg over
        all runs and reached depths, moment about the point ``h_moment`` above the tip.
    errors:
        ``(runs, 3)`` the initial errors of the runs, columns ``lateral, tilt, axial``.
    batch:
        The full per-run, per-depth :class:`~dexlang.insertion.simulator.BatchResult`.
    h_moment:
        ``h`` [m] of the moment reference point.
    """

    spectrum: np.ndarray
    errors: np.ndarray
    batch: BatchResult
    h_moment: float

    @property
    def box_lo(self) -> np.ndarray:
        """``(6,)`` component-wise minimum of the spectrum."""
        return self.spectrum.min(axis=0)

    @property
    def box_hi(self) -> np.ndarray:
        """``(6,)`` component-wise maximum of the spectrum."""
        return self.spectrum.max(axis=0)

    @property
    def jammed_runs(self) -> np.ndarray:
        """Indices of the runs that ended in a jam or a wedge."""
        return np.nonzero([k is not None for k in self.batch.event_kind])[0]

    @property
    def peak_insertion_force(self) -> float:
        """Largest ``F_z`` [N] over the sweep."""
        return float(self.box_hi[2])

    def vertices(self, tol: float = 1e-12) -> np.ndarray:
        """``(2^k, 6)`` corners of the box, ``k`` = number of components with
        ``hi - lo > tol``; degenerate components take their (single) value."""
        lo, hi = self.box_lo, self.box_hi
        free = wide_axes(lo, hi, tol)
        base = 0.5 * (lo + hi)
        base[free] = lo[free]
        return box_corners(base, hi, free)

    def phase_counts(self) -> dict[str, int]:
        """Number of reached samples in each phase over the sweep."""
        ph = self.batch.phase[self.batch.valid]
        return {p.name: int(np.sum(ph == p)) for p in Phase}


def _run_points(box: dict[str, tuple[float, float]], runs: int | dict[str, int], seed: int) -> np.ndarray:
    for key in box:
        if key not in AXES:
            raise PhysicsError(f"unknown sweep axis {key!r}", axes=", ".join(AXES))
    lo = np.array([float(box.get(a, (0.0, 0.0))[0]) for a in AXES])
    hi = np.array([float(box.get(a, (0.0, 0.0))[1]) for a in AXES])
    if np.any(hi < lo):
        raise PhysicsError("sweep box bounds must satisfy lo <= hi")
    free = wide_axes(lo, hi)
    if isinstance(runs, dict):
        for key in runs:
            if key not in AXES:
                raise PhysicsError(f"unknown sweep axis {key!r}", axes=", ".join(AXES))
        axes = []
        for j, a in enumerate(AXES):
            n = int(runs.get(a, 1)) if j in free else 1
            if n < 1:
                raise PhysicsError("grid points per axis must be >= 1", axis=a, points=n)
            axes.append(np.linspace(lo[j], hi[j], n) if n > 1 else np.array([0.5 * (lo[j] + hi[j])]))
        grid = np.meshgrid(*axes, indexing="ij")
        return np.stack([g.ravel() for g in grid], axis=1)
    n = int(runs)
    corners = box_corners(lo, hi, free)
    if n < corners.shape[0]:
        raise PhysicsError("a sweep needs at least the box's corners", runs=n, corners=corners.shape[0])
    rng = np.random.default_rng(seed)
    inner = lo + (hi - lo) * rng.random((n - corners.shape[0], 3))
    return np.vstack([corners, inner])


def tolerance_sweep(
    geom: PegHoleGeometry,
    compliance: Compliance,
    box: dict[str, tuple[float, float]],
    runs: int | dict[str, int],
    depths: np.ndarray,
    h_moment: float = 0.0,
    *,
    seed: int = 0,
) -> SweepResult:
    """Simulate insertions over a box of initial errors and collect the wrench spectrum.

    Parameters
    ----------
    box:
        ``{"lateral": (lo, hi) [m], "tilt": (lo, hi) [rad], "axial": (lo, hi) [m]}``; missing
        axes are zero.
    runs:
        Number of runs (corners + seeded random interior points) or points per axis of a grid.
    depths:
        Commanded stroke ``s`` [m] shared by all runs (see
        :func:`~dexlang.insertion.simulator.simulate_insertion`).
    h_moment:
        Height [m] above the tip of the moment reference point on the peg axis (the report's
        object centre: ``0.06`` for its 120 mm peg).
    """
    pts = _run_points(box, runs, seed)
    b = simulate_batch(geom, compliance, pts[:, 0], pts[:, 1], pts[:, 2], depths)
    w = _wrench6(b.fx, b.fz, b.my, b.tilt, h_moment)
    reached = b.valid.copy()
    ended = ~b.valid.all(axis=1)
    first_after = np.argmin(b.valid, axis=1)
    reached[np.nonzero(ended)[0], first_after[ended]] = True  # the final (event) state
    spectrum = w[reached]
    return SweepResult(spectrum=spectrum, errors=pts, batch=b, h_moment=float(h_moment))


# ----------------------------------------------------------------------------- report sec. 7
SEC7_BOX: dict[str, tuple[float, float]] = {
    "lateral": (-5e-3, 5e-3),
    "axial": (-3e-3, 3e-3),
    "tilt": (-math.radians(7.0), math.radians(7.0)),
}
"""The report's sec. 7 tolerances of the peg location: x in [-5, 5] mm, z in [-3, 3] mm,
phi_y in [-7, 7] deg (SI units)."""

SEC7_H_MOMENT = 0.060
"""[m] The object frame of the sec. 7 peg (120 mm long) is at its centre, 60 mm above the tip."""

SEC7_REPORT_BOX = (
    np.array([0.0, 0.0, 0.0, 0.0, -0.033, 0.0]),
    np.array([0.550, 0.0, 0.320, 0.0, 0.0, 0.0]),
)
"""The report's sec. 7 force area ``(lo, hi)`` in SI: fx in [0, 550] mN, fz in [0, 320] mN,
my in [-33000, 0] mN mm."""


def sec7_geometry() -> PegHoleGeometry:
    """The peg and hole chosen to reproduce the report's sec. 7 spectrum (see the package
    docstring): r = 10 mm, c = 0.02 (D = 20.408 mm), 40 mm deep, a 5.5 mm chamfer at 25 deg
    from the axis, mu = 0.15."""
    r = 0.010
    c = 0.02
    return PegHoleGeometry(
        peg_radius=r,
        hole_diameter=2 * r / (1 - c),
        hole_depth=0.040,
        chamfer_width=0.0055,
        chamfer_angle=math.radians(25.0),
        mu=0.15,
    )


def sec7_compliance() -> Compliance:
    """The stiffness spec chosen for sec. 7: K_x = 100 N/m, K_theta = 0.05 N m/rad, compliance
    centre at the peg tip (L_g = 0, a remote centre compliance), axial motion commanded."""
    return Compliance(k_lateral=100.0, k_angular=0.05, center_height=0.0)


def sec7_depths(n: int = 120, geom: PegHoleGeometry | None = None) -> np.ndarray:
    """The sec. 7 stroke [m]: from 4 mm above the chamfer's top (room for the +3 mm axial
    error) to 20 mm below the nominal mouth, ``n`` samples."""
    g = geom or sec7_geometry()
    return np.linspace(-(g.chamfer_height + 4e-3), 0.020, n)


def sec7_sweep(runs: int | dict[str, int] = 100, n_depths: int = 120) -> SweepResult:
    """The report's sec. 7 tolerance sweep with the parameters above."""
    g = sec7_geometry()
    return tolerance_sweep(g, sec7_compliance(), SEC7_BOX, runs, sec7_depths(n_depths, g), SEC7_H_MOMENT)
