"""Frozen dataclasses made at a third of ``dataclass``'s import cost: :func:`frozen`, for the AST and IR nodes.

``@frozen`` is ``@dataclass(frozen=True, slots=True)`` and ``@frozen(slots=False)`` is
``@dataclass(frozen=True)``: :func:`dataclasses.dataclass` itself makes the fields (so
:func:`~dataclasses.fields`, :func:`~dataclasses.replace`, :func:`~dataclasses.asdict` and
:func:`~dataclasses.is_dataclass` work), the slots, ``__match_args__`` and
``__dataclass_params__``; this module adds the methods that ``dataclass(frozen=True)`` would
generate, with the same behaviour: ``__init__`` (positional-or-keyword parameters in field
order with the same defaults, ``default_factory`` called per instance, ``__post_init__`` called
last, the same signature and annotations), the frozen ``__setattr__``/``__delattr__``
(:class:`dataclasses.FrozenInstanceError`, ``cannot assign to field 'x'``), ``__repr__``
(``Name(a=1, b='x')``, ``...`` for a recursive one), ``__eq__`` (the tuples of the compared
fields, for objects of the very same class; ``NotImplemented`` otherwise), ``__hash__`` (of the
tuple of the fields that take part) and, with slots, the pickling state (the field values in
order).  A method written in the class body is kept, as dataclass keeps it.

Why: on Python 3.11, ``dataclass`` writes the source of six methods per class and compiles each
with its own ``exec``; for the 75 classes of :mod:`dexlang.syntax.ast` and
:mod:`dexlang.compiled.ir` that was most of their import time (about 0.4 ms a class, paid by
every ``dex`` command).  Here only ``__init__`` is compiled (one short ``exec`` per class: its
parameters are the class's own); the other methods are closures over the field names
(``operator.attrgetter``, C code) and compile nothing.  What the nodes do not use is refused
with a TypeError when the class is made: ``kw_only`` or ``init=False`` fields, ``InitVar`` and
``ClassVar`` pseudo-fields, dataclass base classes (use ``dataclass(frozen=True)`` for those).
``tests/test_frozen.py`` makes each kind of class both ways and compares them.
"""

from __future__ import annotations

import dataclasses
import reprlib
from collections.abc import Callable
from operator import attrgetter
from typing import Any, TypeVar, cast, dataclass_transform, overload

__all__ = ["frozen"]

_T = TypeVar("_T")

_Getter = Callable[[Any], tuple[Any, ...]]
#: The options ``__dataclass_params__`` records (dataclass(frozen=True): all but order and unsafe_hash).
_OPTIONS = ("init", "repr", "eq", "order", "unsafe_hash", "frozen")


class _Factory:
    """The default of a parameter whose field has a ``default_factory`` (shown as dataclass shows it)."""

    def __repr__(self) -> str:
        return "<factory>"


_FACTORY = _Factory()


def _tuple_of(names: tuple[str, ...]) -> _Getter:
    """``obj -> (obj.<name>, ...)`` for ``names``, always a tuple (attrgetter of one name is not)."""
    if len(names) > 1:
        return attrgetter(*names)
    if names:
        one = attrgetter(names[0])
        return lambda obj: (one(obj),)
    return lambda obj: ()


def _value_methods(fields: tuple[dataclasses.Field[Any], ...]) -> dict[str, Callable[..., Any]]:
    """``__repr__``, ``__eq__`` and ``__hash__`` as ``dataclass(eq=True, frozen=True)`` defines them:
    repr of the ``repr`` fields, equality of the ``compare`` fields' tuples for objects of the very
    same class, hash of the tuple of the fields that take part in it (``hash=None``: those that
    compare)."""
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


