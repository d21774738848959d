"""How far off the synergies must a failing hold row's posture go to hold?

    python docs/make_hold_residual.py [--starts K] [--jobs J]
    # writes docs/results/hold/residual.csv and residual.md (~12 min with K = 4, J = 2)

The hold sweep (docs/results/hold) keeps the paper's synergy model, q = q_m + S z with n_z
amplitudes, and 20 of the 56 rows issue 15 asks for (n_z >= 3 and the full model) do not
converge from any start tried (docs/results/hold/probe.md takes them apart).  This asks
each of those rows how much it would take: the same hold problem with every joint of the
final posture allowed a residual r off the synergies (``[bounds] residual``,
:attr:`pingrasp.nlp.options.ReachBounds.residual`, |r_j| <= r per joint), for r on the
ladder :data:`RESIDUALS`, each rung solved from the row's scenario start and then from the
sampled starts 0 ... K-1 of the sweep's restarts (``pingrasp plan``'s seed 0), with the
row's own N.  A row's entry is the first rung and start that converge (the hold verdict:
closed, tangential, every contact in its pad, force closure with epsilon L1 >= 0.0408,
nothing inside the object), with the residual that grasp uses (its largest |r_j| and
joint), its grasp measures, and the MuJoCo hold test of docs/simulation.md.

Rows and results are appended to the CSV as each row finishes (a crash loses none;
``--markdown`` writes the table again from the CSV).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(DOCS))  # the hold probe's rows
SANTELLO = REPO.parent / "shared" / "data" / "santello_synergies.csv"
HOLD = DOCS / "results" / "hold"
OUT_CSV = HOLD / "residual.csv"
OUT_MD = HOLD / "residual.md"
#: the residuals tried, per joint [rad]: 1.1, 2.9, 5.7, 11.5 and 28.6 degrees
RESIDUALS = (0.02, 0.05, 0.1, 0.2, 0.5)
#: bisection steps between a converged rung and the one below it, from the same start
BISECTIONS = 4
FIELDS = ("grasp", "n_z", "nodes", "residual_rad", "least_residual_rad", "start", "attempts",
          "converged", "J1_m2", "max_residual_rad", "max_residual_joint", "rms_residual_rad",
          "joints_over_half_rad",
          "epsilon_l1", "pad_angle_max_deg", "max_penetration_m", "iterations",
          "solve_time_s", "simulated", "sim_directions_ok", "sim_worst_displacement_mm",
          "code_digest")  # fmt: skip


def failed_rows() -> list[tuple[str, int]]:
    """(grasp, n_z) of each committed synergy hold row with n_z >= 3 that did not converge
    (the probe's rows but the full model's, which converges for every grasp)."""
    from make_hold_probe import failed_rows as probed

    return [(grasp, n) for grasp, n in probed() if n is not None]


def solved(solver, base, r: float, start):
    """The row's hold problem with residual ``r`` [rad], solved from ``start``."""
    from dataclasses import replace

    sc = base.replace(bounds=replace(base.bounds, residual=r))
    return solver.solve(sc) if start is None else solver.solve_from(sc, start)


