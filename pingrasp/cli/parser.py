"""The ``pingrasp`` command's arguments: :func:`build_parser` and the argument types.

Each subcommand's parser names the function that runs it (``args.func``), in the
module of that subcommand.
"""

from __future__ import annotations

import argparse
import math

from .. import __version__
from ..exceptions import ScenarioError
from ..modes import Objective, Planes
from . import analyse, check_hand, plan, show, simulate, solve, sweep, synergies
from .common import DEFAULT_OUT, EXIT_USAGE


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``pingrasp: error: ...``) instead of usage + error."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"pingrasp: error: {message} (see '{self.prog} --help')\n")


def count(text: str) -> int:
    """A whole number >= 1 (n_z, nodes, jobs)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value}")
    return value


def objective(text: str) -> Objective:
    """An objective, j1 or j1+j2 (case and spaces ignored)."""
    try:
        return Objective.parse(text)
    except ScenarioError:
        raise argparse.ArgumentTypeError(
            f"objective must be one of {', '.join(Objective.values())}, got {text!r}"
        ) from None


def nonnegative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def joint_patterns(text: str) -> tuple[str, ...]:
    """Comma-separated joint names or shell patterns (``thumb_*,index_mcp_flex``)."""
    names = tuple(t.strip() for t in text.split(","))
    if not all(names):
        raise argparse.ArgumentTypeError(f"expected joint names separated by commas, got {text!r}")
    return names


def edges(text: str) -> int:
    value = count(text)
    if value < 3:
        raise argparse.ArgumentTypeError(f"a friction cone needs at least 3 edges, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="pingrasp",
        description="Human-like grasps by optimisation with postural synergies "
        "(URDF hands through Pinocchio, CasADi, IPOPT). Units: SI (m, rad, s).",
        epilog="Synergy solves need a synergy matrix: --synergy-file FILE, the scenario's "
        "synergy_file, $PINGRASP_SYNERGIES (e.g. Santello's, from SynGrasp), or else the "
        "hand's default basis (its spec's [synergies] default; pingrasp's hands ship one). "
        "Exit codes: 0 ok, 1 not converged / problems found / a sweep row raised / the "
        "analysis cannot answer, 2 user error, 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"pingrasp {__version__}")
    parser.add_argument(
        "--traceback",
        action="store_true",
        help="show the full traceback of user errors too (for bug reports)",
    )
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)
    add_solve(sub)
    add_sweep(sub)
    add_show(sub)
    add_check_hand(sub)
    add_analyse(sub)
    add_synergies(sub)
    add_simulate(sub)
    add_plan(sub)
    return parser


SYNERGY_FILE_HELP = (
    "synergy matrix (.csv joint,mean_rad,pc1..pcK; .npy; .npz; SynGrasp .mat or its folder); "
    "default: the scenario's synergy_file, else $PINGRASP_SYNERGIES, else the hand's default "
    "basis (its spec's [synergies] default)"
)
SCHEDULER_HELP = (
    "a Dask scheduler (tcp://host:8786) whose workers solve (default: $PINGRASP_SCHEDULER, "
    "else --jobs local worker processes); 'local': a local Dask cluster of --jobs workers; "
    "see docs/cluster.md"
)


def add_solve(sub) -> None:
    p = sub.add_parser(
        "solve",
        help="solve one grasp and save the result",
        description="Solve one grasp scenario with IPOPT, check it with coal, save "
        "DIR/<scenario>_<model>_<n_z>_<objective>.json and .npz (n_z is 'all' for the "
        "full-joint model) and print a summary: IPOPT status, converged (J1 <= 1e-12 m^2 and, "
        "for j1+j2, |J2| <= 1e-10; with non-interpenetration on, also coal's check: "
        "penetration and contact gaps <= 1e-5 m), J1 [m^2], J2 [-], iterations, solve and "
        "build time [s], coal's signed contact gap and penetration [m].",
        epilog="Exit codes: 0 converged (and, with --simulate, held), 1 solved but not "
        "converged (or coal's check failed, or --simulate's object slipped), "
        "2 user error (e.g. no synergy matrix: give one, or use --full; an --out, --html or "
        "--png that cannot be written, found before solving), 130 interrupted.",
    )
    p.add_argument(
        "scenario",
        metavar="SCENARIO",
        help="a scenario .toml file or a built-in name (tripod, prismatic)",
    )
    model = p.add_mutually_exclusive_group()
    model.add_argument(
        "--synergies",
        metavar="N",
        type=count,
        dest="n_z",
        help="synergy model with the first N synergies (n_z, 1..15 for Santello's matrix)",
    )
    model.add_argument(
        "--full",
        action="store_true",
        help="full-joint model with the spec's finger coordination (no synergy matrix needed)",
    )
    p.add_argument(
        "--objective",
        type=objective,
        metavar="{" + ",".join(Objective.values()) + "}",
        help="J1 (contact closure, paper Eq. 4) or J1 + J2 (plus tangential contact, Eq. 5)",
    )
    p.add_argument("--nodes", type=count, metavar="N", help="time nodes N of the reach (>= 1)")
    p.add_argument(
        "--non-penetration",
        choices=Planes.values(),
        help="non-interpenetration of hand and object: off (the paper's problem), at the "
        "final node, or at every node (default: the scenario's non_penetration)",
    )
    add_hold(p)
    add_dynamics(p)
    p.add_argument("--hand", metavar="URDF", help="hand URDF, spec .toml or built-in name")
    p.add_argument("--spec", metavar="SPEC", help="hand spec .toml (default: beside the URDF)")
    p.add_argument("--synergy-file", metavar="FILE", help=SYNERGY_FILE_HELP)
    p.add_argument(
        "--out",
        metavar="DIR",
        default=DEFAULT_OUT,
        help=f"folder of the result files (default: ./{DEFAULT_OUT})",
    )
    p.add_argument("--html", metavar="FILE", help="also write a standalone HTML scene (meshcat)")
    p.add_argument("--png", metavar="FILE", help="also write a figure of the grasp (PNG)")
    p.set_defaults(func=solve.run)


def add_sweep(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="sweep n_z and the objective (the paper's Tables 1 and 2)",
        description="Solve every grasp for every n_z and objective (and the full-joint "
        "model), then write the tables (J1 [m^2], J2 [-], iterations, times [s]) and the "
        "objectives plot into DIR. Finished rows are kept in DIR/rows: an interrupted "
        "sweep resumes where it stopped.",
        epilog="Exit codes: 0 every row ran (converged or not: see the tables), 1 some row "
        "raised an error, 2 user error (an --out that cannot be written is found before "
        "any row runs), 130 interrupted.",
    )
    p.add_argument(
        "--grasps",
        nargs="+",
        default=["prismatic", "tripod"],
        metavar="GRASP",
        help="scenario names or .toml files (default: prismatic tripod)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        default=f"{DEFAULT_OUT}/sweep",
        help=f"output folder (default: ./{DEFAULT_OUT}/sweep)",
    )
    p.add_argument(
        "--jobs",
        type=count,
        default=1,
        metavar="K",
        help="parallel solves (worker processes; default 1)",
    )
    p.add_argument("--scheduler", metavar="ADDRESS", help=SCHEDULER_HELP)
    p.add_argument("--synergy-file", metavar="FILE", help=SYNERGY_FILE_HELP)
    p.add_argument(
        "--n-z",
        nargs="*",
        type=count,
        metavar="N",
        help="synergy counts to solve (default: 15 14 ... 1); with no value: "
        "the full-joint model only",
    )
    p.add_argument(
        "--objectives",
        nargs="+",
        type=objective,
        default=[Objective.J1_J2, Objective.J1],
        metavar="OBJ",
        help="objectives, j1+j2 and/or j1 (default: both)",
    )
    p.add_argument("--no-full", action="store_true", help="leave out the full-joint model")
    p.add_argument(
        "--restarts",
        type=count,
        metavar="R",
        help="a row that does not converge from its scenario's start tries up to R "
        "sampled starts (a plan's: approach, roll, stand-off, posture; seed 0) and keeps "
        "the first that converges (default: none)",
    )
    p.set_defaults(func=sweep.run)


def add_show(sub) -> None:
    p = sub.add_parser(
        "show",
        help="show a saved result (summary, HTML scene, figure)",
        description="Load a saved result and write it as an HTML scene and/or a figure; "
        "with neither option, print its summary.",
        epilog="Exit codes: 0 ok, 2 user error (missing or malformed result, missing module, "
        "an --html or --png that cannot be written).",
    )
    p.add_argument("result", metavar="RESULT", help="a result: its stem, .json or .npz")
    p.add_argument("--html", metavar="FILE", help="write a standalone HTML scene (meshcat)")
    p.add_argument("--png", metavar="FILE", help="write a figure of the grasp (PNG)")
    p.set_defaults(func=show.run)


def add_check_hand(sub) -> None:
    p = sub.add_parser(
        "check-hand",
        help="report what pingrasp reads from a hand, and every problem it finds",
        description="Load a hand and report its joints (type, axis, limits in rad and deg), "
        "contact surfaces (primitive, radius and half-length in m), synergy mapping (when a "
        "matrix is available), coordination constraints, and every problem found.",
        epilog="Exit codes: 0 no problem, 1 problems listed, 2 the hand cannot be loaded.",
    )
    p.add_argument("urdf", metavar="URDF", help="hand URDF, spec .toml, or built-in name")
    p.add_argument("--spec", metavar="SPEC", help="hand spec .toml (default: beside the URDF)")
    p.add_argument(
        "--synergy-file",
        metavar="FILE",
        help="synergy matrix to map onto the hand (default: $PINGRASP_SYNERGIES; "
        "without one the mapping is not checked)",
    )
    p.set_defaults(func=check_hand.run)


def add_synergies(sub) -> None:
    p = sub.add_parser(
        "synergies",
        help="synergy bases: derive a hand's own from its grasps",
        description="Synergy bases of a hand. 'derive' solves the full-joint-model grasps "
        "(J1 + J2, finger coordination) of a seeded grasp family and writes the principal "
        "components of their postures (pingrasp.derive).",
    )
    ssub = p.add_subparsers(dest="synergies_command", metavar="ACTION", required=True)
    d = ssub.add_parser(
        "derive",
        help="derive a hand's synergy basis from its own grasps",
        description="Solve the grasps of a family (grasp types by contact roles of the hand's "
        "spec; spheres, cylinders, boxes, capsules of everyday sizes placed in front of the "
        "hand) with the full joint model, J1 + J2 and the spec's coordination; take the "
        "principal components of the converged postures (mean + eigen-postures by decreasing "
        "variance) and write them as FILE (.csv: joint, mean_rad, pc1..pcK, the hand's joints) "
        "and FILE's .json sidecar (command, seed, family hash, versions, variance per "
        "component, every grasp). The same command, seed and versions give identical files, "
        'whatever --jobs. Name the file in the hand\'s spec ([synergies] default = "FILE") to '
        "make it the hand's default basis.",
        epilog="Exit codes: 0 basis written, 2 user error (bad hand or family, too few grasps "
        "converged, an --out that cannot be written), 130 interrupted.",
    )
    d.add_argument("--hand", metavar="URDF", required=True, help="hand URDF, spec or built-in name")
    d.add_argument("--spec", metavar="SPEC", help="hand spec .toml (default: beside the URDF)")
    d.add_argument("--out", metavar="FILE", required=True, help="the basis to write (.csv)")
    d.add_argument(
        "--family",
        metavar="FILE",
        help="grasp family .toml (default: the built-in scenarios/derive/everyday.toml)",
    )
    d.add_argument(
        "--seed", type=int, metavar="N", help="seed of the draws (default: the family's)"
    )
    d.add_argument(
        "--jobs", type=count, default=1, metavar="K", help="parallel solves (worker processes)"
    )
    d.add_argument("--scheduler", metavar="ADDRESS", help=SCHEDULER_HELP)
    d.set_defaults(func=synergies.run_derive)


def add_analyse(sub) -> None:
    p = sub.add_parser(
        "analyse",
        aliases=["analyze"],
        help="grasp analysis of a saved result: force closure, epsilon, GWS volume",
        description="Force closure and Ferrari-Canny quality of a saved grasp: hard point "
        "contacts with Coulomb friction at the result's contact points, torques about the "
        "object centre divided by the object radius L [m], so wrenches are in N and epsilon "
        "is dimensionless (per 1 N of normal force).",
        epilog="Exit codes: 0 the analysis answered (whether or not in force closure), 1 it "
        "cannot answer (e.g. qhull and the linear program disagree), 2 user error.",
    )
    p.add_argument("result", metavar="RESULT", help="a result: its stem, .json or .npz")
    p.add_argument(
        "--mu",
        type=nonnegative,
        default=0.5,
        help="Coulomb friction coefficient [-] (default 0.5)",
    )
    p.add_argument(
        "--edges", type=edges, default=8, metavar="M", help="friction-cone edges (default 8)"
    )
    p.add_argument(
        "--normals",
        choices=("finger", "object"),
        default="finger",
        help="contact normals: the finger surfaces' (default; the result's contact_normals) "
        "or the object surface's at the contact points (they agree when J2 = 0)",
    )
    p.add_argument(
        "--no-linf",
        action="store_true",
        help="skip the L-infinity wrench space (its hull is slow for many contacts)",
    )
    p.set_defaults(func=analyse.run)


def add_simulate(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="physics check of a saved grasp in MuJoCo: does the hand hold the object?",
        description="Load a saved result into MuJoCo (the hand fixed at its wrist pose, "
        "joints on position servos, gravity off, the object free, friction 0.5), close the "
        "hand from a pre-grasp, squeeze, then push the object with 1 N (10 m/s^2 x 0.1 kg) "
        "along +x, -x, +y, -y, +z, -z in turn. Prints per direction the largest displacement "
        "[mm] and rotation [deg] during the push, and SUCCESS when every direction stays under "
        "20 mm and 15 deg (docs/simulation.md).",
        epilog="Exit codes: 0 held in every direction, 1 not held, 2 user error (missing or "
        "malformed result, no contacts, an object type or URDF MuJoCo cannot load, an --out "
        "that cannot be written).",
    )
    p.add_argument("result", metavar="RESULT", help="a result: its stem, .json or .npz")
    p.add_argument(
        "--out",
        metavar="PATH",
        help="write the result with its 'simulation' filled (PATH.json and PATH.npz)",
    )
    p.add_argument(
        "--duration",
        type=positive,
        default=2.0,
        metavar="S",
        help="seconds of each push (default 2)",
    )
    p.add_argument(
        "--squeeze",
        choices=("forces", "depth"),
        default="forces",
        help="the squeeze: internal contact forces from a linear program (default) or every "
        "contact point 2 mm into the object (docs/simulation.md)",
    )
    p.add_argument(
        "--grip",
        type=positive,
        default=10.0,
        metavar="N",
        help="total normal force of the force squeeze [N] (default 10)",
    )
    p.add_argument(
        "--json", action="store_true", help="print the report as JSON (without the trajectory)"
    )
    p.set_defaults(func=simulate.run)


def add_hold(p) -> None:
    """``--hold``, ``--residual`` and ``--simulate`` of ``solve``."""
    p.add_argument(
        "--hold",
        action="store_true",
        help="a grasp that holds (grasp = 'hold'): contacts on the digits' pads, contact "
        "forces in friction cones that resist the object's weight along +-x, +-y, +-z and "
        "torques of the same order (force closure by construction); turns "
        "non-interpenetration on ('final') where the scenario has it off",
    )
    p.add_argument(
        "--residual",
        type=nonnegative,
        metavar="RAD",
        help="let each joint of the synergy model's final posture lie up to RAD off the "
        "synergies ([bounds] residual; default: the scenario's, 0: on them, the paper's model)",
    )
    p.add_argument(
        "--residual-joints",
        type=joint_patterns,
        metavar="NAMES",
        help="the joints --residual is allowed on, comma-separated names or patterns "
        "('thumb_*' or 'ring_*,little_*'; [bounds] residual_joints; default: every joint)",
    )
    p.add_argument(
        "--simulate",
        action="store_true",
        help="also run the MuJoCo hold test on the grasp (as 'pingrasp simulate' does; "
        "docs/simulation.md): printed, stored in the result, replayed by --html",
    )


def add_dynamics(p) -> None:
    """``--dynamics`` and ``--duration`` of ``solve``."""
    p.add_argument(
        "--dynamics",
        action="store_true",
        help="the reach as optimal control (scenario dynamics = true): states q, v, joint "
        "or synergy torques, the hand's dynamics, least effort, the grasp closed at the end "
        "(docs/formulation.md, 'The reach as optimal control')",
    )
    p.add_argument(
        "--duration",
        type=positive,
        metavar="T",
        help="duration of the reach [s] with --dynamics (default: the scenario's, 0.8)",
    )


def positive(text: str) -> float:
    value = nonnegative(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def add_plan(sub) -> None:
    p = sub.add_parser(
        "plan",
        help="many ranked grasps per scenario: a grasp set (index, results, gallery)",
        description="Sample K starts around the object (approach, wrist roll, stand-off, "
        "posture; reproducible from --seed), solve and check each (hold mode by default, "
        "N = 1), and write DIR/grasps/<id>.json+.npz, DIR/index.csv (every attempt) and "
        "DIR/gallery.html (the best). Several scenarios (or a folder of them): one folder "
        "DIR/<name> each. A rerun resumes: attempts already done are not solved again.",
        epilog="Exit codes: 0 every attempt ran (converged or not: see the index), 1 some "
        "attempt raised an error, 2 user error (K <= 0, an unknown scenario, an empty "
        "scenario folder, an output folder another plan is writing), 130 interrupted.",
    )
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO",
                   help="scenario names, .toml files or folders of them")  # fmt: skip
    p.add_argument("--grasps", type=count, required=True, metavar="K",
                   help="attempts per scenario (starts sampled)")  # fmt: skip
    p.add_argument("--seed", type=whole, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--out", metavar="DIR", default=f"{DEFAULT_OUT}/plan",
                   help=f"output folder (default: ./{DEFAULT_OUT}/plan)")  # fmt: skip
    p.add_argument("--jobs", type=count, default=1, metavar="J",
                   help="parallel attempts (worker processes; default 1)")  # fmt: skip
    p.add_argument("--scheduler", metavar="ADDRESS", help=SCHEDULER_HELP)
    p.add_argument("--simulate", action="store_true",
                   help="also the MuJoCo hold check (a kept grasp must pass it)")  # fmt: skip
    p.add_argument("--gallery", type=whole, default=12, metavar="M",
                   help="grasps in DIR/gallery.html (default 12; 0: no gallery)")  # fmt: skip
    p.add_argument("--grasp", choices=("hold", "touch"), default=None,
                   help="the mode (default: the scenario's [plan] grasp, else hold)")  # fmt: skip
    p.add_argument("--nodes", type=count, default=None, metavar="N",
                   help="time nodes (default: the scenario's [plan] nodes, else 1)")  # fmt: skip
    p.add_argument("--compile", action="store_true",
                   help="evaluate the NLPs' derivatives as compiled C (needs gcc): the same "
                        "grasps, faster; the first run on a machine compiles for tens of "
                        "seconds, later runs load the cached code")  # fmt: skip
    p.add_argument("--closing-nlp", action="store_true",
                   help="solve each grasp's first stage on the NLP without planes and forces "
                        "([solver] closing_nlp): faster on the sphere, slower on the capsule, "
                        "other grasps (docs/formulation.md, 'The closing NLP')")  # fmt: skip
    p.set_defaults(func=plan.run)


def whole(text: str) -> int:
    """A whole number >= 0 (a seed, a count that may be 0)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {value}")
    return value
