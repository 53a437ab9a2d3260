"""The semantic checker: from parsed modules to resolved definitions and checked moves.

Order of work: register every definition's name (duplicates are errors), evaluate constants,
resolve hands, objects and environment parts, then grasps (they need the hand and object),
then tasks: recursion, the ``run`` call's walk (counting moves and iterations against the
limits) and, when compiling, its expansion, and every task no ``run`` reaches (checked with
unknown parameter values).  All independent errors are collected and raised together.

A :class:`Checker` holds what was checked so far and checks further modules against it
(:meth:`Checker.define`): a program's modules are checked at once by :func:`analyse`, a REPL
session's inputs one after the other at a cost that does not grow with the session, an input
with errors being undone with :meth:`Checker.rollback`.
"""

from __future__ import annotations

from collections import ChainMap
from collections.abc import Callable, Collection, Iterator, Mapping
from pathlib import Path
from typing import Any

from msgspec import Struct, field

from dexlang.errors import SourceError, SourceErrors, UsageError
from dexlang.semantics.definitions import DefinitionReader
from dexlang.semantics.evaluate import FUNCTIONS, UNKNOWN
from dexlang.semantics.model import CheckedProgram, Definitions, Diagnostics, MovePlan
from dexlang.semantics.modules import LoadedProgram, load_program, load_source
from dexlang.semantics.tasks import NO_GRASP, Count, TaskWalker
from dexlang.semantics.values import Values
from dexlang.syntax import ast

__all__ = [
    "Analysis",
    "Checker",
    "analyse",
    "check_path",
    "check_text",
    "check_file",
    "check_source",
    "KIND_WORDS",
]

#: The word for each kind of definition, as used in messages and by the REPL.
KIND_WORDS: dict[type, str] = {
    ast.Const: "constant",
    ast.HandAst: "hand",
    ast.UrdfHandAst: "hand",
    ast.ObjectAst: "object",
    ast.GraspAst: "grasp",
    ast.TaskAst: "task",
}


class Analysis(Struct):
    """The result of checking: definitions, the program (when there is a ``run`` and no
    error) and the errors found."""

    defs: Definitions
    program: CheckedProgram | None
    errors: list[SourceError]
    sources: Mapping[str, str]

    def raise_errors(self) -> None:
        """Raise SourceErrors if any error was found."""
        if self.errors:
            raise SourceErrors(self.errors)


def _named_items(module: ast.Module) -> Iterator[tuple[ast.Ident, str, Any]]:
    """(name ident, kind word, item) for every named definition in a module."""
    for item in module.items:
        if isinstance(item, ast.EnvAst):
            for part in item.parts:
                yield part.name, part.kind.name, part
        elif isinstance(
            item, (ast.Const, ast.HandAst, ast.UrdfHandAst, ast.ObjectAst, ast.GraspAst, ast.TaskAst)
        ):
            yield item.name, KIND_WORDS[type(item)], item


def _register(modules: list[ast.Module], diag: Diagnostics, defs: Definitions) -> set[int]:
    """Fill ``defs.where``; returns the ids of items whose name is a duplicate (skipped)."""
    skipped: set[int] = set()
    for module in modules:
        for ident, kind, item in _named_items(module):
            if ident.name in FUNCTIONS:
                diag.error(f"'{ident.name}' is a built-in function and cannot be redefined", ident.span)
                skipped.add(id(item))
            elif ident.name in defs.where:
                other_kind, other = defs.where[ident.name]
                diag.error(
                    f"'{ident.name}' is already defined",
                    ident.span,
                    f"the {other_kind} '{ident.name}' is defined at {other}",
                )
                skipped.add(id(item))
            else:
                defs.where[ident.name] = (kind, item.span)
    return skipped


def _items(modules: list[ast.Module], kinds: tuple[type, ...], skipped: set[int]) -> Iterator[Any]:
    for module in modules:
        for item in module.items:
            if isinstance(item, ast.EnvAst) and ast.EnvAst in kinds:
                yield from (p for p in item.parts if id(p) not in skipped)
            elif isinstance(item, kinds) and id(item) not in skipped:
                yield item


def _resolve(
    modules: list[ast.Module], diag: Diagnostics, defs: Definitions, skipped: set[int]
) -> list[ast.TaskAst]:
    """Resolve the modules' definitions into ``defs``; returns the tasks added."""
    reader = DefinitionReader(diag, defs)
    values = Values(diag)
    for const in _items(modules, (ast.Const,), skipped):
        q = values.eval(const.value, defs.consts)
        # a constant whose value failed (its error is reported) is known to exist: its uses
        # are checked with an unknown value instead of each reporting "unknown name"
        defs.consts[const.name.name] = q if q is not None else UNKNOWN
    builders: list[tuple[tuple[type, ...], Callable[[Any], Any], dict[str, Any]]] = [
        ((ast.HandAst,), reader.hand, defs.hands),
        ((ast.UrdfHandAst,), reader.urdf_hand, defs.hands),
        ((ast.ObjectAst,), reader.object, defs.objects),
        ((ast.EnvAst,), reader.env_part, defs.environment),
        ((ast.GraspAst,), reader.grasp, defs.grasps),  # last: grasps need the hand and object
    ]
    for kinds, build, table in builders:
        for node in _items(modules, kinds, skipped):
            built = build(node)
            if built is not None:
                table[built.name] = built
    tasks = list(_items(modules, (ast.TaskAst,), skipped))
    for task in tasks:
        _check_params(task, diag)
        defs.tasks[task.name.name] = task
    return tasks


