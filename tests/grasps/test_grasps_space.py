"""The candidate space: choices and ranges, the seeded Sobol' sample, one candidate applied."""

from __future__ import annotations

import math

import numpy as np
import pytest
from grasps_testlib import CHOICE, PEG

from dexlang.compiler import compile_file
from dexlang.grasps.space import Candidate, GraspSpace


@pytest.fixture(scope="module")
def space() -> GraspSpace:
    return GraspSpace(compile_file(CHOICE))


def test_the_space_has_the_choice_and_six_ranges(space: GraspSpace) -> None:
    assert space.choices == (("tripod", "pinch"),)
    assert [(r.finger, r.index, r.quantity) for r in space.ranges] == [
        (f, i, q) for f in ("f1", "f2", "f3") for i, q in ((0, "angle"), (1, "length"))
    ]
    f1_angle, f1_height = space.ranges[:2]
    assert (f1_angle.lo, f1_angle.hi) == pytest.approx((math.radians(70), math.radians(130)))
    assert (f1_height.lo, f1_height.hi) == pytest.approx((-0.002, 0.012))
    assert space.dimension == 7


def test_the_sample_is_seeded_inside_the_ranges_and_offers_every_grasp(space: GraspSpace) -> None:
    a, b, c = space.sample(64, 3), space.sample(64, 3), space.sample(64, 4)
    assert a == b and a != c
    values = np.array([x.values for x in a])
    lo = np.array([r.lo for r in space.ranges])
    hi = np.array([r.hi for r in space.ranges])
    assert np.all(values >= lo) and np.all(values <= hi)
    # space-filling: every eighth of every range holds some of the 64 points
    cells = np.floor((values - lo) / (hi - lo) * 8).clip(0, 7)
    assert all(len(set(cells[:, k])) == 8 for k in range(values.shape[1]))
    picks = [x.picks[0] for x in a]
    assert 20 <= picks.count("pinch") <= 44 and set(picks) == {"tripod", "pinch"}


def test_a_candidate_resolves_into_an_ordinary_program(space: GraspSpace) -> None:
    candidate = Candidate(("tripod",), tuple(r.lo for r in space.ranges))
    program = space.resolve(candidate)
    assert not program.grasp_open
    assert all(m.grasp == "tripod" and m.grasp_choice == () for m in program.moves)
    f1, _, f3 = program.grasps["tripod"].contacts
    assert f1.params == pytest.approx((math.radians(70), -0.002)) and f1.ranges is None
    assert f3.params == pytest.approx((math.radians(310), -0.002))
    pinch = space.resolve(Candidate(("pinch",), candidate.values))
    assert [m.grasp for m in pinch.moves] == ["pinch"] * 3
    assert space.program.grasps["tripod"].contacts[0].ranges is not None  # the program is untouched


def test_the_nominal_candidate_is_the_middle_of_each_range_and_the_first_grasp(space: GraspSpace) -> None:
    nominal = space.nominal()
    assert nominal.picks == ("tripod",) and nominal.origin == "nominal"
    assert (
        space.text(nominal)
        == "tripod: f1 side(100 deg, 5 mm), f2 side(220 deg, 5 mm), f3 side(340 deg, 5 mm)"
    )
    assert np.allclose(space.coordinates(nominal), 0.5)


def test_candidates_differing_in_a_grasp_they_do_not_use_are_one(space: GraspSpace) -> None:
    a = Candidate(("pinch",), tuple(r.lo for r in space.ranges))
    b = Candidate(("pinch",), tuple(r.hi for r in space.ranges))
    assert space.key(a) == space.key(b) and space.active(a) == []
    assert space.text(a) == "pinch"
    c = Candidate(("tripod",), a.values)
    d = Candidate(("tripod",), b.values)
    assert space.key(c) != space.key(d) and space.active(c) == list(range(6))


def test_describe_gives_the_contacts_in_si(space: GraspSpace) -> None:
    data = space.describe(space.nominal())
    assert data["choices"] == [{"options": ["tripod", "pinch"], "chosen": "tripod"}]
    (contacts,) = data["grasps"].values()
    assert contacts[1] == {
        "finger": "f2",
        "surface": "side",
        "params": pytest.approx([math.radians(220), 0.005]),
        "ranged": True,
    }


def test_a_program_without_ranges_has_one_candidate_its_own() -> None:
    space = GraspSpace(compile_file(PEG))
    assert space.dimension == 0
    (only,) = space.sample(10, 0)
    assert space.text(only) == "tripod" and space.resolve(only).grasps == space.program.grasps
