"""Overrides: which names a sweep may set, checking what it sets them to, and setting them.

A sweep sets a ``const`` of the program (of any of its modules) or a parameter of the task
that ``run`` calls.  An override is applied to the parsed modules, before checking: the
constant's expression, or the ``run`` call's argument, is replaced by a literal of the
override's value in SI base units (``0.005 m``, ``0.3 kg*m/s/s``: factors of one, so the
value is exact), keeping the replaced expression's source position.  The program is then
checked and compiled as usual, so every check of the language applies to the new value, and
whatever depends on the name (other constants, the hand, the grasps, the moves) follows it.
The checker itself is not changed.

The dimension an override must have is the constant's, or the task parameter's declared
unit (``err_x: mm``), else that of the argument the ``run`` call passes.
"""

from __future__ import annotations

from collections.abc import Mapping

import msgspec.structs
import numpy as np
from msgspec import Struct

from dexlang.dimensions import DIMENSIONLESS, Dim, dim_name, display_unit, unit_value
from dexlang.errors import SourceSpan, UsageError
from dexlang.semantics.checker import Analysis
from dexlang.semantics.evaluate import did_you_mean, evaluate
from dexlang.semantics.units import Quantity
from dexlang.syntax import ast

__all__ = ["Sweepable", "sweepables", "check_override", "override_modules", "literal"]


class Sweepable(Struct, frozen=True):
    """A name a sweep may set: a ``constant`` or a ``parameter`` of the run task (its
    ``index`` in the run call).  ``value`` is the program's own (the constant's value or the
    run call's argument); ``dim`` the dimension an override must have."""

    name: str
    kind: str
    value: Quantity
    dim: Dim | None
    span: SourceSpan
    index: int = -1

    def describe(self) -> str:
        """``constant 'mu' (a plain number)`` or ``parameter 'err_x' of main (a length (mm))``."""
        what = "constant" if self.kind == "constant" else "parameter"
        return f"{what} '{self.name}' ({self.value.describe() if self.dim is None else dim_name(self.dim)})"


def _param_dim(param: ast.Param, argument: Quantity) -> Dim | None:
    if param.unit is not None:
        return unit_value(param.unit)[1]
    return argument.dim


def sweepables(analysis: Analysis) -> dict[str, Sweepable]:
    """The constants and run-task parameters of a checked program (without errors).

    A run-task parameter that has the name of a constant is a usage error: a sweep could not
    tell which is meant."""
    defs = analysis.defs
    table = {
        name: Sweepable(name, "constant", q, q.dim, defs.where[name][1])
        for name, q in defs.consts.items()
        if name in defs.where
    }
    if not defs.runs:
        return table
    run = defs.runs[0]
    task = defs.tasks[run.task.name]
    for index, (param, arg) in enumerate(zip(task.params, run.args, strict=True)):
        name = param.name.name
        if name in table:
            raise UsageError(
                f"'{name}' is both a constant ({table[name].span}) and a parameter of "
                f"{task.name.name}() ({param.span}): a sweep cannot tell which to set; rename one"
            )
        value = evaluate(arg, defs.consts)
        table[name] = Sweepable(name, "parameter", value, _param_dim(param, value), param.span, index)
    return table


def _names_text(table: Mapping[str, Sweepable]) -> str:
    return ", ".join(table[n].describe() for n in sorted(table)) or "none"


