"""Tests of pingrasp.analysis.quality: grasp matrix, friction cones, GWS metrics."""

from __future__ import annotations

import itertools
import json
import math
from functools import cache

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from pingrasp.analysis.quality import (
    MAX_MINKOWSKI_POINTS,
    GraspQuality,
    _hull_metrics,
    analyse_grasp,
    contact_wrenches,
    friction_cone_edges,
    grasp_matrix,
    tangent_basis,
)

RADIUS = 0.03  # sphere radius [m], also the characteristic length
CENTER = np.array([0.10, -0.20, 0.05])  # off the origin on purpose [m]


def sphere_contacts(directions, center=CENTER, radius=RADIUS):
    """Points on a sphere along ``directions`` with inward normals."""
    d = np.asarray(directions, dtype=float)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    return center + radius * d, -d


def equator(angles_deg):
    th = np.radians(angles_deg)
    return sphere_contacts(np.column_stack((np.cos(th), np.sin(th), np.zeros_like(th))))


TRIPOD = equator([0.0, 120.0, 240.0])


@cache
def tripod_quality(mu: float, m: int = 8) -> GraspQuality:
    p, n = TRIPOD
    return analyse_grasp(p, n, CENTER, RADIUS, mu=mu, m=m)


def ray_lp(wrench_sets: np.ndarray, u: np.ndarray, linf: bool) -> float:
    """Largest t with t*u in the GWS, from the force bounds directly (LP).

    GWS = {sum_ij lam_ij w_ij : lam >= 0, sum_j lam_ij <= 1 for each contact i
    (L-infinity) or sum_ij lam_ij <= 1 (L1)}.  Independent of qhull and of the
    Minkowski-sum enumeration.
    """
    nc, k, _ = wrench_sets.shape
    W = wrench_sets.reshape(-1, 6)
    n_lam = nc * k
    cost = np.zeros(n_lam + 1)
    cost[-1] = -1.0  # maximise t
    a_eq = np.hstack((W.T, -u[:, None]))
    if linf:
        a_ub = np.hstack((np.kron(np.eye(nc), np.ones((1, k))), np.zeros((nc, 1))))
    else:
        a_ub = np.hstack((np.ones((1, n_lam)), np.zeros((1, 1))))
    res = linprog(
        cost,
        A_ub=a_ub,
        b_ub=np.ones(len(a_ub)),
        A_eq=a_eq,
        b_eq=np.zeros(6),
        bounds=[(0, None)] * (n_lam + 1),
        method="highs",
    )
    assert res.status == 0, res.message
    return float(res.x[-1])


def force_closure_lp(W: np.ndarray) -> bool:
    """Positive span = R^6 iff rank 6 and a strictly positive null combination exists."""
    if np.linalg.matrix_rank(W, tol=1e-9) < 6:
        return False
    res = linprog(
        np.zeros(len(W)),
        A_eq=W.T,
        b_eq=np.zeros(6),
        bounds=[(1, None)] * len(W),
        method="highs",
    )
    return res.status == 0


# ---------------------------------------------------------------------------
# tangent basis, cone edges, grasp matrix, contact wrenches
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "normal",
    [
        (1, 0, 0),
        (0, -1, 0),
        (0, 0, 1),
        (1, 1, 1),
        (1e-9, 1e-9, -1),
        (0.3, -2.0, 0.7),
        (1, 1, 0),
    ],
)
def test_tangent_basis_is_right_handed_orthonormal(normal):
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    t1, t2 = tangent_basis(normal)
    R = np.column_stack((n, t1, t2))
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("mu, m", [(0.5, 8), (0.3, 3), (1.2, 5), (0.0, 4)])
def test_friction_cone_edges_convention(mu, m):
    normal = np.array([0.2, -0.4, 3.0])
    n = normal / np.linalg.norm(normal)
    e = friction_cone_edges(normal, mu, m)
    assert e.shape == (m, 3)
    np.testing.assert_allclose(e @ n, 1.0, atol=1e-12)  # unit normal component
    tang = e - n
    np.testing.assert_allclose(np.linalg.norm(tang, axis=1), mu, atol=1e-12)
    np.testing.assert_allclose(tang.sum(axis=0), 0.0, atol=1e-12)
    if mu > 0:  # evenly spaced: consecutive tangential parts 2*pi/m apart
        cosines = np.sum(tang * np.roll(tang, -1, axis=0), axis=1) / mu**2
        np.testing.assert_allclose(cosines, math.cos(2 * math.pi / m), atol=1e-12)


