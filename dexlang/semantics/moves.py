"""Checking one move: its motion, force, sensor and stiffness specs (report sec. 2, 3.1, 5, 7)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal, cast

import numpy as np

from dexlang.compiled.ir import (
    BoolOp,
    Comparison,
    CompliantSpec,
    FreeSpec,
    GuardedSpec,
    HoleBlock,
    MotionFrame,
    MotionKind,
    MoveKind,
    MoveSpec,
    SensorExpr,
    SensorRef,
    SensorSpec,
    SpectrumRef,
    StiffnessSpec,
)
from dexlang.dimensions import (
    ANGLE,
    ANGULAR_SPEED,
    ANGULAR_STIFFNESS,
    DIMENSIONLESS,
    FORCE,
    LENGTH,
    LINEAR_SPEED,
    LINEAR_STIFFNESS,
    MOMENT,
    TIME,
    Dim,
    dim_name,
)
from dexlang.limits import MAX_SPECTRUM_RUNS
from dexlang.motion.timelaw import duration_for_speed
from dexlang.semantics.evaluate import did_you_mean
from dexlang.semantics.model import Definitions, Diagnostics, ForcePlan, MotionPlan, MovePlan
from dexlang.semantics.units import Quantity
from dexlang.semantics.values import Values, fmt
from dexlang.sensors import fields_of, heads, sensor_field
from dexlang.syntax import ast

__all__ = ["MoveReader", "WRENCH_AXES", "POSE_AXES", "SENSOR_FIELDS", "DEFAULT_DT", "DEFAULT_PROFILE"]

ComparisonOp = Literal["<", "<=", ">", ">="]  # the grammar's comparison operators
BoolOpName = Literal["and", "or"]

#: Names of the 6 wrench components (force area boxes, object sensor).
WRENCH_AXES = ("fx", "fy", "fz", "mx", "my", "mz")
#: Names of the 6 pose error components (spectrum tolerances, insertion errors).
POSE_AXES = ("x", "y", "z", "phi_x", "phi_y", "phi_z")
#: The sampling step when a move gives none (s).
DEFAULT_DT = 0.01
#: The time-law profile when a move gives none.
DEFAULT_PROFILE = "quintic"
#: The number of simulator runs of a spectrum when ``runs`` is not given.
DEFAULT_RUNS = 27

#: The dimension of each sensor field's physical quantity (:mod:`dexlang.sensors`).
_QUANTITY_DIMS: dict[str, Dim] = {"force": FORCE, "moment": MOMENT, "length": LENGTH}

#: Sensor fields per language head (``object``, ``finger``, ``joint``): field -> (sensor kind,
#: field, dimension), a view of the declarations in :mod:`dexlang.sensors` for tools (completion).
SENSOR_FIELDS: dict[str, dict[str, tuple[str, str, Dim]]] = {
    head: {name: (kind.name, name, _QUANTITY_DIMS[f.quantity]) for name, (kind, f) in fields_of(head).items()}
    for head in heads()
}

_NEEDS = {
    "FREE_MOVE": (False, False),
    "GUARDED_MOVE": (True, False),
    "COMPLIANT_MOVE": (False, True),
}


def _pose_dim(name: str) -> Dim:
    return LENGTH if name in ("x", "y", "z") else ANGLE


class MoveReader:
    """Reads a :class:`~dexlang.syntax.ast.MoveAst` into a :class:`MovePlan`."""

    def __init__(self, diag: Diagnostics, defs: Definitions) -> None:
        self.diag = diag
        self.defs = defs
        self.v = Values(diag)

    def move(
        self, node: ast.MoveAst, scope: Mapping[str, Quantity], grasp: str, call_stack: tuple[str, ...]
    ) -> MovePlan | None:
        """The checked move, or None when it has errors (they are reported)."""
        kind = node.kind.name
        needs_sensor, needs_stiffness = _NEEDS[kind]
        ok = self._spec_shape(node, kind, needs_sensor, needs_stiffness)
        motion = self.motion(node.motion, scope)
        force = self.force(node.force, scope)
        sensor = self.sensor(node.sensor, scope, motion, grasp) if node.sensor is not None else None
        stiffness, hole = (
            self.stiffness(node.stiffness, scope) if node.stiffness is not None else (None, None)
        )
        if (
            not ok
            or motion is None
            or force is None
            or (node.sensor is not None and sensor is None)
            or (node.stiffness is not None and stiffness is None)
        ):
            return None
        spec: MoveSpec = FreeSpec()
        if sensor is not None:
            spec = GuardedSpec(sensor)
        elif stiffness is not None:
            spec = CompliantSpec(stiffness, hole)
        return MovePlan(MoveKind(kind), motion, force, grasp, spec, call_stack, node.span)

    def _spec_shape(self, node: ast.MoveAst, kind: str, needs_sensor: bool, needs_stiffness: bool) -> bool:
        ok = True
        if needs_sensor and node.sensor is None:
            self.diag.error(
                "a GUARDED_MOVE needs a sensor spec",
                node.kind.span,
                "end it with e.g. 'until object.fz > 200 mN timeout 3 s'",
            )
            ok = False
        if needs_stiffness and node.stiffness is None:
            self.diag.error(
                "a COMPLIANT_MOVE needs a stiffness spec",
                node.kind.span,
                "end it with e.g. 'stiffness lateral 0.5 N/mm angular 200 N*mm/rad'",
            )
            ok = False
        if node.sensor is not None and not needs_sensor:
            self.diag.error(
                f"a {kind} takes no sensor spec ('until ...')",
                node.sensor.span,
                "only GUARDED_MOVE stops on a sensor condition",
            )
            ok = False
        if node.stiffness is not None and not needs_stiffness:
            self.diag.error(
                f"a {kind} takes no stiffness spec",
                node.stiffness.span,
                "only COMPLIANT_MOVE has a stiffness spec",
            )
            ok = False
        return ok

    # ------------------------------------------------------------------ motion
    def motion(self, node: ast.MotionAst, scope: Mapping[str, Quantity]) -> MotionPlan | None:
        """The checked motion spec."""
        geometry = self._geometry(node, scope)
        law = self._time_law(node, scope, geometry)
        if geometry is None or law is None:
            return None
        point, direction, angle, distance = geometry
        # the kind and the frame are the grammar's words (translate|rotate|screw, in hand|object)
        kind = cast(MotionKind, node.kind)
        frame = cast(MotionFrame, node.frame.name if node.frame is not None else "hand")
        return MotionPlan(kind, frame, point, direction, angle, distance, **law)

    def _geometry(self, node: ast.MotionAst, scope: Mapping[str, Quantity]) -> tuple | None:
        point: np.ndarray | None = np.zeros(3)
        if node.through is not None:
            point = self.v.vector(node.through, scope, LENGTH, "the point the axis passes through")
            if point is None:
                return None
        if node.kind == "translate":
            assert node.vector is not None  # the grammar's translate has one
            vec = self.v.vector(node.vector, scope, LENGTH, "the translation", nonzero=True)
            if vec is None:
                return None
            norm = float(np.linalg.norm(vec))
            return point, vec / norm if norm > 0 else np.array([0.0, 0.0, 1.0]), 0.0, norm
        assert node.axis is not None and node.angle is not None  # rotate and screw have both
        direction = self.v.vector(node.axis, scope, DIMENSIONLESS, "the axis", unit=True)
        angle = self.v.scalar(node.angle, scope, ANGLE, "the angle", signed_amount=True)
        distance: float | None = 0.0
        if node.kind == "screw":
            assert node.distance is not None
            distance = self.v.scalar(node.distance, scope, LENGTH, "the screw distance", signed_amount=True)
        if direction is None or angle is None or distance is None:
            return None
        if angle == 0 and distance == 0:
            self.diag.error(
                "this motion does not move the object (angle and distance are 0)", node.angle.span
            )
            return None
        return point, direction, angle, distance

    def _time_law(
        self, node: ast.MotionAst, scope: Mapping[str, Quantity], geometry: tuple | None
    ) -> dict | None:
        law = node.time_law
        out: dict = {
            "duration": None,
            "linear_speed": None,
            "angular_speed": None,
            "profile": law.profile.name if law.profile else DEFAULT_PROFILE,
            "dt": None,
            "linear_step": None,
            "angular_step": None,
        }
        ok = True
        if law.duration is not None:
            out["duration"] = self.v.scalar(law.duration, scope, TIME, "the duration", positive=True)
            ok = out["duration"] is not None
        else:
            ok = self._by_dim(
                law.speeds,
                scope,
                {LINEAR_SPEED: "linear_speed", ANGULAR_SPEED: "angular_speed"},
                out,
                "speed",
            )
        ok = (
            self._by_dim(
                law.steps, scope, {TIME: "dt", LENGTH: "linear_step", ANGLE: "angular_step"}, out, "step"
            )
            and ok
        )
        if not ok or geometry is None:
            return None
        if law.duration is None and not self._speeds_cover(law, geometry, out):
            return None
        if out["dt"] is None and out["linear_step"] is None and out["angular_step"] is None:
            out["dt"] = DEFAULT_DT  # a move shorter than this default is one step (the compiler clamps it)
            return out
        duration, dt = out["duration"], out["dt"]
        if duration is not None and dt is not None and dt > duration:
            self.diag.error(
                f"the step {fmt(dt, TIME)} is longer than the move ({fmt(duration, TIME)})", law.steps[0].span
            )
            return None
        return out

    def _by_dim(
        self,
        exprs: tuple[ast.Expr, ...],
        scope: Mapping[str, Quantity],
        slots: dict[Dim, str],
        out: dict,
        what: str,
    ) -> bool:
        """Assign each value to the slot of its dimension (``at 5 mm/s, 20 deg/s``)."""
        ok = True
        for expr in exprs:
            q = self.v.eval(expr, scope)
            if q is None:
                ok = False
                continue
            if q.known and q.dim not in slots:
                wanted = " or ".join(dim_name(d) for d in slots)
                self.diag.error(f"a {what} must be {wanted}, not {q.describe()}", expr.span)
                ok = False
                continue
            if not q.known:
                continue
            slot = slots[q.dimension]
            if out[slot] is not None:
                self.diag.error(f"{dim_name(q.dim)} is given twice for the {what}", expr.span)
                ok = False
                continue
            value = self.v.scalar(expr, scope, q.dimension, f"the {what}", positive=True)
            ok = ok and value is not None
            out[slot] = value
        return ok

    def _speeds_cover(self, law: ast.TimeLawAst, geometry: tuple, out: dict) -> bool:
        _, _, angle, distance = geometry
        moves_linear = distance != 0
        moves_angular = angle != 0
        has_linear = out["linear_speed"] is not None
        has_angular = out["angular_speed"] is not None
        if (moves_linear and has_linear) or (moves_angular and has_angular):
            return True
        if not law.speeds or any(np.isnan(v) for v in (angle, distance)):
            return True
        need = "a linear speed (mm/s)" if moves_linear else "an angular speed (deg/s)"
        self.diag.error(f"this motion needs {need}", law.speeds[0].span, "or give a duration with 'over 2 s'")
        return False

    # ------------------------------------------------------------------ forces
    def force(self, node: ast.ForceSpecAst, scope: Mapping[str, Quantity]) -> ForcePlan | None:
        """The checked force spec (a sum of terms)."""
        constant = np.zeros(6)
        weight = False
        box: tuple[np.ndarray, np.ndarray] | None = None
        spectrum: SpectrumRef | None = None
        ok = True
        for term in node.terms:
            if term.kind == "weight":
                if weight:
                    self.diag.error("the weight is counted twice", term.span)
                    ok = False
                weight = True
            elif term.kind == "box":
                area = self.force_box(term, scope)
                ok = ok and area is not None
                if area is not None:
                    box = area if box is None else (box[0] + area[0], box[1] + area[1])
            elif term.kind == "spectrum":
                if spectrum is not None:
                    self.diag.error("a force spec takes at most one spectrum", term.span)
                    ok = False
                spectrum = self.spectrum(term, scope)
                ok = ok and spectrum is not None
            elif term.kind == "wrench":
                w = self.wrench(term, scope)
                ok = ok and w is not None
                if w is not None:
                    constant = constant + w
        if not ok:
            return None
        return ForcePlan(constant, weight, box, spectrum)

    def _entries(
        self, entries: tuple[ast.Entry, ...], names: tuple[str, ...], what: str
    ) -> dict[str, ast.Entry] | None:
        found: dict[str, ast.Entry] = {}
        ok = True
        for entry in entries:
            name = entry.name.name
            if name not in names:
                hint = did_you_mean(name, names) or f"components are {', '.join(names)}"
                self.diag.error(f"{what} has no component '{name}'", entry.name.span, hint)
                ok = False
            elif name in found:
                self.diag.error(f"'{name}' is given twice", entry.name.span)
                ok = False
            else:
                found[name] = entry
        return found if ok else None

    def force_box(
        self, term: ast.ForceTerm, scope: Mapping[str, Quantity]
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """A box term as (lo, hi) 6-vectors."""
        found = self._entries(term.entries, WRENCH_AXES, "a force box")
        if found is None:
            return None
        lo, hi = np.zeros(6), np.zeros(6)
        ok = True
        for i, name in enumerate(WRENCH_AXES):
            if name not in found:
                continue
            dim = FORCE if i < 3 else MOMENT
            iv = self.v.interval(found[name].value, scope, dim, name, allow_scalar=True)
            if iv is None:
                ok = False
                continue
            lo[i], hi[i] = iv
        return (lo, hi) if ok else None

    def spectrum(self, term: ast.ForceTerm, scope: Mapping[str, Quantity]) -> SpectrumRef | None:
        """A ``spectrum(HOLE, ...)`` term."""
        assert term.hole is not None  # the grammar's spectrum names its hole
        hole_ok = self._hole(term.hole)
        runs_entries = [e for e in term.entries if e.name.name == "runs"]
        tol_entries = tuple(e for e in term.entries if e.name.name != "runs")
        found = self._entries(tol_entries, POSE_AXES, "a spectrum")
        runs = DEFAULT_RUNS
        ok = hole_ok and found is not None
        if len(runs_entries) > 1:
            self.diag.error("'runs' is given twice", runs_entries[1].name.span)
            ok = False
        elif runs_entries:
            value = self.v.integer(runs_entries[0].value, scope, "runs")
            if value is not None and value > MAX_SPECTRUM_RUNS:
                self.diag.error(
                    f"a spectrum may ask for {MAX_SPECTRUM_RUNS:,} simulator runs, not {value:,}",
                    runs_entries[0].value.span,
                    "the corners of the tolerance box and a few hundred inner points are usually enough",
                )
                value = None
            ok = ok and value is not None
            runs = value or runs
        tolerances: dict[str, tuple[float, float]] = {}
        for name, entry in (found or {}).items():
            iv = self.v.interval(
                entry.value, scope, _pose_dim(name), f"the tolerance {name}", allow_scalar=True
            )
            ok = ok and iv is not None
            if iv is not None:
                tolerances[name] = iv
        if not ok:
            return None
        return SpectrumRef(term.hole.name, tolerances, runs, span=term.span)

    def _hole(self, ident: ast.Ident) -> bool:
        part = self.defs.environment.get(ident.name)
        if isinstance(part, HoleBlock):
            return True
        if part is not None:
            self.diag.error(f"'{ident.name}' is a table, not a hole", ident.span)
            return False
        if self.defs.where.get(ident.name, ("",))[0] == "hole":
            return False
        holes = [n for n, p in self.defs.environment.items() if isinstance(p, HoleBlock)]
        hint = did_you_mean(ident.name, holes) or (
            f"holes: {', '.join(holes)}" if holes else "define one in 'environment { hole ... }'"
        )
        self.diag.error(f"unknown hole '{ident.name}'", ident.span, hint)
        return False

    def wrench(self, term: ast.ForceTerm, scope: Mapping[str, Quantity]) -> np.ndarray | None:
        """A ``wrench(F[, M])`` term as a 6-vector."""
        force = self.v.vector(term.values[0], scope, FORCE, "the wrench's force")
        moment: np.ndarray | None = np.zeros(3)
        if len(term.values) > 1:
            moment = self.v.vector(term.values[1], scope, MOMENT, "the wrench's moment")
        if force is None or moment is None:
            return None
        return np.concatenate([force, moment])

    # ------------------------------------------------------------------ sensors
    def sensor(
        self, node: ast.SensorSpecAst, scope: Mapping[str, Quantity], motion: MotionPlan | None, grasp: str
    ) -> SensorSpec | None:
        """The checked sensor spec: its condition can hold with the grasp's contacts, and its
        timeout falls within the motion (a timeout after the motion's end could never fire)."""
        condition = self.condition(node.condition, scope, grasp)
        timeout = None
        if node.timeout is not None:
            timeout = self.v.scalar(node.timeout, scope, TIME, "the timeout", positive=True)
            if timeout is None:
                return None
            duration = _duration(motion)
            if duration is not None and timeout > duration * (1 + 1e-12):
                self.diag.error(
                    f"the timeout {fmt(timeout, TIME)} is longer than the motion ({fmt(duration, TIME)}): "
                    "it could never fire",
                    node.timeout.span,
                    f"give a timeout of at most {fmt(duration, TIME)}, or drop it (the guard is checked "
                    "until the motion ends)",
                )
                return None
        return None if condition is None else SensorSpec(condition, timeout, node.accept_miss is not None)

    def condition(self, node: ast.Cond, scope: Mapping[str, Quantity], grasp: str) -> SensorExpr | None:
        """A condition tree with typed comparisons."""
        if isinstance(node, ast.CondAst):
            parts = [self.condition(c, scope, grasp) for c in node.operands]
            checked = [p for p in parts if p is not None]
            if len(checked) != len(parts):
                return None
            return BoolOp(cast(BoolOpName, node.op), tuple(checked))
        ref, dim = self.sensor_ref(node.sensor, scope)
        threshold = (
            self.v.scalar(node.threshold, scope, dim, f"the threshold of {node.sensor.field.name}")
            if dim is not None
            else None
        )
        if ref is None or threshold is None:
            return None
        if not self._can_hold(ref, node, threshold, grasp):
            return None
        return Comparison(
            ref, cast(ComparisonOp, node.op), threshold, self.diag.text(node.span), span=node.span
        )

    def _can_hold(self, ref: SensorRef, node: ast.CompareAst, threshold: float, grasp: str) -> bool:
        """A comparison that the sensor can never satisfy with this grasp is an error: a contact
        force above what its cone admits at ``fmax``, a torque beyond the joint's limit."""
        _, field = sensor_field(node.sensor.kind, ref.field) or (None, None)
        if field is None or field.range is None:
            return True
        grasp_def = self.defs.grasps.get(grasp)
        contact = next((c for c in grasp_def.contacts if c.finger == ref.finger), None) if grasp_def else None
        limits = None
        hand = self.defs.hand
        if ref.joint is not None and hand is not None and ref.finger in [f.name for f in hand.fingers]:
            joints = hand.fingers[hand.finger_index(ref.finger)].joints
            limits = joints[ref.joint].torque_limits if ref.joint < len(joints) else None
        bounds = field.range(contact, limits)
        if bounds is None:
            return True
        lo, hi = bounds
        never = (node.op == ">" and threshold >= hi) or (node.op == ">=" and threshold > hi)
        never |= (node.op == "<" and threshold <= lo) or (node.op == "<=" and threshold < lo)
        if never:
            dim = _QUANTITY_DIMS[field.quantity]
            if ref.joint is not None:
                source = f"joint {ref.joint + 1} of finger '{ref.finger}'"
            elif contact is not None:
                source = f"contact '{ref.finger}' ({contact.model}, fmax {fmt(contact.f_max, FORCE)})"
            else:
                source = f"finger '{ref.finger}'"
            self.diag.error(
                f"this guard can never hold: {node.sensor.kind}.{ref.field} of {source} stays within "
                f"[{fmt(lo, dim)}, {fmt(hi, dim)}]",
                node.span,
                "lower the threshold, or raise the limit it is above",
            )
            return False
        return True

    def sensor_ref(
        self, node: ast.SensorAst, scope: Mapping[str, Quantity]
    ) -> tuple[SensorRef | None, Dim | None]:
        """The sensor a comparison reads and the dimension of its value."""
        field = node.field.name
        found = sensor_field(node.kind, field)
        if found is None:
            fields = fields_of(node.kind)
            hint = did_you_mean(field, fields) or f"fields: {', '.join(fields)}"
            self.diag.error(f"{node.kind} sensors have no field '{field}'", node.field.span, hint)
            return None, None
        kind, declared = found
        dim = _QUANTITY_DIMS[declared.quantity]
        hand = self.defs.hand
        ok = True
        if hand is not None and kind.name not in hand.sensors:
            self.diag.error(
                f"hand '{hand.name}' cannot measure {kind.name.replace('_', ' ')}",
                node.span,
                f"it has sensors: {', '.join(hand.sensors)}",
            )
            ok = False
        finger = node.finger.name if node.finger is not None else None
        if finger is not None and hand is not None:
            names = [f.name for f in hand.fingers]
            if finger not in names:
                hint = did_you_mean(finger, names) or f"fingers: {', '.join(names)}"
                assert node.finger is not None
                self.diag.error(f"hand '{hand.name}' has no finger '{finger}'", node.finger.span, hint)
                ok = False
        joint = None
        if node.joint is not None:
            joint = self._joint_index(node, scope, finger)
            ok = ok and joint is not None
        ref = SensorRef(kind.name, field, finger, joint, span=node.span) if ok else None
        return ref, dim

    def _joint_index(
        self, node: ast.SensorAst, scope: Mapping[str, Quantity], finger: str | None
    ) -> int | None:
        assert node.joint is not None  # called for joint(F, N) only
        number = self.v.integer(node.joint, scope, "the joint number (1 = nearest the base)")
        if number is None:
            return None
        hand = self.defs.hand
        if hand is not None and finger in [f.name for f in hand.fingers]:
            joints = hand.fingers[hand.finger_index(finger)].joints
            if joints and number > len(joints):
                self.diag.error(
                    f"finger '{finger}' has {len(joints)} joints, not {number}",
                    node.joint.span,
                    "joints count from 1 at the finger base",
                )
                return None
        return number - 1

    # ------------------------------------------------------------------ stiffness
    def stiffness(
        self, node: ast.StiffnessSpecAst, scope: Mapping[str, Quantity]
    ) -> tuple[StiffnessSpec | None, str | None]:
        """The stiffness spec and the hole moved into."""
        items: dict[str, ast.StiffItem] = {}
        for item in node.items:
            if item.key.name in items:
                self.diag.error(f"'{item.key.name}' is given twice", item.key.span)
                return None, None
            items[item.key.name] = item
        lateral = self._stiff_scalar(items.get("lateral"), scope, LINEAR_STIFFNESS)
        angular = self._stiff_scalar(items.get("angular"), scope, ANGULAR_STIFFNESS)
        center: np.ndarray | None = np.zeros(3)
        if "center" in items:
            center = self._one_vector(items["center"], scope, LENGTH, "the compliance center")
        diagonal = self._diagonal(items.get("diagonal"), scope)
        hole = None if node.into is None else self.into(node.into)
        failed = any(
            k in items and v is None
            for k, v in (
                ("lateral", lateral),
                ("angular", angular),
                ("center", center),
                ("diagonal", diagonal),
            )
        )
        if failed or center is None or (node.into is not None and hole is None):
            return None, None
        return self._stiffness_spec(node, lateral, angular, center, diagonal), hole

    def _stiffness_spec(
        self,
        node: ast.StiffnessSpecAst,
        lateral: float | None,
        angular: float | None,
        center: np.ndarray,
        diagonal: np.ndarray | None,
    ) -> StiffnessSpec | None:
        if diagonal is None:
            if lateral is None or angular is None:
                self.diag.error(
                    "a stiffness spec needs 'lateral' and 'angular', or 'diagonal'",
                    node.span,
                    "e.g. 'stiffness lateral 0.5 N/mm angular 200 N*mm/rad center (0, 0, -60) mm'",
                )
                return None
            diagonal = np.array([lateral] * 3 + [angular] * 3)
        # Whitney's K_x and K_theta: the translation along x and the tilt about y (the simulator's plane)
        lateral = diagonal[0] if lateral is None else lateral
        angular = diagonal[4] if angular is None else angular
        return StiffnessSpec(float(lateral), float(angular), center, diagonal)

    def _stiff_scalar(
        self, item: ast.StiffItem | None, scope: Mapping[str, Quantity], dim: Dim
    ) -> float | None:
        if item is None:
            return None
        if len(item.values) != 1:
            self.diag.error(f"'{item.key.name}' takes one value", item.span)
            return None
        return self.v.scalar(item.values[0], scope, dim, f"the {item.key.name} stiffness", positive=True)

    def _one_vector(
        self, item: ast.StiffItem, scope: Mapping[str, Quantity], dim: Dim, what: str
    ) -> np.ndarray | None:
        if len(item.values) != 1:
            self.diag.error(f"'{item.key.name}' takes one vector", item.span)
            return None
        return self.v.vector(item.values[0], scope, dim, what)

    def _diagonal(self, item: ast.StiffItem | None, scope: Mapping[str, Quantity]) -> np.ndarray | None:
        if item is None:
            return None
        if len(item.values) != 2:
            self.diag.error(
                "'diagonal' takes two vectors: translational and rotational",
                item.span,
                "e.g. 'diagonal (0.5, 0.5, 5) N/mm, (200, 200, 200) N*mm/rad'",
            )
            return None
        trans = self.v.vector(
            item.values[0], scope, LINEAR_STIFFNESS, "the translational diagonal", positive=True
        )
        rot = self.v.vector(
            item.values[1], scope, ANGULAR_STIFFNESS, "the rotational diagonal", positive=True
        )
        if trans is None or rot is None:
            return None
        return np.concatenate([trans, rot])

    def into(self, node: ast.IntoAst) -> str | None:
        """The hole of ``into``.  An ``error`` here is refused: where the real hole lies is a
        property of the world, declared on the hole (every move sees the same hole)."""
        ok = self._hole(node.hole)
        if node.errors:
            entries = ", ".join(self.diag.text(e.span) for e in node.errors)
            self.diag.error(
                "the hole's error belongs to the hole, not to the move",
                node.errors[0].span,
                f"write it on the hole: 'hole {node.hole.name} ... error {entries}' (every move then sees "
                "the same real hole, the guarded approach too)",
            )
            return None
        return node.hole.name if ok else None


def _duration(motion: MotionPlan | None) -> float | None:
    """The motion's duration (s): given, or from its peak speeds (None when unknown)."""
    if motion is None:
        return None
    if motion.duration is not None:
        return motion.duration
    values = (motion.distance, motion.angle, motion.linear_speed, motion.angular_speed)
    if any(v is not None and np.isnan(v) for v in values):
        return None
    return duration_for_speed(
        motion.profile, motion.distance, motion.angle, motion.linear_speed, motion.angular_speed
    )
