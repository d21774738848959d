"""Grasp analysis: grasp matrix, friction cones, grasp wrench spaces and quality.

Conventions (used throughout this module)
-----------------------------------------
Units
    SI: positions and lengths in metres [m], forces in newtons [N].
Contact normals point INTO the object
    ``normals[i]`` is the direction in which finger ``i`` pushes on the
    object.  For a sphere of centre ``c`` touched at ``p`` the inward normal
    is ``(c - p) / |c - p|``.  Normals need not be unit length (they are
    normalised); a zero normal is an error.
Wrenches
    A contact force ``f`` [N] applied at the point ``p`` [m] exerts on the
    object the wrench ``w = [f; (p - c) x f / L]`` about the object reference
    point ``c``.  The torque [N m] is divided by the characteristic length
    ``L`` [m] of the object (e.g. its radius), so that both halves of ``w``
    are in newtons and can be compared in one norm.  The torque scaling makes
    every metric invariant under a uniform scaling of the grasp geometry.
Contact model
    Hard point contact with Coulomb friction of coefficient ``mu``: the force
    lies in the cone ``|f_t| <= mu f_n``, ``f_n >= 0``.  The cone is
    linearised by ``m`` edges (see :func:`friction_cone_edges`), each with
    normal component exactly 1 N, so a primitive wrench is the wrench of a
    unit *normal* force.
Quality metrics
    The grasp wrench space (GWS) is the set of object wrenches the contacts
    can produce under a unit bound on the contact normal forces.  Following
    Ferrari & Canny [1]_, two bounds are used:

    * L1 (sum of the normal forces <= 1):
      ``W_L1 = conv( U_i {w_i1, ..., w_ik} )``;
    * L-infinity (each normal force <= 1):
      ``W_Linf = C_1 (+) C_2 (+) ... (+) C_nc``, the Minkowski sum over the
      contacts of the per-contact sets ``C_i = conv({0} U {w_i1, ..., w_ik})``,
      computed as the hull of all ``(k + 1)^nc`` sums of one element of
      ``{0, w_i1, ..., w_ik}`` per contact.  The zero wrench is part of each
      per-contact set because a contact may push with any normal force in
      ``[0, 1]`` (this is also how GraspIt! builds it [2]_).  Without it the
      set would be the wrenches reachable with *every* normal force equal to
      1, whose containing the origin is not equivalent to force closure.

    The grasp is in force closure iff the origin lies strictly inside
    ``W_L1`` (equivalently ``W_Linf``).  The epsilon quality is the radius of
    the largest ball centred at the origin contained in the GWS, i.e. the
    magnitude of the smallest disturbance wrench that the grasp can resist in
    every direction with unit normal force (L1: in total, Linf: per contact).

References
----------
.. [1] C. Ferrari and J. Canny, "Planning optimal grasps", Proc. IEEE Int.
   Conf. on Robotics and Automation (ICRA), 1992, pp. 2290-2295.
.. [2] A. T. Miller and P. K. Allen, "GraspIt! A versatile simulator for
   robotic grasping", IEEE Robotics & Automation Magazine 11(4), 2004.
.. [3] R. M. Murray, Z. Li and S. S. Sastry, "A Mathematical Introduction to
   Robotic Manipulation", CRC Press, 1994, ch. 5.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

from ..exceptions import PingraspError

__all__ = [
    "MAX_EDGES",
    "MAX_MINKOWSKI_POINTS",
    "AnalysisError",
    "GraspQuality",
    "analyse_grasp",
    "contact_wrenches",
    "friction_cone_edges",
    "grasp_matrix",
    "tangent_basis",
]

#: Largest number of points the naive L-infinity Minkowski sum may have.
MAX_MINKOWSKI_POINTS = 200_000
#: Most friction-cone edges: beyond 128 the linearised cone is within 1 - cos(pi / 128)
#: = 0.03 % of the circular one, while the 6-D hull of the edges' wrenches grows to
#: minutes (3 contacts: 128 edges ~10 s, 256 edges several minutes on one core).
MAX_EDGES = 128

# A normal shorter than this is treated as zero (input error).
_ZERO_NORMAL = 1e-12
# Affine rank test: singular values below this fraction of the largest count
# as zero (the wrench set then has no interior in R^6).
_RANK_RTOL = 1e-10
# The origin is "strictly inside" if its distance to every facet exceeds this
# fraction of the largest wrench norm (absorbs qhull round-off, e.g. when the
# origin is a vertex of the L-infinity GWS of a grasp without force closure).
_INTERIOR_RTOL = 1e-9

FloatArray = NDArray[np.float64]


# ---------------------------------------------------------------------------
# input validation
# ---------------------------------------------------------------------------
def _finite_array(x: ArrayLike, name: str) -> FloatArray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of real numbers: {exc}") from exc
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or inf")
    return a


def _unit_vector(v: ArrayLike, name: str = "normal") -> FloatArray:
    a = _finite_array(v, name)
    if a.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {a.shape}")
    norm = float(np.linalg.norm(a))
    if norm < _ZERO_NORMAL:
        raise ValueError(f"{name} must be non-zero (got norm {norm:g})")
    return a / norm


def _contacts(points: ArrayLike, normals: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Validate contact points and normals; return (points, unit normals)."""
    p = _finite_array(points, "points")
    n = _finite_array(normals, "normals")
    for a, name in ((p, "points"), (n, "normals")):
        if a.ndim != 2 or a.shape[1] != 3:
            raise ValueError(f"{name} must have shape (nc, 3), got {a.shape}")
    if p.shape != n.shape:
        raise ValueError(
            f"points and normals must have the same shape, got {p.shape} and {n.shape}"
        )
    if p.shape[0] == 0:
        raise ValueError("at least one contact is required (got 0)")
    norms = np.linalg.norm(n, axis=1)
    zero = np.flatnonzero(norms < _ZERO_NORMAL)
    if zero.size:
        raise ValueError(f"normals must be non-zero; zero normal at contact(s) {zero.tolist()}")
    return p, n / norms[:, None]