def test_grasp_matrix_contact_and_world_frames():
    p, n = TRIPOD
    mu, m = 0.5, 8
    G = grasp_matrix(p, n, CENTER, RADIUS)
    Gw = grasp_matrix(p, n, CENTER, RADIUS, frame="world")
    assert G.shape == Gw.shape == (6, 9)
    W = contact_wrenches(p, n, CENTER, RADIUS, mu=mu, m=m)
    assert W.shape == (3 * m, 6)
    theta = 2 * np.pi * np.arange(m) / m
    lam_local = np.column_stack((np.ones(m), mu * np.cos(theta), mu * np.sin(theta)))
    for i in range(3):
        block, block_w = G[:, 3 * i : 3 * i + 3], Gw[:, 3 * i : 3 * i + 3]
        rows = W[i * m : (i + 1) * m]
        np.testing.assert_allclose(lam_local @ block.T, rows, atol=1e-12)
        np.testing.assert_allclose(rows[:, :3] @ block_w.T, rows, atol=1e-12)
        np.testing.assert_allclose(block_w[:3], np.eye(3))
    # w = [f; (p - c) x f / L] for an arbitrary world force at contact 0
    f = np.array([1.0, -2.0, 0.5])
    lam = np.zeros(9)
    lam[:3] = f
    expected = np.concatenate((f, np.cross(p[0] - CENTER, f) / RADIUS))
    np.testing.assert_allclose(Gw @ lam, expected, atol=1e-12)
    # torque rows scale with 1 / char_length, force rows do not
    G2 = grasp_matrix(p, n, CENTER, 2 * RADIUS)
    np.testing.assert_allclose(G2[:3], G[:3])
    np.testing.assert_allclose(G2[3:], G[3:] / 2)


def test_contact_wrenches_frictionless_one_per_contact():
    p, n = TRIPOD
    W = contact_wrenches(p, 5.0 * n, CENTER, RADIUS, mu=0.0, m=8)  # normals rescaled
    assert W.shape == (3, 6)
    np.testing.assert_allclose(W[:, :3], n, atol=1e-12)
    np.testing.assert_allclose(W[:, 3:], np.cross(p - CENTER, n) / RADIUS, atol=1e-12)


# ---------------------------------------------------------------------------
# hull helper: exact analytic values
# ---------------------------------------------------------------------------
def test_hull_helper_cross_polytope_exact():
    """conv{+-e_k} in R^6: facets x.s = 1, s in {+-1}^6 -> epsilon 1/sqrt(6), volume 2^6/6!."""
    X = np.vstack((np.eye(6), -np.eye(6)))
    h = _hull_metrics(X)
    assert h.origin_inside
    assert h.signed_epsilon == pytest.approx(1 / math.sqrt(6), rel=1e-12)
    assert h.volume == pytest.approx(64 / 720, rel=1e-12)


def test_hull_helper_hypercube_exact():
    X = np.array(list(itertools.product((-1.0, 1.0), repeat=6)))
    h = _hull_metrics(X)
    assert h.origin_inside
    assert h.signed_epsilon == pytest.approx(1.0, rel=1e-12)
    assert h.volume == pytest.approx(64.0, rel=1e-12)


