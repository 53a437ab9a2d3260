"""Typed reading of expressions: scalars, vectors, intervals and rotations of a given dimension.

Each reader evaluates an expression, checks its dimension, shape and range, records any error
in the :class:`~dexlang.semantics.model.Diagnostics` and returns ``None`` on error.  A value
that must be positive (or not negative) and is not zero is at least
:data:`~dexlang.limits.MIN_POSITIVE` in SI units.  Values
that are unknown (NaN: a task checked without arguments) pass every range check.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from dexlang.dimensions import ANGLE, DIMENSIONLESS, Dim, dim_name, display_unit, unit_value
from dexlang.errors import SourceError, SourceSpan
from dexlang.limits import MIN_POSITIVE
from dexlang.rotations import axis_angle_matrix
from dexlang.semantics.evaluate import evaluate
from dexlang.semantics.model import Diagnostics
from dexlang.semantics.units import Quantity
from dexlang.syntax import ast

__all__ = ["Values", "fmt"]


def fmt(value: float, dim: Dim | None) -> str:
    """A SI value shown in the dimension's usual unit: ``-5 mm``, ``30 deg``."""
    unit = display_unit(dim) if dim is not None else ""
    if not unit:
        return f"{value:g}"
    try:
        factor, _ = unit_value(unit)
    except KeyError:
        return f"{value:g} {unit}"
    return f"{value / factor:g} {unit}"


def _known(value: float | np.ndarray) -> bool:
    return not bool(np.any(np.isnan(value)))


