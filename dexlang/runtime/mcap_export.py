"""A plan as an MCAP file that Foxglove opens (``dex run --mcap OUT.mcap``).

:func:`write_mcap` reads the plan's records (:class:`dexlang.plan.Plan`, as built by the runtime
or read back by :func:`dexlang.plan.read_plan`) and the hand's Pinocchio model (for the link
frames, which the plan does not list) and writes one message per plan step on each channel,
JSON-encoded, with the schemas of
:mod:`dexlang.runtime.foxglove_schemas` embedded:

==================== ========================== =============================================
topic                schema                     content (SI units, frame ``hand`` = ``C_h``)
==================== ========================== =============================================
``/tf``              ``foxglove.FrameTransforms`` the hand's link frames as a tree: ``hand`` ->
                                                ``<finger>/<joint>`` (each joint's frame after
                                                its rotation, child of the previous joint's)
                                                -> ``<finger>/tip`` (the fingertip frame
                                                ``C_f``, centre of the tip sphere); and
                                                ``hand`` -> ``object`` (``C_o``)
``/object_pose``     ``foxglove.PoseInFrame``   the object's pose in ``hand``
``/fingertip_poses`` ``foxglove.PosesInFrame``  every fingertip frame ``C_f`` in ``hand``, the
                                                hand's finger order
``/contact_forces``  ``foxglove.SceneUpdate``   one entity ``contact/<finger>`` per finger of
                                                the hand: an arrow of the force the finger
                                                exerts on the object, its head on the contact
                                                point, ``FORCE_SCALE`` m per N, the finger's
                                                colour; no arrow while it has no contact
``/joint_states``    ``dexlang.JointStates``    joint angles (rad) and torques (N·m)
==================== ========================== =============================================

Timestamps (the messages' ``timestamp`` and the MCAP log and publish times) are the plan's ``t``
in nanoseconds since the plan's start: Foxglove shows the plan starting at the epoch.  A
metadata record ``dexlang`` names the program, the method, the plan's status, the finger order
and the arrow scale.  The file is written with MCAP's chunk compression (zstd).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
import pinocchio as pin
from mcap.writer import Writer

from dexlang.colors import finger_color, unit_rgb
from dexlang.contacts import split_force
from dexlang.errors import DexError
from dexlang.kinematics import HandModel
from dexlang.plan import PLAN_FORMAT, Plan, StepBlock
from dexlang.rotations import rotation_between
from dexlang.runtime.foxglove_schemas import SCHEMAS

__all__ = ["FORCE_SCALE", "HAND_FRAME", "OBJECT_FRAME", "TOPICS", "frame_names", "write_mcap"]

#: Length of a contact-force arrow per newton, m/N (10 N is drawn 0.1 m long).
FORCE_SCALE = 0.01
HAND_FRAME = "hand"
OBJECT_FRAME = "object"
#: Topic -> schema name, in the order the channels are registered.
TOPICS = {
    "/tf": "foxglove.FrameTransforms",
    "/object_pose": "foxglove.PoseInFrame",
    "/fingertip_poses": "foxglove.PosesInFrame",
    "/contact_forces": "foxglove.SceneUpdate",
    "/joint_states": "dexlang.JointStates",
}
_SHAFT_DIAMETER = 0.002  # m
_HEAD_DIAMETER = 0.005  # m
_HEAD_FRACTION = 0.25  # of the arrow's length, at most _HEAD_LENGTH
_HEAD_LENGTH = 0.012  # m
_EX = np.array([1.0, 0.0, 0.0])  # an arrow mesh points along +x


def _time(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _vector(v: np.ndarray) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _quaternion(rotation: np.ndarray) -> dict[str, float]:
    x, y, z, w = pin.Quaternion(np.asarray(rotation, dtype=float)).coeffs()  # Eigen: scalar last
    return {"x": float(x), "y": float(y), "z": float(z), "w": float(w)}


def _pose(position: np.ndarray, rotation: np.ndarray) -> dict[str, Any]:
    return {"position": _vector(position), "orientation": _quaternion(rotation)}


def frame_names(hand: HandModel) -> list[list[str]]:
    """Per finger, the ``/tf`` frames of its joints, base first, then its tip frame."""
    return [
        [f"{finger}/{joint}" for joint in joints] + [f"{finger}/tip"]
        for finger, joints in zip(hand.finger_names, hand.joint_names, strict=True)
    ]


def _check_hand(plan: Plan, hand: HandModel) -> None:
    fingers = [(f.name, list(f.joints)) for f in plan.hand.fingers]
    mine = [(n, list(j)) for n, j in zip(hand.finger_names, hand.joint_names, strict=True)]
    if fingers != mine:
        raise DexError(
            f"the hand model '{hand.name}' is not the plan's hand '{plan.hand.name}' "
            "(fingers and joints differ)"
        )


class _Frames:
    """The ``/tf`` tree of one step from the hand's Pinocchio model."""

    def __init__(self, hand: HandModel) -> None:
        self.hand = hand
        self.names = frame_names(hand)

    def transforms(self, block: StepBlock, k: int, stamp: dict[str, int]) -> list[dict[str, Any]]:
        """Row ``k`` of ``block``'s frames."""
        hand = self.hand
        pin.forwardKinematics(hand.model, hand.data, np.asarray(block.joints[k], dtype=float))
        out = []
        for i, chain in enumerate(hand.joint_ids):
            names = self.names[i]
            parents = [HAND_FRAME, *names[:-1]]
            for j, joint in enumerate(chain):
                local = hand.data.liMi[joint]  # this joint's frame in the previous one's, at q
                out.append(self._transform(stamp, parents[j], names[j], local.translation, local.rotation))
            tip = hand.tip_placements[i]
            out.append(self._transform(stamp, parents[-1], names[-1], tip[:3, 3], tip[:3, :3]))
        out.append(
            self._transform(
                stamp, HAND_FRAME, OBJECT_FRAME, block.object_position[k], block.object_rotation[k]
            )
        )
        return out

    @staticmethod
    def _transform(
        stamp: dict[str, int], parent: str, child: str, position: Any, rotation: Any
    ) -> dict[str, Any]:
        return {
            "timestamp": stamp,
            "parent_frame_id": parent,
            "child_frame_id": child,
            "translation": _vector(np.asarray(position, dtype=float)),
            "rotation": _quaternion(np.asarray(rotation, dtype=float)),
        }


