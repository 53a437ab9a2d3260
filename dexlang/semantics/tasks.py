"""Tasks: the call graph (recursion), calls (names, arity, argument units) and expansion.

Expansion walks a task body with concrete argument values and the current grasp, and
produces the flat list of :class:`~dexlang.semantics.model.MovePlan` s.  In *check* mode a
call with the same arguments and grasp is walked once and a ``repeat`` body at most twice
(there are no loop variables, so more iterations cannot find new errors; the second only from
another grasp), each ``repeat`` once per call and grasp, so that checking costs what the
statements hold, not what they expand to (nested repeats do not double it); the walk counts
what the full expansion would make - moves and ``repeat`` iterations, nested counts
multiplied - so that :data:`~dexlang.limits.MAX_MOVES` and
:data:`~dexlang.limits.MAX_ITERATIONS` are enforced at check time, at the ``repeat`` (or task,
or ``run``) that exceeds them; in *compile* mode everything is expanded, which the checker only
asks for once the check walk found the program within its limits.

The walk keeps its own stack: each body, call and ``repeat`` is a generator that yields the
generators of its parts, driven by :func:`_drive`.  Long call chains and deep blocks therefore
cost no Python recursion; calls nested deeper than :data:`~dexlang.limits.MAX_CALL_DEPTH` are
refused at the call that goes too deep.
"""

from __future__ import annotations

from collections import ChainMap
from collections.abc import Generator, Iterable, Iterator, Mapping
from typing import Any, NamedTuple

import msgspec.structs

from dexlang.dimensions import Dim, dim_name, unit_value
from dexlang.errors import SourceSpan
from dexlang.limits import MAX_CALL_DEPTH, MAX_ITERATIONS, MAX_MOVES
from dexlang.semantics.evaluate import did_you_mean, unknown_of
from dexlang.semantics.model import Definitions, Diagnostics, MovePlan
from dexlang.semantics.moves import MoveReader
from dexlang.semantics.units import Quantity
from dexlang.semantics.values import Values
from dexlang.syntax import ast

__all__ = ["TaskWalker", "Count", "NO_GRASP", "ANY_GRASP", "CHOICE_SEP"]

#: Grasp states while walking: no grasp yet, or unknown (a task checked on its own).
NO_GRASP = ""
ANY_GRASP = "*"
#: After ``grasp best of A, B`` the grasp state is ``"A|B"`` (grasp names are identifiers).
CHOICE_SEP = "|"


class Count(NamedTuple):
    """What walking a body amounts to once expanded: ``moves``, ``repeat`` ``iterations`` and
    ``calls``, the depth of task calls nested inside it (0: it calls no task)."""

    moves: int = 0
    iterations: int = 0
    calls: int = 0

    def then(self, other: Count) -> Count:
        """This, followed by ``other``."""
        return Count(
            self.moves + other.moves, self.iterations + other.iterations, max(self.calls, other.calls)
        )


_NONE = Count()
_ONE_MOVE = Count(moves=1)

#: A walk: a generator yielding the walks of its parts (sent back their ``(grasp, Count)``)
#: and returning its own ``(grasp, Count)``.
Walk = Generator[Any, Any, tuple[str, Count]]


def _drive(walk: Walk) -> tuple[str, Count]:
    """Run a walk and the walks it yields, with an explicit stack instead of recursion.

    An exception raised in a part is thrown into the walk that yielded it, so that its
    ``finally`` clauses run as they would in a recursive walk.
    """
    stack = [walk]
    value: Any = None
    error: BaseException | None = None
    while True:
        top = stack[-1]
        try:
            part = top.send(value) if error is None else top.throw(error)
        except StopIteration as done:
            stack.pop()
            if not stack:
                return done.value
            value, error = done.value, None
            continue
        except BaseException as exc:
            stack.pop()
            if not stack:
                raise
            value, error = None, exc
            continue
        stack.append(part)
        value, error = None, None


def _amount(n: int) -> str:
    """A count for a message: ``1,500,000``, or ``about 10^40`` when it has no sensible digits."""
    return f"{n:,}" if n < 10**15 else f"about 10^{len(str(n)) - 1}"


