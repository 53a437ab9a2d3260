"""Parameter spaces of a sweep: ``--param NAME=LO..HI:N``, ``--set NAME=VALUE``, and sampling.

Values are written as in the language (``-5mm``, ``7 deg``, ``0.2``, ``(0, 0, -145) mm``) and
parsed by the language's own expression parser and evaluated with its units, in an empty
scope (no names: a value is numbers, units and arithmetic).  Everything is held in SI; each
range remembers the unit its bounds were written in (``mm`` for ``-5mm..5mm``), in which the
summary and the plots show it.

Several ranges make a grid (:func:`grid`, the first range varying slowest); ``--samples N``
draws a scrambled Sobol' sample over the same box instead (:func:`sobol`, scipy.stats.qmc;
``N`` a power of two keeps the sequence's balance properties).  Bad text is a
:class:`~dexlang.errors.UsageError` naming the option.
"""

from __future__ import annotations

import itertools
import math
import warnings

from msgspec import Struct

from dexlang.dimensions import DIMENSIONLESS, Dim, dim_name, display_unit, unit_value
from dexlang.errors import DexError, SourceError, SourceErrors, UsageError
from dexlang.semantics.units import Quantity
from dexlang.syntax import ast

__all__ = [
    "ParamRange",
    "FixedValue",
    "parse_range",
    "parse_fixed",
    "parse_value",
    "grid",
    "sobol",
    "MIN_POINTS",
]

#: The fewest values a range may have (one value is a ``--set``).
MIN_POINTS = 2

_RANGE_FORM = "NAME=LO..HI:N, e.g. err_x=-5mm..5mm:21"


class ParamRange(Struct, frozen=True):
    """A swept parameter: ``n`` values from ``lo`` to ``hi`` (SI), shown in ``unit``.

    ``n`` is None when only a sample is drawn (``--samples``) and no count was given."""

    name: str
    lo: float
    hi: float
    n: int | None
    dim: Dim
    unit: str
    text: str

    @property
    def scale(self) -> float:
        """SI value per display unit (1000 mm per m: 0.001)."""
        return unit_value(self.unit)[0] if self.unit else 1.0

    def shown(self, value: float) -> str:
        """``value`` (SI) in the display unit, e.g. ``-2.5 mm``."""
        return f"{value / self.scale:.6g}{' ' + self.unit if self.unit else ''}"

    def values(self) -> list[float]:
        """The ``n`` evenly spaced values (SI), both bounds included.

        They are spaced in the display unit and rounded there to 15 significant digits, so
        that each is the value the language gives the literal: the fourth of
        ``-5mm..5mm:21`` is exactly what ``-3.5 mm`` is in a program."""
        assert self.n is not None, "a range parsed for a grid has a count"
        lo, hi = self.lo / self.scale, self.hi / self.scale
        step = (hi - lo) / (self.n - 1)
        return [float(f"{lo + k * step:.15g}") * self.scale for k in range(self.n)]


class FixedValue(Struct, frozen=True):
    """A fixed override ``--set NAME=VALUE`` (SI)."""

    name: str
    value: Quantity
    text: str


def _where(err: SourceError) -> str:
    hint = f"\nhint: {err.hint}" if err.hint else ""
    return f"{err.message}{hint}"


def parse_value(text: str, option: str) -> tuple[Quantity, str]:
    """A value as the language reads it: its quantity (SI) and the unit it was written in
    (``mm`` for ``-5 mm``; the language's display unit when there is none at the top).

    ``option`` (``--param err_x=...``) names the option in errors."""
    from dexlang.semantics.evaluate import evaluate
    from dexlang.syntax.parser import parse_expression

    if not text.strip():
        raise UsageError(f"{option}: a value is missing")
    try:
        expr = parse_expression(text, option)
        quantity = evaluate(expr, {})
    except SourceErrors as exc:
        raise UsageError(f"{option}: bad value '{text}': {_where(exc.errors[0])}") from None
    except SourceError as exc:
        raise UsageError(f"{option}: bad value '{text}': {_where(exc)}") from None
    except DexError as exc:
        raise UsageError(f"{option}: bad value '{text}': {exc}") from None
    return quantity, _written_unit(expr) or display_unit(quantity.dim or DIMENSIONLESS)


