"""The figures of ``dex run --plot``, read back: which figures a program gets, what their titles,
move labels, limit lines and bands say (from the matplotlib figures), the finger colours in
the written PNGs (the preview's palette), and the same figures from a plan read back from its
file (one reader: the records)."""

from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from dexlang.colors import finger_color
from dexlang.plan import read_plan
from dexlang.runtime.plots import figures, move_label, write_plots

pytestmark = pytest.mark.slow


ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = Path(__file__).parent / "programs"
PEG = ROOT / "programs" / "peg_in_hole.dex"


def texts(fig) -> list[str]:
    return [t.get_text() for ax in fig.axes for t in ax.texts]


def horizontal_lines(ax) -> list[float]:
    """The y of every horizontal line drawn across the axes (axhline)."""
    return [
        float(line.get_ydata()[0])
        for line in ax.get_lines()
        if len(line.get_ydata()) == 2
        and line.get_ydata()[0] == line.get_ydata()[1]
        and tuple(line.get_xdata()) == (0, 1)
    ]


def vertical_lines(ax) -> list[float]:
    return [
        float(line.get_xdata()[0])
        for line in ax.get_lines()
        if len(line.get_xdata()) == 2
        and line.get_xdata()[0] == line.get_xdata()[1]
        and tuple(line.get_ydata()) == (0, 1)
    ]


def colour_pixels(path: Path, rgb: tuple[int, int, int]) -> int:
    pixels = np.round(imread(path)[..., :3] * 255.0)
    return int(np.all(np.abs(pixels - np.array(rgb)) <= 1.0, axis=-1).sum())


@pytest.mark.slow
@pytest.mark.parametrize(
    ("path", "expected"),
    [
        (PEG, ["contact_forces.png", "friction_cones.png", "insertion_force.png", "guard.png"]),
        (PROGRAMS / "guarded_table.dex", ["contact_forces.png", "friction_cones.png", "guard.png"]),
        # a compliant move that slides on a table (no hole): no insertion figure, and no guard
        (PROGRAMS / "slide_on_table.dex", ["contact_forces.png", "friction_cones.png"]),
    ],
    ids=lambda v: v.name if isinstance(v, Path) else None,
)
def test_each_program_gets_the_figures_it_has_data_for(planned, path, expected, tmp_path):
    plan = planned(path)
    assert list(figures(plan)) == expected
    written = write_plots(plan, tmp_path / "figs")
    assert [p.name for p in written] == expected
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == sorted(expected)
    for figure in written:
        image = imread(figure)
        assert image.shape[0] > 300 and np.ptp(image[..., :3]) > 0.5  # drawn, not blank


def test_a_plan_without_steps_has_no_figures(plan_json, tmp_path):
    plan = read_plan({**plan_json(PEG), "steps": []})
    assert figures(plan) == {} and write_plots(plan, tmp_path) == []


@pytest.mark.slow
def test_every_figure_is_titled_with_the_program(planned):
    for name, fig in figures(planned(PEG)).items():
        title = fig.get_suptitle()
        assert title.startswith("peg_in_hole.dex: "), name
    assert "insertion" in figures(planned(PEG))["insertion_force.png"].get_suptitle()


KINDS = ("FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE")  # the peg's main(): approach, touch, insert


def test_contact_forces_name_the_moves_at_their_boundaries_and_draw_f_max(planned, plan_json):
    fig = figures(planned(PEG))["contact_forces.png"]
    plan = plan_json(PEG)
    labels = texts(fig)
    source = PEG.read_text(encoding="utf-8").split("\n")
    line_of = {
        kind: next(i + 1 for i, text in enumerate(source) if text.lstrip().startswith(kind)) for kind in KINDS
    }
    assert [move_label(m) for m in planned(PEG).moves] == [
        f"{k} {kind} (line {line_of[kind]})" for k, kind in enumerate(KINDS)
    ]
    for move in planned(PEG).moves:
        assert move_label(move) in labels
    forces, margin = fig.axes
    for ax in (forces, margin):
        assert sorted(vertical_lines(ax)) == pytest.approx([m["t_start"] for m in plan["moves"]])
    assert 10.0 in horizontal_lines(forces)  # every contact has fmax 10 N
    assert 0.0 in horizontal_lines(margin)
    # the normal forces drawn are the plan's: -f . n per contact
    step = plan["steps"][-1]
    for line, contact in zip(forces.get_lines(), step["contacts"], strict=False):
        assert line.get_label() == contact["finger"]
        assert line.get_ydata()[-1] == pytest.approx(-np.dot(contact["force"], contact["normal"]))


