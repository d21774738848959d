"""A mesh's signed distance: exact (coal + trimesh) and smooth (a cubic B-spline on a grid).

* :func:`true_signed_distance`: phi(y) of the mesh itself [m], negative inside:
  the distance to the nearest triangle (coal's BVH, exact to its GJK tolerance
  1e-10 m) with the sign of trimesh's inside test (ray parity).
* :class:`SmoothDistance`: phi sampled on a regular grid of spacing h around the
  mesh (the bounding box grown by a margin) and interpolated by a tensor cubic
  B-spline (C2, exact derivatives for IPOPT).  The coefficients are scipy's
  prefilter of the samples (``ndimage.spline_filter``: the spline interpolates
  the samples); the spline is CasADi's ``Function.bspline`` on knots h apart,
  wrapped so that SX expressions call it (``never_inline``).  The valid box [lo, hi]
  lies :data:`GRID_PAD` nodes inside the sampled grid (the prefilter's mirror boundary
  bends the spline's slope near the grid's edge: by about 25 % one node in).  Outside
  it, phi(y) = B(c) + |y - c|, c = clamp(y) (the norm unsmoothed, 0 inside the box):
  continuous, growing as the distance does, so a start far from the object still
  sees it, and with a slope of 1 across the box's faces, where B's is about 1 too: no
  point just outside the box has a smaller residual |phi grad phi| than its
  neighbours inside (a smoothed sqrt(|y - c|^2 + eps^2) - eps, whose slope is 0 at the
  faces, made that a local minimum of J1 that held digits 25-28 mm from a mesh
  object).
* :func:`fit_error`: |B| at the mesh's vertices and at points sampled on its
  faces, i.e. the smooth surface's distance to the true one: RMS and max [m].

The fit error of a faceted mesh is bounded below by its facets' sagitta (the
spline rounds their edges) and grows at sharp edges (the distance has a kink
there): a fine, smooth mesh fits to micrometres at h = 2 mm (docs/objects.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import coal
import numpy as np
import trimesh
from scipy import ndimage
from scipy.spatial import cKDTree

#: the grid's default spacing: the mesh's smallest side / this, within SPACING_RANGE
SPACING_DIVISOR = 30.0
SPACING_RANGE = (0.0005, 0.004)
#: at most this many grid points (the spacing grows until the grid fits)
MAX_GRID_POINTS = 400_000
#: the grid extends this many spacings (at least MIN_MARGIN) beyond the mesh
MARGIN_SPACINGS = 8
MIN_MARGIN = 0.025
#: grid nodes sampled beyond the valid box on each side (the prefilter's mirror boundary
#: bends the spline's slope near the grid's edge, by ~25 % one node in and 0.27 times
#: less per node further in: ~0.5 % here)
GRID_PAD = 4


def bvh_of(mesh: trimesh.Trimesh) -> coal.BVHModelOBBRSS:
    """The mesh as coal's BVH (the true mesh of the checks)."""
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(mesh.faces), len(mesh.vertices))
    bvh.addVertices(np.asarray(mesh.vertices, dtype=float))
    bvh.addTriangles(np.asarray(mesh.faces, dtype=np.int64))
    bvh.endModel()
    return bvh


def unsigned_distance(bvh, points: np.ndarray) -> np.ndarray:
    """Distance [m] of each point (mesh frame) to the nearest triangle."""
    req = coal.DistanceRequest()
    req.gjk_tolerance = 1e-10
    res = coal.DistanceResult()
    point, eye, identity = coal.Sphere(0.0), np.eye(3), coal.Transform3s()
    out = np.empty(len(points))
    for k, y in enumerate(np.asarray(points, dtype=float)):
        res.clear()
        out[k] = coal.distance(point, coal.Transform3s(eye, y), bvh, identity, req, res)
    return np.abs(out)


