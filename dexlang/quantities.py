"""Physical values in messages: SI inside, the program's units when shown to a person.

Every computation and every output file is SI (m, rad, s, N, N·m).  A message for a person says
a length in mm, an angle in deg, a force in N, a moment in N·mm, as the programs write them
(``value=-2.35921`` for a joint angle says less than ``-135.2 deg``).  :class:`Physical` is a
float that knows its quantity: it is an ordinary SI number to code and to JSON, and shows itself
in those units.
"""

from __future__ import annotations

__all__ = ["DISPLAY_UNITS", "Physical", "show"]

#: The unit (name, size in SI) each quantity is shown in.
DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    "length": ("mm", 1e-3),
    "angle": ("deg", 3.141592653589793 / 180.0),
    "force": ("N", 1.0),
    "moment": ("N·mm", 1e-3),
    "time": ("s", 1.0),
    "stiffness": ("N/mm", 1e3),
    "angular_stiffness": ("N·mm/rad", 1e-3),
    "ratio": ("", 1.0),
}


def show(value: float, quantity: str, digits: int = 4) -> str:
    """``value`` (SI) in the display unit of ``quantity``: ``show(0.018, "length") == "18 mm"``."""
    unit, size = DISPLAY_UNITS[quantity]
    text = f"{value / size:.{digits}g}"
    return f"{text} {unit}" if unit else text


class Physical(float):
    """An SI float with a quantity; ``str()`` shows it in the quantity's display unit."""

    quantity: str

    def __new__(cls, value: float, quantity: str) -> Physical:
        if quantity not in DISPLAY_UNITS:
            raise ValueError(f"unknown quantity {quantity!r}")
        obj = super().__new__(cls, value)
        obj.quantity = quantity
        return obj

    def __str__(self) -> str:
        return show(float(self), self.quantity)

    def __reduce__(self) -> tuple[type, tuple[float, str]]:
        return (Physical, (float(self), self.quantity))