def test_hull_helper_origin_outside_and_degenerate():
    X = np.vstack((np.eye(6), -np.eye(6))) + np.array([2.0, 0, 0, 0, 0, 0])
    h = _hull_metrics(X)
    assert not h.origin_inside and h.signed_epsilon < 0 and h.volume > 0
    flat = np.vstack((np.eye(6), -np.eye(6)))
    flat[:, 5] = 0.0  # all points in a hyperplane: no interior, no qhull error
    assert _hull_metrics(flat) == (0.0, 0.0, False)
    assert _hull_metrics(np.eye(6)) == (0.0, 0.0, False)  # too few points


def test_hull_helper_invariant_under_orthogonal_wrench_map():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(40, 6))
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    a, b = _hull_metrics(X), _hull_metrics(X @ Q.T)
    assert a.signed_epsilon == pytest.approx(b.signed_epsilon, rel=1e-9)
    assert a.volume == pytest.approx(b.volume, rel=1e-9)


# ---------------------------------------------------------------------------
# force closure
# ---------------------------------------------------------------------------
def test_antipodal_pair_is_not_force_closure():
    p, n = equator([0.0, 180.0])  # contacts at +-x, no torque about the x axis
    q = analyse_grasp(p, n, CENTER, RADIUS, mu=0.5, m=8)
    assert not q.force_closure
    assert q.epsilon_l1 == q.epsilon_linf == 0.0
    assert q.gws_volume_l1 == q.gws_volume_linf == 0.0


@pytest.mark.parametrize("mu", [0.2, 0.5, 0.8])
def test_tripod_is_force_closure(mu):
    q = tripod_quality(mu)
    assert q.force_closure
    assert q.epsilon_l1 > 0 and q.epsilon_linf > 0
    assert q.gws_volume_l1 > 0 and q.gws_volume_linf > 0
    # W_L1 is a subset of W_Linf
    assert q.epsilon_linf >= q.epsilon_l1
    assert q.gws_volume_linf >= q.gws_volume_l1


@pytest.mark.parametrize("nc", [1, 2, 3, 4, 5, 6])
def test_frictionless_with_fewer_than_seven_contacts_never_closes(nc):
    rng = np.random.default_rng(100 + nc)
    for _ in range(20):
        p = CENTER + RADIUS * rng.normal(size=(nc, 3))
        n = rng.normal(size=(nc, 3))
        q = analyse_grasp(p, n, CENTER, RADIUS, mu=0.0)
        assert not q.force_closure
        assert q.epsilon_l1 == 0.0 and q.epsilon_linf == 0.0
        assert q.gws_volume_l1 == 0.0  # at most nc <= 6 points: no 6-D interior


def test_force_closure_matches_independent_lp():
    rng = np.random.default_rng(7)
    verdicts = []
    for _ in range(30):
        nc = int(rng.integers(2, 6))
        mu = float(rng.uniform(0.1, 0.9))
        p, n = sphere_contacts(rng.normal(size=(nc, 3)))
        q = analyse_grasp(p, n, CENTER, RADIUS, mu=mu, m=4, compute_linf=False)
        W = contact_wrenches(p, n, CENTER, RADIUS, mu=mu, m=4)
        assert q.force_closure == force_closure_lp(W)
        verdicts.append(q.force_closure)
    assert any(verdicts) and not all(verdicts)  # both outcomes were exercised


def test_linf_force_closure_agrees_with_l1():
    """Zero is in each per-contact set, so W_Linf closes iff W_L1 does.

    Contacts at 0, 90, 180 degrees with mu = 0.3 need unequal normal forces
    for equilibrium: without the zero wrench the L-infinity set would miss
    the origin although the grasp is in force closure.
    """
    p, n = equator([0.0, 90.0, 180.0])
    q = analyse_grasp(p, n, CENTER, RADIUS, mu=0.3, m=8)
    assert q.force_closure and q.epsilon_linf > 0
    rng = np.random.default_rng(3)
    for _ in range(6):
        p, n = sphere_contacts(rng.normal(size=(3, 3)))
        q = analyse_grasp(p, n, CENTER, RADIUS, mu=0.6, m=4)
        assert q.force_closure == (q.epsilon_linf_signed > 1e-9)


