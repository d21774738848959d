"""Non-interpenetration: support functions, separating planes, and the constrained grasps (issue 4).

Acceptance: with non-interpenetration on, tripod and prismatic grasps converge
(J1 <= 1e-12 m^2, |J2| <= 1e-10) for n_z = 15 and 5 with J1 + J2, and coal
reports a maximum penetration <= 1e-4 m over every link.
"""

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from pingrasp.model.hand import Hand
from pingrasp.model.objects import Box, Capsule, Cylinder, Sphere, rotation_from_rpy
from pingrasp.nlp.blocks.planes import (
    PENETRATION_TOLERANCE,
    SeparationConstraints,
    hand_primitives,
    skipped_shapes,
)
from pingrasp.study.scenario import Scenario

RNG = np.random.default_rng(11)
OBJECTS = [
    Sphere(position=[0.01, 0.02, 0.03], radius=0.03),
    Cylinder(
        position=[0.0, 0.01, 0.0],
        rotation=rotation_from_rpy((0.3, 1.0, -0.2)),
        radius=0.02,
        length=0.1,
    ),
    Box(
        position=[0.02, 0.0, -0.01],
        rotation=rotation_from_rpy((0.5, -0.4, 1.2)),
        size_x=0.05,
        size_y=0.03,
        size_z=0.08,
    ),
    Capsule(
        position=[0.0, 0.0, 0.02],
        rotation=rotation_from_rpy((1.0, 0.2, 0.0)),
        radius=0.015,
        length=0.07,
    ),
]


def _surface_samples(obj, n=4000):
    """Points of the object (surface and inside), by rejection from its bounding box."""
    L = 0.12
    pts = obj.position + RNG.uniform(-L, L, size=(n * 20, 3))
    return np.array([p for p in pts if obj.contains(p)][:n])


@pytest.mark.parametrize("obj", OBJECTS, ids=lambda o: o.kind)
def test_lower_support_is_the_minimum_of_n_dot_x(obj):
    pts = _surface_samples(obj)
    for _ in range(20):
        n = RNG.normal(size=3)
        n /= np.linalg.norm(n)
        s = min(float(v) for v in obj.lower_support(ca.DM(n), ca.DM(obj.params())))
        sampled = float((pts @ n).min())
        # a bound from below that the samples approach from above
        assert s <= sampled + 1e-9
        assert sampled - s < 0.01


def test_hand_primitives_cover_every_collision_shape():
    hand = Hand("hand")
    prims = hand_primitives(hand)
    assert len(prims) == len(hand.collision_model.geometryObjects) == 16
    palm = [p for p in prims if p.link == "palm"][0]
    assert palm.points.shape == (8, 3) and palm.radius == 0.0
    digit = [p for p in prims if p.link == "index_distal"][0]
    assert digit.points.shape == (2, 3) and not digit.exact
    # the capsule's axis end points are the two ends of the cylinder's axis
    assert np.linalg.norm(digit.points[1] - digit.points[0]) == pytest.approx(
        2 * hand.surface("index").half_length
    )


def test_contact_links_can_be_excluded():
    hand = Hand("hand")
    sep = SeparationConstraints(hand, Sphere, exclude=("index_distal",))
    assert "index_distal" not in {p.link for p in sep.primitives}
    assert sep.n_variables == 4 * 15
    assert sep.tolerance == PENETRATION_TOLERANCE
    assert sep.unconstrained_links == ("index_distal",)  # no plane: named in the result


@pytest.mark.parametrize(
    "n_z, grasp",
    [(15, "tripod"), (15, "prismatic"), (5, "tripod"), (5, "prismatic")],
)  # fmt: skip
def test_constrained_grasps_converge_without_penetration(solver, with_santello, grasp, n_z):
    sc = Scenario.load(grasp).replace(n_z=n_z, objective="j1+j2", non_penetration="final")
    r = solver.solve(sc)
    assert r.J1 <= 1e-12, f"{r.status}: J1 = {r.J1:.3e}"
    assert abs(r.J2) <= 1e-10
    assert r.converged
    v = r.verification
    assert v["max_penetration"] <= 1e-4, v["penetrating_links"]
    assert v["max_contact_gap"] <= 1e-6
    assert r.info["non_penetration"] == "final"
    # N = 10: the 1-node grasp (itself without, then with planes), then the N-node one from
    # it; where the 1-node grasp does not close (prismatic n_z = 5 on some machines: the
    # last digits of their math libraries differ), the rule's fallback, a cold N-node start
    # (without, then with planes)
    stages = [st["stage"] for st in r.info["stages"]]
    if r.info["stages"][1]["converged"]:
        assert r.info["start"] == "1 node" and stages == ["without planes", "1 node"]
    else:
        assert r.info["start"] == "cold"
        assert stages == ["without planes", "1 node", "without planes"]
    assert r.iterations > sum(st["iterations"] for st in r.info["stages"])
    assert r.solve_time > sum(st["solve_time_s"] for st in r.info["stages"])


