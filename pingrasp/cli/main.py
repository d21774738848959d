"""The ``pingrasp`` command: solve a grasp, run the synergy sweep, show, check and analyse.

Subcommands (``pingrasp SUBCOMMAND --help`` for each)::

    pingrasp solve SCENARIO      one grasp (a scenario .toml or a built-in name)
    pingrasp sweep               the n_z sweep behind the paper's Tables 1 and 2
    pingrasp show RESULT         a saved result: summary, HTML scene, figure
    pingrasp check-hand URDF     what pingrasp reads from a hand, and its problems
    pingrasp analyse RESULT      force closure and epsilon quality of a saved grasp
    pingrasp synergies derive    a hand's own synergy basis, from its own grasps

Exit codes: 0 success (solve: converged); 1 solve ran but did not converge, or
check-hand found problems; 2 user error (bad option, missing or malformed file,
no synergy matrix): one line ``pingrasp: error: ...`` on stderr, no traceback.
Unexpected exceptions keep their traceback (``--traceback`` shows it for user
errors too).  Units: SI throughout (m, m^2, rad, s).
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import time
import traceback
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .. import __version__
from ..exceptions import (
    ContactGeometryError,
    JointNotFound,
    LinkNotFound,
    PingraspError,
    listing,
)

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
DEFAULT_OUT = "pingrasp-out"
OBJECTIVES = ("j1", "j1+j2")


class UserError(PingraspError):
    """A mistake in what the user asked for, found by the command line; ``hints`` follow it."""

    def __init__(self, message: str, *hints: str):
        super().__init__(message)
        self.hints = list(hints)


# -- argument parsing ------------------------------------------------------------------------


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``pingrasp: error: ...``) instead of usage + error."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"pingrasp: error: {message} (see '{self.prog} --help')\n")


def _count(text: str) -> int:
    """A whole number >= 1 (n_z, nodes, jobs)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value}")
    return value


def _objective(text: str) -> str:
    key = text.lower().replace(" ", "")
    if key not in OBJECTIVES:
        raise argparse.ArgumentTypeError(
            f"objective must be one of {', '.join(OBJECTIVES)}, got {text!r}"
        )
    return key


def _nonnegative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def _edges(text: str) -> int:
    value = _count(text)
    if value < 3:
        raise argparse.ArgumentTypeError(f"a friction cone needs at least 3 edges, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="pingrasp",
        description="Human-like grasps by optimisation with postural synergies "
        "(URDF hands through Pinocchio, CasADi, IPOPT). Units: SI (m, rad, s).",
        epilog="Synergy solves need a synergy matrix: --synergy-file FILE, the scenario's "
        "synergy_file, $PINGRASP_SYNERGIES (e.g. Santello's, from SynGrasp), or else the "
        "hand's default basis (its spec's [synergies] default; pingrasp's hands ship one). "
        "Exit codes: 0 ok, 1 not converged / problems found, 2 user error.",
    )
    parser.add_argument("--version", action="version", version=f"pingrasp {__version__}")
    parser.add_argument(
        "--traceback",
        action="store_true",
        help="show the full traceback of user errors too (for bug reports)",
    )
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)
    _add_solve(sub)
    _add_sweep(sub)
    _add_show(sub)
    _add_check_hand(sub)
    _add_analyse(sub)
    _add_synergies(sub)
    return parser


SYNERGY_FILE_HELP = (
    "synergy matrix (.csv joint,mean_rad,pc1..pcK; .npy; .npz; SynGrasp .mat or its folder); "
    "default: the scenario's synergy_file, else $PINGRASP_SYNERGIES, else the hand's default "
    "basis (its spec's [synergies] default)"
)


def _add_solve(sub) -> None:
    p = sub.add_parser(
        "solve",
        help="solve one grasp and save the result",
        description="Solve one grasp scenario with IPOPT, check it with coal, save "
        "DIR/<scenario>_<model>_<n_z>_<objective>.json and .npz (n_z is 'all' for the "
        "full-joint model) and print a summary: IPOPT status, converged (J1 <= 1e-12 m^2 and, "
        "for j1+j2, |J2| <= 1e-10), J1 [m^2], J2 [-], iterations, solve and build time [s], "
        "coal's contact gap and penetration [m].",
        epilog="Exit codes: 0 converged, 1 solved but not converged, 2 user error "
        "(e.g. no synergy matrix: give one, or use --full).",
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
        type=_count,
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
        type=_objective,
        metavar="{j1,j1+j2}",
        help="J1 (contact closure, paper Eq. 4) or J1 + J2 (plus tangential contact, Eq. 5)",
    )
    p.add_argument("--nodes", type=_count, metavar="N", help="time nodes N of the reach (>= 1)")
    p.add_argument(
        "--non-penetration",
        choices=("off", "final", "all"),
        help="non-interpenetration of hand and object: off (the paper's problem), at the "
        "final node, or at every node (default: the scenario's non_penetration)",
    )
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
    p.set_defaults(func=cmd_solve)


