"""``dexlang.frozen.frozen`` behaves as ``dataclass(frozen=True[, slots=True])``: each class is made
twice from the same body, once each way, and the two are compared on what the code relies on
(construction, defaults, repr, equality, hash, frozenness, slots, pickling, ``dataclasses``'s
functions), and on the AST and IR classes themselves."""

from __future__ import annotations

import copy
import dataclasses
import inspect
import pickle
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from dexlang.compiled import ir
from dexlang.errors import SourceSpan
from dexlang.frozen import frozen
from dexlang.syntax import ast


def twins(body: Callable[[], type], slots: bool = True) -> tuple[type, type]:
    """The class that ``body`` defines, made with ``frozen`` and with ``dataclass``."""
    mine = frozen(body()) if slots else frozen(slots=False)(body())
    theirs = dataclasses.dataclass(frozen=True, slots=slots)(body())
    return mine, theirs


def _plain() -> type:
    class Point:
        """A point."""

        x: float
        y: float
        label: str = "p"
        tags: tuple[str, ...] = ()

    return Point


def _with_field_options() -> type:
    class Node:
        name: str
        hidden: int = dataclasses.field(default=0, repr=False)
        note: str = dataclasses.field(default="", compare=False)
        weight: float = dataclasses.field(default=1.0, compare=False, hash=True)
        extra: dict[str, int] = dataclasses.field(default_factory=dict, hash=False, compare=False)

    return Node


def _one_field() -> type:
    class One:
        value: Any

    return One


def _no_field() -> type:
    class Empty:
        pass

    return Empty


def _own_methods() -> type:
    class Own:  # noqa: PLW1641 - dataclass adds the hash of an __eq__ without one
        a: int

        def __repr__(self) -> str:
            return "own"

        def __eq__(self, other: object) -> bool:
            return True

    return Own


def _own_hash() -> type:
    class OwnHash:
        a: int

        def __hash__(self) -> int:
            return 7

    return OwnHash


#: One NaN for both twins' examples (a NaN's hash is its identity's).
NAN = float("nan")


def _post_init() -> type:
    class Checked:
        low: float
        high: float = 1.0

        def __post_init__(self) -> None:
            if self.low > self.high:
                raise ValueError(f"low {self.low} above high {self.high}")

    return Checked


BODIES = [_plain, _with_field_options, _one_field, _no_field, _own_methods, _own_hash, _post_init]


def _examples(cls: type) -> list[Any]:
    """Instances of a twin, equal and unequal ones, with the same arguments for both twins."""
    name = cls.__name__
    if name == "Point":
        return [cls(1.0, 2.0), cls(1.0, 2.0), cls(1.0, 3.0, "q", ("a",)), cls(x=NAN, y=0.0)]
    if name == "Node":
        return [cls("a"), cls("a", 1, "n", 2.0, {"k": 1}), cls("a", note="other"), cls("b", weight=3.0)]
    if name == "One":
        return [cls(1), cls(1), cls((1, 2)), cls("x")]
    if name == "Checked":
        return [cls(0.5), cls(0.5, 1.0), cls(-1.0, high=2.0)]
    if name == "Empty":
        return [cls(), cls()]
    return [cls(1), cls(1), cls(2)]