def test_the_paper_problem_penetrates_where_the_constrained_one_does_not(solver, with_santello):
    """Figure 4 of the paper shows penetrating grasps; the prismatic J1 + J2 grasp here too."""
    sc = Scenario.load("prismatic").replace(n_z=15, objective="j1+j2")
    free = solver.solve(sc)
    assert free.converged and free.verification["max_penetration"] > 1e-3
    held = solver.solve(sc.replace(non_penetration="final"))
    assert held.converged and held.verification["max_penetration"] <= 1e-4


# -- links the planes cannot bound (issue 14, item 6) --------------------------------------------

REPO = Path(__file__).resolve().parents[1]


def box_stl(path: Path, size) -> None:
    """An ASCII STL of a box of ``size`` [m] centred on the origin (12 triangles)."""
    h = np.asarray(size, dtype=float) / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    lines = ["solid box"]
    for a, b, c, d in faces:
        for tri in ((a, b, c), (a, c, d)):
            p = corners[list(tri)]
            n = np.cross(p[1] - p[0], p[2] - p[0])
            if np.dot(n, p.mean(axis=0)) < 0:  # outward
                p, n = p[::-1], -n
            n /= np.linalg.norm(n)
            lines += [f"facet normal {n[0]:g} {n[1]:g} {n[2]:g}", "outer loop"]
            lines += [f"vertex {x:.6g} {y:.6g} {z:.6g}" for x, y, z in p]
            lines += ["endloop", "endfacet"]
    path.write_text("\n".join(lines + ["endsolid box", ""]))


def mesh_palm_hand(folder: Path) -> Path:
    """The human hand with its palm's collision box given as a mesh; returns its spec (no
    default synergy basis: the full-joint model)."""
    urdf = (REPO / "urdf" / "hand.urdf").read_text()
    box = '<box size="0.082 0.1 0.026" />'
    assert urdf.count(box) == 2  # the palm's visual and collision
    start = urdf.index(box, urdf.index("<collision>"))
    mesh = f'<mesh filename="{folder / "palm.stl"}" />'
    (folder / "mesh_hand.urdf").write_text(urdf[:start] + mesh + urdf[start + len(box) :])
    box_stl(folder / "palm.stl", (0.082, 0.1, 0.026))
    spec = (REPO / "urdf" / "hand.toml").read_text()
    spec = spec.replace('urdf = "hand.urdf"', f'urdf = "{folder / "mesh_hand.urdf"}"')
    spec = spec.replace('[synergies]\ndefault = "hand.synergies.csv"\n', "")
    # a mesh is no contact surface: the mesh palm is not a contact role here
    pad = "palm = { direction = [0.0, 0.0, -1.0], half_angle_deg = 5.0 }\n"
    for line in ('palm = "palm"\n', pad):
        assert line in spec
        spec = spec.replace(line, "")
    (folder / "mesh_hand.toml").write_text(spec)
    return folder / "mesh_hand.toml"


@pytest.fixture(scope="module")
def mesh_hand(tmp_path_factory) -> Path:
    return mesh_palm_hand(tmp_path_factory.mktemp("mesh_hand"))


def test_mesh_shapes_get_a_plane_through_their_convex_hull(mesh_hand):
    """Issue 16: a mesh link is no longer skipped: its (reduced) hull is in the planes."""
    hand = Hand(str(mesh_hand))
    assert skipped_shapes(hand) == []
    sep = SeparationConstraints(hand, Sphere)
    assert sep.unconstrained_links == ()
    palm = next(p for p in sep.primitives if p.link == "palm")
    assert len(palm.points) == 8 and palm.radius == 0.0 and palm.exact  # the box's corners
    assert SeparationConstraints(Hand("hand"), Sphere).unconstrained_links == ()


def test_a_constrained_solve_keeps_the_mesh_palm_out(mesh_hand):
    """The palm (a mesh) has its plane: no unconstrained link, and coal measures the mesh."""
    from pingrasp.cli.format import format_summary
    from pingrasp.study.solver import Solver

    sc = Scenario.load("tripod").replace(
        hand=str(mesh_hand), model="full", nodes=2, non_penetration="final"
    )
    r = Solver().solve(sc)
    assert r.info["unconstrained_links"] == []
    assert r.verification["link_distances"]["palm"] >= -1e-5  # coal measures the mesh
    assert r.info["coal_check"]["applied"]
    assert r.converged == (r.info["nlp_converged"] and r.info["coal_check"]["passed"])
    assert "unconstrained" not in format_summary(r, "tripod")


def test_a_reduced_hull_bounds_the_whole_hull_in_every_direction():
    """planes.reduced_hull: max_k n.p_k + radius >= max_i n.v_i for unit n (conservative)."""
    import trimesh

    from pingrasp.nlp.blocks.planes import reduced_hull

    v = trimesh.creation.icosphere(subdivisions=3, radius=0.02).vertices * [1.0, 0.6, 0.4]
    pts, r = reduced_hull(v, most=30)
    assert len(pts) == 30 and 0 < r < 0.01
    n = np.random.default_rng(1).normal(size=(500, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    assert np.all((pts @ n.T).max(axis=0) + r >= (v @ n.T).max(axis=0) - 1e-15)
    assert reduced_hull(v, most=10**6)[1] == 0.0  # every hull vertex kept: exact
