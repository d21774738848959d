"""Meshcat scenes of grasps, exported as one standalone HTML file.

The scene holds, for each :class:`~pingrasp.result.GraspResult`, the hand drawn
from its URDF *visual* geometry (with the URDF's colours), the object
(semi-transparent, :data:`OBJECT_COLOR`), the contact points (small spheres),
the outward finger normals n_i and the object directions -d_i of J2 (paper
Eq. (5): from the contact point towards the object's centre, or towards its
axis for a cylinder) as short arrows, and the reaching phase as a meshcat
animation over the N + 1 time nodes (the "Animations" folder of the meshcat
controls plays it and scrubs through it).  A result that carries the report of the
MuJoCo hold test (``result.simulation``, :func:`pingrasp.sim.simulate`) is replayed
further: after the reach, the squeeze and then each push, the object animated too
(each push starts again from the squeezed state, so the object jumps back), all
clips at one frame rate, :data:`SIM_FPS` (the reach resampled, the recording
decimated).

How the file is made: no meshcat server is started.  The scene is a list of
meshcat commands (``SetObject``, ``SetTransform``, ``SetProperty``,
``SetAnimation``), lowered and msgpack-packed exactly as
``meshcat.Visualizer`` sends them to its zmq server; the page embeds meshcat's
viewer bundle (``meshcat/viewer/dist/main.min.js``) and replays the packed
commands, in order, when it loads, which is what meshcat's own
``static_html()`` does.  The page therefore opens offline, from a file, in any
browser with WebGL; building it needs neither a display nor a network.

Scene layout (paths in the meshcat tree)::

    /pingrasp                      translation that centres the scene on the origin
    /pingrasp/<label>              result i, offset by -i * ``spacing`` along x
    /pingrasp/<label>/hand/<geom>  a visual geometry object, animated
    /pingrasp/<label>/object       the object
    /pingrasp/<label>/contacts/cN  contact point N
    /pingrasp/<label>/normals/cN   finger normal n_N
    /pingrasp/<label>/directions/cN  object direction -d_N / |d_N|

The whole scene is translated so that its centre is at the origin, because
the meshcat camera orbits the origin; the camera is placed so that the final
grasps fill the view.  Units: metres.
"""

from __future__ import annotations

import base64
import html
import re
import uuid
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import PingraspError
from ..result import GraspResult, atomic_write_text
from .inputs import drawable_object, hands_for, result_label, result_list

# -- colours (RGB in [0, 1]) ---------------------------------------------------------------
#: Hand geometry whose URDF visual gives no material; the built-in hand's "skin".
HAND_COLOR: tuple[float, float, float] = (0.93, 0.75, 0.62)
#: The object to grasp: a saturated blue, far in hue from the hand's skin tones.
OBJECT_COLOR: tuple[float, float, float] = (0.10, 0.38, 0.92)
#: Opacity of the object, so that the fingers touching it stay visible.
OBJECT_OPACITY: float = 0.5
#: Contact points (the paper's black dots).
CONTACT_COLOR: tuple[float, float, float] = (0.05, 0.05, 0.05)
#: Outward finger normals n_i (paper Eq. (5)).
NORMAL_COLOR: tuple[float, float, float] = (0.85, 0.08, 0.08)
#: Object directions -d_i, from the contact point towards the centre (axis).
DIRECTION_COLOR: tuple[float, float, float] = (0.05, 0.62, 0.20)
#: Background gradient (top, bottom): neutral, so that no hue is mistaken for a body.
BACKGROUND_COLORS = ((1.0, 1.0, 1.0), (0.80, 0.80, 0.82))

#: Segments of a sphere around and from pole to pole.
SPHERE_SEGMENTS = (48, 32)
#: Duration of one playback of the reaching phase [s].
REACH_SECONDS: float = 2.0
#: Frame rate [Hz] of the animation of a simulated result (the reach and the hold test),
#: as close as the recording allows (its rate divided by a whole number).
SIM_FPS: float = 25.0
#: Vertical field of view of the camera [deg] (meshcat's default, 75, distorts close-ups);
#: the aspect ratio assumed when fitting the scene into the view.
CAMERA_FOV_DEG: float = 35.0
CAMERA_ASPECT: float = 4.0 / 3.0
#: Direction from the scene centre towards the camera (world frame, z up).
CAMERA_DIRECTION = (0.5, 1.0, -0.25)  # from +y, a little +x and below (z is up)

