"""The MuJoCo hold test (pingrasp.sim) of every grasp of the committed sweeps.

    python docs/make_simulation.py [--sweeps paper non_penetration objects] [--synergies PATH]
                                   [--sensitivity]

For each sweep of docs/make_results.py (the same grasps, n_z values, objectives and
overrides, restarts), the sweep is run as make_results.py runs it (its ``sweep``, into the
git-ignored out/results/<sweep>/: rows already there with the same settings are not
solved again; docs/results/ is not touched), each row's iterations and J1 are
compared with the committed docs/results/<sweep>/<grasp>.csv (so the simulated grasps
are the committed ones), and every row's result is simulated
(:func:`pingrasp.sim.simulate`, the default protocol, and again with the geometric
depth squeeze for comparison).  Writes
docs/results/simulation_baseline.csv (one line per row), replaces the table between
the ``<!-- BEGIN simulation table -->`` / ``<!-- END simulation table -->`` markers
of docs/simulation.md, and prints a summary.  With --sensitivity, also the grid of
servo gains x squeezes (docs/results/simulation_sensitivity.csv and the
sensitivity table of docs/simulation.md).  The synergy matrix: --synergies, else
$PINGRASP_SYNERGIES, else ../shared/data/santello_synergies.csv beside the repository.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import io
import re
import statistics
import sys
import time
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(REPO))
from pingrasp.result import GraspResult, atomic_write_text  # noqa: E402
from pingrasp.sim import simulate  # noqa: E402
from pingrasp.sim.check import DIRECTIONS  # noqa: E402

CSV_OUT = DOCS / "results" / "simulation_baseline.csv"
DOC = DOCS / "simulation.md"
BEGIN, END = "<!-- BEGIN simulation table -->", "<!-- END simulation table -->"
CACHE = REPO / "out" / "results"
SENSITIVITY_CSV = DOCS / "results" / "simulation_sensitivity.csv"
BEGIN_SENSITIVITY = "<!-- BEGIN sensitivity table -->"
END_SENSITIVITY = "<!-- END sensitivity table -->"
SENSITIVITY_SWEEPS = ("non_penetration", "objects")  # every start valid (no overlap)
KPS = (5.0, 20.0)  # [N m/rad]
GRIPS = (5.0, 10.0, 20.0)  # [N] total normal force of the force squeeze
DEPTHS = (0.002,)  # [m] of the geometric squeeze, for comparison
OBJ_LABEL = {"j1+j2": "J1+J2", "j1": "only J1"}


def make_results_module():
    """docs/make_results.py, for its sweep definitions (SWEEPS) and synergy_path."""
    spec = importlib.util.spec_from_file_location("make_results", DOCS / "make_results.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def committed(sweep: str, grasp: str, n_z, objective: str) -> dict | None:
    """The committed table's iterations and J1 of one row (None when not in it)."""
    path = DOCS / "results" / sweep / f"{Path(grasp).stem}.csv"
    if not path.is_file():
        return None
    label = OBJ_LABEL[objective]
    key = "full" if n_z is None else str(n_z)
    for line in csv.DictReader(path.open()):
        if line["n_z"] == key:
            j1 = line["J1 [m^2]"] if objective == "j1+j2" else line["only J1 [m^2]"]
            return {"iterations": int(line[f"{label}: iterations"]), "J1": float(j1)}
    return None