def _center(center: ArrayLike) -> FloatArray:
    c = _finite_array(center, "center")
    if c.shape != (3,):
        raise ValueError(f"center must have shape (3,), got {c.shape}")
    return c


def _scalar(x: float, name: str) -> float:
    a = _finite_array(x, name)
    if a.ndim != 0:
        raise ValueError(f"{name} must be a scalar, got shape {a.shape}")
    return float(a)


def _char_length(char_length: float) -> float:
    L = _scalar(char_length, "char_length")
    if L <= 0.0:
        raise ValueError(f"char_length must be > 0 [m], got {L!r}")
    return L


def _mu(mu: float) -> float:
    value = _scalar(mu, "mu")
    if value < 0.0:
        raise ValueError(f"friction coefficient mu must be >= 0, got {value!r}")
    return value


def _n_edges(m: int) -> int:
    if isinstance(m, (bool, np.bool_)) or not isinstance(m, (int, np.integer)):
        raise ValueError(f"number of cone edges m must be an integer, got {m!r}")
    if not 3 <= m <= MAX_EDGES:
        raise ValueError(
            f"number of cone edges m must be in 3 ... {MAX_EDGES}, got {m} (beyond "
            f"{MAX_EDGES} the linearised cone is within 0.03 % of the circular one)"
        )
    return int(m)


def _skew(r: FloatArray) -> FloatArray:
    """Cross-product matrix: ``_skew(r) @ f == np.cross(r, f)``."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


# ---------------------------------------------------------------------------
# contact geometry
# ---------------------------------------------------------------------------
def tangent_basis(normal: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Orthonormal tangent vectors of a contact normal.

    Parameters
    ----------
    normal : array_like, shape (3,)
        Contact normal (any non-zero length; it is normalised).

    Returns
    -------
    t1, t2 : ndarray, shape (3,)
        Unit vectors with ``(n, t1, t2)`` a right-handed orthonormal frame:
        ``t1 = n x e_k / |n x e_k|`` where ``e_k`` is the coordinate axis of
        the smallest ``|n_k|`` (so ``|n x e_k| >= sqrt(2/3)``: no
        ill-conditioning for any ``n``), and ``t2 = n x t1``.  The choice is
        deterministic and continuous except where the minimising axis changes.
    """
    n = _unit_vector(normal)
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(n)))] = 1.0
    t1 = np.cross(n, axis)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def friction_cone_edges(normal: ArrayLike, mu: float, m: int = 8) -> FloatArray:
    """Edges of the linearised Coulomb friction cone of one contact.

    Parameters
    ----------
    normal : array_like, shape (3,)
        Inward contact normal (the direction the finger pushes; normalised).
    mu : float
        Coulomb friction coefficient, ``mu >= 0`` (dimensionless).
    m : int, default 8
        Number of edges, ``m >= 3``.

    Returns
    -------
    ndarray, shape (m, 3)
        ``e_j = n + mu (cos(theta_j) t1 + sin(theta_j) t2)`` with
        ``theta_j = 2 pi j / m`` and ``(t1, t2)`` from :func:`tangent_basis`.
        Each edge is the force [N] of **unit normal component**:
        ``e_j . n = 1`` and ``|e_j| = sqrt(1 + mu^2)``.  The edges lie on
        the true cone, so the linearised cone (their positive span) is
        inscribed in it (conservative).  For ``mu = 0`` all edges equal
        ``n``.
    """
    n = _unit_vector(normal)
    mu = _mu(mu)
    m = _n_edges(m)
    t1, t2 = tangent_basis(n)
    theta = 2.0 * np.pi * np.arange(m) / m
    return n + mu * (np.cos(theta)[:, None] * t1 + np.sin(theta)[:, None] * t2)


