"""The preview of programs/peg_in_hole.dex in a real headless browser (Debian's Chromium).

One page load serves every check (about 10 s here): the scene arrives in the browser, the
expected nodes exist, moving the timeline moves the fingers (server-side node poses and the
rendered pixels), and the screenshot is not blank.  The ``.viser`` recording is replayed by
Viser's own client, offline, from a plain static file server.
"""

from __future__ import annotations

import functools
import http.server
import io
import os
import shutil
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from dexlang.preview.server import PreviewServer

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def _pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def _scene_region(png: bytes) -> np.ndarray:
    """The left 60 % of the page (the 3-D view; the GUI panel floats on the right)."""
    pixels = _pixels(png)
    return pixels[:, : int(0.6 * pixels.shape[1])]


def _wait_for(condition: Any, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.1)


def test_browser_shows_the_plan_and_follows_the_timeline(
    browser: Any, preview: PreviewServer, peg_json: dict[str, Any]
) -> None:
    plan = peg_json
    assert preview.host == "127.0.0.1"
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    try:
        page.goto(f"http://127.0.0.1:{preview.port}/?hideViserLogo=", timeout=30_000)
        page.wait_for_selector("canvas", timeout=30_000)
        _wait_for(lambda: len(preview.server.get_clients()) > 0, 30.0, "a connected client")
        page.wait_for_timeout(3_000)  # the scene is drawn 2-3 s after the connection
        names = set(preview.node_names())
        finger = preview.view.finger_names[0]
        contact = next(iter(preview.view.contacts))
        assert {f"/hand/{finger}/link1", f"/hand/{finger}/tip", "/hand/palm"} <= names
        assert {f"/contacts/{contact}/cone_true", f"/forces/{contact}/grasp", "/object/shape"} <= names

        preview.set_step(0)
        page.wait_for_timeout(1_000)
        before_png = page.screenshot()
        before_pose = [preview.node_pose(f"/hand/{f}/tip")[1] for f in preview.view.finger_names]

        later = preview.step_count - 1
        preview.set_step(later)
        page.wait_for_timeout(1_500)
        after_png = page.screenshot()
        after_pose = [preview.node_pose(f"/hand/{f}/tip")[1] for f in preview.view.finger_names]

        moved = [float(np.linalg.norm(a - b)) for a, b in zip(after_pose, before_pose, strict=True)]
        assert max(moved) > 1e-3
        for i, pose in enumerate(after_pose):
            assert np.allclose(pose, plan["steps"][later]["fingertips"][i]["position"])
        before, after = _scene_region(before_png), _scene_region(after_png)
        assert after.std() > 5.0, "the screenshot is blank"
        assert np.abs(after - before).mean() > 0.05, "the rendered scene did not change"
        for label in ("Timeline", "jump to move", "Fig. 8: friction cones", "Plots", "friction cones"):
            assert page.get_by_text(label, exact=True).count() >= 1, label
        assert preview.view.moves[-1].kind in page.content()  # the status panel names the move
    finally:
        page.close()


