"""Physical dimensions, their names in words, and the language's unit table (issue 11).

A :class:`Dim` is a vector of integer exponents over length, mass, time and plane angle.
Angle is kept as its own base dimension so that ``30 mm`` where ``30 deg`` was meant is an
error.  Values are stored in SI (m, kg, s, rad); ``N = kg m / s^2``.

:data:`UNITS` is the source of the unit names: the lexicon's
:data:`~dexlang.syntax.lexicon.UNIT_NAMES` (the parser's hints, completion) is derived from it,
and :mod:`dexlang.semantics.units` reads values with it.  Decision: the grammar's ``_UNIT_NAME``
terminal (``grammar/dexlang.lark``) and the editors' TextMate grammar still spell the names out,
and tests prove they are this table exactly (``tests/syntax/test_syntax_units.py``,
``tests/editors``), rather than the grammar being completed at load time: the ``.lark`` file
then stays a whole grammar that Lark, editors and readers take as it is, and the editors'
grammar, which no loader completes, is held to the table in the same way.  A foundation module
(no numpy): the syntax stage needs the names and may not import semantics.
"""

from __future__ import annotations

import math

from msgspec import Struct

__all__ = [
    "Dim",
    "DIMENSIONLESS",
    "LENGTH",
    "MASS",
    "TIME",
    "ANGLE",
    "FORCE",
    "MOMENT",
    "LINEAR_STIFFNESS",
    "ANGULAR_STIFFNESS",
    "LINEAR_SPEED",
    "ANGULAR_SPEED",
    "UNITS",
    "unit_value",
    "dim_name",
    "display_unit",
]


class Dim(Struct, frozen=True):
    """Exponents of length, mass, time and angle."""

    length: int = 0
    mass: int = 0
    time: int = 0
    angle: int = 0

    def __mul__(self, other: Dim) -> Dim:
        return Dim(
            self.length + other.length,
            self.mass + other.mass,
            self.time + other.time,
            self.angle + other.angle,
        )

    def __truediv__(self, other: Dim) -> Dim:
        return Dim(
            self.length - other.length,
            self.mass - other.mass,
            self.time - other.time,
            self.angle - other.angle,
        )

    def __str__(self) -> str:
        return dim_name(self)


DIMENSIONLESS = Dim()
LENGTH = Dim(length=1)
MASS = Dim(mass=1)
TIME = Dim(time=1)
ANGLE = Dim(angle=1)
FORCE = Dim(length=1, mass=1, time=-2)
MOMENT = FORCE * LENGTH
LINEAR_STIFFNESS = FORCE / LENGTH
ANGULAR_STIFFNESS = MOMENT / ANGLE
LINEAR_SPEED = LENGTH / TIME
ANGULAR_SPEED = ANGLE / TIME

#: unit name -> (factor to SI, dimension)
UNITS: dict[str, tuple[float, Dim]] = {
    "um": (1e-6, LENGTH),
    "mm": (1e-3, LENGTH),
    "cm": (1e-2, LENGTH),
    "m": (1.0, LENGTH),
    "deg": (math.pi / 180.0, ANGLE),
    "rad": (1.0, ANGLE),
    "ms": (1e-3, TIME),
    "s": (1.0, TIME),
    "min": (60.0, TIME),
    "mN": (1e-3, FORCE),
    "N": (1.0, FORCE),
    "kN": (1e3, FORCE),
    "mg": (1e-6, MASS),
    "g": (1e-3, MASS),
    "kg": (1.0, MASS),
}


_NAMES: dict[Dim, tuple[str, str]] = {
    DIMENSIONLESS: ("plain number", ""),
    LENGTH: ("length", "mm"),
    MASS: ("mass", "g"),
    TIME: ("time", "s"),
    ANGLE: ("angle", "deg"),
    FORCE: ("force", "N"),
    MOMENT: ("moment", "N*mm"),
    LINEAR_STIFFNESS: ("stiffness", "N/mm"),
    ANGULAR_STIFFNESS: ("angular stiffness", "N*mm/rad"),
    LINEAR_SPEED: ("speed", "mm/s"),
    ANGULAR_SPEED: ("angular speed", "deg/s"),
}


def _base_units(dim: Dim) -> str:
    parts = [
        (u, e) for u, e in (("m", dim.length), ("kg", dim.mass), ("s", dim.time), ("rad", dim.angle)) if e
    ]
    num = "*".join(u if e == 1 else f"{u}^{e}" for u, e in parts if e > 0) or "1"
    den = "*".join(u if e == -1 else f"{u}^{-e}" for u, e in parts if e < 0)
    return f"{num}/{den}" if den else num


def _noun(dim: Dim) -> tuple[str, str]:
    return _NAMES.get(dim) or ("value", _base_units(dim))


def display_unit(dim: Dim) -> str:
    """The unit values of this dimension are shown in (``mm``, ``N*mm``; ``""`` if none)."""
    return _noun(dim)[1]


def dim_name(dim: Dim | None, plural: bool = False) -> str:
    """A dimension in words, e.g. ``a length (mm)``, or plural ``lengths (mm)``."""
    if dim is None:
        return "values of any dimension" if plural else "a value of any dimension"
    noun, unit = _noun(dim)
    suffix = f" ({unit})" if unit else ""
    if plural:
        return f"{noun}es{suffix}" if noun.endswith(("s", "x", "sh", "ch")) else f"{noun}s{suffix}"
    article = "an" if noun[0] in "aeiou" else "a"
    return f"{article} {noun}{suffix}"


def unit_value(unit: str) -> tuple[float, Dim]:
    """Factor to SI and dimension of a (compound) unit such as ``N*mm/rad``.

    Raises KeyError naming the first unknown part.
    """
    factor, dim = 1.0, DIMENSIONLESS
    op = "*"
    token = ""
    for ch in unit + "*":
        if ch in "*/":
            f, d = UNITS[token]
            if op == "*":
                factor, dim = factor * f, dim * d
            else:
                factor, dim = factor / f, dim / d
            op, token = ch, ""
        else:
            token += ch
    return factor, dim