# ---------------------------------------------------------------------------
# epsilon values and invariances
# ---------------------------------------------------------------------------
def test_epsilon_grows_with_mu():
    q2, q5, q8 = (tripod_quality(mu) for mu in (0.2, 0.5, 0.8))
    assert q2.epsilon_l1 < q5.epsilon_l1 < q8.epsilon_l1
    assert q2.epsilon_linf < q5.epsilon_linf < q8.epsilon_linf
    assert q2.gws_volume_l1 < q5.gws_volume_l1 < q8.gws_volume_l1


@pytest.mark.parametrize("mu", [0.2, 0.5, 0.8])
def test_tripod_linf_epsilon_analytic(mu):
    """Hand value: epsilon_Linf = 3 mu / sqrt(5) for the equatorial tripod, L = R.

    For u = (0, 0, -1, sqrt(3), -1, 0) / sqrt(5) (z force and a torque about
    the in-plane axis (sqrt(3), -1, 0)/2), edge theta of contact i gives
    w.u = mu sin(theta) (1 + 2 phi_i.(sqrt(3), -1, 0)/2) / sqrt(5) with phi_i
    the equatorial tangent: 0 for the contacts at 0 and 120 deg and
    3 mu sin(theta) / sqrt(5) for the one at 240 deg.  The L-infinity support
    h(u) = sum_i max(0, max_theta w.u) = 3 mu / sqrt(5) (theta = 90 deg is an
    edge for m = 8) bounds epsilon from above; u is the closest facet normal.
    """
    q = tripod_quality(mu)
    assert q.epsilon_linf == pytest.approx(3 * mu / math.sqrt(5), rel=1e-9)


@pytest.mark.parametrize("mu", [0.2, 0.5, 0.8])
def test_epsilon_matches_ray_shooting_lp(mu):
    """qhull epsilon == LP ray length along the closest facet normal, <= elsewhere."""
    p, n = TRIPOD
    q = tripod_quality(mu)
    sets = contact_wrenches(p, n, CENTER, RADIUS, mu=mu, m=8).reshape(3, 8, 6)
    u_star = np.array([0.0, 0.0, -1.0, math.sqrt(3), -1.0, 0.0]) / math.sqrt(5)
    assert ray_lp(sets, u_star, linf=True) == pytest.approx(q.epsilon_linf, rel=1e-7)
    rng = np.random.default_rng(11)
    for u in rng.normal(size=(15, 6)):
        u /= np.linalg.norm(u)
        assert ray_lp(sets, u, linf=True) >= q.epsilon_linf * (1 - 1e-7)
        assert ray_lp(sets, u, linf=False) >= q.epsilon_l1 * (1 - 1e-7)
    # L1: shoot along the normal of the closest qhull facet
    hull = ConvexHull(sets.reshape(-1, 6))
    a = hull.equations[np.argmin(-hull.equations[:, -1]), :6]
    assert ray_lp(sets, a, linf=False) == pytest.approx(q.epsilon_l1, rel=1e-7)


def test_epsilon_independent_of_contact_order():
    p, n = TRIPOD
    ref = tripod_quality(0.5, m=4)  # m = 4 keeps the L-infinity hulls small (fast)
    for perm in ([2, 0, 1], [1, 0, 2]):
        q = analyse_grasp(p[perm], n[perm], CENTER, RADIUS, mu=0.5, m=4)
        assert q.epsilon_l1 == pytest.approx(ref.epsilon_l1, rel=1e-9)
        assert q.epsilon_linf == pytest.approx(ref.epsilon_linf, rel=1e-9)
        assert q.gws_volume_linf == pytest.approx(ref.gws_volume_linf, rel=1e-9)


