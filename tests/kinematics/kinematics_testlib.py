"""Helpers of the kinematic-core tests: the report's sec. 7 Karlsruhe hand built as IR,
cylinder / sphere / box / ellipsoid objects, grasps and smooth screw-motion object paths.

Imported by the tests as ``kinematics_testlib`` (``conftest.py`` puts this folder on ``sys.path``;
the unique name keeps it apart from other folders' helpers)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dexlang.compiled.ir import (
    ContactDef,
    FingerDef,
    GraspDef,
    HandDef,
    JointDef,
    ObjectDef,
    ShapeKind,
    Transform,
)
from dexlang.rotations import axis_angle_matrix, skew

C30 = np.cos(np.radians(30.0))
S30 = np.sin(np.radians(30.0))
MM = 1e-3

BASE_POSITIONS = (
    np.array([0.0, 50.0, -80.0]) * MM,
    np.array([-50.0 * C30, -50.0 * S30, -80.0]) * MM,
    np.array([50.0 * C30, -50.0 * S30, -80.0]) * MM,
)
BASE_ROTATIONS = (
    np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]),
    np.array([[0.0, S30, -C30], [0.0, -C30, -S30], [-1.0, 0.0, 0.0]]),
    np.array([[0.0, S30, C30], [0.0, C30, -S30], [-1.0, 0.0, 0.0]]),
)
L1, L2, L3, TIP_R = 20.0 * MM, 55.0 * MM, 54.0 * MM, 10.0 * MM
KARLSRUHE_LIMITS = ((-np.pi / 2, np.pi / 2), (-np.pi / 2, np.pi / 2), (-2.6, 2.6))
RX90 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def tx(d: float) -> Transform:
    return Transform(np.array([d, 0.0, 0.0]), np.eye(3))


def karlsruhe_hand(limits: tuple[tuple[float, float], ...] = KARLSRUHE_LIMITS) -> HandDef:
    """Sec. 7: finger = Rz(th1) Tx(l1) Rx(90 deg) Rz(th2) Tx(l2) Rz(th3) Tx(l3), tip r = 10 mm."""
    z = np.array([0.0, 0.0, 1.0])
    fingers = []
    for i, (p, r) in enumerate(zip(BASE_POSITIONS, BASE_ROTATIONS, strict=True), start=1):
        joints = (
            JointDef(f"f{i}_j1", Transform.identity(), z, limits[0], (-0.5, 0.5)),
            JointDef(f"f{i}_j2", Transform(np.array([L1, 0.0, 0.0]), RX90), z, limits[1], (-0.5, 0.5)),
            JointDef(f"f{i}_j3", tx(L2), z, limits[2], (-0.3, 0.3)),
        )
        fingers.append(FingerDef(f"f{i}", Transform(p, r), joints, tx(L3), TIP_R))
    return HandDef("karlsruhe", tuple(fingers))


def karlsruhe_closed_form(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The report's sec. 7 b r_f,b(theta) and A_f,b(theta)."""
    c1, c2, c3 = np.cos(theta)
    s1, s2, s3 = np.sin(theta)
    c23 = c2 * c3 - s2 * s3
    s23 = c2 * s3 + s2 * c3
    r = np.array([c1 * (L3 * c23 + L2 * c2 + L1), s1 * (L3 * c23 + L2 * c2 + L1), L3 * s23 + L2 * s2])
    a = np.array([[c1 * c23, -c1 * s23, s1], [s1 * c23, -s1 * s23, -c1], [s23, c23, 0.0]])
    return r, a


PEG_CENTER = np.array([0.0, 0.0, -175.0]) * MM


def peg(radius: float = 15.0 * MM, length: float = 80.0 * MM, center: np.ndarray = PEG_CENTER) -> ObjectDef:
    return ObjectDef(
        "peg",
        ShapeKind.CYLINDER,
        0.05,
        np.zeros(3),
        Transform(center, np.eye(3)),
        radius=radius,
        length=length,
    )


def sphere_object(radius: float = 20.0 * MM, center: np.ndarray = PEG_CENTER) -> ObjectDef:
    return ObjectDef("ball", ShapeKind.SPHERE, 0.05, np.zeros(3), Transform(center, np.eye(3)), radius=radius)


def box_object(
    half: tuple[float, float, float] = (15 * MM, 15 * MM, 30 * MM), center: np.ndarray = PEG_CENTER
) -> ObjectDef:
    return ObjectDef(
        "block", ShapeKind.BOX, 0.05, np.zeros(3), Transform(center, np.eye(3)), half_extents=np.array(half)
    )


def ellipsoid_object(
    axes: tuple[float, float, float] = (18 * MM, 16 * MM, 30 * MM), center: np.ndarray = PEG_CENTER
) -> ObjectDef:
    return ObjectDef(
        "egg",
        ShapeKind.ELLIPSOID,
        0.05,
        np.zeros(3),
        Transform(center, np.eye(3)),
        half_extents=np.array(axes),
    )


FINGER_ANGLES = (np.radians(90.0), np.radians(210.0), np.radians(330.0))


