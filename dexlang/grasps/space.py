"""The candidates of a program with an open grasp: what the planner chooses, and how it samples.

A program leaves two kinds of decisions open (:attr:`dexlang.compiled.ir.Program.grasp_open`):

* a **choice**: ``grasp best of A, B`` - which of the grasps; the same list of grasps written
  twice is one decision (the task asks the same question each time);
* a **range**: a contact surface parameter written ``[lo, hi]`` in a grasp the task uses - where
  in it the contact lies (SI: rad, m).  A grasp used several times has the same contacts each
  time: the planner places a contact once.

A :class:`Candidate` fixes every decision; :meth:`GraspSpace.resolve` applies it to the program,
which is then an ordinary program (no ranges, no choice) for the planner's stages and for
:func:`dexlang.runtime.plan_program`.  Candidates are sampled space-filling: a scrambled Sobol'
sequence (scipy.stats.qmc, seeded) over the unit cube, one coordinate per choice (split into
equal parts, one per grasp) and one per range (linear from ``lo`` to ``hi``).  The first
``2^m`` points of such a sequence are balanced; other counts take its first ``n`` points.
"""

from __future__ import annotations

import warnings
from typing import Any, Literal

import msgspec.structs
import numpy as np
from msgspec import Struct

from dexlang.compiled.ir import ContactDef, GraspDef, Program
from dexlang.quantities import show

__all__ = ["ContactRange", "Candidate", "GraspSpace", "Origin"]

#: Where a candidate came from: the program's nominal grasp, the sample, the refinement.
Origin = Literal["nominal", "sample", "refined"]


class ContactRange(Struct, frozen=True):
    """One ranged contact parameter: ``grasp``'s contact of ``finger``, parameter ``index`` (0
    or 1) of its surface, within ``[lo, hi]`` (SI); ``quantity`` ``angle`` or ``length``."""

    grasp: str
    finger: str
    index: int
    lo: float
    hi: float
    quantity: str


class Candidate(Struct, frozen=True):
    """Every decision fixed: ``picks`` one grasp per choice, ``values`` one per range (SI), in
    the order of :attr:`GraspSpace.choices` and :attr:`GraspSpace.ranges`."""

    picks: tuple[str, ...]
    values: tuple[float, ...]
    origin: Origin = "sample"


