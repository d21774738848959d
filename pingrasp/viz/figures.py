"""Static figures of grasp postures (PNG, matplotlib's Agg: no display, no browser).

:func:`grasp_figure` draws the final posture q_N of one or more results, as the
paper's Figures 3-5 do: each link's collision cylinder as a shaded tube (the
palm as its box), the object (semi-transparent), and the contact points as
black dots.  Each result is a row; each view (elevation, azimuth in degrees,
as matplotlib's ``view_init``) a panel.  Axes are scaled equally (metres).

All the faces of a panel (hand and object) are one collection of quads, so that
matplotlib's painter's algorithm orders them face by face; shading is
Lambertian with a light that follows the view.  The same input gives the same
file.

The time histories of a reach (issue 18), from plain arrays (time grid, joint
values; :mod:`pingrasp.analysis.reach`): :func:`joint_history_figure` (joint angles,
velocities or torques, one panel per digit, a named line per joint, degrees),
:func:`wrist_speed_figure` (the wrist's speed against the minimum-jerk profile of
the same reach) and :func:`reach_figures` (all of them for a hand's trajectory).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import PingraspError
from ..result import GraspResult, atomic_write
from .html import CONTACT_COLOR, HAND_COLOR, OBJECT_COLOR
from .inputs import drawable_object, hands_for, result_list

#: Default viewpoints: (name, elevation [deg], azimuth [deg]).
DEFAULT_VIEWS = (("front", -15.0, 60.0), ("side", 10.0, -20.0))
#: Opacity of the object's faces.
OBJECT_ALPHA: float = 0.35
#: Faces around a tube, and the sphere's latitude / longitude counts.
#: a mesh drawn with more triangles is simplified (matplotlib is slow)
MAX_TRIANGLES = 4000
TUBE_SIDES = 28
SPHERE_GRID = (18, 32)
PANEL_INCHES = 4.2
DPI = 110


def grasp_figure(
    result_or_results: GraspResult | Sequence[GraspResult],
    path: str | Path,
    *,
    hand=None,
    views: Sequence[tuple[str, float, float]] = DEFAULT_VIEWS,
    dpi: int = DPI,
) -> Path:
    """Write a PNG of the final grasp posture(s) from each of ``views``; returns the path.

    ``hand``: a loaded :class:`~pingrasp.hand.Hand` for every result, or None to
    load each result's ``urdf``.  ``views``: (name, elevation, azimuth) in degrees.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    results = result_list(result_or_results)
    views = _check_views(views)
    hands = hands_for(results, hand)
    rows = len(results)
    fig = Figure(figsize=(PANEL_INCHES * len(views), (0.8 * PANEL_INCHES + 0.6) * rows), dpi=dpi)
    FigureCanvasAgg(fig)
    subfigs = np.atleast_1d(fig.subfigures(rows, 1))
    for sub, r, h in zip(subfigs, results, hands, strict=True):
        faces = posture_faces(r, h)
        sub.suptitle(figure_title(r), fontsize=9)
        sub.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.83, wspace=0.0)
        for j, (name, elev, azim) in enumerate(views):
            ax = sub.add_subplot(1, len(views), j + 1, projection="3d")
            _draw_panel(ax, faces, r, elev, azim)
            ax.set_title(f"{name} (elev {elev:g}, azim {azim:g})", fontsize=8)
    path = Path(path)
    with atomic_write(path, binary=True) as fh:
        fig.savefig(fh, format="png", dpi=dpi, metadata={"Software": None})
    return path


def figure_title(r: GraspResult) -> str:
    """Grasp name, model, objective and the values of J, J1 (paper Eq. 4), J2 (Eq. 5)."""
    name = (r.info or {}).get("scenario", {}).get("name") or str(r.object.get("type", "grasp"))
    model = r.model_label()
    state = "" if r.converged else "  (not converged)"
    return (
        f"{name}: {model}, objective {r.objective.upper()}{state}\n"
        f"J = {r.J:.3g},  J1 = {r.J1:.3g} m²,  J2 = {r.J2:.3g}"
    )


