"""Evaluation of expressions to :class:`~dexlang.semantics.units.Quantity` values.

Dimension errors, unknown names and units, bad shapes and division by zero raise a
:class:`~dexlang.errors.SourceError` pointing at the offending sub-expression.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np

from dexlang.dimensions import ANGLE, DIMENSIONLESS, Dim, dim_name, unit_value
from dexlang.errors import SourceError, SourceSpan
from dexlang.limits import MAX_MAGNITUDE
from dexlang.semantics.units import Quantity
from dexlang.syntax import ast

__all__ = ["UNKNOWN", "evaluate", "did_you_mean", "FUNCTIONS", "unknown_of"]

#: A value of unknown dimension and shape: a task parameter while checking a task on its own.
UNKNOWN = Quantity(math.nan, None, "any")


def unknown_of(dim: Dim | None) -> Quantity:
    """An unknown value, of dimension ``dim`` when that is known (annotated parameters)."""
    return Quantity(math.nan, dim, "any")


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    """A ``did you mean 'x'?`` hint for the closest candidate, or None."""
    import difflib  # lazily: only a program with an unknown name pays its import

    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None


def _fail(message: str, span: SourceSpan, hint: str | None = None) -> SourceError:
    return SourceError(message, span, hint=hint)


def _scalar_fn(
    fn: Callable[[float], float], arg_dim: Dim, out_dim: Dim, name: str
) -> Callable[[list[Quantity], SourceSpan], Quantity]:
    def apply(args: list[Quantity], span: SourceSpan) -> Quantity:
        _arity(name, args, 1, span)
        (q,) = args
        if not q.known:
            return Quantity(math.nan, out_dim, "any") if q.kind == "any" else q
        if q.kind != "scalar":
            raise _fail(f"{name}() takes a single number, not {q.describe()}", span)
        if q.dim != arg_dim:
            raise _fail(f"{name}() needs {_dn(arg_dim)}, got {q.describe()}", span)
        try:
            value = fn(float(q.value))
        except ValueError:
            raise _fail(f"{name}() is not defined for this value", span) from None
        return Quantity(value, out_dim)

    return apply


def _dn(dim: Dim) -> str:
    return dim_name(dim)


def _arity(name: str, args: list[Quantity], n: int, span: SourceSpan) -> None:
    if len(args) != n:
        raise _fail(f"{name}() takes {n} argument{'s' if n != 1 else ''}, got {len(args)}", span)


def _sqrt(args: list[Quantity], span: SourceSpan) -> Quantity:
    _arity("sqrt", args, 1, span)
    (q,) = args
    if not q.known:
        return UNKNOWN
    d = q.dimension
    if any(e % 2 for e in (d.length, d.mass, d.time, d.angle)):
        raise _fail(f"sqrt() of {q.describe()} has no dimension", span)
    if q.kind != "scalar" or q.value < 0:
        raise _fail("sqrt() needs a single non-negative number", span)
    half = Dim(d.length // 2, d.mass // 2, d.time // 2, d.angle // 2)
    return Quantity(math.sqrt(q.value), half)


def _abs(args: list[Quantity], span: SourceSpan) -> Quantity:
    _arity("abs", args, 1, span)
    (q,) = args
    if not q.known:
        return q
    return Quantity(np.abs(q.array) if q.kind != "scalar" else abs(float(q.value)), q.dim, q.kind)


def _norm(args: list[Quantity], span: SourceSpan) -> Quantity:
    _arity("norm", args, 1, span)
    (q,) = args
    if not q.known:
        return Quantity(math.nan, q.dim, "any")
    if q.kind not in ("vector", "list"):
        raise _fail(f"norm() takes a vector, not {q.describe()}", span)
    return Quantity(float(np.linalg.norm(q.value)), q.dim)


def _atan2(args: list[Quantity], span: SourceSpan) -> Quantity:
    _arity("atan2", args, 2, span)
    y, x = args
    if not (y.known and x.known):
        return Quantity(math.nan, ANGLE, "any")
    if y.kind != "scalar" or x.kind != "scalar" or y.dim != x.dim:
        raise _fail("atan2(y, x) takes two numbers of the same dimension", span)
    return Quantity(math.atan2(y.value, x.value), ANGLE)


#: Built-in functions callable in expressions.
FUNCTIONS: dict[str, Callable[[list[Quantity], SourceSpan], Quantity]] = {
    "sin": _scalar_fn(math.sin, ANGLE, DIMENSIONLESS, "sin"),
    "cos": _scalar_fn(math.cos, ANGLE, DIMENSIONLESS, "cos"),
    "tan": _scalar_fn(math.tan, ANGLE, DIMENSIONLESS, "tan"),
    "asin": _scalar_fn(math.asin, DIMENSIONLESS, ANGLE, "asin"),
    "acos": _scalar_fn(math.acos, DIMENSIONLESS, ANGLE, "acos"),
    "atan": _scalar_fn(math.atan, DIMENSIONLESS, ANGLE, "atan"),
    "atan2": _atan2,
    "sqrt": _sqrt,
    "abs": _abs,
    "norm": _norm,
}


def evaluate(expr: ast.Expr, scope: Mapping[str, Quantity]) -> Quantity:
    """The value of ``expr`` with names looked up in ``scope``.

    Every literal and every result of arithmetic or a function must stay within
    :data:`~dexlang.limits.MAX_MAGNITUDE` in SI units (so no infinity arises); NaN stands for "unknown" and passes.
    """
    with np.errstate(all="ignore"):
        return _eval(expr, scope)


def _eval(expr: ast.Expr, scope: Mapping[str, Quantity]) -> Quantity:
    return _DISPATCH[type(expr)](expr, scope)


def _in_range(q: Quantity, span: SourceSpan) -> Quantity:
    value = q.value
    too_large = (
        abs(value) > MAX_MAGNITUDE
        if isinstance(value, float)
        else bool(np.any(np.abs(value) > MAX_MAGNITUDE))
    )
    if too_large:
        raise _fail(f"this value is out of range (beyond {MAX_MAGNITUDE:g} in SI units)", span)
    return q


def _number(e: ast.Number, scope: Mapping[str, Quantity]) -> Quantity:
    if e.unit is None:
        return _in_range(Quantity(e.value, DIMENSIONLESS), e.span)
    factor, dim = _unit(e.unit, e.span)
    return _in_range(Quantity(e.value * factor, dim), e.span)


def _unit(unit: str, span: SourceSpan) -> tuple[float, Dim]:
    try:
        return unit_value(unit)
    except KeyError as exc:
        raise _fail(f"unknown unit '{exc.args[0]}' in '{unit}'", span) from None


def _name(e: ast.Name, scope: Mapping[str, Quantity]) -> Quantity:
    value = scope.get(e.name)
    if value is None:
        hint = did_you_mean(e.name, list(scope) + list(FUNCTIONS))
        raise _fail(f"unknown name '{e.name}'", e.span, hint)
    return value


def _call(e: ast.Call, scope: Mapping[str, Quantity]) -> Quantity:
    fn = FUNCTIONS.get(e.func.name)
    if fn is None:
        hint = did_you_mean(e.func.name, FUNCTIONS) or f"functions: {', '.join(FUNCTIONS)}"
        raise _fail(f"unknown function '{e.func.name}'", e.func.span, hint)
    return _in_range(fn([_eval(a, scope) for a in e.args], e.span), e.span)


def _apply_unit(q: Quantity, unit: str | None, span: SourceSpan) -> Quantity:
    if unit is None:
        return q
    factor, dim = _unit(unit, span)
    if q.dim is None:
        return Quantity(q.value * factor, None, q.kind)
    if q.dim != DIMENSIONLESS:
        raise _fail(
            f"unit '{unit}' applied to {q.describe()}",
            span,
            "units go on plain numbers: write (1, 2, 3) mm or 2 * x",
        )
    return _in_range(Quantity(q.value * factor, dim, q.kind), span)


def _paren(e: ast.Paren, scope: Mapping[str, Quantity]) -> Quantity:
    return _apply_unit(_eval(e.expr, scope), e.unit, e.span)


def _is_plain_zero(q: Quantity) -> bool:
    return q.dim == DIMENSIONLESS and q.kind == "scalar" and q.value == 0


def _same_dim(items: list[Quantity], spans: list[SourceSpan], what: str) -> Dim | None:
    """The common dimension of the items; a plain ``0`` fits any dimension: ``(0, 0, -h)``."""
    dimensioned = [q for q in items if q.known and not _is_plain_zero(q)]
    if not dimensioned:
        return DIMENSIONLESS if all(q.known for q in items) else None
    first = dimensioned[0]
    for q, span in zip(items, spans):
        if q.known and not _is_plain_zero(q) and q.dim != first.dim:
            raise _fail(f"{what} mixes {first.describe()} and {q.describe()}", span)
    return first.dim


def _as_float(q: Quantity) -> float:
    return float(q.value) if q.kind == "scalar" else math.nan


def _vector(e: ast.VectorLit, scope: Mapping[str, Quantity]) -> Quantity:
    items = [_eval(x, scope) for x in e.items]
    for q, x in zip(items, e.items):
        if q.kind not in ("scalar", "any"):
            raise _fail(f"a vector's components must be numbers, not {q.describe()}", x.span)
    dim = _same_dim(items, [x.span for x in e.items], "this vector")
    if any(not q.known for q in items):
        dim = None
    value = np.array([_as_float(q) for q in items])
    return _apply_unit(Quantity(value, dim, "vector"), e.unit, e.span)


def _list(e: ast.ListLit, scope: Mapping[str, Quantity]) -> Quantity:
    items = [_eval(x, scope) for x in e.items]
    if not items:
        raise _fail("an empty list has no value", e.span)
    kinds = {q.kind for q in items}
    dim = _same_dim(items, [x.span for x in e.items], "this list")
    if any(not q.known for q in items):
        dim = None
    if kinds <= {"scalar", "any"}:
        q = Quantity(np.array([_as_float(q) for q in items]), dim, "list")
    elif kinds <= {"vector", "list"} and len({len(q.array) for q in items}) == 1:
        q = Quantity(np.array([q.value for q in items], dtype=float), dim, "matrix")
    elif "any" in kinds:
        return UNKNOWN
    else:
        raise _fail("a list holds numbers (an interval [lo, hi]) or rows of equal length (a matrix)", e.span)
    return _apply_unit(q, e.unit, e.span)


def _chain(e: ast.Chain, scope: Mapping[str, Quantity]) -> Quantity:
    """A sum or product, left to right; the k-th operation's errors point at the chain up to
    its k-th operand, as a nested binary operation's would."""
    result = _eval(e.operands[0], scope)
    for k, op in enumerate(e.ops, start=1):
        right = e.operands[k]
        result = _operate(op, result, _eval(right, scope), e.upto(k), right.span)
    return result