def least(solver, base, lo: float, hi: float, start, steps: int = BISECTIONS) -> float:
    """The least residual in (lo, hi] found by bisection at which the row converges from
    ``start`` (it does at ``hi``)."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if solved(solver, base, mid, start).converged else (mid, hi)
    return hi


def row(task: tuple[str, int, int]) -> dict:
    """The least rung of :data:`RESIDUALS` at which the row converges, that grasp, and the
    least residual between the rung below and it from the same start."""
    from pingrasp.sim import simulate
    from pingrasp.study.provenance import code_digest
    from pingrasp.study.scenario import Scenario
    from pingrasp.study.solver import Solver
    from pingrasp.study.sweep.run import restart_starts

    grasp, n_z, k = task
    solver = Solver()
    base = Scenario.load(grasp).replace(grasp="hold", n_z=n_z)
    out = {"grasp": grasp, "n_z": n_z, "nodes": base.nodes, "code_digest": code_digest()}
    tried, below = 0, 0.0
    starts = [None] + restart_starts(solver, base, k)  # the scenario's, then the sweep's
    for r in RESIDUALS:
        for i, start in enumerate(starts):
            res = solved(solver, base, r, start)
            tried += 1
            if res.converged:
                label = "scenario" if start is None else f"sampled {i - 1}"
                return {**out, **measured(res, r, label, tried, simulate(res)),
                        "least_residual_rad": least(solver, base, below, r, start)}  # fmt: skip
        below = r
    return {**out, "residual_rad": None, "attempts": tried, "converged": False}


def measured(res, r: float, start: str, tried: int, sim) -> dict:
    """A converged row's columns: its residual, grasp measures and hold test."""
    residual = res.info["residual"]
    worst = sim.summary()
    return {
        "residual_rad": r, "start": start, "attempts": tried, "converged": True,
        "J1_m2": res.J1, "max_residual_rad": residual["max_rad"],
        "max_residual_joint": residual["max_joint"],
        "rms_residual_rad": math.sqrt(sum(v * v for v in residual["rad"]) / len(residual["rad"])),
        "joints_over_half_rad": sum(abs(v) > r / 2 for v in residual["rad"]),
        "epsilon_l1": res.info["hold_check"]["epsilon_l1"],
        "pad_angle_max_deg": max(res.info["hold"]["pad_angle_deg"]),
        "max_penetration_m": res.verification.get("max_penetration"),
        "iterations": res.iterations, "solve_time_s": res.solve_time,
        "simulated": bool(sim.success), "sim_directions_ok": worst["directions_ok"],
        "sim_worst_displacement_mm": 1e3 * worst["worst_displacement_m"],
    }  # fmt: skip


def ladder(rows: list[dict]) -> list[str]:
    """The rows that converge with each residual of :data:`RESIDUALS` or less, and how
    many of them hold in MuJoCo (a table's lines)."""
    lines = ["| largest residual allowed, per joint | rows that converge (cumulative) | "
             "of them: held in MuJoCo |", "|---|---|---|"]  # fmt: skip
    for r in RESIDUALS:
        within = [x for x in rows if x["converged"] and x["residual_rad"] <= r]
        names = ", ".join(f"{x['grasp']} {x['n_z']}" for x in within)
        held = sum(bool(x["simulated"]) for x in within)
        lines.append(f"| {r:g} rad ({math.degrees(r):.1f} deg) | {len(within)}: {names} | {held} |")
    rest = ", ".join(f"{x['grasp']} {x['n_z']}" for x in rows if not x["converged"])
    return lines + [f"| not with {max(RESIDUALS):g} rad | {rest or '-'} | |", ""]