def test_the_insertion_figure_shows_the_force_area_bounds(planned, plan_json):
    plan = plan_json(PEG)
    fig = figures(planned(PEG))["insertion_force.png"]
    depth, fx, fz, my = fig.axes
    # the move's force area: the insertion simulator's spectrum over the sec. 7 tolerances
    area = plan["moves"][2]["force_area"]
    assert area["hi"][0] > 0.3 and area["lo"][4] < -0.02  # the report's one-sided fx and my
    for ax, axis in ((fx, 0), (fz, 2), (my, 4)):
        lo, hi = area["lo"][axis], area["hi"][axis]
        assert sorted(horizontal_lines(ax)) == pytest.approx([lo, hi])
        (band,) = [p for p in ax.patches if p.get_width() == 1]
        assert (band.get_y(), band.get_y() + band.get_height()) == pytest.approx((lo, hi))
        # the reaction stays inside the force area in this plan
        values = ax.get_lines()[0].get_ydata()
        assert lo - 1e-9 <= values.min() and values.max() <= hi + 1e-9
    assert {"chamfer", "one-point"} <= set(texts(fig))
    assert "mm deep in 'hole1' (one-point)" in depth.get_title()


def test_the_guard_figure_draws_the_sensor_against_its_threshold(planned, plan_json):
    plan = plan_json(PEG)
    (ax,) = figures(planned(PEG))["guard.png"].axes
    guard = plan["moves"][1]
    (fired,) = guard["events"]
    assert "object.fz > 200 mN timeout 2 s" in ax.get_title()
    assert horizontal_lines(ax) == [pytest.approx(0.2)]
    assert vertical_lines(ax) == [pytest.approx(fired["t"] - guard["t_start"])]
    sensor = ax.get_lines()[0]
    assert sensor.get_xdata()[-1] == pytest.approx(fired["t"] - guard["t_start"])
    assert sensor.get_ydata()[-1] == pytest.approx(0.2, abs=1e-6)


@pytest.mark.slow
def test_the_figures_use_the_preview_finger_colours(planned, tmp_path):
    plan = planned(PEG)
    written = {p.name: p for p in write_plots(plan, tmp_path)}
    hand = [f.name for f in plan.hand.fingers]
    assert hand == ["f1", "f2", "f3"]
    for name in ("contact_forces.png", "friction_cones.png"):
        for i in range(3):
            assert colour_pixels(written[name], finger_color(i)) > 100, (name, i)
        assert colour_pixels(written[name], finger_color(3)) == 0  # no fourth finger


@pytest.mark.slow
def test_a_guard_on_a_finger_is_drawn_in_that_fingers_colour(planned, tmp_path):
    plan = planned(ROOT / "programs" / "table_approach.dex")
    fig = figures(plan)["guard.png"]
    fz, magnitude, torque = fig.axes
    red = tuple(c / 255 for c in finger_color(0))
    assert fz.get_lines()[0].get_color() == (0.0, 0.0, 0.0)  # an object sensor: black
    assert magnitude.get_lines()[0].get_color() == pytest.approx(red)
    assert torque.get_lines()[0].get_color() == pytest.approx(red)
    assert horizontal_lines(magnitude) == [pytest.approx(10.0)]
    assert horizontal_lines(torque) == [pytest.approx(0.8)]
    path = write_plots(plan, tmp_path)[-1]
    assert path.name == "guard.png" and colour_pixels(path, finger_color(0)) > 100


@pytest.mark.slow
def test_a_grasp_change_is_followed_by_finger(planned, tmp_path):
    plan = planned(PROGRAMS / "regrasp_pair.dex")
    first, second = plan.moves
    assert [c.finger for c in plan.step(-1).contacts] == ["f1", "f2"]
    forces = figures(plan)["contact_forces.png"].axes[0]
    lines = {line.get_label(): line.get_ydata() for line in forces.get_lines()}
    f3 = lines["f3"]
    assert np.all(np.isfinite(f3[: first.last_step + 1]))
    assert np.all(np.isnan(f3[second.first_step :]))  # f3 let go
    # f_max follows the grasps: 8 N for everyone, then 6 N for f1 and f2
    assert horizontal_lines(forces) == []
    assert lines["f1: f_max"][0] == 8.0 and lines["f1: f_max"][-1] == 6.0
    assert lines["f3: f_max"][0] == 8.0 and np.isnan(lines["f3: f_max"][-1])
    for i in range(3):
        assert colour_pixels(write_plots(plan, tmp_path)[0], finger_color(i)) > 100


@pytest.mark.slow
def test_a_reaction_outside_the_force_area_is_marked(planned):
    plan = planned(PROGRAMS / "peg_jam.dex")
    fx = figures(plan)["insertion_force.png"].axes[1]
    (marked,) = [line for line in fx.get_lines() if line.get_label() == "outside the force area"]
    assert len(marked.get_ydata()) > 0 and np.all(marked.get_ydata() < 0.0)  # F_x below its 0 N bound
    inside = figures(planned(PEG))["insertion_force.png"].axes
    assert all(line.get_label() != "outside the force area" for ax in inside for line in ax.get_lines())
