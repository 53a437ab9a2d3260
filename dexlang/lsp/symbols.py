"""The document's outline (LSP document symbols), from its parsed module.

Top level, in source order: constants, hands (their fingers, each finger's joints; a URDF
hand's joint overrides), objects, the environment (its tables and holes), grasps (their
contacts), tasks (each move inside, named by its kind and motion, e.g. ``GUARDED_MOVE
translate``, and ``repeat N`` blocks holding their moves) and the ``run``.  ``use`` lines are
not listed.
"""

from __future__ import annotations

from collections.abc import Sequence

from lsprotocol import types

from dexlang.errors import SourceSpan
from dexlang.lsp.positions import LineIndex
from dexlang.syntax import ast

__all__ = ["document_symbols"]

_KINDS: dict[type, types.SymbolKind] = {
    ast.Const: types.SymbolKind.Constant,
    ast.HandAst: types.SymbolKind.Class,
    ast.UrdfHandAst: types.SymbolKind.Class,
    ast.ObjectAst: types.SymbolKind.Object,
    ast.GraspAst: types.SymbolKind.Struct,
    ast.TaskAst: types.SymbolKind.Function,
}


def _symbol(
    lines: LineIndex,
    name: str,
    kind: types.SymbolKind,
    span: SourceSpan,
    selection: SourceSpan,
    detail: str | None = None,
    children: Sequence[types.DocumentSymbol] = (),
) -> types.DocumentSymbol:
    return types.DocumentSymbol(
        name=name,
        kind=kind,
        range=lines.range(span),
        selection_range=lines.range(selection),
        detail=detail,
        children=list(children) or None,
    )


def _statements(lines: LineIndex, body: tuple[ast.Stmt, ...]) -> list[types.DocumentSymbol]:
    """Moves and repeat blocks of a task body (calls and grasp statements are not listed)."""
    out = []
    for stmt in body:
        if isinstance(stmt, ast.MoveAst):
            name = f"{stmt.kind.name} {stmt.motion.kind}"
            out.append(_symbol(lines, name, types.SymbolKind.Event, stmt.span, stmt.kind.span))
        elif isinstance(stmt, ast.RepeatStmt):
            inner = _statements(lines, stmt.body)
            out.append(
                _symbol(lines, "repeat", types.SymbolKind.Namespace, stmt.span, stmt.span, None, inner)
            )
    return out


def _hand(lines: LineIndex, hand: ast.HandAst | ast.UrdfHandAst) -> list[types.DocumentSymbol]:
    fingers = []
    for finger in hand.fingers:
        joints = [
            _symbol(lines, j.name.name, types.SymbolKind.Field, j.span, j.name.span)
            for j in getattr(finger, "items", ())
            if isinstance(j, ast.JointAst)
        ]
        fingers.append(
            _symbol(
                lines,
                finger.name.name,
                types.SymbolKind.Property,
                finger.span,
                finger.name.span,
                None,
                joints,
            )
        )
    if isinstance(hand, ast.UrdfHandAst):  # its joints' torque overrides
        fingers += [
            _symbol(lines, j.name.name, types.SymbolKind.Field, j.span, j.name.span, "torque")
            for j in hand.joints
        ]
    return fingers


def _item(lines: LineIndex, item: ast.Item) -> types.DocumentSymbol | None:
    if isinstance(item, ast.EnvAst):
        parts = [
            _symbol(lines, p.name.name, types.SymbolKind.Field, p.span, p.name.span, p.kind.name)
            for p in item.parts
        ]
        return _symbol(lines, "environment", types.SymbolKind.Namespace, item.span, item.span, None, parts)
    if isinstance(item, ast.RunAst):
        return _symbol(lines, f"run {item.task.name}", types.SymbolKind.Event, item.span, item.task.span)
    if isinstance(item, ast.Use):
        return None
    children: list[types.DocumentSymbol] = []
    detail = None
    if isinstance(item, (ast.HandAst, ast.UrdfHandAst)):
        children = _hand(lines, item)
    elif isinstance(item, ast.GraspAst):
        children = [
            _symbol(
                lines,
                f"contact {c.finger.name}",
                types.SymbolKind.Field,
                c.span,
                c.finger.span,
                c.surface.name.name,
            )
            for c in item.contacts
        ]
    elif isinstance(item, ast.TaskAst):
        children = _statements(lines, item.body)
        detail = "(" + ", ".join(p.name.name + (f": {p.unit}" if p.unit else "") for p in item.params) + ")"
    elif isinstance(item, ast.ObjectAst):
        detail = " ".join(s.name for s in item.shapes) or None
    return _symbol(lines, item.name.name, _KINDS[type(item)], item.span, item.name.span, detail, children)


def document_symbols(module: ast.Module, lines: LineIndex) -> list[types.DocumentSymbol]:
    """The outline of one module."""
    return [s for s in (_item(lines, item) for item in module.items) if s is not None]