def _operate(op: str, a: Quantity, b: Quantity, span: SourceSpan, right: SourceSpan) -> Quantity:
    if a.kind == "any" or b.kind == "any" or a.dim is None or b.dim is None:
        return _unknown_binop(op, a, b)
    if op in "+-":
        return _in_range(_add(op, a, b, span), span)
    return _in_range(_mul(op, a, b, span, right), span)


def _unknown_binop(op: str, a: Quantity, b: Quantity) -> Quantity:
    """Arithmetic where a shape is unknown: keep what can be known (dimension, other shape)."""
    known = b if a.kind == "any" else a
    kind = known.kind if op in "+-*" else a.kind
    value = np.full(np.shape(known.value), math.nan) if kind != "any" else math.nan
    if a.dim is None or b.dim is None:
        return Quantity(value, None, kind)
    if op in "+-":
        return Quantity(value, a.dim if a.dim == b.dim else None, kind)
    return Quantity(value, a.dim * b.dim if op == "*" else a.dim / b.dim, kind)


def _add(op: str, a: Quantity, b: Quantity, span: SourceSpan) -> Quantity:
    word = "add" if op == "+" else "subtract"
    if a.dim != b.dim:
        raise _fail(f"cannot {word} {a.describe()} and {b.describe()}", span)
    if a.kind != b.kind or np.shape(a.value) != np.shape(b.value):
        raise _fail(f"cannot {word} {a.describe()} and {b.describe()} (shapes differ)", span)
    value = a.value + b.value if op == "+" else a.value - b.value
    return Quantity(value, a.dim, a.kind)