_UUID_NS = uuid.UUID("6d1f8a2e-58c4-4c1b-9d0e-7a3b4c5d6e7f")


# -- public API -------------------------------------------------------------------------
def export_html(
    results: GraspResult | Sequence[GraspResult],
    path: str | Path,
    *,
    hand=None,
    spacing: float | None = None,
    animate: bool = True,
    labels: Sequence[str] | None = None,
) -> Path:
    """Write the meshcat scene of one or more grasps as a standalone HTML file.

    ``results``: a GraspResult or a list of them, shown side by side along -x (left
    to right in the default view), ``spacing`` [m] apart (default: from the size of the
    hands and objects).
    ``hand``: a loaded :class:`~pingrasp.hand.Hand` used for every result, or
    None to load each result's ``urdf``.  ``animate``: add the reaching phase
    as a meshcat animation (Open Controls > Animations: play, or drag the time slider;
    the page opens on the final grasps).
    ``labels``: names of the results in the meshcat tree (default: scenario
    name, model and objective).  Returns the path written.
    """
    commands, scenes = _build(results, hand, spacing, animate, labels)
    title = "pingrasp: " + ", ".join(s.label for s in scenes)
    legend = [line for s in scenes for line in s.legend()]
    text = static_html(commands, title=title, legend=legend)
    path = Path(path)
    atomic_write_text(path, text)
    return path


def scene_commands(
    results: GraspResult | Sequence[GraspResult],
    *,
    hand=None,
    spacing: float | None = None,
    animate: bool = True,
    labels: Sequence[str] | None = None,
) -> list[dict]:
    """The scene as lowered meshcat commands (dicts, as meshcat would send them), in order.

    Same arguments as :func:`export_html`; :func:`static_html` makes the page of them.
    """
    return _build(results, hand, spacing, animate, labels)[0]


def _build(results, hand, spacing, animate, labels) -> tuple[list[dict], list[_ResultScene]]:
    results = result_list(results)
    if labels is not None and len(labels) != len(results):
        raise PingraspError(f"got {len(labels)} labels for {len(results)} results")
    labels = _unique_labels(
        list(labels) if labels is not None else [result_label(r) for r in results]
    )
    hands = hands_for(results, hand)
    scenes = [_ResultScene(r, h, lab) for r, h, lab in zip(results, hands, labels, strict=True)]
    if spacing is None:  # clear of the neighbour's hand and object
        spacing = 1.4 * max(s.extent()[0] for s in scenes)
    elif not (np.isfinite(spacing) and spacing >= 0):
        raise PingraspError(f"spacing must be a non-negative number of metres, got {spacing!r}")
    # towards -x: the default camera looks from +y, so the results read left to right
    offsets = [np.array([-i * spacing, 0.0, 0.0]) for i in range(len(scenes))]
    points = np.vstack([s.final_points() + off for s, off in zip(scenes, offsets, strict=True)])
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))

    mc = _meshcat()
    uuids = _UuidSource()
    cmds: list[dict] = []
    cmds += _view_setup(mc, points - centre)
    cmds.append(_set_transform(mc, ("pingrasp",), _translation(-centre)))
    clips = {}
    for s, off in zip(scenes, offsets, strict=True):
        cmds += s.commands(mc, uuids, off)
        if animate:
            clips.update(s.clips(mc))
    if clips:
        anim = mc.animation.Animation(clips=clips)
        # not autoplayed: the page opens on the grasps, and a headless browser is not
        # kept rendering (autoplay made ~1 in 12 headless screenshots hang)
        cmds.append(mc.commands.SetAnimation(anim, play=False, repetitions=1).lower())
    return cmds, scenes


