"""Guard conditions: readings, margins, and/or, strictness, closest comparison."""

import numpy as np
import pytest

from dexlang.compiled.ir import BoolOp, Comparison, SensorRef
from dexlang.runtime.sensors import SensorReadings, closest_comparison, condition_margin, holds, read_sensor

READ = SensorReadings(
    object_wrench=np.array([0.1, 0.0, 0.25, 0.0, -0.003, 0.0]),
    contact_forces=np.array([[0.0, 0.0, -2.0], [1.0, 0.0, 0.0]]),
    contact_normals=np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]),
    joint_torques=[np.array([0.01, 0.02, 0.03]), np.array([-0.01, 0.0, 0.05])],
    object_position=np.array([0.0, 0.0, -0.15]),
    finger_names=("f1", "f2"),
)


def cmp(kind, component, op, threshold, finger=None, joint=None):
    return Comparison(
        SensorRef(kind, component, finger, joint), op, threshold, f"{kind}[{component}] {op} {threshold}"
    )


def test_readings():
    assert read_sensor(SensorRef("object_wrench", 2), READ) == 0.25
    assert read_sensor(SensorRef("object_position", 2), READ) == -0.15
    assert read_sensor(SensorRef("joint_torque", 0, "f2", 2), READ) == 0.05
    assert read_sensor(SensorRef("contact_force", 3, "f1"), READ) == pytest.approx(2.0)  # pushing in
    assert read_sensor(SensorRef("contact_force", 3, "f2"), READ) == pytest.approx(1.0)
    assert read_sensor(SensorRef("contact_force", -1, "f2"), READ) == pytest.approx(1.0)
    assert read_sensor(SensorRef("contact_force", 0, "f2"), READ) == 1.0


def test_margins_and_combinations():
    above = cmp("object_wrench", 2, ">", 0.2)
    below = cmp("object_position", 2, "<", -0.2)
    assert condition_margin(above, READ) == pytest.approx(0.05)
    assert condition_margin(below, READ) == pytest.approx(-0.05)
    assert holds(above, READ) and not holds(below, READ)
    assert holds(BoolOp("or", (above, below)), READ)
    assert not holds(BoolOp("and", (above, below)), READ)
    assert condition_margin(BoolOp("and", (above, below)), READ) == pytest.approx(-0.05)
    # an 'and' is as near to holding as its farthest operand; an 'or' as its nearest
    assert closest_comparison(BoolOp("and", (above, below)), READ)[0] is below
    assert closest_comparison(BoolOp("or", (below, above)), READ)[0] is above


def test_strict_and_non_strict_at_the_threshold():
    assert not holds(cmp("object_wrench", 2, ">", 0.25), READ)
    assert holds(cmp("object_wrench", 2, ">=", 0.25), READ)