class Values:
    """Readers of typed values from expressions, reporting into ``diag``."""

    def __init__(self, diag: Diagnostics) -> None:
        self.diag = diag

    def eval(self, expr: ast.Expr, scope: Mapping[str, Quantity]) -> Quantity | None:
        """The value of an expression, or None after reporting its error."""
        try:
            return evaluate(expr, scope)
        except SourceError as err:
            self.diag.add(err)
            return None

    def _dim_ok(self, q: Quantity, dim: Dim, what: str, span: SourceSpan, shape: str) -> bool:
        if q.dim is None or q.dim == dim:
            return True
        want = dim_name(dim, plural=shape != "")
        hint = None
        unit = display_unit(dim)
        if q.dim == DIMENSIONLESS and unit:
            hint = f"add a unit, e.g. {unit}"
        self.diag.error(f"{what} must be {shape}{want}, not {q.describe()}", span, hint)
        return False

    def scalar(
        self,
        expr: ast.Expr,
        scope: Mapping[str, Quantity],
        dim: Dim,
        what: str,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        signed_amount: bool = False,
    ) -> float | None:
        """A single number of dimension ``dim``; ``positive`` and ``nonnegative`` bound its sign,
        and those and ``signed_amount`` (an angle or a distance to move, of either sign) refuse a
        value closer to 0 than :data:`~dexlang.limits.MIN_POSITIVE` that is not 0."""
        q = self.eval(expr, scope)
        if q is None:
            return None
        if q.kind not in ("scalar", "any"):
            self.diag.error(f"{what} must be a single value, not {q.describe()}", expr.span)
            return None
        if not self._dim_ok(q, dim, what, expr.span, ""):
            return None
        value = float(q.value) if q.kind == "scalar" else math.nan
        if _known(value):
            if positive and value <= 0:
                self.diag.error(f"{what} must be positive, got {fmt(value, dim)}", expr.span)
                return None
            if nonnegative and value < 0:
                self.diag.error(f"{what} must not be negative, got {fmt(value, dim)}", expr.span)
                return None
            if (positive or nonnegative or signed_amount) and 0 < abs(value) < MIN_POSITIVE:
                least = f"at least {MIN_POSITIVE:g} in SI units" + (" in size, or 0" if signed_amount else "")
                self.diag.error(f"{what} is too small to be used: {fmt(value, dim)} ({least})", expr.span)
                return None
        return value

    def integer(
        self, expr: ast.Expr, scope: Mapping[str, Quantity], what: str, *, minimum: int = 1
    ) -> int | None:
        """A plain whole number >= ``minimum`` (repeat counts, runs, joint numbers)."""
        value = self.scalar(expr, scope, DIMENSIONLESS, what)
        if value is None or not _known(value):
            return None if value is None else minimum
        if value != int(value) or value < minimum:
            self.diag.error(f"{what} must be a whole number >= {minimum}, got {value:g}", expr.span)
            return None
        return int(value)

    def vector(
        self,
        expr: ast.Expr,
        scope: Mapping[str, Quantity],
        dim: Dim,
        what: str,
        *,
        nonzero: bool = False,
        unit: bool = False,
        positive: bool = False,
    ) -> np.ndarray | None:
        """A 3-vector of dimension ``dim``; ``unit`` normalises it (and implies ``nonzero``);
        ``positive``: every component at least :data:`~dexlang.limits.MIN_POSITIVE` (sizes)."""
        q = self.eval(expr, scope)
        if q is None:
            return None
        if q.kind == "any":
            return np.full(3, math.nan)
        if q.kind != "vector" or len(q.array) != 3:
            example = "(0, 0, 1)" if dim == DIMENSIONLESS else f"(0, 0, 1) {display_unit(dim)}"
            self.diag.error(
                f"{what} must be a vector (x, y, z), not {q.describe()}", expr.span, f"write it as {example}"
            )
            return None
        if not self._dim_ok(q, dim, what, expr.span, "a vector of "):
            return None
        value = np.array(q.value, dtype=float)
        if not _known(value):
            return value
        if positive and np.any(value < MIN_POSITIVE):
            k = int(np.argmin(value))
            shown = fmt(float(value[k]), dim)
            if value[k] <= 0:
                self.diag.error(f"every component of {what} must be positive, got {shown}", expr.span)
            else:
                self.diag.error(
                    f"{what} is too small to be used: {shown} (every component at least {MIN_POSITIVE:g} in SI units)",
                    expr.span,
                )
            return None
        norm = float(np.linalg.norm(value))
        if (nonzero or unit) and norm < 1e-12:
            self.diag.error(f"{what} must not be zero", expr.span)
            return None
        return value / norm if unit else value

    def interval(
        self,
        expr: ast.Expr,
        scope: Mapping[str, Quantity],
        dim: Dim,
        what: str,
        *,
        allow_scalar: bool = False,
    ) -> tuple[float, float] | None:
        """``[lo, hi]`` with ``lo <= hi``; a single value ``v`` means ``[v, v]`` if allowed."""
        q = self.eval(expr, scope)
        if q is None:
            return None
        if q.kind == "any":
            return (math.nan, math.nan)
        if allow_scalar and q.kind == "scalar":
            if not self._dim_ok(q, dim, what, expr.span, ""):
                return None
            return (float(q.value), float(q.value))
        if q.kind != "list" or len(q.array) != 2:
            self.diag.error(f"{what} must be an interval [lo, hi], not {q.describe()}", expr.span)
            return None
        if not self._dim_ok(q, dim, what, expr.span, "an interval of "):
            return None
        lo, hi = (float(v) for v in q.array)
        if _known(q.value) and lo > hi:
            self.diag.error(
                f"{what}: the interval [{fmt(lo, dim)}, {fmt(hi, dim)}] is not ordered",
                expr.span,
                f"write [{fmt(hi, dim)}, {fmt(lo, dim)}]",
            )
            return None
        return (lo, hi)

    def rotation(self, rot: ast.Rotation, scope: Mapping[str, Quantity], what: str) -> np.ndarray | None:
        """``rotation M`` (3x3, orthonormal, det +1) or ``rotation ANGLE about AXIS``."""
        if rot.axis is not None:
            angle = self.scalar(rot.value, scope, ANGLE, f"the angle of {what}")
            axis = self.vector(rot.axis, scope, DIMENSIONLESS, f"the axis of {what}", unit=True)
            if angle is None or axis is None:
                return None
            return axis_angle_matrix(axis, angle) if _known(axis) and _known(angle) else np.eye(3)
        q = self.eval(rot.value, scope)
        if q is None:
            return None
        if q.kind == "any":
            return np.eye(3)
        if q.kind != "matrix" or q.array.shape != (3, 3):
            self.diag.error(
                f"{what} must be a 3x3 matrix [[..], [..], [..]] or 'ANGLE about AXIS', not {q.describe()}",
                rot.value.span,
            )
            return None
        if not self._dim_ok(q, DIMENSIONLESS, what, rot.value.span, "a matrix of "):
            return None
        return self._orthonormal(q.array, what, rot.value.span)

    def _orthonormal(self, m: np.ndarray, what: str, span: SourceSpan) -> np.ndarray | None:
        if not _known(m):
            return np.eye(3)
        error = float(np.max(np.abs(m.T @ m - np.eye(3))))
        if error > 1e-3 or np.linalg.det(m) < 0:
            self.diag.error(
                f"{what} is not a rotation matrix",
                span,
                "the rows must be unit length, mutually orthogonal, with determinant +1",
            )
            return None
        u, _, vt = np.linalg.svd(m)
        return u @ vt