def rotate(R, p, n, c):
    return p @ R.T, n @ R.T, R @ c


def test_epsilon_exactly_invariant_under_octahedral_and_z_rotations():
    """Rotations that map the tangent bases onto each other (up to multiples of
    90 degrees about n, a symmetry of the m = 4 and m = 8 edge sets) give
    identical linearised cones, hence identical metrics."""
    p, n = TRIPOD
    ref = tripod_quality(0.5, m=4)
    rotations = [
        Rotation.from_euler("z", 37.0, degrees=True).as_matrix(),
        np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),  # axis cycle
        np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),  # 90 deg about x
    ]
    for R in rotations:
        q = analyse_grasp(*rotate(R, p, n, CENTER), RADIUS, mu=0.5, m=4)
        assert q.epsilon_l1 == pytest.approx(ref.epsilon_l1, rel=1e-9)
        assert q.epsilon_linf == pytest.approx(ref.epsilon_linf, rel=1e-9)
        assert q.gws_volume_l1 == pytest.approx(ref.gws_volume_l1, rel=1e-9)
        q8 = analyse_grasp(*rotate(R, p, n, CENTER), RADIUS, mu=0.5, m=8, compute_linf=False)
        assert q8.epsilon_l1 == pytest.approx(tripod_quality(0.5).epsilon_l1, rel=1e-9)


def test_epsilon_nearly_invariant_under_random_rotations():
    """A general rotation spins each linearised cone about its normal (the
    tangent basis is a function of n only), so the polyhedral cone changes by
    at most its discretisation: each lies between the circular cones of
    radius mu cos(pi/m) and mu.  Measured deviation: < 8 % for m = 8."""
    p, n = TRIPOD
    ref = tripod_quality(0.5)
    for seed in range(4):
        R = Rotation.random(random_state=seed).as_matrix()
        linf = seed == 0  # one L-infinity evaluation is enough (it is the slow part)
        q = analyse_grasp(*rotate(R, p, n, CENTER), RADIUS, mu=0.5, m=8, compute_linf=linf)
        assert q.force_closure
        assert q.epsilon_l1 == pytest.approx(ref.epsilon_l1, rel=0.15)
        if linf:
            assert q.epsilon_linf == pytest.approx(ref.epsilon_linf, rel=0.15)


def test_epsilon_invariant_under_translation_and_scaling():
    p, n = TRIPOD
    ref = analyse_grasp(p, n, CENTER, RADIUS, mu=0.5, compute_linf=False)
    shift = np.array([1.0, 2.0, -3.0])
    q = analyse_grasp(p + shift, n, CENTER + shift, RADIUS, mu=0.5, compute_linf=False)
    assert q.epsilon_l1 == pytest.approx(ref.epsilon_l1, rel=1e-9)
    s = 7.0  # same object 7 times larger: torque scaling by L keeps metrics equal
    q = analyse_grasp(s * p, n, s * CENTER, s * RADIUS, mu=0.5, compute_linf=False)
    assert q.epsilon_l1 == pytest.approx(ref.epsilon_l1, rel=1e-9)
    assert q.gws_volume_l1 == pytest.approx(ref.gws_volume_l1, rel=1e-9)


def test_unnormalised_normals_are_normalised():
    p, n = TRIPOD
    q = analyse_grasp(p, n * np.array([[2.0], [0.5], [10.0]]), CENTER, RADIUS, compute_linf=False)
    assert q.epsilon_l1 == pytest.approx(tripod_quality(0.5).epsilon_l1, rel=1e-9)


