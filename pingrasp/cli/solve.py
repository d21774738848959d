"""``pingrasp solve SCENARIO``: one grasp, saved and summarised."""

from __future__ import annotations

import dataclasses
import sys

from ..modes import Grasp, HandModel, Planes
from .common import EXIT_FAILED, EXIT_OK, exporters, missing_matrix, synergy_path, writable_dir
from .format import format_summary, result_stem, sci


def scenario_of(args):
    """The scenario file with the command line's changes (validated)."""
    from ..study.scenario import Scenario

    sc = Scenario.load(args.scenario)
    synergy_file = synergy_path(args.synergy_file)
    planes = args.non_penetration
    changes = dict(
        objective=args.objective,
        nodes=args.nodes,
        non_penetration=None if planes is None else Planes.parse(planes, "--non-penetration"),
        hand=args.hand,
        spec=args.spec,
        synergy_file=None if synergy_file is None else str(synergy_file),
    )
    if getattr(args, "hold", False):
        changes["grasp"] = Grasp.HOLD
    if getattr(args, "residual", None) is not None:
        changes["bounds"] = dataclasses.replace(sc.bounds, residual=args.residual)
    if getattr(args, "residual_joints", None) is not None:
        bounds = changes.get("bounds", sc.bounds)
        changes["bounds"] = dataclasses.replace(bounds, residual_joints=args.residual_joints)
    if getattr(args, "dynamics", False):
        changes["dynamics"] = True
    changes["duration"] = getattr(args, "duration", None)
    if args.full:
        changes["model"] = HandModel.FULL
    elif args.n_z is not None:
        changes["n_z"] = args.n_z
    if args.hand and not args.spec:
        sc.spec = None  # the scenario's spec belongs to the scenario's hand
    return sc.replace(**changes)


def run(args) -> int:
    from ..study.solver import Solver

    exports = exporters(args.html, args.png)
    out = writable_dir(args.out, "--out")
    sc = scenario_of(args)
    if sc.model == HandModel.SYNERGY and sc.synergy_source() is None:
        raise missing_matrix(
            "or solve without synergies, with the full-joint model: "
            f"pingrasp solve {args.scenario} --full"
        )
    solver = Solver()
    if sc.make_object().kind == "mesh":  # its smooth surface's fit error, before the solve
        print(f"object: {sc.make_object().describe()}")
    result = solver.solve(sc)
    print(format_summary(result, sc.name))
    why = binding(solver, sc, result)
    held = None
    if getattr(args, "simulate", False):
        result, held = simulated(result, sc.name)
    for path in result.save(out / result_stem(sc.name, result)):
        print(f"wrote {path}")
    hand = solver.hand(sc)
    for export, path, what in exports:
        written = export(result, path, hand=hand)
        print(f"wrote {written or path} ({what})")
    if not result.converged:
        print(f"pingrasp: {not_converged(result)}", file=sys.stderr)
        if why is not None:
            print(f"pingrasp: why: {why.sentence()}", file=sys.stderr)
            if sc.model == HandModel.SYNERGY and sc.bounds.residual == 0:
                print(RESIDUAL_HINT, file=sys.stderr)
        return EXIT_FAILED
    if held is False:
        print("pingrasp: the grasp converged, but the object slips in the MuJoCo hold test",
              file=sys.stderr)  # fmt: skip
        return EXIT_FAILED
    return EXIT_OK


#: what a synergy hold solve that fails may try (docs/formulation.md, "Hold": how far off
#: the synergies a failing row must go)
RESIDUAL_HINT = (
    "pingrasp: hint: a posture a few degrees off the synergies may hold: --residual 0.1 "
    "lets each joint lie up to 0.1 rad off them (docs/formulation.md, 'Hold')"
)


def binding(solver, sc, result):
    """What stops a hold grasp whose NLP did not converge (its stages solved one by one,
    :func:`~pingrasp.analysis.binding.what_binds`, stored in ``result.info["binding"]``),
    else None."""
    from ..analysis.binding import what_binds

    if result.converged or sc.grasp != Grasp.HOLD or sc.dynamics:
        return None
    if (result.info or {}).get("nlp_converged"):
        return None  # the NLP's grasp exists; a check after it failed (said on its own)
    prob = solver.problem(sc)
    q0 = sc.initial_configuration(prob.hand, prob.synergies)
    why = what_binds(prob, sc.make_object(), q0, n_z=sc.n_z, objective=sc.objective)
    result.info["binding"] = why.to_dict()
    return why


def simulated(result, name: str):
    """The result with its MuJoCo hold test (printed as ``simulate`` prints it), and
    whether the object held."""
    import dataclasses

    from ..sim import simulate
    from .simulate import print_report

    report = simulate(result)
    print_report(f"{name} (MuJoCo hold test)", report)
    return dataclasses.replace(result, simulation=report.to_dict()), bool(report.success)


def not_converged(result) -> str:
    """Why the result is not a grasp: the NLP did not converge, or coal's check failed."""
    check = (result.info or {}).get("coal_check") or {}
    if (result.info or {}).get("nlp_converged") and check.get("passed") is False:
        return "the solve converged, but coal's check of the grasp failed: " + "; ".join(
            check.get("failures") or ["?"]
        )
    return (
        f"the solve did not converge (IPOPT status {result.status}, "
        f"J1 = {sci(result.J1, 'm^2')}, J2 = {sci(result.J2)})"
    )
