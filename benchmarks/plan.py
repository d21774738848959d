"""What a grasp set costs: `pingrasp plan` with 1 and 2 workers, and how it grows with K.

    python benchmarks/plan.py [--grasps 10 100] [--modes hold touch] [--out docs/benchmarks_plan.md]

For each mode (``hold``: the plan's default, force closure by construction; ``touch``: the
constrained grasp, non-interpenetration at the final node; either with ``-compiled``: the
NLPs' derivatives as compiled C, ``--compile``, after one plan of K = 1 that compiles
them into this run's own cache, timed on its own; with ``-closing``: ``--closing-nlp``,
the first stage on the NLP without planes and forces; ``hold-compiled-closing``: both)
and each K, the tripod plan
(scenarios/tripod.toml, Santello's 15 synergies, N = 1, seed 0) is run from scratch
(``force=True``) with ``jobs = 1`` and ``jobs = 2`` (the process pool: each worker builds
its NLP once), each in a fresh process, end to end: wall and CPU time include that
process's start, its imports and every NLP build, as a user's ``pingrasp plan`` pays
them (until 2026-12-22 the ``jobs = 1`` runs ran in this process and reused the NLP the
first K had built, which the ``jobs = 2`` runs' workers built again: the efficiency
was measured against a 1-worker run that paid no build).  Reported:

* attempts/s, converged/s and distinct holding (force-closure) grasps/s, wall clock;
* the median time of one attempt (solve, coal, grasp analysis) and the wall time per
  kept (distinct, converged) grasp;
* the CPU time of the run (this process and the pool's workers, user and system) and
  the converged grasps per CPU-second: the rate per core, which a host whose other
  tenants take CPU time (steal) slows less than the wall-clock rates;
* the parallel efficiency at 2 workers: (rate with 2) / (2 x rate with 1), the same K;
* that the two runs gave the same index (every column but the time), as they must.

One run per case (a plan of K attempts is itself K samples); the machine is shared and
noisy: compare the ratios measured in the same run, not absolute times across runs.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))
from measure import cpu_info, process_and_children_cpu  # noqa: E402

DEFAULT_CSV = REPO.parent / "shared" / "data" / "santello_synergies.csv"


def run_case(sc, k: int, jobs: int, grasp: str, folder: Path) -> dict:
    """One plan of K attempts from scratch, in a fresh process (as ``pingrasp plan`` runs:
    its imports and NLP builds counted for every worker count alike): its summary, rows,
    wall time and CPU time (that process's and its workers')."""
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    t0, c0 = time.perf_counter(), process_and_children_cpu()
    proc = ctx.Process(target=plan_in_process, args=(queue, sc, k, jobs, grasp, str(folder)))
    proc.start()
    summary, rows = result_of(proc, queue)
    proc.join()
    wall, cpu = time.perf_counter() - t0, process_and_children_cpu() - c0
    conv = summary["converged"]
    return {"wall": wall, "cpu": cpu, "summary": summary, "rows": rows,
            "attempts_per_s": k / wall, "converged_per_s": conv / wall,
            "holding_per_s": summary["holding"] / wall, "converged_per_cpu_s": conv / cpu,
            "per_kept": wall / summary["distinct"] if summary["distinct"] else None}  # fmt: skip


def result_of(proc, queue):
    """What ``proc`` put into ``queue``; an error, not a hang, when it died without."""
    import queue as queues

    while True:
        try:
            return queue.get(timeout=5)
        except queues.Empty:
            if not proc.is_alive():
                raise RuntimeError(f"the plan's process ended (exit code {proc.exitcode}) "
                                   "without a result") from None  # fmt: skip


def plan_in_process(queue, sc, k: int, jobs: int, grasp: str, folder: str) -> None:
    """The plan, in the process :func:`run_case` starts: (summary, rows) into ``queue``."""
    from pingrasp.study.plan import plan

    mode, *variants = grasp.split("-")
    gs = plan(sc, k, seed=0, out=Path(folder), jobs=jobs, grasp=mode, gallery=0, force=True,
              compile="compiled" in variants, closing_nlp="closing" in variants)  # fmt: skip
    queue.put((gs.summary(), gs.rows))


def same_rows(a: list[dict], b: list[dict]) -> bool:
    strip = ("time_s",)
    return [{k: v for k, v in r.items() if k not in strip} for r in a] == [
        {k: v for k, v in r.items() if k not in strip} for r in b
    ]


def table(results: list[dict]) -> str:
    head = ("| mode | K | workers | wall [s] | converged | distinct kept | holding (FC) | "
            "attempts/s | converged/s | holding/s | median attempt [s] | wall per kept [s] | "
            "CPU [s] | converged per CPU-s | efficiency | same index |")  # fmt: skip
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in results:
        s = r["summary"]
        eff = "" if r.get("efficiency") is None else f"{r['efficiency']:.2f}"
        same = "" if r.get("same") is None else ("yes" if r["same"] else "**no**")
        kept = "n/a" if r["per_kept"] is None else f"{r['per_kept']:.3f}"
        out.append(
            f"| {r['mode']} | {r['k']} | {r['jobs']} | {r['wall']:.1f} | {s['converged']} | "
            f"{s['distinct']} | {s['holding']} | {r['attempts_per_s']:.2f} | "
            f"{r['converged_per_s']:.2f} | {r['holding_per_s']:.2f} | "
            f"{s['median_time_s']:.3f} | {kept} | {r['cpu']:.1f} | "
            f"{r['converged_per_cpu_s']:.2f} | {eff} | {same} |"
        )
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grasps", type=int, nargs="+", default=[10, 100])
    ap.add_argument("--modes", nargs="+", default=["hold", "touch"])
    ap.add_argument("--synergy-file", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    from pingrasp.study.scenario import Scenario

    csv = args.synergy_file or os.environ.get("PINGRASP_SYNERGIES") or DEFAULT_CSV
    sc = Scenario.load("tripod").replace(synergy_file=str(csv))
    results, compile_wall = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["PINGRASP_CACHE"] = str(Path(tmp) / "cache")
        for mode in (m for m in args.modes if "compiled" in m.split("-")):
            # a cache of compiled code of this run's own: a first plan of each compiled
            # mode compiles its NLPs (timed on its own), the cases load the libraries
            compile_wall[mode] = run_case(sc, 1, 1, mode, Path(tmp) / f"compile-{mode}")["wall"]
            print(f"compiling {mode}'s NLPs (a plan of K = 1): {compile_wall[mode]:.1f} s",
                  flush=True)  # fmt: skip
        for mode in args.modes:
            for k in args.grasps:
                one = run_case(sc, k, 1, mode, Path(tmp) / f"{mode}{k}_1")
                two = run_case(sc, k, 2, mode, Path(tmp) / f"{mode}{k}_2")
                two["efficiency"] = two["attempts_per_s"] / (2 * one["attempts_per_s"])
                two["same"] = same_rows(one["rows"], two["rows"])
                for r, jobs in ((one, 1), (two, 2)):
                    r.update(mode=mode, k=k, jobs=jobs)
                    results.append(r)
                print("\n".join(table(results[-2:]).splitlines()[-2:]), flush=True)
    text = "\n".join([
        "# Benchmark: grasp sets (`pingrasp plan`)", "",
        "Made by `python benchmarks/plan.py` (its docstring says what each column is).",
        f"Machine: {cpu_info()['model']}, {time.strftime('%Y-%m-%d')}; load average at the start "
        f"{os.getloadavg()[0]:.2f}.", "",
        "The tripod plan (Santello's 15 synergies, N = 1, seed 0), from scratch, end to end "
        "(workers' start and NLP builds included).", "", table(results), "",
    ])  # fmt: skip
    if compile_wall:
        took = ", ".join(f"{m} {w:.1f} s" for m, w in compile_wall.items())
        text += (f"\nModes `-compiled`: `plan(..., compile=True)` (the NLPs' derivatives as "
                 f"compiled C, pingrasp.nlp.compiled), loaded from a cache that a plan of K = 1 "
                 f"of the mode filled first; those plans, compiling, took {took}.\n")  # fmt: skip
    if any("closing" in m.split("-") for m in args.modes):
        text += ("\nModes `-closing`: `plan(..., closing_nlp=True)` (`--closing-nlp`: the "
                 "first stage of each grasp on the NLP without planes and forces, "
                 "docs/formulation.md, 'The closing NLP'): other grasps than the "
                 "default's.\n")  # fmt: skip
    if args.out:
        args.out.write_text(text)
        print(f"wrote {args.out}")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
