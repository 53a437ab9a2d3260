"""Tasks: the call graph (recursion), calls (names, arity, argument units) and expansion.

Expansion walks a task body with concrete argument values and the current grasp, and
produces the flat list of :class:`~dexlang.semantics.model.MovePlan` s.  In *check* mode a
call with the same arguments and grasp is walked once and a ``repeat`` body at most twice
(there are no loop variables, so more iterations cannot find new errors); in *compile* mode
everything is expanded, up to :data:`MAX_MOVES` moves.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from dexlang.errors import SourceSpan
from dexlang.semantics.evaluate import did_you_mean, unknown_of
from dexlang.semantics.model import Definitions, Diagnostics, MovePlan
from dexlang.semantics.moves import MoveReader
from dexlang.semantics.units import Dim, Quantity, dim_name, unit_value
from dexlang.semantics.values import Values
from dexlang.syntax import ast

__all__ = ["MAX_MOVES", "TaskWalker", "NO_GRASP", "ANY_GRASP", "CHOICE_SEP"]

#: The most moves one program may expand to.
MAX_MOVES = 200_000

#: Grasp states while walking: no grasp yet, or unknown (a task checked on its own).
NO_GRASP = ""
ANY_GRASP = "*"
#: After ``grasp best of A, B`` the grasp state is ``"A|B"`` (grasp names are identifiers).
CHOICE_SEP = "|"


class _TooManyMoves(Exception):
    """Raised inside the expansion when a program would exceed the move/sample limits."""


class TaskWalker:
    """Checks and expands tasks."""

    def __init__(self, diag: Diagnostics, defs: Definitions, *, compile_mode: bool) -> None:
        self.diag = diag
        self.defs = defs
        self.v = Values(diag)
        self.reader = MoveReader(diag, defs)
        self.compile_mode = compile_mode
        self.moves: list[MovePlan] = []
        self.recursive: set[str] = set()
        self.walked: set[str] = set()
        self._memo: dict[tuple, str] = {}

    # ------------------------------------------------------------------ call graph
    def check_recursion(self) -> None:
        """Report every call that closes a cycle of task calls."""
        state: dict[str, int] = {}
        for name in self.defs.tasks:
            if name not in state:
                self._dfs(name, [], state)

    def _dfs(self, name: str, path: list[str], state: dict[str, int]) -> None:
        state[name] = 1
        path.append(name)
        for call in _calls(self.defs.tasks[name].body):
            callee = call.task.name
            if callee not in self.defs.tasks:
                continue
            if state.get(callee) == 1:
                cycle = path[path.index(callee) :] + [callee]
                self.recursive.update(cycle)
                self.diag.error(
                    f"recursive task call: {' -> '.join(cycle)}",
                    call.task.span,
                    "tasks cannot call themselves, directly or through others; "
                    "use 'repeat N { ... }' to do something several times",
                )
            elif callee not in state:
                self._dfs(callee, path, state)
        path.pop()
        state[name] = 2

    # ------------------------------------------------------------------ entry points
    def run(self, node: ast.RunAst) -> list[MovePlan] | None:
        """Expand ``run TASK(args)`` from no grasp; None when the call itself is bad."""
        scope = self.defs.consts
        try:
            self._call(node.task, node.args, node.span, scope, NO_GRASP, ())
        except _TooManyMoves:
            self.diag.error(
                f"this program expands to more than {MAX_MOVES} moves", node.span, "lower the repeat counts"
            )
            return None
        return self.moves

    def check_alone(self, task: ast.TaskAst) -> None:
        """Check a task that no ``run`` reaches, its parameters unknown (or of their unit)."""
        scope = dict(self.defs.consts)
        for param in task.params:
            scope[param.name.name] = unknown_of(self._param_dim(param))
        self.walked.add(task.name.name)
        self._body(task.body, scope, ANY_GRASP, (task.name.name,))

    def _param_dim(self, param: ast.Param) -> Dim | None:
        if param.unit is None:
            return None
        try:
            return unit_value(param.unit)[1]
        except KeyError:
            self.diag.error(f"unknown unit '{param.unit}'", param.span)
            return None

    # ------------------------------------------------------------------ walking
    def _body(
        self, body: tuple[ast.Stmt, ...], scope: Mapping[str, Quantity], grasp: str, stack: tuple[str, ...]
    ) -> str:
        for stmt in body:
            grasp = self._stmt(stmt, scope, grasp, stack)
        return grasp

    def _stmt(self, stmt: ast.Stmt, scope: Mapping[str, Quantity], grasp: str, stack: tuple[str, ...]) -> str:
        if isinstance(stmt, ast.GraspStmt):
            return self._grasp(stmt, grasp)
        if isinstance(stmt, ast.CallStmt):
            return self._call(stmt.task, stmt.args, stmt.span, scope, grasp, stack)
        if isinstance(stmt, ast.RepeatStmt):
            return self._repeat(stmt, scope, grasp, stack)
        self._move(stmt, scope, grasp, stack)
        return grasp

    def _grasp(self, stmt: ast.GraspStmt, grasp: str) -> str:
        if stmt.choice:
            return self._grasp_choice(stmt.choice, grasp)
        return stmt.grasp.name if self._known_grasp(stmt.grasp) else grasp

    def _known_grasp(self, ident: ast.Ident) -> bool:
        name = ident.name
        kind = self.defs.where.get(name, ("",))[0]
        if name in self.defs.grasps or kind == "grasp":
            return True
        if kind:
            self.diag.error(f"'{name}' is a {kind}, not a grasp", ident.span)
        else:
            names = [n for n, (k, _) in self.defs.where.items() if k == "grasp"]
            hint = did_you_mean(name, names) or (
                f"grasps: {', '.join(names)}" if names else "define one with 'grasp NAME { contact ... }'"
            )
            self.diag.error(f"unknown grasp '{name}'", ident.span, hint)
        return False

    def _grasp_choice(self, options: tuple[ast.Ident, ...], grasp: str) -> str:
        """``grasp best of A, B``: each option a grasp, each once; the state ``"A|B"``."""
        names: list[str] = []
        for ident in options:
            if ident.name in names:
                self.diag.error(f"grasp '{ident.name}' is offered twice", ident.span, "list each grasp once")
            elif self._known_grasp(ident):
                names.append(ident.name)
        return CHOICE_SEP.join(names) if names else grasp

    def _repeat(
        self, stmt: ast.RepeatStmt, scope: Mapping[str, Quantity], grasp: str, stack: tuple[str, ...]
    ) -> str:
        count = self.v.integer(stmt.count, scope, "the repeat count")
        if count is None:
            count = 1
        times = count if self.compile_mode else min(count, 2)
        for _ in range(times):
            grasp = self._body(stmt.body, scope, grasp, stack)
        return grasp

    def _move(
        self, stmt: ast.MoveAst, scope: Mapping[str, Quantity], grasp: str, stack: tuple[str, ...]
    ) -> None:
        if grasp == NO_GRASP:
            chain = " -> ".join(t for t in stack if not t.startswith("__"))
            self.diag.error(
                f"{stmt.kind.name} before any grasp",
                stmt.kind.span,
                f"add 'grasp NAME' before the first move (reached through {chain})"
                if chain
                else "add 'grasp NAME' before the first move",
            )
        plan = self.reader.move(stmt, scope, grasp if grasp != ANY_GRASP else "", stack)
        if plan is not None and CHOICE_SEP in grasp:
            choice = tuple(grasp.split(CHOICE_SEP))
            plan = dataclasses.replace(plan, grasp=choice[0], grasp_choice=choice)
        if plan is not None and self.compile_mode:
            self.moves.append(plan)
            if len(self.moves) > MAX_MOVES:
                raise _TooManyMoves

    def _call(
        self,
        ident: ast.Ident,
        args: tuple[ast.Expr, ...],
        span: SourceSpan,
        scope: Mapping[str, Quantity],
        grasp: str,
        stack: tuple[str, ...],
    ) -> str:
        task = self.defs.tasks.get(ident.name)
        if task is None:
            self._unknown_task(ident)
            return grasp
        values = self._args(task, args, span, scope)
        if values is None or ident.name in self.recursive:
            return grasp
        key = (ident.name, tuple(v.key() for v in values), grasp)
        if not self.compile_mode and key in self._memo:
            return self._memo[key]
        self.walked.add(ident.name)
        inner = dict(self.defs.consts)
        inner.update({p.name.name: v for p, v in zip(task.params, values)})
        if args:  # errors in the body may come from the arguments: say which call it was
            self.diag.calls.append(f"in {ident.name}({self._args_text(span)}) called at {span}")
        try:
            result = self._body(task.body, inner, grasp, stack + (ident.name,))
        finally:
            if args:
                self.diag.calls.pop()
        self._memo[key] = result
        return result

    def _args_text(self, span: SourceSpan) -> str:
        """The argument list of a call as written (from its source line)."""
        line = self.diag.line(span) or ""
        text = (
            line[span.column - 1 :]
            if span.end_line != span.line
            else line[span.column - 1 : span.end_column - 1]
        )
        inside = text[text.find("(") + 1 :]
        depth, end = 1, len(inside)
        for k, ch in enumerate(inside):
            depth += {"(": 1, ")": -1}.get(ch, 0)
            if depth == 0:
                end = k
                break
        return inside[:end].strip()

    def _unknown_task(self, ident: ast.Ident) -> None:
        kind = self.defs.where.get(ident.name, ("",))[0]
        if kind:
            self.diag.error(f"'{ident.name}' is a {kind}, not a task", ident.span)
            return
        hint = did_you_mean(ident.name, self.defs.tasks)
        self.diag.error(f"unknown task '{ident.name}'", ident.span, hint)

    def _args(
        self, task: ast.TaskAst, args: tuple[ast.Expr, ...], span: SourceSpan, scope: Mapping[str, Quantity]
    ) -> list[Quantity] | None:
        params = task.params
        if len(args) != len(params):
            names = ", ".join(p.name.name for p in params)
            self.diag.error(
                f"task '{task.name.name}' takes {len(params)} argument"
                f"{'' if len(params) == 1 else 's'}, got {len(args)}",
                span,
                f"call it as {task.name.name}({names})",
            )
            return None
        values: list[Quantity] = []
        ok = True
        for param, arg in zip(params, args):
            q = self.v.eval(arg, scope)
            if q is None:
                ok = False
                continue
            dim = self._param_dim(param)
            if dim is not None and q.dim is not None and q.dim != dim:
                self.diag.error(
                    f"argument '{param.name.name}' of '{task.name.name}' must be "
                    f"{dim_name(dim)}, not {q.describe()}",
                    arg.span,
                )
                ok = False
            values.append(q)
        return values if ok else None


def _calls(body: tuple[ast.Stmt, ...]) -> list[ast.CallStmt]:
    out: list[ast.CallStmt] = []
    for stmt in body:
        if isinstance(stmt, ast.CallStmt):
            out.append(stmt)
        elif isinstance(stmt, ast.RepeatStmt):
            out.extend(_calls(stmt.body))
    return out
