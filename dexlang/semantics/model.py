"""What the checker produces: resolved definitions and expanded, checked moves.

The compiler (:mod:`dexlang.compiler`) turns a :class:`CheckedProgram` into the IR's
:class:`~dexlang.compiled.ir.Program` by sampling trajectories and building force areas.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from msgspec import Struct, field

from dexlang.compiled.ir import (
    EnvironmentPart,
    GraspDef,
    HandDef,
    MotionFrame,
    MotionKind,
    MoveKind,
    MoveSpec,
    ObjectDef,
    Profile,
    SpectrumRef,
)
from dexlang.errors import SourceError, SourceSpan
from dexlang.semantics.units import Quantity
from dexlang.source import split_lines, text_of
from dexlang.syntax import ast

__all__ = ["Diagnostics", "MotionPlan", "ForcePlan", "MovePlan", "Definitions", "CheckedProgram"]


class Diagnostics:
    """Collects independent errors, without duplicates, and fills in their source lines
    (:func:`dexlang.source.split_lines` lines, as the parser counts them, of the text the span's
    :class:`~dexlang.source.SourceName` holds, else of ``sources[file]``)."""

    def __init__(self, sources: Mapping[str, str]) -> None:
        self.sources = sources
        self.errors: list[SourceError] = []
        self._seen: set[tuple] = set()
        self._line_cache: dict[str, list[str]] = {}
        #: the task calls with arguments being expanded, innermost last (``note:`` lines)
        self.calls: list[str] = []

    def add(self, error: SourceError) -> None:
        """Record an error (once per place and call chain)."""
        if self.calls and not error.notes:
            error.notes = tuple(reversed(self.calls))
        key = (error.span, error.message, error.notes)
        if key in self._seen:
            return
        self._seen.add(key)
        if error.span is not None and error.source_line is None:
            error.source_line = self.line(error.span)
        self.errors.append(error)

    def error(self, message: str, span: SourceSpan | None, hint: str | None = None) -> None:
        """Record an error from its parts."""
        self.add(SourceError(message, span, hint=hint))

    def _lines(self, file: str) -> list[str] | None:
        """The lines of the text a span's file names: the text its :class:`SourceName` holds,
        else ``sources[file]``."""
        text = text_of(file)
        if text is None:
            text = self.sources.get(file)
        if text is None:
            return None
        lines = self._line_cache.get(text)
        if lines is None:
            lines = self._line_cache[text] = split_lines(text)
        return lines

    def line(self, span: SourceSpan) -> str | None:
        """The source line a span starts on."""
        lines = self._lines(span.file)
        if lines is None:
            return None
        return lines[span.line - 1] if 0 < span.line <= len(lines) else None

    def text(self, span: SourceSpan) -> str:
        """The source text a span covers (joined to one line)."""
        lines = self._lines(span.file) or []
        end_line = span.end_line or span.line
        end_col = span.end_column or span.column + 1
        chunk = lines[span.line - 1 : end_line]
        if not chunk:
            return ""
        if len(chunk) == 1:
            return chunk[0][span.column - 1 : end_col - 1]
        chunk[-1] = chunk[-1][: end_col - 1]
        chunk[0] = chunk[0][span.column - 1 :]
        return " ".join(part.strip() for part in chunk)


class MotionPlan(Struct, frozen=True):
    """A checked motion spec before its time law is resolved (speeds need the motion module)."""

    kind: MotionKind
    frame: MotionFrame
    point: np.ndarray
    direction: np.ndarray
    angle: float
    distance: float
    duration: float | None
    linear_speed: float | None
    angular_speed: float | None
    profile: Profile
    dt: float | None
    linear_step: float | None
    angular_step: float | None


class ForcePlan(Struct, frozen=True):
    """A checked force spec: constant wrench, weight flag, box ``lo``/``hi`` and spectrum."""

    constant: np.ndarray
    weight: bool
    box: tuple[np.ndarray, np.ndarray] | None
    spectrum: SpectrumRef | None


class MovePlan(Struct, frozen=True):
    """One move after expansion, checked, before sampling."""

    kind: MoveKind
    motion: MotionPlan
    force: ForcePlan
    grasp: str
    spec: MoveSpec
    call_stack: tuple[str, ...]
    span: SourceSpan
    grasp_choice: tuple[str, ...] = ()  # `grasp best of ...`: the alternatives (grasp: the first)


class Definitions(Struct):
    """Every top-level definition in scope, resolved."""

    consts: dict[str, Quantity] = field(default_factory=dict)
    hands: dict[str, HandDef] = field(default_factory=dict)
    objects: dict[str, ObjectDef] = field(default_factory=dict)
    environment: dict[str, EnvironmentPart] = field(default_factory=dict)
    grasps: dict[str, GraspDef] = field(default_factory=dict)
    tasks: dict[str, ast.TaskAst] = field(default_factory=dict)
    #: name -> (kind word, span of the whole definition)
    where: dict[str, tuple[str, SourceSpan]] = field(default_factory=dict)
    runs: list[ast.RunAst] = field(default_factory=list)

    @property
    def hand(self) -> HandDef | None:
        """The program's hand when exactly one is defined."""
        return next(iter(self.hands.values())) if len(self.hands) == 1 else None

    @property
    def object(self) -> ObjectDef | None:
        """The program's object when exactly one is defined."""
        return next(iter(self.objects.values())) if len(self.objects) == 1 else None


class CheckedProgram(Struct, frozen=True):
    """A checked program ready to compile: one hand, one object, and the expanded moves."""

    file: str
    hand: HandDef
    object: ObjectDef
    environment: tuple[EnvironmentPart, ...]
    grasps: dict[str, GraspDef]
    moves: tuple[MovePlan, ...]
