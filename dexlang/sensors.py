"""Sensor kinds: what a GUARDED_MOVE can read (report sec. 2), one declaration each.

A guarded move "is executed under sensor supervision and interrupted when a termination
condition is fulfilled which depends on the actual sensor configuration".  Each
:class:`SensorKind` declares how the language names it (``object.fz``, ``finger(f1).normal``,
``joint(f1, 2).torque``), the hand capability it needs (``sensors object_wrench, ...``), its
fields with their physical quantity, how a field is read from the simulated
:class:`SensorReadings` (vectorised over steps), and the range a field can take, so that the
checker can refuse a guard that can never hold.  Adding a sensor kind is one declaration here
(and its tests).

Decisions: the object wrench sensor reads the wrench the environment exerts on the object in
the object frame (a force-torque sensor tared with the object at rest, so without the weight); a
finger's contact force is the force it exerts on the object (hand frame), ``normal`` being its
component into the object (positive when pushing), ``magnitude`` (alias ``force``) its length;
joint torques are ``tau = J^T f`` (N·m); the object position is its origin in the hand frame.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from msgspec import Struct

from dexlang.contacts.model import split_force
from dexlang.contacts.registry import contact_model

__all__ = [
    "SensorReadings",
    "SI_UNITS",
    "SensorField",
    "SensorKind",
    "SENSOR_KINDS",
    "sensor_field",
    "fields_of",
    "heads",
    "read_field",
]


class SensorReadings(Struct, frozen=True):
    """What the simulated sensors report at ``S`` instants (SI).

    ``object_wrench`` (S, 6) environment on object, object frame; ``contact_forces`` (S, n, 3)
    finger on object, hand frame; ``contact_normals`` (S, n, 3) the object's outward normals;
    ``joint_torques`` per contact (S, jno_i); ``object_position`` (S, 3) hand frame;
    ``finger_names`` the finger of each contact.
    """

    object_wrench: np.ndarray
    contact_forces: np.ndarray
    contact_normals: np.ndarray
    joint_torques: list[np.ndarray]
    object_position: np.ndarray
    finger_names: tuple[str, ...]


#: A field's value over the steps: ``read(readings, contact index, joint index) -> (S,)``.
Reader = Callable[[SensorReadings, int, int], np.ndarray]
#: The values a field can take: ``range(contact, torque_limits) -> (lo, hi)``, or None if unbounded.
Range = Callable[[Any, Any], tuple[float, float] | None]


#: The SI unit of each sensor quantity (what plans and figures show).
SI_UNITS = {"force": "N", "moment": "N·m", "length": "m"}


class SensorField(Struct, frozen=True):
    """One readable value of a sensor kind: its name, physical quantity and reader."""

    name: str
    quantity: str  # "force", "moment" or "length"
    read: Reader
    range: Range | None = None

    @property
    def unit(self) -> str:
        """The SI unit of the values read (N, N·m or m)."""
        return SI_UNITS[self.quantity]


class SensorKind(Struct, frozen=True):
    """A kind of sensor: its language head, the hand capability, arguments and fields."""

    name: str
    head: str
    takes_finger: bool
    takes_joint: bool
    fields: Mapping[str, SensorField]


def _contact_force_bound(contact: Any, _limits: Any) -> tuple[float, float] | None:
    """A contact force component lies within the cone at ``f_max``: ``|f|`` is at most the
    contact model's longest admissible force (:meth:`~dexlang.contacts.ContactModel.longest_force`)."""
    if contact is None:
        return None
    bound = contact_model(contact.model).longest_force(contact)
    return -bound, bound


def _normal_range(contact: Any, _limits: Any) -> tuple[float, float] | None:
    return None if contact is None else (0.0, float(contact.f_max))


def _magnitude_range(contact: Any, limits: Any) -> tuple[float, float] | None:
    bound = _contact_force_bound(contact, limits)
    return None if bound is None else (0.0, bound[1])


def _torque_range(_contact: Any, limits: Any) -> tuple[float, float] | None:
    return None if limits is None else (float(limits[0]), float(limits[1]))


def _component(array: str, k: int) -> Reader:
    return lambda r, _i, _j: getattr(r, array)[:, k]


def _contact_component(k: int) -> Reader:
    return lambda r, i, _j: r.contact_forces[:, i, k]


SENSOR_KINDS: dict[str, SensorKind] = {
    "object_wrench": SensorKind(
        "object_wrench",
        "object",
        False,
        False,
        {
            name: SensorField(name, "force" if k < 3 else "moment", _component("object_wrench", k))
            for k, name in enumerate(("fx", "fy", "fz", "mx", "my", "mz"))
        },
    ),
    "object_position": SensorKind(
        "object_position",
        "object",
        False,
        False,
        {name: SensorField(name, "length", _component("object_position", k)) for k, name in enumerate("xyz")},
    ),
    "contact_force": SensorKind(
        "contact_force",
        "finger",
        True,
        False,
        {
            **{
                name: SensorField(name, "force", _contact_component(k), _contact_force_bound)
                for k, name in enumerate("xyz")
            },
            "normal": SensorField(
                "normal",
                "force",
                lambda r, i, _j: split_force(r.contact_forces[:, i], r.contact_normals[:, i])[0],
                _normal_range,
            ),
            "magnitude": SensorField(
                "magnitude",
                "force",
                lambda r, i, _j: np.linalg.norm(r.contact_forces[:, i], axis=-1),
                _magnitude_range,
            ),
            "force": SensorField(
                "force",
                "force",
                lambda r, i, _j: np.linalg.norm(r.contact_forces[:, i], axis=-1),
                _magnitude_range,
            ),
        },
    ),
    "joint_torque": SensorKind(
        "joint_torque",
        "joint",
        True,
        True,
        {"torque": SensorField("torque", "moment", lambda r, i, j: r.joint_torques[i][:, j], _torque_range)},
    ),
}


def heads() -> tuple[str, ...]:
    """The language heads (``object``, ``finger``, ``joint``)."""
    return tuple(dict.fromkeys(k.head for k in SENSOR_KINDS.values()))


def fields_of(head: str) -> dict[str, tuple[SensorKind, SensorField]]:
    """Every field readable under ``head``, with its kind."""
    return {
        name: (kind, f)
        for kind in SENSOR_KINDS.values()
        if kind.head == head
        for name, f in kind.fields.items()
    }


def sensor_field(head: str, field: str) -> tuple[SensorKind, SensorField] | None:
    """The kind and field that ``head.field`` names, or None."""
    return fields_of(head).get(field)


def read_field(
    readings: SensorReadings, kind: str, field: str, finger: str | None, joint: int | None
) -> np.ndarray:
    """The values (S,) of one sensor reference; ``ValueError`` when its finger has no contact."""
    declared = SENSOR_KINDS[kind]
    i = 0
    if declared.takes_finger:
        if finger not in readings.finger_names:
            raise ValueError(finger)
        i = readings.finger_names.index(finger)
    return declared.fields[field].read(readings, i, joint or 0)
