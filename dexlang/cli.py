"""The ``dex`` command line: ``dex check FILE...`` and ``dex compile FILE --json OUT``.

Each subcommand is registered by a function ``add(subparsers)`` that adds its parser and sets
``handler`` (``handler(args) -> int``) as the parser default; :data:`REGISTRARS` lists them, and
further front ends (``run``, ``repl``, ``preview``) register the same way, e.g.
``register(dexlang.preview.cli.add_parser)``.  The front ends' registrars are
:class:`FrontEnd` s, ``module:function`` names imported when their subcommand is built, and
``dex NAME ...`` builds only the parser of NAME (:func:`build_parser` with ``command``), so that
a command starts without importing (or building the parsers of) the others; ``dex --help`` and
a command line that does not start with a known command build them all.  Exit statuses: 0 ok,
1 program errors, 2 usage errors.  A :class:`~dexlang.errors.DexError` is printed without a
traceback; any other exception is a bug and is reported as an internal error (exit status 3;
the traceback only with ``DEX_DEBUG=1``).  Paths are checked (:mod:`dexlang.paths`) before any
work: inputs must exist, outputs must be writable.  Standard output and error never fail on
characters their encoding lacks: they are written as backslash escapes.
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from importlib import import_module
from pathlib import Path
from typing import Any, NoReturn, TextIO

from dexlang import __version__
from dexlang.errors import DexError, UsageError

__all__ = ["main", "entry", "work_begins", "build_parser", "register", "FrontEnd", "REGISTRARS", "summary"]

Registrar = Callable[[Any], Any]

#: Functions that add a subcommand to the ``dex`` parser, in help order.
REGISTRARS: list[Registrar] = []

#: The registrar of each subcommand whose name is known before it is built.
_BY_COMMAND: dict[str, Registrar] = {}


def register(registrar: Registrar, command: str | None = None) -> Registrar:
    """Add a subcommand registrar (usable as a decorator); each is applied once.  ``command``
    (or a :class:`FrontEnd`'s own) names the subcommand it adds: ``dex COMMAND ...`` then builds
    that registrar's parser alone."""
    if registrar not in REGISTRARS:
        REGISTRARS.append(registrar)
    command = command or getattr(registrar, "command", None)
    if command is not None:
        _BY_COMMAND[command] = registrar
    return registrar


class FrontEnd:
    """The registrar of the subcommand ``command``: the function ``target``
    (``"package.module:function"``), imported only when the subcommand's parser is built."""

    def __init__(self, command: str, target: str) -> None:
        self.command = command
        self.target = target

    def __call__(self, subparsers: Any) -> Any:
        """Import the registrar and add the subcommand to ``subparsers``."""
        module, function = self.target.split(":")
        return getattr(import_module(module), function)(subparsers)

    def __repr__(self) -> str:
        return f"FrontEnd({self.command!r}, {self.target!r})"


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are :class:`UsageError` s (exit status 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        """Report a bad command line as a usage error."""
        raise UsageError(f"{message}\n{self.format_usage().rstrip()}")


def _existing(paths: Sequence[str]) -> list[Path]:
    from dexlang.paths import input_file

    return [input_file(name) for name in paths]


# ---------------------------------------------------------------------- dex check


def add_check(subparsers: Any) -> argparse.ArgumentParser:
    """``dex check FILE...``: check programs and libraries, print ``ok: FILE`` or the errors."""
    parser = subparsers.add_parser(
        "check",
        help="check programs and libraries for errors",
        description="Check each FILE (a program or a library): the language (names, units, "
        "ranges, guards that can never hold) and the pre-flight physics that needs no hand model "
        "(the object does not start inside the environment).  --kinematics loads the hand too and "
        "checks the first grasp: every contact within reach and the joint limits, no finger or "
        "fingertip inside the environment, and how far each finger's joints are from their limits.",
    )
    parser.add_argument("files", nargs="+", metavar="FILE", help=".dex files")
    parser.add_argument(
        "--kinematics",
        action="store_true",
        help="also load the hand model (Pinocchio) and check the first grasp's reach and joint margins",
    )
    parser.set_defaults(handler=run_check)
    return parser


def run_check(args: argparse.Namespace) -> int:
    """Handler of ``dex check``."""
    from dexlang.semantics import check_path  # not the compiler: checking needs no scipy

    status = 0
    for path in _existing(args.files):
        try:
            analysis = check_path(path, compile_mode=args.kinematics)  # --kinematics compiles it
            analysis.raise_errors()
            report = _preflight(analysis, kinematics=args.kinematics)
        except DexError as err:
            print(err.render(), file=sys.stderr)
            status = max(status, err.exit_status)
        else:
            print(f"ok: {path}")
            for line in report:
                print(line)
    return status


def _preflight(analysis: Any, *, kinematics: bool) -> list[str]:
    """The pre-flight physics of a checked program (nothing for a library): the object's start
    without a hand model; with ``kinematics`` the first grasp through the hand model (its lines)."""
    from dexlang.errors import PhysicsError
    from dexlang.semantics.model import Diagnostics

    checked = analysis.program
    if checked is None:
        return []
    try:
        if not kinematics:
            from dexlang.runtime.preflight import check_object_start
            from dexlang.runtime.world import World

            pose = checked.object.pose
            check_object_start(World(checked.environment, checked.object), pose.position, pose.rotation)
            return []
        from dexlang.compiler import compile_checked
        from dexlang.kinematics import HandModel
        from dexlang.runtime.preflight import initial_grasp_report

        program = compile_checked(checked, analysis.sources)
        return initial_grasp_report(HandModel.from_def(program.hand, Path(program.file).parent), program)
    except PhysicsError as err:
        if err.span is not None and err.source_line is None:
            err.source_line = Diagnostics(analysis.sources).line(err.span)
        raise


# ---------------------------------------------------------------------- dex compile


def add_compile(subparsers: Any) -> argparse.ArgumentParser:
    """``dex compile FILE [--json OUT]``: compile a program and print a summary of its moves."""
    parser = subparsers.add_parser(
        "compile",
        help="compile a program to its intermediate form",
        description="Compile FILE and print a summary per move; --json writes the compiled "
        "form (format dexlang.compiled/1, SI units).",
    )
    parser.add_argument("file", metavar="FILE", help="the .dex program")
    parser.add_argument(
        "--json", metavar="OUT", help="write the compiled form as JSON ('-' for standard output)"
    )
    parser.set_defaults(handler=run_compile)
    return parser


def run_compile(args: argparse.Namespace) -> int:
    """Handler of ``dex compile``."""
    from dexlang.compiler import compile_file
    from dexlang.paths import output_file

    (path,) = _existing([args.file])
    if args.json is not None:
        output_file(args.json, "--json")
    program = compile_file(path)
    text_out = sys.stderr if args.json == "-" else sys.stdout
    print(summary(program), file=text_out)
    if args.json is not None:
        from dexlang.output import write_json

        write_json(program.to_json(), args.json, text_out)
    return 0


def _move_line(move: Any) -> str:
    law = move.motion.time_law
    steps = len(move.trajectory.times) - 1
    area = move.force.area
    forces = []
    if move.force.weight:
        forces.append("weight")
    if area is not None:
        forces.append(f"area {len(area.vertices)} vertices")
    if move.force.spectrum is not None:
        forces.append(f"spectrum({move.force.spectrum.hole}, {move.force.spectrum.runs} runs)")
    extra = ""
    from dexlang.compiled.ir import CompliantSpec, GuardedSpec, condition_text

    if isinstance(move.spec, GuardedSpec):
        sensor = move.spec.sensor
        extra = f"  until {condition_text(sensor.condition)}"
        if sensor.timeout is not None:
            extra += f" timeout {sensor.timeout:g} s"
        if sensor.accept_miss:
            extra += " else continue"
    if isinstance(move.spec, CompliantSpec):
        k = move.spec.stiffness
        extra = f"  stiffness {k.lateral / 1000:g} N/mm, {k.angular * 1000:g} N*mm/rad"
        if move.spec.hole:
            extra += f" into {move.spec.hole}"
    return (
        f"  {move.index:3d} {move.kind.value:<14} {move.motion.kind:<9} in "
        f"{move.motion.frame:<6} {law.duration:8.3f} s {steps:6d} steps  "
        f"force {' + '.join(forces) or 'none'}{extra}"
    )


def summary(program: Any) -> str:
    """A short human summary of a compiled :class:`~dexlang.compiled.ir.Program`."""
    obj = program.object
    lines = [
        f"{program.file}: hand {program.hand.name} ({len(program.hand.fingers)} fingers), "
        f"object {obj.name} ({obj.shape.value}, {obj.mass * 1000:g} g), "
        f"{len(program.environment)} environment part(s), {len(program.grasps)} grasp(s), "
        f"{len(program.moves)} move(s)",
    ]
    lines.extend(_move_line(m) for m in program.moves)
    return "\n".join(lines)


# ---------------------------------------------------------------------- front ends
# ``dex run`` (runtime), ``dex grasps``, ``dex sweep``, ``dex repl``, ``dex preview``, ``dex show`` and
# ``dex lsp``: their registrars import nothing heavy, so ``dex --help`` starts without numpy-heavy
# stages, Dask, Viser or pygls; and ``dex check`` does not even import them.

register(add_check, "check")
register(add_compile, "compile")
register(FrontEnd("run", "dexlang.runtime.cli:add_parser"))
register(FrontEnd("grasps", "dexlang.grasps.cli:add_parser"))
register(FrontEnd("sweep", "dexlang.sweep.cli:add_parser"))
register(FrontEnd("repl", "dexlang.repl.cli:add_parser"))
register(FrontEnd("preview", "dexlang.preview.cli:add_parser"))
register(FrontEnd("show", "dexlang.handview.cli:add_parser"))
register(FrontEnd("lsp", "dexlang.lsp.cli:add_parser"))


# ---------------------------------------------------------------------- main


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``dex`` parser with every registered subcommand, or only with ``command``'s when that
    is a known subcommand (the parser of ``dex command ...``: the same parse, the same errors,
    without building the others)."""
    parser = _Parser(
        prog="dex", description="dexlang: task-level programming of dextrous multi-finger robot hands"
    )
    parser.add_argument("--version", action="version", version=f"dexlang {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=_Parser)
    only = _BY_COMMAND.get(command) if command is not None else None
    for registrar in [only] if only is not None else REGISTRARS:
        registrar(subparsers)
    return parser


def _command(argv: Sequence[str] | None) -> str | None:
    """The subcommand a command line starts with (``None`` for ``--help``, ``--version``...)."""
    words = sys.argv[1:] if argv is None else argv
    return words[0] if words and not words[0].startswith("-") else None


def _tolerant_streams() -> None:
    """Standard output and error write what their encoding cannot hold as escapes (a file
    name in another script under ``PYTHONIOENCODING=ascii``) instead of failing."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors="backslashreplace")


def main(argv: Sequence[str] | None = None, *, stderr: TextIO | None = None) -> int:
    """Run ``dex`` with ``argv`` (default: the process's arguments); returns the exit status."""
    _tolerant_streams()
    err = stderr or sys.stderr
    try:
        args = build_parser(_command(argv)).parse_args(argv)
        return int(args.handler(args))
    except DexError as exc:
        print(exc.render(), file=err)
        return exc.exit_status
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0)
    except KeyboardInterrupt:
        print("interrupted", file=err)
        return 130
    except BrokenPipeError:  # the reader of our output went away (dex compile ... | head)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as exc:
        print(
            f"internal error: {type(exc).__name__}: {exc}\n"
            "this is a bug in dexlang; please report it with the program that caused it "
            "(set DEX_DEBUG=1 for the traceback)",
            file=err,
        )
        if os.environ.get("DEX_DEBUG"):
            traceback.print_exc(file=err)
        return 3


#: The commands whose work is over when :func:`main` returns: every file they write is closed
#: by then and they leave no server, worker or thread behind.
_DONE_AT_RETURN = frozenset({"check", "compile", "run", "show"})
#: The short commands that run without the cyclic collector (see :func:`entry`).
_WITHOUT_COLLECTOR = frozenset({"check", "compile"})
#: The commands that start without it and turn it on when their work begins (:func:`work_begins`).
_COLLECTOR_AFTER_START = frozenset({"run"})


class _Start:
    """How :func:`entry` started the command: without the cyclic collector, to be turned on by
    :func:`work_begins`."""

    without_collector = False


def work_begins() -> None:
    """A command's start is over: its modules are imported and its program is checked and
    compiled.  If :func:`entry` started the command without the cyclic collector, what the start
    made is frozen (:func:`gc.freeze`: no later collection traverses it again) and the collector
    is turned on for the work.  Otherwise (``main`` called in-process) nothing changes.

    Why: the start of ``dex run`` allocates about 50,000 lasting objects (modules, Lark's tables,
    the AST, the compiled program, Pinocchio's model) and 450-800 in garbage cycles, yet it took
    about 130 collections, 45-80 ms of its 0.3-0.5 s, one of them a full collection of 15-40 ms."""
    if _Start.without_collector:
        _Start.without_collector = False
        gc.freeze()
        gc.enable()


def entry() -> NoReturn:
    """The ``dex`` console script and ``python -m dexlang``: :func:`main` with the process's
    arguments, then exit with its status.

    After ``dex check``, ``compile``, ``run`` and ``show`` the objects the command made are
    frozen (:func:`gc.freeze`) before the interpreter exits: its final collection would otherwise
    traverse all of them (numpy's, Lark's tables, the AST, the plan: about 20 ms after a check,
    70 ms after a plan) to free what the end of the process frees anyway.  Nothing is lost: the
    command's files are closed when ``main`` returns, the standard streams are flushed and the
    ``atexit`` functions run as at any exit.  :func:`main` itself (called in-process by tests and by
    programs that embed dexlang) leaves the collector alone.

    ``dex check`` and ``dex compile`` run without the cyclic collector (:func:`gc.disable`):
    what they allocate - modules, Lark's tables, the AST, the checked program - stays alive to
    the end, and their garbage in cycles is a few hundred objects (415 after checking
    ``peg_in_hole.dex``), so the collections during their imports and checks (a dozen, about
    10-15 ms) found nothing to free.  ``dex run`` starts without it too and turns it on when
    its planning begins (:func:`work_begins`)."""
    command = _command(None)
    if command in _WITHOUT_COLLECTOR or command in _COLLECTOR_AFTER_START:
        gc.disable()
        _Start.without_collector = command in _COLLECTOR_AFTER_START
    status = main()
    if command in _DONE_AT_RETURN:
        gc.freeze()
    sys.exit(status)
