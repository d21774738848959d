"""Solve times of two checkouts of pingrasp, measured in one run, interleaved.

    python benchmarks/compare.py BEFORE_DIR [AFTER_DIR] [--rounds R] [--solves K] [--out FILE]

``BEFORE_DIR`` / ``AFTER_DIR``: repository roots (AFTER_DIR defaults to this one), e.g. a
``git worktree add --detach /tmp/before <commit>`` of the code before a change.  Each
round runs every case once in a fresh process per checkout, alternating which
checkout goes first, so a drift of the machine's load falls on both alike.  A case is
one built NLP solved K times from its scenario's start; a round's figure is the median
of its K solves.  The report gives, per case, the median over the rounds of each
checkout and their ratio after / before, with the spread of the per-round ratios
(the noise of this run).  Only the public API is used (``pingrasp.Scenario``,
``pingrasp.Solver``, ``GraspProblem.solve``), which both sides have.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
# (label, scenario, overrides): the figures of docs/benchmarks.md's solve table
CASES = (
    ("tripod n_z 5 J1+J2 N 10", "tripod", {"n_z": 5, "objective": "j1+j2"}),
    ("tripod n_z 5 J1+J2 N 1", "tripod", {"n_z": 5, "objective": "j1+j2", "nodes": 1}),
    ("tripod full J1+J2 N 20", "tripod", {"model": "full", "objective": "j1+j2", "nodes": 20}),
    ("tripod n_z 5 J1+J2 N 20", "tripod", {"n_z": 5, "objective": "j1+j2", "nodes": 20}),
    ("prismatic n_z 15 J1 N 10", "prismatic", {"n_z": 15, "objective": "j1"}),
    ("prismatic n_z 15 J1 planes", "prismatic",
     {"n_z": 15, "objective": "j1", "non_penetration": "final"}),
    ("tripod full J1 planes all", "tripod",
     {"model": "full", "objective": "j1", "non_penetration": "all"}),
)  # fmt: skip

CHILD = textwrap.dedent(
    """
    import json, sys, time
    sys.path.insert(0, sys.argv[1])
    import pingrasp
    cases, k = json.loads(sys.argv[2]), int(sys.argv[3])
    solver = pingrasp.Solver()
    out = {}
    for label, name, changes in cases:
        sc = pingrasp.Scenario.load(name).replace(**changes)
        prob = solver.problem(sc)
        obj = sc.make_object()
        q0 = sc.initial_configuration(prob.hand, prob.synergies)
        times, iters, ok = [], [], []
        for _ in range(k):
            t0 = time.perf_counter()
            r = prob.solve(obj, q0, n_z=sc.n_z, objective=sc.objective,
                           non_penetration=sc.non_penetration)
            times.append(time.perf_counter() - t0)
            iters.append(r.iterations)
            ok.append(bool(r.converged))
        times.sort()
        out[label] = {"median_s": times[len(times) // 2], "iterations": iters[0],
                      "converged": all(ok), "file": pingrasp.__file__}
    print(json.dumps(out))
    """
)


def run(root: Path, k: int) -> dict:
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [sys.executable, "-c", CHILD, str(root), json.dumps(CASES), str(k)]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=root, env=env, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{root}: the benchmark process failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def report(before: Path, after: Path, rounds: list[tuple[dict, dict]], k: int) -> str:
    lines = [
        f"# Solve times, before vs after (one run, {len(rounds)} interleaved rounds of "
        f"{k} solves per case)",
        "",
        f"before: `{before}`, after: `{after}`; a round's figure is the median of its "
        f"{k} solves, the table the median over the rounds [ms]; ratio = after / before "
        "(< 1: faster), with the smallest and largest per-round ratio.",
        "",
        "| case | before [ms] | after [ms] | ratio | per-round ratios | iterations "
        "(before / after) | converged |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, _, _ in CASES:
        b = [r[0][label]["median_s"] for r in rounds]
        a = [r[1][label]["median_s"] for r in rounds]
        ratios = [y / x for x, y in zip(b, a, strict=True)]
        mb, ma = statistics.median(b), statistics.median(a)
        it = f"{rounds[0][0][label]['iterations']} / {rounds[0][1][label]['iterations']}"
        conv = all(r[0][label]["converged"] and r[1][label]["converged"] for r in rounds)
        lines.append(
            f"| {label} | {1e3 * mb:.2f} | {1e3 * ma:.2f} | {ma / mb:.3f} | "
            f"{min(ratios):.3f} ... {max(ratios):.3f} | {it} | {'yes' if conv else 'NO'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path, nargs="?", default=REPO)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--solves", type=int, default=15)
    ap.add_argument("--out", type=Path, default=None, help="also write the report here")
    args = ap.parse_args(argv)
    rounds = []
    for i in range(args.rounds):
        first, second = (args.before, args.after) if i % 2 == 0 else (args.after, args.before)
        r1, r2 = run(first, args.solves), run(second, args.solves)
        rounds.append((r1, r2) if i % 2 == 0 else (r2, r1))
        print(f"round {i + 1}/{args.rounds} done", file=sys.stderr)
    text = report(args.before.resolve(), args.after.resolve(), rounds, args.solves)
    print(text)
    if args.out is not None:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