# ---------------------------------------------------------------------------
# result object, guards and bad input
# ---------------------------------------------------------------------------
def test_to_dict_is_plain_and_json_serialisable():
    q = tripod_quality(0.5)
    d = q.to_dict()
    assert set(d) >= {
        "force_closure",
        "epsilon_l1",
        "epsilon_linf",
        "gws_volume_l1",
        "gws_volume_linf",
        "mu",
        "n_edges",
        "char_length",
    }
    assert d["force_closure"] is True and d["n_edges"] == 8 and d["char_length"] == RADIUS
    assert all(type(v) in (bool, int, float) for v in d.values())
    json.dumps(d)


def test_compute_linf_false_leaves_nan():
    p, n = TRIPOD
    q = analyse_grasp(p, n, CENTER, RADIUS, compute_linf=False)
    assert q.force_closure and q.epsilon_l1 == pytest.approx(tripod_quality(0.5).epsilon_l1)
    assert math.isnan(q.epsilon_linf) and math.isnan(q.gws_volume_linf)


def test_compute_linf_if_closure_computes_it_only_in_force_closure():
    p, n = TRIPOD
    full = analyse_grasp(p, n, CENTER, RADIUS)
    q = analyse_grasp(p, n, CENTER, RADIUS, compute_linf="if_closure")
    assert q == full
    p, n = equator([0.0, 180.0])
    open_ = analyse_grasp(p, n, CENTER, RADIUS, compute_linf="if_closure")
    assert not open_.force_closure and open_.epsilon_linf == 0.0
    assert math.isnan(open_.gws_volume_linf) and math.isnan(open_.epsilon_linf_signed)
    assert open_.epsilon_l1 == analyse_grasp(p, n, CENTER, RADIUS).epsilon_l1
    with pytest.raises(ValueError, match="compute_linf"):
        analyse_grasp(p, n, CENTER, RADIUS, compute_linf="sometimes")


def test_minkowski_guard():
    p, n = sphere_contacts(np.random.default_rng(0).normal(size=(6, 3)))
    assert 9**6 > MAX_MINKOWSKI_POINTS
    with pytest.raises(ValueError, match="Minkowski"):
        analyse_grasp(p, n, CENTER, RADIUS, mu=0.5, m=8)
    assert analyse_grasp(p, n, CENTER, RADIUS, mu=0.5, m=8, compute_linf=False).n_contacts == 6
    p, n = sphere_contacts(np.random.default_rng(0).normal(size=(18, 3)))
    with pytest.raises(ValueError, match="Minkowski"):  # frictionless: 2^18 points
        analyse_grasp(p, n, CENTER, RADIUS, mu=0.0)


P3, N3 = TRIPOD


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"points": P3[:2]}, "same shape"),
        ({"normals": N3[:, :2]}, r"normals must have shape \(nc, 3\)"),
        ({"points": P3[0]}, r"points must have shape \(nc, 3\)"),
        ({"points": np.zeros((0, 3)), "normals": np.zeros((0, 3))}, "at least one contact"),
        ({"points": np.where(np.eye(3, dtype=bool), np.nan, P3)}, "points contains NaN or inf"),
        ({"normals": np.where(np.eye(3, dtype=bool), np.inf, N3)}, "normals contains NaN or inf"),
        ({"normals": np.vstack((N3[:2], np.zeros(3)))}, r"zero normal at contact\(s\) \[2\]"),
        ({"center": [0.0, 0.0]}, r"center must have shape \(3,\)"),
        ({"center": [0.0, np.nan, 0.0]}, "center contains NaN or inf"),
        ({"char_length": 0.0}, "char_length must be > 0"),
        ({"char_length": -0.03}, "char_length must be > 0"),
        ({"char_length": np.inf}, "char_length contains NaN or inf"),
        ({"char_length": [0.03]}, "char_length must be a scalar"),
        ({"mu": -0.1}, "mu must be >= 0"),
        ({"mu": np.nan}, "mu contains NaN or inf"),
        ({"m": 2}, "m must be in 3 \\.\\.\\. 128"),
        ({"m": 4.0}, "m must be an integer"),
        ({"m": True}, "m must be an integer"),
    ],
)
def test_bad_input_raises(kwargs, match):
    args = {"points": P3, "normals": N3, "center": CENTER, "char_length": RADIUS}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        analyse_grasp(**args)