def _add_sweep(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="sweep n_z and the objective (the paper's Tables 1 and 2)",
        description="Solve every grasp for every n_z and objective (and the full-joint "
        "model), then write the tables (J1 [m^2], J2 [-], iterations, times [s]) and the "
        "objectives plot into DIR. Finished rows are kept in DIR/rows: an interrupted "
        "sweep resumes where it stopped.",
        epilog="Exit codes: 0 every row ran (converged or not: see the tables), 1 some row "
        "raised an error, 2 user error.",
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
        type=_count,
        default=1,
        metavar="K",
        help="parallel solves (worker processes; default 1)",
    )
    p.add_argument("--synergy-file", metavar="FILE", help=SYNERGY_FILE_HELP)
    p.add_argument(
        "--n-z",
        nargs="*",
        type=_count,
        metavar="N",
        help="synergy counts to solve (default: 15 14 ... 1); with no value: "
        "the full-joint model only",
    )
    p.add_argument(
        "--objectives",
        nargs="+",
        type=_objective,
        default=["j1+j2", "j1"],
        metavar="OBJ",
        help="objectives, j1+j2 and/or j1 (default: both)",
    )
    p.add_argument("--no-full", action="store_true", help="leave out the full-joint model")
    p.set_defaults(func=cmd_sweep)


def _add_show(sub) -> None:
    p = sub.add_parser(
        "show",
        help="show a saved result (summary, HTML scene, figure)",
        description="Load a saved result and write it as an HTML scene and/or a figure; "
        "with neither option, print its summary.",
        epilog="Exit codes: 0 ok, 2 user error (missing or malformed result, missing module).",
    )
    p.add_argument("result", metavar="RESULT", help="a result: its stem, .json or .npz")
    p.add_argument("--html", metavar="FILE", help="write a standalone HTML scene (meshcat)")
    p.add_argument("--png", metavar="FILE", help="write a figure of the grasp (PNG)")
    p.set_defaults(func=cmd_show)


def _add_check_hand(sub) -> None:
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
    p.set_defaults(func=cmd_check_hand)


def _add_synergies(sub) -> None:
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
        "converged).",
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
        "--jobs", type=_count, default=1, metavar="K", help="parallel solves (worker processes)"
    )
    d.set_defaults(func=cmd_synergies_derive)


