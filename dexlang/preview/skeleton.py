"""The hand's drawable skeleton from its Pinocchio model (``dexlang.kinematics.HandModel``).

Each finger is drawn as one cylinder per rigid link: from a joint's origin to the next joint's
origin, or from the last joint to the fingertip frame ``C_f``.  A link is rigid in its joint's
frame, so its mesh is built once in that frame and only the joint placement ``data.oMi[j]``
(Pinocchio forward kinematics) changes per step.  When the hand comes from a URDF with visual
geometry, its meshes are loaded too (best effort: geometry that cannot be read is skipped and
reported).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import trimesh
from msgspec import Struct

__all__ = ["LinkGeometry", "VisualMesh", "HandSkeleton", "load_urdf_visuals"]


class LinkGeometry(Struct, frozen=True):
    """One link: ``vector`` from its joint's origin to its far end, and the joint ``axis``,
    both in the joint frame of Pinocchio joint ``joint_id``."""

    finger: int
    index: int
    joint_id: int
    vector: np.ndarray
    axis: np.ndarray


class VisualMesh(Struct, frozen=True):
    """A URDF visual mesh attached to Pinocchio joint ``joint_id`` at ``placement`` (4x4)."""

    name: str
    joint_id: int
    placement: np.ndarray
    mesh: trimesh.Trimesh
    color: tuple[int, int, int] = (170, 170, 180)


class HandSkeleton:
    """Link geometry and per-step joint placements of a hand model.

    ``hand_model`` is a :class:`dexlang.kinematics.HandModel` (its ``model``, ``joint_ids``,
    ``joint_slices``, ``tip_placements`` and ``finger_names`` are used).
    """

    def __init__(self, hand_model: Any) -> None:
        self.hand_model = hand_model
        self.model: pin.Model = hand_model.model
        self.data = self.model.createData()
        self.finger_names: tuple[str, ...] = tuple(hand_model.finger_names)
        self.joint_ids: tuple[tuple[int, ...], ...] = tuple(
            tuple(int(j) for j in c) for c in hand_model.joint_ids
        )
        self.joint_slices: tuple[slice, ...] = tuple(hand_model.joint_slices)
        q0 = pin.neutral(self.model)
        pin.forwardKinematics(self.model, self.data, q0)
        self.links: tuple[LinkGeometry, ...] = tuple(self._links())
        self.base_points = np.array([self.data.oMi[chain[0]].translation for chain in self.joint_ids])

    def _links(self) -> list[LinkGeometry]:
        """The rigid links of every finger, computed at the neutral configuration."""
        links: list[LinkGeometry] = []
        tips = np.asarray(self.hand_model.tip_placements, dtype=float)
        for i, chain in enumerate(self.joint_ids):
            for k, j in enumerate(chain):
                if k + 1 < len(chain):
                    far = self.data.oMi[j].actInv(self.data.oMi[chain[k + 1]]).translation
                else:
                    far = tips[i][:3, 3]
                links.append(LinkGeometry(i, k, j, np.array(far, dtype=float), self._axis(j)))
        return links

    def _axis(self, joint_id: int) -> np.ndarray:
        """The rotation axis of a revolute joint in its own frame (from its motion subspace)."""
        subspace = np.asarray(self.data.joints[joint_id].S).reshape(6, -1)[:, 0]
        axis = subspace[3:6]
        norm = float(np.linalg.norm(axis))
        return axis / norm if norm > 1e-12 else np.array([0.0, 0.0, 1.0])

    def configuration(self, joints: list[np.ndarray]) -> np.ndarray:
        """The model's ``q`` from per-finger joint angle vectors (plan order)."""
        q = pin.neutral(self.model).copy()
        for sl, angles in zip(self.joint_slices, joints, strict=True):
            values = np.asarray(angles, dtype=float)
            q[sl] = values[: sl.stop - sl.start]
        return q

    def placements(self, joints: list[np.ndarray]) -> dict[int, np.ndarray]:
        """``oMi`` (4x4, hand frame) of every finger joint for the given joint angles."""
        pin.forwardKinematics(self.model, self.data, self.configuration(joints))
        return {j: self.data.oMi[j].homogeneous.copy() for chain in self.joint_ids for j in chain}

    def link_length_scale(self) -> float:
        """The mean link length (m), used to size joints and link radii."""
        lengths = [float(np.linalg.norm(link.vector)) for link in self.links]
        return float(np.mean(lengths)) if lengths else 0.05


def _primitive(geometry: Any) -> trimesh.Trimesh | None:
    """A trimesh for a URDF primitive (coal/hpp-fcl Box, Cylinder, Sphere, Capsule), else None."""
    kind = type(geometry).__name__
    if kind == "Box":
        return trimesh.creation.box(extents=2.0 * np.asarray(geometry.halfSide, dtype=float))
    if kind == "Cylinder":
        return trimesh.creation.cylinder(
            radius=float(geometry.radius), height=2.0 * float(geometry.halfLength), sections=24
        )
    if kind == "Sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=float(geometry.radius))
    if kind == "Capsule":
        return trimesh.creation.capsule(
            height=2.0 * float(geometry.halfLength), radius=float(geometry.radius)
        )
    return None


def _visual_mesh(obj: Any, problems: list[str]) -> trimesh.Trimesh | None:
    """The mesh of one Pinocchio geometry object: its mesh file or its primitive shape."""
    mesh_path = Path(str(getattr(obj, "meshPath", "")))
    if mesh_path.is_file():
        try:
            loaded = trimesh.load(str(mesh_path), force="mesh")
        except (ValueError, OSError) as exc:
            problems.append(f"{obj.name}: {mesh_path.name} not read ({exc})")
            return None
        if not isinstance(loaded, trimesh.Trimesh):  # force="mesh" makes one; anything else is not a mesh
            problems.append(f"{obj.name}: {mesh_path.name} holds no triangle mesh")
            return None
        loaded.apply_scale(np.asarray(obj.meshScale, dtype=float))
        return loaded
    primitive = _primitive(obj.geometry)
    if primitive is None:
        problems.append(f"{obj.name}: {type(obj.geometry).__name__} geometry is not drawn")
    return primitive


def load_urdf_visuals(model: pin.Model, urdf: str) -> tuple[list[VisualMesh], list[str]]:
    """The visual geometry of ``urdf`` for ``model`` and a list of problems (skipped geometry).

    Mesh files that trimesh can read and the URDF primitives (box, cylinder, sphere, capsule)
    are returned, coloured as the URDF says; anything else is reported in the second list.
    """
    path = Path(urdf)
    try:
        geom = pin.buildGeomFromUrdf(
            model, str(path), pin.GeometryType.VISUAL, package_dirs=[str(path.parent)]
        )
    except (RuntimeError, ValueError, OSError) as exc:
        return [], [f"{path.name}: visual geometry not loaded ({exc})"]
    problems: list[str] = []
    visuals: list[VisualMesh] = []
    for obj in geom.geometryObjects:
        mesh = _visual_mesh(obj, problems)
        if mesh is None:
            continue
        rgba = np.clip(np.asarray(obj.meshColor, dtype=float), 0.0, 1.0)
        color = tuple(round(255 * c) for c in rgba[:3])
        visuals.append(
            VisualMesh(str(obj.name), int(obj.parentJoint), obj.placement.homogeneous.copy(), mesh, color)
        )
    return visuals, problems
