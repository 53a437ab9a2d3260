"""The runtime's speed-ups change no plan (issue 15): every shipped program planned by this code
and by the code at :data:`REFERENCE` gives the same plan, numbers to 1e-9.

Nothing is stored in the repository: the reference code is extracted from git (``git archive``
of ``dexlang/``, ``grammar/`` and ``stdlib/`` at the reference commit, into a temporary folder)
and run in a subprocess of this same interpreter with that folder first on ``sys.path``; this
checkout plans the same programs in another subprocess, the same way.  The programs: every
``programs/*.dex`` and every runtime test program (``tests/runtime/programs``: guards that fire,
never fire and time out, a free-move collision, a jam, a regrasp, a compliant slide with
friction), the sec. 7 task with its steps refined four times (many chunks per move, the guard
located inside a chunk) and with a force area the grasp cannot hold (infeasible steps and the
advice), and one small program under every force method.

Compared: the whole ``dexlang.plan/1`` JSON - every step (poses, joints, contacts, forces,
internal forces, margins, bindings, torques, insertion values), every move record and event,
the status and the error: the same keys, lists and strings, and every number within
``1e-9 * max(1, |x|)``.

It runs when ``DEXLANG_REFERENCE_COMMIT`` names the reference commit - the check a change that
must not change plans (a speed-up, a restructuring) is made with, e.g.
``DEXLANG_REFERENCE_COMMIT=$(git rev-parse main) pytest tests/runtime/test_plans_unchanged.py`` -
and is skipped otherwise (a change that is meant to change plans has nothing to compare with).
Outside a git checkout, or in a clone without that commit, it is skipped too (and says why).
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = os.environ.get("DEXLANG_REFERENCE_COMMIT", "")
TOL = 1e-9

#: Plans each (program, method) of its arguments and writes plan k as OUT/k.json.
DRIVER = """
import sys
from pathlib import Path
try:
    from dexlang.compiler import compile_file
except ImportError:  # the code before the compiler became its own stage
    from dexlang.compiled import compile_file
from dexlang.plan import write_plan
from dexlang.runtime import plan_program
out = Path(sys.argv[1])
for k, item in enumerate(sys.argv[2:]):
    program, method = item.rsplit("@", 1)
    plan = plan_program(compile_file(program), method)
    with open(out / f"{k}.json", "w", encoding="utf-8") as f:
        write_plan(plan, f)
"""

METHODS = ("lp", "hooke-jeeves", "planning", "socp", "adaptive")


def _git(*args: str) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, check=False)


def _reference_tree(dest: Path) -> Path:
    """The reference commit's ``dexlang``, ``grammar`` and ``stdlib`` under ``dest``."""
    if not REFERENCE:
        pytest.skip("DEXLANG_REFERENCE_COMMIT names no reference commit to compare plans with")
    if shutil.which("git") is None or _git("rev-parse", "--git-dir").returncode != 0:
        pytest.skip("not a git checkout: no reference code to compare with")
    if _git("cat-file", "-e", f"{REFERENCE}^{{commit}}").returncode != 0:
        pytest.skip(f"the reference commit {REFERENCE} is not in this clone (a shallow one?)")
    archive = _git("archive", "--format=tar", REFERENCE, "dexlang", "grammar", "stdlib")
    assert archive.returncode == 0, f"git archive of {REFERENCE} failed: {archive.stderr.decode()}"
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        tar.extractall(dest, filter="data")
    return dest


def _variants(tmp: Path) -> list[Path]:
    """The sec. 7 task refined four times, and with a force area too large for its grasp."""
    text = (ROOT / "programs" / "peg_in_hole.dex").read_text()
    refined = tmp / "peg_refined.dex"
    refined.write_text(
        text.replace("quintic step 20 ms", "quintic step 5 ms")
        .replace("linear step 5 ms", "linear step 1.25 ms")
        .replace("linear step 20 ms", "linear step 5 ms")
    )
    infeasible = tmp / "peg_infeasible.dex"
    # the insertion with the sec. 7 box four times as large: infeasible steps, advice
    big_box = "box { fx [0, 2200] mN  fz [0, 1280] mN  my [-132000, 0] mN*mm }"
    main = re.sub(r"\binsert\(\)\n}", "insert_box()\n}", text)
    infeasible.write_text(re.sub(r"box \{[^}]*\}", big_box, main))
    # the variants use the programs' stdlib import only (no relative 'use')
    return [refined, infeasible]


def _plan_all(tree: Path | None, items: list[str], out: Path) -> None:
    """Plan ``items`` with the code in ``tree`` (None: this checkout) into ``out``."""
    out.mkdir()
    env = dict(os.environ)
    paths = [str(tree)] if tree is not None else [str(ROOT)]
    env["PYTHONPATH"] = os.pathsep.join(paths + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    done = subprocess.run(
        [sys.executable, "-c", DRIVER, str(out), *items],
        cwd=out,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert len(list(out.glob("*.json"))) == len(items)


def _differences(a: Any, b: Any, where: str, out: list[str]) -> None:
    """Where ``a`` (reference) and ``b`` differ (numbers beyond the tolerance)."""
    if len(out) > 20:
        return
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            out.append(f"{where}: keys {sorted(a.keys() ^ b.keys())} differ")
            return
        for key in a:
            _differences(a[key], b[key], f"{where}.{key}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: {len(a)} entries, now {len(b)}")
            return
        for k, (x, y) in enumerate(zip(a, b)):
            _differences(x, y, f"{where}[{k}]", out)
    elif isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, (int, float)):
        if a != b or type(a) is not type(b):
            out.append(f"{where}: {a!r}, now {b!r}")
    elif not isinstance(b, (int, float)) or abs(a - b) > TOL * max(1.0, abs(a)):
        out.append(f"{where}: {a!r}, now {b!r}")


def test_differences_finds_a_changed_force() -> None:
    a = {"steps": [{"force": [1.0, 2.0], "name": "f1"}]}
    found: list[str] = []
    _differences(a, {"steps": [{"force": [1.0, 2.0 + 3e-9], "name": "f1"}]}, "plan", found)
    assert found == ["plan.steps[0].force[1]: 2.0, now 2.000000003"]
    found = []
    _differences(a, {"steps": [{"force": [1.0, 2.0 + 1e-10], "name": "f1"}]}, "plan", found)
    assert found == []


@pytest.mark.slow
def test_plans_are_those_of_the_reference_code(tmp_path: Path) -> None:
    programs = sorted((ROOT / "programs").glob("*.dex")) + sorted(
        (ROOT / "tests" / "runtime" / "programs").glob("*.dex")
    )
    items = [f"{p}@lp" for p in programs + _variants(tmp_path)]
    items += [f"{ROOT / 'tests' / 'runtime' / 'programs' / 'regrasp_pair.dex'}@{m}" for m in METHODS[1:]]
    reference = _reference_tree(tmp_path / "reference")
    _plan_all(reference, items, tmp_path / "before")
    _plan_all(None, items, tmp_path / "after")
    failures = []
    for k, item in enumerate(items):
        # a file the reference plan names in the reference tree (a stdlib URDF in hand.sources)
        # is the checkout's file of the same name
        before = json.loads(
            (tmp_path / "before" / f"{k}.json").read_text().replace(str(reference), str(ROOT))
        )
        after = json.loads((tmp_path / "after" / f"{k}.json").read_text())
        assert before["steps"], f"{item}: the reference plan has no steps"
        found: list[str] = []
        _differences(before, after, "plan", found)
        if found:
            failures.append(f"{item}:\n  " + "\n  ".join(found))
    assert not failures, "plans changed:\n" + "\n".join(failures)
