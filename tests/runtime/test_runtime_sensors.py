"""Guard conditions: the declared sensor kinds, readings, margins, and/or, strictness, closest."""

import numpy as np
import pytest

from dexlang.compiled.ir import BoolOp, Comparison, SensorRef
from dexlang.runtime.sensors import closest_comparison, condition_holds, condition_margins, read_values
from dexlang.sensors import SENSOR_KINDS, SensorReadings, fields_of, heads, sensor_field

READ = SensorReadings(
    object_wrench=np.array([[0.1, 0.0, 0.25, 0.0, -0.003, 0.0]]),
    contact_forces=np.array([[[0.0, 0.0, -2.0], [1.0, 0.0, 0.0]]]),
    contact_normals=np.array([[[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]]),
    joint_torques=[np.array([[0.01, 0.02, 0.03]]), np.array([[-0.01, 0.0, 0.05]])],
    object_position=np.array([[0.0, 0.0, -0.15]]),
    finger_names=("f1", "f2"),
)


def cmp(kind, field, op, threshold, finger=None, joint=None):
    return Comparison(
        SensorRef(kind, field, finger, joint), op, threshold, f"{kind}.{field} {op} {threshold}"
    )


def value(kind, field, finger=None, joint=None):
    return float(read_values(cmp(kind, field, ">", 0.0, finger, joint), READ)[0])


def test_every_sensor_kind_is_declared_once_with_its_language_head():
    assert set(heads()) == {"object", "finger", "joint"}
    assert set(fields_of("object")) == {"fx", "fy", "fz", "mx", "my", "mz", "x", "y", "z"}
    assert sensor_field("finger", "normal")[0] is SENSOR_KINDS["contact_force"]
    assert sensor_field("joint", "torque")[1].quantity == "moment"
    assert sensor_field("object", "nope") is None


def test_readings():
    assert value("object_wrench", "fz") == 0.25
    assert value("object_position", "z") == -0.15
    assert value("joint_torque", "torque", "f2", 2) == 0.05
    assert value("contact_force", "normal", "f1") == pytest.approx(2.0)  # pushing in
    assert value("contact_force", "normal", "f2") == pytest.approx(1.0)
    assert value("contact_force", "magnitude", "f2") == pytest.approx(1.0)
    assert value("contact_force", "x", "f2") == 1.0


def test_margins_and_combinations():
    above = cmp("object_wrench", "fz", ">", 0.2)
    below = cmp("object_position", "z", "<", -0.2)
    assert condition_margins(above, READ)[0] == pytest.approx(0.05)
    assert condition_margins(below, READ)[0] == pytest.approx(-0.05)
    assert condition_holds(above, READ)[0] and not condition_holds(below, READ)[0]
    assert condition_holds(BoolOp("or", (above, below)), READ)[0]
    assert not condition_holds(BoolOp("and", (above, below)), READ)[0]
    assert condition_margins(BoolOp("and", (above, below)), READ)[0] == pytest.approx(-0.05)
    # an 'and' is as near to holding as its farthest operand; an 'or' as its nearest
    assert closest_comparison(BoolOp("and", (above, below)), READ, 0)[0] is below
    assert closest_comparison(BoolOp("or", (below, above)), READ, 0)[0] is above


def test_strict_and_non_strict_at_the_threshold():
    assert not condition_holds(cmp("object_wrench", "fz", ">", 0.25), READ)[0]
    assert condition_holds(cmp("object_wrench", "fz", ">=", 0.25), READ)[0]
    assert not condition_holds(cmp("object_wrench", "fz", "<", 0.25), READ)[0]
    assert condition_holds(cmp("object_wrench", "fz", "<=", 0.25), READ)[0]


def test_ranges_say_what_can_never_hold():
    from types import SimpleNamespace

    contact = SimpleNamespace(model="PF", mu=0.75, f_max=8.0)
    assert sensor_field("finger", "normal")[1].range(contact, None) == (0.0, 8.0)
    assert sensor_field("finger", "magnitude")[1].range(contact, None) == pytest.approx((0.0, 10.0))
    assert sensor_field("joint", "torque")[1].range(None, (-1.5, 1.5)) == (-1.5, 1.5)
