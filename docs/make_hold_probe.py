"""Probe the hold rows the sweep does not converge: many starts each, and what binds.

    python docs/make_hold_probe.py [--grasps K] [--jobs J]
    # writes docs/results/hold/probe.csv and probe.md (~10 min with K = 16, J = 2)

The hold sweep (docs/results/hold) solves each row from one start, the scenario's.
A row that fails there may fail from that start only.  For every row of the committed
sweep that did not converge and has n_z >= 3 (the rows issue 15 asks for), this runs
a plan of K starts (``pingrasp.plan``: approach directions, wrist roll, stand-off and
posture sampled from seed 0, N = 1, hold mode) and reports how many converged, the
smallest J1 over the K attempts, which constraints are active in that best attempt (the
joints within 0.1 degree of a limit, the largest pad angle against its half-angle), and
the count of equations against unknowns of a closed smooth contact set:

    unknowns  6 (wrist) + n_z (amplitudes) + 2 n_c (a contact point on each surface)
    equations 3 n_c (J1 = 0: the points coincide) + 2 n_c (J2 = 0: the normals oppose)

so the grasps of a row form a set of dimension 6 + n_z - 3 n_c before any inequality
(joint limits, pads, non-interpenetration, force closure) cuts it: a finite set of
points at n_z = 3 for three contacts, none generically for four contacts below n_z = 6.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import tempfile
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
    summary = json.loads((HOLD / "summary.json").read_text())
    rows = []
    for r in summary["not_converged"]:
        grasp, model, nz, _objective = r["row"].split("__")
        n = None if model == "full" else int(nz.removeprefix("nz"))
        if n is None or n >= least_nz:
            rows.append((grasp, n))
    return rows


def dimension(n_z: int | None, n_joints: int, n_contacts: int) -> int:
    """6 + n_z - 3 n_c: the dimension of the closed, tangent contact sets before inequalities."""
    return 6 + (n_joints if n_z is None else n_z) - 3 * n_contacts


def probe(k: int, jobs: int, out: Path) -> list[dict]:
    """One plan of k attempts per failed row; a row of the table per failed row."""
    import make_results as mr  # beside this script: its active_limits, the sweeps' diagnosis

    from pingrasp.result import GraspResult
    from pingrasp.study.plan import plan_many
    from pingrasp.study.plan.index import grasp_stem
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
                for name, _, v in mr.active_limits(result.q_final, hand, AT_LIMIT)
            ) if result else "",
            "code_digest": digest,
        })  # fmt: skip
        print(f"{grasp:8s} n_z={rows[-1]['n_z']!s:4s} dim {rows[-1]['dimension']:3d}: "
              f"{rows[-1]['converged']} of {rows[-1]['attempts']} converged, best J1 "
              f"{rows[-1]['best_J1_m2']:.2e}, at limits: {rows[-1]['joints_at_limits']}",
              flush=True)  # fmt: skip
    return rows


def markdown(rows: list[dict], k: int) -> str:
    """The committed table with its caption."""
    lines = [
        "# Hold rows that do not converge, probed from many starts\n",
        f"Made by `python docs/make_hold_probe.py --grasps {k}` (code digest "
        f"`{rows[0]['code_digest'][:12]}`). Each failed hold row with n_z >= 3: a plan of "
        f"{k} sampled starts (seed 0, N = 1); *dim* = 6 + n_z - 3 n_c, the dimension of "
        "the closed tangent contact sets before any inequality; the best attempt's "
        "joints within 0.1 deg of a limit and its largest pad angle.\n",
        "| grasp | n_z | contacts | dim | converged | best J1 [m^2] | best J2 | "
        "largest pad angle [deg] | joints at a limit in the best attempt [deg] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        pad = "" if r["pad_angle_max_deg"] is None else f"{r['pad_angle_max_deg']:.1f}"
        pad += " (edge)" if r["pad_on_edge"] else ""
        lines.append(f"| {r['grasp']} | {r['n_z']} | {r['contacts']} | {r['dimension']} | "
                     f"{r['converged']} of {r['attempts']} | {r['best_J1_m2']:.2e} | "
                     f"{r['best_J2']:.2e} | {pad} | {r['joints_at_limits'] or '-'} |")  # fmt: skip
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