def grasp_matrix(
    points: ArrayLike,
    normals: ArrayLike,
    center: ArrayLike,
    char_length: float,
    *,
    frame: Literal["contact", "world"] = "contact",
) -> FloatArray:
    """Grasp matrix of hard point contacts with friction.

    Parameters
    ----------
    points : array_like, shape (nc, 3)
        Contact points ``p_i`` [m].
    normals : array_like, shape (nc, 3)
        Inward contact normals ``n_i`` (pointing INTO the object; normalised).
    center : array_like, shape (3,)
        Object reference point ``c`` [m] about which torques are taken.
    char_length : float
        Characteristic length ``L`` of the object [m], ``L > 0``.
    frame : {"contact", "world"}, keyword-only
        Coordinates of the contact forces ``lambda`` that ``G`` multiplies.

    Returns
    -------
    G : ndarray, shape (6, 3 nc)
        The object wrench is ``w = G @ lambda`` with ``lambda`` the stacked
        contact forces [N]; ``w[:3]`` is the net force [N] and ``w[3:]`` the
        net torque about ``c`` divided by ``L`` [N m / m = N]::

            w = sum_i [ f_i ; (p_i - c) x f_i / L ]

        Block ``i`` (columns ``3i:3i+3``) is ``[R_i ; [r_i]_x R_i]`` with
        ``r_i = (p_i - c) / L``.  With ``frame="contact"`` (default),
        ``R_i = [n_i, t1_i, t2_i]`` (:func:`tangent_basis`), so
        ``lambda_i = (f_n, f_t1, f_t2)`` in the contact frame and friction
        reads ``|(f_t1, f_t2)| <= mu f_n``; with ``frame="world"``,
        ``R_i = I`` and ``lambda_i`` is the world-frame force ``f_i``.
    """
    p, n = _contacts(points, normals)
    c = _center(center)
    L = _char_length(char_length)
    if frame not in ("contact", "world"):
        raise ValueError(f"frame must be 'contact' or 'world', got {frame!r}")
    G = np.zeros((6, 3 * len(p)))
    for i, (p_i, n_i) in enumerate(zip(p, n, strict=True)):
        R = np.column_stack((n_i, *tangent_basis(n_i))) if frame == "contact" else np.eye(3)
        G[:3, 3 * i : 3 * i + 3] = R
        G[3:, 3 * i : 3 * i + 3] = _skew((p_i - c) / L) @ R
    return G


def _wrench_sets(
    p: FloatArray, n: FloatArray, c: FloatArray, L: float, mu: float, m: int
) -> FloatArray:
    """Primitive wrenches per contact, shape (nc, k, 6), k = 1 if mu == 0 else m."""
    if mu == 0.0:
        forces = n[:, None, :]
    else:
        forces = np.stack([friction_cone_edges(n_i, mu, m) for n_i in n])
    r = (p - c)[:, None, :] / L
    torques = np.cross(np.broadcast_to(r, forces.shape), forces)
    return np.concatenate((forces, torques), axis=2)


