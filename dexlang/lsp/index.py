"""Where names are defined and used in a program's modules: the index behind hover,
go-to-definition, find-references and document symbols.

The index is read from the parsed modules (:mod:`dexlang.syntax.ast`, every node with its
span): a :class:`Symbol` for each named definition (constants, hands and their fingers and
joints, objects, environment parts, grasps, tasks and their parameters) and an
:class:`Occurrence` for each name, unit and ``use`` written in the source, with its role.  An
occurrence resolves to a symbol as the checker resolves names: a name in an expression is the
enclosing task's parameter, else a constant; ``grasp NAME`` a grasp; a call a task; ``contact F``
and ``finger(F)`` a finger of the hand; ``into H`` and ``spectrum(H, ..)`` a hole.  All modules
share one namespace, so a use in one file resolves to a definition in an imported one.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
from msgspec import Struct

from dexlang.errors import SourceSpan
from dexlang.semantics.checker import KIND_WORDS
from dexlang.semantics.modules import use_target
from dexlang.syntax import ast

__all__ = ["Symbol", "Occurrence", "ProgramIndex", "contains"]

#: The role of an identifier by (node type, field): what it names.
_ROLES: dict[tuple[type, str], str] = {
    (ast.ContactAst, "finger"): "finger",
    (ast.SensorAst, "finger"): "finger",
    (ast.GraspStmt, "grasp"): "grasp",
    (ast.GraspStmt, "choice"): "grasp",  # `grasp best of A, B` (its first option is `grasp` too)
    (ast.CallStmt, "task"): "task",
    (ast.RunAst, "task"): "task",
    (ast.IntoAst, "hole"): "hole",
    (ast.ForceTerm, "hole"): "hole",
    (ast.Call, "func"): "function",
    (ast.SurfaceAst, "name"): "surface",
    (ast.Entry, "name"): "component",
    (ast.SensorAst, "field"): "field",
    (ast.MoveAst, "kind"): "move",
    (ast.Prop, "value"): "model",  # the only property whose value is a word: `model PF`
}

#: Roles that resolve to a top-level definition of that name.
_TOP_ROLES = ("grasp", "task", "hole")


# dataclasses, not Structs as elsewhere: `node` and `parent` stay out of comparison and repr
# (msgspec has no per-field options)
@dataclass(frozen=True)
class Symbol:
    """A named definition: ``name_span`` is its name, ``span`` the whole definition;
    ``container``: the hand of a finger, the finger of a joint, the task of a parameter."""

    name: str
    kind: str
    name_span: SourceSpan
    span: SourceSpan
    node: Any = field(compare=False, repr=False)
    container: str | None = None


@dataclass(frozen=True)
class Occurrence:
    """A name (or a unit, or a ``use``) as written: its role, span and enclosing task, and the
    AST node it belongs to (a contact for a finger named in a grasp)."""

    name: str
    role: str
    span: SourceSpan
    task: str | None = None
    parent: Any = field(default=None, compare=False, repr=False)


def contains(span: SourceSpan, line: int, column: int) -> bool:
    """Whether the 1-based (line, column) is inside the span or just after its end."""
    end_line = span.end_line or span.line
    end_column = span.end_column or span.column + 1
    return (span.line, span.column) <= (line, column) <= (end_line, end_column)


def _unit_span(node: Any) -> SourceSpan:  # a Number, Paren, VectorLit, ListLit or Param
    """Where the unit written after a number or a bracket is: the end of the node's span."""
    span = node.span
    end_line = span.end_line or span.line
    end_column = span.end_column or span.column + len(node.unit)
    return SourceSpan(span.file, end_line, end_column - len(node.unit), end_line, end_column)