def markdown(rows: list[dict], k: int) -> str:
    def cell(v, fmt):
        return "-" if v is None or v == "" else format(v, fmt)

    held = [r for r in rows if r["converged"]]
    lines = [
        "# Failing hold rows with a residual off the synergies\n",
        f"Made by `python docs/make_hold_residual.py --starts {k}` (code digest "
        f"`{rows[0]['code_digest'][:12]}`). Each synergy hold row with n_z >= 3 that the "
        "sweep does not converge, solved again with every joint of the final posture "
        "allowed up to r off the synergies (`[bounds] residual = r`, `pingrasp solve "
        "--residual r`), r = " + ", ".join(f"{r:g}" for r in RESIDUALS) + " rad in turn, "
        f"each from the row's scenario start and the sweep's sampled starts 0 ... {k - 1}, "
        "with the row's own N: the first rung and start that converge under the hold "
        f"verdict, the least residual found from that start by {BISECTIONS} bisections "
        "between the rung below and it (convergence is not monotone in r: a residual at "
        "which the row converges, an upper bound of the least), the residual that grasp "
        "uses (largest |r_j| and its joint, root mean square over the joints, joints "
        "beyond r / 2), its epsilon L1, largest pad angle, "
        "coal's penetration, and the MuJoCo hold test (docs/simulation.md: directions "
        "held of 6, worst displacement).\n",
        f"{len(held)} of {len(rows)} rows converge with a residual of at most "
        f"{max(RESIDUALS):g} rad; {sum(bool(r.get('simulated')) for r in held)} of those "
        "hold in MuJoCo.\n",
        *ladder(rows),
        "| grasp | n_z | r [rad] | least r found [rad] | start | attempts | "
        "largest residual [rad] (joint) | "
        "rms residual [rad] | joints > r/2 | epsilon L1 | largest pad angle [deg] | "
        "penetration [m] | iterations | held in MuJoCo (directions, worst [mm]) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if not r["converged"]:
            lines.append(f"| {r['grasp']} | {r['n_z']} | not converged with r <= "
                         f"{max(RESIDUALS):g} | | | {r['attempts']} | | | | | | | | |")  # fmt: skip
            continue
        sim = "yes" if r["simulated"] else "no"
        lines.append(
            f"| {r['grasp']} | {r['n_z']} | {r['residual_rad']:g} | "
            f"{r['least_residual_rad']:.3g} | {r['start']} | "
            f"{r['attempts']} | {r['max_residual_rad']:.3f} ({r['max_residual_joint']}) | "
            f"{r['rms_residual_rad']:.3f} | {r['joints_over_half_rad']} | "
            f"{cell(r['epsilon_l1'], '.4f')} | "
            f"{cell(r['pad_angle_max_deg'], '.1f')} | {cell(r['max_penetration_m'], '.1e')} | "
            f"{r['iterations']} | {sim} ({r['sim_directions_ok']}, "
            f"{r['sim_worst_displacement_mm']:.1f}) |"
        )
    return "\n".join(lines) + "\n"


def write_csv(rows: list[dict], path: Path = OUT_CSV, fields: tuple = FIELDS) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)


def stream(fn, tasks: list, jobs: int, path: Path, fields: tuple, say) -> list[dict]:
    """``fn(task)`` for every task in ``jobs`` worker processes, each row appended to the
    CSV at ``path`` as soon as it is done (a crash loses none; ``say(row)`` is printed);
    the rows in the tasks' order."""
    rows = {}
    with path.open("w", newline="") as f, ProcessPoolExecutor(jobs) as pool:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        futures = {pool.submit(fn, task): k for k, task in enumerate(tasks)}
        for done in as_completed(futures):
            r = rows[futures[done]] = done.result()
            w.writerow(r)
            f.flush()
            print(say(r), flush=True)
    return [rows[k] for k in sorted(rows)]


def arguments(doc: str, name: str, argv) -> argparse.Namespace:
    """The probes' command line: --starts, --jobs, --markdown (``name``.md from its CSV)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--starts", type=int, default=4, help="sampled starts per rung (default 4)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--markdown", action="store_true",
                    help=f"only write {name}.md again from {name}.csv (no solve)")  # fmt: skip
    return ap.parse_args(argv)


def read_rows(path: Path = OUT_CSV) -> list[dict]:
    """The rows of a residual CSV (this script's), typed as :func:`row` returns them, in
    the order of :func:`failed_rows`."""

    def typed(v: str):
        if v in ("True", "False"):
            return v == "True"
        for kind in (int, float):
            try:
                return kind(v)
            except ValueError:
                pass
        return None if v == "" else v

    with path.open(newline="") as f:
        rows = [{k: typed(v) for k, v in r.items()} for r in csv.DictReader(f)]
    order = {key: k for k, key in enumerate(failed_rows())}
    return sorted(rows, key=lambda r: order.get((r["grasp"], r["n_z"]), len(order)))


def main(argv=None) -> int:
    args = arguments(__doc__, "residual", argv)
    if args.markdown:
        OUT_MD.write_text(markdown(read_rows(), args.starts))
        print(f"wrote {OUT_MD}")
        return 0
    os.environ.setdefault("PINGRASP_SYNERGIES", str(SANTELLO))
    tasks = [(g, n, args.starts) for g, n in failed_rows()]

    def say(r):
        return f"{r['grasp']} {r['n_z']}: residual {r['residual_rad']}"

    ordered = stream(row, tasks, args.jobs, OUT_CSV, FIELDS, say)
    write_csv(ordered)  # again, in the rows' order
    OUT_MD.write_text(markdown(ordered, args.starts))
    print(f"wrote {OUT_CSV} and {OUT_MD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