# -- geometry as faces -------------------------------------------------------------------
class PostureFaces:
    """Polygons of a posture (world frame, metres) with their base colours and opacities."""

    def __init__(self):
        self.polys: list[np.ndarray] = []
        self.colours: list[tuple[float, float, float]] = []
        self.alphas: list[float] = []
        self.edge: list[bool] = []

    def add(self, polys, colour, alpha: float = 1.0, edge: bool = False) -> None:
        for p in polys:
            self.polys.append(np.asarray(p, dtype=float))
            self.colours.append(tuple(float(c) for c in colour[:3]))
            self.alphas.append(float(alpha))
            self.edge.append(edge)

    def points(self) -> np.ndarray:
        return np.vstack(self.polys) if self.polys else np.zeros((1, 3))


def posture_faces(r: GraspResult, hand) -> PostureFaces:
    """The collision geometry of ``hand`` at ``r.q_final`` and the object, as polygons."""
    model, cmodel = hand.model, hand.collision_model
    q = np.asarray(r.q_final, dtype=float).ravel()
    if q.shape != (model.nq,):
        raise PingraspError(
            f"q_final has {q.size} coordinates, the hand {hand.urdf_path} has nq = {model.nq}"
        )
    data = model.createData()
    gdata = pin.GeometryData(cmodel)
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, cmodel, gdata)
    colours = _link_colours(hand)
    out = PostureFaces()
    for i, go in enumerate(cmodel.geometryObjects):
        M = gdata.oMg[i].homogeneous
        polys = shape_polygons(go.geometry, M, go.name)
        out.add(polys, colours.get(go.parentFrame, HAND_COLOR))
    obj = drawable_object(r.object, figure_title(r).splitlines()[0])
    if obj is not None:
        try:
            shape = obj.coal_shape()
        except NotImplementedError:
            shape = None
        if shape is None:
            warnings.warn(f"the {obj.kind} has no coal shape; not drawn", stacklevel=2)
        else:
            M = np.eye(4)
            M[:3, :3], M[:3, 3] = obj.rotation, obj.position
            out.add(shape_polygons(shape, M, obj.kind), OBJECT_COLOR, OBJECT_ALPHA, edge=True)
    return out


def _link_colours(hand) -> dict[int, tuple]:
    """A frame's colour: its URDF visual material where it has one."""
    out = {}
    for go in hand.visual_model.geometryObjects:
        if getattr(go, "overrideMaterial", False) and go.parentFrame not in out:
            out[go.parentFrame] = tuple(np.asarray(go.meshColor, dtype=float)[:3])
    return out


def shape_polygons(geom, M: np.ndarray, name: str = "") -> list[np.ndarray]:
    """Polygons (world frame) of a coal shape placed at ``M`` (4x4); axis = local z."""
    import coal

    if isinstance(geom, coal.Box):
        local = _box(np.asarray(geom.halfSide, dtype=float))
    elif isinstance(geom, coal.Sphere):
        local = _ellipsoid(np.full(3, float(geom.radius)))
    elif isinstance(geom, coal.Ellipsoid):
        local = _ellipsoid(np.asarray(geom.radii, dtype=float))
    elif isinstance(geom, coal.Capsule):
        r, h = float(geom.radius), float(geom.halfLength)
        local = _tube(r, h)
        for sign in (1.0, -1.0):
            local += [p + [0.0, 0.0, sign * h] for p in _ellipsoid(np.full(3, r))]
    elif isinstance(geom, coal.Cylinder):
        local = _tube(float(geom.radius), float(geom.halfLength), caps=True)
    elif isinstance(geom, coal.Cone):
        local = _tube(float(geom.radius), float(geom.halfLength), caps=True, top=0.0)
    elif (triangles := mesh_triangles(geom)) is not None:  # a mesh object, a convex hull
        local = list(triangles[:, [0, 1, 2, 2]])  # quads with a repeated vertex
    else:
        warnings.warn(f"geometry {name!r}: cannot draw a {type(geom).__name__}; skipped",
                      stacklevel=3)  # fmt: skip
        return []
    R, t = M[:3, :3], M[:3, 3]
    return [p @ R.T + t for p in local]