def contact_wrenches(
    points: ArrayLike,
    normals: ArrayLike,
    center: ArrayLike,
    char_length: float,
    mu: float = 0.5,
    m: int = 8,
) -> FloatArray:
    """Primitive contact wrenches (wrenches of the friction-cone edges).

    Parameters
    ----------
    points, normals, center, char_length
        As in :func:`grasp_matrix` ([m]; normals point INTO the object).
    mu : float, default 0.5
        Coulomb friction coefficient, ``mu >= 0``.
    m : int, default 8
        Friction-cone edges per contact, ``m >= 3``.

    Returns
    -------
    ndarray, shape (nc * m, 6), or (nc, 6) if ``mu == 0``
        Row ``i * m + j`` is ``[e_ij ; (p_i - c) x e_ij / L]`` for the edge
        ``e_ij`` of :func:`friction_cone_edges` (unit normal force [N]);
        rows are grouped by contact.  Frictionless contacts (``mu == 0``)
        give one primitive wrench each, ``[n_i ; (p_i - c) x n_i / L]``.
    """
    p, n = _contacts(points, normals)
    W = _wrench_sets(p, n, _center(center), _char_length(char_length), _mu(mu), _n_edges(m))
    return W.reshape(-1, 6)


# ---------------------------------------------------------------------------
# wrench-space hulls
# ---------------------------------------------------------------------------
class AnalysisError(PingraspError, ValueError):
    """The grasp analysis could not answer (a wrench hull that qhull cannot build, or a
    hull whose verdict on force closure the linear-programming test contradicts)."""


class _HullMetrics(NamedTuple):
    signed_epsilon: float  # min over facets of the origin-to-facet-plane distance
    volume: float  # hull volume (0 if the points do not span the space)
    origin_inside: bool  # origin strictly inside (with tolerance)


def _hull(X: FloatArray) -> ConvexHull:
    """qhull's hull of X; joggled input ('QJ') where the exact one fails on round-off.

    Many cone edges put many wrenches on one ellipse, whose near-coplanar facets can
    stop qhull (e.g. QH6271, a duplicated ridge).  Joggling moves the points by
    about 1e-11 of their size, far below any quality this module reports.
    """
    try:
        return ConvexHull(X)
    except QhullError as exact:
        try:
            return ConvexHull(X, qhull_options="QJ")
        except QhullError as joggled:
            raise AnalysisError(
                f"the convex hull of {len(X)} wrenches failed, exact ({_first_line(exact)}) "
                f"and joggled ({_first_line(joggled)}): no answer on force closure"
            ) from None


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


def origin_interior_margin(points: ArrayLike) -> float:
    """max t such that sum_i l_i w_i = 0, sum_i l_i = 1, l_i >= t (a linear program).

    The origin lies in the interior of conv(points) iff the points span R^d and this
    margin is positive: then every point takes part with a positive weight in some
    convex combination equal to 0.  Independent of qhull: the cross-check of force
    closure.
    """
    X = np.asarray(points, dtype=float)
    n = X.shape[0]
    # unknowns [l_1 ... l_n, t]; maximise t
    c = np.zeros(n + 1)
    c[-1] = -1.0
    A_eq = np.zeros((X.shape[1] + 1, n + 1))
    A_eq[:-1, :n] = X.T
    A_eq[-1, :n] = 1.0
    b_eq = np.zeros(X.shape[1] + 1)
    b_eq[-1] = 1.0
    A_ub = np.hstack([-np.eye(n), np.ones((n, 1))])  # t - l_i <= 0
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(n), A_eq=A_eq, b_eq=b_eq,
                  bounds=[(0, None)] * n + [(None, None)], method="highs")  # fmt: skip
    return float(res.x[-1]) if res.status == 0 else -math.inf


def _hull_metrics(points: ArrayLike) -> _HullMetrics:
    """Interior-ball radius at the origin and volume of ``conv(points)``.

    For a full-dimensional hull with facets ``{x : a_k . x + b_k = 0}``,
    ``|a_k| = 1``, ``a_k . x + b_k <= 0`` inside (qhull ``equations``), the
    signed distance of the origin to facet ``k`` is ``-b_k`` and the signed
    epsilon is ``min_k(-b_k)``: the in-ball radius at the origin if it is
    positive, negative if the origin is outside.  Points whose affine hull
    is lower-dimensional (SVD rank test) give ``(0.0, 0.0, False)``; a hull
    qhull cannot build even joggled is an :class:`AnalysisError`, never "no
    force closure".
    """
    X = np.asarray(points, dtype=float)
    n_pts, dim = X.shape
    degenerate = _HullMetrics(0.0, 0.0, False)
    if n_pts <= dim:
        return degenerate
    s = np.linalg.svd(X - X.mean(axis=0), compute_uv=False)
    if s[0] == 0.0 or s[-1] <= _RANK_RTOL * s[0]:
        return degenerate
    hull = _hull(X)
    signed = float(np.min(-hull.equations[:, -1]))
    scale = float(np.max(np.linalg.norm(X, axis=1)))
    return _HullMetrics(signed, float(hull.volume), signed > _INTERIOR_RTOL * scale)