def static_html(commands: Sequence[dict], *, title: str = "pingrasp", legend=()) -> str:
    """A standalone page: meshcat's viewer JS plus the packed commands, replayed in order.

    The same page meshcat's server builds for ``static_html()``, except that the
    commands are decoded synchronously (meshcat's own page fetches each from a
    data: URL, asynchronously, so their order is not guaranteed).
    """
    import umsgpack

    js = _viewer_js()
    packed = ",\n".join(
        '"' + base64.b64encode(umsgpack.packb(c)).decode("ascii") + '"' for c in commands
    )
    legend_html = "".join(f"<div>{html.escape(line)}</div>" for line in legend)
    return _PAGE.format(title=html.escape(title), mainminjs=js, commands=packed, legend=legend_html)


def viewer_js_path() -> Path:
    """The meshcat viewer bundle that the page embeds."""
    return Path(_meshcat().__file__).resolve().parent / "viewer" / "dist" / "main.min.js"


# -- one result ---------------------------------------------------------------------------
class _ResultScene:
    """What one result contributes to the scene; poses are in the result's own frame."""

    def __init__(self, result: GraspResult, hand, label: str):
        self.result = result
        self.hand = hand
        self.label = label
        model, vmodel = hand.model, hand.visual_model
        q_final = np.asarray(result.q_final, dtype=float).ravel()
        traj = result.trajectory
        traj = None if traj is None else np.atleast_2d(np.asarray(traj, dtype=float))
        for name, q in (("q_final", q_final[None, :]), ("trajectory", traj)):
            if q is not None and q.shape[1] != model.nq:
                raise PingraspError(
                    f"result {label!r}: {name} has {q.shape[1]} coordinates, "
                    f"the hand {hand.urdf_path} has nq = {model.nq}"
                )
        self._data, self._gdata = model.createData(), pin.GeometryData(vmodel)
        self.q_final, self.traj = q_final, traj
        self.final = self.placements(q_final)
        self.nodes = [self.placements(q) for q in traj] if traj is not None else []
        self.geoms = []  # (name, parts, colour, opacity) per visual geometry object
        for go in vmodel.geometryObjects:
            parts = shape_parts(go.geometry, getattr(go, "meshPath", ""), go.meshScale, go.name)
            rgba = np.asarray(go.meshColor, dtype=float)
            colour = tuple(rgba[:3]) if getattr(go, "overrideMaterial", False) else HAND_COLOR
            opacity = float(rgba[3]) if getattr(go, "overrideMaterial", False) else 1.0
            self.geoms.append((_safe(go.name), parts, colour, opacity))
        self.obj = drawable_object(result.object, label)
        self.obj_parts = []
        if self.obj is not None:
            try:
                shape = self.obj.coal_shape()
            except NotImplementedError:
                shape = None
            if shape is None:
                warnings.warn(
                    f"result {label!r}: the {self.obj.kind} has no coal shape; not drawn",
                    stacklevel=3,
                )
            else:
                self.obj_parts = shape_parts(shape, "", np.ones(3), self.obj.kind)
        self.points = _rows(result.contact_points)
        self.normals = _rows(result.contact_normals)
        self.size = float(max(self.extent_hand()))

    def placements(self, q: np.ndarray) -> list[np.ndarray]:
        """The 4x4 pose of each visual geometry object at the configuration q."""
        model, vmodel = self.hand.model, self.hand.visual_model
        pin.forwardKinematics(model, self._data, q)
        pin.updateGeometryPlacements(model, self._data, vmodel, self._gdata)
        return [self._gdata.oMg[i].homogeneous.copy() for i in range(vmodel.ngeoms)]

    def legend(self) -> list[str]:
        """The lines of the page's text about this result."""
        r = self.result
        nz = r.model_label()
        state = "" if r.converged else " (not converged)"
        lines = [
            f"{self.label}: {nz}, objective {r.objective}, J1 = {r.J1:.3g} m^2, "
            f"J2 = {r.J2:.3g}{state}"
        ]
        if sim_phases(r.simulation) and len(self.nodes) >= 2:
            lines.append(hold_legend(r.simulation, len(self.nodes) - 1))
        return lines

    # bounding boxes -----------------------------------------------------------------
    def extent_hand(self) -> np.ndarray:
        pts = self._hand_points()
        return pts.max(axis=0) - pts.min(axis=0)

    def extent(self) -> np.ndarray:
        pts = self.final_points()
        return pts.max(axis=0) - pts.min(axis=0)

    def _hand_points(self) -> np.ndarray:
        pts = [
            _corners(lo, hi, M)
            for (_, parts, _, _), M in zip(self.geoms, self.final, strict=True)
            for _, _, _, lo, hi in parts
        ]
        return np.vstack(pts) if pts else np.zeros((1, 3))

    def final_points(self) -> np.ndarray:
        pts = [self._hand_points()]
        if self.obj is not None:
            M = _pose(self.obj.rotation, self.obj.position)
            pts += [_corners(lo, hi, M) for _, _, _, lo, hi in self.obj_parts]
            pts.append(self.obj.position[None, :])
        if len(self.points):
            pts.append(self.points)
        return np.vstack(pts)

    # commands ---------------------------------------------------------------------------
    def base(self, *names: str) -> tuple[str, ...]:
        return ("pingrasp", self.label, *names)

    def commands(self, mc, uuids, offset: np.ndarray) -> list[dict]:
        g, cmds = mc.geometry, []
        cmds.append(_set_transform(mc, self.base(), _translation(offset)))
        for (name, parts, colour, opacity), M in zip(self.geoms, self.final, strict=True):
            material = dict(color=hex_colour(colour), opacity=opacity)
            cmds += _parts_commands(mc, uuids, self.base("hand", name), parts, material)
            cmds.append(_set_transform(mc, self.base("hand", name), M))
        if self.obj is not None and self.obj_parts:
            material = dict(
                color=hex_colour(OBJECT_COLOR), opacity=OBJECT_OPACITY, depthWrite=False
            )
            cmds += _parts_commands(mc, uuids, self.base("object"), self.obj_parts, material)
            M = _pose(self.obj.rotation, self.obj.position)
            cmds.append(_set_transform(mc, self.base("object"), M))
        r_marker = 0.015 * self.size
        arrow = 0.12 * self.size
        # the markers are drawn over everything, as the paper's dots: transparent, so
        # drawn after the opaque bodies, and after the object (render order), and
        # regardless of the depth buffer
        marker = dict(
            color=hex_colour(CONTACT_COLOR), transparent=True, opacity=1.0, depthTest=False
        )
        for i, p in enumerate(self.points):
            node = self.base("contacts", f"c{i}")
            dot = [("dot", g.Sphere(r_marker), np.eye(4), None, None)]
            cmds += _parts_commands(mc, uuids, node, dot, marker, render_order=10)
            cmds.append(_set_transform(mc, node, _translation(p)))
            node = self.base("normals", f"c{i}")
            if i < len(self.normals):
                cmds += _arrow(mc, uuids, node, p, self.normals[i], arrow, 0.3 * r_marker,
                               NORMAL_COLOR)  # fmt: skip
            d = self._direction(p)
            if d is not None:
                node = self.base("directions", f"c{i}")
                # J2's direction runs along the finger normal at a tangential contact,
                # into the object and often behind the next finger: drawn over them
                cmds += _arrow(mc, uuids, node, p, d, 1.35 * arrow, 0.18 * r_marker,
                               DIRECTION_COLOR, over=True)  # fmt: skip
        return cmds

    def _direction(self, x: np.ndarray) -> np.ndarray | None:
        """-d / |d|: from the contact point towards the centre (axis), paper Eq. (5)."""
        if self.obj is None:
            return None
        import casadi as ca

        try:
            d = np.array(type(self.obj).centre_direction(ca.DM(x), ca.DM(self.obj.params())))
        except NotImplementedError:
            return None
        d = d.ravel().astype(float)
        n = np.linalg.norm(d)
        return -d / n if n > 1e-12 else None

    def clips(self, mc) -> dict:
        """One clip per hand geometry: its pose at each of the N + 1 time nodes.

        With a simulation: the reach resampled at the simulation's frame rate, then the
        recorded hold test, and a clip of the object's pose as well.
        """
        if len(self.nodes) < 2:
            return {}
        phases = sim_phases(self.result.simulation)
        if not phases:
            return self._hand_clips(mc, (len(self.nodes) - 1) / REACH_SECONDS, self.nodes)
        step, fps = sim_frame_step(self.result.simulation["trajectory"]["rate_hz"])
        model = self.hand.model
        qs = reach_configurations(model, self.traj, round(REACH_SECONDS * fps) + 1)
        wrist = pin.XYZQUATToSE3(self.q_final[:7])
        for ph in phases:  # the palm is held at the grasp's wrist pose
            qs += [self.hand.configuration(np.asarray(row), wrist) for row in ph["hand"][::step]]
        out = self._hand_clips(mc, fps, [self.placements(q) for q in qs])
        if self.obj is not None and self.obj_parts:
            rest = _pose(self.obj.rotation, self.obj.position)
            n_reach = len(qs) - sum(len(ph["hand"][::step]) for ph in phases)
            poses = [rest] * n_reach
            poses += [_xyz_wxyz_pose(p) for ph in phases for p in ph["object"][::step]]
            out[mc.path.Path(self.base("object"))] = pose_clip(mc, fps, poses)
        return out

    def _hand_clips(self, mc, fps: float, frames: list[list[np.ndarray]]) -> dict:
        """A clip per hand geometry from the geometries' poses at each frame."""
        per_geom = list(zip(*frames, strict=True))
        return {
            mc.path.Path(self.base("hand", name)): pose_clip(mc, fps, poses)
            for (name, _, _, _), poses in zip(self.geoms, per_geom, strict=True)
        }


