"""Fingertips against each other (``dexlang.kinematics.fingertips``): the overlap of every pair,
and a plan whose fingertips roll into each other fails at that step."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dexlang.compiler import compile_source
from dexlang.kinematics.fingertips import TIP_OVERLAP_TOL, FingertipPairs
from dexlang.runtime import plan_program

ROOT = Path(__file__).resolve().parents[2]

coordinate = st.floats(-0.1, 0.1, allow_nan=False)


@given(
    st.lists(st.tuples(coordinate, coordinate, coordinate), min_size=2, max_size=5),
    st.lists(st.floats(0.001, 0.02), min_size=5, max_size=5),
)
def test_each_pair_overlaps_by_its_radii_minus_its_distance(points, radii):
    centres = np.array(points)
    n = len(centres)
    pairs = FingertipPairs(np.array(radii[:n]))
    overlaps = pairs.overlaps(centres[None].repeat(2, axis=0))  # leading axes are kept
    expected = [
        radii[i] + radii[j] - float(np.linalg.norm(centres[i] - centres[j]))
        for i in range(n)
        for j in range(i + 1, n)
    ]
    assert overlaps.shape == (2, n * (n - 1) // 2)
    np.testing.assert_allclose(overlaps[1], expected, atol=1e-15)
    pairs_ij = [(i, j) for i in range(n) for j in range(i + 1, n)]
    worst = pairs.worst(centres)
    assert bool(pairs.collide(centres)) == (worst is not None) == (max(expected) > TIP_OVERLAP_TOL)
    if worst is not None:  # the pair that overlaps most (of pairs that tie, either)
        assert worst[2] == pytest.approx(max(expected), abs=1e-15)
        assert expected[pairs_ij.index(worst[:2])] == pytest.approx(max(expected), abs=1e-15)


def test_fingertips_that_roll_into_each_other_fail_the_plan_at_that_step():
    """table_approach's pinch with f2 0.3 mm from f3 (tip centres 20.3 mm apart, radii 10 mm):
    tilting the box about x rolls the two tips on the -y face towards each other; the plan
    stops at the first step where they overlap, and every step before it keeps them apart."""
    text = (ROOT / "programs" / "table_approach.dex").read_text()
    text = text.replace("contact f2 on -y(-12 mm, 0 mm)", "contact f2 on -y(-8.3 mm, 0 mm)")
    text = text.replace('use "lib/moves.dex"\n', "")
    text = text[: text.index("task main()")] + (
        "task main() {\n  grasp pinch\n"
        "  FREE_MOVE rotate -15 deg about (1, 0, 0) through (0, 0, 0) mm in object over 1 s force weight\n}\n"
        "run main()\n"
    )
    plan = plan_program(compile_source(text, str(ROOT / "programs" / "tips.dex")))
    err = plan.error
    assert plan.status == "failed" and err is not None
    assert err.message == "fingertips collide: 'f2' and 'f3' roll into each other"
    assert err.data["fingers"] == "f2, f3" and float(err.data["overlap"]) > TIP_OVERLAP_TOL
    tips = np.concatenate([block.fingertip_position for block in plan.blocks])  # (S, fingers, 3)
    distance = np.linalg.norm(tips[:, 1] - tips[:, 2], axis=1)
    assert distance[0] == pytest.approx(0.0203, abs=1e-9)
    assert (distance >= 0.020 - TIP_OVERLAP_TOL).all()  # apart at every recorded step
    assert err.data["step"] == len(distance) and distance[-1] < 0.0201  # the next step overlaps