def mesh_triangles(geom, most: int = MAX_TRIANGLES) -> np.ndarray | None:
    """(k, 3, 3) triangles of a coal BVH or convex shape (local frame); None for other shapes.

    Over ``most`` triangles, the mesh is drawn simplified by vertex clustering (vertices
    snapped to cells of a side that brings it under ``most``, faces that collapse dropped).
    """
    try:
        if hasattr(geom, "tri_indices"):
            verts = np.asarray(geom.vertices(), dtype=float).reshape(-1, 3)
            idx = [geom.tri_indices(i) for i in range(geom.num_tris)]
        else:
            verts = np.asarray(geom.points(), dtype=float).reshape(-1, 3)
            idx = [geom.polygons(i) for i in range(geom.num_polygons)]
        faces = np.array([[int(t[0]), int(t[1]), int(t[2])] for t in idx]).reshape(-1, 3)
    except (AttributeError, TypeError, RuntimeError, IndexError):
        return None
    extent = float(np.ptp(verts, axis=0).max()) if len(verts) else 0.0
    cells = 80
    while len(faces) > most and cells > 4:
        cell = extent / cells
        _, inverse = np.unique(np.floor(verts / cell), axis=0, return_inverse=True)
        inverse = inverse.ravel()
        centres = np.zeros((inverse.max() + 1, 3))
        np.add.at(centres, inverse, verts)
        centres /= np.bincount(inverse)[:, None]
        f = inverse[faces]
        keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
        verts, faces, cells = centres, f[keep], int(cells * 0.8)
    return verts[faces] if len(faces) else None


def _tube(r: float, h: float, caps: bool = True, top: float | None = None) -> list[np.ndarray]:
    a = np.linspace(0.0, 2 * np.pi, TUBE_SIDES + 1)
    c, s = np.cos(a), np.sin(a)
    rt = r if top is None else top
    polys = [
        np.array([[r * c[i], r * s[i], -h], [r * c[i + 1], r * s[i + 1], -h],
                  [rt * c[i + 1], rt * s[i + 1], h], [rt * c[i], rt * s[i], h]])
        for i in range(TUBE_SIDES)
    ]  # fmt: skip
    if caps:  # fans of quads with a repeated vertex: every polygon has 4 vertices
        for z, rr in ((-h, r), (h, rt)):
            if rr > 0:
                polys += [
                    np.array([[0.0, 0.0, z], [rr * c[i], rr * s[i], z],
                              [rr * c[i + 1], rr * s[i + 1], z], [rr * c[i + 1], rr * s[i + 1], z]])
                    for i in range(TUBE_SIDES)
                ]  # fmt: skip
    return polys