def true_signed_distance(mesh, bvh, points: np.ndarray) -> np.ndarray:
    """phi of the mesh at each point (mesh frame) [m], negative inside."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    d = unsigned_distance(bvh, points)
    return np.where(mesh.contains(points), -d, d)


def grid_signed_distance(mesh, bvh, points: np.ndarray, band: float) -> np.ndarray:
    """phi at grid points [m]: exact within ``band`` of the surface, elsewhere the distance to
    dense surface samples (spacing ~band / 8: off by < 1e-5 m at the band's edge, where the
    spline's coefficients near the surface no longer feel it: the prefilter's weights
    decay by 0.27 per node)."""
    n = int(np.clip(mesh.area / (band / 8) ** 2, 2000, 200_000))
    samples, _ = trimesh.sample.sample_surface_even(mesh, n, seed=0)
    d, _ = cKDTree(np.r_[mesh.vertices, samples]).query(points)
    near = d < band
    d[near] = unsigned_distance(bvh, points[near])
    return np.where(mesh.contains(points), -d, d)


def default_spacing(mesh: trimesh.Trimesh) -> float:
    """The grid spacing [m]: the smallest side / 30 within [0.5, 4] mm, grown to fit the grid."""
    lo, hi = SPACING_RANGE
    h = float(np.clip(np.min(mesh.extents) / SPACING_DIVISOR, lo, hi))
    while grid_points(mesh.extents, h) > MAX_GRID_POINTS:
        h *= 1.1
    return h


def margin_of(h: float) -> float:
    return max(MARGIN_SPACINGS * h, MIN_MARGIN)


def grid_points(extents, h: float) -> float:
    """The nodes of spacing ``h`` that :data:`MAX_GRID_POINTS` counts around a mesh of these
    sides: the valid box and two nodes beyond it on each side (the padding's further
    ``GRID_PAD - 2`` rows are not counted: they keep the spacings of the grids before
    the padding grew)."""
    return float(np.prod((np.asarray(extents) + 2 * margin_of(h)) / h + 5))


@dataclass(frozen=True, eq=False)
class SmoothDistance:
    """The B-spline of the module docstring: ``phi(y)`` for CasADi expressions (mesh frame)."""

    spacing: float
    lower: np.ndarray  # the valid box [m]
    upper: np.ndarray
    function: ca.Function  # y (3) -> B(y), valid on [lower, upper]
    shape: tuple
    _pair: ca.Function | None = None

    @classmethod
    def fit(cls, mesh, bvh, spacing: float) -> SmoothDistance:
        h = float(spacing)
        m = margin_of(h) + GRID_PAD * h  # the outer GRID_PAD node rows pad the prefilter
        lo, hi = mesh.bounds[0] - m, mesh.bounds[1] + m
        axes = [np.arange(lo[i], hi[i] + 0.5 * h, h) for i in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        values = grid_signed_distance(mesh, bvh, grid, 8 * h).reshape([len(a) for a in axes])
        coeffs = ndimage.spline_filter(values, order=3, mode="mirror")
        knots = [np.r_[a[0] - 2 * h, a[0] - h, a, a[-1] + h, a[-1] + 2 * h] for a in axes]
        spline = ca.Function.bspline("phi_grid", knots, coeffs.ravel(order="F"), [3, 3, 3], 1, {})
        y = ca.MX.sym("y", 3)
        wrapped = ca.Function("phi_mesh", [y], [spline(y)], {"never_inline": True})
        lower = np.array([a[GRID_PAD] for a in axes])
        upper = np.array([a[-1 - GRID_PAD] for a in axes])
        return cls(h, lower, upper, wrapped, values.shape)

    def phi(self, y):
        """phi(y) [m] (mesh frame), a CasADi expression (or DM for numbers)."""
        c = ca.fmin(ca.fmax(y, self.lower), self.upper)
        e = y - c
        ee = ca.dot(e, e)
        return self.function(c) + ca.if_else(ee > 0, ca.sqrt(ee), 0)

    def phi_and_gradient(self, y) -> tuple:
        """(phi(y), grad phi(y)) for an expression (or numbers) y (mesh frame)."""
        if self._pair is None:
            ys = ca.SX.sym("y", 3)
            phi = self.phi(ys)
            object.__setattr__(
                self, "_pair", ca.Function("phi_grad", [ys], [phi, ca.gradient(phi, ys)])
            )
        return self._pair(y)

    def evaluate(self, points: np.ndarray) -> np.ndarray:
        """phi at many points (mesh frame, inside the grid) [m]."""
        pts = np.clip(np.atleast_2d(points), self.lower, self.upper)
        return np.array(self.function.map(len(pts))(pts.T)).ravel()


def fit_error(mesh, smooth: SmoothDistance, samples: int = 4000, seed: int = 0) -> dict:
    """|phi_smooth| on the true surface: vertices and ``samples`` face points; RMS, max [m]."""
    points, _ = trimesh.sample.sample_surface(mesh, samples, seed=seed)
    err = np.abs(smooth.evaluate(np.r_[mesh.vertices, points]))
    return {"rms": float(np.sqrt(np.mean(err**2))), "max": float(err.max()), "points": len(err)}


__all__ = ["GRID_PAD", "SmoothDistance", "bvh_of", "default_spacing", "fit_error", "grid_points",
           "true_signed_distance"]  # fmt: skip
