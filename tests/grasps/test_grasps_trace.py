"""The task trace: what every candidate meets, read from the reference plan."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from dexlang.compiled.ir import MoveKind
from dexlang.runtime.world import weight_wrenches_object


@pytest.fixture(scope="module")
def reference(choice_search: Any) -> tuple[Any, Any]:
    """(trace, reference plan) of the search: the nominal grasp's plan."""
    nominal = next(r for r in choice_search.candidates if r.candidate.origin == "nominal")
    return choice_search.job.trace, nominal.planned.plan


def test_the_trace_covers_every_step_of_the_reference_once(reference: tuple[Any, Any]) -> None:
    trace, plan = reference
    assert trace.complete and trace.steps == plan.step_count
    assert [m.index for m in trace.moves] == [0, 1, 2]
    steps = np.concatenate([m.steps for m in trace.moves])
    assert np.array_equal(steps, np.arange(plan.step_count))
    times = plan.times()
    for m, record in zip(trace.moves, plan.moves, strict=True):
        np.testing.assert_allclose(m.times, times[m.steps] - record.t_start, atol=1e-12)
        assert m.times[0] >= 0.0 and np.all(np.diff(m.times) > 0)


def test_wrenches_and_areas_are_the_plans(reference: tuple[Any, Any], choice_search: Any) -> None:
    trace, plan = reference
    program = choice_search.job.program
    for m in trace.moves:
        for k in (0, len(m.steps) // 2, len(m.steps) - 1):
            step = plan.step(int(m.steps[k]))
            rot = step.object_rotation
            np.testing.assert_allclose(m.rotations[k], rot, atol=1e-15)
            hand = np.concatenate([rot @ m.actual[k][:3], rot @ m.actual[k][3:]])
            np.testing.assert_allclose(hand, step.external_wrench, atol=1e-12)
            weight = weight_wrenches_object(program.object, rot[None])[0]
            if m.kind == MoveKind.COMPLIANT:  # weight + the spectrum's box: fx, fz, my vary
                assert m.area.shape[1] == 8
                box = plan.moves[m.index].force_area
                np.testing.assert_allclose(m.area[k].min(axis=0), weight + np.array(box["lo"]), atol=1e-12)
                np.testing.assert_allclose(m.area[k].max(axis=0), weight + np.array(box["hi"]), atol=1e-12)
            else:  # the weight alone
                np.testing.assert_allclose(m.area[k], weight[None], atol=1e-15)


def test_paths_run_through_the_reference_poses(reference: tuple[Any, Any]) -> None:
    trace, _ = reference
    for m in trace.moves:
        position, rotation, _ = m.path(0.0)
        np.testing.assert_allclose(position, m.start.position, atol=1e-12)
        for k in range(0, len(m.steps), 7):
            position, rotation, _ = m.path(float(m.times[k]))
            np.testing.assert_allclose(position, m.positions[k], atol=1e-9)
            np.testing.assert_allclose(rotation, m.rotations[k], atol=1e-9)


def test_the_rolling_screen_steps_through_every_phase_change_finely(reference: tuple[Any, Any]) -> None:
    """Where the insertion's contact phase changes, the compliant path turns abruptly; the rolling
    screen's samples hold those steps and their neighbours."""
    trace, plan = reference
    (compliant,) = [m for m in trace.moves if m.kind == MoveKind.COMPLIANT]
    block = plan.blocks[0]
    phases = block.phase[compliant.steps]
    changes = [k for k in range(1, len(phases)) if phases[k] != phases[k - 1]]
    assert len(changes) >= 1
    rolling = set(compliant.rolling.tolist())
    for k in changes:
        assert {k - 1, k, k + 1} <= rolling, (k, sorted(rolling))
    assert len(rolling) < len(compliant.steps) / 3  # coarse elsewhere
    for m in trace.moves:  # the ends and the reference's worst step are always there
        assert {0, len(m.steps) - 1, m.worst} <= set(m.rolling.tolist())
        assert {0, len(m.steps) - 1, m.worst} <= set(m.keys.tolist())
