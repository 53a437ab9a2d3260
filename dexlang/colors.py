"""Colours shared by every picture of a plan (the preview, the figures, the MCAP export, the hand
view): fixed ones per role, one per finger, and a green-to-red ramp for shrinking margins."""

from __future__ import annotations

import numpy as np

__all__ = [
    "unit_rgb",
    "PALM",
    "LINK",
    "JOINT",
    "TIP",
    "OBJECT",
    "TABLE",
    "HOLE",
    "PATH",
    "MANIPULATION",
    "GRASP",
    "TOTAL",
    "WRENCH_FORCE",
    "WRENCH_MOMENT",
    "REAL_HOLE",
    "DECLARED_HOLE",
    "margin_color",
    "finger_color",
]

Rgb = tuple[int, int, int]

PALM: Rgb = (120, 124, 134)
LINK: Rgb = (170, 176, 188)
JOINT: Rgb = (70, 74, 84)
TIP: Rgb = (214, 170, 120)
OBJECT: Rgb = (90, 150, 220)
TABLE: Rgb = (196, 178, 150)
HOLE: Rgb = (150, 150, 160)
PATH: Rgb = (40, 40, 40)
MANIPULATION: Rgb = (30, 110, 240)
GRASP: Rgb = (240, 140, 20)
TOTAL: Rgb = (20, 20, 20)
WRENCH_FORCE: Rgb = (200, 30, 160)
WRENCH_MOMENT: Rgb = (120, 40, 200)
#: A hole with an error: where it really is and where the program believes it is.
REAL_HOLE: Rgb = (215, 40, 40)
DECLARED_HOLE: Rgb = (30, 90, 230)

_FINGERS: tuple[Rgb, ...] = (
    (228, 26, 28),
    (55, 126, 184),
    (77, 175, 74),
    (152, 78, 163),
    (255, 127, 0),
    (166, 86, 40),
)


def margin_color(fraction: float) -> Rgb:
    """Green for a comfortable margin (``fraction >= 1``), yellow at 0.5, red at 0 or below.

    ``fraction`` is a margin relative to its comfortable value (e.g. the plan's largest margin,
    or a contact's friction slack); NaN gives grey.
    """
    if not np.isfinite(fraction):
        return (128, 128, 128)
    f = float(np.clip(fraction, 0.0, 1.0))
    if f >= 0.5:
        s = (f - 0.5) / 0.5
        return (round(240 * (1 - s) + 40 * s), round(200 * (1 - s) + 180 * s), 40)
    s = f / 0.5
    return (round(220 * (1 - s) + 240 * s), round(30 * (1 - s) + 200 * s), 40)


def unit_rgb(rgb: Rgb) -> tuple[float, float, float]:
    """An 8-bit colour as the 0-1 triple matplotlib and Foxglove take."""
    return (rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0)


def finger_color(index: int) -> Rgb:
    """A distinct colour per finger (for plot series)."""
    return _FINGERS[index % len(_FINGERS)]
