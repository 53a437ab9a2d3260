"""Program bundles: every file a program needs, content-hashed; a worker's copy plans alone."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from sweep_testlib import QUICK

from dexlang.compiler import compile_file
from dexlang.dimensions import DIMENSIONLESS, LENGTH
from dexlang.plan import plan_to_json
from dexlang.resources import stdlib_dir
from dexlang.runtime import plan_program
from dexlang.semantics.units import Quantity
from dexlang.sweep.bundle import Prepared, cache_info, make_bundle, prepared
from dexlang.sweep.point import SweepJob, evaluate_chunk

MAIN = """\
use "../hands/four_finger.dex"       // a URDF hand of the user's, beside the program's folder
use "lib/lower.dex"

const drop = 5 mm

object ball {
  sphere radius 25 mm
  mass 40 g
  at (0, 0, -115) mm
}

grasp all4 {
  contact index on sphere(45 deg, 0 deg) model PF mu 0.5 fmax 10 N
  contact middle on sphere(135 deg, 0 deg) model PF mu 0.5 fmax 10 N
  contact ring on sphere(225 deg, 0 deg) model PF mu 0.5 fmax 10 N
  contact thumb on sphere(315 deg, 0 deg) model PF mu 0.5 fmax 10 N
}

task main() {
  grasp all4
  lower(drop)
}

run main()
"""

LOWER = """\
task lower(height: mm) {
  FREE_MOVE translate (0, 0, -height) in hand over 0.2 s step 0.05 s force weight
}
"""


@pytest.fixture
def urdf_program(tmp_path: Path) -> Path:
    """A program in ``prog/`` importing ``prog/lib/lower.dex`` and ``hands/four_finger.dex``,
    which loads ``hands/four_finger_hand.urdf``."""
    hands = tmp_path / "user" / "hands"
    hands.mkdir(parents=True)
    for name in ("four_finger.dex", "four_finger_hand.urdf"):
        shutil.copy(stdlib_dir() / "hands" / "urdf" / name, hands / name)
    (tmp_path / "user" / "prog" / "lib").mkdir(parents=True)
    (tmp_path / "user" / "prog" / "lib" / "lower.dex").write_text(LOWER)
    main = tmp_path / "user" / "prog" / "main.dex"
    main.write_text(MAIN)
    return main


def test_a_bundle_holds_the_program_its_imports_and_its_urdf(urdf_program: Path) -> None:
    bundle = make_bundle(urdf_program, Prepared(urdf_program))
    files = dict(bundle.files)
    assert sorted(files) == [
        "hands/four_finger.dex",
        "hands/four_finger_hand.urdf",
        "prog/lib/lower.dex",
        "prog/main.dex",
    ]
    assert bundle.main == "prog/main.dex"
    assert files["prog/main.dex"] == MAIN.encode()
    assert (
        files["hands/four_finger_hand.urdf"]
        == (urdf_program.parents[1] / "hands" / "four_finger_hand.urdf").read_bytes()
    )
    assert len(bundle.digest) == 64
    assert bundle.size == sum(len(v) for v in files.values())
    # the standard library comes with dexlang: it is not copied
    quick = make_bundle(QUICK, Prepared(QUICK))
    assert [name for name, _ in quick.files] == ["quick_insert.dex"]


def test_the_hash_follows_the_content(urdf_program: Path) -> None:
    first = make_bundle(urdf_program, Prepared(urdf_program))
    assert make_bundle(urdf_program, Prepared(urdf_program)).digest == first.digest
    lib = urdf_program.parent / "lib" / "lower.dex"
    lib.write_text(LOWER.replace("0.2 s", "0.25 s"))
    assert make_bundle(urdf_program, Prepared(urdf_program)).digest != first.digest


def test_a_worker_plans_from_the_bundle_alone(urdf_program: Path, tmp_path: Path) -> None:
    original = plan_to_json(plan_program(compile_file(urdf_program)))
    program = Prepared(urdf_program)
    bundle = make_bundle(urdf_program, program)
    shutil.rmtree(tmp_path / "user")  # no shared file system: the files are gone
    job = SweepJob(bundle, "lp", ("drop",), (LENGTH,))
    (result,) = evaluate_chunk(job, [(0, (0.005,))])
    assert result.row["status"] == "ok"
    assert result.row["least_margin"] == min(s["margin"] for s in original["steps"])
    copy = prepared(bundle)
    replanned = plan_to_json(plan_program(copy.compile({}), hand_model=copy.hand_model(copy.compile({}))))
    assert [s["joints"] for s in replanned["steps"]] == [s["joints"] for s in original["steps"]]


def test_each_process_prepares_a_bundle_once_and_a_hand_once_per_definition() -> None:
    bundle = make_bundle(QUICK, Prepared(QUICK))
    before = cache_info()
    first = prepared(bundle)
    assert prepared(bundle) is first
    after = cache_info()
    assert after["reused"] >= before["reused"] + 1
    assert after["prepared"] <= before["prepared"] + 1
    a = first.compile({"mu": Quantity(0.3, DIMENSIONLESS)})
    b = first.compile({"mu": Quantity(0.5, DIMENSIONLESS)})
    assert first.hand_model(a) is first.hand_model(b)  # the same hand: one Pinocchio model


def test_messages_name_the_users_files_not_the_workers_copy() -> None:
    bundle = make_bundle(QUICK, Prepared(QUICK))
    job = SweepJob(bundle, "lp", ("mu",), (DIMENSIONLESS,))
    (row,) = (r.row for r in evaluate_chunk(job, [(4, (-0.5,))]))
    assert row["status"] == "failed"
    first = row["error"].splitlines()[0]
    assert (
        first
        == f"{bundle.origin_dir}/quick_insert.dex:24:49: error: the friction coefficient mu must be positive, got -0.5"
    )
    assert "dexlang-sweep" not in row["error"]