def _checked_closure(points: FloatArray, hull: _HullMetrics) -> None:
    """Raise AnalysisError where the hull's verdict on force closure and the LP's differ.

    Near the boundary (|margin| below the round-off scale) the two may disagree
    honestly; elsewhere a disagreement is a failed hull.
    """
    if hull.volume == 0.0 and not hull.origin_inside:
        return  # rank-deficient: no interior, which the LP cannot see either way
    margin = origin_interior_margin(points)
    scale = 1e-9
    if hull.origin_inside and margin < -scale or not hull.origin_inside and margin > scale:
        raise AnalysisError(
            f"the wrench hull says force closure {'yes' if hull.origin_inside else 'no'} "
            f"(signed epsilon {hull.signed_epsilon:.3g}) but the linear-programming test "
            f"says {'no' if margin <= 0 else 'yes'} (margin {margin:.3g}): no answer"
        )


def _minkowski_with_zero(sets: FloatArray) -> FloatArray:
    """All sums ``sum_i s_i`` with ``s_i`` in ``{0} U sets[i]``, shape ((k+1)^nc, 6)."""
    acc = np.zeros((1, sets.shape[2]))
    for S in sets:
        S0 = np.vstack((np.zeros((1, S.shape[1])), S))
        acc = (acc[:, None, :] + S0[None, :, :]).reshape(-1, S.shape[1])
    return acc


# ---------------------------------------------------------------------------
# grasp quality
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class GraspQuality:
    """Force closure and Ferrari-Canny quality of a grasp.

    Attributes
    ----------
    force_closure : bool
        Origin strictly inside the GWS (L1 and Linf agree on this).
    epsilon_l1, epsilon_linf : float
        Radius of the largest origin-centred ball inside ``W_L1`` /
        ``W_Linf``: the disturbance wrench magnitude [N, torques divided by
        L] resisted in every direction per 1 N of total (L1) or per-contact
        (Linf) normal force, hence dimensionless; 0.0 without force closure.
        Always ``epsilon_linf >= epsilon_l1`` (``W_L1`` is a subset of
        ``W_Linf``).
    gws_volume_l1, gws_volume_linf : float
        6-D volume of ``W_L1`` / ``W_Linf`` (units N^6); 0.0 if the wrenches
        do not span R^6.  It is reported even without force closure.
    mu : float
        Friction coefficient used.
    n_edges : int
        Requested friction-cone edges ``m`` (one primitive wrench per contact
        is used when ``mu == 0``).
    char_length : float
        Torque scaling length ``L`` [m].
    n_contacts : int
        Number of contacts.
    epsilon_l1_signed, epsilon_linf_signed : float
        ``min`` over facets of the signed origin-to-facet distance: equal to
        the epsilon when positive, negative when the origin is outside the
        hull (a margin, not the Euclidean distance to the hull), 0.0 when the
        hull is degenerate.

    The L-infinity fields are NaN if :func:`analyse_grasp` was called with
    ``compute_linf=False``.
    """

    force_closure: bool
    epsilon_l1: float
    epsilon_linf: float
    gws_volume_l1: float
    gws_volume_linf: float
    mu: float
    n_edges: int
    char_length: float
    n_contacts: int
    epsilon_l1_signed: float
    epsilon_linf_signed: float

    def to_dict(self) -> dict[str, bool | int | float]:
        """Plain-Python (JSON-serialisable) dictionary of all fields."""
        return asdict(self)