def _add_analyse(sub) -> None:
    p = sub.add_parser(
        "analyse",
        aliases=["analyze"],
        help="grasp analysis of a saved result: force closure, epsilon, GWS volume",
        description="Force closure and Ferrari-Canny quality of a saved grasp: hard point "
        "contacts with Coulomb friction at the result's contact points, torques about the "
        "object centre divided by the object radius L [m], so wrenches are in N and epsilon "
        "is dimensionless (per 1 N of normal force).",
        epilog="Exit codes: 0 the analysis ran (whether or not in force closure), 2 user error.",
    )
    p.add_argument("result", metavar="RESULT", help="a result: its stem, .json or .npz")
    p.add_argument(
        "--mu",
        type=_nonnegative,
        default=0.5,
        help="Coulomb friction coefficient [-] (default 0.5)",
    )
    p.add_argument(
        "--edges", type=_edges, default=8, metavar="M", help="friction-cone edges (default 8)"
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
    p.set_defaults(func=cmd_analyse)


# -- entry point -------------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (see module docstring)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    try:
        return args.func(args)
    except (PingraspError, FileNotFoundError, ValueError) as exc:
        if args.traceback:
            traceback.print_exc()
        print(f"pingrasp: error: {_message(exc)}", file=sys.stderr)
        for hint in getattr(exc, "hints", ()):
            print(f"pingrasp: hint: {hint}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("pingrasp: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `pingrasp check-hand hand | head`
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_FAILED


def _message(exc: BaseException) -> str:
    if isinstance(exc, FileNotFoundError) and exc.filename:
        return f"{exc.filename}: {exc.strerror or 'file not found'}"
    return str(exc) or type(exc).__name__


# -- helpers -----------------------------------------------------------------------------------


def _module(module: str, option: str):
    """``pingrasp.<module>``, imported when an option asks for it (a missing one: UserError)."""
    try:
        return importlib.import_module(f"pingrasp.{module}")
    except ModuleNotFoundError as exc:
        if exc.name == f"pingrasp.{module}":
            raise UserError(
                f"{option} needs the module pingrasp.{module}, which this installation lacks"
            ) from None
        raise UserError(
            f"{option} needs pingrasp.{module}, which cannot import {exc.name!r} "
            f"(install it: pip install {exc.name})"
        ) from None


def _exporter(module: str, function: str, option: str) -> Callable:
    return getattr(_module(module, option), function)


def _exporters(html: str | None, png: str | None) -> list[tuple[Callable, Path, str]]:
    """The requested exports, resolved before any solve so a missing module fails fast."""
    out = []
    if html:
        out.append((_exporter("viz.html", "export_html", "--html"), Path(html), "HTML scene"))
    if png:
        out.append((_exporter("viz.figures", "grasp_figure", "--png"), Path(png), "figure"))
    return out


def _synergy_path(value: str | None) -> Path | None:
    """An explicit --synergy-file, checked now so the error names the option."""
    if value is None:
        return None
    from ..synergies import find_synergies

    try:
        return find_synergies(value)
    except PingraspError as exc:
        raise UserError(f"--synergy-file: {exc}") from None


def _missing_matrix(*hints: str) -> UserError:
    from ..synergies import load_synergies

    try:
        load_synergies()
    except PingraspError as exc:
        return UserError(str(exc), *hints)
    raise AssertionError("load_synergies found a matrix")  # pragma: no cover


def _load_result(path: str):
    """GraspResult.load, with anything else wrong with the files as a user error."""
    from ..result import GraspResult

    try:
        return GraspResult.load(path)
    except PingraspError:
        raise
    except (OSError, ValueError, TypeError, KeyError, AttributeError) as exc:
        raise UserError(
            f"{path}: not a valid pingrasp result ({type(exc).__name__}: {exc})"
        ) from None


def _g(x, unit: str = "", digits: int = 3) -> str:
    if x is None:
        return "n/a"
    return f"{float(x):.{digits}e}" + (f" {unit}" if unit else "")


def result_stem(name: str, result) -> str:
    """``<scenario>_<model>_<n_z>_<objective>`` (n_z 'all' for the full-joint model)."""
    nz = "all" if result.n_z is None else str(result.n_z)
    return f"{name}_{result.model}_{nz}_{result.objective}"


def format_summary(result, title: str | None = None) -> str:
    """The few lines ``solve`` and ``show`` print about a result."""
    if result.model == "full":
        model = "full-joint model"
    else:
        model = f"synergy model, n_z = {result.n_z}"
    head = f"{title}: " if title else ""
    lines = [
        f"{head}{model}, objective {result.objective}, N = {result.nodes} nodes, "
        f"hand '{result.hand}'",
        f"  status           {result.status} (IPOPT)",
        f"  converged        {'yes' if result.converged else 'NO'}",
        f"  J1               {_g(result.J1, 'm^2')}",
        f"  J2               {_g(result.J2)}",
        f"  iterations       {result.iterations}",
        f"  solve time       {result.solve_time:.3f} s",
        f"  build time       {result.build_time:.3f} s (NLP, once per structure)",
    ]
    v = result.verification or {}
    if v:
        lines.append(
            f"  contact gap      {_g(v.get('max_contact_gap'), 'm')} "
            "(coal, largest over the contact links)"
        )
        pen = v.get("penetrating_links") or []
        lines.append(
            f"  max penetration  {_g(v.get('max_penetration'), 'm')} "
            f"(coal, all links; penetrating: {listing(pen, 6)})"
        )
    return "\n".join(lines)


# -- solve -------------------------------------------------------------------------------------


def _scenario_hand(sc):
    """What names the scenario's hand for the default-basis lookup: its spec, else the hand."""
    from ..model.hand import HandSpec

    return HandSpec.load(sc.spec) if sc.spec else sc.hand


def cmd_solve(args) -> int:
    from ..study.scenario import Scenario
    from ..study.solver import Solver
    from ..synergies import find_synergies

    exports = _exporters(args.html, args.png)
    sc = Scenario.load(args.scenario)
    synergy_file = _synergy_path(args.synergy_file)
    changes = dict(
        objective=args.objective,
        nodes=args.nodes,
        non_penetration=args.non_penetration,
        hand=args.hand,
        spec=args.spec,
        synergy_file=None if synergy_file is None else str(synergy_file),
    )
    if args.full:
        changes["model"] = "full"
    elif args.n_z is not None:
        changes["n_z"] = args.n_z
    if args.hand and not args.spec:
        sc.spec = None  # the scenario's spec belongs to the scenario's hand
    sc = sc.replace(**changes)
    if (
        sc.model == "synergy"
        and find_synergies(None, sc.synergy_file, hand=_scenario_hand(sc)) is None
    ):
        raise _missing_matrix(
            "or solve without synergies, with the full-joint model: "
            f"pingrasp solve {args.scenario} --full"
        )
    solver = Solver()
    result = solver.solve(sc)
    print(format_summary(result, sc.name))
    stem = Path(args.out) / result_stem(sc.name, result)
    for path in result.save(stem):
        print(f"wrote {path}")
    hand = solver.hand(sc)
    for export, path, what in exports:
        written = export(result, path, hand=hand)
        print(f"wrote {written or path} ({what})")
    if not result.converged:
        print(
            f"pingrasp: the solve did not converge (IPOPT status {result.status}, "
            f"J1 = {_g(result.J1, 'm^2')}, J2 = {_g(result.J2)})",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return EXIT_OK


# -- sweep -------------------------------------------------------------------------------------


def cmd_sweep(args) -> int:
    from ..study.scenario import Scenario, resolve_scenario_path
    from ..synergies import find_synergies

    scenarios = []
    for g in args.grasps:
        if not resolve_scenario_path(g).is_file():
            raise UserError(f"--grasps: no scenario {g!r} (a .toml file or tripod, prismatic)")
        scenarios.append(Scenario.load(g))  # a malformed one fails now, not mid-sweep
    n_z_values = list(range(15, 0, -1)) if args.n_z is None else list(args.n_z)
    if not n_z_values and args.no_full:
        raise UserError("nothing to sweep: --n-z without values and --no-full")
    synergy_file = _synergy_path(args.synergy_file)
    if n_z_values and any(
        find_synergies(synergy_file, sc.synergy_file, hand=_scenario_hand(sc)) is None
        for sc in scenarios
    ):
        raise _missing_matrix(
            "or sweep the full-joint model only: pingrasp sweep --n-z (with no values)"
        )
    if n_z_values and synergy_file is None:
        # the sweep finds explicit, scenario and environment matrices itself; the hands'
        # default bases it is given, when the grasps agree on one
        given = [find_synergies(None, sc.synergy_file) for sc in scenarios]
        if all(g is None for g in given):
            found = {find_synergies(None, None, hand=_scenario_hand(sc)) for sc in scenarios}
            if len(found) > 1:
                raise UserError(
                    "the grasps' hands have different default synergy bases "
                    f"({', '.join(sorted(map(str, found)))}): sweep them one hand at a time, "
                    "or give --synergy-file"
                )
            synergy_file = found.pop()
        elif any(g is None for g in given):
            raise UserError(
                "some grasps name a synergy file and others rely on their hand's default "
                "basis: give --synergy-file"
            )
    mod = _module("study.sweep", "pingrasp sweep")
    out = Path(args.out)
    t0 = time.perf_counter()
    rows = mod.run_sweep(
        grasps=tuple(args.grasps),
        out_dir=out,
        n_z_values=n_z_values,
        objectives=tuple(args.objectives),
        include_full=not args.no_full,
        synergy_file=None if synergy_file is None else str(synergy_file),
        jobs=args.jobs,
        progress=True,
    )
    wall = time.perf_counter() - t0
    done = sum(bool(r.get("converged")) for r in rows)
    failed = [r.get("key", "?") for r in rows if r.get("error")]
    resumed = sum(bool(r.get("resumed")) for r in rows)
    print(
        f"{len(rows)} rows ({resumed} resumed from {out / 'rows'}), {done} converged, "
        f"{len(failed)} raised an error; {wall:.1f} s"
    )
    for key in failed:
        print(f"  error in {key} (see its row file)")
    mod.make_tables(rows, out, meta={"jobs": args.jobs, "wall_time_s": wall})
    plot = mod.objectives_plot(rows, out / "objectives.png")
    for grasp in dict.fromkeys(r.get("grasp") for r in rows if r.get("grasp")):
        print(f"table {grasp}: {out / (grasp + '.md')}  (and {grasp}.csv)")
    print(f"summary: {out / 'summary.json'}")
    print(f"plot: {plot}")
    return EXIT_FAILED if failed else EXIT_OK


# -- synergies derive --------------------------------------------------------------------------


def _derive_command(args, seed: int) -> str:
    """The command as recorded in the basis (no --jobs: the files do not depend on it)."""
    parts = ["pingrasp", "synergies", "derive", "--hand", str(args.hand)]
    if args.spec:
        parts += ["--spec", str(args.spec)]
    parts += ["--out", str(args.out)]
    if args.family:
        parts += ["--family", str(args.family)]
    parts += ["--seed", str(seed)]
    return " ".join(parts)


def cmd_synergies_derive(args) -> int:
    from ..model.hand import Hand
    from ..study.derive import Family, derive_synergies, write_basis

    if Path(args.out).suffix.lower() != ".csv":
        raise UserError(f"--out {args.out}: a derived basis is written as a .csv file")
    hand = Hand(args.hand, args.spec)
    family = Family.load(args.family)
    seed = family.seed if args.seed is None else args.seed
    n = family.n_grasps
    tty = sys.stderr.isatty()
    t0 = time.perf_counter()

    def progress(done: int, total: int, outcome: dict) -> None:
        if not tty:
            return
        width = 24
        fill = int(width * done / max(total, 1))
        verdict = "converged" if outcome.get("converged") else outcome.get("status", "?")
        el = int(time.perf_counter() - t0)
        text = (
            f"[{'#' * fill}{'.' * (width - fill)}] {done}/{total} {el // 60}:{el % 60:02d}  "
            f"#{outcome['index']} {outcome['grasp']}: {verdict}"
        )
        sys.stderr.write("\r" + text[:99].ljust(99))
        sys.stderr.flush()

    print(
        f"deriving the synergy basis of '{hand.name}' from family '{family.name}' "
        f"(up to {n} grasps, seed {seed}, {args.jobs} job(s))"
    )
    basis, report = derive_synergies(hand, family, seed=seed, jobs=args.jobs, progress=progress)
    if tty:
        sys.stderr.write("\n")
    for name, c in report.counts().items():
        print(f"  {name:<12} {c['converged']:3d} of {c['planned']:3d} grasps converged")
    for s in report.skipped:
        print(
            f"  {s['grasp']:<12} skipped: the spec has no role(s) {', '.join(s['missing_roles'])}"
        )
    print(
        f"  {report.converged} of {len(report.planned)} converged; "
        f"{basis.n_components} components (rank of the postures, {hand.n_joints} joints)"
    )
    cum = report.pca["cumulative"]
    shown = ", ".join(f"{k + 1}: {100 * c:.1f}%" for k, c in enumerate(cum[:6]))
    print(f"  cumulative variance explained by the first k components: {shown}")
    csv_path, side = write_basis(hand, basis, report, args.out, _derive_command(args, seed))
    print(f"wrote {csv_path} (basis) and {side} (provenance)")
    print(f"time {report.wall_time_s:.1f} s")
    return EXIT_OK


# -- show --------------------------------------------------------------------------------------


def cmd_show(args) -> int:
    exports = _exporters(args.html, args.png)
    result = _load_result(args.result)
    if not exports:
        name = (result.info or {}).get("scenario", {}).get("name") or Path(args.result).stem
        print(format_summary(result, name))
        return EXIT_OK
    for export, path, what in exports:
        written = export(result, path, hand=None)
        print(f"wrote {written or path} ({what})")
    return EXIT_OK


# -- analyse -----------------------------------------------------------------------------------


def cmd_analyse(args) -> int:
    from ..study.sweep import analyse_result

    result = _load_result(args.result)
    if result.contact_points is None or result.contact_normals is None:
        raise UserError(f"{args.result}: the result holds no contact points or normals")
    # quality.py wants normals INTO the object (the direction a finger pushes).  The result
    # stores each finger surface's OUTWARD normal at its contact point: pointing away from
    # the finger, that is into the object (J2 = 0 when it points at the centre), so it is
    # used as it is (pingrasp.sweep.analyse_result, shared with the sweep's tables).
    a = analyse_result(
        result, mu=args.mu, m=args.edges, normals=args.normals, compute_linf=not args.no_linf
    )
    names = ", ".join(result.contacts)
    print(f"{args.result}: {a['n_contacts']} contacts ({names}) on a {a['object']}")
    print(
        f"  friction mu = {a['mu']:g}, {a['n_edges']} cone edges; torques about the object "
        f"centre divided by L = {a['char_length']:g} m ({a['char_length_name']})"
    )
    which = "the fingers' normals" if args.normals == "finger" else "the object's normals"
    worst = a["normal_angle_max_deg"]
    print(f"  normals          {which}; finger vs object normals differ by up to {worst:.1f} deg")
    print(f"  force closure    {'yes' if a['force_closure'] else 'no'}")
    print(f"  epsilon L1       {a['epsilon_l1']:.4g} (signed margin {a['epsilon_l1_signed']:.3g})")
    linf = a["linf_computed"]
    if linf:
        print(
            f"  epsilon Linf     {a['epsilon_linf']:.4g} "
            f"(signed margin {a['epsilon_linf_signed']:.3g})"
        )
    else:
        why = "--no-linf" if args.no_linf else a["linf_skipped"]
        print(f"  epsilon Linf     not computed ({why})")
    print(f"  GWS volume L1    {a['gws_volume_l1']:.4g} N^6")
    if linf:
        print(f"  GWS volume Linf  {a['gws_volume_linf']:.4g} N^6")
    return EXIT_OK


def object_normals(obj, points: np.ndarray) -> np.ndarray:
    """Unit normals of the object's surface at ``points``, pointing into the object.

    See :func:`pingrasp.sweep.object_normals` (the one implementation).
    """
    from ..study.sweep import object_normals as normals

    return normals(obj, points)


# -- check-hand --------------------------------------------------------------------------------


def _hand_sources(arg: str, spec_arg: str | None):
    """(urdf path, HandSpec) as Hand() would find them, so check-hand can repair the spec."""
    from ..exceptions import HandFileError, SpecError
    from ..model.hand import HandSpec, resolve_hand_path

    path = resolve_hand_path(arg)
    if path.suffix == ".toml":
        spec = HandSpec.load(path)
        if spec.urdf is None:
            raise SpecError(path, "[hand] urdf = ... is required when loading from a spec")
        urdf = spec.urdf
        if spec_arg:
            spec = HandSpec.load(spec_arg)
    else:
        urdf = path
        if not urdf.is_file():
            raise HandFileError(urdf, "URDF file not found")
        if spec_arg:
            spec = HandSpec.load(spec_arg)
        elif urdf.with_suffix(".toml").is_file():
            spec = HandSpec.load(urdf.with_suffix(".toml"))
        else:
            spec = HandSpec(path=None)
    return urdf, spec


def _drop_joint(spec, name: str) -> list[str]:
    where = []
    if spec.synergy_map.pop(name, None) is not None:
        where.append("[synergy_map]")
    if spec.posture.pop(name, None) is not None:
        where.append("[posture]")
    n = len(spec.ratios)
    spec.ratios[:] = [r for r in spec.ratios if name not in (r.joint, r.reference)]
    if len(spec.ratios) != n:
        where.append("[[coordination.ratio]]")
    n = len(spec.bands)
    spec.bands[:] = [b for b in spec.bands if name not in (b.a, b.b)]
    if len(spec.bands) != n:
        where.append("[[coordination.band]]")
    return where


def _load_hand_checked(arg: str, spec_arg: str | None):
    """Load a hand; spec entries naming missing links/joints or geometry-less contact links
    are taken out (and reported as problems) so the rest can still be checked."""
    from ..model.hand import Hand

    urdf, spec = _hand_sources(arg, spec_arg)
    problems: list[str] = []
    for _ in range(200):
        try:
            return Hand(urdf, spec), problems
        except ContactGeometryError as exc:
            roles = [r for r, link in spec.contacts.items() if link == exc.link]
            if not roles:
                raise
            for r in roles:
                del spec.contacts[r]
            problems.append(f"contact role {', '.join(map(repr, roles))}: {exc}")
        except LinkNotFound as exc:
            roles = [r for r, link in spec.contacts.items() if link == exc.name]
            if not roles:
                raise
            for r in roles:
                del spec.contacts[r]
            problems.append(
                f"contact role {', '.join(map(repr, roles))} names link {exc.name!r}, "
                "which the URDF does not have"
            )
        except JointNotFound as exc:
            where = _drop_joint(spec, exc.name)
            if not where:
                raise
            problems.append(
                f"the spec names joint {exc.name!r} (in {', '.join(where)}), "
                "which the URDF does not have"
            )
    raise UserError(f"{arg}: too many problems in the hand spec to check it")  # pragma: no cover


def _urdf_joints(path: Path) -> dict[str, tuple[str, str]]:
    """URDF joint name -> (type, axis) as written in the file."""
    out = {}
    for j in ET.parse(path).getroot().iter("joint"):
        axis = j.find("axis")
        xyz = axis.get("xyz", "1 0 0") if axis is not None else "1 0 0"
        try:
            text = ", ".join(f"{float(c):.3g}" for c in xyz.split())
        except ValueError:
            text = xyz
        out[j.get("name")] = (j.get("type", "?"), f"[{text}]")
    return out


def _deg(x: float) -> str:
    return f"{math.degrees(x):7.1f}" if math.isfinite(x) else "    inf"


def _rad(x: float) -> str:
    return f"{x:7.3f}" if math.isfinite(x) else "    inf"


def cmd_check_hand(args) -> int:
    from ..synergies import (
        default_synergy_path,
        find_synergies,
        is_hand_basis,
        map_onto_hand,
        read_synergies,
    )

    hand, problems = _load_hand_checked(args.urdf, args.spec)
    m, spec = hand.model, hand.spec
    lower, upper = hand.lower, hand.upper
    print(f"hand '{hand.name}'")
    print(f"  URDF  {hand.urdf_path}")
    print(f"  spec  {spec.path if spec.path is not None else 'none'}")
    nj = hand.n_joints
    print(f"  nq = {m.nq} (7 wrist: position + quaternion, {m.nq - 7} joints)")
    print(f"  nv = {m.nv} (6 wrist: twist, {nj} joint coordinates)")

    urdf_joints = _urdf_joints(hand.urdf_path)
    print(f"\njoints ({len(hand.joint_names)}), limits in rad and deg:")
    print(f"  {'name':<18} {'type':<10} {'axis':<18} {'lower':>7} {'upper':>7}  (deg)")
    for name in hand.joint_names:
        kind, axis = urdf_joints.get(name, ("?", "?"))
        j = m.joints[m.getJointId(name)]
        if j.nv == 1:
            k = hand.v_index(name)
            lo, hi = lower[k], upper[k]
            lim = f"{_rad(lo)} {_rad(hi)}  ({_deg(lo)} {_deg(hi)})"
        else:
            lim = f"({j.nv} DoF)"
        print(f"  {name:<18} {kind:<10} {axis:<18} {lim}")
    unlimited = [
        n for n in hand.joint_names if n in urdf_joints and urdf_joints[n][0] == "continuous"
    ]
    if unlimited:
        print(f"  (continuous, no limits: {listing(unlimited, 6)})")

    print(f"\ncontact surfaces ({len(hand.contact_surfaces)}):")
    for role, s in hand.contact_surfaces.items():
        print(
            f"  {role:<8} link {s.link:<16} {s.kind:<9} radius {s.radius:.4f} m, "
            f"half-length {s.half_length:.4f} m"
        )
    if not spec.contacts and not hand.contact_surfaces:
        problems.append(
            "the spec defines no contact roles ([contacts]): scenarios must name links directly"
        )

    print("\nsynergy mapping:")
    own = False  # the basis checked is the hand's own (rows = its joints: no map needed)
    path = _synergy_path(args.synergy_file) if args.synergy_file else find_synergies()
    origin = ""
    if path is None:
        try:
            path = default_synergy_path(spec)
            origin = " (the hand's default basis, [synergies] default)"
        except PingraspError as exc:
            problems.append(f"default synergy basis: {exc}")
    if path is None:
        print(
            "  no synergy matrix (give --synergy-file FILE or set PINGRASP_SYNERGIES): "
            "mapping not checked"
        )
    else:
        basis = read_synergies(path)
        print(
            f"  matrix {basis.source}{origin}: {basis.n_joints} joints x "
            f"{basis.n_components} components"
        )
        own = is_hand_basis(basis, hand)
        try:
            mapped = map_onto_hand(basis, hand)
        except PingraspError as exc:
            problems.append(f"synergy mapping: {exc}")
            mapped = None
        if mapped is not None:
            _print_mapping(hand, mapped, problems)

    not_in_map = [n for n in hand.joint_names if n not in spec.synergy_map]
    if not_in_map and not own:
        problems.append(
            f"{len(not_in_map)} joint(s) not in the spec's [synergy_map] (the synergies never "
            f"move them): {listing(not_in_map, 8)}"
        )

    _print_coordination(hand, problems)

    # the full model starts from the rest posture; rest_posture() clips it to the limits
    for name, value in spec.posture.items():
        k = hand.v_index(name)
        if not lower[k] <= value <= upper[k]:
            problems.append(
                f"[posture] {name} = {value:.4f} rad is outside its limits "
                f"[{lower[k]:.4f}, {upper[k]:.4f}] rad (it is clipped)"
            )

    if problems:
        print(f"\nproblems ({len(problems)}):")
        for p in problems:
            print(f"  - {p}")
        return EXIT_FAILED
    print("\nno problems found")
    return EXIT_OK


def _print_mapping(hand, mapped, problems: list[str]) -> None:
    from ..synergies import is_hand_basis

    spec, lower, upper = hand.spec, hand.lower, hand.upper
    own = mapped.basis is not None and is_hand_basis(mapped.basis, hand)
    n_rows = mapped.basis.n_joints if mapped.basis is not None else 0
    used = n_rows - len(mapped.dropped)
    print(f"  {used} of {n_rows} matrix rows read by the hand; mean posture [rad] vs limits:")
    for name in hand.joint_names:
        k = hand.v_index(name)
        link = spec.synergy_map.get(name)
        mean = mapped.mean[k]
        inside = lower[k] - 1e-12 <= mean <= upper[k] + 1e-12
        if name in mapped.unmapped:
            src = "(unmapped: rest posture)"
        elif own:
            src = "<- the same joint (own basis)"
        else:
            sign = "-" if link.sign < 0 else ""
            off = f" {link.offset:+.3f}" if link.offset else ""
            src = f"<- {sign}{link.synergy}{off}"
        flag = "inside" if inside else "OUTSIDE"
        print(
            f"  {name:<18} {src:<34} mean {mean:7.3f} in [{lower[k]:.3f}, {upper[k]:.3f}]: {flag}"
        )
        if not inside:
            problems.append(
                f"the synergy mean posture of {name} ({mean:.4f} rad = "
                f"{math.degrees(mean):.1f} deg) is outside its limits [{lower[k]:.4f}, "
                f"{upper[k]:.4f}] rad: synergy solves start outside the limits and fail"
            )
    print(f"  dropped matrix rows (no hand joint reads them): {listing(mapped.dropped, 8)}")
    print(f"  unmapped hand joints (zero rows): {listing(mapped.unmapped, 8)}")
    rows = set(mapped.basis.joint_names) if mapped.basis is not None else set()
    missing = [n for n, link in spec.synergy_map.items() if link.synergy not in rows]
    if own:  # the [synergy_map] is for matrices of other hands
        missing = []
    for n in missing:
        problems.append(
            f"[synergy_map] {n} reads {spec.synergy_map[n].synergy!r}, which the matrix "
            "does not have"
        )


def _print_coordination(hand, problems: list[str]) -> None:
    spec, lower, upper = hand.spec, hand.lower, hand.upper
    rest = hand.rest_posture()
    print("\ncoordination constraints (full-joint model, at every node):")
    if not spec.ratios and not spec.bands:
        print("  none")
    for r in spec.ratios:
        print(f"  {r.joint} = {r.ratio:.4f} * {r.reference}")
        a, b = hand.v_index(r.joint), hand.v_index(r.reference)
        reach = sorted((r.ratio * lower[b], r.ratio * upper[b]))
        if reach[1] < lower[a] - 1e-12 or reach[0] > upper[a] + 1e-12:
            problems.append(
                f"ratio {r.joint} = {r.ratio:g} * {r.reference} cannot hold within the joint limits"
            )
        if abs(rest[a] - r.ratio * rest[b]) > 1e-9:
            problems.append(
                f"the rest posture (start of the full model) breaks {r.joint} = "
                f"{r.ratio:g} * {r.reference}: {rest[a]:.4f} vs {r.ratio * rest[b]:.4f} rad"
            )
    for band in spec.bands:
        print(
            f"  |{band.a} - {band.b}| <= {band.max_difference:.4f} rad "
            f"({math.degrees(band.max_difference):.1f} deg)"
        )
        a, b = hand.v_index(band.a), hand.v_index(band.b)
        if abs(rest[a] - rest[b]) > band.max_difference + 1e-9:
            problems.append(
                f"the rest posture (start of the full model) breaks |{band.a} - {band.b}| <= "
                f"{band.max_difference:g} rad"
            )
