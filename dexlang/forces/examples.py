"""Reference grasps for tests, benchmarks and documentation (all SI units).

``karlsruhe_finger_jacobian``
    The report's sec. 7 finger: revolute base plus a two-link planar chain, link lengths
    ``l1 = 20 mm, l2 = 55 mm, l3 = 54 mm``; the direct kinematics ``b r_f,b(theta)`` of sec. 7
    and its analytic Jacobian (linear and angular, base frame).
``peg_grasp``  -- the sec. 7 peg-in-hole case
    Three PF contacts at 90, 210 and 330 deg around a cylinder of radius ``10 mm`` whose axis is
    the object z axis, in the plane ``z = 0`` through the object origin (the centre of mass);
    contact frames: z = outward normal, x = the cylinder axis, y = z cross x.  Each contact is
    the tip of a Karlsruhe finger mounted as in sec. 7 (base frames ``A_b,h``) and placed so
    that its tip, at ``theta = (0, 0.5, -1.2) rad``, is on the contact.  The object frame is
    rotated into the hand by ``A_o,h = I`` unless given.
``peg_force_area``
    sec. 7's force area: ``fx in [0, 0.55] N, fz in [0, 0.32] N, my in [-0.033, 0] N m``;
    8 distinct vertices, or the 64 of the 2^6 box (``extra`` adds the small non-degenerate
    ranges ``fy in [-0.02, 0.02] N, mx, mz in [-0.001, 0.001] N m``).

Sec. 7 comparison (report: ``lambda = (5400, 6300, 5200) mN``, stability interval
``[0, 1100]`` mN, accuracy 0.01): see :mod:`dexlang.forces.planner`'s docstring for the
numbers this implementation gives with the parameters stated there.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dexlang.boxes import box_corners, wide_axes
from dexlang.contacts import ContactSpec
from dexlang.forces.geometry import StepGeometry

__all__ = [
    "KARLSRUHE_LINKS",
    "KARLSRUHE_BASES",
    "karlsruhe_finger_fk",
    "karlsruhe_finger_jacobian",
    "frame_from_normal",
    "finger_at_contact",
    "peg_grasp",
    "peg_force_area",
    "antipodal_grasp",
    "random_grasp",
]

KARLSRUHE_LINKS = (0.020, 0.055, 0.054)
_c30, _s30 = np.cos(np.pi / 6), np.sin(np.pi / 6)
KARLSRUHE_BASES = (
    (np.array([0.0, 0.050, -0.080]), np.array([[0, -1, 0], [0, 0, 1], [-1, 0, 0]], float)),
    (
        np.array([-0.050 * _c30, -0.050 * _s30, -0.080]),
        np.array([[0, _s30, -_c30], [0, -_c30, -_s30], [-1, 0, 0]], float),
    ),
    (
        np.array([0.050 * _c30, -0.050 * _s30, -0.080]),
        np.array([[0, _s30, _c30], [0, _c30, -_s30], [-1, 0, 0]], float),
    ),
)


def karlsruhe_finger_fk(theta: np.ndarray, links: Sequence[float] = KARLSRUHE_LINKS) -> np.ndarray:
    """``b r_f,b(theta)`` of sec. 7 (3,), base frame, m."""
    l1, l2, l3 = links
    t1, t2, t3 = theta
    rho = l3 * np.cos(t2 + t3) + l2 * np.cos(t2) + l1
    return np.array([np.cos(t1) * rho, np.sin(t1) * rho, l3 * np.sin(t2 + t3) + l2 * np.sin(t2)])


def karlsruhe_finger_jacobian(theta: np.ndarray, links: Sequence[float] = KARLSRUHE_LINKS) -> np.ndarray:
    """Analytic (6, 3) Jacobian of the fingertip point, base frame: linear rows, then angular."""
    l1, l2, l3 = links
    t1, t2, t3 = theta
    c1, s1 = np.cos(t1), np.sin(t1)
    rho = l3 * np.cos(t2 + t3) + l2 * np.cos(t2) + l1
    d2 = -l3 * np.sin(t2 + t3) - l2 * np.sin(t2)
    d3 = -l3 * np.sin(t2 + t3)
    j = np.zeros((6, 3))
    j[:3, 0] = [-s1 * rho, c1 * rho, 0.0]
    j[:3, 1] = [c1 * d2, s1 * d2, l3 * np.cos(t2 + t3) + l2 * np.cos(t2)]
    j[:3, 2] = [c1 * d3, s1 * d3, l3 * np.cos(t2 + t3)]
    j[3:, 0] = [0.0, 0.0, 1.0]
    j[3:, 1] = j[3:, 2] = [s1, -c1, 0.0]
    return j


def frame_from_normal(normal: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
    """Contact frame ``A_oi,o`` (columns x, y, z) with z = ``normal`` and x along ``x_hint``
    projected on the tangent plane."""
    z = np.asarray(normal, float) / np.linalg.norm(normal)
    x = np.asarray(x_hint, float) - np.dot(x_hint, z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def finger_at_contact(
    finger: int, contact_hand: np.ndarray, theta: Sequence[float] = (0.0, 0.5, -1.2)
) -> tuple[np.ndarray, np.ndarray]:
    """Hand-frame Jacobian (6, 3) of Karlsruhe finger ``finger`` (0-2) whose tip, at ``theta``,
    is at ``contact_hand`` (the base is translated there; its orientation is sec. 7's).
    Returns ``(J, base_position)``."""
    _, a_bh = KARLSRUHE_BASES[finger % 3]
    th = np.asarray(theta, float)
    base = np.asarray(contact_hand, float) - a_bh @ karlsruhe_finger_fk(th)
    jb = karlsruhe_finger_jacobian(th)
    return np.vstack([a_bh @ jb[:3], a_bh @ jb[3:]]), base


def peg_grasp(
    mu: float = 0.5,
    f_max: float = 15.0,
    radius: float = 0.010,
    angles_deg: Sequence[float] = (90.0, 210.0, 330.0),
    torque_limit: float = 5.0,
    object_rotation: np.ndarray | None = None,
    object_position: Sequence[float] = (0.0, 0.0, 0.0),
) -> tuple[StepGeometry, list[ContactSpec]]:
    """The sec. 7 three-finger PF grasp of a cylinder peg (see module docstring)."""
    aoh = np.eye(3) if object_rotation is None else np.asarray(object_rotation, float)
    pos, rots, jacs = [], [], []
    for i, ang in enumerate(np.deg2rad(angles_deg)):
        n = np.array([np.cos(ang), np.sin(ang), 0.0])
        p = radius * n
        pos.append(p)
        rots.append(frame_from_normal(n, np.array([0.0, 0.0, 1.0])))
        j, _ = finger_at_contact(i, aoh @ p + np.asarray(object_position, float))
        jacs.append(j)
    tl = [np.tile([-torque_limit, torque_limit], (3, 1)) for _ in jacs]
    geom = StepGeometry(np.array(pos), np.array(rots), jacs, aoh, tl)
    return geom, [ContactSpec("PF", mu, 0.0, f_max) for _ in jacs]


def peg_force_area(vertices: int = 8, extra: bool = False) -> np.ndarray:
    """The sec. 7 force area's external wrench vertices, object frame (see module docstring)."""
    lo = np.array([0.0, 0.0, 0.0, 0.0, -0.033, 0.0])
    hi = np.array([0.55, 0.0, 0.32, 0.0, 0.0, 0.0])
    if extra:
        lo[[1, 3, 5]] = [-0.02, -0.001, -0.001]
        hi[[1, 3, 5]] = [0.02, 0.001, 0.001]
    if vertices == 8:
        if extra:
            raise ValueError("the 8-vertex area has only the report's three non-zero axes")
        return box_corners(lo, hi, wide_axes(lo, hi))
    if vertices == 64:
        return box_corners(lo, hi)
    raise ValueError("vertices must be 8 or 64")


def antipodal_grasp(
    mu: float, f_max: float, half_width: float = 0.02, model: str = "PF", mu_n: float = 0.0
) -> tuple[StepGeometry, list[ContactSpec]]:
    """Two contacts on the +-x faces of a box at ``+-half_width``; contact x axes along the
    object z (vertical), so a weight is purely along a pyramid face direction."""
    pos = np.array([[half_width, 0, 0], [-half_width, 0, 0]], float)
    rots = np.array(
        [
            frame_from_normal(np.array([1.0, 0, 0]), np.array([0, 0, 1.0])),
            frame_from_normal(np.array([-1.0, 0, 0]), np.array([0, 0, 1.0])),
        ]
    )
    jacs = [finger_at_contact(i, pos[i])[0] for i in range(2)]
    geom = StepGeometry(pos, rots, jacs, np.eye(3))
    return geom, [ContactSpec(model, mu, mu_n, f_max) for _ in range(2)]


def random_grasp(
    rng: np.random.Generator,
    fno: int = 3,
    models: Sequence[str] | None = None,
    mu: float = 0.6,
    f_max: float = 10.0,
    radius: float = 0.03,
    torque_limit: float = np.inf,
) -> tuple[StepGeometry, list[ContactSpec]]:
    """Random contacts on a sphere (outward normals, random tangent frames), random object
    rotation, Karlsruhe-finger Jacobians at random joint angles."""
    models = list(models) if models is not None else ["PF"] * fno
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    aoh = q * np.sign(np.linalg.det(q))
    pos, rots, jacs = [], [], []
    for i in range(fno):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        pos.append(radius * n)
        rots.append(frame_from_normal(n, rng.normal(size=3)))
        th = rng.uniform([-0.5, 0.2, -1.6], [0.5, 0.9, -0.4])
        jacs.append(finger_at_contact(i, aoh @ pos[-1], th.tolist())[0])
    tl = [np.tile([-torque_limit, torque_limit], (3, 1)) for _ in jacs]
    specs = [ContactSpec(m, mu, 0.002 if m == "SF" else 0.0, f_max) for m in models]
    return StepGeometry(np.array(pos), np.array(rots), jacs, aoh, tl), specs