def _check_params(task: ast.TaskAst, diag: Diagnostics) -> None:
    seen: set[str] = set()
    for param in task.params:
        if param.name.name in seen:
            diag.error(f"parameter '{param.name.name}' is given twice", param.name.span)
        seen.add(param.name.name)


def _runs(modules: list[ast.Module], main: ast.Module | None, diag: Diagnostics, defs: Definitions) -> None:
    for module in modules:
        for item in module.items:
            if not isinstance(item, ast.RunAst):
                continue
            if module is not main:
                diag.error(
                    "'run' in an imported module",
                    item.span,
                    "only the program's main file may run a task; imported modules are libraries",
                )
            elif defs.runs:
                diag.error(
                    "a program has at most one 'run'",
                    item.span,
                    f"the first 'run' is at line {defs.runs[0].span.line}",
                )
            else:
                defs.runs.append(item)


def _one(defs: Definitions, diag: Diagnostics, run: ast.RunAst) -> bool:
    ok = True
    for word, table, hint in (
        ("hand", defs.hands, "add 'use hands.karlsruhe' or define a hand"),
        (
            "object",
            defs.objects,
            "define the object, e.g. 'object peg { cylinder radius 9 mm "
            "length 120 mm mass 50 g at (0, 0, -160) mm }'",
        ),
    ):
        declared = [n for n, (k, _) in defs.where.items() if k == word]
        if len(declared) != 1:
            names = f" ({', '.join(declared)})" if declared else ""
            diag.error(
                f"a program that runs needs exactly one {word}; found {len(declared)}{names}",
                run.span,
                hint if not declared else None,
            )
            ok = False
        elif not table:
            ok = False
    return ok


class _Mark(Struct, frozen=True):
    """The sizes of a :class:`Checker`'s tables at some point (see :meth:`Checker.mark`)."""

    sizes: tuple[int, ...]
    memo: dict[tuple, tuple[str, Count]]
    memo_size: int


