"""The reach as optimal control (issue 18): the committed results, their table and figures.

    python docs/make_ocp.py [--nodes 50] [--out docs/results/ocp]

Solves the OCP (``dynamics = true``, ``duration`` 0.8 s, implicit Euler, joint or
synergy torques: docs/formulation.md, "The reach as optimal control") of the tripod and
the prismatic grasps with the full joint model and with Santello's n_z = 15, 10, 5, 3
synergies at N nodes, non-interpenetration at the final node, and writes:

* ``OUT/ocp.csv``: one row per case (converged, J1, J2, coal penetration at the final
  node, effort, iterations, OCP solve time, variables, constraints, the code digest);
  a case that fails is a row that says so;
* ``OUT/<grasp>_<model>.json/.npz``: each result (its time grid, velocities, torques;
  the hand's URDF named relative to the repository);
* ``OUT/<grasp>_<model>_{angles,velocities,torques,wrist}.png`` for n_z = 5 and the full
  model: joint angles, velocities and torques over time, and the wrist speed against
  the minimum-jerk profile of human reaching (pingrasp.analysis.reach);
* ``OUT/ocp.md``: the table (included in docs/formulation.md by hand-written prose that
  quotes it; the numbers are this file's).

Santello's matrix from $PINGRASP_SYNERGIES or ../shared/data/.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pingrasp.study.provenance import code_digest  # noqa: E402
from pingrasp.study.scenario import Scenario  # noqa: E402
from pingrasp.study.solver import Solver  # noqa: E402

DEFAULT_CSV = REPO.parent / "shared" / "data" / "santello_synergies.csv"
MODELS = ("full", "15", "10", "5", "3")
FIGURES = ("full", "5")  # the models whose time histories are drawn
COLUMNS = ("grasp", "model", "nodes", "duration_s", "converged", "status", "J1_m2", "J2",
           "max_penetration_m", "effort", "iterations", "ocp_solve_time_s", "n_variables",
           "n_constraints", "code_digest")  # fmt: skip


def case(grasp: str, model: str, nodes: int, csv_path: str) -> Scenario:
    sc = Scenario.load(grasp).replace(nodes=nodes, non_penetration="final", dynamics=True)
    if model == "full":
        return sc.replace(model="full")
    return sc.replace(n_z=int(model), synergy_file=csv_path)


def row_of(grasp: str, model: str, sc: Scenario, r, ocp, digest: str) -> dict:
    info = r.info
    return {
        "grasp": grasp, "model": model, "nodes": sc.nodes, "duration_s": sc.duration,
        "converged": bool(r.converged), "status": r.status, "J1_m2": r.J1, "J2": r.J2,
        "max_penetration_m": r.verification.get("max_penetration"),
        "effort": info.get("dynamics", {}).get("effort"), "iterations": info.get("ocp_iterations"),
        "ocp_solve_time_s": info.get("ocp_solve_time"),
        "n_variables": ocp.n_variables, "n_constraints": ocp.n_constraints,
        "code_digest": digest,
    }  # fmt: skip


def figures(hand, r, out: Path, prefix: str) -> list[Path]:
    from pingrasp.viz.figures import reach_figures

    # implicit Euler: the torque of step n -> n+1 acts up to node n+1; drawn at the
    # nodes, the first step's repeated at t = 0
    tau = np.asarray(r.torques)
    tau = np.vstack([tau[:1], tau])
    return reach_figures(hand, np.asarray(r.times), np.asarray(r.trajectory), out,
                         v=np.asarray(r.velocities), tau=tau, prefix=prefix,
                         title=f"{prefix.replace('_', ' ')}: optimal-control reach")  # fmt: skip


def write_csv(rows: list[dict], path: Path) -> None:
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)  # each row kept as soon as it is computed


def table(rows: list[dict]) -> str:
    out = ["| grasp | model | converged | J1 [m^2] | J2 | penetration [m] | effort | "
           "iterations | solve [s] | variables | constraints |", "|" + "---|" * 11]  # fmt: skip
    for r in rows:
        pen = r["max_penetration_m"]
        eff = "" if r["effort"] is None else f"{r['effort']:.3g}"
        out.append(
            f"| {r['grasp']} | {r['model']} | {'yes' if r['converged'] else '**no**'} | "
            f"{r['J1_m2']:.1e} | {r['J2']:.1e} | {'' if pen is None else f'{pen:.1e}'} | "
            f"{eff} | {r['iterations']} | {r['ocp_solve_time_s']:.1f} | {r['n_variables']} | "
            f"{r['n_constraints']} |"
        )
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=50)
    ap.add_argument("--grasps", nargs="+", default=["tripod", "prismatic"])
    ap.add_argument("--models", nargs="+", default=list(MODELS))
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "results" / "ocp")
    args = ap.parse_args(argv)
    csv_path = os.environ.get("PINGRASP_SYNERGIES") or str(DEFAULT_CSV)
    args.out.mkdir(parents=True, exist_ok=True)
    solver, digest, rows = Solver(), code_digest(), []
    for grasp in args.grasps:
        for model in args.models:
            sc = case(grasp, model, args.nodes, csv_path)
            t0 = time.perf_counter()
            r = solver.solve(sc)
            ocp = solver.ocp(sc)
            rows.append(row_of(grasp, model, sc, r, ocp, digest))
            write_csv(rows, args.out / "ocp.csv")
            stem = f"{grasp}_{'full' if model == 'full' else 'nz' + model}"
            # the hand's URDF relative to the repository: committed files name no machine's path
            r = dataclasses.replace(r, urdf=os.path.relpath(r.urdf, REPO))
            r.save(args.out / stem)
            if model in FIGURES:
                figures(ocp.hand, r, args.out, stem)
            print(f"{stem}: converged {r.converged}, {rows[-1]['iterations']} iterations, "
                  f"{time.perf_counter() - t0:.1f} s", flush=True)  # fmt: skip
    (args.out / "ocp.md").write_text(table(rows) + "\n")
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