def _arrow_orientation(direction: np.ndarray) -> np.ndarray:
    """The rotation taking ``+x`` onto the unit ``direction`` (half a turn about z for ``-x``)."""
    return rotation_between(_EX, direction)


def _arrow(point: np.ndarray, force: np.ndarray, colour: tuple[int, int, int]) -> list[dict[str, Any]]:
    """The contact's force arrow, its head on the contact ``point`` (none for a zero force)."""
    magnitude = float(np.linalg.norm(force))
    r, g, b = unit_rgb(colour)
    arrows = []
    if magnitude > 0.0:
        length = FORCE_SCALE * magnitude
        head = min(_HEAD_FRACTION * length, _HEAD_LENGTH)
        direction = force / magnitude
        tail = point - length * direction
        arrows.append(
            {
                "pose": _pose(tail, _arrow_orientation(direction)),
                "shaft_length": length - head,
                "shaft_diameter": _SHAFT_DIAMETER,
                "head_length": head,
                "head_diameter": _HEAD_DIAMETER,
                "color": {"r": r, "g": g, "b": b, "a": 1.0},
            }
        )
    return arrows


def _contact_entity(
    finger: str, index: int, block: StepBlock, k: int, stamp: dict[str, int]
) -> dict[str, Any]:
    """Hand finger ``index``'s entity at row ``k`` of ``block``: its contact's force arrow, or
    nothing without contact."""
    if finger not in block.finger_names:
        metadata, arrows = [{"key": "contact", "value": "none"}], []
    else:
        i = block.finger_names.index(finger)
        force = np.asarray(block.force[k, i], dtype=float)
        normal_force, _ = split_force(force, block.normal[k, i])
        metadata = [
            {"key": "force [N]", "value": " ".join(f"{v:.9g}" for v in force)},
            {"key": "normal force [N]", "value": f"{float(normal_force):.9g}"},
        ]
        arrows = _arrow(np.asarray(block.point[k, i], dtype=float), force, finger_color(index))
    return {
        "timestamp": stamp,
        "frame_id": HAND_FRAME,
        "id": f"contact/{finger}",
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [{"key": "finger", "value": finger}, *metadata],
        "arrows": arrows,
        "cubes": [],
        "spheres": [],
        "cylinders": [],
        "lines": [],
        "triangles": [],
        "texts": [],
        "models": [],
    }


def _messages(frames: _Frames, block: StepBlock, k: int, ns: int) -> dict[str, dict[str, Any]]:
    """The message of every topic at row ``k`` of ``block``."""
    stamp = _time(ns)
    hand = frames.hand
    return {
        "/tf": {"transforms": frames.transforms(block, k, stamp)},
        "/object_pose": {
            "timestamp": stamp,
            "frame_id": HAND_FRAME,
            "pose": _pose(block.object_position[k], block.object_rotation[k]),
        },
        "/fingertip_poses": {
            "timestamp": stamp,
            "frame_id": HAND_FRAME,
            "poses": [
                _pose(p, r)
                for p, r in zip(block.fingertip_position[k], block.fingertip_rotation[k], strict=True)
            ],
        },
        "/contact_forces": {
            "deletions": [],
            "entities": [
                _contact_entity(finger, i, block, k, stamp) for i, finger in enumerate(hand.finger_names)
            ],
        },
        "/joint_states": {
            "timestamp": stamp,
            "name": [n for names in frames.names for n in names[:-1]],
            "position": [float(a) for a in block.joints[k]],
            "effort": [float(t) for t in block.joint_torques[k]],  # 0 for fingers without contact
        },
    }


def _write(stream: BinaryIO, plan: Plan, hand: HandModel) -> None:
    writer = Writer(stream)
    writer.start(profile="", library="dexlang")
    schema_ids = {
        name: writer.register_schema(name, "jsonschema", json.dumps(schema).encode())
        for name, schema in SCHEMAS.items()
    }
    channels = {
        topic: writer.register_channel(topic, "json", schema_ids[schema]) for topic, schema in TOPICS.items()
    }
    writer.add_metadata(
        "dexlang",
        {
            "format": PLAN_FORMAT,
            "program": plan.program,
            "method": plan.method,
            "status": plan.status,
            "units": "SI",
            "fingers": ",".join(hand.finger_names),
            "force arrow scale [m/N]": f"{FORCE_SCALE:g}",
        },
    )
    frames = _Frames(hand)
    for block in plan.blocks:
        for k in range(len(block)):
            ns = round(float(block.t[k]) * 1e9)
            for topic, message in _messages(frames, block, k, ns).items():
                writer.add_message(
                    channels[topic], log_time=ns, publish_time=ns, data=json.dumps(message).encode()
                )
    writer.finish()


def write_mcap(plan: Plan, out: Path, hand: HandModel) -> Path:
    """Write ``plan`` as MCAP to ``out``; ``hand`` is the plan's hand model (e.g.
    ``HandModel.from_def(program.hand, base_dir)``).  Returns ``out``."""
    _check_hand(plan, hand)
    with open(out, "wb") as stream:
        _write(stream, plan, hand)
    return out