class TaskWalker:
    """Checks and expands tasks.

    ``memo`` (check mode): the results of calls walked before, by task, argument values and
    grasp; a REPL session keeps one across its inputs, as their definitions never change.
    """

    def __init__(
        self,
        diag: Diagnostics,
        defs: Definitions,
        *,
        compile_mode: bool,
        memo: dict[tuple, tuple[str, Count]] | None = None,
    ) -> None:
        self.diag = diag
        self.defs = defs
        self.v = Values(diag)
        self.reader = MoveReader(diag, defs)
        self.compile_mode = compile_mode
        self.moves: list[MovePlan] = []
        #: the grasp held where the last :meth:`run` ended (NO_GRASP: none)
        self.grasp = NO_GRASP
        self.recursive: set[str] = set()
        self.walked: set[str] = set()
        self._memo: dict[tuple, tuple[str, Count]] = {} if memo is None else memo
        #: check mode: each repeat walked, by (call, id of the statement, grasp); the statements
        #: live in ``defs`` as long as this walker does
        self._repeats: dict[tuple, tuple[str, Count]] = {}
        self._over_limit = False

    # ------------------------------------------------------------------ call graph
    def check_recursion(self, names: Iterable[str], finished: set[str] | None = None) -> None:
        """Report every call that closes a cycle of task calls, searching from the tasks
        ``names``; ``finished`` (updated) holds tasks whose calls were searched before."""
        done = set() if finished is None else finished
        for root in names:
            if root not in done:
                self._search(root, done)

    def _search(self, root: str, done: set[str]) -> None:
        """Depth-first search of the calls from ``root`` (an explicit stack)."""
        path = [root]
        on_path = {root: 0}
        todo: list[Iterator[ast.CallStmt]] = [iter(_calls(self.defs.tasks[root].body))]
        while todo:
            call = next(todo[-1], None)
            if call is None:
                todo.pop()
                finished = path.pop()
                del on_path[finished]
                done.add(finished)
                continue
            callee = call.task.name
            if callee not in self.defs.tasks or callee in done:
                continue
            if callee in on_path:
                cycle = path[on_path[callee] :] + [callee]
                self.recursive.update(cycle)
                self.diag.error(
                    f"recursive task call: {' -> '.join(cycle)}",
                    call.task.span,
                    "tasks cannot call themselves, directly or through others; "
                    "use 'repeat N { ... }' to do something several times",
                )
                continue
            on_path[callee] = len(path)
            path.append(callee)
            todo.append(iter(_calls(self.defs.tasks[callee].body)))

    # ------------------------------------------------------------------ entry points
    def run(self, node: ast.RunAst, grasp: str = NO_GRASP) -> list[MovePlan] | None:
        """Walk ``run TASK(args)`` from ``grasp`` (a program starts with none; statements typed
        at the REPL go on with the grasp the session's earlier statements ended with): the
        expanded moves (none in check mode), or None when the program goes beyond a limit
        (reported).  :attr:`grasp` is then the grasp the walk ends with."""
        self.grasp, count = _drive(self._call(node.task, node.args, node.span, self.defs.consts, grasp, ()))
        self._within(count, node.span, "this program")
        return None if self._over_limit else self.moves

    def check_alone(self, task: ast.TaskAst) -> None:
        """Check a task that no ``run`` reaches, its parameters unknown (or of their unit)."""
        params = {p.name.name: unknown_of(self._param_dim(p)) for p in task.params}
        scope = ChainMap(params, self.defs.consts)  # not a copy: a session may hold many constants
        self.walked.add(task.name.name)
        _, count = _drive(
            self._body(task.body, scope, ANY_GRASP, (task.name.name,), ("alone", task.name.name))
        )
        self._within(count, task.name.span, f"task '{task.name.name}'")

    def _within(self, count: Count, span: SourceSpan, what: str) -> None:
        """Report (once per walker) a count beyond MAX_MOVES or MAX_ITERATIONS."""
        if self._over_limit:
            return
        if count.moves > MAX_MOVES:
            message = f"{what} expands to {_amount(count.moves)} moves (a program may have {MAX_MOVES:,})"
        elif count.iterations > MAX_ITERATIONS:
            message = (
                f"{what} makes {_amount(count.iterations)} repeat iterations "
                f"(a program may make {MAX_ITERATIONS:,})"
            )
        else:
            return
        self._over_limit = True
        self.diag.error(message, span, "lower the repeat counts")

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
        self,
        body: tuple[ast.Stmt, ...],
        scope: Mapping[str, Quantity],
        grasp: str,
        stack: tuple[str, ...],
        context: tuple,
    ) -> Walk:
        """Walk statements; ``context`` identifies the call (task, argument values, grasp) whose
        body they belong to."""
        count = _NONE
        for stmt in body:
            if isinstance(stmt, ast.GraspStmt):
                grasp = self._grasp(stmt, grasp)
            elif isinstance(stmt, ast.MoveAst):
                self._move(stmt, scope, grasp, stack)
                count = count.then(_ONE_MOVE)
            else:
                part = (
                    self._call(stmt.task, stmt.args, stmt.span, scope, grasp, stack)
                    if isinstance(stmt, ast.CallStmt)
                    else self._repeat(stmt, scope, grasp, stack, context)
                )
                grasp, inner = yield part
                count = count.then(inner)
        return grasp, count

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
        self,
        stmt: ast.RepeatStmt,
        scope: Mapping[str, Quantity],
        grasp: str,
        stack: tuple[str, ...],
        context: tuple,
    ) -> Walk:
        """Walk a ``repeat``: in compile mode its body ``count`` times; in check mode once, and a
        second time only when the first changed the grasp (the second then starts from another
        one), each (call, statement, grasp) once, so that nested repeats cost no more than the
        statements they hold."""
        key = (context, id(stmt), grasp)
        if not self.compile_mode and key in self._repeats:
            return self._repeats[key]
        count = self.v.integer(stmt.count, scope, "the repeat count")
        if count is None:
            count = 1
        start = grasp
        grasp, once = yield self._body(stmt.body, scope, grasp, stack, context)
        if self.compile_mode:
            for _ in range(count - 1):
                grasp, _ = yield self._body(stmt.body, scope, grasp, stack, context)
        elif count > 1 and grasp != start:
            grasp, _ = yield self._body(stmt.body, scope, grasp, stack, context)
        total = Count(count * once.moves, count * (once.iterations + 1), once.calls)
        self._within(total, stmt.count.span, "this repeat")
        self._repeats[key] = (grasp, total)
        return grasp, total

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
            plan = msgspec.structs.replace(plan, grasp=choice[0], grasp_choice=choice)
        if plan is not None and self.compile_mode:
            self.moves.append(plan)

    def _call(
        self,
        ident: ast.Ident,
        args: tuple[ast.Expr, ...],
        span: SourceSpan,
        scope: Mapping[str, Quantity],
        grasp: str,
        stack: tuple[str, ...],
    ) -> Walk:
        task = self.defs.tasks.get(ident.name)
        if task is None:
            self._unknown_task(ident)
            return grasp, _NONE
        values = self._args(task, args, span, scope)
        if values is None or ident.name in self.recursive:
            return grasp, _NONE
        key = (ident.name, tuple(v.key() for v in values), grasp)
        depth = len(stack) + 1
        if not self.compile_mode and key in self._memo:
            result, count = self._memo[key]
            if depth + count.calls - 1 > MAX_CALL_DEPTH:
                self._too_deep(ident, stack, count.calls - 1)
            return result, count
        if depth > MAX_CALL_DEPTH:
            self._too_deep(ident, stack)
            return grasp, _NONE
        self.walked.add(ident.name)
        inner = ChainMap({p.name.name: v for p, v in zip(task.params, values)}, self.defs.consts)
        if args:  # errors in the body may come from the arguments: say which call it was
            self.diag.calls.append(f"in {ident.name}({self._args_text(span)}) called at {span}")
        try:
            result, count = yield self._body(task.body, inner, grasp, stack + (ident.name,), key)
        finally:
            if args:
                self.diag.calls.pop()
        count = count._replace(calls=count.calls + 1)
        self._memo[key] = (result, count)
        return result, count

    def _too_deep(self, ident: ast.Ident, stack: tuple[str, ...], below: int = 0) -> None:
        """Report a call nested beyond MAX_CALL_DEPTH (``below``: levels of calls inside it, known
        from an earlier walk); every task it reaches counts as walked, so that one chain gives
        one error."""
        chain = [t for t in stack if not t.startswith("__")] + [ident.name]
        shown = " -> ".join(chain if len(chain) <= 7 else chain[:3] + ["..."] + chain[-3:])
        if below:
            shown += f" -> ... ({below} more levels of calls inside it)"
        self.diag.error(
            f"task calls nest more than {MAX_CALL_DEPTH} deep through this call",
            ident.span,
            f"the chain of calls: {shown}; call fewer tasks inside each other",
        )
        self.walked.update(_reachable(ident.name, self.defs.tasks))

    def _args_text(self, span: SourceSpan) -> str:
        """The argument list of a call as written (from its source line)."""
        line = self.diag.line(span) or ""
        text = (
            line[span.column - 1 :]
            if span.end_line != span.line or span.end_column is None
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
    """The task calls in a body, ``repeat`` bodies included, in source order."""
    out: list[ast.CallStmt] = []
    todo = [iter(body)]
    while todo:
        stmt = next(todo[-1], None)
        if stmt is None:
            todo.pop()
        elif isinstance(stmt, ast.CallStmt):
            out.append(stmt)
        elif isinstance(stmt, ast.RepeatStmt):
            todo.append(iter(stmt.body))
    return out


def _reachable(name: str, tasks: Mapping[str, ast.TaskAst]) -> set[str]:
    """``name`` and every task its calls reach."""
    seen = {name}
    todo = [name]
    while todo:
        for call in _calls(tasks[todo.pop()].body):
            callee = call.task.name
            if callee in tasks and callee not in seen:
                seen.add(callee)
                todo.append(callee)
    return seen
