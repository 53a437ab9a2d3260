"""The typed records of a plan, ``dexlang.plan/1`` (``docs/plan-format.md``).

A :class:`Plan` is what executing a program produced: its moves (:class:`MoveRecord`), its
steps in :class:`StepBlock` s - consecutive steps with the same grasp, stored as arrays (one
row per step), so that a plan of 100,000 steps is a few arrays rather than 100,000 objects -
and its verdict.  The runtime builds plans, :mod:`dexlang.plan.writer` writes them as JSON,
:mod:`dexlang.plan.reader` reads the JSON back into the same records; every reader (the command
line, plots, the REPL, the preview, sweeps) uses these records.

Everything is SI (m, rad, s, N, N·m, kg) and in the hand frame unless a field says otherwise.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from msgspec import Struct, field

from dexlang.compiled.ir import SensorSpec
from dexlang.errors import SourceSpan

__all__ = [
    "PLAN_FORMAT",
    "Status",
    "Event",
    "ContactInfo",
    "FingerInfo",
    "HandInfo",
    "Violation",
    "StepBlock",
    "StepView",
    "ContactView",
    "MoveRecord",
    "Verdict",
    "Plan",
]

PLAN_FORMAT = "dexlang.plan/1"

#: ``ok``: every step within every limit; ``infeasible``: the plan ran to its end but some step
#: breaks a limit (a negative margin, a wrench the grip cannot balance); ``failed``: a physics
#: error stopped it (see ``Plan.error``).
Status = Literal["ok", "infeasible", "failed"]


class Event(Struct):
    """Something that happened during a move (``kind`` as in docs/plan-format.md)."""

    kind: str
    t: float
    step: int
    message: str
    data: dict[str, Any] = field(default_factory=dict)


class ContactInfo(Struct, frozen=True):
    """A contact of a grasp: the finger, its model and parameters (SI)."""

    finger: str
    model: str
    mu: float  # 0 for models without friction
    mu_n: float  # 0 for models without torsion
    fmax: float


class FingerInfo(Struct, frozen=True):
    """A finger of the hand: name, joint names, tip radius (m), joint and torque limits."""

    name: str
    joints: tuple[str, ...]
    tip_radius: float
    joint_limits: np.ndarray  # (jno, 2) rad
    torque_limits: np.ndarray  # (jno, 2) N·m


class HandInfo(Struct, frozen=True):
    """The hand a plan was made for; ``sources`` says where each part came from (for URDF hands)."""

    name: str
    fingers: tuple[FingerInfo, ...]
    sources: dict[str, str] = field(default_factory=dict)

    @property
    def joint_slices(self) -> tuple[slice, ...]:
        """Each finger's slice of the joint vector."""
        out, start = [], 0
        for f in self.fingers:
            out.append(slice(start, start + len(f.joints)))
            start += len(f.joints)
        return tuple(out)

    @property
    def nq(self) -> int:
        return sum(len(f.joints) for f in self.fingers)


class Violation(Struct, frozen=True):
    """A constraint a step's forces break (see :class:`dexlang.forces.result.Violation`), with
    the finger named: ``excess`` beyond the limit in ``unit`` at force-area ``vertex``."""

    finger: str
    constraint: str
    excess: float
    unit: str
    vertex: int


