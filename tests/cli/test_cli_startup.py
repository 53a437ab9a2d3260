"""What ``dex check`` and ``dex run`` import before they work (issue 15, start-up): each command
runs in a fresh process, which then reports ``sys.modules``.

``dex check`` loads neither a hand model (Pinocchio) nor any of scipy, nor the stages after the
checker, nor the other subcommands' front ends; ``dex check --kinematics`` adds the hand model
and still no scipy; ``dex run`` has, when its plan starts (``Executor.run`` entered: the program
compiled, the hand model built), imported Pinocchio but no scipy: scipy's parts are imported by
the steps that use them (the rolling solver's ``dposv`` at the first step, splines and rotations
at the moves that need them).  A finished command's objects are frozen before the process
exits (no final traversal by the garbage collector), with the ``atexit`` functions still run and
the files complete; a check and a compile run without the cyclic collector, having little
garbage in cycles, and so does the start of ``dex run``, which turns it on, with what the start
made frozen, when its plan starts.  The times are in ``benchmarks/cli/bench_startup.py``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "programs" / "peg_in_hole.dex"
BULB = ROOT / "programs" / "light_bulb.dex"

#: Packages ``dex check`` must not import (a module counts when its name starts with one).
NOT_IN_CHECK = (
    "pinocchio",
    "scipy",
    "matplotlib",
    "rich",
    "dask",
    "distributed",
    "viser",
    "pygls",
    "orjson",
    "dexlang.compiler",
    "dexlang.kinematics",
    "dexlang.forces",
    "dexlang.insertion",
    "dexlang.plan",
    "dexlang.grasps",
    "dexlang.sweep",
    "dexlang.repl",
    "dexlang.preview",
    "dexlang.lsp",
    "dexlang.handview",
    "dexlang.runtime.cli",
    "dexlang.runtime.executor",
    "dexlang.runtime.moves",
)

_MODULES_AFTER = (
    "import json, sys\n"
    "from dexlang.cli import main\n"
    "status = main(sys.argv[1:])\n"
    "print(json.dumps({'status': status, 'modules': sorted(sys.modules)}))\n"
)

#: ``dex run FILE`` stopped where its plan starts, reporting the modules imported by then.
_RUN_UNTIL_PLAN = (
    "import json, os, sys\n"
    "from dexlang.runtime import executor\n"
    "def stop(self):\n"
    "    print(json.dumps({'status': None, 'modules': sorted(sys.modules)}))\n"
    "    sys.stdout.flush()\n"
    "    os._exit(0)\n"
    "executor.Executor.run = stop\n" + _MODULES_AFTER
)


def python(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """``python ARGS`` in a fresh process in the checkout, its output captured."""
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=ROOT, timeout=timeout, check=False
    )


def imported(code: str, *args: str) -> tuple[int | None, set[str]]:
    """The exit status of ``code`` run with ``args`` in a fresh process and its modules then."""
    done = python("-c", code, *args)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.splitlines()[-1])
    return report["status"], set(report["modules"])


def among(modules: set[str], packages: tuple[str, ...]) -> list[str]:
    """The modules of ``modules`` that are (in) one of ``packages``."""
    return sorted(m for m in modules if any(m == p or m.startswith(p + ".") for p in packages))


@pytest.mark.parametrize("program", [PEG, BULB], ids=lambda p: p.name)
def test_check_imports_no_hand_model_no_scipy_and_no_later_stage(program: Path) -> None:
    status, modules = imported(_MODULES_AFTER, "check", str(program))
    assert status == 0
    assert among(modules, NOT_IN_CHECK) == []
    assert {"numpy", "lark", "dexlang.semantics.checker", "dexlang.runtime.preflight"} <= modules


def test_check_with_kinematics_adds_the_hand_model_but_no_scipy() -> None:
    status, modules = imported(_MODULES_AFTER, "check", "--kinematics", str(PEG))
    assert status == 0
    assert {"pinocchio", "dexlang.kinematics.hand_model", "dexlang.compiler"} <= modules
    assert among(modules, ("scipy", "dexlang.runtime.executor", "dexlang.forces.robust_lp")) == []


def test_run_has_the_hand_model_and_no_scipy_when_its_plan_starts() -> None:
    _, modules = imported(_RUN_UNTIL_PLAN, "run", str(PEG))
    assert {"pinocchio", "dexlang.kinematics.grasp_geometry", "dexlang.runtime.executor"} <= modules
    assert among(modules, ("scipy", "matplotlib", "rich", "dask", "viser", "pygls")) == []
    assert among(modules, ("dexlang.sweep", "dexlang.repl", "dexlang.preview", "dexlang.lsp")) == []
    # the plan's records, but not its writer and reader (imported when the plan is written)
    assert "dexlang.plan.records" in modules
    assert among(modules, ("dexlang.plan.writer", "dexlang.plan.reader", "orjson")) == []


def test_a_command_imports_no_other_commands_front_end() -> None:
    _, modules = imported(_MODULES_AFTER, "show", "hand", "karlsruhe")
    assert "dexlang.handview.cli" in modules
    fronts = ("dexlang.runtime.cli", "dexlang.grasps.cli", "dexlang.sweep", "dexlang.repl", "dexlang.preview")
    assert among(modules, (*fronts, "dexlang.lsp", "scipy")) == []


_FROZEN_AT_EXIT = (
    "import atexit, gc, sys\n"
    "atexit.register(lambda: print('frozen', gc.get_freeze_count() > 0))\n"
    "sys.argv = ['dex', *sys.argv[1:]]\n"
    "from dexlang.cli import entry\n"
    "entry()\n"
)


@pytest.mark.parametrize(
    ("argv", "frozen"),
    [
        (["check", str(PEG)], True),
        (["compile", str(BULB)], True),
        (["lsp", "--help"], False),
        (["check"], True),
    ],
    ids=["check", "compile", "lsp", "usage-error"],
)
def test_the_objects_of_a_finished_command_are_frozen_before_the_exit(argv: list[str], frozen: bool) -> None:
    done = python("-c", _FROZEN_AT_EXIT, *argv)
    assert done.stdout.splitlines()[-1] == f"frozen {frozen}"  # atexit functions still run
    assert done.returncode == (2 if argv == ["check"] else 0), done.stderr
    if argv[0] == "compile":
        assert done.stdout.startswith("programs/light_bulb.dex: hand karlsruhe (3 fingers), object bulb")


def test_a_plan_written_by_a_finished_command_is_complete(tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    done = python("-m", "dexlang", "run", str(BULB), "--json", str(out), timeout=300)
    assert done.returncode == 0, done.stderr
    plan = json.loads(out.read_text(encoding="utf-8"))
    assert plan["format"] == "dexlang.plan/1" and len(plan["steps"]) > 100


_COLLECTOR_AT_EXIT = (
    "import atexit, gc, sys\n"
    "atexit.register(lambda: print('collector', gc.isenabled()))\n"
    "sys.argv = ['dex', *sys.argv[1:]]\n"
    "from dexlang.cli import entry\n"
    "entry()\n"
)
#: ``main`` (which leaves the collector alone) run with the collector off; then what it left in
#: reference cycles.
_GARBAGE_AFTER = (
    "import gc, sys\n"
    "gc.disable()\n"
    "from dexlang.cli import main\n"
    "status = main(sys.argv[1:])\n"
    "print('garbage', gc.collect())\n"
)


@pytest.mark.parametrize(
    ("argv", "without"),
    [(["check", str(PEG)], True), (["compile", str(BULB)], True), (["lsp", "--help"], False)],
    ids=["check", "compile", "lsp"],
)
def test_check_and_compile_run_without_the_collector_and_leave_little_garbage(
    argv: list[str], without: bool
) -> None:
    """What a check or a compile leaves in reference cycles is a few hundred objects, so they run
    without the cyclic collector; a command that may run long (a server) keeps it."""
    done = python("-c", _COLLECTOR_AT_EXIT, *argv)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == f"collector {not without}"
    if without:
        done = python("-c", _GARBAGE_AFTER, *argv)
        assert done.returncode == 0, done.stderr
        garbage = int(done.stdout.splitlines()[-1].split()[1])
        assert 0 < garbage < 2000


#: ``dex run FILE`` through ``entry`` (or ``main`` with ``main`` as the first argument), stopped
#: where its plan starts: is the collector on, and is what the start made frozen?
_COLLECTOR_AT_PLAN = (
    "import gc, os, sys\n"
    "from dexlang.runtime import executor\n"
    "def stop(self):\n"
    "    print('collector', gc.isenabled(), 'frozen', gc.get_freeze_count() > 0)\n"
    "    sys.stdout.flush()\n"
    "    os._exit(0)\n"
    "executor.Executor.run = stop\n"
    "from dexlang.cli import entry, main\n"
    "if sys.argv[1] == 'main':\n"
    "    main(sys.argv[2:])\n"
    "sys.argv = ['dex', *sys.argv[1:]]\n"
    "entry()\n"
)
#: The start of ``dex run FILE`` without the collector, then what it left in reference cycles.
_GARBAGE_AT_PLAN = (
    "import gc, os, sys\n"
    "gc.disable()\n"
    "from dexlang.runtime import executor\n"
    "def stop(self):\n"
    "    print('garbage', gc.collect())\n"
    "    sys.stdout.flush()\n"
    "    os._exit(0)\n"
    "executor.Executor.run = stop\n"
    "from dexlang.cli import main\n"
    "main(sys.argv[1:])\n"
)


@pytest.mark.parametrize("program", [PEG, BULB], ids=lambda p: p.name)
def test_run_starts_without_the_collector_and_plans_with_it_and_the_start_frozen(program: Path) -> None:
    """The start of ``dex run`` (imports, check, compile, hand model) runs without the cyclic
    collector: it leaves a few hundred objects in cycles, which its freezing keeps.  Its planning
    runs with the collector on; ``main`` called in-process leaves the collector alone."""
    done = python("-c", _COLLECTOR_AT_PLAN, "run", str(program))
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "collector True frozen True"
    done = python("-c", _COLLECTOR_AT_PLAN, "main", "run", str(program))
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "collector True frozen False"
    done = python("-c", _GARBAGE_AT_PLAN, "run", str(program))
    assert done.returncode == 0, done.stderr
    garbage = int(done.stdout.splitlines()[-1].split()[1])
    assert 0 < garbage < 2000
