"""The preview of a program whose grasp the planner chose: its Grasp dropdown switches the top
grasps at the same step - server side, and in a real headless browser (Debian's Chromium)."""

from __future__ import annotations

import io
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from PIL import Image

from dexlang.kinematics import HandModel
from dexlang.preview.cli import grasp_options
from dexlang.preview.server import PreviewServer, start_preview

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def options(choice_search: Any) -> list[Any]:
    return grasp_options(choice_search, 3)


@pytest.fixture
def preview(options: list[Any], choice_search: Any) -> Iterator[PreviewServer]:
    program = options[0].program
    hand = choice_search.job.hand
    assert isinstance(hand, HandModel)
    running = start_preview(options[0].plan, program, hand, port=0, grasps=options)
    yield running
    running.stop()


def _tips(preview: PreviewServer) -> np.ndarray:
    return np.array([preview.node_pose(f"/hand/{f}/tip")[1] for f in preview.view.finger_names])


def test_the_options_are_the_ranking_best_first(options: list[Any], choice_search: Any) -> None:
    assert [o.label.split(".")[0] for o in options] == ["1", "2", "3"]
    for option, result in zip(options, choice_search.top(3), strict=True):
        assert option.plan.grasp_choice["task_margin"] == result.planned.margin
        assert option.plan.grasp_choice["rank"] == choice_search.ranking.index(result) + 1
        assert option.summary.startswith(result.text)
        assert f"{result.planned.margin:.4g} N" in option.label


@pytest.mark.slow
def test_the_dropdown_switches_the_plan_at_the_same_step(preview: PreviewServer, options: list[Any]) -> None:
    assert preview.grasp_menu.options == tuple(o.label for o in options)
    step = preview.step_count // 2
    preview.set_step(step)
    first = _tips(preview)
    np.testing.assert_allclose(first, options[0].plan.column("fingertip_position")[step], atol=1e-9)
    preview.grasp_menu.value = options[1].label  # as a person choosing it
    assert preview.grasp == 1 and preview.step == step
    second = _tips(preview)
    np.testing.assert_allclose(second, options[1].plan.column("fingertip_position")[step], atol=1e-9)
    assert np.linalg.norm(second - first, axis=1).max() > 1e-3  # other contacts, other fingers
    assert preview.grasp_text.content == options[1].summary
    assert preview.grasp_menu.value == options[1].label  # the rebuilt panel shows the choice
    preview.grasp_menu.value = options[0].label
    np.testing.assert_allclose(_tips(preview), first, atol=1e-12)


@pytest.mark.slow
@pytest.mark.browser
def test_a_person_switches_grasps_in_the_browser(
    browser: Any, preview: PreviewServer, options: list[Any]
) -> None:
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    try:
        page.goto(f"http://127.0.0.1:{preview.port}/?hideViserLogo=", timeout=30_000)
        page.wait_for_selector("canvas", timeout=30_000)
        deadline = time.monotonic() + 30
        while not preview.server.get_clients() and time.monotonic() < deadline:
            time.sleep(0.1)
        page.wait_for_timeout(3_000)
        assert page.get_by_text("Grasp", exact=True).count() >= 1
        before = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=float)
        page.locator(f"input[value='{options[0].label}']").first.click()
        page.get_by_role("option", name=options[2].label).click()
        deadline = time.monotonic() + 20
        while preview.grasp != 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert preview.grasp == 2
        page.wait_for_timeout(2_000)
        after = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), dtype=float)
        scene = slice(0, int(0.6 * after.shape[1]))
        assert np.abs(after[:, scene] - before[:, scene]).mean() > 0.05, "the rendered scene did not change"
        assert page.get_by_text(options[2].summary[:30]).count() >= 1
    finally:
        page.close()