class GraspSpace:
    """The open decisions of a program (its choices and its ranges)."""

    def __init__(self, program: Program) -> None:
        self.program = program
        choices: list[tuple[str, ...]] = []
        used: list[str] = []
        for move in program.moves:
            if len(move.grasp_choice) > 1 and move.grasp_choice not in choices:
                choices.append(move.grasp_choice)
            for name in move.grasp_choice or (move.grasp,):
                if name not in used:
                    used.append(name)
        self.choices: tuple[tuple[str, ...], ...] = tuple(choices)
        self.ranges: tuple[ContactRange, ...] = tuple(
            r for name in used for r in _grasp_ranges(program.grasps[name])
        )

    @property
    def dimension(self) -> int:
        """Coordinates of the unit cube: one per choice, one per range."""
        return len(self.choices) + len(self.ranges)

    # ------------------------------------------------------------------ candidates
    def nominal(self) -> Candidate:
        """The program's own grasp: the first of each choice, the middle of each range."""
        return Candidate(
            tuple(c[0] for c in self.choices), tuple(0.5 * (r.lo + r.hi) for r in self.ranges), "nominal"
        )

    def at(self, u: np.ndarray, origin: Origin = "sample") -> Candidate:
        """The candidate at the point ``u`` of the unit cube (``dimension`` coordinates)."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        nc = len(self.choices)
        picks = tuple(c[min(int(x * len(c)), len(c) - 1)] for c, x in zip(self.choices, u[:nc], strict=True))
        values = tuple(float(r.lo + x * (r.hi - r.lo)) for r, x in zip(self.ranges, u[nc:], strict=True))
        return Candidate(picks, values, origin)

    def coordinates(self, candidate: Candidate) -> np.ndarray:
        """The ranges' coordinates (``len(ranges)``,) of a candidate in the unit cube."""
        return np.array(
            [(v - r.lo) / (r.hi - r.lo) for r, v in zip(self.ranges, candidate.values, strict=True)]
        )

    def with_coordinates(self, candidate: Candidate, x: np.ndarray, origin: Origin = "refined") -> Candidate:
        """``candidate`` with its ranges at the unit-cube coordinates ``x`` (clipped into it)."""
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        values = tuple(float(r.lo + xi * (r.hi - r.lo)) for r, xi in zip(self.ranges, x, strict=True))
        return Candidate(candidate.picks, values, origin)

    def sample(self, count: int, seed: int) -> list[Candidate]:
        """``count`` candidates of a scrambled Sobol' sequence seeded with ``seed``."""
        from scipy.stats import qmc

        if self.dimension == 0:
            return [self.nominal()][:count]
        sobol = qmc.Sobol(self.dimension, scramble=True, seed=seed)
        with warnings.catch_warnings():  # counts other than 2^m are fine, only less balanced
            warnings.simplefilter("ignore", UserWarning)
            points = sobol.random(count)
        return [self.at(u) for u in points]

    def key(self, candidate: Candidate) -> tuple:
        """A candidate's identity: its picks and the values of its active ranges (candidates
        that differ only in a grasp they do not use are the same)."""
        return (candidate.picks, tuple(round(candidate.values[k], 12) for k in self.active(candidate)))

    def active(self, candidate: Candidate) -> list[int]:
        """The ranges that matter for ``candidate``: those of the grasps its program uses."""
        used = self.grasps_used(candidate)
        return [k for k, r in enumerate(self.ranges) if r.grasp in used]

    def grasps_used(self, candidate: Candidate) -> tuple[str, ...]:
        """The grasps the candidate's program takes, in the order of the moves."""
        picks = dict(zip(self.choices, candidate.picks, strict=True))
        out: list[str] = []
        for move in self.program.moves:
            name = picks[move.grasp_choice] if len(move.grasp_choice) > 1 else move.grasp
            if name not in out:
                out.append(name)
        return tuple(out)

    # ------------------------------------------------------------------ applying one
    def resolve(self, candidate: Candidate) -> Program:
        """The program with the candidate's decisions: every contact exact, every move's grasp
        chosen (``grasp_choice`` empty); everything else the program's own."""
        program = self.program
        values = {(r.grasp, r.finger, r.index): v for r, v in zip(self.ranges, candidate.values, strict=True)}
        grasps = {name: _placed(g, values) for name, g in program.grasps.items()}
        picks = dict(zip(self.choices, candidate.picks, strict=True))
        moves = tuple(
            msgspec.structs.replace(
                m, grasp=picks[m.grasp_choice] if len(m.grasp_choice) > 1 else m.grasp, grasp_choice=()
            )
            for m in program.moves
        )
        return msgspec.structs.replace(program, grasps=grasps, moves=moves)

    def describe(self, candidate: Candidate) -> dict[str, Any]:
        """The candidate as JSON data (SI): the grasp picked for each choice, and each used
        grasp's contacts ``{finger, surface, params}`` (``ranged``: whether the planner placed it)."""
        program = self.resolve(candidate)
        return {
            "choices": [
                {"options": list(c), "chosen": p} for c, p in zip(self.choices, candidate.picks, strict=True)
            ],
            "grasps": {
                name: [
                    {
                        "finger": c.finger,
                        "surface": c.surface,
                        "params": [float(v) for v in c.params],
                        "ranged": self.program.grasps[name].contacts[k].ranges is not None,
                    }
                    for k, c in enumerate(program.grasps[name].contacts)
                ]
                for name in self.grasps_used(candidate)
            },
        }

    def text(self, candidate: Candidate) -> str:
        """The candidate for a person: each used grasp with its placed contacts in the program's
        units, e.g. ``tripod: f1 side(92.5 deg, 6.25 mm), f3 side(331 deg, 5 mm)``."""
        program = self.resolve(candidate)
        parts = []
        for name in self.grasps_used(candidate):
            ranged = [
                c
                for k, c in enumerate(program.grasps[name].contacts)
                if self.program.grasps[name].contacts[k].ranges is not None
            ]
            placed = ", ".join(
                f"{c.finger} {c.surface}({', '.join(_show_param(c, i) for i in (0, 1))})" for c in ranged
            )
            parts.append(f"{name}: {placed}" if placed else name)
        return "; ".join(parts)


def _show_param(contact: ContactDef, index: int) -> str:
    return show(contact.params[index], _surface_quantities(contact.surface)[index])


def _surface_quantities(surface: str) -> tuple[str, str]:
    """What a surface's two parameters are (``angle`` or ``length``), as the language checks them."""
    from dexlang.dimensions import ANGLE
    from dexlang.semantics.definitions import SURFACES

    dims = next(table[surface] for table in SURFACES.values() if surface in table)
    return tuple("angle" if d == ANGLE else "length" for d in dims)  # type: ignore[return-value]


def _grasp_ranges(grasp: GraspDef) -> list[ContactRange]:
    out = []
    for c in grasp.contacts:
        if c.ranges is None:
            continue
        quantities = _surface_quantities(c.surface)
        for index, (lo, hi) in enumerate(c.ranges):
            if hi > lo:
                out.append(ContactRange(grasp.name, c.finger, index, lo, hi, quantities[index]))
    return out


def _placed(grasp: GraspDef, values: dict[tuple[str, str, int], float]) -> GraspDef:
    if not grasp.ranged:
        return grasp
    contacts = []
    for c in grasp.contacts:
        params = (
            values.get((grasp.name, c.finger, 0), c.params[0]),
            values.get((grasp.name, c.finger, 1), c.params[1]),
        )
        contacts.append(msgspec.structs.replace(c, params=params, ranges=None))
    return msgspec.structs.replace(grasp, contacts=tuple(contacts))
