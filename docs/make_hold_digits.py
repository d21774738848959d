"""Which digits must leave the synergies for a failing hold row to hold?

    python docs/make_hold_digits.py [--starts K] [--jobs J]
    # writes docs/results/hold/digits.csv and digits.md (~20 min with K = 4, J = 2)

docs/make_hold_residual.py lets every joint of the final posture lie off the synergies
and finds that 13 of the 20 failing hold rows converge within 0.1 rad per joint, 19
within 0.5 rad; that residual spreads over most joints (it is a bound, not a cost), so
it does not say what the synergy subspace misses.  This asks it digit by digit: the same
rows with the residual allowed on one group of digits only (``[bounds] residual_joints``,
:data:`GROUPS`: the thumb; the index and middle fingers; the ring and little fingers),
the others on the synergies, for r on :data:`RESIDUALS`, each from the row's scenario
start and the sweep's sampled starts 0 ... K-1, with the row's own N.  A cell is the
first start that converges (the hold verdict) and the MuJoCo hold test of that grasp
(docs/simulation.md).  A group whose residual alone converges a row names the digits
whose coupling to the others keeps the row from holding: the question of another basis
(one that separates those digits) rather than of the hold conditions.

Rows are appended to the CSV as each (row, group) finishes; ``--markdown`` writes the
table again from the CSV.
"""

from __future__ import annotations

import csv
import os
import sys
from dataclasses import replace
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent))
sys.path.insert(0, str(DOCS))  # the residual probe's rows and CSV reader

from make_hold_residual import (  # noqa: E402
    HOLD,
    SANTELLO,
    arguments,
    failed_rows,
    stream,
    write_csv,
)

OUT_CSV = HOLD / "digits.csv"
OUT_MD = HOLD / "digits.md"
#: the digit groups a residual is allowed on, one at a time (shell patterns of joints)
GROUPS = {
    "thumb": ("thumb_*",),
    "index, middle": ("index_*", "middle_*"),
    "ring, little": ("ring_*", "little_*"),
}
#: the residuals tried on a group's joints [rad]: 5.7 and 28.6 degrees
RESIDUALS = (0.1, 0.5)
FIELDS = ("grasp", "n_z", "nodes", "group", "residual_rad", "converged", "start", "attempts",
          "max_residual_rad", "max_residual_joint", "epsilon_l1", "simulated",
          "sim_directions_ok", "code_digest")  # fmt: skip


def cell(task: tuple[str, int, str, int]) -> dict:
    """The least rung of :data:`RESIDUALS` on one digit group at which the row converges."""
    from pingrasp.sim import simulate
    from pingrasp.study.provenance import code_digest
    from pingrasp.study.scenario import Scenario
    from pingrasp.study.solver import Solver
    from pingrasp.study.sweep.run import restart_starts

    grasp, n_z, group, k = task
    solver = Solver()
    base = Scenario.load(grasp).replace(grasp="hold", n_z=n_z)
    out = {"grasp": grasp, "n_z": n_z, "nodes": base.nodes, "group": group,
           "code_digest": code_digest()}  # fmt: skip
    starts = [None] + restart_starts(solver, base, k)  # the scenario's, then the sweep's
    tried = 0
    for r in RESIDUALS:
        bounds = replace(base.bounds, residual=r, residual_joints=GROUPS[group])
        sc = base.replace(bounds=bounds)
        for i, start in enumerate(starts):
            res = solver.solve(sc) if start is None else solver.solve_from(sc, start)
            tried += 1
            if res.converged:
                sim = simulate(res)
                residual = res.info["residual"]
                return {**out, "residual_rad": r, "converged": True, "attempts": tried,
                        "start": "scenario" if start is None else f"sampled {i - 1}",
                        "max_residual_rad": residual["max_rad"],
                        "max_residual_joint": residual["max_joint"],
                        "epsilon_l1": res.info["hold_check"]["epsilon_l1"],
                        "simulated": bool(sim.success),
                        "sim_directions_ok": sim.summary()["directions_ok"]}  # fmt: skip
    return {**out, "residual_rad": None, "converged": False, "attempts": tried}


