"""Frozen dataclasses made at half the import cost: :func:`frozen`, for the AST and IR nodes.

``@frozen`` is ``@dataclass(frozen=True, slots=True)`` and ``@frozen(slots=False)`` is
``@dataclass(frozen=True)``: the same fields, ``__init__``, slots, ``__match_args__``, frozen
``__setattr__``/``__delattr__`` (:class:`dataclasses.FrozenInstanceError`), pickling, and
:func:`dataclasses.fields`, :func:`~dataclasses.replace`, :func:`~dataclasses.asdict`,
:func:`~dataclasses.is_dataclass` - all made by :func:`dataclasses.dataclass` itself - and a
``__repr__``, ``__eq__`` and ``__hash__`` that give what dataclass's own give (the same text, the
same comparisons of the same field tuples, the same hash values), but are not compiled.

Why: on Python 3.11, ``dataclass`` writes the source of six methods per class and ``exec`` s
each on its own (``__init__``, ``__repr__``, ``__eq__``, ``__hash__``, ``__setattr__``,
``__delattr__``); for the 75 classes of :mod:`dexlang.syntax.ast` and
:mod:`dexlang.compiled.ir` that is most of their import time (about 0.4 ms a class), paid by
every ``dex`` command.  Here ``dataclass`` compiles only the three that depend on the class's
fields and defaults (``__init__`` and the frozen pair); ``__repr__``, ``__eq__`` and ``__hash__``
are closures over the class's field names (``operator.attrgetter``, C code), made without
compiling anything.  The one visible difference: the class's ``__dataclass_params__`` says
``repr=False, eq=False`` (dataclass was not asked for them); nothing reads it but dataclass
itself, for its ``frozen`` flag.  As in ``dataclass``, a ``__repr__`` or ``__eq__`` written in
the class body is kept, and so is an explicit ``__hash__``.
"""

from __future__ import annotations

import dataclasses
import reprlib
from collections.abc import Callable
from operator import attrgetter
from typing import Any, TypeVar, dataclass_transform, overload

__all__ = ["frozen"]

_T = TypeVar("_T")

_Getter = Callable[[Any], tuple[Any, ...]]


def _tuple_of(names: tuple[str, ...]) -> _Getter:
    """``obj -> (obj.<name>, ...)`` for ``names``, always a tuple (attrgetter of one name is not)."""
    if len(names) > 1:
        return attrgetter(*names)
    if names:
        one = attrgetter(names[0])
        return lambda obj: (one(obj),)
    return lambda obj: ()


def _methods(cls: type) -> dict[str, Callable[..., Any]]:
    """``__repr__``, ``__eq__`` and ``__hash__`` of the dataclass ``cls``, as ``dataclass(eq=True,
    frozen=True)`` defines them: repr of the ``repr`` fields, equality of the ``compare`` fields'
    tuples for objects of the very same class (``NotImplemented`` otherwise), hash of the tuple of
    the fields that take part in it (``hash=None``: those that compare)."""
    fields = dataclasses.fields(cls)
    shown = tuple(f.name for f in fields if f.repr)
    compared = _tuple_of(tuple(f.name for f in fields if f.compare))
    hashed = _tuple_of(tuple(f.name for f in fields if (f.compare if f.hash is None else f.hash)))
    values = _tuple_of(shown)

    @reprlib.recursive_repr()
    def repr_(self: Any) -> str:
        items = ", ".join(f"{name}={value!r}" for name, value in zip(shown, values(self)))
        return f"{self.__class__.__qualname__}({items})"

    def eq(self: Any, other: Any) -> Any:
        if other.__class__ is self.__class__:
            return compared(self) == compared(other)
        return NotImplemented

    def hash_(self: Any) -> int:
        return hash(hashed(self))

    return {"__repr__": repr_, "__eq__": eq, "__hash__": hash_}


def _make(cls: type[_T], slots: bool) -> type[_T]:
    own = cls.__dict__
    explicit_hash = own.get("__hash__", dataclasses.MISSING)
    keep_hash = not (explicit_hash is dataclasses.MISSING or (explicit_hash is None and "__eq__" in own))
    keep = {"__repr__": "__repr__" in own, "__eq__": "__eq__" in own, "__hash__": keep_hash}
    made = dataclasses.dataclass(cls, frozen=True, slots=slots, repr=False, eq=False)
    for name, method in _methods(made).items():
        if not keep[name]:
            method.__name__, method.__qualname__ = name, f"{made.__qualname__}.{name}"
            setattr(made, name, method)
    return made


@overload
def frozen(cls: type[_T], /) -> type[_T]: ...


@overload
def frozen(*, slots: bool = True) -> Callable[[type[_T]], type[_T]]: ...


@dataclass_transform(frozen_default=True, field_specifiers=(dataclasses.field,))
def frozen(
    cls: type[_T] | None = None, /, *, slots: bool = True
) -> type[_T] | Callable[[type[_T]], type[_T]]:
    """``@frozen`` (slots) or ``@frozen(slots=False)``: a frozen dataclass (see the module)."""
    if cls is None:
        return lambda inner: _make(inner, slots)
    return _make(cls, slots)