class StepBlock(Struct):
    """Consecutive steps with the same grasp, as arrays with one row per step.

    Shapes: ``S`` steps, ``n`` contacts (``contacts``, ``contact_fingers`` the hand finger of
    each), ``F`` fingers of the hand, ``nq`` joints.  Per step: ``t`` s, ``move`` index,
    ``object_position`` (S, 3) / ``object_rotation`` (S, 3, 3) of ``C_o``; ``joints`` (S, nq) rad;
    ``fingertip_position`` (S, F, 3) / ``fingertip_rotation`` (S, F, 3, 3) of ``C_f``; per contact
    ``point``, ``normal`` (outward, of the object), ``tip_center`` (S, n, 3), ``eta``, ``xi``
    (S, n, 2), ``gamma``, ``gap`` (S, n), ``frame`` (S, n, 3, 3) the contact frame ``C_o_i``
    (columns x, y, z), ``force`` and ``force_manipulation`` (S, n, 3) N, ``torque_normal``
    (S, n) N·m; ``external_wrench`` (S, 6); ``lam`` (S, L) the internal forces (the first
    ``lam_size`` entries of a row are meaningful); ``margin``, ``feasible``; the binding
    constraint ``binding_contact``, ``binding_row``, ``binding_vertex`` (S,) and
    ``binding_name`` (S,) str; ``joint_torques`` (S, nq) N·m (fingers without contact: 0, see
    ``has_contact``); ``phase`` (S,) str or None and ``insertion`` (S, 6) ``[depth, fx, fz, my,
    tilt, lateral]`` with ``has_insertion`` (S,); ``violations`` step row -> violations.
    """

    contacts: tuple[ContactInfo, ...]
    contact_fingers: tuple[int, ...]
    lambda_basis: str
    t: np.ndarray
    move: np.ndarray
    object_position: np.ndarray
    object_rotation: np.ndarray
    joints: np.ndarray
    fingertip_position: np.ndarray
    fingertip_rotation: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    tip_center: np.ndarray
    eta: np.ndarray
    xi: np.ndarray
    gamma: np.ndarray
    gap: np.ndarray
    frame: np.ndarray
    force: np.ndarray
    force_manipulation: np.ndarray
    torque_normal: np.ndarray
    external_wrench: np.ndarray
    lam: np.ndarray
    lam_size: np.ndarray
    margin: np.ndarray
    feasible: np.ndarray
    binding_contact: np.ndarray
    binding_row: np.ndarray
    binding_vertex: np.ndarray
    binding_name: np.ndarray
    joint_torques: np.ndarray
    phase: np.ndarray
    insertion: np.ndarray
    has_insertion: np.ndarray
    violations: dict[int, tuple[Violation, ...]] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def finger_names(self) -> tuple[str, ...]:
        return tuple(c.finger for c in self.contacts)

    def has_contact(self, finger_count: int) -> np.ndarray:
        """(F,) whether each hand finger has a contact in this block."""
        out = np.zeros(finger_count, bool)
        out[list(self.contact_fingers)] = True
        return out


class ContactView(Struct, frozen=True):
    """One contact at one step (a view into a :class:`StepBlock`)."""

    finger: str
    model: str
    mu: float
    mu_n: float
    fmax: float
    point: np.ndarray
    normal: np.ndarray
    tip_center: np.ndarray
    eta: np.ndarray
    xi: np.ndarray
    gamma: float
    gap: float
    frame: np.ndarray
    force: np.ndarray
    force_manipulation: np.ndarray
    force_grasp: np.ndarray
    torque_normal: float


class StepView(Struct, frozen=True):
    """One step of a plan (a view into its :class:`StepBlock`; ``index`` counts over the plan)."""

    index: int
    t: float
    move: int
    object_position: np.ndarray
    object_rotation: np.ndarray
    joints: list[np.ndarray]  # per hand finger
    fingertip_position: np.ndarray
    fingertip_rotation: np.ndarray
    contacts: tuple[ContactView, ...]
    external_wrench: np.ndarray
    lam: np.ndarray
    lambda_basis: str
    margin: float
    feasible: bool
    binding: dict[str, Any]
    joint_torques: list[np.ndarray | None]  # per hand finger, None without contact
    phase: str | None
    insertion: dict[str, float] | None
    violations: tuple[Violation, ...]


class MoveRecord(Struct):
    """One executed move.  ``first_step``/``last_step`` index the plan's steps (``last_step <
    first_step`` for a move that failed before its first step); ``span`` its source location."""

    index: int
    kind: str
    grasp: str
    span: SourceSpan | None
    t_start: float
    t_end: float
    first_step: int
    last_step: int
    events: list[Event] = field(default_factory=list)
    least_margin: float = float("inf")
    max_abs_torque: float = 0.0
    max_gap: float = 0.0
    lambda_basis: str | None = None
    closest_joint_limit: tuple[str, int, float] | None = None
    infeasible_steps: int = 0
    worst_step: int | None = None
    advice: tuple[str, ...] = ()
    #: what the move was asked to do, as the compiled form has it: a guarded move's guard (the
    #: IR's :class:`~dexlang.compiled.ir.SensorSpec`) and the force spec's box ``{lo, hi}``
    #: (object frame, N and N·m), for readers such as the figures
    sensor: SensorSpec | None = None
    force_area: dict[str, Any] | None = None

    @property
    def line(self) -> int | None:
        return self.span.line if self.span else None

    @property
    def steps(self) -> int:
        return max(0, self.last_step - self.first_step + 1)