def _mul(op: str, a: Quantity, b: Quantity, span: SourceSpan, right: SourceSpan) -> Quantity:
    dim = a.dimension * b.dimension if op == "*" else a.dimension / b.dimension
    if op == "/":
        if b.kind != "scalar":
            raise _fail(f"cannot divide by {b.describe()}", right)
        if b.value == 0:
            raise _fail("division by zero", right)
        return Quantity(a.value / b.value, dim, a.kind)
    if a.kind == "scalar" or b.kind == "scalar":
        kind = b.kind if a.kind == "scalar" else a.kind
        return Quantity(a.value * b.value, dim, kind)
    if a.kind == "matrix" and b.kind in ("matrix", "vector") and a.array.shape[1] == b.array.shape[0]:
        return Quantity(a.array @ b.array, dim, b.kind)
    raise _fail(f"cannot multiply {a.describe()} by {b.describe()}", span)


def _neg(e: ast.Neg, scope: Mapping[str, Quantity]) -> Quantity:
    q = _eval(e.operand, scope)
    return Quantity(-q.value, q.dim, q.kind)


_DISPATCH: dict[type, Callable[[Any, Mapping[str, Quantity]], Quantity]] = {
    ast.Number: _number,
    ast.Name: _name,
    ast.Call: _call,
    ast.Paren: _paren,
    ast.VectorLit: _vector,
    ast.ListLit: _list,
    ast.Chain: _chain,
    ast.Neg: _neg,
}
