"""The compiled form of a dexlang program: a typed, JSON-able intermediate representation.

This is the contract between the language front end (``syntax`` + ``semantics``) and every
later stage (kinematics, forces, insertion, runtime).  Everything here is resolved and in SI
units (m, rad, s, N, N·m, kg), ROS REP 103 style; vectors are ``numpy`` float arrays.
Unless a field says otherwise, positions and directions are in the hand frame ``C_h``
(report sec. 3.1: "the robot hand is represented by the frame C_h fixed at the hand base").

Frames used below (report sec. 3.2, 3.3):

* ``C_h`` hand frame; ``C_b_i`` base frame of finger *i*; ``C_f_i`` the frame at the end of
  finger *i*'s last link; ``C_o`` the object frame (origin at the shape's geometric centre,
  see :class:`ObjectDef`); ``C_o_i`` / ``C_t_i`` contact frames on object / fingertip.

Decisions the report leaves open, made here:

* Joint chains are URDF-like: each joint has a fixed ``origin`` transform from the previous
  frame (finger base for the first joint) and rotates about ``axis`` (unit, in its own frame).
  The fingertip frame ``C_f`` is ``tip_origin`` after the last joint.  The Karlsruhe finger of
  sec. 7 is ``Rz(th1) Tx(l1) Rx(90deg) Rz(th2) Tx(l2) Rz(th3) Tx(l3)``.
* The fingertip is a hemisphere of radius ``tip_radius`` whose centre is the origin of ``C_f``
  and whose dome faces ``+x`` of ``C_f`` (the direction of the last link).
* The object frame's origin is the shape's geometric centre; ``com`` is the centre of mass in
  that frame (the report puts ``C_o`` at the centre of mass: with ``com = 0`` they coincide).
  External moments are always about the object frame's origin.
"""

from __future__ import annotations

from enum import Enum
from typing import Any, Literal

import numpy as np
from msgspec import Struct, field

from dexlang.errors import SourceSpan
from dexlang.source import line_text, text_of

__all__ = [
    "Profile",
    "MotionKind",
    "MotionFrame",
    "Transform",
    "JointDef",
    "FingerDef",
    "HandDef",
    "ShapeKind",
    "ObjectDef",
    "TablePlane",
    "HoleBlock",
    "EnvironmentPart",
    "ContactDef",
    "GraspDef",
    "TimeLaw",
    "MotionSpec",
    "Trajectory",
    "ForceArea",
    "SpectrumRef",
    "ForceSpec",
    "SensorRef",
    "Comparison",
    "BoolOp",
    "SensorExpr",
    "SensorSpec",
    "condition_text",
    "StiffnessSpec",
    "MoveKind",
    "FreeSpec",
    "GuardedSpec",
    "CompliantSpec",
    "MoveSpec",
    "Move",
    "Program",
    "to_jsonable",
]


