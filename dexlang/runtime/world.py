"""The simulated world: environment parts, gravity, and the external wrench on the object.

The report (sec. 2, 7) needs, at each step, the external forces and moments acting on the
grasped object: its weight, and the reaction of the environment when the object touches it.
Decisions (the report is silent on the world model):

* Gravity acts along the hand frame's ``-z`` (the fingers of the Karlsruhe hand hang along
  ``-z``; a peg is inserted downwards), ``g = 9.81 m/s^2``, at the object's centre of mass.
* Environment contact is a penalty model: a part of stiffness ``k`` (N/m) pushes the object
  out along the part's outward surface normal with ``k * delta`` at the object's most deeply
  penetrating point (``delta`` m); where several points penetrate equally deep (a flat face on
  a table) the force acts at their centroid.  Tangential friction is not modelled here
  (quasi-static approach moves do not slide along the environment); the insertion itself,
  where friction matters, comes from the Whitney simulator (``dexlang.insertion``).
* Tables use the object's exact support point.  A hole block is the box ``size`` (half
  extents, hole frame, top face at z = 0) minus the axisymmetric chamfered bore: the chamfer
  runs from radius ``D/2 + w`` at the top face down to ``D/2`` at depth ``w / tan(alpha)``
  (``alpha`` measured from the hole axis), then the bore of diameter ``D`` to ``depth``.  Its
  signed distance is exact for the bore's profile and the box; the object is probed at
  surface samples.

All wrenches are ``[fx, fy, fz, mx, my, mz]`` acting on the object, moment about its origin;
the executor rotates them into ``C_o`` (``dexlang.forces.transforms.rotate_wrench`` with
``A^T``), as the force core wants (report sec. 4.3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dexlang.compiled.ir import (
    EnvironmentPart,
    HoleBlock,
    ObjectDef,
    ShapeKind,
    TablePlane,
)

__all__ = [
    "GRAVITY",
    "EnvironmentContact",
    "support_point",
    "object_surface_samples",
    "hole_block_signed_distance",
    "environment_contact",
    "weight_wrench_hand",
    "contact_wrench_hand",
]

GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class EnvironmentContact:
    """The environment's push on the object at one pose (hand frame)."""

    part: str
    point: np.ndarray  # where it acts, m
    normal: np.ndarray  # unit, out of the part
    penetration: float  # m, > 0 when touching
    force: np.ndarray  # N on the object


def support_point(
    obj: ObjectDef, position: np.ndarray, rotation: np.ndarray, direction: np.ndarray
) -> np.ndarray:
    """The object's farthest point along ``direction`` (hand frame), pose ``(position, rotation)``.

    Ties (a face perpendicular to ``direction``) resolve to the face's centre.
    """
    d = rotation.T @ direction
    if obj.shape is ShapeKind.SPHERE:
        local = obj.radius * d / np.linalg.norm(d)
    elif obj.shape is ShapeKind.CYLINDER:
        radial = np.array([d[0], d[1], 0.0])
        norm = np.linalg.norm(radial)
        rim = obj.radius * radial / norm if norm > 1e-9 else np.zeros(3)
        local = rim + np.array([0.0, 0.0, 0.5 * obj.length * np.sign(d[2])])
    elif obj.shape is ShapeKind.BOX:
        signs = np.where(np.abs(d) > 1e-12, np.sign(d), 0.0)
        local = obj.half_extents * signs
    else:  # ellipsoid: argmax of d.x on x^T H^-2 x = 1 is H^2 d / |H d|
        h = obj.half_extents
        local = h**2 * d / np.linalg.norm(h * d)
    return position + rotation @ local


