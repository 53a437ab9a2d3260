"""``dex run`` through a subprocess: exit statuses, the plan file, the figures."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from dexlang.forces.methods import method_names
from dexlang.runtime.cli import METHODS as CLI_METHODS

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = Path(__file__).parent / "programs"

STEP_FIELDS = {
    "t",
    "move",
    "object_pose",
    "joints",
    "fingertips",
    "contacts",
    "external_wrench",
    "lambda",
    "margin",
    "binding",
    "joint_torques",
    "phase",
    "insertion",
}
CONTACT_FIELDS = {
    "finger",
    "point",
    "normal",
    "tip_center",
    "eta",
    "xi",
    "gamma",
    "force",
    "force_manipulation",
    "force_grasp",
    "model",
    "mu",
    "mu_n",
    "fmax",
    "torque_normal",
    "gap",
}


def dex(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dexlang", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )


@pytest.mark.slow
def test_run_writes_the_plan_and_figures(tmp_path):
    out = tmp_path / "plan.json"
    result = dex("run", "programs/peg_in_hole.dex", "--json", str(out), "--plot", str(tmp_path / "fig"))
    assert result.returncode == 0, result.stderr
    assert "GUARDED_MOVE" in result.stdout and "guard 'object.fz > 200 mN' fired" in result.stdout
    plan = json.loads(out.read_text())
    assert plan["format"] == "dexlang.plan/1" and plan["units"] == "SI" and plan["method"] == "lp"
    assert {"name", "fingers", "torque_limits"} <= set(plan["hand"])
    assert {"name", "shape", "radius", "length", "mass"} <= set(plan["object"])
    assert {"index", "kind", "line", "t_start", "t_end", "first_step", "last_step", "events"} <= set(
        plan["moves"][0]
    )
    assert set(plan["steps"][0]) >= STEP_FIELDS
    assert set(plan["steps"][0]["contacts"][0]) >= CONTACT_FIELDS
    for name in ("insertion_force.png", "contact_forces.png", "friction_cones.png", "guard.png"):
        assert (tmp_path / "fig" / name).stat().st_size > 10_000


def test_the_cli_knows_the_force_core_methods():
    assert method_names() == CLI_METHODS


@pytest.mark.slow
@pytest.mark.parametrize("method", ["hooke-jeeves", "planning", "socp"])
def test_other_methods_plan_a_short_program(tmp_path, method):
    out = tmp_path / "plan.json"
    result = dex("run", str(PROGRAMS / "guarded_table.dex"), "--method", method, "--json", str(out))
    assert result.returncode == 0, result.stderr
    plan = json.loads(out.read_text())
    assert plan["method"] == method and all(s["margin"] > 0 for s in plan["steps"])


@pytest.mark.slow
def test_physics_error_exits_1_with_the_step_and_writes_the_partial_plan(tmp_path):
    out = tmp_path / "plan.json"
    result = dex("run", str(PROGRAMS / "free_collision.dex"), "--json", str(out))
    assert result.returncode == 1
    assert "free_collision.dex:24:3: error: the object hits 'desk' during a FREE_MOVE" in result.stderr
    assert "      FREE_MOVE translate" in result.stderr and "^" in result.stderr  # the source line, a caret
    assert "Traceback" not in result.stderr
    plan = json.loads(out.read_text())
    # the colliding step is the plan's last: the error points at a step that is in the plan
    assert plan["status"] == "failed" and plan["error"]["step"] == len(plan["steps"]) - 1


@pytest.mark.slow
def test_an_infeasible_plan_exits_1_with_its_verdict_and_writes_the_plan(tmp_path):
    """A plan that breaks a limit is a failed plan: exit 1, status infeasible, one summary line
    naming the first and the worst infeasible step with the move's line and a caret, and the
    verified advice; the plan (and its figures) are still written."""
    text = (ROOT / "programs" / "peg_in_hole.dex").read_text()
    variant = tmp_path / "slippery.dex"
    variant.write_text(text.replace("model PF mu 0.4 fmax 10 N", "model PF mu 0.05 fmax 10 N"))
    shutil.copytree(ROOT / "programs" / "lib", tmp_path / "lib")
    out = tmp_path / "plan.json"
    result = dex("run", str(variant), "--json", str(out))
    assert result.returncode == 1 and "Traceback" not in result.stderr
    verdict = result.stderr.splitlines()
    head = next(line for line in verdict if "error: infeasible plan:" in line)
    assert "steps break a limit; first at step" in head and ", worst at step" in head
    assert head.startswith(f"{variant}:")
    k = verdict.index(head)
    assert "_MOVE" in verdict[k + 1] and "^" in verdict[k + 2]
    assert verdict[k + 3].startswith("hint: would fix move") and "more friction (every mu x" in verdict[k + 3]
    plan = json.loads(out.read_text())
    assert plan["status"] == "infeasible" and plan["complete"]
    bad = [s for s in plan["steps"] if not s["feasible"]]
    assert bad and all(s["violations"] for s in bad) and all(s["margin"] < 0 for s in bad)
    assert plan["verdict"]["infeasible_steps"] == len(bad)


@pytest.mark.slow
def test_usage_and_program_errors(tmp_path):
    missing = dex("run", "no/such.dex")
    assert missing.returncode == 2 and "no such file: no/such.dex" in missing.stderr
    bad = tmp_path / "bad.dex"
    bad.write_text("use hands.karlsruhe\nobject o { sphere radius -3 mm mass 1 g at (0,0,-150) mm }\n")
    broken = dex("run", str(bad))
    assert broken.returncode == 1 and "bad.dex:2:" in broken.stderr and "^" in broken.stderr
    assert "Traceback" not in broken.stderr


def test_starting_dex_imports_no_numerics_or_viser():
    code = (
        "import sys, dexlang.cli; "
        "print(sorted(m for m in ('numpy', 'scipy', 'pinocchio', 'viser') if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"
