"""The Fig. 8 view (dexlang.runtime.fig8), the one drawing behind friction_cones.png and the
preview's panel: what each cell draws against the plan file's numbers (recomputed here from the
JSON, independently of the code under test), contacts without a cone or without a contact, the
pyramid from the contact model's own rows, and the fast step-by-step image against a full
redraw."""

from pathlib import Path

import numpy as np
import pytest

from dexlang.colors import finger_color, margin_color
from dexlang.compiler import compile_source
from dexlang.contacts import ContactSpec
from dexlang.plan import read_plan
from dexlang.runtime import plan_program
from dexlang.runtime.fig8 import Fig8

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = Path(__file__).parent / "programs"
PEG = ROOT / "programs" / "peg_in_hole.dex"


def radius(line) -> float:
    x, y = line.get_data()
    r = np.hypot(x, y)
    assert np.ptp(r) < 1e-9 * max(r.max(), 1.0)  # a circle about the origin
    return float(r[0])


@pytest.mark.slow
@pytest.mark.parametrize("step", [0, 250, 512])
def test_each_cell_draws_the_plans_cone_pyramid_and_tangential_force(planned, plan_json, step):
    view = Fig8(planned(PEG))
    view.show(step)
    contacts = plan_json(PEG)["steps"][step]["contacts"]
    assert [c.track.finger for c in view.cells] == [c["finger"] for c in contacts] == ["f1", "f2", "f3"]
    for cell, c in zip(view.cells, contacts, strict=True):
        force, normal, frame = (np.asarray(c[k]) for k in ("force", "normal", "frame"))
        f_n = -force @ normal
        f_t = force + f_n * normal
        x, y = f_t @ frame[:, 0], f_t @ frame[:, 1]
        assert radius(cell.rim) == pytest.approx(c["mu"] * c["fmax"], rel=1e-12)
        assert radius(cell.cone) == pytest.approx(c["mu"] * f_n, rel=1e-9)
        # PF: the inscribed square pyramid of sec. 6.1, half-side mu / sqrt(2) f_n
        corners = np.column_stack(cell.pyramid.get_data())[:-1]
        half = c["mu"] / np.sqrt(2.0) * f_n
        assert sorted(map(tuple, np.round(corners / half, 9))) == [(-1, -1), (-1, 1), (1, -1), (1, 1)]
        tail, head = cell.arrow._posA_posB
        assert tail == (0.0, 0.0) and head == pytest.approx((x, y), abs=1e-12)
        margin = 1.0 - np.hypot(x, y) / (c["mu"] * f_n)
        assert cell.cone.get_color() == tuple(v / 255 for v in margin_color(margin))
        assert f"friction margin {margin:.2f}" in cell.note.get_text()
        index = ["f1", "f2", "f3"].index(c["finger"])
        assert cell.arrow.get_edgecolor()[:3] == pytest.approx([v / 255 for v in finger_color(index)])


def test_a_finger_that_lets_go_says_so_and_a_soft_finger_keeps_its_cone(planned):
    plan = planned(PROGRAMS / "regrasp_pair.dex")
    view = Fig8(plan)
    first, second = plan.moves
    view.show(second.first_step)
    cells = {c.track.finger: c for c in view.cells}
    assert cells["f3"].title.get_text() == "f3: no contact"
    assert not any(a.get_visible() for a in (cells["f3"].cone, cells["f3"].arrow, cells["f3"].rim))
    assert cells["f1"].title.get_text() == "f1 (SF, mu 0.9)" and cells["f1"].cone.get_visible()
    view.show(first.first_step)
    assert cells["f3"].title.get_text() == "f3 (PF, mu 0.6)"
    # the cell's scale is fixed over the plan: the largest rim (mu f_max) of the finger, +15 %
    assert cells["f1"].axes.get_xlim() == pytest.approx((-1.15 * 0.9 * 6, 1.15 * 0.9 * 6))


@pytest.mark.slow
def test_a_contact_without_a_cone_draws_none():
    text = PEG.read_text().replace("model PF mu 0.4", "model P")
    plan = plan_program(
        compile_source(text, str(ROOT / "programs" / "peg_p.dex"), ROOT / "programs"), max_steps=3
    )
    view = Fig8(plan)
    view.show(0)
    for cell in view.cells:
        assert cell.title.get_text() == f"{cell.track.finger} (P)"
        assert "no friction cone" in cell.note.get_text()
        assert not cell.cone.get_visible() and not cell.pyramid.get_visible()


@pytest.mark.parametrize("model", ["PF", "SF"])
def test_the_pyramid_section_is_the_models_rows_inscribed_in_the_cone(model):
    spec = ContactSpec(model, 0.5, 0.002, 10.0)
    corners = spec.kind.pyramid_section(spec, 4.0)
    assert corners.shape == (4, 2)
    np.testing.assert_allclose(np.hypot(*corners.T), 0.5 * 4.0)  # corners on the cone at f_n
    # each corner satisfies every pyramid row with |f_z| = 4 N, no torsion, two of them tightly
    rows, rhs = spec.kind.pyramid_rows(spec)
    f = np.zeros((4, spec.cmod))
    f[:, :2], f[:, 2] = corners, -4.0
    slack = f @ rows.T - rhs
    assert (slack >= -1e-9).all() and ((np.abs(slack) < 1e-9).sum(axis=1) >= 2).all()
    assert (
        ContactSpec("P", 0.0, 0.0, 10.0).kind.pyramid_section(ContactSpec("P", 0.0, 0.0, 10.0), 4.0).size == 0
    )
    assert spec.kind.pyramid_section(spec, 0.0).size == 0


@pytest.mark.slow
def test_the_fast_image_of_a_step_is_the_full_drawing_of_it(planned):
    """The image blits each step's artists over a background drawn once: it must equal the
    figure drawn from scratch at that step (what savefig writes)."""
    view = Fig8(planned(PEG), columns=2, cell=2.5, font=12, dpi=80)
    for step in (400, 10):
        fast = view.image(step).astype(int)
        view.show(step)
        view.canvas.draw()
        full = np.asarray(view.canvas.buffer_rgba())[..., :3].astype(int)
        assert fast.shape == full.shape
        assert np.abs(fast - full).max() <= 8 and (np.abs(fast - full) > 0).mean() < 0.002
    assert not np.array_equal(view.image(10), view.image(400))


@pytest.mark.slow
def test_a_plan_read_back_draws_the_same_fig8(planned, plan_json):
    fresh, read = Fig8(planned(PEG), dpi=60), Fig8(read_plan(plan_json(PEG)), dpi=60)
    np.testing.assert_array_equal(fresh.image(300), read.image(300))
