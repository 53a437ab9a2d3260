"""The simulated world: environment parts, gravity, and the external wrench on the object.

The report (sec. 2, 7) needs, at each step, the external forces and moments acting on the
grasped object: its weight, and the reaction of the environment when the object touches it.
Decisions (the report is silent on the world model):

* Gravity acts along the hand frame's ``-z`` (the fingers of the Karlsruhe hand hang along
  ``-z``; a peg is inserted downwards), ``g = 9.81 m/s^2``, at the object's centre of mass.
* Environment contact is a penalty model: a part of stiffness ``k`` (N/m) pushes the object out
  along the part's outward surface normal with ``N = k delta`` at the object's most deeply
  penetrating point (``delta`` m); where several points penetrate equally deep (a flat face on a
  table) the force acts at their centroid.  Tables use the object's exact support point; a hole
  block is the box ``size`` (half extents, hole frame, top face at z = 0) minus the axisymmetric
  chamfered bore (exact signed distance of the profile and the box, the object probed at surface
  samples).
* **Coulomb friction** (the part's ``mu``) with stick and slip, as a regularised Coulomb law:
  when a contact starts, its point is the *anchor*; while it lasts, the tangential displacement
  ``u_t`` of the contact point from the anchor loads a tangential spring of the part's own
  stiffness, ``F_t = -k u_t``, as long as ``|F_t| <= mu N`` (stick); beyond, the contact slides
  with ``F_t = -mu N u_t / |u_t|`` and the anchor is dragged along so that ``|u_t| = mu N / k``
  (slip).  The tangential reaction is thus bounded by ``mu N`` and opposes the sliding.  The
  anchors are the world's state: they advance with the plan's steps (:meth:`World.reaction`
  with ``commit``), so that a guarded approach and a compliant slide see the same table.
* Holes whose declaration gives an ``error`` are displaced in the world accordingly (see
  :class:`~dexlang.compiled.ir.HoleBlock`): every move sees the same real hole.

All wrenches are ``[fx, fy, fz, mx, my, mz]`` acting on the object, moment about its origin,
hand frame unless a name says object frame (``C_o``, as the force core wants, report sec. 4.3).
Everything is vectorised over a leading axis of ``S`` object poses.
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct
from msgspec.structs import replace

from dexlang.compiled.ir import EnvironmentPart, HoleBlock, ObjectDef, ShapeKind, TablePlane, Transform
from dexlang.motion.screw import screw_rotation

__all__ = [
    "GRAVITY",
    "Contacts",
    "World",
    "actual_environment",
    "support_points",
    "object_surface_samples",
    "hole_block_signed_distance",
    "part_contacts",
    "NEAR_BOX",
    "SampleGroups",
    "weight_wrenches_object",
]

GRAVITY = np.array([0.0, 0.0, -9.81])
_Y = np.array([0.0, 1.0, 0.0])


def actual_environment(environment: tuple[EnvironmentPart, ...]) -> tuple[EnvironmentPart, ...]:
    """The world's environment: each hole with an ``error`` displaced by it (``-x`` along its x
    axis, ``-z`` along its axis, tilted by ``-phi_y`` about its y axis through the mouth's
    centre on the top face), so that a peg aimed at the declared hole arrives with that error."""
    parts: list[EnvironmentPart] = []
    for part in environment:
        if isinstance(part, HoleBlock) and part.error:
            err = part.error
            rot = part.pose.rotation
            tilt = screw_rotation(_Y, -err.get("phi_y", 0.0))
            shift = rot @ np.array([-err.get("x", 0.0), 0.0, -err.get("z", 0.0)])
            parts.append(replace(part, pose=Transform(part.pose.position + shift, rot @ tilt)))
        else:
            parts.append(part)
    return tuple(parts)


def support_points(
    obj: ObjectDef, positions: np.ndarray, rotations: np.ndarray, direction: np.ndarray
) -> np.ndarray:
    """The object's farthest points along ``direction`` (hand frame) at poses (S, 3), (S, 3, 3).

    Ties (a face perpendicular to ``direction``) resolve to the face's centre."""
    d = np.einsum("sji,j->si", rotations, direction)  # the direction in each object frame
    if obj.shape is ShapeKind.SPHERE:
        assert obj.radius is not None  # each shape has its dimensions (the checker made sure)
        local = obj.radius * d / np.linalg.norm(d, axis=1, keepdims=True)
    elif obj.shape is ShapeKind.CYLINDER:
        assert obj.radius is not None and obj.length is not None
        radial = d.copy()
        radial[:, 2] = 0.0
        norm = np.linalg.norm(radial, axis=1, keepdims=True)
        rim = np.where(norm > 1e-9, obj.radius * radial / np.where(norm > 1e-9, norm, 1.0), 0.0)
        local = rim
        local[:, 2] = 0.5 * obj.length * np.sign(d[:, 2])
    elif obj.shape is ShapeKind.BOX:
        assert obj.half_extents is not None
        local = obj.half_extents * np.where(np.abs(d) > 1e-12, np.sign(d), 0.0)
    else:  # ellipsoid: argmax of d.x on x^T H^-2 x = 1 is H^2 d / |H d|
        h = obj.half_extents
        assert h is not None
        local = h**2 * d / np.linalg.norm(h * d, axis=1, keepdims=True)
    return positions + np.einsum("sij,sj->si", rotations, local)


