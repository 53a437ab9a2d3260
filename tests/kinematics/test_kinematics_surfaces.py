"""Analytic surfaces (report sec. 3.3): r, n, J_r, J_n against finite differences; contact frames."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from kinematics_testlib import MM, box_object, ellipsoid_object, peg, sphere_object

from dexlang.errors import DexError
from dexlang.kinematics import (
    contact_angles,
    contact_rotation_ot,
    fingertip_surface,
    normal_frames,
    object_surface,
    surface_names,
)
from dexlang.kinematics.surfaces import Surface, unit_sphere_pack, unit_sphere_pack_reference

ANG = st.floats(-1.45, 1.45)
SURFACES: list[tuple[str, Surface, tuple[float, float], tuple[float, float]]] = [
    ("tip", fingertip_surface(10 * MM), (-1.5, 1.5), (-1.45, 1.45)),
    ("sphere", object_surface(sphere_object(), "sphere"), (-3.1, 3.1), (-1.45, 1.45)),
    ("side", object_surface(peg(), "side"), (-3.1, 3.1), (-0.039, 0.039)),
    ("top", object_surface(peg(), "top"), (-0.01, 0.01), (-0.01, 0.01)),
    ("bottom", object_surface(peg(), "bottom"), (-0.01, 0.01), (-0.01, 0.01)),
    ("+x", object_surface(box_object(), "+x"), (-0.015, 0.015), (-0.03, 0.03)),
    ("-y", object_surface(box_object(), "-y"), (-0.015, 0.015), (-0.03, 0.03)),
    ("+z", object_surface(box_object(), "+z"), (-0.015, 0.015), (-0.015, 0.015)),
    ("ellipsoid", object_surface(ellipsoid_object(), "ellipsoid"), (-3.1, 3.1), (-1.45, 1.45)),
]


def _uv(
    data: st.DataObject, ranges: tuple[tuple[float, float], tuple[float, float]], m: int = 4
) -> np.ndarray:
    return np.array([[data.draw(st.floats(*ranges[0])), data.draw(st.floats(*ranges[1]))] for _ in range(m)])


@pytest.mark.parametrize("name,surface,ur,vr", SURFACES, ids=[s[0] for s in SURFACES])
@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_surface_jacobians_match_finite_differences(name: str, surface: Surface, ur, vr, data) -> None:
    uv = _uv(data, (ur, vr))
    sp = surface.evaluate(uv)
    assert sp.r.shape == (4, 3) and sp.J_r.shape == (4, 3, 2) and sp.J_n.shape == (4, 3, 2)
    np.testing.assert_allclose(np.linalg.norm(sp.n, axis=1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(surface.r(uv), sp.r)
    np.testing.assert_array_equal(surface.n(uv), sp.n)
    np.testing.assert_array_equal(surface.J_r(uv), sp.J_r)
    np.testing.assert_array_equal(surface.J_n(uv), sp.J_n)
    # Normals are perpendicular to the tangent vectors.
    np.testing.assert_allclose(np.einsum("mi,mik->mk", sp.n, sp.J_r), 0.0, atol=1e-12)
    scale = surface.param_scale
    for k in range(2):
        h = 1e-6 * scale[k]
        d = np.zeros(2)
        d[k] = h
        p, m = surface.evaluate(uv + d), surface.evaluate(uv - d)
        np.testing.assert_allclose(
            sp.J_r[:, :, k], (p.r - m.r) / (2 * h), atol=1e-8 * max(1.0, scale[k]) + 1e-9
        )
        np.testing.assert_allclose(sp.J_n[:, :, k] * scale[k], (p.n - m.n) / (2 * h) * scale[k], atol=1e-7)


@pytest.mark.parametrize(
    "obj,surface,centre_test",
    [(sphere_object(), "sphere", True), (ellipsoid_object(), "ellipsoid", True), (peg(), "side", False)],
)
def test_normals_point_outward(obj, surface: str, centre_test: bool) -> None:
    s = object_surface(obj, surface)
    rng = np.random.default_rng(0)
    uv = np.column_stack([rng.uniform(-3, 3, 50), rng.uniform(-1.2, 1.2, 50) * (1 if centre_test else 0.03)])
    sp = s.evaluate(uv)
    radial = sp.r.copy()
    if not centre_test:
        radial[:, 2] = 0.0
    assert np.all(np.einsum("ij,ij->i", radial, sp.n) > 0)


def test_flat_faces_are_outward_and_bounded() -> None:
    box = box_object()
    for name in surface_names(box):
        s = object_surface(box, name)
        sp = s.evaluate(np.zeros(2))
        axis = "xyz".index(name[1])
        sign = 1.0 if name[0] == "+" else -1.0
        np.testing.assert_allclose(sp.n[0], sign * np.eye(3)[axis])
        np.testing.assert_allclose(sp.r[0], sign * box.half_extents[axis] * np.eye(3)[axis])
        assert s.contains(np.array([0.0, 0.0]))[0]
        assert not s.contains(np.array([1.0, 0.0]))[0]
    top = object_surface(peg(), "top")
    assert top.contains(np.array([0.01, 0.01]))[0] and not top.contains(np.array([0.012, 0.012]))[0]
    side = object_surface(peg(), "side")
    assert side.contains(np.array([5.0, 0.039]))[0] and not side.contains(np.array([0.0, 0.041]))[0]


def test_hemisphere_parameterisation() -> None:
    tip = fingertip_surface(0.01)
    sp = tip.evaluate(np.zeros(2))
    np.testing.assert_allclose(sp.n[0], [1, 0, 0])  # apex toward +x of C_f
    np.testing.assert_allclose(sp.r[0], [0.01, 0, 0])
    assert tip.contains(np.array([1.5, 0.3]))[0] and not tip.contains(np.array([1.7, 0.0]))[0]
    with pytest.raises(DexError):
        fingertip_surface(0.0)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-4, 4), st.floats(-1.6, 1.6)), min_size=1, max_size=6))
def test_fast_unit_sphere_pack_equals_reference(uv: list[tuple[float, float]]) -> None:
    a = np.array(uv)
    np.testing.assert_allclose(unit_sphere_pack(a), unit_sphere_pack_reference(a), atol=1e-15)
    np.testing.assert_allclose(fingertip_surface(1.0).unit_pack(a), unit_sphere_pack_reference(a), atol=1e-15)


def test_unknown_surface_is_an_error() -> None:
    with pytest.raises(DexError, match="no surface"):
        object_surface(peg(), "+x")


@settings(max_examples=60, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(-np.pi / 2, np.pi / 2))
def test_normal_frames_are_rotations_with_z_on_the_normal(lon: float, lat: float) -> None:
    n = np.array([[np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)]])
    a = normal_frames(n)[0]
    np.testing.assert_allclose(a.T @ a, np.eye(3), atol=1e-12)
    assert np.linalg.det(a) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(a[:, 2], n[0], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(1e-9, 1e-2))
def test_normal_frames_near_the_antipode(lon: float, off: float) -> None:
    lat = -np.pi / 2 + off
    n = np.array([[np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)]])
    a = normal_frames(n)[0]
    np.testing.assert_allclose(a.T @ a, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(a[:, 2], n[0], atol=1e-12)


def test_normal_frames_at_the_poles_and_report_axis_angle() -> None:
    a = normal_frames(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]))
    np.testing.assert_allclose(a[0], np.eye(3))
    np.testing.assert_allclose(a[1], np.diag([1.0, -1.0, -1.0]))
    # Sec. 3.3: R(d, delta) with d = z x n / sin(delta), delta = acos(z . n).
    from dexlang.rotations import axis_angle_matrix

    n = np.array([0.3, -0.4, np.sqrt(1 - 0.25)])
    d = np.cross([0, 0, 1.0], n)
    delta = np.arccos(n[2])
    np.testing.assert_allclose(
        normal_frames(n[None])[0], axis_angle_matrix(d / np.sin(delta), delta), atol=1e-12
    )


def test_contact_angle_and_A_ot() -> None:
    # Tip frame C_t and object frame C_o with antiparallel z: A_o,t = A_t,h^T A_o,h.
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        at = q * np.sign(np.linalg.det(q))
        g = rng.uniform(-np.pi, np.pi)
        ao = at @ contact_rotation_ot(np.array([g]))[0]
        gam = contact_angles(at[:, 0][None], at[:, 1][None], ao[:, 0][None])
        assert gam[0] == pytest.approx(g, abs=1e-12)
        # |gamma| is the report's acos of the x axes' dot product.
        assert abs(gam[0]) == pytest.approx(np.arccos(np.clip(at[:, 0] @ ao[:, 0], -1, 1)), abs=1e-7)
        np.testing.assert_allclose(ao[:, 2], -at[:, 2], atol=1e-12)
