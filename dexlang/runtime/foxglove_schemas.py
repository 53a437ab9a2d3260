"""The JSON schemas of the MCAP channels ``dex run --mcap`` writes (JSON message encoding).

Four are Foxglove's own message schemas - ``foxglove.FrameTransforms``, ``foxglove.PoseInFrame``,
``foxglove.PosesInFrame`` and ``foxglove.SceneUpdate`` - written here with the field names,
types and ``required`` lists of Foxglove's published JSON schemas, restricted to the fields
dexlang writes (Foxglove recognises a channel by its schema *name* and reads these fields; the
optional ``message_id``/``lineage`` are left out, and a scene entity's primitive lists other than
``arrows`` are always empty).  The fifth, ``dexlang.JointStates``, is dexlang's own: a hand's
joint angles and torques at one instant, shaped like ROS's ``sensor_msgs/JointState`` (``name``,
``position``, ``effort``) so that its fields read the same in Foxglove's plot panel.

Units are SI: m, rad, N·m; times ``{sec, nsec}`` since the plan's start (``t = 0``).
"""

from __future__ import annotations

from typing import Any

__all__ = ["FRAME_TRANSFORMS", "POSE_IN_FRAME", "POSES_IN_FRAME", "SCENE_UPDATE", "JOINT_STATES", "SCHEMAS"]

_TIME = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
    "description": "Time since the plan's start (t = 0)",
}
_DURATION = {
    "type": "object",
    "title": "duration",
    "properties": {
        "sec": {"type": "integer"},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
}


def _numbers(title: str, names: str, description: str) -> dict[str, Any]:
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": {n: {"type": "number"} for n in names},
        "required": list(names),
    }


_VECTOR3 = _numbers("foxglove.Vector3", "xyz", "A vector in 3D space, m")
_QUATERNION = _numbers("foxglove.Quaternion", "xyzw", "A rotation as a unit quaternion")
_COLOR = _numbers("foxglove.Color", "rgba", "A colour, each value between 0 and 1")
_POSE = {
    "title": "foxglove.Pose",
    "description": "A position (m) and orientation in 3D space",
    "type": "object",
    "properties": {"position": _VECTOR3, "orientation": _QUATERNION},
    "required": ["position", "orientation"],
}

_FRAME_TRANSFORM = {
    "title": "foxglove.FrameTransform",
    "description": "The pose of a child frame in its parent frame (translation applied first, then rotation)",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": _VECTOR3,
        "rotation": _QUATERNION,
    },
    "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"],
}
FRAME_TRANSFORMS = {
    "title": "foxglove.FrameTransforms",
    "description": "An array of FrameTransform messages",
    "type": "object",
    "properties": {"transforms": {"type": "array", "items": _FRAME_TRANSFORM}},
    "required": ["transforms"],
}

POSE_IN_FRAME = {
    "title": "foxglove.PoseInFrame",
    "description": "A timestamped pose for an object or reference frame in 3D space",
    "type": "object",
    "properties": {"timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE},
    "required": ["timestamp", "frame_id", "pose"],
}

POSES_IN_FRAME = {
    "title": "foxglove.PosesInFrame",
    "description": "An array of timestamped poses for an object or reference frame in 3D space",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "poses": {"type": "array", "items": _POSE},
    },
    "required": ["timestamp", "frame_id", "poses"],
}

_ARROW = {
    "title": "foxglove.ArrowPrimitive",
    "description": "An arrow: pose of its tail, +x along the arrow; lengths and diameters in m",
    "type": "object",
    "properties": {
        "pose": _POSE,
        "shaft_length": {"type": "number"},
        "shaft_diameter": {"type": "number"},
        "head_length": {"type": "number"},
        "head_diameter": {"type": "number"},
        "color": _COLOR,
    },
    "required": ["pose", "shaft_length", "shaft_diameter", "head_length", "head_diameter", "color"],
}
_UNUSED = {"type": "array", "maxItems": 0, "description": "Not written by dexlang (always empty)"}
_PRIMITIVES = ("cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models")
_SCENE_ENTITY = {
    "title": "foxglove.SceneEntity",
    "description": "A visual element in a 3D scene",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "id": {"type": "string"},
        "lifetime": _DURATION,
        "frame_locked": {"type": "boolean"},
        "metadata": {
            "type": "array",
            "items": {
                "title": "foxglove.KeyValuePair",
                "type": "object",
                "properties": {"key": {"type": "string"}, "value": {"type": "string"}},
                "required": ["key", "value"],
            },
        },
        "arrows": {"type": "array", "items": _ARROW},
        **dict.fromkeys(_PRIMITIVES, _UNUSED),
    },
    "required": [
        "timestamp",
        "frame_id",
        "id",
        "lifetime",
        "frame_locked",
        "metadata",
        "arrows",
        *_PRIMITIVES,
    ],
}
SCENE_UPDATE = {
    "title": "foxglove.SceneUpdate",
    "description": "An update to the entities displayed in a 3D scene",
    "type": "object",
    "properties": {"deletions": _UNUSED, "entities": {"type": "array", "items": _SCENE_ENTITY}},
    "required": ["deletions", "entities"],
}

#: dexlang's joint-state message: one entry per joint, the hand's fingers in order, base first.
JOINT_STATES = {
    "title": "dexlang.JointStates",
    "description": "The hand's joint angles and joint torques at one instant (dexlang plan, SI units)",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "name": {
            "type": "array",
            "items": {"type": "string"},
            "description": "Joint names, '<finger>/<joint>', fingers in the hand's order, base joint first",
        },
        "position": {"type": "array", "items": {"type": "number"}, "description": "Joint angles, rad"},
        "effort": {
            "type": "array",
            "items": {"type": "number"},
            "description": "Joint torques tau = J^T f of the contact force, N·m (0 for a finger without contact)",
        },
    },
    "required": ["timestamp", "name", "position", "effort"],
}

#: Every schema by its name (the MCAP schema record's name).
SCHEMAS: dict[str, dict[str, Any]] = {
    str(s["title"]): s for s in (FRAME_TRANSFORMS, POSE_IN_FRAME, POSES_IN_FRAME, SCENE_UPDATE, JOINT_STATES)
}