# -- the replay of the simulation -------------------------------------------------------
def sim_phases(simulation: dict | None) -> list[dict]:
    """The recorded phases (squeeze, pushes) of a hold-test report; [] without a recording."""
    traj = (simulation or {}).get("trajectory") or {}
    return [ph for ph in traj.get("phases", []) if ph.get("hand")]


def sim_frame_step(rate_hz: float) -> tuple[int, float]:
    """Every how many recorded frames one is shown, and the frame rate that gives."""
    step = max(1, round(float(rate_hz) / SIM_FPS))
    return step, float(rate_hz) / step


def reach_configurations(model, traj: np.ndarray, n_frames: int) -> list[np.ndarray]:
    """``n_frames`` configurations evenly in time over the nodes (on the configuration space)."""
    n = len(traj) - 1
    out = []
    for u in np.linspace(0.0, n, n_frames):
        k = min(int(np.floor(u)), n - 1)
        out.append(pin.interpolate(model, traj[k], traj[k + 1], float(u - k)))
    return out


def pose_clip(mc, fps: float, poses: Sequence[np.ndarray]):
    """A clip of a node's pose (position and x, y, z, w quaternion) at frames 0, 1, ..."""
    clip = mc.animation.AnimationClip(fps=fps)
    for k, M in enumerate(poses):
        clip.set_property(k, "position", "vector3", [float(v) for v in M[:3, 3]])
        quat = pin.Quaternion(M[:3, :3]).coeffs()  # x, y, z, w as three.js
        clip.set_property(k, "quaternion", "quaternion", [float(v) for v in quat])
    return clip