def object_surface_samples(obj: ObjectDef, count: int = 96) -> np.ndarray:
    """Points on the object's surface in the object frame (rims and edges densely), (M, 3)."""
    angles = np.linspace(0.0, 2 * np.pi, count, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    if obj.shape is ShapeKind.CYLINDER:
        assert obj.radius is not None and obj.length is not None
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
        assert obj.half_extents is not None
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
    polygon = np.array(pts)
    # without a chamfer the mouth and the bore's top are one point: no zero-length edges
    keep = np.linalg.norm(polygon - np.roll(polygon, 1, axis=0), axis=1) > 0.0
    return polygon[keep]


def _polygon_signed_distance(points: np.ndarray, polygon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (negative inside) of 2-D points to a closed polygon and the nearest
    boundary points; vectorised over points and edges (coordinates as separate (M, K) arrays)."""
    ax, ay = polygon[:, 0], polygon[:, 1]
    b = np.roll(polygon, -1, axis=0)
    abx, aby = b[:, 0] - ax, b[:, 1] - ay
    px, py = points[:, 0:1], points[:, 1:2]
    length2 = abx * abx + aby * aby
    if np.any(length2 <= 0.0):
        raise ValueError("polygon has a zero-length edge")
    t = ((px - ax) * abx + (py - ay) * aby) / length2
    np.clip(t, 0.0, 1.0, out=t)
    nx, ny = ax + t * abx, ay + t * aby
    dx, dy = px - nx, py - ny
    dist2 = dx * dx + dy * dy
    idx = np.arange(len(points))
    k = np.argmin(dist2, axis=1)
    d = np.sqrt(dist2[idx, k])
    # even-odd rule for inside
    crosses = (ay > py) != (b[:, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = ax + (py - ay) * abx / aby
    inside = np.count_nonzero(crosses & (px < x_at), axis=1) % 2 == 1
    return np.where(inside, -d, d), np.stack([nx[idx, k], ny[idx, k]], axis=1)


def _box_centre(block: HoleBlock) -> np.ndarray:
    """The centre of the block's outer box (hole frame; half extents ``size``, top face at z = 0)."""
    return np.array([0.0, 0.0, -block.size[2]])


def hole_block_signed_distance(block: HoleBlock, points_hole: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (m, negative inside the solid) of points given in the hole frame, and
    the solid's outward unit normal at the nearest boundary point (hole frame)."""
    rho = np.hypot(points_hole[:, 0], points_hole[:, 1])
    d_prof, nearest = _polygon_signed_distance(
        np.stack([rho, points_hole[:, 2]], axis=1), _hole_profile(block)
    )
    centre = _box_centre(block)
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


class Contacts(Struct, frozen=True):
    """One environment part against the object at ``S`` poses (hand frame): the contact point
    (S, 3), the part's outward unit normal (S, 3) and the penetration ``depth`` (S,) m (<= 0:
    no contact)."""

    point: np.ndarray
    normal: np.ndarray
    depth: np.ndarray


def _deepest(points: np.ndarray, depths: np.ndarray, normals: np.ndarray, starts: np.ndarray) -> Contacts:
    """Per pose the deepest of its samples and the normal there; ties act at their centroid.
    The samples are flat, (N, 3), (N,), (N, 3), pose ``r``'s from ``starts[r]`` to the next."""
    deepest = np.maximum.reduceat(depths, starts)
    pose = np.repeat(np.arange(len(starts)), np.diff(np.append(starts, len(depths))))
    tie = depths >= deepest[pose] - 1e-9
    weight = tie / np.add.reduceat(tie.astype(float), starts)[pose]
    point = np.add.reduceat(weight[:, None] * points, starts)
    normal = np.add.reduceat(weight[:, None] * normals, starts)
    norm = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.divide(normal, norm, out=np.tile([0.0, 0.0, 1.0], (len(normal), 1)), where=norm > 0)
    return Contacts(point, normal, deepest)


#: How far (m) outside a hole block's outer box a sample of the object may lie and still be
#: probed against the bore when only contacts matter (``contact_only``): far more than the
#: 1e-9 m within which the deepest samples tie.
NEAR_BOX = 1e-6


def part_contacts(
    part: EnvironmentPart,
    obj: ObjectDef,
    positions: np.ndarray,
    rotations: np.ndarray,
    samples: np.ndarray,
    *,
    contact_only: bool = False,
    groups: SampleGroups | None = None,
) -> Contacts:
    """The contact of one environment part with the object at the poses (S, 3), (S, 3, 3);
    ``samples``: the object's :func:`object_surface_samples` (object frame).

    ``contact_only`` (what the world's reaction needs): a hole block's signed distance is
    evaluated only at the samples within :data:`NEAR_BOX` of its outer box and not inside the
    bore's void by more than that - the solid lies inside the box and outside the bore, so a
    sample elsewhere is neither in contact nor within the tie band of the deepest one.  Poses
    in contact are then exactly as without it; a pose without contact only has a negative
    ``depth`` (not the exact clearance: a culled sample counts with a lower bound of its
    distance, its distance outside the box or its clearance in the bore).  ``groups``: the
    samples' :class:`SampleGroups` (made from them when not given)."""
    if isinstance(part, TablePlane):
        p = support_points(obj, positions, rotations, -part.normal)
        depth = (part.point - p) @ part.normal
        return Contacts(p, np.broadcast_to(part.normal, p.shape).copy(), depth)
    if contact_only:
        return _hole_contacts_near(part, positions, rotations, samples, groups)
    return _hole_contacts(part, positions, rotations, samples)


def _hole_contacts(
    part: HoleBlock, positions: np.ndarray, rotations: np.ndarray, samples: np.ndarray
) -> Contacts:
    """:func:`part_contacts` of a hole block, every sample probed."""
    s_count = len(positions)
    points = (positions[:, None, :] + samples @ np.swapaxes(rotations, 1, 2)).reshape(-1, 3)  # (S M, 3)
    hole_rot, hole_pos = part.pose.rotation, part.pose.position
    sdf, normals_local = hole_block_signed_distance(part, (points - hole_pos) @ hole_rot)
    return _deepest(points, -sdf, normals_local @ hole_rot.T, np.arange(s_count) * len(samples))


class SampleGroups(Struct, frozen=True):
    """The object's surface samples in small groups of neighbours (object frame): each group's
    sample indices ``index`` (G, B) (short groups repeat their last sample) and the box around
    it (``centre``, ``half`` extents, (G, 3)), so that a whole group can be ruled out at once."""

    index: np.ndarray
    valid: np.ndarray  # (G, B): False where a short group repeats its last sample
    centre: np.ndarray
    half: np.ndarray

    @classmethod
    def of(cls, samples: np.ndarray, size: int = 32) -> SampleGroups:
        """Split the samples at the median of their widest axis until at most ``size`` remain."""
        todo, groups = [np.arange(len(samples))], []
        while todo:
            group = todo.pop()
            if len(group) <= size:
                groups.append(group)
                continue
            pts = samples[group]
            order = group[np.argsort(pts[:, int(np.argmax(np.ptp(pts, axis=0)))], kind="stable")]
            todo += [order[: len(order) // 2], order[len(order) // 2 :]]
        index = np.array([g[np.minimum(np.arange(size), len(g) - 1)] for g in groups])  # edge-padded
        valid = np.arange(size)[None, :] < np.array([len(g) for g in groups])[:, None]
        lo, hi = samples[index].min(axis=1), samples[index].max(axis=1)
        return cls(index, valid, 0.5 * (lo + hi), 0.5 * (hi - lo))


def _lower_bounds(part: HoleBlock, middle: np.ndarray, spread: np.ndarray) -> np.ndarray:
    """Bounds of the signed distance to a hole block of the points in the boxes ``middle +-
    spread`` (..., 3), hole frame about the block's box centre: a positive bound is a lower
    bound of every point's distance, so that a box with a bound above :data:`NEAR_BOX` holds
    no sample that touches (inside the solid a negative bound may exceed the exact distance;
    only positive bounds cull).  The terms: the distance outside the block's box, and in the
    bore's void (closer to the axis than its wall, above its floor) the smaller of the two
    clearances.

    With a chamfer, the void side of the chamfer's line: in the (rho, z) half plane the whole
    solid but a blind hole's floor lies beyond the line through the chamfer (``rho = r_bore +
    (z + h) tan(alpha)``, ``h`` the chamfer's height, ``alpha`` its angle from the axis), so a
    box wholly on the axis side of it is at least its distance from the line away (``(rho_line
    - rho) cos(alpha)`` at the box's widest ``rho`` and lowest ``z``), or its height above the
    floor.  That is what rules out the samples over the chamfer that do not touch it."""
    excess = np.abs(middle) - spread - part.size
    bound = np.maximum(np.maximum(excess[..., 0], excess[..., 1]), excess[..., 2])  # <= d_box
    floor = min(part.depth, 2.0 * part.size[2]) - part.size[2]  # the floor below the box centre
    rho = np.hypot(np.abs(middle[..., 0]) + spread[..., 0], np.abs(middle[..., 1]) + spread[..., 1])
    lowest = middle[..., 2] - spread[..., 2]
    radial = 0.5 * part.diameter - rho
    if part.chamfer_width > 0.0 and 0.0 < part.chamfer_angle < 0.5 * np.pi:
        tan = np.tan(part.chamfer_angle)
        height = part.chamfer_width / tan
        # the line at the box's lowest z (hole frame: the box centre is size_z below the top)
        line = 0.5 * part.diameter + (lowest - part.size[2] + height) * tan - rho
        radial = np.where(line > 0.0, np.maximum(radial, line * np.cos(part.chamfer_angle)), radial)
    clearance = np.minimum(radial, lowest + floor)
    return np.maximum(bound, clearance)


def _hole_contacts_near(
    part: HoleBlock,
    positions: np.ndarray,
    rotations: np.ndarray,
    samples: np.ndarray,
    groups: SampleGroups | None = None,
) -> Contacts:
    """:func:`part_contacts` of a hole block with ``contact_only``: first a lower bound of the
    signed distance of each group of samples (:class:`SampleGroups`, the box around it) per
    pose; then of each sample of the groups that come near; then the signed distance of the
    samples near the solid, and per pose the deepest of them as :func:`_hole_contacts` finds
    it (the others are farther than :data:`NEAR_BOX`: neither deepest nor tied)."""
    groups = groups or SampleGroups.of(samples)
    hole_rot, hole_pos = part.pose.rotation, part.pose.position
    # points in the hole frame about the block's box centre: A_hole^T (p + A s - p_hole) - c
    to_hole = np.swapaxes(hole_rot.T @ rotations, 1, 2)  # (S, 3, 3), row vectors times it
    origin = (positions - hole_pos) @ hole_rot - _box_centre(part)
    group_bound = _lower_bounds(
        part, groups.centre @ to_hole + origin[:, None, :], groups.half @ np.abs(to_hole)
    )
    depth = -group_bound.min(axis=1)  # no sample is deeper than this
    point = positions.copy()
    normal = np.tile([0.0, 0.0, 1.0], (len(positions), 1))
    pose, group = np.nonzero(group_bound <= NEAR_BOX)
    if not pose.size:
        return Contacts(point, normal, depth)
    idx = groups.index[group]  # (P, B): the samples of the near (pose, group) pairs
    local = samples[idx] @ to_hole[pose] + origin[pose, None, :]
    near = (_lower_bounds(part, local, np.zeros_like(local)) <= NEAR_BOX) & groups.valid[group]
    if not near.any():
        depth[np.unique(pose)] = -NEAR_BOX  # near, but not touching
        return Contacts(point, normal, depth)
    # the near samples, flat, pose by pose
    at = np.repeat(pose, idx.shape[1])[near.ravel()]
    rot = rotations[at]
    points = positions[at] + (rot @ samples[idx[near]][:, :, None])[:, :, 0]
    sdf, normals_local = hole_block_signed_distance(part, (points - hole_pos) @ hole_rot)
    starts = np.flatnonzero(np.diff(at, prepend=-1))
    found = _deepest(points, -sdf, normals_local @ hole_rot.T, starts)
    rows = at[starts]
    # near poses: no deeper than -NEAR_BOX but where a probed sample is, the deepest found
    depth[np.unique(pose)] = -NEAR_BOX
    depth[rows] = np.where(found.depth > 0, found.depth, np.maximum(found.depth, -NEAR_BOX))
    point[rows], normal[rows] = found.point, found.normal
    return Contacts(point, normal, depth)


def weight_wrenches_object(obj: ObjectDef, rotations: np.ndarray) -> np.ndarray:
    """The weight as wrenches (S, 6) in the object frame, moment about the object origin, for
    object rotations ``A_o,h`` (S, 3, 3)."""
    force = np.einsum("sji,j->si", rotations, obj.mass * GRAVITY)
    return np.concatenate([force, np.cross(obj.com, force)], axis=1)


class World:
    """The environment as the plan's moves meet it: its parts (holes where they really are),
    the object's surface samples and the friction anchors of the parts in contact."""

    def __init__(self, environment: tuple[EnvironmentPart, ...], obj: ObjectDef) -> None:
        self.parts = actual_environment(environment)
        self.object = obj
        self.samples = object_surface_samples(obj)
        self.groups = SampleGroups.of(self.samples)
        self.anchors: list[np.ndarray | None] = [None] * len(self.parts)

    def snapshot(self) -> list[np.ndarray | None]:
        """The friction anchors, to :meth:`restore` later."""
        return [None if a is None else a.copy() for a in self.anchors]

    def restore(self, snapshot: list[np.ndarray | None]) -> None:
        """Set the friction anchors back to a :meth:`snapshot`."""
        self.anchors = [None if a is None else a.copy() for a in snapshot]

    def contacts(self, positions: np.ndarray, rotations: np.ndarray) -> list[Contacts]:
        """Every part's contact at the poses (S, 3), (S, 3, 3) (``contact_only``: exact where the
        object touches, a negative depth elsewhere; see :func:`part_contacts`)."""
        return [
            part_contacts(
                p, self.object, positions, rotations, self.samples, contact_only=True, groups=self.groups
            )
            for p in self.parts
        ]

    def deepest_part(self, position: np.ndarray, rotation: np.ndarray) -> str:
        """The name of the part the object at this pose reaches deepest into."""
        contacts = self.contacts(position[None], rotation[None])
        return self.parts[int(np.argmax([c.depth[0] for c in contacts]))].name

    def penetration(self, positions: np.ndarray, rotations: np.ndarray) -> np.ndarray:
        """(S,) the deepest penetration of the object into any part (m, 0 when free)."""
        depth = np.zeros(len(positions))
        for c in self.contacts(positions, rotations):
            depth = np.maximum(depth, c.depth)
        return depth

    def reaction(
        self, positions: np.ndarray, rotations: np.ndarray, *, commit: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """The environment's wrench on the object (S, 6), hand frame, moment about the object
        origin, and the deepest penetration (S,), at consecutive poses: normal penalty forces and
        Coulomb friction (stick and slip, module docstring).  With ``commit`` the friction
        anchors advance through the poses (they are the plan's next steps); without, every pose
        is evaluated from the current anchors (trial poses of one step)."""
        wrench = np.zeros((len(positions), 6))
        deepest = np.zeros(len(positions))
        for j, (part, c) in enumerate(zip(self.parts, self.contacts(positions, rotations), strict=True)):
            anchor = self.anchors[j]
            for k in range(len(positions)):
                if not commit:
                    anchor = self.anchors[j]
                if c.depth[k] <= 0.0:
                    anchor = None
                    continue
                normal_force = part.stiffness * c.depth[k]
                force = normal_force * c.normal[k]
                if anchor is None:
                    anchor = c.point[k].copy()
                else:
                    d = c.point[k] - anchor
                    d_t = d - (d @ c.normal[k]) * c.normal[k]
                    slide = float(np.linalg.norm(d_t))
                    limit = part.mu * normal_force
                    if part.stiffness * slide <= limit:
                        force = force - part.stiffness * d_t
                    else:
                        direction = d_t / slide
                        force = force - limit * direction
                        anchor = c.point[k] - (limit / part.stiffness) * direction
                wrench[k, :3] += force
                wrench[k, 3:] += np.cross(c.point[k] - positions[k], force)
                deepest[k] = max(deepest[k], c.depth[k])
            if commit:
                self.anchors[j] = anchor
        return wrench, deepest