def contact(finger: str, surface: str, params: tuple[float, float]) -> ContactDef:
    return ContactDef(finger, surface, (float(params[0]), float(params[1])), "PF", 0.5, 0.0, 10.0)


def side_grasp(height: float = 0.0) -> GraspDef:
    """Three side contacts facing the finger bases (angles 90, 210, 330 deg)."""
    return GraspDef(
        "side", tuple(contact(f"f{i + 1}", "side", (a, height)) for i, a in enumerate(FINGER_ANGLES))
    )


def sphere_grasp(lat: float = 0.0) -> GraspDef:
    return GraspDef(
        "ball", tuple(contact(f"f{i + 1}", "sphere", (a, lat)) for i, a in enumerate(FINGER_ANGLES))
    )


def ellipsoid_grasp(lat: float = 0.0) -> GraspDef:
    return GraspDef(
        "egg", tuple(contact(f"f{i + 1}", "ellipsoid", (a, lat)) for i, a in enumerate(FINGER_ANGLES))
    )


@dataclass(frozen=True)
class ScrewTestPath:
    """Object path for tests: a screw about ``axis`` through ``point`` (hand frame) with
    progress ``s(t)``, total angle ``angle`` and total translation ``distance`` along the axis.

    ``path(t) -> (position, rotation, twist)`` with twist = (v of the object origin, w).
    """

    start_position: np.ndarray
    start_rotation: np.ndarray
    point: np.ndarray
    axis: np.ndarray
    angle: float
    distance: float
    duration: float
    smooth: bool = True

    def progress(self, t: float) -> tuple[float, float]:
        u = min(max(t / self.duration, 0.0), 1.0)
        if self.smooth:  # quintic: zero velocity and acceleration at both ends
            return 10 * u**3 - 15 * u**4 + 6 * u**5, (30 * u**2 - 60 * u**3 + 30 * u**4) / self.duration
        return u, 1.0 / self.duration

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, ds = self.progress(t)
        a = self.axis / np.linalg.norm(self.axis)
        rot = axis_angle_matrix(a, s * self.angle)
        pos = self.point + rot @ (self.start_position - self.point) + s * self.distance * a
        w = ds * self.angle * a
        v = skew(w) @ (pos - self.point - s * self.distance * a) + ds * self.distance * a
        return pos, rot @ self.start_rotation, np.concatenate([v, w])


def screw_path(
    obj: ObjectDef,
    axis: np.ndarray,
    angle: float,
    distance: float,
    point: np.ndarray | None = None,
    duration: float = 1.0,
    smooth: bool = True,
) -> ScrewTestPath:
    p0 = np.asarray(obj.pose.position, dtype=float)
    return ScrewTestPath(
        p0,
        np.asarray(obj.pose.rotation, dtype=float),
        p0 if point is None else np.asarray(point),
        np.asarray(axis, dtype=float),
        float(angle),
        float(distance),
        float(duration),
        smooth,
    )


def steps_for(
    distance: float, angle: float, resolution_m: float = 1e-4, resolution_rad: float = np.radians(0.1)
) -> int:
    """Number of steps so that each moves at most 0.1 mm and 0.1 deg (the sec. 7 resolution)."""
    return max(1, int(np.ceil(max(abs(distance) / resolution_m, abs(angle) / resolution_rad))))


def peg_trajectory(obj: ObjectDef) -> list[tuple[ScrewTestPath, int]]:
    """A sec. 7-like peg insertion: lower the peg 30 mm, tilt it 7 deg about its y axis through
    its lower end, tilt back, then turn it 10 deg about its axis; each with its step count at the
    0.1 mm / 0.1 deg resolution (linear time laws, as sampled moves)."""
    down = screw_path(obj, [0.0, 0.0, 1.0], 0.0, -0.030, duration=3.0, smooth=False)
    p1, r1, _ = down(down.duration)
    tip_point = p1 + r1 @ np.array([0.0, 0.0, -(obj.length or 0.0) / 2])
    obj1 = ObjectDef(
        obj.name, obj.shape, obj.mass, obj.com, Transform(p1, r1), obj.radius, obj.length, obj.half_extents
    )
    tilt = screw_path(obj1, r1[:, 1], np.radians(7.0), 0.0, point=tip_point, duration=1.0, smooth=False)
    p2, r2, _ = tilt(tilt.duration)
    obj2 = ObjectDef(
        obj.name, obj.shape, obj.mass, obj.com, Transform(p2, r2), obj.radius, obj.length, obj.half_extents
    )
    back = screw_path(obj2, r2[:, 1], np.radians(-7.0), 0.0, point=tip_point, duration=1.0, smooth=False)
    p3, r3, _ = back(back.duration)
    obj3 = ObjectDef(
        obj.name, obj.shape, obj.mass, obj.com, Transform(p3, r3), obj.radius, obj.length, obj.half_extents
    )
    turn = screw_path(obj3, r3[:, 2], np.radians(10.0), 0.0, duration=1.0, smooth=False)
    return [
        (down, steps_for(0.030, 0.0)),
        (tilt, steps_for(0.0, np.radians(7.0))),
        (back, steps_for(0.0, np.radians(7.0))),
        (turn, steps_for(0.0, np.radians(10.0))),
    ]
