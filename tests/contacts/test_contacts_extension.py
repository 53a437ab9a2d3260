"""The contact-model seam: a model added in one file (tests/contacts/contact_pf8.py) works
through the whole pipeline - the checker accepts it, the force core plans with it, the plan
records it - and its linearisation lies between PF's square pyramid and the true cone."""

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from dexlang.compiler import compile_source
from dexlang.contacts import (
    ContactSpec,
    contact_model_names,
    register_contact_model,
    unregister_contact_model,
)
from dexlang.forces import solve_step
from dexlang.forces.examples import peg_force_area, peg_grasp
from dexlang.plan import plan_to_json
from dexlang.runtime import plan_program

from .contact_pf8 import PF8

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True, scope="module")
def _pf8_registered() -> Iterator[None]:
    """PF8 is known while this module's tests run, and only then (the other tests see the built-ins)."""
    register_contact_model(PF8)
    yield
    unregister_contact_model(PF8.name)


def test_the_model_is_found_by_its_name_once_registered():
    assert "PF8" in contact_model_names() and ContactSpec("PF8", 0.4, 0.0, 10.0).kind is PF8


def test_every_force_the_octagon_admits_is_inside_the_cone_and_it_admits_more_than_the_square():
    rng = np.random.default_rng(1)
    f = rng.uniform([-5, -5, -10], [5, 5, 0], size=(20000, 3))
    octagon, square = ContactSpec("PF8", 0.5, 0.0, 10.0), ContactSpec("PF", 0.5, 0.0, 10.0)
    rows, rhs = PF8.pyramid_rows(octagon)
    inside = (f @ rows.T >= rhs).all(axis=1)
    assert octagon.kind.in_true_cone(octagon, f[inside]).all()
    rows_sq, rhs_sq = square.kind.pyramid_rows(square)
    assert inside.sum() > (f @ rows_sq.T >= rhs_sq).all(axis=1).sum()


def test_the_octagon_holds_more_than_the_square_and_stays_inside_the_true_cones():
    geom, specs = peg_grasp(mu=0.4, f_max=10.0)
    verts = peg_force_area(8)
    octagonal = [ContactSpec("PF8", s.mu, 0.0, s.f_max) for s in specs]
    square = solve_step(geom, specs, verts, verts[0])
    octagon = solve_step(geom, octagonal, verts, verts[0])
    assert octagon.feasible and octagon.margin > square.margin
    # the octagon is inscribed: its robust internal force keeps every vertex inside the true cones
    from dexlang.forces import prepare

    batch = prepare([geom], octagonal, verts, verts[0])
    f = -np.einsum("mj,kj->km", batch.g_star[0], batch.vertices[0]) + batch.n[0] @ octagon.lambda_
    for i, spec in enumerate(octagonal):
        assert spec.kind.in_true_cone(spec, f[:, 3 * i : 3 * i + 3]).all()


def test_a_program_with_the_new_model_checks_plans_and_records_it():
    text = (ROOT / "programs" / "peg_in_hole.dex").read_text().replace("model PF", "model PF8")
    program = compile_source(text, str(ROOT / "programs" / "peg_pf8.dex"), ROOT / "programs")
    assert {c.model for c in program.grasps["tripod"].contacts} == {"PF8"}
    plan = plan_program(program, max_steps=40)
    data = plan_to_json(plan)
    contact = data["steps"][-1]["contacts"][0]
    assert contact["model"] == "PF8" and contact["mu"] == pytest.approx(0.4)
    assert data["steps"][-1]["binding"]["row_name"] in PF8.row_names() + tuple(
        f"tau_{s} j{j}" for s in ("min", "max") for j in (1, 2, 3)
    )


@pytest.mark.slow
def test_the_figures_and_the_preview_draw_the_octagon_from_its_rows():
    """Fig. 8 and the preview's pyramid come from the model's own rows: an octagon for PF8."""
    from dexlang.preview import meshes
    from dexlang.runtime.fig8 import Fig8

    spec = ContactSpec("PF8", 0.4, 0.0, 10.0)
    corners = PF8.pyramid_section(spec, 5.0)
    assert corners.shape == (8, 2)
    np.testing.assert_allclose(np.hypot(*corners.T), 0.4 * 5.0)  # inscribed: corners on the cone
    assert len(meshes.friction_pyramid(PF8.pyramid_section(spec, 1.0), 0.02).vertices) == 9
    text = (ROOT / "programs" / "peg_in_hole.dex").read_text().replace("model PF", "model PF8")
    program = compile_source(text, str(ROOT / "programs" / "peg_pf8.dex"), ROOT / "programs")
    view = Fig8(plan_program(program, max_steps=5), dpi=50)
    view.show(4)
    for cell in view.cells:
        x, y = cell.pyramid.get_data()
        assert len(x) == 9 and np.hypot(x, y) == pytest.approx(0.4 * cell.track.normal_force[4])