def simulate_row(sweep: str, row, results_dir: Path) -> dict:
    result = GraspResult.load(results_dir / row.key)
    ref = committed(sweep, row.grasp, row.n_z, row.objective)
    same = ref is not None and ref["iterations"] == row.iterations
    same = same and abs(ref["J1"] - row.J1_m2) <= 1e-9 * max(abs(ref["J1"]), 1e-15)
    rep = simulate(result)
    depth = simulate(result, squeeze="depth")  # the geometric squeeze, for comparison
    s = rep.summary()
    commanded = {c["link"]: c["normal_force"] for c in rep.squeeze["commanded"]}
    measured = {c["body"]: c["normal_force"] for c in rep.contacts}
    ratios = [measured.get(k, 0.0) / v for k, v in commanded.items() if v > 0]
    out = {
        "sweep": sweep,
        "grasp": row.grasp,
        "model": row.model,
        "n_z": "full" if row.n_z is None else row.n_z,
        "objective": row.objective,
        "converged": row.converged,
        "matches_committed": same,
        "force_closure": row.force_closure,
        "max_penetration_m": row.max_penetration_m,
        "success": rep.success,
        "valid_start": rep.valid_start,
        "directions_ok": s["directions_ok"],
        "worst_direction": s["worst_direction"],
        "settle_displacement_m": rep.settle_displacement,
        "initial_penetration_m": rep.initial_penetration,
        "bodies_touching": len(rep.contacts),
        "contact_links_touching": len(rep.contact_links_touching),
        "contact_links": len(result.contact_links),
        "squeeze_rule": rep.squeeze_rule,
        "commanded_force_N": sum(commanded.values()),
        "squeeze_force_N": sum(c["normal_force"] for c in rep.contacts),
        "measured_over_commanded_min": min(ratios) if ratios else "",
        "measured_over_commanded_max": max(ratios) if ratios else "",
        "clamped_joints": len(rep.squeeze["clamped"]),
        "depth_success": depth.success,
        "depth_directions_ok": sum(d.ok for d in depth.directions),
    }
    for d in rep.directions:
        out[f"moved {d.direction} [m]"] = d.max_displacement
        out[f"turned {d.direction} [deg]"] = d.max_rotation_deg
    out["wall_time_s"] = rep.wall_time
    return out


def write_csv(lines: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(lines[0]), lineterminator="\n")
    w.writeheader()
    for line in lines:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in line.items()})
    atomic_write_text(CSV_OUT, buf.getvalue())