def object_surface_samples(obj: ObjectDef, count: int = 96) -> np.ndarray:
    """Points on the object's surface in the object frame (rims and edges densely), (M, 3)."""
    angles = np.linspace(0.0, 2 * np.pi, count, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    if obj.shape is ShapeKind.CYLINDER:
        half = 0.5 * obj.length
        heights = np.linspace(-half, half, 9)
        side = (obj.radius * ring[None, :, :] + heights[:, None, None] * np.array([0, 0, 1.0])).reshape(-1, 3)
        caps = np.array([[0, 0, -half], [0, 0, half]])
        inner = 0.5 * obj.radius * ring
        disks = np.concatenate([inner + caps[0], inner + caps[1]])
        return np.concatenate([side, caps, disks])
    if obj.shape is ShapeKind.BOX:
        g = np.linspace(-1.0, 1.0, 9)
        grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
        on_surface = np.any(np.abs(grid) == 1.0, axis=1)
        return grid[on_surface] * obj.half_extents
    lat = np.linspace(-np.pi / 2, np.pi / 2, count // 2)
    lon, la = np.meshgrid(angles, lat, indexing="ij")
    unit = np.stack([np.cos(la) * np.cos(lon), np.cos(la) * np.sin(lon), np.sin(la)], axis=-1).reshape(-1, 3)
    scale = obj.radius if obj.shape is ShapeKind.SPHERE else obj.half_extents
    return unit * scale


def _hole_profile(block: HoleBlock) -> np.ndarray:
    """The solid's cross-section boundary in the (rho, z) half plane, a closed polygon (K, 2)."""
    r_bore = 0.5 * block.diameter
    r_mouth = r_bore + block.chamfer_width
    chamfer_depth = block.chamfer_width / np.tan(block.chamfer_angle) if block.chamfer_width > 0 else 0.0
    far = 10.0 * (np.max(block.size) + r_mouth)
    bottom = -2.0 * block.size[2]
    depth = min(block.depth, -bottom)
    pts = [(r_mouth, 0.0), (far, 0.0), (far, bottom - far)]
    if depth < -bottom:  # blind hole: the solid continues under the bore's floor
        pts += [(0.0, bottom - far), (0.0, -depth)]
    else:
        pts += [(r_bore, bottom - far)]
    pts += [(r_bore, -depth), (r_bore, -chamfer_depth)]
    return np.array(pts)


def _polygon_signed_distance(points: np.ndarray, polygon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (negative inside) of 2-D points to a closed polygon and the nearest
    boundary points; vectorised over points and edges."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    ab = b - a
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("mkj,kj->mk", ap, ab) / np.einsum("kj,kj->k", ab, ab), 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    dist = np.linalg.norm(points[:, None, :] - nearest, axis=2)
    k = np.argmin(dist, axis=1)
    # even-odd rule for inside
    y = points[:, 1:2]
    crosses = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[None, :, 0] + (y - a[None, :, 1]) * ab[None, :, 0] / ab[None, :, 1]
    inside = np.sum(crosses & (points[:, 0:1] < x_at), axis=1) % 2 == 1
    idx = np.arange(len(points))
    d = dist[idx, k]
    return np.where(inside, -d, d), nearest[idx, k]


def hole_block_signed_distance(block: HoleBlock, points_hole: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (m, negative inside the solid) of points given in the hole frame, and
    the solid's outward unit normal at the nearest boundary point (hole frame)."""
    rho = np.hypot(points_hole[:, 0], points_hole[:, 1])
    d_prof, nearest = _polygon_signed_distance(
        np.stack([rho, points_hole[:, 2]], axis=1), _hole_profile(block)
    )
    centre = np.array([0.0, 0.0, -block.size[2]])
    q = np.abs(points_hole - centre) - block.size
    d_box = np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)
    e_rho = np.zeros((len(points_hole), 2))
    np.divide(points_hole[:, :2], rho[:, None], out=e_rho, where=rho[:, None] > 1e-12)
    e_rho[rho <= 1e-12] = (1.0, 0.0)
    delta2 = nearest - np.stack([rho, points_hole[:, 2]], axis=1)  # points from p to the boundary
    sign = np.where(d_prof < 0, 1.0, -1.0)  # inside: towards the boundary is outward
    n2 = sign[:, None] * delta2
    norm2 = np.linalg.norm(n2, axis=1, keepdims=True)
    n2 = np.divide(n2, norm2, out=np.tile([0.0, 1.0], (len(n2), 1)), where=norm2 > 1e-15)
    normals = np.concatenate([n2[:, :1] * e_rho, n2[:, 1:]], axis=1)
    # where the block's outer box is the nearer boundary, its face normal is the outward one
    box_side = d_box > d_prof
    if np.any(box_side):
        qb = q[box_side]
        outside = np.maximum(qb, 0.0)
        norm = np.linalg.norm(outside, axis=1, keepdims=True)
        face = np.zeros_like(qb)
        face[np.arange(len(qb)), np.argmax(qb, axis=1)] = 1.0
        direction = np.where(norm > 0, outside / np.where(norm > 0, norm, 1.0), face)
        normals[box_side] = direction * np.sign(points_hole[box_side] - centre + 1e-300)
    return np.maximum(d_prof, d_box), normals


def _contact_from_depths(
    part: str, points: np.ndarray, depths: np.ndarray, normals: np.ndarray, stiffness: float
) -> EnvironmentContact | None:
    deepest = depths.max()
    if deepest <= 0.0:
        return None
    tie = depths >= deepest - 1e-9
    point = points[tie].mean(axis=0)
    normal = normals[tie].mean(axis=0)
    normal /= np.linalg.norm(normal)
    return EnvironmentContact(part, point, normal, float(deepest), stiffness * deepest * normal)


def environment_contact(
    part: EnvironmentPart,
    obj: ObjectDef,
    position: np.ndarray,
    rotation: np.ndarray,
    samples: np.ndarray | None = None,
) -> EnvironmentContact | None:
    """The push of one environment part on the object at pose ``(position, rotation)``, or
    ``None`` when they do not touch.  ``samples``: the object's
    :func:`object_surface_samples` (object frame), when the caller keeps them."""
    if isinstance(part, TablePlane):
        p = support_point(obj, position, rotation, -part.normal)
        depth = float((part.point - p) @ part.normal)
        return _contact_from_depths(part.name, p[None], np.array([depth]), part.normal[None], part.stiffness)
    local_samples = object_surface_samples(obj) if samples is None else samples
    samples = position + local_samples @ rotation.T
    hole_rot, hole_pos = part.pose.rotation, part.pose.position
    local = (samples - hole_pos) @ hole_rot
    sdf, normals_local = hole_block_signed_distance(part, local)
    return _contact_from_depths(part.name, samples, -sdf, normals_local @ hole_rot.T, part.stiffness)


def weight_wrench_hand(obj: ObjectDef, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The weight as a wrench on the object, hand frame, moment about the object origin."""
    force = obj.mass * GRAVITY
    return np.concatenate([force, np.cross(rotation @ obj.com, force)])


def contact_wrench_hand(contact: EnvironmentContact, position: np.ndarray) -> np.ndarray:
    """An environment contact as a hand-frame wrench about the object origin at ``position``."""
    return np.concatenate([contact.force, np.cross(contact.point - position, contact.force)])
