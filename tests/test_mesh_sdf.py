"""A mesh's signed distance: exact (coal + trimesh), and the B-spline's fit to it."""

import casadi as ca
import numpy as np
import pytest
import trimesh

from pingrasp.model.mesh_sdf import (
    MAX_GRID_POINTS,
    SPACING_RANGE,
    SmoothDistance,
    bvh_of,
    default_spacing,
    fit_error,
    grid_points,
    true_signed_distance,
)

RNG = np.random.default_rng(5)


@pytest.fixture(scope="module")
def ball():
    mesh = trimesh.creation.icosphere(4, radius=0.03)
    bvh = bvh_of(mesh)
    return mesh, bvh, SmoothDistance.fit(mesh, bvh, 0.003)


def test_true_signed_distance_is_the_nearest_triangle_s(ball):
    mesh, bvh, _ = ball
    pts = RNG.uniform(-0.05, 0.05, size=(100, 3))
    phi = true_signed_distance(mesh, bvh, pts)
    for x, d in zip(pts, phi, strict=True):  # brute force over every triangle
        cp = trimesh.triangles.closest_point(mesh.triangles, np.repeat(x[None], len(mesh.faces), 0))
        assert abs(d) == pytest.approx(np.linalg.norm(cp - x, axis=1).min(), abs=1e-9)
    # trimesh's own (whose closest points are off by up to micrometres) has the same signs
    assert np.array_equal(phi < 0, trimesh.proximity.signed_distance(mesh, pts) > 0)


def test_the_spline_fits_the_surface_and_its_normal(ball):
    mesh, bvh, smooth = ball
    err = fit_error(mesh, smooth)
    assert err["rms"] <= err["max"] < 5e-5  # a 3 mm grid on a 3 cm ball
    x = RNG.normal(size=(50, 3))
    x = 0.03 * x / np.linalg.norm(x, axis=1, keepdims=True) * RNG.uniform(0.7, 1.3, (50, 1))
    for y in x:
        phi, grad = (np.array(v).ravel() for v in smooth.phi_and_gradient(ca.DM(y)))
        exact = true_signed_distance(mesh, bvh, y)[0]
        assert phi[0] == pytest.approx(exact, abs=1e-4)
        assert grad @ y / np.linalg.norm(y) == pytest.approx(1.0, abs=2e-2)


def test_outside_the_grid_the_distance_keeps_growing(ball):
    _, _, smooth = ball
    far = [float(smooth.phi(ca.DM([d, 0.0, 0.0]))) for d in (0.05, 0.1, 0.2)]
    assert far == pytest.approx([0.02, 0.07, 0.17], abs=1e-3)
    ys = ca.SX.sym("y", 3)
    g = ca.Function("g", [ys], [ca.gradient(smooth.phi(ys), ys)])
    grad = np.array(g([0.2, 0.0, 0.0])).ravel()  # outward (the spline's edge tilts it ~1 deg)
    assert grad[0] > 0.999 and np.linalg.norm(grad[1:]) < 0.03


def test_no_residual_minimum_where_the_grid_ends(ball):
    """Along a ray out of the ball across the valid box's face, the residual's size
    |phi grad phi| keeps growing and |grad phi| stays 1: no point near the face holds a
    digit away from the object (a smoothed norm outside, with slope 0 at the face, and
    the prefilter's edge made |grad phi| dip there: local minima of J1 27 mm off)."""
    _, _, smooth = ball
    ys = ca.SX.sym("y", 3)
    pair = ca.Function("pair", [ys], list(smooth.phi_and_gradient(ys)))
    face = smooth.upper[0]
    sizes, slopes = [], []
    for x in np.arange(face - 3 * smooth.spacing, face + 3 * smooth.spacing, smooth.spacing / 25):
        phi, grad = (np.array(v).ravel() for v in pair([x, 0.002, -0.001]))
        sizes.append(abs(phi[0]) * np.linalg.norm(grad))
        slopes.append(np.linalg.norm(grad))
    assert np.all(np.diff(sizes) > 0)
    assert np.allclose(slopes, 1.0, atol=0.01)


def _points(mesh, h):
    return grid_points(mesh.extents, h)


def test_default_spacing_is_a_thirtieth_of_the_smallest_side_within_the_grid_budget():
    assert default_spacing(trimesh.creation.box([0.06] * 3)) == pytest.approx(0.002)
    for sides in ([0.005] * 3, [0.06, 0.09, 0.3]):  # the budget makes them coarser
        mesh = trimesh.creation.box(sides)
        h = default_spacing(mesh)
        assert h > max(SPACING_RANGE[0], min(sides) / 30)
        assert _points(mesh, h) <= MAX_GRID_POINTS < _points(mesh, h / 1.1)
