"""Advice for infeasible moves: whole-move factors, rounded the safe way and verified."""

import numpy as np
import pytest

from dexlang.forces import advise, prepare, solve_batch
from dexlang.forces.advice import MAX_FACTOR, round_down, round_up
from dexlang.forces.batch import prepare_by_rank
from dexlang.forces.examples import antipodal_grasp, peg_force_area, peg_grasp


def _batch(mu=0.3, f_max=10.0, scales=(1.0, 1.3, 1.6)):
    """Three steps of the sec. 7 peg grasp whose force areas grow: the last needs the most."""
    geom, specs = peg_grasp(mu=mu, f_max=f_max)
    verts = peg_force_area(8)
    areas = np.stack([s * verts for s in scales])
    return prepare([geom] * len(scales), specs, areas, areas.mean(axis=1)), specs


def _all_feasible(batch, method="lp"):
    return all(r.feasible for r in solve_batch(batch, method))


def _scan(make, start, stop, step):
    """The first factor on a fine grid at which every step holds (an independent search)."""
    for f in np.arange(start, stop, step):
        if _all_feasible(make(f)):
            return float(f)
    return None


@pytest.mark.slow
@pytest.mark.parametrize("method", ["lp", "hooke-jeeves"])
def test_factors_hold_the_whole_move_and_are_not_far_above_the_least(method):
    batch, specs = _batch()
    assert [r.feasible for r in solve_batch(batch, method)] == [True, False, False]
    advice = advise(batch, method)
    assert advice.friction is not None and advice.force is not None
    friction = batch.with_specs([s.scaled(friction=advice.friction) for s in specs])
    force = batch.with_specs([s.scaled(force=advice.force) for s in specs])
    assert _all_feasible(friction, method) and _all_feasible(force, method)
    # the worst step decides: the least friction for the whole move is the third step's
    least = _scan(lambda f: batch.with_specs([s.scaled(friction=f) for s in specs]), 1.0, 20.0, 0.01)
    least_third = _scan(
        lambda f: batch.subset(np.array([2])).with_specs([s.scaled(friction=f) for s in specs]),
        1.0,
        20.0,
        0.01,
    )
    assert least == pytest.approx(least_third, abs=0.011)
    assert least - 0.011 <= advice.friction <= round_up(least) * 1.1**2
    area = batch.vertices[:, :-1]
    centre = area.mean(axis=1, keepdims=True)
    assert advice.area is not None and 0 < advice.area < 1
    assert _all_feasible(batch.with_area(centre + advice.area * (area - centre)), method)
    assert "more friction (every mu x" in " ".join(advice.phrases())


def test_no_factor_suffices_is_said():
    geom, specs = antipodal_grasp(0.0, 10.0)
    w = np.array([[0, 0, -1.0, 0, 0, 0]])
    batch = prepare([geom], specs, w, w[0])
    advice = advise(batch)
    assert advice.frictionless and advice.friction is None
    text = "; ".join(advice.phrases())
    assert "mu = 0" in text
    assert f"no f_max factor up to x{MAX_FACTOR:g} suffices" in text
    assert "the actual wrench itself cannot be held" in text


def test_rounding_is_to_the_safe_side():
    assert round_up(3.6873) == pytest.approx(3.7) and round_up(1.0) == pytest.approx(1.0)
    assert round_up(12.01) == pytest.approx(13.0)
    assert round_down(0.4571) == pytest.approx(0.45) and round_down(0.5) == pytest.approx(0.5)


def test_advice_over_groups_of_different_grip_rank_holds_every_group():
    """A move whose grip loses a rank (two contacts come to one point): its steps are prepared
    in groups of equal rank, and one factor is found and verified for all of them: the worst
    group's."""
    full, specs = peg_grasp(mu=0.3, f_max=10.0)
    two_at_one, _ = peg_grasp(mu=0.3, f_max=10.0, angles_deg=(90.0, 210.0, 210.0))
    # forces along x through the centre: no moment about the line of the two contact points,
    # so the rank-5 grip can hold them too
    area = np.array([[0.0, 0, 0, 0, 0, 0], [12.0, 0, 0, 0, 0, 0]])
    groups = prepare_by_rank([full, two_at_one, full], specs, area, area.mean(axis=0)[None].repeat(3, 0))
    assert [(rows.tolist(), int(b.rank[0])) for rows, b in groups] == [([1], 5), ([0, 2], 6)]
    batches = [b for _, b in groups]
    assert not any(_all_feasible(b) for b in batches)
    advice = advise(batches)
    alone = [advise(b) for b in batches]
    for name, worst in (("friction", max), ("force", max), ("area", min)):
        found = [getattr(a, name) for a in alone]
        assert getattr(advice, name) == (None if None in found else worst(found)), name
    assert advice.friction is not None
    for b in batches:
        assert _all_feasible(b.with_specs([s.scaled(friction=advice.friction) for s in specs]))