class Verdict(Struct, frozen=True):
    """Why a plan is infeasible: how many steps break a limit, the first and the worst of them
    (plan step indices) and the moves they belong to."""

    infeasible_steps: int
    total_steps: int
    first_step: int
    first_move: int
    worst_step: int
    worst_move: int
    worst_margin: float


class Plan(Struct):
    """A planned program: moves, steps (in blocks), and how it ended."""

    program: str
    method: str
    hand: HandInfo
    object: dict[str, Any]
    environment: list[dict[str, Any]]
    moves: list[MoveRecord] = field(default_factory=list)
    blocks: list[StepBlock] = field(default_factory=list)
    error: Any = None  # the PhysicsError that stopped the plan, or its JSON form when read back
    complete: bool = True
    manipulation_inverse: str = "weighted"
    verdict: Verdict | None = None
    #: the grasp planner's choice for a program with contact ranges or ``grasp best of``
    #: (``dexlang.grasps``): the chosen contacts and how they were chosen; None otherwise
    grasp_choice: dict[str, Any] | None = None

    @property
    def status(self) -> Status:
        if self.error is not None:
            return "failed"
        return "infeasible" if self.verdict is not None else "ok"

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def step_count(self) -> int:
        return sum(len(b) for b in self.blocks)

    @property
    def lambda_basis(self) -> str | None:
        """The internal-force basis of the plan's moves, ``"per-move"`` when they differ."""
        bases = {m.lambda_basis for m in self.moves if m.lambda_basis}
        return bases.pop() if len(bases) == 1 else ("per-move" if bases else None)

    def locate(self, step: int) -> tuple[StepBlock, int]:
        """The block holding plan step ``step`` and the row in it."""
        if step < 0:
            step += self.step_count
        start = 0
        for block in self.blocks:
            if step < start + len(block):
                return block, step - start
            start += len(block)
        raise IndexError(f"step {step} of a plan with {self.step_count} steps")

    def step(self, index: int) -> StepView:
        """Plan step ``index`` as a :class:`StepView`."""
        block, k = self.locate(index)
        return step_view(self, block, k, index if index >= 0 else index + self.step_count)

    def steps(self) -> list[StepView]:
        """Every step as a view (convenient for small plans; large ones use the blocks)."""
        return [self.step(k) for k in range(self.step_count)]

    def margins(self) -> np.ndarray:
        """(steps,) every step's margin, N."""
        return self.column("margin")

    def times(self) -> np.ndarray:
        """(steps,) every step's time, s."""
        return self.column("t")

    def error_info(self) -> dict[str, Any] | None:
        """The error that stopped the plan as the plan file has it (``{message, move, step, t,
        finger, ...}``, SI), whether the runtime built the plan (a PhysicsError) or it was read
        back (its JSON form); None for a plan that ran to its end."""
        error = self.error
        if error is None or isinstance(error, dict):
            return error
        return {"message": error.message, **error.data}

    # ------------------------------------------------------------------ columns over the blocks
    def column(self, name: str) -> np.ndarray:
        """A per-step field of the blocks (``t``, ``move``, ``margin``, ``object_position``,
        ``external_wrench``, ``phase`` ...) over the whole plan, one row per step."""
        if not self.blocks:
            return np.zeros(0)
        return np.concatenate([getattr(b, name) for b in self.blocks])

    def contact_fingers(self) -> tuple[str, ...]:
        """The fingers that touch the object at some step, in the hand's order."""
        touching = {f for b in self.blocks for f in b.finger_names}
        return tuple(f.name for f in self.hand.fingers if f.name in touching)

    def contact_column(self, finger: str, name: str) -> np.ndarray:
        """A per-contact field of ``finger`` (``force``, ``normal``, ``point``, ``frame``,
        ``force_manipulation`` ...) over the whole plan, one row per step, NaN at the steps where
        the finger has no contact."""
        parts = []
        for b in self.blocks:
            array = np.asarray(getattr(b, name), dtype=float)
            if finger in b.finger_names:
                parts.append(array[:, b.finger_names.index(finger)])
            else:
                parts.append(np.full((len(b), *array.shape[2:]), np.nan))
        return np.concatenate(parts) if parts else np.zeros(0)

    def contact_parameter(self, finger: str, name: str) -> np.ndarray:
        """(steps,) a parameter of ``finger``'s contact (``fmax``, ``mu``, ``mu_n``; SI) at each
        step, NaN where it has no contact (grasps may change fingers and parameters)."""
        parts = [
            np.full(len(b), getattr(b.contacts[b.finger_names.index(finger)], name), dtype=float)
            if finger in b.finger_names
            else np.full(len(b), np.nan)
            for b in self.blocks
        ]
        return np.concatenate(parts) if parts else np.zeros(0)

    def contact_info(self, finger: str, step: int) -> ContactInfo | None:
        """``finger``'s contact (model and parameters) at plan step ``step``, None without one."""
        block, _ = self.locate(step)
        names = block.finger_names
        return block.contacts[names.index(finger)] if finger in names else None

    def joint_torque_column(self) -> np.ndarray:
        """(steps, nq) the joint torques, N·m, NaN for the joints of fingers without contact."""
        slices = self.hand.joint_slices
        parts = []
        for b in self.blocks:
            tau = b.joint_torques.astype(float)
            for has, sl in zip(b.has_contact(len(slices)), slices, strict=True):
                if not has:
                    tau[:, sl] = np.nan
            parts.append(tau)
        return np.concatenate(parts) if parts else np.zeros((0, self.hand.nq))

    def lambda_column(self) -> np.ndarray:
        """(steps, L) the internal forces, NaN beyond each step's ``lam_size`` (see
        :attr:`StepBlock.lambda_basis`)."""
        width = max((b.lam.shape[1] for b in self.blocks), default=0)
        parts = []
        for b in self.blocks:
            lam = np.full((len(b), width), np.nan)
            valid = np.arange(b.lam.shape[1])[None, :] < b.lam_size[:, None]
            lam[:, : b.lam.shape[1]] = np.where(valid, b.lam, np.nan)
            parts.append(lam)
        return np.concatenate(parts) if parts else np.zeros((0, 0))

    def move_rows(self, move: MoveRecord) -> tuple[StepBlock, slice]:
        """The block holding ``move``'s steps and their rows in it (a move has one grasp, so
        its steps lie in one block); ``ValueError`` for a move without steps."""
        if move.steps == 0:
            raise ValueError(f"move {move.index} has no steps")
        block, first = self.locate(move.first_step)
        if first + move.steps > len(block):
            raise ValueError(f"move {move.index} spans more than one block of steps")
        return block, slice(first, first + move.steps)