def _linf_metrics(sets: FloatArray, l1: _HullMetrics, compute_linf) -> tuple[_HullMetrics, float]:
    """The L-infinity hull's metrics and epsilon (see :func:`analyse_grasp`'s ``compute_linf``)."""
    nc, k = sets.shape[:2]
    n_sum = (k + 1) ** nc
    skip_open = compute_linf == "if_closure" and not l1.origin_inside
    if not compute_linf or skip_open:
        return _HullMetrics(math.nan, math.nan, False), (0.0 if skip_open else math.nan)
    if n_sum > MAX_MINKOWSKI_POINTS:
        raise ValueError(
            f"L-infinity GWS of {nc} contacts with {k} primitive wrenches each needs "
            f"{k + 1}^{nc} = {n_sum} Minkowski-sum points (> {MAX_MINKOWSKI_POINTS}); "
            "use fewer contacts or cone edges m"
        )
    linf = _hull_metrics(_minkowski_with_zero(sets))
    return linf, linf.signed_epsilon if l1.origin_inside and linf.origin_inside else 0.0


def analyse_grasp(
    points: ArrayLike,
    normals: ArrayLike,
    center: ArrayLike,
    char_length: float,
    mu: float = 0.5,
    m: int = 8,
    *,
    compute_linf: bool = True,
) -> GraspQuality:
    """Force closure, epsilon quality and GWS volume of a grasp.

    Parameters
    ----------
    points, normals : array_like, shape (nc, 3)
        Contact points [m] and inward contact normals (INTO the object; normalised).
    center : array_like, shape (3,)
        Object reference point [m] (torque origin).
    char_length : float
        Characteristic object length ``L`` [m] dividing the torques.
    mu : float, default 0.5
        Coulomb friction coefficient, ``mu >= 0``.
    m : int, default 8
        Friction-cone edges per contact, 3 ... :data:`MAX_EDGES`.
    compute_linf : bool or "if_closure", default True, keyword-only
        If False, skip the L-infinity GWS (its fields are NaN and the size
        guard does not apply).  ``"if_closure"``: only when the L1 test finds
        force closure; otherwise ``epsilon_linf`` is 0.0, as it would be (no
        force closure), and the L-infinity volume and signed epsilon are NaN.
        The L-infinity hull dominates the cost: the 6-D hull of ``(m + 1)^nc``
        points (``m = 8``: 0.4 s for 3 contacts, 50 s for 5; L1: milliseconds).

    Returns
    -------
    GraspQuality
        With ``w_ij`` the primitive wrenches (:func:`contact_wrenches`),
        ``W_L1 = conv(U_ij w_ij)`` and
        ``W_Linf = (+)_i conv({0} U {w_ij}_j)`` (Ferrari & Canny 1992, with
        each contact's normal force in ``[0, 1]``):
        ``epsilon = max(0, min_facets(-offset))`` of the qhull hull and the
        volume of the 6-D hull.  Rank-deficient wrench sets (e.g.
        frictionless grasps with fewer than 7 contacts, two antipodal
        contacts) have no interior: no force closure, epsilons and volumes 0.

    Raises
    ------
    AnalysisError
        Where qhull cannot build a wrench hull, even with joggled input, or its
        verdict on force closure contradicts the linear-programming test
        (:func:`origin_interior_margin`): no answer, never a silent "no".
    ValueError
        On invalid input (shapes, NaN/inf, zero normal, ``mu < 0``,
        ``m`` outside 3 ... :data:`MAX_EDGES`, ``char_length <= 0``) or if the
        L-infinity Minkowski sum
        would have more than :data:`MAX_MINKOWSKI_POINTS` points
        (``(k + 1)^nc`` with ``k = m``, or ``k = 1`` if ``mu == 0``).
    """
    p, n = _contacts(points, normals)
    c, L, mu, m = _center(center), _char_length(char_length), _mu(mu), _n_edges(m)
    sets = _wrench_sets(p, n, c, L, mu, m)
    if compute_linf not in (True, False, "if_closure"):
        raise ValueError(f"compute_linf must be True, False or 'if_closure', got {compute_linf!r}")
    l1 = _hull_metrics(sets.reshape(-1, 6))
    _checked_closure(sets.reshape(-1, 6), l1)
    linf, eps_linf = _linf_metrics(sets, l1, compute_linf)
    nc = sets.shape[0]
    return GraspQuality(
        force_closure=l1.origin_inside,
        epsilon_l1=l1.signed_epsilon if l1.origin_inside else 0.0,
        epsilon_linf=eps_linf,
        gws_volume_l1=l1.volume,
        gws_volume_linf=linf.volume,
        mu=mu,
        n_edges=m,
        char_length=L,
        n_contacts=nc,
        epsilon_l1_signed=l1.signed_epsilon,
        epsilon_linf_signed=linf.signed_epsilon,
    )