def hold_legend(simulation: dict, nodes: int) -> str:
    """What the animation replays, and what the hold test found, in one line."""
    pushes = []
    for d in simulation.get("directions", []):
        mm, deg = 1e3 * float(d["max_displacement"]), float(d["max_rotation_deg"])
        state = "held" if d["ok"] else "moved"
        pushes.append(f"{d['direction']}: {state} {mm:.1f} mm, {deg:.0f} deg "
                      f"({'ok' if d['ok'] else 'no'})")  # fmt: skip
    verdict = "SUCCESS" if simulation.get("success") else "FAIL"
    return (
        f"replayed: reach ({nodes} nodes), then the MuJoCo hold test: squeeze, "
        f"pushes {'; '.join(pushes)}; hold test: {verdict}"
    )


# -- geometry ----------------------------------------------------------------------------
def shape_parts(geom, mesh_path, mesh_scale, name: str) -> list[tuple]:
    """Meshcat geometries for a coal shape: [(part, geometry, local 4x4, aabb_lo, aabb_hi)].

    The box (aabb_lo, aabb_hi) bounds the whole shape in the shape's own (coal) frame.

    A coal (URDF) cylinder's axis is its local z, a meshcat (three.js) one's is
    its local y: the part is turned by +90 deg about x (y -> z).
    """
    import coal

    mc = _meshcat()
    g = mc.geometry
    turn = _rot_x(np.pi / 2)
    kind = type(geom).__name__
    if isinstance(geom, coal.Box):
        h = np.asarray(geom.halfSide, dtype=float)
        return [("box", g.Box([float(v) for v in 2 * h]), np.eye(4), -h, h)]
    if isinstance(geom, coal.Sphere):
        r = float(geom.radius)
        return [("sphere", g.Sphere(r), np.eye(4), -np.full(3, r), np.full(3, r))]
    if isinstance(geom, coal.Capsule):
        r, h = float(geom.radius), float(geom.halfLength)
        box = np.array([r, r, h + r])
        return [
            ("body", g.Cylinder(2 * h, r), turn, -box, box),
            ("cap0", g.Sphere(r), _translation([0, 0, h]), -box, box),
            ("cap1", g.Sphere(r), _translation([0, 0, -h]), -box, box),
        ]
    if isinstance(geom, coal.Cylinder):
        r, h = float(geom.radius), float(geom.halfLength)
        box = np.array([r, r, h])
        return [("cylinder", g.Cylinder(2 * h, r), turn, -box, box)]
    if isinstance(geom, coal.Cone):
        r, h = float(geom.radius), float(geom.halfLength)
        box = np.array([r, r, h])
        cone = g.Cylinder(2 * h, radiusTop=0.0, radiusBottom=r)  # apex at +z after the turn
        return [("cone", cone, turn, -box, box)]
    if isinstance(geom, coal.Ellipsoid):
        radii = np.asarray(geom.radii, dtype=float)
        return [("ellipsoid", g.Sphere(1.0), np.diag([*radii, 1.0]), -radii, radii)]
    mesh = _mesh_part(geom, mesh_path, mesh_scale, name)
    if mesh is not None:
        return [mesh]
    warnings.warn(f"visual geometry {name!r}: cannot draw a {kind}; skipped", stacklevel=4)
    return []