class _Walker:
    """Collects the symbols and occurrences of one module."""

    def __init__(self, module: ast.Module) -> None:
        self.module = module
        self.symbols: list[Symbol] = []
        self.occurrences: list[Occurrence] = []
        self.task: str | None = None

    def run(self) -> None:
        for item in self.module.items:
            self._item(item)

    def _item(self, item: Any) -> None:
        if isinstance(item, ast.EnvAst):
            for part in item.parts:
                self._define(part.name, part.kind.name, part)
                self._walk(part)
            return
        if isinstance(item, ast.Use):
            self.occurrences.append(Occurrence(item.module, "module", item.span, parent=item))
            return
        if not isinstance(item, ast.RunAst):
            self._define(item.name, KIND_WORDS[type(item)], item)
        if isinstance(item, (ast.HandAst, ast.UrdfHandAst)):
            for finger in item.fingers:
                self._define(finger.name, "finger", finger, item.name.name)
                for joint in getattr(finger, "items", ()):
                    if isinstance(joint, ast.JointAst):
                        self._define(joint.name, "joint", joint, finger.name.name)
        if isinstance(item, ast.UrdfHandAst):  # a URDF joint's torque override: in the hand
            for joint in item.joints:
                self._define(joint.name, "joint", joint, item.name.name)
        if isinstance(item, ast.TaskAst):
            self.task = item.name.name
            for param in item.params:
                self._define(param.name, "parameter", param, item.name.name)
        self._walk(item)
        self.task = None

    def _define(self, ident: ast.Ident, kind: str, node: Any, container: str | None = None) -> None:
        self.symbols.append(Symbol(ident.name, kind, ident.span, node.span, node, container))
        self.occurrences.append(Occurrence(ident.name, "definition", ident.span, self.task, node))

    def _walk(self, node: Any) -> None:
        """Every name, unit and identifier with a role below ``node``."""
        if isinstance(node, tuple):
            for child in node:
                self._walk(child)
            return
        if not isinstance(node, Struct):
            return
        if isinstance(node, ast.Name):
            self.occurrences.append(Occurrence(node.name, "value", node.span, self.task, node))
            return
        unit = getattr(node, "unit", None)
        if unit:
            self.occurrences.append(Occurrence(unit, "unit", _unit_span(node), self.task, node))
        for name in node.__struct_fields__:
            value = getattr(node, name)
            role = _ROLES.get((type(node), name))
            if role is not None and isinstance(value, ast.Ident):
                self.occurrences.append(Occurrence(value.name, role, value.span, self.task, node))
            elif role is not None and isinstance(value, tuple):
                known = {o.span for o in self.occurrences[-len(value) :]}
                for ident in value:
                    if ident.span not in known:
                        self.occurrences.append(Occurrence(ident.name, role, ident.span, self.task, node))
            elif not isinstance(value, ast.Ident):
                self._walk(value)


class ProgramIndex(Struct):
    """The symbols and occurrences of all modules of one program."""

    modules: list[ast.Module]
    symbols: list[Symbol] = msgspec.field(default_factory=list)
    occurrences: list[Occurrence] = msgspec.field(default_factory=list)

    def __post_init__(self) -> None:
        for module in self.modules:
            walker = _Walker(module)
            walker.run()
            self.symbols += walker.symbols
            self.occurrences += walker.occurrences

    # ------------------------------------------------------------------ lookups
    def at(self, file: str, line: int, column: int) -> Occurrence | None:
        """The innermost occurrence at a place (a unit inside a number, a name inside a use)."""
        found = [o for o in self.occurrences if o.span.file == file and contains(o.span, line, column)]
        if not found:
            return None
        return min(
            found, key=lambda o: ((o.span.end_line or o.span.line) - o.span.line, o.span.end_column or 0)
        )

    def resolve(self, occurrence: Occurrence) -> Symbol | None:
        """The definition an occurrence names, or None (keywords, surfaces, built-ins, unknown)."""
        role, name = occurrence.role, occurrence.name
        if role == "definition":
            return next((s for s in self.symbols if s.name_span == occurrence.span), None)
        if role == "value":
            params = (s for s in self.symbols if s.kind == "parameter" and s.container == occurrence.task)
            return next((s for s in params if s.name == name), None) or self._top(name, ("constant",))
        if role in _TOP_ROLES:
            return self._top(name, None)
        if role == "finger":
            return next((s for s in self.symbols if s.kind == "finger" and s.name == name), None)
        return None

    def _top(self, name: str, kinds: tuple[str, ...] | None) -> Symbol | None:
        tops = (s for s in self.symbols if s.container is None and s.kind not in ("finger", "joint"))
        return next((s for s in tops if s.name == name and (kinds is None or s.kind in kinds)), None)

    def references(self, symbol: Symbol) -> Iterator[Occurrence]:
        """Every occurrence that resolves to ``symbol`` (its definition included)."""
        for occurrence in self.occurrences:
            if occurrence.role in (
                "unit",
                "module",
                "surface",
                "component",
                "field",
                "function",
                "move",
                "model",
            ):
                continue
            if occurrence.name == symbol.name and self.resolve(occurrence) == symbol:
                yield occurrence

    def module_target(self, occurrence: Occurrence) -> Path | None:
        """The file a ``use`` occurrence imports."""
        use = occurrence.parent
        here = Path(occurrence.span.file).resolve().parent
        return use_target(use, here)