def read_rows(path: Path = OUT_CSV) -> list[dict]:
    """The cells of a digits CSV (this script's), in the order of the rows and groups."""
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r["n_z"] = int(r["n_z"])
        r["converged"] = r["converged"] == "True"
        r["simulated"] = r["simulated"] == "True"
        r["residual_rad"] = float(r["residual_rad"]) if r["residual_rad"] else None
        r["max_residual_rad"] = float(r["max_residual_rad"]) if r["max_residual_rad"] else None
    order = {key: k for k, key in enumerate(failed_rows())}
    groups = list(GROUPS)
    return sorted(rows, key=lambda r: (order.get((r["grasp"], r["n_z"]), len(order)),
                                       groups.index(r["group"])))  # fmt: skip


def entry(r: dict) -> str:
    """One table cell: the rung that converged, its largest residual, the hold test."""
    if not r["converged"]:
        return f"no ({r['attempts']})"
    held = "held" if r["simulated"] else f"lost ({r['sim_directions_ok']}/6)"
    return (f"{r['residual_rad']:g}: {r['max_residual_rad']:.2f} at "
            f"{r['max_residual_joint']}, {held}")  # fmt: skip


def markdown(rows: list[dict], k: int) -> str:
    by_row: dict[tuple, dict] = {}
    for r in rows:
        by_row.setdefault((r["grasp"], r["n_z"]), {})[r["group"]] = r
    counts = {
        g: (sum(c[g]["converged"] for c in by_row.values() if g in c),
            sum(c[g]["converged"] and c[g]["simulated"] for c in by_row.values() if g in c))
        for g in GROUPS
    }  # fmt: skip
    lines = [
        "# Failing hold rows with one digit group off the synergies\n",
        f"Made by `python docs/make_hold_digits.py --starts {k}` (code digest "
        f"`{rows[0]['code_digest'][:12]}`). Each synergy hold row with n_z >= 3 that the "
        "sweep does not converge, solved again with a residual off the synergies allowed "
        "on one group of digits only (`[bounds] residual_joints`, `pingrasp solve "
        "--residual-joints`), the other digits on the synergies: r = "
        + ", ".join(f"{r:g}" for r in RESIDUALS)
        + f" rad per joint in turn, each from the row's scenario start and the sweep's "
        f"sampled starts 0 ... {k - 1}, with the row's own N. A cell: the least r that "
        "converges (hold verdict), the largest residual that grasp uses and its joint, and "
        "the MuJoCo hold test (docs/simulation.md: held, or lost with the directions held "
        "of 6); 'no (attempts)': no start converged with r <= "
        f"{max(RESIDUALS):g}. docs/results/hold/residual.md allows the residual on every "
        "joint.\n",
        "| digits off the synergies | rows that converge (of "
        f"{len(by_row)}) | of them: held in MuJoCo |",
        "|---|---|---|",
        *(f"| {g} | {c} | {h} |" for g, (c, h) in counts.items()),
        "",
        "| grasp | n_z | " + " | ".join(GROUPS) + " |",
        "|---|---|" + "---|" * len(GROUPS),
    ]
    for (grasp, n_z), cells in by_row.items():
        lines.append(f"| {grasp} | {n_z} | "
                     + " | ".join(entry(cells[g]) if g in cells else "-" for g in GROUPS)
                     + " |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    args = arguments(__doc__, "digits", argv)
    if args.markdown:
        OUT_MD.write_text(markdown(read_rows(), args.starts))
        print(f"wrote {OUT_MD}")
        return 0
    os.environ.setdefault("PINGRASP_SYNERGIES", str(SANTELLO))
    tasks = [(g, n, group, args.starts) for g, n in failed_rows() for group in GROUPS]

    def say(r):
        return f"{r['grasp']} {r['n_z']} {r['group']}: {r['residual_rad']}"

    rows = stream(cell, tasks, args.jobs, OUT_CSV, FIELDS, say)
    write_csv(rows, OUT_CSV, FIELDS)  # again, in the rows' order
    OUT_MD.write_text(markdown(rows, args.starts))
    print(f"wrote {OUT_CSV} and {OUT_MD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