def _mesh_part(geom, mesh_path, mesh_scale, name: str):
    mc = _meshcat()
    g = mc.geometry
    scale = np.diag([*np.asarray(mesh_scale, dtype=float).ravel()[:3], 1.0])
    lo, hi = _local_aabb(geom)
    p = Path(str(mesh_path)) if mesh_path else None
    loaders = {".stl": g.StlMeshGeometry, ".obj": g.ObjMeshGeometry, ".dae": g.DaeMeshGeometry}
    if p is not None and p.is_file() and p.suffix.lower() in loaders:
        # pinocchio's BVH (so its box) is already scaled, the file is not
        return ("mesh", loaders[p.suffix.lower()].from_file(str(p)), scale, lo, hi)
    try:  # a coal BVH model without a readable file (a mesh object): its own triangles
        if hasattr(geom, "tri_indices"):
            verts = np.asarray(geom.vertices(), dtype=float).reshape(-1, 3)
            tris = [geom.tri_indices(i) for i in range(geom.num_tris)]
        else:  # a convex shape (a superquadric's hull): its points and triangles
            verts = np.asarray(geom.points(), dtype=float).reshape(-1, 3)
            tris = [geom.polygons(i) for i in range(geom.num_polygons)]
        faces = np.array([[int(t[0]), int(t[1]), int(t[2])] for t in tris]).reshape(-1, 3)
    except (AttributeError, TypeError, RuntimeError, IndexError, ValueError):
        return None
    if len(verts) == 0 or len(faces) == 0:
        return None
    return ("mesh", g.TriangularMeshGeometry(verts, faces), np.eye(4), lo, hi)


def _local_aabb(geom) -> tuple[np.ndarray, np.ndarray]:
    try:
        geom.computeLocalAABB()
        return np.asarray(geom.aabb_local.min_, float), np.asarray(geom.aabb_local.max_, float)
    except (AttributeError, RuntimeError):
        return np.zeros(3), np.zeros(3)