def _written_unit(expr: ast.Expr) -> str | None:
    while isinstance(expr, ast.Neg):
        expr = expr.operand
    if isinstance(expr, (ast.Number, ast.Paren, ast.VectorLit, ast.ListLit)):
        return expr.unit
    return None


def _split_name(text: str, option: str, form: str) -> tuple[str, str]:
    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or not name.isidentifier():
        raise UsageError(f"{option} {text}: expected {form}")
    return name, rest


def parse_range(text: str, *, need_count: bool = True) -> ParamRange:
    """``NAME=LO..HI:N`` as a :class:`ParamRange` (``:N`` optional when ``need_count`` is
    false, i.e. with ``--samples``)."""
    name, rest = _split_name(text, "--param", _RANGE_FORM)
    option = f"--param {text}"
    bounds, count = rest, None
    head, colon, tail = rest.rpartition(":")
    if colon:
        bounds, count = head, tail.strip()
    if bounds.count("..") != 1:
        raise UsageError(f"{option}: expected {_RANGE_FORM}")
    lo_text, hi_text = bounds.split("..")
    lo, lo_unit = parse_value(lo_text, f"--param {name}")
    hi, hi_unit = parse_value(hi_text, f"--param {name}")
    for q, part in ((lo, lo_text), (hi, hi_text)):
        if q.kind != "scalar":
            raise UsageError(f"{option}: '{part.strip()}' is {q.describe()}; a range runs over numbers")
    if lo.dim != hi.dim:
        raise UsageError(f"{option}: LO is {dim_name(lo.dim)} but HI is {dim_name(hi.dim)}")
    if not float(lo.value) < float(hi.value):
        raise UsageError(f"{option}: LO must be below HI")
    n = _count(count, option, need_count)
    assert lo.dim is not None
    return ParamRange(name, float(lo.value), float(hi.value), n, lo.dim, lo_unit or hi_unit, text)


def _count(count: str | None, option: str, need_count: bool) -> int | None:
    if count is None:
        if need_count:
            raise UsageError(f"{option}: how many values? expected {_RANGE_FORM}")
        return None
    if not count.isdigit() or int(count) < MIN_POINTS:
        raise UsageError(
            f"{option}: N must be a whole number of at least {MIN_POINTS} "
            f"(for one value use --set NAME=VALUE)"
        )
    return int(count)


def parse_fixed(text: str) -> FixedValue:
    """``NAME=VALUE`` as a :class:`FixedValue`."""
    name, rest = _split_name(text, "--set", "NAME=VALUE, e.g. mu=0.5")
    quantity, _ = parse_value(rest, f"--set {name}")
    return FixedValue(name, quantity, text)


def grid(ranges: list[ParamRange]) -> list[tuple[float, ...]]:
    """Every combination of the ranges' values, the first range varying slowest."""
    return [tuple(p) for p in itertools.product(*(r.values() for r in ranges))]


def sobol(ranges: list[ParamRange], n: int, seed: int) -> list[tuple[float, ...]]:
    """The first ``n`` points of a scrambled Sobol' sequence (seeded) scaled to the box of
    the ranges; the same ``seed`` draws the same points (so ``--resume`` finds them)."""
    from scipy.stats import qmc

    engine = qmc.Sobol(d=len(ranges), scramble=True, rng=seed)
    with warnings.catch_warnings():  # "balance properties need n a power of 2": documented
        warnings.simplefilter("ignore", UserWarning)
        unit = engine.random_base2(math.ceil(math.log2(n))) if n > 1 else engine.random(1)
    points = qmc.scale(unit[:n], [r.lo for r in ranges], [r.hi for r in ranges])
    return [tuple(float(v) for v in p) for p in points]
