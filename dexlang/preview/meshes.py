"""Triangle meshes for the preview scene (viser has no cone, pyramid or hemisphere primitive).

Every builder returns a :class:`trimesh.Trimesh` in its own local frame, SI units (m):

* friction cones and pyramids have their apex at the origin and open along ``+z`` (the
  contact frame's outward normal), so a node placed at the contact with ``z = n`` shows the
  set of directions the object may push back on the finger;
* a fingertip hemisphere is centred on the origin with its dome towards ``+x`` (the fingertip
  convention of :mod:`dexlang.compiled.ir`);
* the hole block is built in the hole frame (origin at the centre of the mouth, ``z`` out of
  the hole) from explicit faces instead of a boolean difference, so no boolean backend is needed.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

__all__ = [
    "friction_cone",
    "friction_pyramid",
    "hemisphere",
    "link_cylinder",
    "joint_cylinder",
    "object_mesh",
    "table_slab",
    "hole_block",
    "palm_mesh",
    "rotation_z_to",
]


def rotation_z_to(direction: np.ndarray) -> np.ndarray:
    """A rotation matrix whose third column is the unit vector along ``direction``."""
    z = np.asarray(direction, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _fan(apex: np.ndarray, ring: np.ndarray) -> trimesh.Trimesh:
    """A closed-loop triangle fan from ``apex`` to the polygon ``ring`` (M, 3), no base."""
    vertices = np.vstack([apex[None, :], ring])
    m = len(ring)
    faces = np.array([[0, 1 + k, 1 + (k + 1) % m] for k in range(m)], dtype=np.int64)
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


def friction_cone(mu: float, height: float, sections: int = 32) -> trimesh.Trimesh:
    """The Coulomb cone ``|f_t| <= mu f_n``: apex at the origin, axis ``+z``, ``height`` long."""
    angles = np.linspace(0.0, 2.0 * math.pi, sections, endpoint=False)
    radius = mu * height
    ring = np.column_stack([radius * np.cos(angles), radius * np.sin(angles), np.full(sections, height)])
    return _fan(np.zeros(3), ring)


def friction_pyramid(section: np.ndarray, height: float) -> trimesh.Trimesh:
    """The linearised cone (report Fig. 7): apex at the origin, axis ``+z``, through the polygon
    ``section`` (K, 2) - the contact model's pyramid at a unit normal force
    (:meth:`dexlang.contacts.ContactModel.pyramid_section`; PF's square ``|f_x|, |f_y| <=
    mu/sqrt(2)``) - scaled to ``height``."""
    corners = np.asarray(section, dtype=float).reshape(-1, 2) * height
    ring = np.column_stack([corners, np.full(len(corners), height)])
    return _fan(np.zeros(3), ring)


def hemisphere(radius: float, rings: int = 8, sections: int = 24) -> trimesh.Trimesh:
    """A closed hemisphere of ``radius`` centred on the origin, dome towards ``+x``."""
    polar = np.linspace(0.0, math.pi / 2.0, rings + 1)[1:]
    azimuth = np.linspace(0.0, 2.0 * math.pi, sections, endpoint=False)
    pole = np.array([[radius, 0.0, 0.0]])
    rows = [
        np.column_stack(
            [
                radius * np.cos(p) * np.ones(sections),
                radius * np.sin(p) * np.cos(azimuth),
                radius * np.sin(p) * np.sin(azimuth),
            ]
        )
        for p in polar
    ]
    centre = np.zeros((1, 3))
    vertices = np.vstack([pole, *rows, centre])
    faces: list[list[int]] = []
    for k in range(sections):
        faces.append([0, 1 + (k + 1) % sections, 1 + k])
    for r in range(rings - 1):
        a0, b0 = 1 + r * sections, 1 + (r + 1) * sections
        for k in range(sections):
            k1 = (k + 1) % sections
            faces.append([a0 + k, a0 + k1, b0 + k])
            faces.append([a0 + k1, b0 + k1, b0 + k])
    last, c = 1 + (rings - 1) * sections, len(vertices) - 1
    for k in range(sections):
        faces.append([last + k, last + (k + 1) % sections, c])
    mesh = trimesh.Trimesh(vertices=vertices, faces=np.array(faces), process=False)
    trimesh.repair.fix_normals(mesh)
    return mesh


def link_cylinder(vector: np.ndarray, radius: float) -> trimesh.Trimesh:
    """A cylinder from the origin to the point ``vector`` (a rigid link in its joint's frame)."""
    vector = np.asarray(vector, dtype=float)
    length = float(np.linalg.norm(vector))
    mesh = trimesh.creation.cylinder(radius=radius, height=max(length, 1e-6), sections=16)
    transform = np.eye(4)
    if length > 1e-9:
        transform[:3, :3] = rotation_z_to(vector)
    transform[:3, 3] = vector / 2.0
    mesh.apply_transform(transform)
    return mesh


def joint_cylinder(axis: np.ndarray, radius: float, length: float) -> trimesh.Trimesh:
    """A short cylinder centred on the origin along the joint ``axis``."""
    mesh = trimesh.creation.cylinder(radius=radius, height=length, sections=20)
    transform = np.eye(4)
    transform[:3, :3] = rotation_z_to(axis)
    mesh.apply_transform(transform)
    return mesh


def object_mesh(object_json: dict) -> trimesh.Trimesh:
    """The object's analytic shape from a plan's ``object`` entry, in the object frame."""
    shape = object_json["shape"]
    if shape == "sphere":
        return trimesh.creation.icosphere(subdivisions=3, radius=float(object_json["radius"]))
    if shape == "cylinder":
        return trimesh.creation.cylinder(
            radius=float(object_json["radius"]), height=float(object_json["length"]), sections=48
        )
    if shape == "box":
        return trimesh.creation.box(extents=2.0 * np.asarray(object_json["half_extents"], dtype=float))
    if shape == "ellipsoid":
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        mesh.apply_scale(np.asarray(object_json["half_extents"], dtype=float))
        return mesh
    raise ValueError(f"unknown object shape {shape!r}")


def table_slab(half_size: float, thickness: float) -> trimesh.Trimesh:
    """A square slab whose top face is the plane ``z = 0`` (the table surface)."""
    mesh = trimesh.creation.box(extents=[2.0 * half_size, 2.0 * half_size, thickness])
    mesh.apply_translation([0.0, 0.0, -thickness / 2.0])
    return mesh


def _square_ring(angles: np.ndarray, half_x: float, half_y: float) -> np.ndarray:
    """Points where rays at ``angles`` leave the rectangle ``|x| <= half_x, |y| <= half_y``."""
    c, s = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore"):
        tx = np.where(np.abs(c) > 1e-12, half_x / np.abs(c), np.inf)
        ty = np.where(np.abs(s) > 1e-12, half_y / np.abs(s), np.inf)
    t = np.minimum(tx, ty)
    return np.column_stack([t * c, t * s])


def _rings_to_faces(a: int, b: int, m: int, flip: bool) -> list[list[int]]:
    """Quads (as triangles) between two closed rings of ``m`` vertices starting at ``a`` and ``b``."""
    faces = []
    for k in range(m):
        k1 = (k + 1) % m
        quad = [[a + k, a + k1, b + k1], [a + k, b + k1, b + k]]
        faces.extend([tri[::-1] for tri in quad] if flip else quad)
    return faces


def hole_block(
    diameter: float,
    depth: float,
    chamfer_width: float,
    chamfer_angle: float,
    half_size: np.ndarray,
    sections: int = 64,
) -> trimesh.Trimesh:
    """A block with a chamfered blind hole, in the hole frame.

    The block spans ``|x| <= half_size[0]``, ``|y| <= half_size[1]`` and
    ``-2 half_size[2] <= z <= 0`` (at least ``depth`` plus a floor); the hole is a cylinder of
    ``diameter`` and ``depth`` whose mouth widens by ``chamfer_width`` over the chamfer (cut at
    ``chamfer_angle`` from the hole axis).  ``sections`` is a multiple of 8 so that the rays hit
    the rectangle's corners.
    """
    sections = max(8, sections - sections % 8)
    hx, hy = float(half_size[0]), float(half_size[1])
    radius = diameter / 2.0
    mouth = radius + max(chamfer_width, 0.0)
    chamfer_depth = (
        min(chamfer_width / math.tan(chamfer_angle), depth)
        if chamfer_width > 0 and chamfer_angle > 0
        else 0.0
    )
    bottom = -max(2.0 * float(half_size[2]), depth * 1.25)
    mouth = min(mouth, 0.95 * min(hx, hy))
    angles = np.linspace(0.0, 2.0 * math.pi, sections, endpoint=False)
    circle = np.column_stack([np.cos(angles), np.sin(angles)])
    outer = _square_ring(angles, hx, hy)

    def ring(xy: np.ndarray, z: float) -> np.ndarray:
        """The 2-D points ``xy`` lifted to height ``z``."""
        return np.column_stack([xy, np.full(len(xy), z)])

    rings = [
        ring(outer, 0.0),  # 0 outer top
        ring(mouth * circle, 0.0),  # 1 chamfer mouth
        ring(radius * circle, -chamfer_depth),  # 2 chamfer bottom
        ring(radius * circle, -depth),  # 3 hole bottom edge
        ring(outer, bottom),  # 4 outer bottom
    ]
    vertices = np.vstack([*rings, [[0.0, 0.0, -depth], [0.0, 0.0, bottom]]])
    start = [i * sections for i in range(5)]
    hole_centre, floor_centre = 5 * sections, 5 * sections + 1
    faces: list[list[int]] = []
    faces += _rings_to_faces(start[1], start[0], sections, flip=False)  # top face
    faces += _rings_to_faces(start[2], start[1], sections, flip=False)  # chamfer
    faces += _rings_to_faces(start[3], start[2], sections, flip=False)  # hole wall
    faces += _rings_to_faces(start[0], start[4], sections, flip=False)  # outer walls
    for k in range(sections):
        k1 = (k + 1) % sections
        faces.append([hole_centre, start[3] + k1, start[3] + k])  # hole floor, facing up
        faces.append([floor_centre, start[4] + k, start[4] + k1])  # block underside
    mesh = trimesh.Trimesh(vertices=vertices, faces=np.array(faces), process=False)
    trimesh.repair.fix_normals(mesh)
    return mesh


def feature_edges(mesh: trimesh.Trimesh, min_angle: float = math.radians(25.0)) -> np.ndarray:
    """The mesh's outline as line segments (E, 2, 3): the edges whose two faces meet at more
    than ``min_angle`` (rad) - box edges and rims, not the triangulation of flat or smooth parts."""
    sharp = mesh.face_adjacency_edges[mesh.face_adjacency_angles > min_angle]
    return np.asarray(mesh.vertices)[sharp]


def palm_mesh(base_points: np.ndarray, thickness: float, margin: float) -> trimesh.Trimesh:
    """A rounded plate spanning the finger bases: the convex hull of discs around each base.

    ``base_points`` (F, 3) are the first joints' origins in the hand frame; the plate lies in
    their best-fit plane (the hand frame's xy plane when there are fewer than three fingers).
    """
    points = np.asarray(base_points, dtype=float).reshape(-1, 3)
    centre = points.mean(axis=0)
    normal = np.array([0.0, 0.0, 1.0])
    if len(points) >= 3:
        _, singular, vt = np.linalg.svd(points - centre)
        if singular[1] > 1e-9:
            normal = vt[2]
    frame = rotation_z_to(normal)
    angles = np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)
    disc = margin * (np.outer(np.cos(angles), frame[:, 0]) + np.outer(np.sin(angles), frame[:, 1]))
    cloud = [p + disc + side * thickness / 2.0 * normal for p in points for side in (-1.0, 1.0)]
    return trimesh.convex.convex_hull(np.vstack(cloud))