@pytest.mark.parametrize("slots", [True, False])
@pytest.mark.parametrize("body", BODIES, ids=lambda b: b.__name__)
def test_the_twins_agree(body: Callable[[], type], slots: bool) -> None:
    mine, theirs = twins(body, slots)
    a, b = _examples(mine), _examples(theirs)
    assert [repr(x) for x in a] == [repr(x) for x in b]
    assert [[x == y for y in a] for x in a] == [[x == y for y in b] for x in b]
    assert [[x != y for y in a] for x in a] == [[x != y for y in b] for x in b]
    assert [hash(x) for x in a] == [hash(x) for x in b]
    assert a[0].__eq__(object()) is NotImplemented or body is _own_methods
    assert str(inspect.signature(mine)) == str(inspect.signature(theirs))  # '<factory>' is a repr
    assert mine.__init__.__annotations__ == theirs.__init__.__annotations__
    assert [(f.name, f.repr, f.compare, f.hash) for f in dataclasses.fields(mine)] == [
        (f.name, f.repr, f.compare, f.hash) for f in dataclasses.fields(theirs)
    ]
    assert mine.__match_args__ == theirs.__match_args__
    assert hasattr(mine, "__slots__") == hasattr(theirs, "__slots__") == slots
    assert mine.__doc__ == theirs.__doc__
    assert [x.__reduce_ex__(4)[2] for x in a] == [x.__reduce_ex__(4)[2] for x in b]
    assert repr(mine.__dataclass_params__) == repr(theirs.__dataclass_params__)
    assert [repr(copy.deepcopy(x)) for x in a] == [repr(x) for x in b]


def test_the_methods_are_named_as_dataclass_names_them() -> None:
    mine, theirs = twins(_plain)
    for name in ("__repr__", "__eq__", "__hash__"):
        assert getattr(mine, name).__name__ == getattr(theirs, name).__name__ == name
        assert getattr(mine, name).__qualname__ == getattr(theirs, name).__qualname__


@pytest.mark.parametrize("slots", [True, False])
def test_frozen_instances_refuse_changes_as_dataclass_does(slots: bool) -> None:
    for cls in twins(_plain, slots):
        point = cls(1.0, 2.0)
        with pytest.raises(dataclasses.FrozenInstanceError, match="cannot assign to field 'x'"):
            point.x = 5.0
        with pytest.raises(dataclasses.FrozenInstanceError, match="cannot delete field 'y'"):
            del point.y
        assert (point.x, point.y) == (1.0, 2.0)
        assert hasattr(point, "__dict__") != slots


@pytest.mark.parametrize("slots", [True, False])
def test_replace_asdict_astuple_and_defaults(slots: bool) -> None:
    mine, _ = twins(_with_field_options, slots)
    node = mine("a", 1, "n", 2.0, {"k": 1})
    moved = dataclasses.replace(node, name="b")
    assert type(moved) is mine and (moved.name, moved.hidden, moved.extra) == ("b", 1, {"k": 1})
    assert dataclasses.asdict(node) == {
        "name": "a",
        "hidden": 1,
        "note": "n",
        "weight": 2.0,
        "extra": {"k": 1},
    }
    assert dataclasses.astuple(node) == ("a", 1, "n", 2.0, {"k": 1})
    assert dataclasses.is_dataclass(node) and dataclasses.is_dataclass(mine)
    assert mine("a").extra is not mine("a").extra  # default_factory per instance
    assert hash(node) == hash(("a", 1, 2.0))  # compared fields and hash=True ones; not the dict


def test_a_recursive_repr_shows_an_ellipsis_as_dataclass_does() -> None:
    mine, theirs = twins(_one_field)
    loop_a, loop_b = mine([]), theirs([])
    loop_a.value.append(loop_a)
    loop_b.value.append(loop_b)
    assert repr(loop_a) == repr(loop_b)
    assert repr(loop_a).endswith("One(value=[...])")


def test_arrays_in_fields_compare_as_in_dataclass() -> None:
    mine, theirs = twins(_one_field)
    for cls in (mine, theirs):
        same = np.arange(3.0)
        assert cls(same) == cls(same)  # the same array object: equal without comparing elements
        with pytest.raises(ValueError, match="ambiguous"):
            _ = cls(np.arange(3.0)) == cls(np.arange(3.0))
        with pytest.raises(TypeError, match="unhashable"):
            hash(cls(same))


SPAN = SourceSpan("f.dex", 3, 5, 3, 9)


