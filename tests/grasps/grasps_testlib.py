"""Helpers of the grasp planner's tests (imported as ``grasps_testlib``, see ``conftest.py``).

:func:`runtime_invariants` are the physics checks of ``tests/runtime/test_runtime_executor.py``
(balance, cones and ``f_max``, ``tau = J^T f`` against a finite-difference Jacobian, torque
limits, fingertips on the object, the force split, contact frames), loaded from that file so that
a chosen grasp's plan is held to exactly the same checks as every shipped program's (and
:func:`open_browser` opens the preview tests' browser);
:func:`check_joint_limits` and :func:`check_pure_rolling` add the joint limits and the rolling
of the fingertips, computed from the plan's JSON.
"""

from __future__ import annotations

import importlib.util
import itertools
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "programs" / "peg_in_hole.dex"
CHOICE = ROOT / "programs" / "peg_grasp_choice.dex"
_EXECUTOR_TESTS = ROOT / "tests" / "runtime" / "test_runtime_executor.py"
#: The runtime tests that check a planned program (they take ``(program, plan, plan JSON)``).
_INVARIANTS = (
    "test_object_is_in_equilibrium_at_every_step",
    "test_every_contact_force_lies_in_its_friction_cone_and_under_fmax",
    "test_joint_torques_are_the_jacobian_transpose_of_the_contact_forces",
    "test_torque_limits_hold",
    "test_fingertips_stay_on_the_object_with_antiparallel_normals",
    "test_force_split_adds_up_and_grasp_part_is_internal",
    "test_contact_frames_are_proper_rotations_with_z_along_the_normal",
)


def _load(path: Path, name: str) -> Any:
    """A test module of another folder, loaded from its file."""
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def runtime_invariants() -> dict[str, Callable[[tuple[Any, Any, dict[str, Any]]], None]]:
    """The runtime tests' invariant checks by name, loaded from their file."""
    module = _load(_EXECUTOR_TESTS, "runtime_executor_checks")
    return {name: getattr(module, name) for name in _INVARIANTS}


def open_browser() -> Iterator[Any]:
    """Debian's headless Chromium through Playwright, with the preview tests' binary and flags
    (skipped when absent, unless CI requires it).  One Playwright runs at a time in a process:
    the caller closes it (a module-scoped fixture) before the preview tests open theirs."""
    preview = _load(ROOT / "tests" / "preview" / "conftest.py", "preview_fixtures")
    if not preview.CHROMIUM.exists():
        if os.environ.get("DEXLANG_REQUIRE_BROWSER") == "1":
            pytest.fail(f"{preview.CHROMIUM} is required (DEXLANG_REQUIRE_BROWSER=1)")
        pytest.skip("Debian's chromium is not installed")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=str(preview.CHROMIUM), args=preview.CHROMIUM_FLAGS)
        try:
            yield chromium
        finally:
            chromium.close()


def check_joint_limits(data: dict[str, Any]) -> None:
    """Every joint of every step within its limits (rad)."""
    limits = [np.array(lim) for lim in data["hand"]["joint_limits"]]
    for step in data["steps"]:
        for q, lim in zip(step["joints"], limits, strict=True):
            assert np.all(np.array(q) >= lim[:, 0] - 1e-9) and np.all(np.array(q) <= lim[:, 1] + 1e-9)


def check_pure_rolling(data: dict[str, Any]) -> None:
    """Between consecutive steps of a move the contact moves by the same displacement on the
    object and on the fingertip (each measured in its body's frame, turned into the hand frame by
    the two steps' mean rotation): the fingertips roll and do not slip (report sec. 3.3)."""
    fingers = [f["name"] for f in data["hand"]["fingers"]]
    steps = data["steps"]
    rolled = 0.0
    for a, b in itertools.pairwise(steps):
        if a["move"] != b["move"] or [c["finger"] for c in a["contacts"]] != [
            c["finger"] for c in b["contacts"]
        ]:
            continue
        ra, rb = (np.array(s["object_pose"]["rotation"]) for s in (a, b))
        oa, ob = (np.array(s["object_pose"]["position"]) for s in (a, b))
        for ca, cb in zip(a["contacts"], b["contacts"], strict=True):
            i = fingers.index(ca["finger"])
            fa, fb = a["fingertips"][i], b["fingertips"][i]
            ta, tb = (np.array(f["rotation"]) for f in (fa, fb))
            pa, pb = np.array(ca["point"]), np.array(cb["point"])
            d_obj = 0.5 * (ra + rb) @ (rb.T @ (pb - ob) - ra.T @ (pa - oa))
            d_tip = (
                0.5
                * (ta + tb)
                @ (tb.T @ (pb - np.array(fb["position"])) - ta.T @ (pa - np.array(fa["position"])))
            )
            size = float(np.linalg.norm(d_obj))
            rolled += size
            assert np.linalg.norm(d_obj - d_tip) <= 1e-2 * size + 1e-10, (a["t"], ca["finger"])
    assert rolled > 1e-4  # the contacts did move on the surfaces