def test_bad_input_other_functions():
    with pytest.raises(ValueError, match="normal must be non-zero"):
        friction_cone_edges([0.0, 0.0, 0.0], 0.5)
    with pytest.raises(ValueError, match="mu must be >= 0"):
        friction_cone_edges([0.0, 0.0, 1.0], -1.0)
    with pytest.raises(ValueError, match="m must be in 3 \\.\\.\\. 128"):
        friction_cone_edges([0.0, 0.0, 1.0], 0.5, m=1)
    with pytest.raises(ValueError, match="frame must be"):
        grasp_matrix(P3, N3, CENTER, RADIUS, frame="body")
    with pytest.raises(ValueError, match="char_length must be > 0"):
        grasp_matrix(P3, N3, CENTER, 0.0)
    with pytest.raises(ValueError, match="same shape"):
        contact_wrenches(P3, N3[:1], CENTER, RADIUS)


# -- robustness: a failed hull is never "no force closure" ------------------------------------


def test_origin_interior_margin_is_positive_inside_and_not_outside():
    from pingrasp.analysis.quality import origin_interior_margin

    X = np.vstack((np.eye(6), -np.eye(6)))
    assert origin_interior_margin(X) == pytest.approx(1 / 12)  # equal weights, 12 points
    assert origin_interior_margin(X + np.array([2.0, 0, 0, 0, 0, 0])) < 0  # infeasible


def test_a_hull_that_fails_exactly_is_retried_joggled(monkeypatch):
    import pingrasp.analysis.quality as Q

    expected = tripod_quality(0.5)
    real = Q.ConvexHull
    calls = []

    def exact_fails(X, qhull_options=None):
        calls.append(qhull_options)
        if qhull_options is None:
            raise Q.QhullError("QH6271 qhull topology error (qh_check_dupridge)")
        return real(X, qhull_options=qhull_options)

    monkeypatch.setattr(Q, "ConvexHull", exact_fails)
    p, n = TRIPOD
    q = analyse_grasp(p, n, CENTER, RADIUS, mu=0.5, m=8, compute_linf=False)
    assert "QJ" in calls
    assert q.force_closure and q.epsilon_l1 == pytest.approx(expected.epsilon_l1, rel=1e-6)


def test_a_hull_that_fails_joggled_too_is_an_error_not_a_no(monkeypatch):
    import pingrasp.analysis.quality as Q

    def always_fails(X, qhull_options=None):
        raise Q.QhullError("QH6271 qhull topology error")

    monkeypatch.setattr(Q, "ConvexHull", always_fails)
    p, n = TRIPOD
    with pytest.raises(Q.AnalysisError, match="no answer on force closure"):
        analyse_grasp(p, n, CENTER, RADIUS, mu=0.5, m=8)


def test_a_hull_verdict_the_lp_contradicts_is_an_error(monkeypatch):
    import pingrasp.analysis.quality as Q

    monkeypatch.setattr(Q, "origin_interior_margin", lambda X: -1.0)
    p, n = TRIPOD
    with pytest.raises(Q.AnalysisError, match="linear-programming test"):
        analyse_grasp(p, n, CENTER, RADIUS, mu=0.5, m=8)


def test_too_many_cone_edges_is_a_clear_error():
    from pingrasp.analysis.quality import MAX_EDGES

    p, n = TRIPOD
    assert analyse_grasp(p, n, CENTER, RADIUS, mu=0.5, m=MAX_EDGES, compute_linf=False)
    with pytest.raises(ValueError, match=f"m must be in 3 ... {MAX_EDGES}, got 200"):
        analyse_grasp(p, n, CENTER, RADIUS, mu=0.5, m=200)
