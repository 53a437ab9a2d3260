"""The robust LP's fallback to HiGHS when the dual simplex meets a singular basis."""

import numpy as np
import pytest

from dexlang.forces import robust_lp
from dexlang.forces.robust_lp import _solve_highs, solve_maxmin


def random_problem(rng, rows=30, n=3):
    a = rng.normal(size=(rows, n))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = rng.uniform(-2.0, -0.1, size=rows)
    return a, b


@pytest.mark.parametrize("seed", range(5))
def test_highs_fallback_finds_the_dual_simplex_optimum(seed):
    a, b = random_problem(np.random.default_rng(seed))
    ours = solve_maxmin(a[None], b[None])
    highs = _solve_highs(a, b, 1e7)
    assert highs.t[0] == pytest.approx(ours.t[0], abs=1e-9)
    assert np.all(a @ highs.lam[0] - highs.t[0] >= b - 1e-9)


def test_a_singular_basis_falls_back_instead_of_raising(monkeypatch):
    a, b = random_problem(np.random.default_rng(7))
    expected = solve_maxmin(a[None], b[None]).t[0]

    def singular(*args, **kwargs):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(robust_lp, "_solve_one", singular)
    monkeypatch.setattr(robust_lp, "_solve_batch", singular)
    assert solve_maxmin(a[None], b[None]).t[0] == pytest.approx(expected, abs=1e-9)
    batch = solve_maxmin(np.stack([a, a]), np.stack([b, b]))
    np.testing.assert_allclose(batch.t, expected, atol=1e-9)


def test_a_simplex_out_of_iterations_is_not_taken_for_the_optimum():
    a, b = random_problem(np.random.default_rng(3), rows=60)
    expected = solve_maxmin(a[None], b[None]).t[0]
    assert solve_maxmin(a[None], b[None], max_iter=1).t[0] == pytest.approx(expected, abs=1e-9)
    assert solve_maxmin(np.stack([a, a]), np.stack([b, b]), max_iter=1).t == pytest.approx(
        [expected] * 2, abs=1e-9
    )