def _parts_commands(mc, uuids, node, parts, material: dict, render_order: int = 0) -> list[dict]:
    g, cmds = mc.geometry, []
    for part, geometry, T, _, _ in parts:
        mat = g.MeshLambertMaterial(**material)
        obj = g.Mesh(geometry, mat)
        uuids.assign(obj, geometry, mat)
        cmd = mc.commands.SetObject(obj, path=mc.path.Path((*node, part))).lower()
        if render_order:
            cmd["object"]["object"]["renderOrder"] = int(render_order)
        for geo in cmd["object"]["geometries"]:
            if geo.get("type") == "SphereGeometry":  # meshcat's 20 x 20 looks polygonal
                geo.update(widthSegments=SPHERE_SEGMENTS[0], heightSegments=SPHERE_SEGMENTS[1])
        cmds.append(cmd)
        cmds.append(_set_transform(mc, (*node, part), T))
    return cmds


def _arrow(mc, uuids, node, origin, direction, length, radius, colour,
           over: bool = False) -> list[dict]:  # fmt: skip
    """An arrow from ``origin`` along ``direction``: a shaft and a cone (local +y); ``over``:
    drawn over everything (as the contact markers), not hidden by the fingers."""
    u = np.asarray(direction, dtype=float)
    n = np.linalg.norm(u)
    if not np.isfinite(n) or n < 1e-12:
        return []
    u = u / n
    g = mc.geometry
    head = 0.25 * length
    shaft = length - head
    parts = [
        ("shaft", g.Cylinder(shaft, radius), _translation([0, shaft / 2, 0]), None, None),
        ("head", g.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius),
         _translation([0, shaft + head / 2, 0]), None, None),
    ]  # fmt: skip
    # drawn after the (transparent, depth-not-writing) object, so seen through it in
    # their own colour, yet hidden by the fingers in front
    material = dict(color=hex_colour(colour), transparent=True, opacity=1.0)
    if over:
        material["depthTest"] = False
    cmds = _parts_commands(mc, uuids, node, parts, material, render_order=6 if over else 5)
    cmds.append(_set_transform(mc, node, _pose(_y_onto(u), origin)))
    return cmds


# -- viewer setup ------------------------------------------------------------------------
def _view_setup(mc, points: np.ndarray) -> list[dict]:
    """Neutral background, no grid or axes, the camera fitted to ``points`` (centred)."""
    SP = mc.commands.SetProperty
    P = mc.path.Path
    top, bottom = BACKGROUND_COLORS
    cmds = [
        SP("visible", False, P(("Grid",))).lower(),
        SP("visible", False, P(("Axes",))).lower(),
        SP("top_color", list(top), P(("Background",))).lower(),
        SP("bottom_color", list(bottom), P(("Background",))).lower(),
    ]
    eye = camera_position(points)
    # the camera lives in meshcat's y-up frame /Cameras/default/rotated: (x, z, -y)
    three = [float(eye[0]), float(eye[2]), float(-eye[1])]
    camera = P(("Cameras", "default", "rotated", "<object>"))
    cmds.append(SP("fov", float(CAMERA_FOV_DEG), camera).lower())
    cmds.append(SP("position", three, camera).lower())
    return cmds


def camera_position(points: np.ndarray, direction=None, margin: float = 1.1) -> np.ndarray:
    """Where meshcat's camera (looking at the origin) sees every point, with a margin.

    ``direction``: from the origin towards the camera (default :data:`CAMERA_DIRECTION`).
    """
    v = np.asarray(CAMERA_DIRECTION if direction is None else direction, dtype=float)
    v = v / np.linalg.norm(v)
    right = np.cross(-v, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -v)
    tv = np.tan(np.radians(CAMERA_FOV_DEG) / 2)
    th = tv * CAMERA_ASPECT
    p = np.atleast_2d(points)
    depth = p @ v
    need = np.maximum(np.abs(p @ right) / th, np.abs(p @ up) / tv) * margin + depth
    d = max(float(need.max()), 0.05)
    return d * v


# -- helpers ------------------------------------------------------------------------------
def _meshcat():
    """The meshcat modules (imported on first use: they pull in zmq and tornado)."""
    with warnings.catch_warnings():  # meshcat's server module imports deprecated zmq parts
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat.animation
        import meshcat.commands
        import meshcat.geometry
        import meshcat.path

    return meshcat