def table(lines: list[dict]) -> str:
    """Markdown: per sweep, grasp and objective, how many grasps hold (and in how many
    directions on average), force closure, valid starts, contact links touching after
    the squeeze."""
    keys = sorted({(r["sweep"], r["grasp"], r["objective"]) for r in lines}, key=str)
    out = [
        "| sweep | grasp | objective | rows | converged | force closure | valid start | "
        "held (6/6) | directions held (mean of 6, valid starts) | "
        "all contact links touch after the squeeze | median settle [mm] | "
        "force squeeze with every contact loaded | held with the depth squeeze |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for sweep, grasp, obj in keys:
        rs = [r for r in lines if (r["sweep"], r["grasp"], r["objective"]) == (sweep, grasp, obj)]
        touch = sum(r["contact_links_touching"] == r["contact_links"] for r in rs)
        settle = 1000 * statistics.median(r["settle_displacement_m"] for r in rs)
        valid_rs = [r["directions_ok"] for r in rs if r["valid_start"]]
        mean_dirs = f"{statistics.mean(valid_rs):.1f}" if valid_rs else "-"
        keys3 = ("converged", "force_closure", "valid_start")
        counts = [sum(bool(r[k]) for r in rs) for k in keys3]
        held = sum(r["success"] for r in rs)
        out.append(
            f"| {sweep} | {Path(grasp).stem} | {OBJ_LABEL[obj]} | {len(rs)} | "
            + " | ".join(map(str, counts))
            + f" | **{held}** | {mean_dirs} | {touch} | {settle:.1f} | "
            f"{sum(r['squeeze_rule'] == 'forces' for r in rs)} | "
            f"{sum(r['depth_success'] for r in rs)} |"
        )
    n, held = len(lines), sum(r["success"] for r in lines)
    held_depth = sum(r["depth_success"] for r in lines)
    rules = {k: sum(r["squeeze_rule"] == k for r in lines)
             for k in ("forces", "forces_unbalanced", "depth_fallback")}  # fmt: skip
    wall = statistics.median(r["wall_time_s"] for r in lines)
    valid = [r for r in lines if r["valid_start"]]
    per_dir = {d: sum(r[f"moved {d} [m]"] < 0.02 and r[f"turned {d} [deg]"] < 15 for r in valid)
               for d in DIRECTIONS}  # fmt: skip
    out += [
        "",
        f"All rows: **{held} of {n} held** in all six directions ({len(valid)} with a valid "
        "start); per direction, rows with a valid start held: "
        + ", ".join(f"{d} {k}" for d, k in per_dir.items())
        + ". Squeeze rules: "
        + ", ".join(f"{k} {v}" for k, v in rules.items())
        + f". With the geometric depth squeeze instead: **{held_depth} of {n} held**. "
        f"Median wall time of one simulation (model build + 12.7 s simulated): {wall:.2f} s.",
    ]
    return "\n".join(out) + "\n"


def update_doc(text_table: str, begin: str = BEGIN, end: str = END) -> None:
    doc = DOC.read_text()
    pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
    if not pattern.search(doc):
        raise SystemExit(f"{DOC}: no {begin} ... {end} markers")
    new = pattern.sub(lambda _: f"{begin}\n{text_table}{end}", doc)
    atomic_write_text(DOC, new)


def sensitivity(results: list[tuple[str, GraspResult]]) -> str:
    """How many grasps hold for other servo gains and squeezes (:data:`KPS` x (the force
    squeeze at :data:`GRIPS`, the depth squeeze at :data:`DEPTHS`)); writes
    :data:`SENSITIVITY_CSV`, returns a table."""
    lines = []
    grid = [("forces", g) for g in GRIPS] + [("depth", d) for d in DEPTHS]
    for kp in KPS:
        for rule, value in grid:
            kw = {"grip": value} if rule == "forces" else {"squeeze_depth": value}
            reps = [simulate(r, kp=kp, squeeze=rule, **kw) for _, r in results]
            lines.append({
                "kp_Nm_per_rad": kp, "squeeze": rule,
                "grip_N": value if rule == "forces" else "",
                "squeeze_m": value if rule == "depth" else "", "rows": len(reps),
                "valid_start": sum(x.valid_start for x in reps),
                "held": sum(x.success for x in reps),
                "held_5_of_6": sum(x.valid_start and sum(d.ok for d in x.directions) >= 5
                                   for x in reps),
                "directions_held": sum(x.valid_start * sum(d.ok for d in x.directions)
                                       for x in reps),
            })  # fmt: skip
            print(f"  kp {kp:g} N m/rad, {rule} {value:g}: {lines[-1]['held']} held")
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(lines[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(lines)
    atomic_write_text(SENSITIVITY_CSV, buf.getvalue())
    sweeps = sorted({name for name, _ in results})
    out = [
        f"Rows: the {len(results)} grasps of the sweeps {', '.join(sweeps)}.",
        "",
        "| kp [N m/rad] | squeeze | valid start | held (6/6) | held in >= 5 of 6 | "
        "directions held (of 6 x rows) |",
        "|---|---|---|---|---|---|",
    ]
    for x in lines:
        what = (f"forces, {x['grip_N']:g} N" if x["squeeze"] == "forces"
                else f"depth, {1000 * x['squeeze_m']:g} mm")  # fmt: skip
        out.append(
            f"| {x['kp_Nm_per_rad']:g} | {what} | {x['valid_start']} | "
            f"**{x['held']}** | {x['held_5_of_6']} | {x['directions_held']} of {6 * x['rows']} |"
        )
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    mr = make_results_module()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--synergies", help="the synergy matrix (default: see above)")
    ap.add_argument("--sweeps", nargs="+", choices=list(mr.SWEEPS), default=list(mr.SWEEPS))
    ap.add_argument(
        "--sensitivity",
        action="store_true",
        help="also the grid of servo gains x squeezes (grip forces, the depth squeeze) over the "
        "non_penetration and objects sweeps (docs/results/simulation_sensitivity.csv; ~4 min)",
    )
    args = ap.parse_args(argv)
    synergies = mr.synergy_path(args.synergies)
    if not synergies.is_file():
        print(f"synergy matrix not found: {synergies}", file=sys.stderr)
        return 2
    lines, results = [], []
    for name in args.sweeps:
        t0 = time.perf_counter()
        rows = mr.sweep(name, CACHE / name, synergies, progress=False)  # make_results' sweep
        rows = [r for r in rows if not r.failed]
        mine = [simulate_row(name, r, CACHE / name / "results") for r in rows]
        results += [(name, GraspResult.load(CACHE / name / "results" / r.key)) for r in rows]
        lines += mine
        held = sum(r["success"] for r in mine)
        same = sum(r["matches_committed"] for r in mine)
        print(f"{name}: {held}/{len(mine)} held in all 6 directions ({same}/{len(mine)} rows "
              f"equal to the committed tables; {time.perf_counter() - t0:.1f} s)")  # fmt: skip
    write_csv(lines)
    text = table(lines)
    update_doc(text)
    print(text)
    print(f"wrote {CSV_OUT.relative_to(REPO)} and the table of {DOC.relative_to(REPO)}")
    if args.sensitivity:
        grid = sensitivity([(n, r) for n, r in results if n in SENSITIVITY_SWEEPS])
        update_doc(grid, BEGIN_SENSITIVITY, END_SENSITIVITY)
        print(grid)
        print(f"wrote {SENSITIVITY_CSV.relative_to(REPO)} and its table")
    return 0


if __name__ == "__main__":
    sys.exit(main())