def _frozen_methods(cls: type, names: tuple[str, ...], slots: bool) -> dict[str, Callable[..., Any]]:
    """``__setattr__``, ``__delattr__`` (and with slots ``__getstate__``, ``__setstate__``) as
    ``dataclass(frozen=True)`` defines them for the class ``cls`` as written (before slots)."""
    fields = frozenset(names)
    state = _tuple_of(names)
    written: type = cls  # the class dataclass's methods refer to (on 3.11 not the slots copy)

    def setattr_(self: Any, name: str, value: Any) -> None:
        if type(self) is written or name in fields:
            raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r}")
        super(written, self).__setattr__(name, value)  # type: ignore[arg-type]  # mypy narrows it wrongly

    def delattr_(self: Any, name: str) -> None:
        if type(self) is written or name in fields:
            raise dataclasses.FrozenInstanceError(f"cannot delete field {name!r}")
        super(written, self).__delattr__(name)  # type: ignore[arg-type]

    methods: dict[str, Callable[..., Any]] = {"__setattr__": setattr_, "__delattr__": delattr_}
    if slots:

        def getstate(self: Any) -> list[Any]:
            return list(state(self))

        def setstate(self: Any, values: list[Any]) -> None:
            for name, value in zip(names, values):
                object.__setattr__(self, name, value)

        methods.update({"__getstate__": getstate, "__setstate__": setstate})
    return methods


def _init(cls: type, fields: tuple[dataclasses.Field[Any], ...]) -> Callable[..., None]:
    """``__init__``: one ``exec`` of its source, ``object.__setattr__`` per field (as frozen)."""
    scope: dict[str, Any] = {"_set": object.__setattr__, "_FACTORY": _FACTORY}
    params, body, seen_default = ["self"], [], False
    for k, f in enumerate(fields):
        value = f.name
        if f.default is not dataclasses.MISSING:
            scope[f"_d{k}"], seen_default = f.default, True
            params.append(f"{f.name}=_d{k}")
        elif f.default_factory is not dataclasses.MISSING:
            scope[f"_f{k}"], seen_default = f.default_factory, True
            params.append(f"{f.name}=_FACTORY")
            value = f"_f{k}() if {f.name} is _FACTORY else {f.name}"
        elif seen_default:
            raise TypeError(f"non-default argument {f.name!r} follows default argument")
        else:
            params.append(f.name)
        body.append(f"    _set(self, {f.name!r}, {value})")
    if hasattr(cls, "__post_init__"):
        body.append("    self.__post_init__()")
    exec(
        f"def __init__({', '.join(params)}):\n" + ("\n".join(body) or "    pass"), scope
    )  # the source is ours
    init: Callable[..., None] = scope["__init__"]
    init.__annotations__ = {**{f.name: f.type for f in fields}, "return": None}
    return init


def _check_simple(made: type, fields: tuple[dataclasses.Field[Any], ...]) -> None:
    """A TypeError unless every field of ``made`` is an ordinary one (a parameter of ``__init__``
    in field order) and no base class is a dataclass: what :func:`_init` makes."""
    pseudo = len(made.__dict__["__dataclass_fields__"]) - len(fields)
    based = [base.__name__ for base in made.__mro__[1:] if hasattr(base, "__dataclass_fields__")]
    unusual = [f.name for f in fields if not f.init or f.kw_only]
    if pseudo or based or unusual:
        raise TypeError(
            f"@frozen class {made.__qualname__}: only plain fields and no dataclass bases are supported "
            f"(init=False or kw_only fields: {unusual}, ClassVar/InitVar: {pseudo}, dataclass bases: {based}); "
            "use @dataclasses.dataclass(frozen=True) for it"
        )


def _make(cls: type[_T], slots: bool) -> type[_T]:
    own = dict(cls.__dict__)
    explicit_hash = own.get("__hash__", dataclasses.MISSING)
    keep_hash = not (explicit_hash is dataclasses.MISSING or (explicit_hash is None and "__eq__" in own))
    made = dataclasses.dataclass(cls, init=False, repr=False, eq=False, slots=slots)
    fields = dataclasses.fields(cast(Any, made))
    _check_simple(made, fields)
    methods = {"__init__": _init(made, fields), **_frozen_methods(cls, tuple(f.name for f in fields), slots)}
    methods.update(_value_methods(fields))
    for name, method in methods.items():
        if name not in own or (name == "__hash__" and not keep_hash):
            method.__name__, method.__qualname__ = name, f"{made.__qualname__}.{name}"
            setattr(made, name, method)
    params = made.__dict__["__dataclass_params__"]
    for option, value in zip(_OPTIONS, (True, True, True, False, False, True), strict=True):
        setattr(params, option, value)  # what dataclass(frozen=True) records
    if not own.get("__doc__"):  # as dataclass documents it, from the signature of __init__
        import inspect

        made.__doc__ = made.__name__ + str(inspect.signature(made)).replace(" -> None", "")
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