def _viewer_js() -> str:
    path = viewer_js_path()
    if not path.is_file():  # pragma: no cover - a broken meshcat install
        raise PingraspError(f"meshcat's viewer bundle is missing: {path}")
    return path.read_text(encoding="utf-8")


class _UuidSource:
    """Deterministic uuids, so the same scene gives the same file."""

    def __init__(self):
        self.n = 0

    def assign(self, *elements):
        for e in elements:
            self.n += 1
            e.uuid = str(uuid.uuid5(_UUID_NS, str(self.n)))


def _safe(name: str) -> str:
    """A meshcat path element: no '/', nothing that reads oddly in the tree."""
    s = re.sub(r"[^A-Za-z0-9_.+=-]+", "_", str(name)).strip("_")
    return s or "unnamed"


def _unique_labels(labels: list[str]) -> list[str]:
    out, seen = [], {}
    for lab in labels:
        lab = _safe(lab)
        seen[lab] = seen.get(lab, 0) + 1
        out.append(lab if seen[lab] == 1 else f"{lab}_{seen[lab]}")
    return out


def _rows(a) -> np.ndarray:
    if a is None:
        return np.zeros((0, 3))
    return np.asarray(a, dtype=float).reshape(-1, 3)


def hex_colour(rgb) -> int:
    """An RGB(A) colour in [0, 1] as the 0xRRGGBB integer three.js takes."""
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _translation(p) -> np.ndarray:
    M = np.eye(4)
    M[:3, 3] = np.asarray(p, dtype=float).ravel()[:3]
    return M


def _pose(R, p) -> np.ndarray:
    M = _translation(p)
    M[:3, :3] = np.asarray(R, dtype=float)
    return M


def _xyz_wxyz_pose(p) -> np.ndarray:
    """4x4 of a pose as MuJoCo gives it: position, quaternion w, x, y, z."""
    p = np.asarray(p, dtype=float)
    w, x, y, z = p[3:7] / np.linalg.norm(p[3:7])
    return _pose(pin.Quaternion(w, x, y, z).toRotationMatrix(), p[:3])


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    M = np.eye(4)
    M[1:3, 1:3] = [[c, -s], [s, c]]
    return M


def _y_onto(u: np.ndarray) -> np.ndarray:
    """A rotation taking local +y onto the unit vector u."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(u, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, u)
    return np.column_stack([x, u, z])


def _corners(lo, hi, M: np.ndarray) -> np.ndarray:
    if lo is None:
        return M[:3, 3][None, :]
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    return c @ M[:3, :3].T + M[:3, 3]


def _set_transform(mc, path: tuple[str, ...], M: np.ndarray) -> dict:
    cmd = mc.commands.SetTransform(np.asarray(M, dtype=float), mc.path.Path(tuple(path))).lower()
    cmd["matrix"] = [float(v) for v in cmd["matrix"]]
    return cmd


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#pingrasp-legend {{ position: absolute; left: 8px; top: 8px; font: 12px sans-serif;
  color: #222; background: rgba(255, 255, 255, 0.7); padding: 4px 6px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="pingrasp-legend">{legend}</div>
<script>
{mainminjs}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var pingrasp_commands = [
{commands}
];
pingrasp_commands.forEach(function (b64) {{
  var s = atob(b64), bytes = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}});
// Arm the animation without playing it, so that the time slider scrubs at once
// (meshcat's actions only respond to seeking once they have been played).
try {{
  if (viewer.animator.actions.length > 0) {{ viewer.animator.play(); viewer.animator.pause(); }}
}} catch (e) {{ console.info("pingrasp: animation not armed", e); }}
</script>
</body>
</html>
"""


__all__ = [
    "BACKGROUND_COLORS",
    "CONTACT_COLOR",
    "DIRECTION_COLOR",
    "HAND_COLOR",
    "NORMAL_COLOR",
    "OBJECT_COLOR",
    "OBJECT_OPACITY",
    "camera_position",
    "export_html",
    "scene_commands",
    "static_html",
    "viewer_js_path",
]