class Checker(Struct):
    """Definitions checked so far, which further modules are checked against."""

    defs: Definitions = field(default_factory=Definitions)
    #: text of every module defined, by file name (for errors at spans made without a text)
    sources: dict[str, str] = field(default_factory=dict)
    #: tasks in a cycle of calls (reported), and tasks whose calls were searched for cycles
    recursive: set[str] = field(default_factory=set)
    searched: set[str] = field(default_factory=set)
    #: the check walk's results per call (task, argument values, grasp): definitions never
    #: change once checked, so they stay valid as more modules come
    memo: dict[tuple, tuple[str, Count]] = field(default_factory=dict)

    def _tables(self) -> tuple[dict, ...]:
        d = self.defs
        return (d.consts, d.hands, d.objects, d.environment, d.grasps, d.tasks, d.where, self.sources)

    def mark(self) -> _Mark:
        """The state to :meth:`rollback` to (definitions are only ever added)."""
        return _Mark(
            tuple(len(t) for t in self._tables()) + (len(self.defs.runs),), self.memo, len(self.memo)
        )

    def rollback(self, mark: _Mark) -> None:
        """Forget everything defined since ``mark`` (at a cost of what was added)."""
        *sizes, runs = mark.sizes
        for table, size in zip(self._tables(), sizes):
            while len(table) > size:
                name, _ = table.popitem()  # dicts keep insertion order: the newest go first
                if table is self.defs.tasks:
                    # cycles and searches found since the mark involve only tasks added since
                    self.recursive.discard(name)
                    self.searched.discard(name)
        del self.defs.runs[runs:]
        self.memo = mark.memo
        while len(self.memo) > mark.memo_size:
            self.memo.popitem()

    def diagnostics(self, extra: dict[str, str] | None = None) -> Diagnostics:
        """A collector of errors that finds source lines in the checked modules and ``extra``."""
        return Diagnostics(ChainMap(extra, self.sources) if extra else self.sources)

    def define(
        self, modules: list[ast.Module], diag: Diagnostics, *, main: ast.Module | None
    ) -> list[ast.TaskAst]:
        """Register and resolve the definitions of ``modules`` (dependencies first), keep their
        ``run`` s (only ``main`` may have one) and search their tasks' calls for cycles;
        returns the tasks they add, which are yet to be walked."""
        for module in modules:
            self.sources[module.file] = module.text
        skipped = _register(modules, diag, self.defs)
        tasks = _resolve(modules, diag, self.defs, skipped)
        _runs(modules, main, diag, self.defs)
        self.walker(diag).check_recursion([t.name.name for t in tasks], self.searched)
        return tasks

    def walker(self, diag: Diagnostics, *, compile_mode: bool = False) -> TaskWalker:
        """A task walker over the definitions (check mode shares :attr:`memo`)."""
        walker = TaskWalker(
            diag, self.defs, compile_mode=compile_mode, memo=None if compile_mode else self.memo
        )
        walker.recursive = self.recursive
        return walker

    def moves(
        self,
        run: ast.RunAst,
        diag: Diagnostics,
        walker: TaskWalker,
        *,
        compile_mode: bool,
        grasp: str = NO_GRASP,
    ) -> list[MovePlan] | None:
        """Walk ``run`` with ``walker`` (check mode) from ``grasp`` (``walker.grasp`` is then
        the grasp it ends with); when compiling and nothing is wrong so far, expand it.  None
        when the program cannot run (reported)."""
        if not _one(self.defs, diag, run):
            return None
        checked = walker.run(run, grasp)
        if checked is None or not compile_mode or diag.errors:
            return checked
        return self.walker(diag, compile_mode=True).run(run, grasp)

    def check_alone(self, tasks: list[ast.TaskAst], diag: Diagnostics, walked: Collection[str] = ()) -> None:
        """Check each of ``tasks`` not in ``walked`` on its own (unknown parameter values)."""
        alone = self.walker(diag)
        for task in tasks:
            if task.name.name not in walked:
                alone.check_alone(task)

    def recheck(self, modules: list[ast.Module], diag: Diagnostics) -> None:
        """Check the grasps and tasks of ``modules`` (defined earlier) again, against a hand or
        object that changed since: what a checking of all modules at once would report."""
        reader = DefinitionReader(diag, self.defs)
        for grasp in _items(modules, (ast.GraspAst,), set()):
            reader.grasp(grasp)
        self.memo = {}
        self.check_alone(list(_items(modules, (ast.TaskAst,), set())), diag)

    def program(self, file: str, moves: list[MovePlan]) -> CheckedProgram:
        """The checked program of ``moves`` (``moves()`` made sure of one hand and object)."""
        defs = self.defs
        assert defs.hand is not None and defs.object is not None
        return CheckedProgram(
            file, defs.hand, defs.object, tuple(defs.environment.values()), dict(defs.grasps), tuple(moves)
        )


def analyse(
    modules: list[ast.Module],
    errors: list[SourceError],
    *,
    main: ast.Module | None,
    compile_mode: bool,
    run: ast.RunAst | None = None,
    sources: dict[str, str] | None = None,
) -> Analysis:
    """Check parsed modules (dependencies first).

    ``main``: the module whose ``run`` is the program's (None: every ``run`` is an error);
    ``run``: a run call that overrides the program's own; ``sources``: text of extra files
    (e.g. where ``run`` was typed) for rendering errors.
    """
    checker = Checker()
    diag = checker.diagnostics(sources)
    for err in errors:
        diag.add(err)
    tasks = checker.define(modules, diag, main=main)
    defs = checker.defs
    walker = checker.walker(diag)
    target = run if run is not None else (defs.runs[0] if defs.runs else None)
    moves = None if target is None else checker.moves(target, diag, walker, compile_mode=compile_mode)
    checker.check_alone(tasks, diag, walker.walked)
    program = None
    if target is not None and moves is not None and not diag.errors:
        program = checker.program(main.file if main is not None else target.span.file, moves)
    return Analysis(defs, program, diag.errors, diag.sources)


def check_path(path: Path, *, compile_mode: bool) -> Analysis:
    """Load ``path`` with its imports and check it (syntax errors raise SourceErrors)."""
    if not path.is_file():
        raise UsageError(f"no such file: {path}")
    loaded: LoadedProgram = load_program(path)
    return analyse(loaded.modules, loaded.errors, main=loaded.main, compile_mode=compile_mode)


def check_text(text: str, filename: str, base_dir: str | Path, *, compile_mode: bool) -> Analysis:
    """Check source text (not from a file); imports by path resolve against ``base_dir``."""
    loaded, _ = load_source(text, filename, Path(base_dir).resolve())
    return analyse(loaded.modules, loaded.errors, main=loaded.main, compile_mode=compile_mode)


def check_file(path: str | Path) -> None:
    """Check a program or library file; raises SourceErrors listing every error found."""
    check_path(Path(path), compile_mode=False).raise_errors()


def check_source(text: str, filename: str = "<input>", base_dir: str | Path = ".") -> None:
    """Check program or library text; raises SourceErrors listing every error found."""
    check_text(text, filename, base_dir, compile_mode=False).raise_errors()