class Transform(Struct, frozen=True):
    """A rigid transform: ``position`` (3,) in m and ``rotation`` (3, 3) of a child frame in its parent."""

    position: np.ndarray
    rotation: np.ndarray

    @staticmethod
    def identity() -> Transform:
        return Transform(np.zeros(3), np.eye(3))

    def as_matrix(self) -> np.ndarray:
        """The 4x4 homogeneous matrix."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position
        return m


class JointDef(Struct, frozen=True):
    """A revolute joint (report sec. 3.2, Fig. 3).

    ``origin``: the joint frame in the previous frame at zero angle; ``axis``: unit rotation
    axis in the joint frame; ``limits``: [lo, hi] rad; ``torque_limits``: [lo, hi] N·m.
    """

    name: str
    origin: Transform
    axis: np.ndarray
    limits: tuple[float, float]
    torque_limits: tuple[float, float]


class FingerDef(Struct, frozen=True):
    """One finger: base transform ``A_b,h``/``h r_b,h`` (report sec. 3.2), joints, tip.

    In a URDF hand (:class:`HandDef` ``urdf``) ``base`` is the identity and ``joints`` is empty
    (both come from the URDF), and ``tip_origin`` is ``C_f`` in the frame of the finger's URDF
    tip link: the fingertip centre at ``tip_origin.position`` (m, link frame), the axes of
    ``C_f`` the columns of ``tip_origin.rotation`` (the identity: the link frame is ``C_f``).
    """

    name: str
    base: Transform
    joints: tuple[JointDef, ...]
    tip_origin: Transform
    tip_radius: float
    span: SourceSpan | None = None


class HandDef(Struct, frozen=True):
    """A hand: fingers as branches from ``C_h``.

    ``urdf``: when the hand comes from a URDF file (absolute path), ``fingers`` still lists
    each finger with its ``tip_radius`` and its fingertip frame's place in the tip link
    (``tip_origin``); ``urdf_tip_frames`` names each finger's tip link in that URDF, in finger
    order, and ``joints`` may be empty (the kinematic core reads them from the URDF).
    ``urdf_root`` is the URDF's root link frame in ``C_h`` (the identity: the root link is the
    hand frame); ``urdf_torque`` maps URDF joint names to the torque limits ``[lo, hi]`` N·m
    that replace the URDF's ``effort`` (``[-effort, effort]``) for those joints.
    ``sources`` says where each part of a URDF hand came from, as the plan's ``hand.sources``
    (:mod:`dexlang.semantics.definitions`, ``docs/plan-format.md``); empty for other hands.
    """

    name: str
    fingers: tuple[FingerDef, ...]
    urdf: str | None = None
    urdf_tip_frames: tuple[str, ...] = ()
    sensors: tuple[str, ...] = ("object_wrench", "contact_force", "joint_torque", "object_position")
    span: SourceSpan | None = None
    urdf_root: Transform = field(default_factory=Transform.identity)
    urdf_torque: dict[str, tuple[float, float]] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)

    def finger_index(self, name: str) -> int:
        return [f.name for f in self.fingers].index(name)


class ShapeKind(str, Enum):
    SPHERE = "sphere"
    CYLINDER = "cylinder"
    BOX = "box"
    ELLIPSOID = "ellipsoid"


class ObjectDef(Struct, frozen=True):
    """The manipulated object.

    Dimensions by shape: sphere ``radius``; cylinder ``radius`` and ``length`` (axis = object
    z, centred on the origin); box ``half_extents`` (3,); ellipsoid ``half_extents`` (semi-axes).
    ``pose``: the object frame in the hand frame at the start of the program.
    """

    name: str
    shape: ShapeKind
    mass: float
    com: np.ndarray
    pose: Transform
    radius: float | None = None
    length: float | None = None
    half_extents: np.ndarray | None = None
    span: SourceSpan | None = None


class TablePlane(Struct, frozen=True):
    """A table: the half space below the plane through ``point`` with unit upward ``normal``."""

    name: str
    point: np.ndarray
    normal: np.ndarray
    stiffness: float  # N/m, contact stiffness of the surface
    mu: float
    span: SourceSpan | None = None


class HoleBlock(Struct, frozen=True):
    """A block with a chamfered cylindrical hole.

    ``pose``: the hole frame in the hand frame; its origin is the centre of the hole's mouth on
    the block's top face, its z axis the hole axis pointing out of the hole.  ``chamfer_width``
    is the radial width of the chamfer, ``chamfer_angle`` its angle from the hole axis.
    ``size``: block half extents (m) for display and collision.  ``error``: where the real hole
    lies against this declared one, as the error a peg aimed at the declared hole arrives with
    (name -> value: ``x``, ``z`` (m), ``phi_y`` (rad), hole frame; empty: exactly as declared);
    the world holds the hole displaced by ``-x`` along its x axis and ``-z`` along its axis and
    tilted by ``-phi_y`` about its y axis through its mouth.
    """

    name: str
    pose: Transform
    diameter: float
    depth: float
    chamfer_width: float
    chamfer_angle: float
    size: np.ndarray
    stiffness: float
    mu: float
    span: SourceSpan | None = None
    error: dict[str, float] = field(default_factory=dict)


EnvironmentPart = TablePlane | HoleBlock


class ContactDef(Struct, frozen=True):
    """A pre-selected contact (report sec. 3, 4.1).

    ``surface``: which analytic surface of the object: ``"sphere"``, ``"side"``, ``"top"``,
    ``"bottom"`` (cylinder), ``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``, ``"+z"``, ``"-z"`` (box
    faces), ``"ellipsoid"``.  ``params``: the surface's own parameters ``xi`` as the user wrote
    them, converted to SI (sphere and ellipsoid: longitude, latitude rad; cylinder side: angle
    rad, height m; caps and box faces: two in-plane coordinates m).

    ``ranges``: when the program gives a parameter as a range (``side([60, 120] deg, 5 mm)``),
    ``[lo, hi]`` per parameter (a fixed one as ``[v, v]``), SI; the grasp planner
    (:mod:`dexlang.grasps`) chooses the contact inside them, and until it has, ``params`` is
    the ranges' middle (the *nominal* contact, which a plan of the program as compiled uses).
    ``None`` for a contact given exactly.
    """

    finger: str
    surface: str
    params: tuple[float, float]
    model: str  # a registered contact model (dexlang.contacts)
    mu: float
    mu_n: float
    f_max: float
    span: SourceSpan | None = None
    ranges: tuple[tuple[float, float], tuple[float, float]] | None = None


class GraspDef(Struct, frozen=True):
    name: str
    contacts: tuple[ContactDef, ...]
    span: SourceSpan | None = None

    @property
    def ranged(self) -> bool:
        """Whether some contact of the grasp is given by ranges (the planner chooses it)."""
        return any(c.ranges is not None for c in self.contacts)


#: A time law's profile (:class:`TimeLaw`), a motion's kind and the frame of its axis
#: (:class:`MotionSpec`): the grammar's words.
Profile = Literal["linear", "trapezoidal", "quintic"]
MotionKind = Literal["translate", "rotate", "screw"]
MotionFrame = Literal["hand", "object"]


class TimeLaw(Struct, frozen=True):
    """How progress ``sigma(t)`` in [0, 1] runs over ``duration`` s.

    ``profile``: ``linear`` (constant speed), ``trapezoidal`` (``accel_fraction`` of the time
    accelerating and the same decelerating), ``quintic`` (zero velocity and acceleration at both
    ends).  ``dt``: the sampling step in s.
    """

    duration: float
    profile: Profile
    dt: float
    accel_fraction: float = 0.25


class MotionSpec(Struct, frozen=True):
    """A screw motion (report sec. 3.1): rotation by ``angle`` about the axis through ``point``
    with unit ``direction``, and translation by ``distance`` along it.

    Translations have ``angle = 0``; rotations ``distance = 0``.  ``frame``: ``"object"`` (the
    report's form: axis in ``C_o`` at the move's start) or ``"hand"`` (axis in ``C_h``).
    """

    kind: MotionKind
    frame: MotionFrame
    point: np.ndarray
    direction: np.ndarray
    angle: float
    distance: float
    time_law: TimeLaw


class Trajectory(Struct, frozen=True):
    """A sampled object trajectory in the hand frame.

    ``times`` (N,) s from the move's start; ``positions`` (N, 3) ``h r_o,h``; ``rotations``
    (N, 3, 3) ``A_o,h``; ``twists`` (N, 6) the object's (v, w): linear velocity of the object
    origin and angular velocity, hand frame, m/s and rad/s.
    """

    times: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    twists: np.ndarray


class ForceArea(Struct, frozen=True):
    """A 6-D box of external wrenches on the object (report sec. 5, 7): [fx fy fz mx my mz].

    ``lo``/``hi`` (6,) N and N·m, in the object frame, moments about its origin.  ``vertices``
    (2^k, 6): the box corners over its k non-degenerate axes (64 or 8 in sec. 7).
    ``hull_equations``: the convex hull's facets (A x + b <= 0 rows as scipy returns them) in
    the subspace of the non-degenerate axes when k >= 2, else ``None``.
    """

    lo: np.ndarray
    hi: np.ndarray
    vertices: np.ndarray
    hull_equations: np.ndarray | None
    axes: tuple[int, ...]


class SpectrumRef(Struct, frozen=True):
    """``spectrum(...)`` in a force spec: the insertion simulator's reaction spectrum.

    ``hole``: the environment part; ``tolerances``: name -> [lo, hi] in SI, names among
    ``x y z`` (m) and ``phi_x phi_y phi_z`` (rad), hole frame; ``runs``: how many runs.
    """

    hole: str
    tolerances: dict[str, tuple[float, float]]
    runs: int
    span: SourceSpan | None = None


class ForceSpec(Struct, frozen=True):
    """The sum of a constant wrench (e.g. the weight), a force area and a spectrum reference.

    ``constant`` (6,): external wrench in the object frame at the move's start (the weight
    ``m g`` is rotated into the object frame by the runtime at each step when ``weight``).
    """

    constant: np.ndarray
    weight: bool
    area: ForceArea | None
    spectrum: SpectrumRef | None


class SensorRef(Struct, frozen=True):
    """One sensor reading: a field of a declared sensor kind (:mod:`dexlang.sensors`), e.g.
    ``kind = "contact_force"``, ``field = "normal"``, ``finger = "f1"``; ``joint`` counts from 0."""

    kind: str
    field: str
    finger: str | None = None
    joint: int | None = None
    span: SourceSpan | None = None


class Comparison(Struct, frozen=True):
    sensor: SensorRef
    op: Literal["<", "<=", ">", ">="]
    threshold: float
    text: str  # the condition as the user wrote it, for messages
    span: SourceSpan | None = None


class BoolOp(Struct, frozen=True):
    op: Literal["and", "or"]
    operands: tuple[SensorExpr, ...]


SensorExpr = Comparison | BoolOp


def condition_text(expr: SensorExpr) -> str:
    """A sensor condition as the user wrote it, nested ``and``/``or`` in parentheses."""
    if isinstance(expr, Comparison):
        return expr.text
    return f" {expr.op} ".join(
        f"({condition_text(e)})" if isinstance(e, BoolOp) else condition_text(e) for e in expr.operands
    )


class SensorSpec(Struct, frozen=True):
    """A guard: its condition, an optional ``timeout`` (s, from the move's start), and whether a
    guard that never holds (or times out) is accepted (``else continue``) instead of an error."""

    condition: SensorExpr
    timeout: float | None
    accept_miss: bool = False


class StiffnessSpec(Struct, frozen=True):
    """The compliance law of a COMPLIANT_MOVE.

    ``diagonal`` (6,): translational N/m (x, y, z) and rotational N·m/rad (about x, y, z),
    in the object frame at ``center`` (the compliance centre, object frame, m).  ``lateral`` and
    ``angular`` are the Whitney model's K_x and K_theta: with only the diagonal given, its
    translation along x and its rotation about y (the insertion simulator's plane is the hole's
    x-z plane, its tilt about y).
    """

    lateral: float
    angular: float
    center: np.ndarray
    diagonal: np.ndarray


class MoveKind(str, Enum):
    FREE = "FREE_MOVE"
    GUARDED = "GUARDED_MOVE"
    COMPLIANT = "COMPLIANT_MOVE"


class FreeSpec(Struct, frozen=True):
    """FREE_MOVE (report sec. 2): unconstrained, nothing beyond the motion and force specs."""


class GuardedSpec(Struct, frozen=True):
    """GUARDED_MOVE: the motion under the supervision of ``sensor``."""

    sensor: SensorSpec


class CompliantSpec(Struct, frozen=True):
    """COMPLIANT_MOVE: the motion follows the ``stiffness`` law, into ``hole`` when given."""

    stiffness: StiffnessSpec
    hole: str | None = None


#: What a move of each kind needs besides its motion and force specs.
MoveSpec = FreeSpec | GuardedSpec | CompliantSpec


class Move(Struct, frozen=True):
    """One move after task expansion; ``spec`` holds what its kind needs.

    ``trajectory``: the nominal sampled trajectory, anchored at the nominal pose that the
    previous moves end in (the runtime re-anchors it when a guarded move stops early).
    ``call_stack``: the task calls that led here, outermost first, e.g. ``("main", "insert")``.
    ``grasp_choice``: after ``grasp best of A, B`` the grasps the planner chooses from, as
    written (``grasp`` is the first of them until :mod:`dexlang.grasps` has chosen); empty
    after a plain ``grasp NAME``.
    """

    index: int
    kind: MoveKind
    motion: MotionSpec
    trajectory: Trajectory
    force: ForceSpec
    grasp: str
    spec: MoveSpec
    call_stack: tuple[str, ...] = ()
    span: SourceSpan | None = None
    grasp_choice: tuple[str, ...] = ()


class Program(Struct, frozen=True):
    """A whole checked and compiled program."""

    file: str
    hand: HandDef
    object: ObjectDef
    environment: tuple[EnvironmentPart, ...]
    grasps: dict[str, GraspDef]
    moves: tuple[Move, ...]
    #: the text of every source file (file -> text), for messages with a caret; not part of the IR's JSON
    sources: dict[str, str] = field(default_factory=dict)

    def grasp_of(self, move: Move) -> GraspDef:
        return self.grasps[move.grasp]

    @property
    def grasp_open(self) -> bool:
        """Whether the grasp planner has something to choose: a ``grasp best of`` or a used
        grasp with contact ranges.  Planned as compiled, such a program takes its nominal
        grasp (the first of each choice, the middle of each range)."""
        return any(
            len(m.grasp_choice) > 1 or any(self.grasps[g].ranged for g in (m.grasp_choice or (m.grasp,)))
            for m in self.moves
        )

    def source_line(self, file: str, line: int) -> str | None:
        """The text of line ``line`` (from 1) of a source file, None when it is not at hand
        (lines as :func:`dexlang.source.line_text` counts them).  A span's file that is a
        :class:`~dexlang.source.SourceName` holds its own text, which is used first: several
        texts share one name (every REPL entry is ``<repl>``), ``sources`` keeps one per name."""
        text = text_of(file)
        if text is None:
            text = self.sources.get(file)
        return None if text is None else line_text(text, line)

    def to_json(self) -> dict[str, Any]:
        """The compiled form as plain JSON data (format ``dexlang.compiled/1``)."""
        data = to_jsonable(self)
        data.pop("sources")
        data["format"] = "dexlang.compiled/1"
        data["units"] = "SI"
        return data


def to_jsonable(value: Any) -> Any:
    """Convert IR values (structs, arrays, enums, tuples, dicts) to plain JSON data."""
    if isinstance(value, Struct):
        return {name: to_jsonable(getattr(value, name)) for name in value.__struct_fields__}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    return value
