"""Start-up time of ``dex check`` and of ``dex run`` before its first step (issue 15).

    .venv/bin/python benchmarks/cli/bench_startup.py [--runs 10] [--baseline DIR] [--bytecode both]

Every figure is the best of ``--runs`` whole-process runs (wall time, spawn to exit), the
cases interleaved run by run (this VM's speed drifts by +-25 % from minute to minute; the best of
interleaved runs compares like with like).  Printed per source tree and bytecode mode, with the
goal beside each figure:

* ``python -c pass`` and ``python -c "import numpy"``: the floor every command stands on;
* ``dex check programs/peg_in_hole.dex`` and ``dex check programs/light_bulb.dex`` (goal:
  0.2 s each);
* ``import pinocchio`` (beyond numpy) and the hand model: what ``dex run`` may add to the check;
* ``dex run programs/peg_in_hole.dex`` up to the start of its plan (``Executor.run`` entered:
  read, checked, compiled, hand model built, every module the planner imports at its top
  imported) and up to its first recorded chunk of steps (the first progress callback).  The
  process stops itself there (``os._exit``), through a probe that replaces those two methods
  before calling ``dexlang.cli.entry`` (the ``dex`` script's own function, so with its handling of
  the cyclic collector); ``dex`` has no flag for it.  Goal for the start of the
  plan: the check's time plus the hand model (pinocchio's import, building the model) plus
  compiling the moves, the last two measured inside the same probe.

Source trees: this checkout, and ``--baseline DIR``, another checkout of dexlang (e.g.
``git worktree add /tmp/base d764d81`` or ``git archive d764d81 | tar -x -C /tmp/base``).
Each tree's ``dexlang/``, ``grammar/``, ``stdlib/`` and ``programs/`` are copied into a temporary
folder and run from there.  Bytecode modes: ``cached`` (a warm-up run writes dexlang's
``__pycache__``, as any installed or once-run dexlang has) and ``none`` (``PYTHONDONTWRITEBYTECODE=1``
and no ``__pycache__``: every dexlang module is compiled from source at each start, as in a
checkout run only with that variable set; the installed libraries keep their bytecode).

Last, the modules each command imports (``sys.modules`` at the check's end and at the start of
the plan), so that what changed between the trees is visible: ``--modules`` prints them.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["main"]

ROOT = Path(__file__).resolve().parents[2]
PEG = "programs/peg_in_hole.dex"
BULB = "programs/light_bulb.dex"
_COPIED = ("dexlang", "grammar", "stdlib", "programs")

#: ``python -c`` of ``dex run FILE`` that stops at the plan's start (``plan``) or at the first
#: recorded chunk (``chunk``) and prints, as JSON, the in-process time of compiling the program
#: and of building the hand model (s) and the modules imported by then.
_RUN_PROBE = r"""
import gc, json, os, sys, time
stop_at, file = sys.argv[1], sys.argv[2]
from dexlang import cli
if "run" in getattr(cli, "_COLLECTOR_AFTER_START", ()):  # as entry() will: the probe's imports too
    gc.disable()
from dexlang import compiler
from dexlang.kinematics import hand_model
from dexlang.runtime import executor, progress
from dexlang.semantics import checker
spans = {"compile": 0.0, "check": 0.0, "hand": 0.0}
def timed(owner, name, key):
    inner = getattr(owner, name)
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            spans[key] += time.perf_counter() - start
    setattr(owner, name, wrapper)
timed(compiler, "compile_file", "compile")
timed(compiler, "check_path", "check")
timed(hand_model.HandModel, "from_def", "hand")  # a bound classmethod, kept as a plain function
def stop(*args, **kwargs):
    print(json.dumps({**spans, "modules": sorted(sys.modules)}))
    sys.stdout.flush()
    os._exit(0)
if stop_at == "plan":
    executor.Executor.run = stop
else:
    progress.DelayedBar.advance = stop