def check_override(
    table: Mapping[str, Sweepable], name: str, value: Quantity, option: str, *, scalar: bool
) -> Sweepable:
    """The :class:`Sweepable` ``name`` if ``value`` fits it (dimension and shape), else a
    :class:`UsageError` naming ``option``; ``scalar``: a swept range (one number)."""
    target = table.get(name)
    if target is None:
        hint = did_you_mean(name, table)
        raise UsageError(
            f"{option}: the program has no constant or run-task parameter '{name}'"
            f"\nhint: {hint + ' ' if hint else ''}it has: {_names_text(table)}"
        )
    if target.dim is not None and value.dim != target.dim:
        raise UsageError(
            f"{option}: {target.describe()} cannot take {value.describe()}"
            + (f"\nhint: add a unit, e.g. {_example(target.dim)}" if value.dim == DIMENSIONLESS else "")
        )
    own = target.value
    if scalar and own.kind not in ("scalar", "any"):
        raise UsageError(f"{option}: {target.describe()} is {own.describe()}; --param sweeps one number")
    if own.kind in ("vector", "list", "matrix") and (
        own.kind != value.kind or np.shape(own.value) != np.shape(value.value)
    ):
        raise UsageError(f"{option}: {target.describe()} is {own.describe()}, not {value.describe()}")
    if own.kind == "scalar" and value.kind != "scalar":
        raise UsageError(f"{option}: {target.describe()} is a single value, not {value.describe()}")
    return target


def _example(dim: Dim) -> str:
    return f"5 {display_unit(dim)}"


# ---------------------------------------------------------------------- rewriting


def _si_units(dim: Dim) -> tuple[str, str]:
    """The SI base units of ``dim`` above and below the line: ``("m*kg", "s*s")`` for N."""
    pairs = (("m", dim.length), ("kg", dim.mass), ("s", dim.time), ("rad", dim.angle))
    up = [u for u, e in pairs for _ in range(max(e, 0))]
    down = [u for u, e in pairs for _ in range(max(-e, 0))]
    return "*".join(up), "*".join(down)


def _plain(value: float | np.ndarray, kind: str, span: SourceSpan, unit: str | None) -> ast.Expr:
    if kind == "scalar":
        return ast.Number(float(value), unit, span)
    array = np.asarray(value, dtype=float)
    if kind == "matrix":
        rows = tuple(
            ast.ListLit(tuple(ast.Number(float(v), None, span) for v in r), None, span) for r in array
        )
        return ast.ListLit(rows, unit, span)
    items = tuple(ast.Number(float(v), None, span) for v in array)
    return ast.VectorLit(items, unit, span) if kind == "vector" else ast.ListLit(items, unit, span)


def literal(value: Quantity, span: SourceSpan) -> ast.Expr:
    """An expression that evaluates to exactly ``value``, at ``span``."""
    assert value.dim is not None, "an override has a known dimension"
    up, down = _si_units(value.dim)
    if up:
        unit = up + "".join(f"/{u}" for u in down.split("*") if u)
        return _plain(value.value, value.kind, span, unit)
    expr = _plain(value.value, value.kind, span, None)
    return ast.Chain(("/",), (expr, ast.Number(1.0, down, span)), span) if down else expr


def _with_const(module: ast.Module, values: Mapping[str, Quantity]) -> ast.Module:
    if not any(isinstance(item, ast.Const) and item.name.name in values for item in module.items):
        return module
    items = tuple(
        msgspec.structs.replace(item, value=literal(values[item.name.name], item.value.span))
        if isinstance(item, ast.Const) and item.name.name in values
        else item
        for item in module.items
    )
    return msgspec.structs.replace(module, items=items)


def _with_args(module: ast.Module, args: Mapping[int, Quantity]) -> ast.Module:
    def replaced(item: ast.Item) -> ast.Item:
        if not isinstance(item, ast.RunAst):
            return item
        new = tuple(literal(args[k], arg.span) if k in args else arg for k, arg in enumerate(item.args))
        return msgspec.structs.replace(item, args=new)

    return msgspec.structs.replace(module, items=tuple(replaced(item) for item in module.items))


def override_modules(
    modules: list[ast.Module], table: Mapping[str, Sweepable], values: Mapping[str, Quantity]
) -> list[ast.Module]:
    """``modules`` (the main module last) with the constants and run arguments in ``values``
    replaced; modules without an override are the same objects."""
    consts = {n: q for n, q in values.items() if table[n].kind == "constant"}
    args = {table[n].index: q for n, q in values.items() if table[n].kind == "parameter"}
    out = [_with_const(m, consts) for m in modules]
    if args:
        out[-1] = _with_args(out[-1], args)
    return out