def _box(h: np.ndarray) -> list[np.ndarray]:
    x, y, z = h
    v = np.array([[sx * x, sy * y, sz * z] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    faces = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    return [v[list(f)] for f in faces]


def _ellipsoid(radii: np.ndarray) -> list[np.ndarray]:
    n_lat, n_lon = SPHERE_GRID
    th = np.linspace(0.0, np.pi, n_lat + 1)
    ph = np.linspace(0.0, 2 * np.pi, n_lon + 1)

    def pt(i, j):
        return radii * [np.sin(th[i]) * np.cos(ph[j]), np.sin(th[i]) * np.sin(ph[j]), np.cos(th[i])]

    return [
        np.array([pt(i, j), pt(i, j + 1), pt(i + 1, j + 1), pt(i + 1, j)])
        for i in range(n_lat)
        for j in range(n_lon)
    ]


# -- drawing ---------------------------------------------------------------------------
def _draw_panel(ax, faces: PostureFaces, r: GraspResult, elev: float, azim: float) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    view = _view_vector(elev, azim)
    light = view + 0.6 * np.array([0.0, 0.0, 1.0]) + 0.3 * np.cross([0.0, 0.0, 1.0], view)
    light /= np.linalg.norm(light)
    fc, ec = [], []
    for p, base, alpha, edge in zip(faces.polys, faces.colours, faces.alphas, faces.edge,
                                    strict=True):  # fmt: skip
        n = _normal(p)
        k = 0.45 + 0.55 * abs(float(n @ light))
        rgb = np.clip(np.asarray(base) * k, 0.0, 1.0)
        fc.append((*rgb, alpha))
        ec.append((*(0.7 * np.asarray(base)), 0.25) if edge else (*rgb, alpha))
    coll = Poly3DCollection(faces.polys, facecolors=fc, edgecolors=ec, linewidths=0.3)
    coll.set_zsort("average")
    # every polygon is a quad: matplotlib pads polygons of mixed vertex counts with
    # uninitialised values, which made its autoscaling fail now and then
    ax.add_collection3d(coll, autolim=False)
    pts = faces.points()
    contacts = np.asarray(r.contact_points, dtype=float).reshape(-1, 3)
    if len(contacts):
        pts = np.vstack([pts, contacts])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * 1.04 + 1e-4
    ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
    ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
    ax.set_zlim(mid[2] - half[2], mid[2] + half[2])
    ax.set_box_aspect(tuple(2 * half), zoom=1.15)
    ax.view_init(elev=elev, azim=azim)
    ax.computed_zorder = False  # the dots stay on top, as the paper's (•)
    coll.set_zorder(1)
    if len(contacts):
        ax.scatter(*contacts.T, s=22, c=[CONTACT_COLOR], depthshade=False, zorder=5,
                   edgecolors="white", linewidths=0.6)  # fmt: skip
    ax.set_axis_off()


def _view_vector(elev: float, azim: float) -> np.ndarray:
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _normal(p: np.ndarray) -> np.ndarray:
    n = np.cross(p[1] - p[0], p[2] - p[0])
    if np.linalg.norm(n) < 1e-15 and len(p) > 3:
        n = np.cross(p[2] - p[0], p[3] - p[0])
    nn = np.linalg.norm(n)
    return n / nn if nn > 0 else np.zeros(3)


def _check_views(views) -> list[tuple[str, float, float]]:
    out = []
    try:
        for name, elev, azim in views:
            out.append((str(name), float(elev), float(azim)))
    except (TypeError, ValueError):
        raise PingraspError(
            f"views must be (name, elevation, azimuth) triples in degrees, got {views!r}"
        ) from None
    if not out:
        raise PingraspError("views: at least one (name, elevation, azimuth) is needed")
    return out


# -- time histories of a reach (issue 18) ---------------------------------------------------
#: the inches of one panel of a time-history figure (width, height)
HISTORY_PANEL = (4.0, 2.6)


def _save(fig, path, dpi: int) -> Path:
    path = Path(path)
    with atomic_write(path, binary=True) as fh:
        fig.savefig(fh, format="png", dpi=dpi, metadata={"Software": None})
    return path


def _history_figure(panels: int, dpi: int):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    cols = min(panels, 3)
    rows = -(-panels // cols)
    fig = Figure(figsize=(HISTORY_PANEL[0] * cols, HISTORY_PANEL[1] * rows + 0.5), dpi=dpi)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True).ravel()
    for ax in axes[panels:]:
        ax.set_visible(False)
    return fig, axes[:panels]


def _check_groups(groups, names: Sequence[str], columns: int) -> dict[str, list[int]]:
    if groups is None:
        return {"joints": list(range(columns))}
    out = {}
    for title, cols in dict(groups).items():
        cols = [int(c) for c in cols]
        bad = [c for c in cols if not 0 <= c < columns]
        if bad or not cols:
            raise PingraspError(
                f"joint group {title!r}: columns {bad or cols} not in 0 ... {columns - 1}"
            )
        out[str(title)] = cols
    return out


def joint_history_figure(
    t,
    values,
    joint_names: Sequence[str],
    path: str | Path,
    *,
    quantity: str = "angle",
    groups: dict[str, Sequence[int]] | None = None,
    title: str = "",
    dpi: int = DPI,
) -> Path:
    """Write :func:`joint_history_plot` as a PNG at ``path``; returns the path."""
    fig = joint_history_plot(
        t, values, joint_names, quantity=quantity, groups=groups, title=title, dpi=dpi
    )
    return _save(fig, path, dpi)


def joint_history_plot(
    t,
    values,
    joint_names: Sequence[str],
    *,
    quantity: str = "angle",
    groups: dict[str, Sequence[int]] | None = None,
    title: str = "",
    dpi: int = DPI,
):
    """A figure of joint time histories, one panel per group (digit), a line per joint.

    ``t`` [s] (n,); ``values`` (n, n_joints) in SI units: angles [rad] and
    velocities [rad/s] are drawn in degrees (``quantity`` "angle", "velocity"),
    torques [N m] in N mm ("torque"); ``joint_names`` label the lines; ``groups``:
    panel title -> column indices (:func:`pingrasp.analysis.reach.joint_groups`),
    default one panel of every joint.
    """
    from ..analysis.reach import check_series, check_time

    units = {
        "angle": (np.degrees(1.0), "angle [deg]"),
        "velocity": (np.degrees(1.0), "velocity [deg/s]"),
        "torque": (1e3, "torque [N mm]"),
    }
    if quantity not in units:
        raise PingraspError(f"quantity must be one of {sorted(units)}, got {quantity!r}")
    t = check_time(t)
    values = check_series(t, values, f"joint {quantity}s", len(joint_names))
    scale, label = units[quantity]
    groups = _check_groups(groups, joint_names, values.shape[1])
    fig, axes = _history_figure(len(groups), dpi)
    for ax, (name, cols) in zip(axes, groups.items(), strict=True):
        for c in cols:
            ax.plot(t, values[:, c] * scale, label=joint_names[c], linewidth=1.4)
        ax.set_title(name, fontsize=10)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, linewidth=0.3)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=6, loc="best", framealpha=0.7)
    for ax in axes[-min(3, len(axes)) :]:
        ax.set_xlabel("time [s]", fontsize=8)
        ax.xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(title or f"joint {quantity}s", fontsize=11)
    fig.tight_layout()
    return fig


