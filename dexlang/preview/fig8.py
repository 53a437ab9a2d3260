"""The report's Fig. 8 view: each contact's friction-cone projection with its tangential force.

For contact *i* at one step its tangent plane is drawn with the cone's cross-section at the
current normal force (a circle of radius ``mu f_n``), the linearised pyramid's square
(half-side ``mu/sqrt(2) f_n``, report Fig. 7, dashed) and the tangential force ``f_t`` as an
arrow from the centre.  The force stays inside the circle exactly when the contact does not
slip; the circle's colour goes from green to red as the contact's friction slack shrinks.  The
scale (N per pixel) of each contact is fixed over the plan so that the view is comparable from
step to step.  Drawn with Pillow (a few milliseconds per image, fast enough to follow the
timeline) into an RGB array for ``gui.add_image``.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

from dexlang.colors import margin_color
from dexlang.preview.plan_view import ContactTrack, PlanView

__all__ = ["Fig8Renderer"]

_BACKGROUND = (255, 255, 255)
_AXES = (215, 215, 215)
_TEXT = (30, 30, 30)
_PYRAMID = (130, 130, 130)


class Fig8Renderer:
    """Draws the Fig. 8 panel of a plan for any step; images are cached per step."""

    def __init__(self, view: PlanView, cell: int = 160, cache_size: int = 512) -> None:
        self.view = view
        self.cell = cell
        self.cache_size = cache_size
        self._cache: dict[int, np.ndarray] = {}
        self.limits = {f: self._limit(track) for f, track in view.contacts.items()}

    @staticmethod
    def _limit(track: ContactTrack) -> float:
        """Half-width (N) of a contact's plot: its largest cone radius or tangential force, +15 %."""
        radius = np.nan_to_num(track.mu * np.maximum(track.normal_force, 0.0))
        tangential = np.nan_to_num(np.linalg.norm(track.tangential, axis=1))
        biggest = float(max(np.max(radius, initial=0.0), np.max(tangential, initial=0.0)))
        return 1.15 * biggest if biggest > 0 else 1.0

    def render(self, step: int) -> np.ndarray:
        """The panel for ``step`` as an (H, W, 3) uint8 image."""
        if step not in self._cache:
            if len(self._cache) >= self.cache_size:
                self._cache.pop(next(iter(self._cache)))
            self._cache[step] = self._draw(step)
        return self._cache[step]

    def _draw(self, step: int) -> np.ndarray:
        """One row of contact cells for ``step``."""
        contacts = list(self.view.contacts.values())
        count = max(len(contacts), 1)
        title = 18
        image = Image.new("RGB", (count * self.cell, self.cell + title), _BACKGROUND)
        draw = ImageDraw.Draw(image)
        for k, track in enumerate(contacts):
            self._draw_contact(draw, track, step, k * self.cell, title)
        if not contacts:
            draw.text((8, title), "no contacts", fill=_TEXT)
        return np.asarray(image, dtype=np.uint8)

    def _draw_contact(
        self, draw: ImageDraw.ImageDraw, track: ContactTrack, step: int, left: int, top: int
    ) -> None:
        """One contact's cell: cone circle, pyramid square, tangential force arrow, title."""
        size = self.cell
        cx, cy = left + size / 2.0, top + size / 2.0
        draw.line([(left + 4, cy), (left + size - 4, cy)], fill=_AXES)
        draw.line([(cx, top + 4), (cx, top + size - 4)], fill=_AXES)
        draw.rectangle([left, top, left + size - 1, top + size - 1], outline=_AXES)
        if not track.present[step]:
            draw.text((left + 4, 2), f"{track.finger}: no contact", fill=_TEXT)
            return
        pixels = (size / 2.0 - 6.0) / self.limits[track.finger]
        fn = max(float(track.normal_force[step]), 0.0)
        radius = track.mu * fn * pixels
        color = margin_color(float(track.friction_slack()[step]))
        draw.ellipse([cx - radius, cy - radius, cx + radius, cy + radius], outline=color, width=3)
        self._dashed_square(draw, cx, cy, track.mu / math.sqrt(2.0) * fn * pixels)
        ft = track.tangential[step]
        x, y = float(np.dot(ft, track.tangent_x[step])), float(np.dot(ft, track.tangent_y[step]))
        self._arrow(draw, cx, cy, cx + x * pixels, cy - y * pixels)
        draw.text((left + 4, 2), f"{track.finger}: fn {fn:.2f} N  |ft| {math.hypot(x, y):.2f} N", fill=_TEXT)

    @staticmethod
    def _dashed_square(draw: ImageDraw.ImageDraw, cx: float, cy: float, half: float) -> None:
        """The linearised pyramid's cross-section as a dashed square."""
        corners = [
            (cx - half, cy - half),
            (cx + half, cy - half),
            (cx + half, cy + half),
            (cx - half, cy + half),
        ]
        for (x0, y0), (x1, y1) in zip(corners, corners[1:] + corners[:1], strict=True):
            length = math.hypot(x1 - x0, y1 - y0)
            dashes = max(int(length // 6), 1)
            for d in range(0, dashes, 2):
                a, b = d / dashes, min((d + 1) / dashes, 1.0)
                draw.line(
                    [(x0 + (x1 - x0) * a, y0 + (y1 - y0) * a), (x0 + (x1 - x0) * b, y0 + (y1 - y0) * b)],
                    fill=_PYRAMID,
                )

    @staticmethod
    def _arrow(draw: ImageDraw.ImageDraw, x0: float, y0: float, x1: float, y1: float) -> None:
        """An arrow from (x0, y0) to (x1, y1) with a small filled head."""
        length = math.hypot(x1 - x0, y1 - y0)
        if length < 1.0:
            draw.ellipse([x0 - 2, y0 - 2, x0 + 2, y0 + 2], fill=_TEXT)
            return
        draw.line([(x0, y0), (x1, y1)], fill=_TEXT, width=2)
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        head = min(8.0, 0.5 * length)
        left = (x1 - head * ux - 0.5 * head * uy, y1 - head * uy + 0.5 * head * ux)
        right = (x1 - head * ux + 0.5 * head * uy, y1 - head * uy - 0.5 * head * ux)
        draw.polygon([(x1, y1), left, right], fill=_TEXT)