sys.argv = ["dex", "run", file]
cli.entry()
"""

#: ``python -c`` of ``dex check FILE`` that prints the modules imported by its end.
_CHECK_MODULES = (
    "import json, sys; from dexlang.cli import main; main(['check', sys.argv[1]]); "
    "print(json.dumps(sorted(sys.modules)))"
)

#: ``python -c`` that imports pinocchio after numpy and prints how long that took (s).
_PINOCCHIO = "import time, numpy; t = time.perf_counter(); import pinocchio; print(time.perf_counter() - t)"


class Tree:
    """A copy of one source tree, run in one bytecode mode."""

    def __init__(self, label: str, source: Path, mode: str, scratch: Path) -> None:
        self.label = f"{label}, bytecode {mode}"
        self.dir = scratch / f"{label}-{mode}"
        for name in _COPIED:
            shutil.copytree(source / name, self.dir / name, ignore=shutil.ignore_patterns("__pycache__"))
        self.env = dict(os.environ)
        self.env.pop("PYTHONDONTWRITEBYTECODE", None)
        self.env["PYTHONPATH"] = str(self.dir)
        if mode == "none":
            self.env["PYTHONDONTWRITEBYTECODE"] = "1"
        self.best: dict[str, float] = {}
        self.out: dict[str, str] = {}

    def run(self, key: str, args: list[str]) -> float:
        """Run ``python ARGS`` in this tree; its wall time (s), the best kept under ``key``."""
        start = time.perf_counter()
        command = [sys.executable, *args]
        done = subprocess.run(
            command, check=False, cwd=self.dir, env=self.env, capture_output=True, text=True
        )
        wall = time.perf_counter() - start
        if done.returncode != 0:
            raise SystemExit(f"{self.label}: python {' '.join(args)} failed:\n{done.stderr}")
        if wall < self.best.get(key, float("inf")):
            self.best[key], self.out[key] = wall, done.stdout
        return wall


CASES: dict[str, list[str]] = {
    "python -c pass": ["-c", "pass"],
    "python -c 'import numpy'": ["-c", "import numpy"],
    f"dex check {PEG}": ["-m", "dexlang", "check", PEG],
    f"dex check {BULB}": ["-m", "dexlang", "check", BULB],
    "import pinocchio (after numpy)": ["-c", _PINOCCHIO],
    f"dex run {PEG}: plan starts": ["-c", _RUN_PROBE, "plan", PEG],
    f"dex run {PEG}: first chunk": ["-c", _RUN_PROBE, "chunk", PEG],
}


def _report(tree: Tree, runs: int) -> None:
    best, out = tree.best, tree.out
    ms = {key: 1000 * value for key, value in best.items()}
    pin = 1000 * float(out["import pinocchio (after numpy)"])
    probe = json.loads(out[f"dex run {PEG}: plan starts"].splitlines()[-1])
    hand, compiled = 1000 * probe["hand"], 1000 * (probe["compile"] - probe["check"])
    budget = ms[f"dex check {PEG}"] + pin + hand + compiled
    print(f"\n{tree.label}  (best of {runs} interleaved runs, whole process, ms)")
    rows = [
        ("python -c pass", ms["python -c pass"], ""),
        ("python -c 'import numpy'", ms["python -c 'import numpy'"], ""),
        (f"dex check {PEG}", ms[f"dex check {PEG}"], "goal <= 200"),
        (f"dex check {BULB}", ms[f"dex check {BULB}"], "goal <= 200"),
        ("  import pinocchio (in process, after numpy)", pin, ""),
        ("  hand model built (in the run, HandModel.from_def)", hand, ""),
        ("  moves compiled (in the run, compile beyond its check)", compiled, ""),
        (
            f"dex run {PEG}: plan starts",
            ms[f"dex run {PEG}: plan starts"],
            f"goal <= {budget:.0f} (check + above)",
        ),
        (f"dex run {PEG}: first chunk planned", ms[f"dex run {PEG}: first chunk"], ""),
    ]
    for name, value, goal in rows:
        print(f"  {name:<58} {value:7.1f}  {goal}")


def _modules(tree: Tree) -> tuple[set[str], set[str]]:
    """The modules ``dex check PEG`` has imported at its end and ``dex run PEG`` at the plan's start."""
    command = [sys.executable, "-c", _CHECK_MODULES, PEG]
    check = subprocess.run(command, check=True, cwd=tree.dir, env=tree.env, capture_output=True, text=True)
    run = json.loads(tree.out[f"dex run {PEG}: plan starts"].splitlines()[-1])["modules"]
    return set(json.loads(check.stdout.splitlines()[-1])), set(run)


def _top(names: set[str]) -> list[str]:
    """A set of module names shortened: dexlang's whole, scipy's to two parts, others' to one."""
    tops = set()
    for name in names:
        parts = name.split(".")
        tops.add(name if parts[0] == "dexlang" else ".".join(parts[:2]) if parts[0] == "scipy" else parts[0])
    return sorted(tops)


def _print_modules(trees: list[Tree]) -> None:
    """How many modules ``dex check`` and ``dex run`` (at the plan's start) import in each tree,
    the packages dex run adds to the check's, and what the first tree no longer imports (or
    imports anew) against each other tree."""
    found = {tree.label: _modules(tree) for tree in trees}
    for label, (check, run) in found.items():
        print(f"\n{label}: dex check imports {len(check)} modules, dex run {len(run)} by the plan's start")
        print("  dex run's beyond the check:", ", ".join(_top(run - check)))
    (mine, (my_check, my_run)), *others = found.items()
    for label, (check, run) in others:
        for name, ours, theirs in (("dex check", my_check, check), ("dex run", my_run, run)):
            print(f"\n{name}, {label} but not {mine}:", ", ".join(_top(theirs - ours)) or "-")
            print(f"{name}, {mine} but not {label}:", ", ".join(_top(ours - theirs)) or "-")


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (see the module's docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=10, help="runs per case (the best is kept)")
    parser.add_argument("--baseline", type=Path, help="another dexlang checkout to time beside this one")
    parser.add_argument("--bytecode", choices=("cached", "none", "both"), default="both")
    parser.add_argument("--modules", action="store_true", help="print the modules each command imports")
    args = parser.parse_args(argv)
    modes = ("cached", "none") if args.bytecode == "both" else (args.bytecode,)
    sources = [("this checkout", ROOT)] + ([("baseline", args.baseline.resolve())] if args.baseline else [])
    with tempfile.TemporaryDirectory(prefix="dex-startup-") as scratch:
        trees = [Tree(label, src, mode, Path(scratch)) for label, src in sources for mode in modes]
        for tree in trees:  # warm-up: bytecode written (mode cached), disk caches filled, Lark's cache made
            for key, case in CASES.items():
                tree.run(key, case)
            tree.best.clear()
        for _ in range(args.runs):
            for key, case in CASES.items():
                for tree in trees:
                    tree.run(key, case)
        print(
            f"python {sys.version.split()[0]}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}"
        )
        for tree in trees:
            _report(tree, args.runs)
        if args.modules:
            _print_modules([tree for tree in trees if tree.dir.name.endswith("-" + modes[0])])


if __name__ == "__main__":
    main()