def wrist_speed_figure(
    t, speed, comparison, path: str | Path, *, title: str = "", dpi: int = DPI
) -> Path:
    """Write :func:`wrist_speed_plot` as a PNG at ``path``; returns the path."""
    return _save(wrist_speed_plot(t, speed, comparison, title=title, dpi=dpi), path, dpi)


def wrist_speed_plot(t, speed, comparison, *, title: str = "", dpi: int = DPI):
    """A figure of the wrist speed [m/s] against the minimum-jerk profile of the reach.

    ``comparison``: the :class:`~pingrasp.analysis.reach.MinimumJerkComparison` of
    ``speed``, whose distance and duration give the minimum-jerk profile; its
    numbers are printed on the panel.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ..analysis.reach import check_series, check_time

    t = check_time(t)
    speed = check_series(t, speed, "wrist speed", 1)[:, 0]
    c = comparison
    fine = np.linspace(t[0], t[-1], 201)
    s = (fine - t[0]) / c.duration
    mj = c.distance / c.duration * (30 * s**2 - 60 * s**3 + 30 * s**4)
    fig = Figure(figsize=(6.4, 4.4), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(t, speed * 1e3, "o-", color="C0", markersize=3, label="wrist (palm origin)")
    ax.plot(fine, mj * 1e3, "--", color="C3", label="minimum jerk (Flash & Hogan 1985)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("speed [mm/s]")
    ax.grid(True, linewidth=0.3)
    ax.set_ylim(0.0, 1.3 * max(float(speed.max()), c.minimum_jerk_peak_speed) * 1e3)
    ax.legend(fontsize=8, loc="upper center", ncols=2, frameon=False)
    peak = "flat (no peak)" if c.peak_time_ratio is None else f"{c.peak_time_ratio:.2f}"
    fig.text(
        0.5, 0.01,
        f"distance {c.distance * 1e3:.1f} mm in {c.duration:g} s, path / distance "
        f"{c.path_ratio:.3f}; normalised RMS difference {c.nrmse:.3f}\n"
        f"peak time / minimum-jerk's: {peak}; peak speed / minimum-jerk's: "
        f"{c.peak_speed_ratio:.2f}",
        ha="center", va="bottom", fontsize=8,
    )  # fmt: skip
    ax.set_title(title or "wrist speed", fontsize=10)
    fig.tight_layout(rect=(0.0, 0.09, 1.0, 1.0))
    return fig


def reach_figures(
    hand, t, q, folder: str | Path, *, v=None, tau=None, prefix: str = "reach",
    title: str = "", dpi: int = DPI,
) -> tuple[dict[str, Path], object]:  # fmt: skip
    """Every figure of a reach of ``hand``: ``{prefix}_{angles,velocities,torques,wrist}.png``.

    ``t`` [s] (n,); ``q`` (n, nq) configurations; ``v`` (n, nv) velocities (default:
    finite differences of the joint angles and wrist positions); ``tau`` (n, n_joints)
    joint torques [N m], or (n, nv) with the wrist's six first (the torques figure only
    when given).  Returns the paths by kind and the wrist's
    :class:`~pingrasp.analysis.reach.MinimumJerkComparison`.
    """
    from ..analysis import reach

    t = reach.check_time(t)
    joints = reach.joint_trajectory(hand, q)
    names, groups = list(hand.joint_names), reach.joint_groups(hand)
    n = hand.n_joints
    rates = reach.rates(t, joints, "joint angles") if v is None else None
    if v is not None:
        rates = reach.check_series(t, v, "v", hand.model.nv)[:, 6:]
    folder = Path(folder)
    head = f"{title}: " if title else ""
    paths = {
        "angles": joint_history_figure(t, joints, names, folder / f"{prefix}_angles.png",
                                       groups=groups, title=f"{head}joint angles", dpi=dpi),
        "velocities": joint_history_figure(
            t, rates, names, folder / f"{prefix}_velocities.png", quantity="velocity",
            groups=groups, title=f"{head}joint velocities"
            + (" (finite differences)" if v is None else ""), dpi=dpi),
    }  # fmt: skip
    if tau is not None:
        tau = np.asarray(tau, dtype=float)
        if tau.ndim == 2 and tau.shape[1] == n + 6:
            tau = tau[:, 6:]
        paths["torques"] = joint_history_figure(
            t, tau, names, folder / f"{prefix}_torques.png", quantity="torque",
            groups=groups, title=f"{head}joint torques", dpi=dpi)  # fmt: skip
    comparison = reach.wrist_comparison(t, q, v)
    paths["wrist"] = wrist_speed_figure(
        t, reach.wrist_speed(t, q, v), comparison, folder / f"{prefix}_wrist.png",
        title=f"{head}wrist speed against minimum jerk", dpi=dpi)  # fmt: skip
    return paths, comparison


__all__ = [
    "DEFAULT_VIEWS",
    "OBJECT_ALPHA",
    "figure_title",
    "grasp_figure",
    "joint_history_figure",
    "joint_history_plot",
    "posture_faces",
    "reach_figures",
    "wrist_speed_figure",
    "wrist_speed_plot",
]