def step_view(plan: Plan, block: StepBlock, k: int, index: int) -> StepView:
    """Row ``k`` of ``block`` as a :class:`StepView` (plan step ``index``)."""
    contacts = tuple(
        ContactView(
            c.finger,
            c.model,
            c.mu,
            c.mu_n,
            c.fmax,
            block.point[k, i],
            block.normal[k, i],
            block.tip_center[k, i],
            block.eta[k, i],
            block.xi[k, i],
            float(block.gamma[k, i]),
            float(block.gap[k, i]),
            block.frame[k, i],
            block.force[k, i],
            block.force_manipulation[k, i],
            block.force[k, i] - block.force_manipulation[k, i],
            float(block.torque_normal[k, i]),
        )
        for i, c in enumerate(block.contacts)
    )
    slices = plan.hand.joint_slices
    has = block.has_contact(len(slices))
    binding = {
        "finger": block.contacts[int(block.binding_contact[k])].finger if block.contacts else None,
        "row": int(block.binding_row[k]),
        "row_name": str(block.binding_name[k]),
        "vertex": int(block.binding_vertex[k]),
    }
    insertion = None
    if block.has_insertion[k]:
        insertion = dict(
            zip(("depth", "fx", "fz", "my", "tilt", "lateral"), map(float, block.insertion[k]), strict=True)
        )
    return StepView(
        index,
        float(block.t[k]),
        int(block.move[k]),
        block.object_position[k],
        block.object_rotation[k],
        [block.joints[k, s] for s in slices],
        block.fingertip_position[k],
        block.fingertip_rotation[k],
        contacts,
        block.external_wrench[k],
        block.lam[k, : int(block.lam_size[k])],
        block.lambda_basis,
        float(block.margin[k]),
        bool(block.feasible[k]),
        binding,
        [block.joint_torques[k, s] if has[i] else None for i, s in enumerate(slices)],
        None if block.phase[k] is None else str(block.phase[k]),
        insertion,
        block.violations.get(k, ()),
    )
