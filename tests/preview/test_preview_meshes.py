"""The preview's hand-made meshes: cones, pyramids, hemispheres, the hole block, objects."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexlang.preview import meshes


def test_friction_cone_apex_axis_and_opening() -> None:
    cone = meshes.friction_cone(0.5, 0.02, sections=40)
    v = np.asarray(cone.vertices)
    assert np.allclose(v[0], 0.0)  # apex at the contact
    ring = v[1:]
    assert np.allclose(ring[:, 2], 0.02)
    assert np.allclose(np.hypot(ring[:, 0], ring[:, 1]), 0.5 * 0.02)  # radius mu * h


def test_linearised_pyramid_is_inscribed_with_mu_over_sqrt2() -> None:
    from dexlang.contacts import ContactSpec

    mu, h = 0.4, 0.03
    spec = ContactSpec("PF", mu, 0.0, 10.0)
    ring = np.asarray(meshes.friction_pyramid(spec.kind.pyramid_section(spec, 1.0), h).vertices)[1:]
    assert len(ring) == 4
    assert np.allclose(ring[:, 2], h)
    assert np.allclose(np.abs(ring[:, :2]), mu / math.sqrt(2.0) * h)
    assert np.allclose(np.hypot(ring[:, 0], ring[:, 1]), mu * h)  # corners on the true cone


def test_hemisphere_is_closed_and_faces_plus_x() -> None:
    r = 0.01
    mesh = meshes.hemisphere(r, rings=16, sections=48)
    assert mesh.is_watertight
    assert mesh.volume == pytest.approx(2.0 / 3.0 * math.pi * r**3, rel=0.03)
    assert mesh.bounds[0][0] == pytest.approx(0.0)
    assert mesh.bounds[1][0] == pytest.approx(r)


def test_hole_block_is_a_closed_block_minus_the_hole() -> None:
    half = np.array([0.04, 0.03, 0.025])
    d, depth = 0.02, 0.03
    block = meshes.hole_block(d, depth, 0.0, 0.0, half, sections=128)
    assert block.is_watertight
    assert np.allclose(block.bounds, [[-0.04, -0.03, -0.05], [0.04, 0.03, 0.0]])
    expected = 0.08 * 0.06 * 0.05 - math.pi * (d / 2) ** 2 * depth
    assert block.volume == pytest.approx(expected, rel=1e-3)


def test_hole_block_chamfer_widens_the_mouth() -> None:
    half = np.array([0.04, 0.04, 0.025])
    plain = meshes.hole_block(0.02, 0.03, 0.0, 0.0, half)
    chamfered = meshes.hole_block(0.02, 0.03, 0.002, math.radians(45.0), half)
    assert chamfered.is_watertight
    assert chamfered.volume < plain.volume
    top = np.asarray(chamfered.vertices)
    mouth = top[np.isclose(top[:, 2], 0.0)]
    assert np.min(np.hypot(mouth[:, 0], mouth[:, 1])) == pytest.approx(0.012, rel=1e-6)


@pytest.mark.parametrize(
    ("spec", "extent"),
    [
        ({"shape": "sphere", "radius": 0.02}, [0.04, 0.04, 0.04]),
        ({"shape": "cylinder", "radius": 0.01, "length": 0.08}, [0.02, 0.02, 0.08]),
        ({"shape": "box", "half_extents": [0.01, 0.02, 0.03]}, [0.02, 0.04, 0.06]),
        ({"shape": "ellipsoid", "half_extents": [0.01, 0.02, 0.03]}, [0.02, 0.04, 0.06]),
    ],
)
def test_object_meshes_are_centred_with_the_plan_dimensions(spec: dict, extent: list[float]) -> None:
    mesh = meshes.object_mesh(spec)
    assert np.allclose(mesh.extents, extent, rtol=0.02)
    assert np.allclose(mesh.bounds.mean(axis=0), 0.0, atol=1e-9)


def test_unknown_object_shape_is_refused() -> None:
    with pytest.raises(ValueError, match="torus"):
        meshes.object_mesh({"shape": "torus"})


def test_link_cylinder_runs_from_origin_to_the_next_joint() -> None:
    link = meshes.link_cylinder(np.array([0.0, 0.03, 0.04]), 0.002)
    axis = np.array([0.0, 0.6, 0.8])
    along = np.asarray(link.vertices) @ axis
    assert along.min() == pytest.approx(0.0, abs=1e-9)
    assert along.max() == pytest.approx(0.05)


def test_rotation_z_to_is_a_rotation_with_that_z() -> None:
    for d in ([0, 0, 1], [1, 0, 0], [0.3, -0.2, 0.9], [0, 0, -1]):
        r = meshes.rotation_z_to(np.array(d, dtype=float))
        assert np.allclose(r.T @ r, np.eye(3))
        assert np.linalg.det(r) == pytest.approx(1.0)
        assert np.allclose(r[:, 2], np.array(d) / np.linalg.norm(d))


def test_palm_spans_the_finger_bases() -> None:
    bases = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.05, 0.05, 0.0]])
    palm = meshes.palm_mesh(bases, 0.004, 0.01)
    assert palm.is_watertight
    assert np.allclose(palm.bounds, [[-0.01, -0.01, -0.002], [0.06, 0.06, 0.002]], atol=1e-3)