def test_ast_nodes_pickle_compare_and_hash_as_before() -> None:
    number = ast.Number(20.0, "mm", SPAN)
    assert repr(number) == f"Number(value=20.0, unit='mm', span={SPAN!r}, is_integer=False)"
    assert number == ast.Number(20.0, "mm", SPAN) and number != ast.Number(20.0, "cm", SPAN)
    assert hash(number) == hash((20.0, "mm", SPAN, False))
    assert number.__reduce_ex__(4)[2] == [20.0, "mm", SPAN, False]  # dataclass's slots state
    chain = ast.Chain(("+",), (number, ast.Name("x", SPAN)), SPAN)
    copy = pickle.loads(pickle.dumps(chain))
    assert copy == chain and type(copy.operands[1]) is ast.Name
    with pytest.raises(dataclasses.FrozenInstanceError):
        number.value = 1.0  # type: ignore[misc]
    assert not hasattr(number, "__dict__")


def test_ir_values_keep_their_dict_and_pickle_as_before() -> None:
    identity = ir.Transform.identity()
    assert set(identity.__reduce_ex__(2)[2]) == {"position", "rotation"}  # the instance's __dict__
    copy = pickle.loads(pickle.dumps(identity))
    assert np.array_equal(copy.position, identity.position) and np.array_equal(
        copy.rotation, identity.rotation
    )
    law = ir.TimeLaw(2.0, "quintic", 0.02, 0.25)
    assert law == ir.TimeLaw(2.0, "quintic", 0.02, 0.25) != ir.TimeLaw(2.0, "linear", 0.02, 0.25)
    assert hash(law) == hash((2.0, "quintic", 0.02, 0.25))
    assert repr(law) == "TimeLaw(duration=2.0, profile='quintic', dt=0.02, accel_fraction=0.25)"


def test_an_object_of_a_subclass_is_not_equal_as_in_dataclass() -> None:
    for cls in twins(_plain):
        sub = type("Sub", (cls,), {})
        assert cls(1.0, 2.0) != sub(1.0, 2.0)
        assert cls(1.0, 2.0).__eq__(sub(1.0, 2.0)) is NotImplemented
        assert sub(1.0, 2.0) == sub(1.0, 2.0)


@pytest.mark.parametrize("slots", [True, False])
def test_post_init_runs_last_and_other_attributes_fail_as_in_dataclass(slots: bool) -> None:
    outcomes = []
    for cls in twins(_post_init, slots):
        with pytest.raises(ValueError, match=r"low 2\.0 above high 1\.0"):
            cls(2.0)
        point = cls(0.5)
        try:
            point.other = 1
        except Exception as exc:  # the same kind of error, whatever 3.11's dataclass raises here
            outcomes.append((type(exc), str(exc)))
    assert len(outcomes) == 2 and outcomes[0] == outcomes[1]


def test_what_frozen_does_not_make_is_refused_at_the_class() -> None:
    class Keyword:
        a: int = dataclasses.field(kw_only=True)

    class Hidden:
        a: int = dataclasses.field(init=False, default=0)

    class Base:
        a: int

    with pytest.raises(
        TypeError, match=r"@frozen class .*Keyword: only plain fields .*kw_only fields: \['a'\]"
    ):
        frozen(Keyword)
    with pytest.raises(TypeError, match=r"init=False or kw_only fields: \['a'\]"):
        frozen(Hidden)
    with pytest.raises(TypeError, match=r"dataclass bases: \['Base'\]"):
        frozen(type("Derived", (dataclasses.dataclass(Base),), {"__annotations__": {"b": "int"}}))
    with pytest.raises(TypeError, match="cannot inherit non-frozen dataclass from a frozen one"):
        frozen(type("Derived", (frozen(Base),), {"__annotations__": {"b": "int"}}))  # dataclass's own check


def test_a_field_without_default_after_one_with_fails_as_in_dataclass() -> None:
    def body() -> type:
        class Order:
            a: int = 0
            b: int

        return Order

    messages = []
    for make in (frozen, dataclasses.dataclass(frozen=True, slots=True)):
        with pytest.raises(TypeError) as caught:
            make(body())
        messages.append(str(caught.value))
    assert messages[0] == messages[1] == "non-default argument 'b' follows default argument"
