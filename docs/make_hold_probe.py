"""Probe the hold rows the sweep does not converge: many starts each, and what binds.

    python docs/make_hold_probe.py [--grasps K] [--jobs J]
    # writes docs/results/hold/probe.csv and probe.md (~10 min with K = 16, J = 2)

The hold sweep (docs/results/hold) solves each row from its scenario's start and up to
16 sampled ones.  For every row of the committed sweep that did not converge and has
n_z >= 3 (the rows issue 15 asks for), this runs a plan of K other starts
(``pingrasp.plan``: approach directions, wrist roll, stand-off and posture sampled from
seed 0, N = 1, hold mode) and reports how many converged, the smallest J1 over the K
attempts and which constraints are active in that best attempt (the joints within 0.1
degree of a limit, the largest pad angle against its half-angle).

Then it takes the rows apart, from the same K starts:

* *pads close*: the hold problem's first stage alone
  (:meth:`~pingrasp.nlp.problem.GraspProblem.closing_solution`: the contacts on their
  pads, J1 and J2, no separating planes, no forces): how many converge, and at those
  grasps the links of the hand that lie inside the object (coal, deeper than 1 mm in at
  least half of them, with their median depth);
* *pads and planes*: the first two stages, the forces still off
  (:meth:`~pingrasp.nlp.problem.GraspProblem.unforced_solution`): how many converge, and
  how many of those grasps are in force closure (the grasp analysis);
* *touch with planes*: the row's problem without pads and forces (``grasp = "touch"``,
  non-interpenetration at the final node): how many converge, and the median of their
  largest pad angle;
* *light*: the hold problem from the row's scenario start against a hundredth of its
  disturbances (whether the forces' size binds, or force closure itself).

The equations do not bound the rows: a closed tangential contact of a digit with a
smooth object is one equation (the digit's surface point on the object: J1's residual
vanishes on a surface, a codimension-1 set) plus two (J2: the normals oppose) against
the point's two coordinates on the digit, one net equation per contact, so the grasps of
a row form a set of dimension 6 + n_z - n_c (the column *dim*) before any inequality
(joint limits, pads, non-interpenetration, forces) cuts it.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(REPO))
SANTELLO = REPO.parent / "shared" / "data" / "santello_synergies.csv"
HOLD = DOCS / "results" / "hold"
OUT_CSV = HOLD / "probe.csv"
OUT_MD = HOLD / "probe.md"
AT_LIMIT = math.radians(0.1)  # a joint this close to a limit is on it
PAD_EDGE = 0.01  # degrees: a pad angle this close to its half-angle is on the pad's edge


def failed_rows(least_nz: int = 3) -> list[tuple[str, int | None]]:
    """(grasp, n_z or None for the full model) of each committed hold row that did not converge."""
    from pingrasp.study.sweep import parse_row_stem

    summary = json.loads((HOLD / "summary.json").read_text())
    rows = []
    for r in summary["not_converged"]:
        grasp, _model, n, _objective = parse_row_stem(r["row"])
        if n is None or n >= least_nz:
            rows.append((grasp, n))
    return rows


def dimension(n_z: int | None, n_joints: int, n_contacts: int) -> int:
    """6 + n_z - n_c: the dimension of the closed, tangent contact sets before inequalities."""
    return 6 + (n_joints if n_z is None else n_z) - n_contacts


LIGHT = 0.01  # the light disturbances' share of the row's (the object's mass x 0.01)


def taken_apart(sc, k: int) -> dict:
    """The stages before the forces and the touch problem with planes from the plan's k
    starts (``sc``: the plan's scenario of the row,
    :func:`~pingrasp.study.plan.settings.load_plan`)."""
    import statistics

    from pingrasp.analysis.binding import INSIDE, KINDS, what_binds
    from pingrasp.analysis.pads import pad_angles
    from pingrasp.study.solver import Solver
    from pingrasp.study.sweep.run import restart_starts

    solver = Solver()
    prob, obj = solver.problem(sc), sc.make_object()
    touch = sc.replace(grasp="touch", non_penetration="final")
    stages, touched = [], []
    for start in restart_starts(solver, sc, k):  # seed 0: the plan's starts above
        q0 = solver.start_configuration(sc, start)
        stages.append(what_binds(prob, obj, q0, n_z=sc.n_z, objective=sc.objective))
        other = solver.solve_from(touch, start)
        if other.converged:
            touched.append(pad_angles(prob.hand, other.contact_links,
                                      other.contact_coordinates)["max_deg"])  # fmt: skip
    # the forces' share: the hold problem against disturbances LIGHT times the row's
    light = replace(sc.hold, mass=sc.hold.mass * LIGHT)
    feather = solver.solve(sc.replace(hold=light))
    closed = [b for b in stages if b.closing_converged]
    unforced = [b for b in stages if b.unforced_converged]
    n = len(closed)
    links = {link for b in closed for link in b.depths}
    inside = {
        link: statistics.median(b.depths.get(link, 0.0) for b in closed) for link in links
        if 2 * sum(b.depths.get(link, 0.0) > INSIDE for b in closed) >= n
    }  # fmt: skip
    return {
        "pads_close": n,
        "pads_best_J1_m2": min(b.closing_J1_m2 for b in stages),
        "pads_max_depth_mm": (
            1e3 * statistics.median(max(b.depths.values(), default=0.0) for b in closed)
            if n
            else None
        ),  # fmt: skip
        "inside_links": " ".join(
            f"{link}={1e3 * d:.0f}" for link, d in sorted(inside.items(), key=lambda kv: -kv[1])
        ),  # fmt: skip
        "unforced_converged": len(unforced),
        "unforced_force_closure": sum(bool(b.force_closure) for b in unforced),
        "binding": " ".join(
            f"{kind}={sum(b.kind == kind for b in stages)}"
            for kind in KINDS
            if any(b.kind == kind for b in stages)
        ),  # fmt: skip
        "light_converged": bool(feather.converged),
        "light_J1_m2": feather.J1,
        "touch_planes_converged": len(touched),
        "touch_planes_pad_angle_deg": statistics.median(touched) if touched else None,
    }


def probe(k: int, jobs: int, out: Path) -> list[dict]:
    """One plan of k attempts per failed row; a row of the table per failed row."""
    from pingrasp.result import GraspResult
    from pingrasp.study.plan import plan_many
    from pingrasp.study.plan.index import grasp_stem
    from pingrasp.study.plan.settings import load_plan
    from pingrasp.study.provenance import code_digest
    from pingrasp.study.scenario import Scenario

    todo = failed_rows()
    scenarios = []
    for grasp, nz in todo:
        base = Scenario.load(grasp)
        model = {"model": "full"} if nz is None else {"n_z": nz}
        sc = base.replace(name=f"{grasp}_{nz or 'full'}", grasp="hold", **model)
        sc.path = None  # a plan names a scenario's folder by its file: one folder per row here
        scenarios.append(sc)
    sets = plan_many(scenarios, k, seed=0, out=out, jobs=jobs, gallery=0, progress=True)
    digest = code_digest()
    rows = []
    for (grasp, nz), sc, gs in zip(todo, scenarios, sets, strict=True):
        hand = sc.load_hand()
        done = [
            r for r in gs.rows if isinstance(r.get("J1_m2"), float) and math.isfinite(r["J1_m2"])
        ]
        best = min(done, key=lambda r: r["J1_m2"]) if done else None
        result = GraspResult.load(grasp_stem(gs.folder, best["id"])) if best else None
        pad = best.get("pad_angle_max_deg") if best else None
        half = math.degrees(max(hand.spec.pad_for(c, hand.spec.contacts.get(c, c)).half_angle
                   for c in sc.contacts))  # fmt: skip
        rows.append({
            "grasp": grasp, "n_z": "full" if nz is None else nz, "contacts": len(sc.contacts),
            "dimension": dimension(nz, len(hand.joint_names), len(sc.contacts)),
            "attempts": len(gs.rows), "converged": sum(bool(r.get("converged")) for r in gs.rows),
            "best_J1_m2": best["J1_m2"] if best else float("nan"),
            "best_J2": best.get("J2") if best else float("nan"),
            "best_status": best["status"] if best else "none",
            "pad_angle_max_deg": pad,
            "pad_on_edge": bool(pad is not None and pad >= half - PAD_EDGE),
            "joints_at_limits": " ".join(
                f"{name}={math.degrees(v):.1f}"
                for name, _, v in hand.joints_at_limits(result.q_final, AT_LIMIT)
            ) if result else "",
            **taken_apart(load_plan(sc)[0], k),
            "code_digest": digest,
        })  # fmt: skip
        r = rows[-1]
        print(f"{grasp:8s} n_z={r['n_z']!s:4s} dim {r['dimension']:3d}: {r['converged']} of "
              f"{r['attempts']} converged, best J1 {r['best_J1_m2']:.2e}; pads close "
              f"{r['pads_close']}, inside: {r['inside_links'] or '-'}; touch with planes "
              f"{r['touch_planes_converged']}", flush=True)  # fmt: skip
    return rows


def markdown(rows: list[dict], k: int) -> str:
    """The committed table with its caption."""
    lines = [
        "# Hold rows that do not converge, probed from many starts\n",
        f"Made by `python docs/make_hold_probe.py --grasps {k}` (code digest "
        f"`{rows[0]['code_digest'][:12]}`). Each failed hold row with n_z >= 3, from {k} "
        "sampled starts (seed 0, N = 1): *hold* the hold problem (a plan), with the best "
        "attempt's J1, largest pad angle and joints within 0.1 deg of a limit; *pads close* "
        "its first stage alone (contacts on the pads, no planes, no forces: "
        "`GraspProblem.closing_solution`), with the median over those grasps of the deepest "
        "hand link in the object and the links deeper than 1 mm in at least half of them "
        "(median depth [mm]); *pads and planes* the first two stages, the forces still off "
        "(`GraspProblem.unforced_solution`), and how many of those grasps are in force closure "
        "(the analysis, mu 0.5, 8 edges); *touch with planes* the row without pads and forces "
        '(grasp = "touch", non-interpenetration at the final node), with the median over '
        "its converged grasps of the largest pad angle; *light* the hold problem from the "
        "row's scenario start (N = 1) against disturbances of a hundredth of the weight. "
        "*what binds* counts the starts by the first stage that fails "
        "(`pingrasp.analysis.binding.what_binds`, as `pingrasp solve` reports it). "
        "*dim* = 6 + n_z - n_c, "
        "the dimension of the closed tangent contact sets before any inequality (one net "
        "equation per contact; docs/formulation.md).\n",
        "| grasp | n_z | dim | hold: converged | hold: best J1 [m^2] | hold: largest pad "
        "angle [deg] | hold: joints at a limit [deg] | pads close | pads: best J1 [m^2] | "
        "pads: deepest link [mm] | pads: links inside the object [mm] | pads and planes: converged "
        "| pads and planes: in force closure | touch with planes: "
        "converged | touch with planes: largest pad angle [deg] | light: J1 [m^2] | what binds "
        "(starts) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        pad = "" if r["pad_angle_max_deg"] is None else f"{r['pad_angle_max_deg']:.1f}"
        pad += " (edge)" if r["pad_on_edge"] else ""
        depth = "-" if r["pads_max_depth_mm"] is None else f"{r['pads_max_depth_mm']:.1f}"
        angle = r["touch_planes_pad_angle_deg"]
        touch_pad = "-" if angle is None else f"{angle:.0f}"
        light = " (converged)" if r["light_converged"] else ""
        lines.append(f"| {r['grasp']} | {r['n_z']} | {r['dimension']} | "
                     f"{r['converged']} of {r['attempts']} | {r['best_J1_m2']:.2e} | {pad} | "
                     f"{r['joints_at_limits'] or '-'} | {r['pads_close']} of {k} | "
                     f"{r['pads_best_J1_m2']:.1e} | {depth} | {r['inside_links'] or '-'} | "
                     f"{r['unforced_converged']} of {k} | {r['unforced_force_closure']} | "
                     f"{r['touch_planes_converged']} of {k} | {touch_pad} | "
                     f"{r['light_J1_m2']:.1e}{light} | {r['binding']} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grasps", type=int, default=16, help="starts per failed row (default 16)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--keep", help="plan into this folder (default: a temporary one)")
    args = ap.parse_args(argv)
    os.environ.setdefault("PINGRASP_SYNERGIES", str(SANTELLO))
    if args.keep:
        rows = probe(args.grasps, args.jobs, Path(args.keep))
    else:
        with tempfile.TemporaryDirectory(prefix="pingrasp-probe-") as tmp:
            rows = probe(args.grasps, args.jobs, Path(tmp))
    with OUT_CSV.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    OUT_MD.write_text(markdown(rows, args.grasps))
    print(f"wrote {OUT_CSV} and {OUT_MD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