def _keep(name: str, png: bytes) -> None:
    """Keep a screenshot in $DEXLANG_SCREENSHOTS (when set) for people to look at."""
    folder = os.environ.get("DEXLANG_SCREENSHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        (Path(folder) / name).write_bytes(png)


def _settled_screenshot(page: Any, element: Any, attempts: int = 10) -> bytes:
    """A screenshot of ``element`` scrolled into view; the client redraws the panel's charts now
    and then (a chart can be replaced while it is being scrolled to), so try a few times."""
    from playwright.sync_api import Error

    for _ in range(attempts - 1):
        try:
            element.scroll_into_view_if_needed(timeout=5_000)
            page.wait_for_timeout(800)
            return element.screenshot(timeout=10_000)
        except Error:
            page.wait_for_timeout(1_000)
    element.scroll_into_view_if_needed()
    return element.screenshot()


def _colour_pixels(pixels: np.ndarray, rgb: tuple[int, int, int], tol: float) -> int:
    """How many pixels are within ``tol`` (RGB distance) of ``rgb``."""
    return int((np.linalg.norm(pixels - np.asarray(rgb, dtype=float), axis=-1) < tol).sum())


def _inputs(page: Any) -> list[str]:
    return page.evaluate("() => Array.from(document.querySelectorAll('input')).map(e => e.value)")


def test_browser_shows_forces_the_hole_error_fig8_and_the_charts(
    browser: Any, preview: PreviewServer
) -> None:
    """The pictures of issue 14 as a person sees them at the default camera: force arrows that
    show (toggling them changes many pixels), the hole's declared outline and its label, the
    move dropdown following the step, a Fig. 8 panel drawn at twice its displayed size with its
    legend, and the insertion and guard charts."""
    from dexlang import colors

    page = browser.new_page(viewport={"width": 1280, "height": 900})
    try:
        page.goto(f"http://127.0.0.1:{preview.port}/?hideViserLogo=", timeout=30_000)
        page.wait_for_selector("canvas", timeout=30_000)
        _wait_for(lambda: len(preview.server.get_clients()) > 0, 30.0, "a connected client")
        page.wait_for_timeout(3_000)
        step = preview.view.moves[2].first_step + 100  # inserting: peg in the chamfer
        preview.set_step(step)
        label = preview.view.move_label(2)
        page.wait_for_function(
            f"() => document.body.innerText.includes('step {step} /')"
            f" && Array.from(document.querySelectorAll('input')).some(e => e.value == '{label}')",
            timeout=60_000,
        )  # the dropdown names the move of the step shown
        page.wait_for_timeout(1_500)
        shot = page.screenshot()
        _keep("scene_inserting.png", shot)
        with_forces = _scene_region(shot)[160:]  # below the browser's software-rendering notice
        preview.timeline.forces.value = False
        error_nodes = [
            preview.scene.node(f"/hole_error/hole1/{n}") for n in ("declared", "axis", "declared_axis")
        ]
        for node in error_nodes:
            node.visible = False
        page.wait_for_timeout(2_500)
        shot = page.screenshot()
        _keep("scene_without_forces_and_hole_error.png", shot)
        without = _scene_region(shot)[160:]
        preview.timeline.forces.value = True
        for node in error_nodes:
            node.visible = True
        changed = np.abs(with_forces - without).max(axis=-1) > 40
        # what they cover at the default camera: the arrows near the contacts, the outline lower down
        assert changed.sum() > 3_000, (
            f"the force arrows and the hole's outline cover only {changed.sum()} pixels"
        )

        natural = preview.fig8.image(step).shape[1]
        widths = page.evaluate("() => Array.from(document.querySelectorAll('img')).map(e => e.naturalWidth)")
        assert natural in widths, f"no Fig. 8 image among the page's images {widths}"
        image = page.locator("img").nth(widths.index(natural))
        image.scroll_into_view_if_needed()
        box = image.bounding_box()
        assert box is not None
        # the panel's text, 14 pt at 140 dpi, is 27 px in the image: 12 CSS px or more as shown
        assert 27.2 * box["width"] / natural >= 12.0, f"the Fig. 8 panel is shown {box['width']} px wide"
        shot = image.screenshot()
        _keep("fig8_panel.png", shot)
        panel = _pixels(shot)
        for x in (0.25, 0.5, 0.75, 1.0):  # the colour bar: which colour is which friction margin
            assert _colour_pixels(panel, colors.margin_color(x), 12) > 10, f"the colour bar at {x}"
        for i, cell in enumerate(preview.fig8.cells):
            assert _colour_pixels(panel, colors.finger_color(i), 25) > 200, f"finger {i} framed in its colour"
            cone = colors.margin_color(cell.track.margin(step))  # the cone at f_n in its margin's colour
            assert _colour_pixels(panel, cone, 12) > 100, f"{cell.track.finger}'s cone at f_n"

        page.get_by_text("Plots", exact=True).first.click()
        for title, colour in (("insertion reaction", (214, 39, 40)), ("guards", (0, 0, 0))):
            chart = page.locator(".uplot", has_text=title).first
            shot = _settled_screenshot(page, chart)
            _keep(f"chart_{title.replace(' ', '_')}.png", shot)
            drawn = _pixels(shot)
            assert _colour_pixels(drawn, colour, 30) > 100, f"the {title} chart draws its series"
    finally:
        page.close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        return


def test_recording_replays_offline_in_the_viser_client(
    browser: Any, preview: PreviewServer, tmp_path: Path
) -> None:
    import viser

    client = Path(viser.__file__).parent / "client" / "build" / "index.html"
    shutil.copy(client, tmp_path / "index.html")
    preview.record(tmp_path / "peg.viser")
    handler = functools.partial(_QuietHandler, directory=str(tmp_path))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    page = browser.new_page(viewport={"width": 1000, "height": 700})
    try:
        port = httpd.server_address[1]
        page.goto(f"http://127.0.0.1:{port}/?playbackPath=/peg.viser&hideViserLogo=", timeout=30_000)
        page.wait_for_selector("canvas", timeout=30_000)
        page.wait_for_timeout(4_000)
        pixels = _pixels(page.screenshot())
        height, width = pixels.shape[:2]
        middle = pixels[height // 4 : 3 * height // 4, width // 4 : 3 * width // 4]
        assert middle.std() > 5.0, "the replayed recording shows nothing"
    finally:
        page.close()
        httpd.shutdown()
        thread.join(timeout=5)
