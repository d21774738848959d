"""pingrasp's benchmarks: solve cost, its growth with the problem, the price of the full model.

    python benchmarks/run.py [--quick] [--repeats K] [--out docs/benchmarks.md]

writes ``docs/benchmarks.md`` and, beside it, ``docs/benchmarks.csv`` (every
figure, one per line).  Each figure is the median of repeated runs, with its
minimum and interquartile range; every comparison is a ratio of two medians
measured in this run, on this machine.  Sections:

1. NLP build time (``GraspProblem(...)``: symbolic construction + ``nlpsol``)
   and solve time, tripod and prismatic grasps, n_z in {15, 5, 1} and the full
   model, J1 and J1 + J2, N = 10;
2. growth with N (1 ... 80): solve time, iterations, time per iteration,
   fitted exponents;
3. the price of the full model at N = 20;
4. kinematics: CasADi FK (as the NLP builds it) against Pinocchio's C++;
5. the peer: SciPy SLSQP with finite differences on Pinocchio's kinematics;
6. the whole sweep of Tables 1 and 2 (``run_sweep``), 1 and 2 jobs;
7. the optimisations: the settings of before, then each optimisation added;
8. ablations: one NLP per structure vs one per row, IPOPT tolerances, CasADi
   JIT, IPOPT and MUMPS options;
9. where the time goes (IPOPT's linear algebra vs function evaluations vs
   build) and the issue's targets, PASS or FAIL.

``--quick`` runs a tiny configuration (2 repeats, N in {1, 5}, no sweep, no
JIT) that checks the machinery, not the numbers.
"""

from __future__ import annotations

import os

# SciPy's OpenBLAS threads make SLSQP's tiny dense subproblems several times slower
# on a loaded 2-core machine (IPOPT's bundled BLAS is not affected): the peer gets
# one thread, as a user timing it would find best.  Must precede importing numpy.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import csv  # noqa: E402
import dataclasses  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from measure import (  # noqa: E402
    Summary,
    cpu_info,
    git_commit,
    load_average,
    loglog_slope,
    now,
    per_call,
    process_and_children_cpu,
    python_command,
    timed,
    versions,
)
from peer import SlsqpPeer  # noqa: E402

from pingrasp.model.kinematics import SymbolicKinematics  # noqa: E402
from pingrasp.nlp.problem import GraspProblem, SolverOptions  # noqa: E402
from pingrasp.study.scenario import Scenario  # noqa: E402
from pingrasp.study.solver import Solver  # noqa: E402

GRASPS = ("tripod", "prismatic")
OBJECTIVES = ("j1+j2", "j1")
OLD_TOL = {"tol": 1e-14, "acceptable_tol": 1e-10}  # the setting before the current one
NEW_TOL = {"tol": 1e-10, "acceptable_tol": 1e-8}
# SolverOptions before the optimisations recorded in "Optimisations": IPOPT's own defaults
# for the interior-point start and the barrier subproblems, MUMPS choosing its ordering
# (7), every solve cold-started at its N nodes, J1 in m^2 in the objective J1 + J2
METRES = {"closure_length": 1.0}
BEFORE = {"bound_push": 1e-2, "bound_frac": 1e-2, "barrier_tol_factor": 10.0,
          "mumps_pivot_order": 7, "coarse_start": False, **METRES}  # fmt: skip
# the N-node stage after a 1-node grasp as it first was: barrier parameter 1e-9, IPOPT's
# bound multipliers (1)
WARM_BEFORE = {"warm_central": False}
# the optimisations, applied one after the other (the last line is pingrasp now)
STEPS = [
    ("before (IPOPT's defaults, cold start)", BEFORE),
    ("+ mumps_pivot_order = 0 (AMD ordering)", {**BEFORE, "mumps_pivot_order": 0}),
    ("+ bound_push = bound_frac = 1e-6",
     {**BEFORE, "mumps_pivot_order": 0, "bound_push": 1e-6, "bound_frac": 1e-6}),
    ("+ barrier_tol_factor = 1000 (all four IPOPT options)",
     {**METRES, "coarse_start": False}),
    ("+ 1-node start", {**METRES, **WARM_BEFORE}),
    ("+ closure_length = 0.06 m", WARM_BEFORE),
    ("+ N-node stage given the 1-node multipliers (pingrasp now)", {}),
]  # fmt: skip
SLOW_SOLVE = 2.0  # [s]: a solve slower than this is repeated at most 3 times
MAX_SOLVES = 200  # solves of one figure at most (the time floor stops earlier)
JIT_FLAGS = ("-O1", "-O2")


# -- configuration ------------------------------------------------------------------------------


@dataclass
class Config:
    quick: bool
    repeats: int  # solves and builds
    solve_seconds: float  # a solve figure repeats until this much solving, too
    micro_repeats: int  # timeit runs of micro-benchmarks
    micro_loops: int
    sweep_repeats: int
    nodes: tuple[int, ...]
    jit: bool
    synergy_file: Path | None
    synergy_note: str

    def solve_count(self) -> str:
        """How many solves a solve figure's median is of (for the report's text)."""
        more = f", more until {self.solve_seconds:g} s of solving" if self.solve_seconds else ""
        return f"at least {self.repeats} solves{more} (at most 3 over {SLOW_SOLVE:g} s each)"

    @property
    def price_nodes(self) -> int:
        return 20 if 20 in self.nodes else max(self.nodes)


#: the pages of the other benchmark scripts (docs/benchmarks.md links them)
OTHER_BENCHMARKS = (
    "**The other benchmarks**, each with its own script and page: grasp sets (`pingra"
    "sp plan`) with 1 and 2 workers and the SciPy SLSQP peer beside IPOPT ([benchmark"
    "s_plan.md](benchmarks_plan.md): `benchmarks/plan.py`, `benchmarks/slsqp_peer.py`"
    "); the reach as optimal control, full against synergy models ([benchmarks_ocp.md"
    "](benchmarks_ocp.md): `benchmarks/ocp.py`); the hold grasp ([benchmarks_hold.md]"
    "(benchmarks_hold.md)); two checkouts ([benchmarks_compare.md](benchmarks_compare"
    ".md))."
)


def find_synergy_file() -> tuple[Path | None, str]:
    """The Santello matrix: $PINGRASP_SYNERGIES, else ../shared/data beside the repository."""
    env = os.environ.get("PINGRASP_SYNERGIES", "").strip()
    if env and Path(env).is_file():
        return Path(env), f"$PINGRASP_SYNERGIES = {env}"
    shared = Path(__file__).resolve().parents[2] / "shared" / "data" / "santello_synergies.csv"
    if shared.is_file():
        os.environ["PINGRASP_SYNERGIES"] = str(shared)
        return shared, f"{shared}"
    return None, "no Santello matrix found: the hand's default basis, if it has one"


# -- the report ---------------------------------------------------------------------------------


CSV_FIELDS = ("section", "case", "metric", "unit", "median", "min", "q1", "q3", "iqr", "n", "note")


class Report:
    """Markdown lines and CSV records, in the order they were measured."""

    def __init__(self):
        self.sections: dict[str, list[str]] = {}
        self.rows: list[dict] = []
        self._current = ""

    def section(self, title: str) -> None:
        self._current = title
        self.sections.setdefault(title, [])

    def line(self, text: str = "") -> None:
        self.sections[self._current].append(text)

    def table(self, header: list[str], rows: list[list]) -> None:
        self.line("| " + " | ".join(header) + " |")
        self.line("|" + "|".join("---" for _ in header) + "|")
        for r in rows:
            self.line("| " + " | ".join(str(c) for c in r) + " |")
        self.line()

    def record(self, case: str, metric: str, unit: str, value, note: str = "") -> None:
        row = {"section": self._current, "case": case, "metric": metric, "unit": unit}
        if isinstance(value, Summary):
            row.update(median=value.median, min=value.min, q1=value.q1, q3=value.q3)
            row.update(iqr=value.iqr, n=value.n)
        else:
            row.update(median=value, n=1)
        row["note"] = note
        self.rows.append(row)

    def write(self, md_path: Path, csv_path: Path, order: list[str], head: list[str]) -> None:
        md_path.parent.mkdir(parents=True, exist_ok=True)
        out = list(head)
        for title in order:
            if title in self.sections:
                out += [f"## {title}", "", *self.sections[title], ""]
        md_path.write_text("\n".join(out).rstrip() + "\n")
        with csv_path.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=CSV_FIELDS)
            w.writeheader()
            for r in self.rows:
                w.writerow({k: _csv_value(r.get(k, "")) for k in CSV_FIELDS})


def _csv_value(v):
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.6g}"
    return v


def ms(s: Summary) -> str:
    return s.scaled(1e3).text()


def verdict(ok: bool | str | None) -> str:
    """PASS / FAIL for a target, n/a where not measured; a word for a figure only reported."""
    if isinstance(ok, str):
        return ok
    return "n/a" if ok is None else ("PASS" if ok else "FAIL")


# -- building and solving -----------------------------------------------------------------------


@dataclass
class Solves:
    """Repeated solves of one row: wall (IPOPT, as GraspResult.solve_time) and CPU [s]."""

    wall: Summary
    cpu: Summary
    functions: Summary  # wall time inside the NLP's functions (CasADi's t_wall_nlp_*)
    result: object
    stats: dict
    calls: dict = field(default_factory=dict)
    key: tuple = ()  # the configuration (Bench.pooled: every solve of it in the run)

    @property
    def iterations(self) -> int:
        return int(self.result.iterations)

    @property
    def per_iteration(self) -> Summary:
        return self.wall.scaled(1.0 / max(self.iterations, 1))


class Bench:
    """Scenarios, hands and synergy matrices loaded once; NLPs built and solved on demand."""

    def __init__(self, cfg: Config):
        self.cfg = cfg
        self.solver = Solver()
        self.has_synergies = self._check_synergies()
        self.problems_nlp_g: tuple[float, float] | None = None  # set after the N = 10 table
        self.growth_data: dict | None = None  # set after the growth table
        # (wall, CPU) of every timed solve, by configuration (see pooled)
        self.samples: dict[tuple, list[tuple[float, float]]] = {}

    def _check_synergies(self) -> bool:
        try:
            sc = self.scenario("tripod", 5, 1)
            self.solver.synergies(sc, self.solver.hand(sc))
            return True
        except Exception as exc:  # noqa: BLE001 - any failure means: no synergy rows
            self.cfg.synergy_note += f" (synergy rows skipped: {type(exc).__name__}: {exc})"
            return False

    def scenario(self, grasp: str, n_z: int | None, nodes: int, objective: str = "j1+j2"):
        sc = Scenario.load(grasp)
        if n_z is None:
            return sc.replace(model="full", nodes=nodes, objective=objective)
        return sc.replace(n_z=n_z, nodes=nodes, objective=objective)

    def build(self, sc, extra: dict | None = None, settings: dict | None = None) -> GraspProblem:
        """A fresh GraspProblem for the scenario's structure (what the build time times).

        ``extra``: IPOPT options added to the scenario's; ``settings``: SolverOptions fields.
        """
        hand = self.solver.hand(sc)
        syn = self.solver.synergies(sc, hand)
        merged = {**sc.solver.extra, **(extra or {})}
        opts = dataclasses.replace(sc.solver, **(settings or {}), extra=merged)
        return GraspProblem(
            hand, type(sc.make_object()), sc.contacts, synergies=syn, n_z=sc.n_z,
            nodes=sc.nodes, objective=sc.objective, bounds=sc.bounds, options=opts,
            non_penetration=sc.non_penetration,
        )  # fmt: skip

    def builds(self, sc, k: int, extra: dict | None = None, settings: dict | None = None):
        """k fresh builds: (wall Summary, CPU Summary, the last problem)."""
        walls, cpus, prob = [], [], None
        for _ in range(k):
            prob, w, c = timed(self.build, sc, extra, settings)
            walls.append(w)
            cpus.append(c)
        return Summary.of(walls), Summary.of(cpus), prob

    def solve_once(self, prob: GraspProblem, sc):
        obj = sc.make_object()
        q0 = sc.initial_configuration(prob.hand, prob.synergies)
        sol, _, cpu = timed(
            prob.solution, obj, q0, n_z=sc.n_z, objective=sc.objective,
            non_penetration=sc.non_penetration,
        )  # fmt: skip
        return sol.result, cpu, merged_stats(list(sol.stats))

    def solves(self, prob: GraspProblem, sc, k: int | None = None) -> Solves:
        """k solves (cfg.repeats), and more until cfg.solve_seconds of solving (MAX_SOLVES).

        A median of a few solves of a few ms each spans a fraction of a second, which a
        short disturbance on a shared machine spoils whole; the time floor spreads it.
        """
        k = k or self.cfg.repeats
        walls, cpus, fns, r, st = [], [], [], None, {}
        for i in range(MAX_SOLVES):
            r, cpu, st = self.solve_once(prob, sc)
            walls.append(r.solve_time)
            cpus.append(cpu)
            fns.append(sum(v for key, v in st.items() if key.startswith("t_wall_nlp")))
            if i == 0 and r.solve_time > SLOW_SOLVE:
                k = min(k, 3)
            if i + 1 >= k and (r.solve_time > SLOW_SOLVE or sum(walls) >= self.cfg.solve_seconds):
                break
        calls = {key[7:]: int(v) for key, v in st.items() if key.startswith("n_call_nlp")}
        key = (sc.name, sc.n_z, sc.nodes, sc.objective, sc.non_penetration, repr(prob.options))
        self.samples.setdefault(key, []).extend(zip(walls, cpus, strict=True))
        return Solves(Summary.of(walls), Summary.of(cpus), Summary.of(fns), r, st, calls, key)

    def pooled(self, s: Solves) -> tuple[Summary, Summary]:
        """(wall, CPU) over every solve of s's configuration in the run, in any section.

        The target rows are solved in several sections (N = 10 table, growth,
        optimisations, peer) minutes apart; their pooled median is less at the mercy
        of one disturbance of the shared machine than any one section's.
        """
        walls, cpus = zip(*self.samples[s.key], strict=True)
        return Summary.of(walls), Summary.of(cpus)


def merged_stats(stages: list[dict]) -> dict:
    """CasADi's timers and call counts summed over a solve's IPOPT runs (its stages)."""
    out: dict = {"stages": len(stages)}
    for st in stages:
        for k, v in st.items():
            if k.startswith(("t_wall_", "t_proc_", "n_call_")) and isinstance(v, (int, float)):
                out[k] = out.get(k, 0) + v
    if stages:
        out["return_status"] = stages[-1].get("return_status")
    return out


def free_variables(prob: GraspProblem, n_z: int | None) -> int:
    """Unknowns IPOPT optimises: amplitudes beyond n_z are fixed at 0 and removed."""
    if prob.S is None or n_z is None:
        return prob.n_variables
    return prob.n_variables - (prob.n_a - n_z) * prob.nodes


def row_label(n_z) -> str:
    return "full" if n_z is None else f"n_z = {n_z}"


# -- 1. build and solve at N = 10 ---------------------------------------------------------------


def bench_table(b: Bench, rep: Report) -> dict:
    cfg = b.cfg
    rep.section("Build and solve, N = 10")
    grasps = ("tripod",) if cfg.quick else GRASPS
    n_zs = [5] if cfg.quick else [15, 5, 1]
    structures = ([(k, n_zs) for k in ["synergy"]] if b.has_synergies else []) + [("full", [None])]
    build_rows, solve_rows, out = [], [], {"solves": {}, "builds": {}, "problems": {}}
    for grasp in grasps:
        for model, values in structures:
            sc0 = b.scenario(grasp, values[0], 10)
            wall, cpu, prob = b.builds(sc0, cfg.repeats)
            out["builds"][(grasp, model)] = wall
            out["problems"][(grasp, model)] = prob
            case = f"{grasp} {model} N=10"
            rep.record(case, "build wall", "s", wall)
            rep.record(case, "build CPU", "s", cpu)
            rep.record(case, "variables", "-", prob.n_variables)
            rep.record(case, "constraints", "-", prob.n_constraints)
            serves = len(values) * len(OBJECTIVES)
            build_rows.append([
                grasp, model, wall.text(), cpu.text(), prob.n_variables, prob.n_constraints,
                serves if model == "full" else f"{serves} here (all 15 n_z x 2 in the sweep)",
            ])  # fmt: skip
            for n_z in values:
                for objective in OBJECTIVES:
                    sc = b.scenario(grasp, n_z, 10, objective)
                    s = b.solves(prob, sc)
                    out["solves"][(grasp, n_z, objective)] = s
                    r = s.result
                    case = f"{grasp} {row_label(n_z)} {objective} N=10"
                    rep.record(case, "solve wall", "s", s.wall)
                    rep.record(case, "solve CPU", "s", s.cpu)
                    rep.record(case, "iterations", "-", s.iterations)
                    rep.record(case, "wall per iteration", "s", s.per_iteration)
                    rep.record(case, "converged", "-", int(r.converged), r.status)
                    rep.record(case, "free variables", "-", free_variables(prob, n_z))
                    solve_rows.append([
                        grasp, row_label(n_z), objective, s.iterations, ms(s.wall), ms(s.cpu),
                        f"{s.per_iteration.median * 1e3:.2f}",
                        f"{s.functions.median / s.wall.median:.0%}",
                        "yes" if r.converged else "no", r.status, f"{r.J1:.1e}", f"{r.J2:.1e}",
                    ])  # fmt: skip
    rep.line(
        "One NLP per structure (grasp x synergy-or-full x N) serves every n_z and both "
        "objectives: n_z selects amplitudes by their bounds, the J2 weight is a parameter. "
        "Build = `GraspProblem(...)`: symbolic construction and `casadi.nlpsol` creation."
    )
    rep.line()
    rep.table(
        ["grasp", "structure", "build wall [s]", "build CPU [s]", "variables", "constraints",
         "rows it serves"],
        build_rows,
    )  # fmt: skip
    rep.line(
        "Solve = `GraspProblem.solve` from no given start, as `pingrasp.solve` runs it: "
        "for N > 1 the 1-node problem first, then the N-node one from that grasp spread over "
        "the nodes (`GraspResult.solve_time`: the IPOPT wall time of both stages; "
        "iterations: both stages), and the process CPU time of `GraspProblem.solve`. The "
        "build of a structure with N > 1 includes its 1-node problem. "
        f"Cells: median (min, IQR) of {cfg.solve_count()}. "
        "'in functions': share of the wall time spent evaluating the NLP's CasADi functions."
    )
    rep.line()
    rep.table(
        ["grasp", "model", "objective", "iterations", "wall [ms]", "CPU [ms]", "ms/iteration",
         "in functions", "converged", "IPOPT status", "J1 [m^2]", "J2"],
        solve_rows,
    )  # fmt: skip
    return out


# -- 2. growth with N ---------------------------------------------------------------------------


def bench_growth(b: Bench, rep: Report) -> dict:
    cfg = b.cfg
    rep.section("Growth with N")
    models = ([5] if b.has_synergies else []) + [None]
    data = {}
    rows = []
    for n_z in models:
        for N in cfg.nodes:
            sc = b.scenario("tripod", n_z, N)
            bw, _, prob = b.builds(sc, cfg.repeats)
            s = b.solves(prob, sc)
            data[(n_z, N)] = (bw, s, prob)
            case = f"tripod {row_label(n_z)} J1+J2 N={N}"
            rep.record(case, "build wall", "s", bw)
            rep.record(case, "solve wall", "s", s.wall)
            rep.record(case, "solve CPU", "s", s.cpu)
            rep.record(case, "iterations", "-", s.iterations)
            rep.record(case, "wall per iteration", "s", s.per_iteration)
            rep.record(case, "variables", "-", prob.n_variables)
            rep.record(case, "free variables", "-", free_variables(prob, n_z))
            rep.record(case, "constraints", "-", prob.n_constraints)
            rows.append([
                row_label(n_z), N, free_variables(prob, n_z), prob.n_constraints, bw.text(),
                ms(s.wall), ms(s.cpu), s.iterations, stage_iterations(s.result),
                f"{s.per_iteration.median * 1e3:.2f}",
                f"{s.functions.median / s.wall.median:.0%}", "yes" if s.result.converged else "no",
            ])  # fmt: skip
    rep.line(
        "Tripod, J1 + J2, synergy n_z = 5 and the full model. 'variables' are those IPOPT "
        "optimises (fixed amplitudes removed). 'iterations' of both stages; 'per stage': the "
        "1-node stage + the N-node one (the N-node stage starts from a grasp and only verifies "
        "it, so the solve time grows with N through the cost of IPOPT's set-up of the N-node "
        "problem and of those few iterations)."
    )
    rep.line()
    rep.table(
        ["model", "N", "variables", "constraints", "build [s]", "solve wall [ms]",
         "solve CPU [ms]", "iterations", "per stage", "ms/iteration", "in functions",
         "converged"],
        rows,
    )  # fmt: skip
    fits = growth_fits(data, models, cfg.nodes)
    rep.line("Exponent a of a least-squares fit t ~ N^a on log-log axes:")
    rep.line()
    fit_rows = []
    for (n_z, what, span), a in fits.items():
        rep.record(f"tripod {row_label(n_z)} J1+J2", f"exponent of {what}", "-", a, span)
        fit_rows.append([row_label(n_z), what, span, f"{a:.2f}"])
    rep.table(["model", "quantity", "N range", "exponent"], fit_rows)
    return {"data": data, "fits": fits}


def stage_iterations(r) -> str:
    """'1-node + N-node' iterations of a result (its own count when it had one stage)."""
    stages = [st["iterations"] for st in r.info.get("stages", [])]
    return " + ".join(str(k) for k in [*stages, r.iterations - sum(stages)])


def growth_fits(data: dict, models, nodes) -> dict:
    fits = {}
    spans = [("N = 10 ... 80", [n for n in nodes if 10 <= n <= 80]), ("all N", list(nodes))]
    quantities = {
        "solve wall": lambda bw, s: s.wall.median,
        "solve CPU": lambda bw, s: s.cpu.median,
        "iterations": lambda bw, s: s.iterations,
        "wall per iteration": lambda bw, s: s.per_iteration.median,
        "build": lambda bw, s: bw.median,
    }
    for n_z in models:
        for what, get in quantities.items():
            for span, Ns in spans:
                Ns = [n for n in Ns if (n_z, n) in data]
                if len(Ns) >= 2:
                    fits[(n_z, what, span)] = loglog_slope(
                        Ns, [get(*data[(n_z, n)][:2]) for n in Ns]
                    )
    return fits


# -- 3. price of the full model -----------------------------------------------------------------


def bench_price(b: Bench, rep: Report, growth: dict) -> dict:
    N = b.cfg.price_nodes
    rep.section("Price of the full model")
    data = growth["data"]
    if (5, N) not in data or (None, N) not in data:
        rep.line("Not measured: no synergy matrix.")
        return {}
    _, syn, psyn = data[(5, N)]
    _, full, pfull = data[(None, N)]
    ratio_wall = full.wall.median / syn.wall.median
    ratio_cpu = full.cpu.median / syn.cpu.median
    ratio_it = full.per_iteration.median / syn.per_iteration.median
    case = f"tripod J1+J2 N={N}"
    rep.record(case, "full / synergy solve wall", "ratio", ratio_wall)
    rep.record(case, "full / synergy solve CPU", "ratio", ratio_cpu)
    rep.record(case, "full / synergy wall per iteration", "ratio", ratio_it)
    nz = 5
    paper = (26 - nz) * N
    measured = free_variables(pfull, None) - free_variables(psyn, nz)
    rep.record(case, "variables removed by synergies (IPOPT's count)", "-", measured)
    rep.record(case, "variables removed by synergies, paper (26 - n_z) N", "-", paper)
    rep.line(f"Tripod, J1 + J2, N = {N}, the same run as the growth table.")
    rep.line()
    rep.table(
        ["model", "variables (built)", "variables (IPOPT, fixed removed)", "constraints",
         "iterations", "solve wall [ms]", "solve CPU [ms]", "ms/iteration"],
        [
            ["synergy n_z = 5", psyn.n_variables, free_variables(psyn, nz), psyn.n_constraints,
             syn.iterations, ms(syn.wall), ms(syn.cpu), f"{syn.per_iteration.median * 1e3:.2f}"],
            ["full", pfull.n_variables, free_variables(pfull, None), pfull.n_constraints,
             full.iterations, ms(full.wall), ms(full.cpu),
             f"{full.per_iteration.median * 1e3:.2f}"],
        ],
    )  # fmt: skip
    cheaper = "cheaper" if ratio_it > 1 else "dearer"
    fewer = "more" if syn.iterations > full.iterations else "fewer"
    rep.line(
        f"**full / synergy: {ratio_wall:.2f} (wall), {ratio_cpu:.2f} (CPU), "
        f"{ratio_it:.2f} per iteration.** Iterations (1-node + N-node stage): synergy "
        f"{stage_iterations(syn.result)}, full {stage_iterations(full.result)}. The synergy "
        f"model removes {measured} variables here, not the paper's (26 - n_z) N = {paper}: "
        f"pingrasp's multiple shooting keeps the node postures q_n (27 per node) as unknowns "
        f"in both models, so synergies remove only the difference between the joint "
        f"increments (20 per node) and the amplitudes (n_z per node), and each node's chain "
        f"constraint couples the 20 joint coordinates to the amplitudes through the dense "
        f"20 x n_z block of S (the full model's is the identity; factor sizes in 'Where the "
        f"time goes'). Here an iteration of the synergy model is {cheaper} than one of the "
        f"full model, and the synergy model needs {fewer} iterations: the count is set by "
        f"the 1-node stage, where the grasp is closed within the n_z-dimensional posture "
        f"space against the full model's 20 free joints."
    )
    # relative spread of the ratio: the two medians' IQRs, relative
    spread = syn.wall.iqr / syn.wall.median + full.wall.iqr / full.wall.median
    return {"ratio_wall": ratio_wall, "ratio_cpu": ratio_cpu, "N": N, "spread": spread}


# -- 4. kinematics ------------------------------------------------------------------------------


def bench_kinematics(b: Bench, rep: Report) -> dict:
    cfg = b.cfg
    rep.section("Kinematics")
    sc = b.scenario("tripod", None, 1)
    hand = b.solver.hand(sc)
    model, data = hand.model, hand.model.createData()
    q = sc.initial_configuration(hand, None)
    kin = SymbolicKinematics(model)
    frames = kin.function("frames")
    surfaces = [hand.surface(c) for c in sc.contacts]
    qs = ca.SX.sym("q", model.nq)
    oMi = kin.placements(qs)
    contact_out = []
    for s in surfaces:
        contact_out += list(kin.frame_placement(qs, s.frame_id, oMi))
    contact = ca.Function("fk_contacts", [qs], contact_out)
    M = 1000
    Q = ca.DM(np.tile(q[:, None], (1, M)))
    frames_map, contact_map = frames.map(M, "serial"), contact.map(M, "serial")

    def pinocchio_fk():
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)

    loops, reps = cfg.micro_loops, cfg.micro_repeats
    t = {
        "Pinocchio forwardKinematics + updateFramePlacements (Python call)": per_call(
            pinocchio_fk, loops, reps
        ),
        "Pinocchio forwardKinematics only (Python call)": per_call(
            lambda: pin.forwardKinematics(model, data, q), loops, reps
        ),
        f"CasADi FK of all {model.nframes} frames, Function call from Python": per_call(
            lambda: frames(q), max(loops // 10, 10), reps
        ),
        f"CasADi FK of all {model.nframes} frames, per column of a map({M})": per_call(
            lambda: frames_map(Q), max(loops // 1000, 2), reps
        ).scaled(1.0 / M),
        "CasADi FK of the 3 contact frames, Function call from Python": per_call(
            lambda: contact(q), loops, reps
        ),
        f"CasADi FK of the 3 contact frames, per column of a map({M})": per_call(
            lambda: contact_map(Q), max(loops // 1000, 2), reps
        ).scaled(1.0 / M),
    }
    # the same numbers: CasADi's contact placements against Pinocchio's
    pinocchio_fk()
    got = contact(q)
    err = max(
        max(
            np.abs(np.array(got[2 * k]) - data.oMf[s.frame_id].rotation).max(),
            np.abs(np.array(got[2 * k + 1]).ravel() - data.oMf[s.frame_id].translation).max(),
        )
        for k, s in enumerate(surfaces)
    )
    floor = t["Pinocchio forwardKinematics + updateFramePlacements (Python call)"].median
    rows = []
    for name, s in t.items():
        rep.record(name, "time per evaluation", "s", s)
        rep.record(name, "ratio to Pinocchio FK + frames", "ratio", s.median / floor)
        rows.append([name, s.scaled(1e6).text(), f"{s.median / floor:.1f}"])
    rep.line(
        f"One evaluation on the tripod's q_0 (timeit, {reps} runs of up to {loops} loops; "
        f"'map' evaluates {M} columns in one call, so it shows the compiled-graph cost without "
        f"Python's call overhead, which is what IPOPT sees). CasADi and Pinocchio agree to "
        f"{err:.1e} on the contact placements."
    )
    rep.line()
    rep.table(["evaluation", "time [us]", "ratio to Pinocchio FK + frames"], rows)
    tripod = b.problems_nlp_g
    if tripod:
        rep.line(
            f"Inside the NLP (tripod n_z = 5, N = 10): one evaluation of all constraints g "
            f"(10 Lie-group integrations + FK at the final node + contact rows) takes "
            f"{tripod[0] * 1e6:.0f} us, one Lagrangian Hessian {tripod[1] * 1e6:.0f} us "
            f"(CasADi's own timers, median over the solves of the N = 10 table)."
        )
    rep.record("CasADi vs Pinocchio contact placements", "max abs difference", "m or -", err)
    return t


# -- 5. the peer --------------------------------------------------------------------------------


def bench_peer(b: Bench, rep: Report) -> dict:
    cfg = b.cfg
    rep.section("Peer: SciPy SLSQP")
    if not b.has_synergies:
        rep.line("Not measured: the peer solves the synergy problem and no matrix was found.")
        return {}
    out, rows = {}, []
    for N in (1,) if cfg.quick else (1, 10):
        sc = b.scenario("tripod", 5, N)
        prob = b.build(sc)
        ours = b.solves(prob, sc)
        obj = sc.make_object()
        q0 = sc.initial_configuration(prob.hand, prob.synergies)
        peer = SlsqpPeer(prob, obj, q0, 5)
        J1c, J2c, _ = peer._evaluate(peer.pingrasp_point(ours.result))
        check = abs((J1c + J2c) - ours.result.J)
        r = ours.result
        rows.append([
            "pingrasp (IPOPT, exact derivatives)", N, r.iterations, ms(ours.wall),
            f"{r.J:.1e}", f"{r.J1:.1e}", f"{r.constraint_violation:.0e}", "1",
        ])  # fmt: skip
        rep.record(f"pingrasp N={N}", "solve wall", "s", ours.wall)
        rep.record(f"pingrasp N={N}", "J", "-", r.J)
        out[N] = {"pingrasp": ours, "check": check}
        for label, ftol in (("SciPy default ftol = 1e-6", 1e-6), ("ftol = 1e-12", 1e-12)):
            k = 1 if cfg.quick else cfg.repeats
            runs = [peer.solve(ftol=ftol) for _ in range(k)]
            pr = runs[-1]
            t = Summary.of([x.time for x in runs])
            ratio = t.median / ours.wall.median
            out[N][ftol] = (t, pr, ratio)
            case = f"SLSQP {label} N={N}"
            rep.record(case, "solve wall", "s", t)
            rep.record(case, "J", "-", pr.J)
            rep.record(case, "iterations", "-", pr.iterations)
            rep.record(case, "kinematics evaluations", "-", pr.evaluations)
            rep.record(case, "time / pingrasp time", "ratio", ratio)
            rows.append([
                f"SLSQP, FD gradients, {label}", N, pr.iterations, ms(t), f"{pr.J:.1e}",
                f"{pr.J1:.1e}", f"{pr.violation:.0e}", f"{ratio:.1f}",
            ])  # fmt: skip
        rep.record(f"N={N}", "|J_peer(x_pingrasp) - J_pingrasp|", "-", check)
    rep.line(
        "The same problem for both: tripod, synergy model with n_z = 5, objective J1 + J2, "
        "the same unknowns (wrist twists and synergy amplitudes of each node, contact "
        "coordinates), bounds (per-node increments, surface coordinates) and constraints "
        "(joint limits at every node, contact points outside the object's core), the same "
        "start (no motion, contacts facing the object). SLSQP sees the single-shooting form "
        "(q_n computed by `pin.integrate`, contacts by `pin.forwardKinematics` + "
        "`pin.updateFramePlacements`) with SciPy's default two-point finite differences; "
        "pingrasp's NLP is built with the same N (N = 1: the final posture only; N = 10: the "
        "reach). Peer code: `benchmarks/peer.py`; its objective evaluated at pingrasp's "
        "solution reproduces pingrasp's J to "
        + ", ".join(f"{out[N]['check']:.0e} (N = {N})" for N in out)
        + ". Run with OPENBLAS_NUM_THREADS="
        + os.environ.get("OPENBLAS_NUM_THREADS", "unset")
        + "."
    )
    rep.line()
    rep.table(
        ["solver", "N", "iterations", "wall [ms]", "J = J1 + J2", "J1 [m^2]", "violation",
         "time / pingrasp"],
        rows,
    )  # fmt: skip
    return out


# -- 6. the sweep -------------------------------------------------------------------------------


class SweepProbes:
    """Time spent in the sweep's per-row post-processing (in-process runs only).

    Wraps ``pingrasp.study.sweep.analyse_result`` (the grasp analysis) and
    ``pingrasp.study.scenario.verify_grasp`` (coal's check) with timers; with
    ``linf=True`` the analysis computes the L-infinity hull of every row, as the
    sweep did before (``compute_linf=True``; the sweep now asks ``"if_closure"``).
    """

    def __init__(self, linf: bool | None = None):
        self.linf = linf
        self.analysis = self.verification = 0.0
        self._undo: list = []

    def _wrap(self, module, name: str, attr: str, **fixed) -> None:
        original = getattr(module, name, None)
        if original is None:  # the API moved: nothing to time
            return

        def timed_call(*args, **kwargs):
            t = time.perf_counter()
            try:
                return original(*args, **{**kwargs, **fixed})
            finally:
                setattr(self, attr, getattr(self, attr) + time.perf_counter() - t)

        setattr(module, name, timed_call)
        self._undo.append((module, name, original))

    def __enter__(self) -> SweepProbes:
        import pingrasp.analysis.grasp
        import pingrasp.study.solver

        self._wrap(pingrasp.analysis.grasp, "analyse_result", "analysis",
                   **({"compute_linf": True} if self.linf else {}))  # fmt: skip
        self._wrap(pingrasp.study.solver, "verify_grasp", "verification")
        return self

    def __exit__(self, *exc) -> None:
        for module, name, original in self._undo:
            setattr(module, name, original)


SWEEP_BEFORE = "before (IPOPT's defaults, cold starts, L-infinity hull of every row)"
# name: (SolverOptions fields, L-infinity hull of every row)
SWEEP_VARIANTS = {
    "now": (None, None),
    "now, with the L-infinity hull of every row": (None, True),
    SWEEP_BEFORE: (BEFORE, True),
}


def run_sweeps(b: Bench, jobs: int, settings: dict | None, linf: bool | None) -> dict:
    """``run_sweep`` of Tables 1 and 2, repeated; wall times and the last run's breakdown."""
    from pingrasp.study.sweep import run_sweep, total_build_time

    cfg = b.cfg
    overrides = None if settings is None else {"solver": SolverOptions(**settings)}
    walls, cpus, rows = [], [], None
    for _ in range(cfg.sweep_repeats):
        with tempfile.TemporaryDirectory() as d, SweepProbes(linf) as probes:
            t0, c0 = time.perf_counter(), process_and_children_cpu()
            rows = run_sweep(
                GRASPS[::-1], d, jobs=jobs, progress=False, save_results=False,
                synergy_file=cfg.synergy_file, overrides=overrides, simulate=False,
            )  # fmt: skip
            walls.append(time.perf_counter() - t0)
            cpus.append(process_and_children_cpu() - c0)
    out = {
        "wall": Summary.of(walls), "cpu": Summary.of(cpus), "rows": len(rows),
        "converged": sum(bool(r.converged) for r in rows),
        "solve": sum(r.solve_time_s or 0.0 for r in rows),
        "build": total_build_time(rows), "iterations": sum(r.iterations or 0 for r in rows),
    }  # fmt: skip
    if jobs == 1:  # the probes only see this process
        out["analysis"], out["verification"] = probes.analysis, probes.verification
        out["rest"] = walls[-1] - out["solve"] - out["build"] - probes.analysis
        out["rest"] -= probes.verification
    return out


def bench_sweep(b: Bench, rep: Report) -> dict:
    cfg = b.cfg
    rep.section("Sweep of Tables 1 and 2")
    if cfg.quick:
        rep.line("Not run with --quick.")
        return {}
    runs = {("now", 1): run_sweeps(b, 1, None, None), ("now", 2): run_sweeps(b, 2, None, None)}
    for name, (settings, linf) in SWEEP_VARIANTS.items():
        if name != "now":
            runs[(name, 1)] = run_sweeps(b, 1, settings, linf)
    rep.line(
        "`run_sweep(('prismatic', 'tripod'), tmp, jobs=..., save_results=False, simulate=False)` "
        "end to end (hand loading, builds, solves, coal verification, grasp analysis, row "
        "files; not the MuJoCo check, whose cost docs/benchmarks_hold.md measures), a fresh "
        f"temporary folder each time, median of {cfg.sweep_repeats} runs. The breakdown "
        "(last run; jobs = 1 only) times the solves (IPOPT), the builds, coal's verification "
        "and the grasp analysis (`analyse_result`: force closure, epsilon L1 and L-infinity, "
        "GWS volume) in this process. The sweep computes the L-infinity hull only for the rows "
        "in force closure (without it epsilon L-infinity is 0); the variants pass the solver "
        "settings of before through `run_sweep`'s `overrides` and a wrapper of "
        "`analyse_result(..., compute_linf=True)` for the hull of every row."
    )
    rep.line()
    tab = []
    for (name, jobs), o in runs.items():
        case = f"run_sweep jobs={jobs}, {name}"
        rep.record(case, "wall", "s", o["wall"])
        rep.record(case, "CPU, this process and its workers", "s", o["cpu"])
        rep.record(case, "rows", "-", o["rows"])
        rep.record(case, "rows converged", "-", o["converged"])
        rep.record(case, "sum of solve times (last run)", "s", o["solve"])
        rep.record(case, "sum of builds (last run)", "s", o["build"])
        cells = ["-"] * 3
        if jobs == 1:
            rep.record(case, "grasp analysis (last run)", "s", o["analysis"])
            rep.record(case, "coal verification (last run)", "s", o["verification"])
            rep.record(case, "everything else (last run)", "s", o["rest"])
            cells = [f"{o['analysis']:.2f}", f"{o['verification']:.2f}", f"{o['rest']:.2f}"]
        tab.append([name, jobs, o["wall"].text(), o["cpu"].text(), f"{o['converged']}/{o['rows']}",
                    o["iterations"], f"{o['solve']:.2f}", f"{o['build']:.2f}", *cells])  # fmt: skip
    rep.table(
        ["variant", "jobs", "wall [s]", "CPU [s]", "converged", "iterations", "solves [s]",
         "builds [s]",
         "grasp analysis [s]", "coal verification [s]", "everything else [s]"],
        tab,
    )  # fmt: skip
    now1 = runs[("now", 1)]["wall"].median
    sp = now1 / runs[("now", 2)]["wall"].median
    rep.record("run_sweep now", "speed-up jobs=2 over jobs=1", "ratio", sp)
    text = [f"2 jobs over 1: {sp:.2f}x"]
    for name in list(SWEEP_VARIANTS)[1:]:
        r = runs[(name, 1)]["wall"].median / now1
        rep.record(f"run_sweep jobs=1, {name}", "this variant / now", "ratio", r)
        text.append(f"{name} / now: {r:.2f}")
    rep.line("Ratios of medians: " + "; ".join(text) + ".")
    rep.line()
    c1, c2 = runs[("now", 1)]["cpu"].median, runs[("now", 2)]["cpu"].median
    rep.line(
        f"jobs = 2 spends {c2 - c1:+.1f} s more CPU than jobs = 1 ({c2:.1f} s vs {c1:.1f} s, "
        "this process and its workers): two `spawn` workers import pingrasp and build their "
        "own NLPs. Its wall time depends on two free cores, which this shared 2-core machine "
        "rarely has: read the CPU column, and the minimum, for what 2 jobs can do."
    )
    return runs


# -- 7. ablations -------------------------------------------------------------------------------


def sweep_rows(b: Bench, grasps=GRASPS, quick: bool = False):
    """The (grasp, n_z, objective) rows of the sweep, grouped by structure."""
    n_zs = ([5, 1] if quick else list(range(15, 0, -1))) if b.has_synergies else []
    out = []
    for g in grasps:
        out += [(g, k, o) for o in OBJECTIVES for k in n_zs]
        out += [(g, None, o) for o in OBJECTIVES]
    return out


def solve_pass(b: Bench, rows, extra=None, settings=None, rebuild=False) -> dict:
    """Solve rows in-process: one NLP per structure (or one per row); totals."""
    problems = {}
    it = conv = 0
    wall = cpu = build = 0.0
    statuses: dict[str, int] = {}
    t0 = time.perf_counter()
    for g, n_z, o in rows:
        sc = b.scenario(g, n_z, 10, o)
        key = (g, n_z is None) if not rebuild else (g, n_z, o)
        if key not in problems:
            t = time.perf_counter()
            problems[key] = b.build(sc, extra, settings)
            build += time.perf_counter() - t
        r, c, _ = b.solve_once(problems[key], sc)
        it += r.iterations
        conv += bool(r.converged)
        wall += r.solve_time
        cpu += c
        statuses[r.status] = statuses.get(r.status, 0) + 1
    total = time.perf_counter() - t0
    return {"total": total, "build": build, "solve": wall, "cpu": cpu, "iterations": it,
            "converged": conv, "rows": len(rows), "statuses": statuses}  # fmt: skip


def passes(b: Bench, rows, k: int, **kw) -> dict:
    runs = [solve_pass(b, rows, **kw) for _ in range(k)]
    last = runs[-1]
    return {**last, **{f"{x}_s": Summary.of([r[x] for r in runs]) for x in
                       ("total", "build", "solve", "cpu")}}  # fmt: skip


def status_text(st: dict) -> str:
    short = {"Solve_Succeeded": "ok", "Solved_To_Acceptable_Level": "acceptable",
             "Maximum_Iterations_Exceeded": "max-iter"}  # fmt: skip
    return ", ".join(f"{short.get(k, k)} {v}" for k, v in sorted(st.items()))


def bench_ablations(b: Bench, rep: Report, table: dict) -> dict:
    cfg = b.cfg
    rep.section("Ablations")
    out = {}
    k = 1 if cfg.quick else cfg.sweep_repeats
    # (a) one NLP per structure vs one per row
    rows = sweep_rows(b, ("tripod",), quick=cfg.quick)
    shared = passes(b, rows, k)
    rebuilt = passes(b, rows, k, rebuild=True)
    ratio = rebuilt["total_s"].median / shared["total_s"].median
    out["a"] = ratio
    rep.line(
        f"**(a) One NLP per structure vs one per row.** The tripod's sweep ({len(rows)} rows), "
        f"in-process, builds included; 'one per row' builds a fresh `GraspProblem` for every "
        f"row, as pingrasp did when n_z and the objective were part of the structure. "
        f"Median of {k} runs."
    )
    rep.line()
    tab = []
    for name, p in (("one NLP per structure (now)", shared), ("one NLP per row", rebuilt)):
        rep.record(f"(a) {name}", "wall, builds + solves", "s", p["total_s"])
        rep.record(f"(a) {name}", "builds", "s", p["build_s"])
        tab.append([name, p["total_s"].text(), p["build_s"].text(), p["solve_s"].text(),
                    p["converged"], p["rows"]])  # fmt: skip
    rep.table(["", "total wall [s]", "builds [s]", "solves [s]", "converged", "rows"], tab)
    rep.record("(a)", "one per row / one per structure", "ratio", ratio)
    rep.line(f"One per row / one per structure: **{ratio:.2f}**.")
    rep.line()
    # (b) tolerances, and (c) MUMPS options, at the level of the whole sweep (solves only)
    rows = sweep_rows(b, ("tripod",) if cfg.quick else GRASPS, quick=cfg.quick)
    settings = [
        ("current: tol 1e-10, acceptable 1e-8", None, NEW_TOL),
        ("previous: tol 1e-14, acceptable 1e-10", None, OLD_TOL),
    ]
    mumps = [
        ("mumps_pivot_order = 7 (IPOPT's default: MUMPS chooses)", {"mumps_pivot_order": 7}),
        ("mumps_pivot_order = 6 (QAMD)", {"mumps_pivot_order": 6}),
        ("mumps_pivot_order = 5 (METIS)", {"mumps_pivot_order": 5}),
        ("mumps_scaling = 0 (no scaling)", {"mumps_scaling": 0}),
    ]
    if cfg.quick:
        mumps = mumps[:1]
    settings += [(name, extra, NEW_TOL) for name, extra in mumps]
    # the unit of J1 in the objective J1 + J2 (pingrasp's first was the metre)
    lengths = [1.0] if cfg.quick else [1.0, 0.1, 0.03]
    settings += [(f"closure_length = {v:g} m", None, {**NEW_TOL, "closure_length": v})
                 for v in lengths]  # fmt: skip
    sweep_level = {}
    for name, extra, tol in settings:
        sweep_level[name] = passes(b, rows, k, extra=extra, settings=tol)
    base = sweep_level[settings[0][0]]
    rep.line(
        f"**(b) IPOPT tolerances, (c) MUMPS options and (d) the unit of J1 in J1 + J2 "
        f"(`closure_length`; current: 0.06 m) over the sweep's {len(rows)} solves** "
        f"(in-process, one NLP per structure, N = 10; builds excluded; median of {k} runs; "
        f"iterations and statuses are deterministic). 'current' is pingrasp now (MUMPS with "
        f"the AMD ordering); 'converged' is pingrasp's criterion "
        f"(J1 <= 1e-12 m^2, |J2| <= 1e-10, constraints within 1e-8)."
    )
    rep.line()
    tab = []
    for name, p in sweep_level.items():
        r_w = p["solve_s"].median / base["solve_s"].median
        r_c = p["cpu_s"].median / base["cpu_s"].median
        case = f"(b-d) {name}"
        rep.record(case, "sum of solve wall", "s", p["solve_s"])
        rep.record(case, "sum of solve CPU", "s", p["cpu_s"])
        rep.record(case, "iterations", "-", p["iterations"])
        rep.record(case, "converged", "-", p["converged"], status_text(p["statuses"]))
        rep.record(case, "solve wall / current", "ratio", r_w)
        tab.append([name, p["solve_s"].text(), p["cpu_s"].text(), f"{r_w:.2f}", f"{r_c:.2f}",
                    p["iterations"], f"{p['converged']}/{p['rows']}",
                    status_text(p["statuses"])])  # fmt: skip
    rep.table(
        ["setting", "solves wall [s]", "solves CPU [s]", "wall / current", "CPU / current",
         "iterations", "converged", "IPOPT status"],
        tab,
    )  # fmt: skip
    out["sweep_level"] = sweep_level
    out["options"] = bench_options(b, rep, table)
    out["jit"] = bench_jit(b, rep, table)
    return out


def bench_options(b: Bench, rep: Report, table: dict) -> dict:
    """IPOPT options on the target row (tripod, n_z = 5, J1 + J2, N = 10)."""
    cfg = b.cfg
    n_z = 5 if b.has_synergies else None
    sc = b.scenario("tripod", n_z, 10)
    options = [
        ("pingrasp's settings (now)", {}),
        ("mumps_pivot_order = 7", {"mumps_pivot_order": 7}),
        ("mumps_scaling = 0", {"mumps_scaling": 0}),
        ("linear_solver = spral", {"linear_solver": "spral"}),
        ("mu_strategy = adaptive", {"mu_strategy": "adaptive"}),
        ("hessian_approximation = limited-memory", {"hessian_approximation": "limited-memory"}),
    ]
    if cfg.quick:
        options = options[:2]
    rows, out = [], {}
    base = None
    for name, extra in options:
        prob = b.build(sc, extra)
        s = b.solves(prob, sc)
        base = base or s
        out[name] = s
        ratio = s.wall.median / base.wall.median
        case = f"(e) tripod {row_label(n_z)} J1+J2 N=10, {name}"
        rep.record(case, "solve wall", "s", s.wall)
        rep.record(case, "iterations", "-", s.iterations)
        rep.record(case, "wall / now", "ratio", ratio)
        rows.append([name, s.iterations, ms(s.wall), ms(s.cpu), f"{ratio:.2f}",
                     "yes" if s.result.converged else "no", s.result.status])  # fmt: skip
    rep.line(
        f"**(e) IPOPT options on one row** (tripod, {row_label(n_z)}, J1 + J2, N = 10; "
        f"{cfg.solve_count()} each). SX graphs and CasADi's common "
        f"subexpression elimination are already in use (the NLP is built in SX; `expand` has "
        f"nothing to do). The bundled IPOPT has MUMPS and SPRAL only. Each option is added "
        f"to pingrasp's settings (both stages of the solve)."
    )
    rep.line()
    rep.table(
        ["option", "iterations", "wall [ms]", "CPU [ms]", "wall / now", "converged",
         "status"],
        rows,
    )  # fmt: skip
    return out


@contextmanager
def jit_nlpsol(flags: str, directory: str):
    """Every ``casadi.nlpsol`` made inside compiles its functions (CasADi JIT, 'shell')."""
    original = ca.nlpsol

    def nlpsol(name, plugin, nlp, opts):
        extra = {"jit": True, "compiler": "shell", "jit_cleanup": False,
                 "jit_options": {"flags": [flags], "cleanup": False}}  # fmt: skip
        return original(name, plugin, nlp, {**opts, **extra})

    ca.nlpsol = nlpsol
    cwd = os.getcwd()
    os.chdir(directory)  # the generated sources and libraries land here
    try:
        yield
    finally:
        os.chdir(cwd)
        ca.nlpsol = original


def bench_jit(b: Bench, rep: Report, table: dict) -> dict:
    cfg = b.cfg
    if cfg.quick or not cfg.jit:
        rep.line("**(f) CasADi JIT:** not run (--quick or --no-jit).")
        return {}
    n_z = 5 if b.has_synergies else None
    sc = b.scenario("tripod", n_z, 10)
    interp_build = table["builds"].get(("tripod", "synergy" if n_z else "full"))
    ref = table["solves"][("tripod", n_z, "j1+j2")]
    rows = [["interpreted SX (pingrasp now)", interp_build.text(), ms(ref.wall),
             ms(ref.functions), "-", "-"]]  # fmt: skip
    out = {}
    for flags in JIT_FLAGS:
        with tempfile.TemporaryDirectory() as d, jit_nlpsol(flags, d):
            prob, bw, _ = timed(b.build, sc)
            s = b.solves(prob, sc)
        # the saving is in the functions: IPOPT's part is the same code either way
        saved = ref.functions.median - s.functions.median
        extra_build = bw - interp_build.median
        breakeven = extra_build / saved if saved > 0 else float("inf")
        structures = 4  # the sweep: 2 grasps x (synergy, full)
        pays = structures * extra_build < 64 * saved
        out[flags] = {"build": bw, "solve": s, "breakeven": breakeven, "pays": pays}
        case = f"(f) JIT {flags}, tripod {row_label(n_z)} J1+J2 N=10"
        rep.record(case, "build incl. compilation", "s", bw, "n=1")
        rep.record(case, "solve wall", "s", s.wall)
        rep.record(case, "function evaluations per solve", "s", s.functions)
        rep.record(case, "solves to repay the compilation", "-", breakeven)
        rows.append([f"JIT, gcc {flags}", f"{bw:.1f} (n=1)", ms(s.wall), ms(s.functions),
                     f"{breakeven:.0f}", "yes" if pays else "no"])  # fmt: skip
    rep.line(
        "**(f) CasADi JIT** (`nlpsol(..., {'jit': True, 'compiler': 'shell', 'jit_options': "
        "{'flags': [...]}})`, gcc): build including compilation (one build), solves of the "
        "tripod row, and how many solves of one structure repay the compilation (extra build "
        "time / time saved in the functions per solve). 'pays in the sweep': 4 structures "
        "compiled vs 64 solves saved."
    )
    rep.line()
    rep.table(
        ["", "build [s]", "solve wall [ms]", "in functions [ms]", "solves to repay",
         "pays in the sweep"],
        rows,
    )  # fmt: skip
    return out


# -- 8. the optimisations, one after the other ------------------------------------------------


def bench_optimisations(b: Bench, rep: Report) -> dict:
    """STEPS on the target rows (N = 10 and N = 1) and on the sweep's solves."""
    cfg = b.cfg
    rep.section("Optimisations")
    n_z = 5 if b.has_synergies else None
    k = 1 if cfg.quick else cfg.sweep_repeats
    rows = sweep_rows(b, ("tripod",) if cfg.quick else GRASPS, quick=cfg.quick)
    steps = [STEPS[0], STEPS[-1]] if cfg.quick else STEPS
    out, tab = {}, []
    for name, settings in steps:
        got = {}
        for N in (10, 1):
            sc = b.scenario("tripod", n_z, N)
            got[N] = b.solves(b.build(sc, None, settings), sc)
        sweep = passes(b, rows, k, settings=settings)
        out[name] = {"N10": got[10], "N1": got[1], "sweep": sweep}
        for N in (10, 1):
            case = f"tripod {row_label(n_z)} J1+J2 N={N}, {name}"
            rep.record(case, "solve wall", "s", got[N].wall)
            rep.record(case, "iterations", "-", got[N].iterations)
        case = f"sweep solves, {name}"
        rep.record(case, "sum of solve wall", "s", sweep["solve_s"])
        rep.record(case, "converged", "-", sweep["converged"], status_text(sweep["statuses"]))
        tab.append([name, f"{ms(got[10].wall)} ({got[10].iterations} it.)",
                    f"{ms(got[1].wall)} ({got[1].iterations} it.)",
                    f"{sweep['solve_s'].text()} ({sweep['iterations']} it.)",
                    f"{sweep['converged']}/{sweep['rows']}"])  # fmt: skip
    base, last = out[steps[0][0]], out[steps[-1][0]]
    for key, label in (("N10", "N = 10"), ("N1", "N = 1")):
        r = base[key].wall.median / last[key].wall.median
        rep.record(f"tripod {row_label(n_z)} J1+J2 {label}", "before / now", "ratio", r)
    rs = base["sweep"]["solve_s"].median / last["sweep"]["solve_s"].median
    rep.record("sweep solves", "before / now", "ratio", rs)
    rep.line(
        "What made pingrasp faster, measured now: the same rows solved with the settings "
        "of before (first line: IPOPT's defaults for the interior-point start, bound_push = "
        "bound_frac = 1e-2, and the barrier subproblems, barrier_tol_factor = 10; MUMPS "
        "choosing its ordering; every solve cold-started at its N nodes) and with the "
        "optimisations added one after the other (`SolverOptions` fields; the last line is "
        "pingrasp now). Tripod, "
        f"{row_label(n_z)}, J1 + J2 (median of {cfg.solve_count()}); the sweep: its "
        f"{len(rows)} solves in-process, one NLP per structure, builds excluded (median of "
        f"{k} runs)."
    )
    rep.line()
    rep.table(
        ["settings", "N = 10 wall [ms]", "N = 1 wall [ms]", "sweep solves [s]",
         "sweep converged"],
        tab,
    )  # fmt: skip
    rep.line(
        f"Before / now: **{base['N10'].wall.median / last['N10'].wall.median:.1f}x** at "
        f"N = 10, **{base['N1'].wall.median / last['N1'].wall.median:.1f}x** at N = 1, "
        f"**{rs:.1f}x** over the sweep's solves. What each does: bound_push and bound_frac "
        "are how far IPOPT moves the start (and the slacks of the inequality rows) into the "
        "interior of the bounds, and a start closer to the given one saved iterations here; "
        "the objective reaches 0 on a manifold of "
        "grasps, where each barrier subproblem converges only linearly, so solving them "
        "loosely saves iterations; MUMPS's own choice of ordering doubled the factor of the "
        "synergy NLP at n_z = 10; and the 1-node start replaces most of the N-node "
        "iterations by iterations of a problem N times smaller: the 1-node grasp spread "
        "evenly over the nodes already solves the N-node problem (planes off or at the final "
        "node), so the N-node stage only verifies it (iterations of the 1-node + the "
        f"N-node stage on the tripod row: {stage_iterations(last['N10'].result)}); and "
        "closure_length is the unit in which the objective J1 + J2 measures J1 (before: "
        "metres): in metres J1's curvature (~1 per m^2 of gap) is three orders below J2's "
        "(~1 / r^2 for a contact point moving on an object of radius r), IPOPT's Hessian "
        "regularisation followed J2, and the steps that close the contacts were damped to "
        "a slow linear approach (J down by ~1.5x per iteration over tens of iterations); "
        "and without planes the N-node stage is given the 1-node solve's multipliers, carried "
        "along the chain (`warm_central`; docs/formulation.md, 'How a solve starts'), which "
        "makes its start a KKT point that IPOPT accepts without an iteration; before, it "
        "started with the constraint multipliers at 0 and IPOPT's bound multipliers of 1, "
        "whose complementarity (the slack of each bound) took 2 to 3 iterations to drive "
        "to 0. "
        "The factor sizes are in 'Where the time goes'."
    )
    rep.line()
    return out


# -- 9. where the time goes ---------------------------------------------------------------------


@contextmanager
def c_stdout_to(path: Path):
    """Redirect the process's file descriptor 1 (where IPOPT prints) to a file."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(path, "w") as f:
        os.dup2(f.fileno(), 1)
        try:
            yield
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)


def ipopt_log(b: Bench, sc, extra: dict) -> dict:
    """One cold-started N-node solve with IPOPT's journal (level 6 + timing statistics) parsed.

    Cold start (no 1-node stage) so that the journal shows one solve of the N-node
    problem from no motion: its linear algebra per iteration.
    """
    opts = {**extra, "print_level": 6, "print_timing_statistics": "yes"}
    prob = b.build(sc, opts, {"coarse_start": False})
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "ipopt.txt"
        with c_stdout_to(path):
            r, _, _ = b.solve_once(prob, sc)
        text = path.read_text(errors="replace")
    factor = [int(x) for x in re.findall(r"INFO\(9\)\) = (\d+)", text)]

    def wall(label):
        m = re.search(rf"^\s*{re.escape(label)}\.*:\s*[\d.]+ \(sys:\s*[\d.]+ wall:\s*([\d.]+)\)",
                      text, re.M)  # fmt: skip
        return float(m.group(1)) if m else float("nan")

    return {
        "iterations": r.iterations,
        "factorizations": len(factor),
        "factor_doubles": float(np.median(factor)) if factor else float("nan"),
        "linear": wall("PDSystemSolverTotal"),
        "functions": wall("Function Evaluations"),
        "overall": wall("OverallAlgorithm"),
    }


def ipopt_floor(nx: int, ng: int, k: int = 20, repeats: int = 7) -> tuple[Summary, Summary]:
    """IPOPT's own cost on an NLP of nx unknowns and ng rows whose functions cost nothing.

    A chained Rosenbrock objective with rows x_i^2 + x_(i+1) in [-1, 1], solved with
    max_iter = 0 and max_iter = k (tolerance 1e-30, so it runs all k): the fixed cost
    of a solve and the cost of an iteration (linear algebra, line search, bookkeeping,
    CasADi's calls), the floor under any NLP of that size on this machine.
    """
    x = ca.SX.sym("x", nx)
    f = ca.sumsqr(x[1:] - x[:-1] ** 2) + ca.sumsqr(1 - x)
    g = ca.vertcat(*[x[i % (nx - 1)] ** 2 + x[i % (nx - 1) + 1] for i in range(ng)])
    x0 = np.full(nx, -1.0)
    times = {}
    for iters in (0, k):
        opts = {"print_level": 0, "sb": "yes", "max_iter": iters, "tol": 1e-30,
                "acceptable_iter": 0, "mumps_pivot_order": 0}  # fmt: skip
        solver = ca.nlpsol("floor", "ipopt", {"x": x, "f": f, "g": g},
                           {"print_time": False, "ipopt": opts})  # fmt: skip
        solver(x0=x0, lbg=-1, ubg=1)
        runs = []
        for _ in range(repeats):
            t = time.perf_counter()
            solver(x0=x0, lbg=-1, ubg=1)
            runs.append(time.perf_counter() - t)
        times[iters] = runs
    fixed = Summary.of(times[0])
    per = Summary.of([(a - b) / k for a, b in zip(times[k], times[0], strict=True)])
    return fixed, per


def bench_where(b: Bench, rep: Report, table: dict, sweep: dict) -> dict:
    rep.section("Where the time goes")
    n_z = 5 if b.has_synergies else None
    s = table["solves"][("tripod", n_z, "j1+j2")]
    build = table["builds"][("tripod", "synergy" if n_z else "full")]
    st = s.stats
    fn = {k[7:]: v for k, v in st.items() if k.startswith("t_wall_nlp") and v > 0}
    total = s.result.solve_time
    rows = []
    for name, v in sorted(fn.items(), key=lambda kv: -kv[1]):
        n = s.calls.get(name, 0)
        rows.append([name, n, f"{v * 1e3:.1f}", f"{v / max(n, 1) * 1e6:.0f}",
                     f"{v / total:.0%}"])  # fmt: skip
    inside = total - sum(fn.values())
    rows.append(["IPOPT itself (linear algebra, line search, ...)", "-", f"{inside * 1e3:.1f}",
                 "-", f"{inside / total:.0%}"])  # fmt: skip
    first = s.result.info.get("stages", [])
    split = "; ".join(
        [f"1-node stage {st['solve_time_s'] * 1e3:.1f} ms ({st['iterations']} iterations)"
         for st in first]
        + [f"N-node stage {(total - sum(st['solve_time_s'] for st in first)) * 1e3:.1f} ms "
           f"({s.iterations - sum(st['iterations'] for st in first)} iterations)"]
    )  # fmt: skip
    rep.line(
        f"Tripod, {row_label(n_z)}, J1 + J2, N = 10, one solve of {total * 1e3:.0f} ms "
        f"({s.iterations} iterations: {split}) after a build of {build.median:.2f} s "
        f"(CasADi's timers, summed over the stages):"
    )
    rep.line()
    rep.table(["part", "calls", "wall [ms]", "per call [us]", "share"], rows)
    rep.line(
        "No Python runs inside IPOPT's loop (no callbacks: CasADi's n_call_callback_fun = "
        f"{int(st.get('n_call_callback_fun', 0))}); the NLP's functions are CasADi SX "
        "virtual-machine code."
    )
    rep.line()
    rep.record("tripod target row", "share in IPOPT itself", "-", inside / total)
    logs = {}
    for name, extra in (("now", {}), ("mumps_pivot_order = 7 (before)", {"mumps_pivot_order": 7})):
        cases = [("n_z = 5", n_z), ("n_z = 10", 10), ("full", None)] if n_z else [("full", None)]
        for label, nz in cases[:1] if b.cfg.quick else cases:
            logs[(name, label)] = ipopt_log(b, b.scenario("tripod", nz, 10), extra)
    tab = []
    for (name, label), lg in logs.items():
        case = f"IPOPT journal, tripod {label} J1+J2 N=10, {name}"
        rep.record(case, "factorizations", "-", lg["factorizations"])
        rep.record(case, "linear-system solves (PDSystemSolverTotal)", "s", lg["linear"], "n=1")
        tab.append([label, name, lg["iterations"], lg["factorizations"],
                    f"{lg['factorizations'] / max(lg['iterations'], 1):.1f}",
                    f"{lg['factor_doubles']:.0f}", f"{lg['linear'] * 1e3:.0f}",
                    f"{lg['functions'] * 1e3:.0f}", f"{lg['overall'] * 1e3:.0f}"])  # fmt: skip
    rep.line(
        "IPOPT's own account (its journal at level 6 with timing statistics, one cold-started "
        "N = 10 solve each, without the 1-node stage; the journal slows a solve a little): "
        "the KKT factorizations (IPOPT factorizes again "
        "with a larger Hessian shift whenever the inertia is wrong, as it is at most "
        "iterations of this nonconvex problem), the size of MUMPS's factor, and the wall "
        "time of the linear-system solves against that of the function evaluations."
    )
    rep.line()
    rep.table(
        ["row", "setting", "iterations", "factorizations", "per iteration",
         "factor size [doubles]", "linear solves [ms]", "functions [ms]", "IPOPT total [ms]"],
        tab,
    )  # fmt: skip
    growth = b.growth_data or {}
    one = growth.get((n_z, 1))
    if one is not None:
        _, s1, p1 = one
        nx, ng = free_variables(p1, n_z), p1.n_constraints
        fixed, per = ipopt_floor(nx, ng)
        floor = fixed.median + s1.iterations * per.median
        fill = (0.010 - fixed.median) / per.median
        rep.record(f"IPOPT floor, {nx} unknowns, {ng} rows", "fixed cost per solve", "s", fixed)
        rep.record(f"IPOPT floor, {nx} unknowns, {ng} rows", "cost per iteration", "s", per)
        rep.record(f"tripod {row_label(n_z)} J1+J2 N=1", "IPOPT floor at its iterations", "s",
                   floor)  # fmt: skip
        rep.line(
            f"**IPOPT's floor.** An NLP of the size of the tripod N = 1 row ({nx} unknowns, "
            f"{ng} rows) whose functions cost nothing (`ipopt_floor`: a chained Rosenbrock "
            f"objective, run for a fixed number of iterations) costs {fixed.median * 1e3:.2f} "
            f"ms per solve plus {per.median * 1e6:.0f} us per iteration (medians; "
            f"min {per.min * 1e6:.0f} us) on this machine. At the {s1.iterations} iterations "
            f"the N = 1 row takes, that is {floor * 1e3:.1f} ms of its "
            f"{s1.wall.median * 1e3:.1f} ms (the rest: the NLP's functions and its larger "
            f"factorizations), and {fill:.0f} iterations at the floor's cost would fill the "
            f"10 ms target by themselves."
        )
        rep.line()
    now = sweep.get(("now", 1))
    if now:
        parts = [("solves (IPOPT)", now["solve"]), ("builds", now["build"]),
                 ("grasp analysis", now["analysis"]), ("coal verification", now["verification"]),
                 ("everything else", now["rest"])]  # fmt: skip
        whole = sum(v for _, v in parts)
        rep.line(
            "End to end, the sweep of Tables 1 and 2 (jobs = 1, last run, "
            f"{whole:.1f} s): "
            + ", ".join(f"{k} {v:.1f} s ({v / whole:.0%})" for k, v in parts)
            + "."
        )
    return {"inside": inside / total}


# -- targets ------------------------------------------------------------------------------------


def targets(b: Bench, rep: Report, res: dict) -> None:
    rep.section("Targets")
    cfg = b.cfg
    T, G, P, S = res["table"], res["growth"], res["peer"], res["sweep"]
    before = (res.get("optimisations") or {}).get(STEPS[0][0])
    rows = []

    def add(name, value, ok, was="-"):
        rows.append([name, value, verdict(ok), was])
        rep.record(name, "verdict", "-", verdict(ok), value)

    n_z = 5 if b.has_synergies else None
    s10 = T["solves"].get(("tripod", n_z, "j1+j2"))
    if s10 is not None:
        wall, cpu = b.pooled(s10)
        add("solve, tripod n_z = 5, J1+J2, N = 10: <= 50 ms (median wall)",
            f"{ms(wall)} ms (CPU {cpu.median * 1e3:.0f} ms; {wall.n} solves)",
            wall.median <= 0.05,
            f"{before['N10'].wall.median * 1e3:.0f} ms" if before else "-")  # fmt: skip
    g1 = G["data"].get((n_z, 1))
    if g1 is not None:
        s1 = g1[1]
        wall, cpu = b.pooled(s1)
        add("solve, tripod n_z = 5, J1+J2, N = 1: <= 10 ms",
            f"{ms(wall)} ms (CPU {cpu.median * 1e3:.0f} ms; {wall.n} solves; "
            f"{s1.iterations} iterations)",
            wall.median <= 0.01,
            f"{before['N1'].wall.median * 1e3:.0f} ms" if before else "-")  # fmt: skip
    worst = max(T["builds"].items(), key=lambda kv: kv[1].median)
    big = max(cfg.nodes)
    at_big = [G["data"][(m, big)][0].median for m in (n_z, None) if (m, big) in G["data"]]
    add(
        "NLP build per structure (N = 10): <= 1 s",
        f"worst {worst[1].median:.2f} s ({worst[0][0]} {worst[0][1]}); "
        f"at N = {big}: up to {max(at_big):.2f} s",
        worst[1].median <= 1.0,
    )
    name = "whole sweep (Tables 1 + 2), 1 job: <= 15 s"
    if ("now", 1) in S:
        now, old = S[("now", 1)], S.get((SWEEP_BEFORE, 1))
        add(name, f"{now['wall'].median:.1f} s ({now['rows']} rows, {now['converged']} "
            f"converged; CPU {now['cpu'].median:.1f} s; solves {now['solve']:.1f} s, "
            f"grasp analysis {now['analysis']:.1f} s)",
            now["wall"].median <= 15,
            f"{old['wall'].median:.1f} s ({old['converged']} conv.)" if old else "-")  # fmt: skip
    else:
        add(name, "not run (--quick)", None)
    key = (n_z, "solve wall", "N = 10 ... 80")
    if key in G["fits"]:
        add(
            "growth: exponent of solve time, N = 10 ... 80: <= 1.2",
            f"{G['fits'][key]:.2f}",
            G["fits"][key] <= 1.2,
        )
    else:
        add(
            "growth: exponent of solve time, N = 10 ... 80: <= 1.2",
            "not measured (N set of --quick)",
            None,
        )
    pr = res["price"]
    if pr:
        add(
            f"price of the full model at N = {pr['N']} (full / synergy; a target no more for "
            "the kinematic problem: the claim is tested in the optimal-control problem)",
            f"{pr['ratio_wall']:.2f} (CPU {pr['ratio_cpu']:.2f})"
            + (
                f"; within the spread of the two medians (+-{pr['spread']:.0%})"
                if abs(pr["ratio_wall"] - 1) < pr["spread"]
                else ""
            ),
            "reported",
        )
    for N in sorted(P):
        if not isinstance(P[N], dict) or 1e-12 not in P[N]:
            continue
        t, peer, ratio = P[N][1e-12]
        ours = P[N]["pingrasp"].result
        ok = ratio >= 10 and ours.J <= peer.J
        t6, peer6, ratio6 = P[N][1e-6]
        add(
            f"peer: >= 10x faster than SLSQP at equal or lower J (N = {N})",
            f"{ratio:.1f}x vs ftol 1e-12 (J {peer.J:.0e} vs ours {ours.J:.0e}); "
            f"{ratio6:.1f}x vs default ftol (J {peer6.J:.0e})",
            ok,
        )
    rep.line(
        "Measured now, on this machine (medians; see the sections below). The two solve "
        "rows pool every solve of their configuration in the run (the N = 10 table, growth, "
        "optimisations and peer sections solve it minutes apart), so one disturbance of the "
        "shared machine does not decide them; the sections report their own medians. The "
        "last column: the same figure with the settings of before the optimisations "
        "(IPOPT's defaults, cold starts; see 'Optimisations'), measured in this run."
    )
    rep.line()
    rep.table(["target", "measured", "verdict", "before (same run)"], rows)


# -- main ---------------------------------------------------------------------------------------


ORDER = [
    "Targets",
    "Where the time goes",
    "Build and solve, N = 10",
    "Growth with N",
    "Price of the full model",
    "Kinematics",
    "Peer: SciPy SLSQP",
    "Sweep of Tables 1 and 2",
    "Optimisations",
    "Ablations",
]


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="tiny configuration (machinery only)")
    ap.add_argument("--repeats", type=int, default=None, help="solves/builds per figure (5)")
    ap.add_argument("--sweep-repeats", type=int, default=None, help="runs of sweeps (3)")
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "benchmarks.md")
    ap.add_argument("--csv", type=Path, default=None, help="default: --out with .csv")
    ap.add_argument("--no-jit", action="store_true", help="skip the JIT ablation (minutes)")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    syn_file, syn_note = find_synergy_file()
    quick = args.quick
    cfg = Config(
        quick=quick,
        repeats=max(1, args.repeats or (2 if quick else 5)),
        solve_seconds=0.0 if quick else 0.5,
        micro_repeats=3 if quick else 7,
        micro_loops=200 if quick else 5000,
        sweep_repeats=max(1, args.sweep_repeats or (1 if quick else 3)),
        nodes=(1, 5) if quick else (1, 5, 10, 20, 40, 80),
        jit=not (args.no_jit or quick),
        synergy_file=syn_file,
        synergy_note=syn_note,
    )
    started, load0, t0 = now(), load_average(), time.perf_counter()
    b = Bench(cfg)
    rep = Report()

    def step(name, fn, *a):
        t = time.perf_counter()
        print(f"[{time.perf_counter() - t0:6.0f} s] {name} ...", file=sys.stderr, flush=True)
        out = fn(*a)
        print(f"         {name}: {time.perf_counter() - t:.0f} s", file=sys.stderr, flush=True)
        return out

    res = {}
    res["table"] = step("build and solve, N = 10", bench_table, b, rep)
    fn_g = [
        s.stats.get("t_wall_nlp_g", 0) / max(s.calls.get("nlp_g", 1), 1)
        for (g, k, o), s in res["table"]["solves"].items()
        if g == "tripod" and k == 5
    ]
    fn_h = [
        s.stats.get("t_wall_nlp_hess_l", 0) / max(s.calls.get("nlp_hess_l", 1), 1)
        for (g, k, o), s in res["table"]["solves"].items()
        if g == "tripod" and k == 5
    ]
    b.problems_nlp_g = (float(np.median(fn_g)), float(np.median(fn_h))) if fn_g else None
    res["growth"] = step("growth with N", bench_growth, b, rep)
    b.growth_data = res["growth"]["data"]
    res["price"] = step("price of the full model", bench_price, b, rep, res["growth"])
    res["kinematics"] = step("kinematics", bench_kinematics, b, rep)
    res["peer"] = step("peer (SLSQP)", bench_peer, b, rep)
    res["sweep"] = step("sweep", bench_sweep, b, rep)
    res["optimisations"] = step("optimisations", bench_optimisations, b, rep)
    res["ablations"] = step("ablations", bench_ablations, b, rep, res["table"])
    res["where"] = step("where the time goes", bench_where, b, rep, res["table"], res["sweep"])
    targets(b, rep, res)
    elapsed = time.perf_counter() - t0
    cpu = cpu_info()
    v = versions()
    head = [
        "# Benchmarks",
        "",
        "Generated by `python benchmarks/run.py"
        + (" --quick" if quick else "")
        + "`; do not edit by hand (every figure is also in "
        + f"`{(args.csv or args.out.with_suffix('.csv')).name}`).",
        "",
        "**Read medians and ratios.** These machines are shared and noisy: other processes "
        "run at the same time (load average below), so absolute wall times vary between runs "
        "by tens of percent, and single solves by more. A figure is the median of repeated "
        "runs, given as 'median (min, IQR)'; every comparison is a ratio of medians measured "
        "in the same run. CPU times (process CPU) are less sensitive to other processes than "
        "wall times.",
        "",
        OTHER_BENCHMARKS,
        "",
        "## Machine and versions",
        "",
        f"- CPU: {cpu['model']}; {cpu['logical_cpus']} logical CPUs, "
        f"{cpu['physical_cores'] or '?'} cores, {cpu['usable_cpus'] or '?'} usable by this "
        "process",
        f"- load average (1, 5, 15 min): {load0} at the start, {load_average()} at the end",
        f"- python {v['python']}, casadi {v['casadi']}, pinocchio {v['pinocchio']}, "
        f"numpy {v['numpy']}, scipy {v['scipy']}; IPOPT and MUMPS as bundled with casadi",
        f"- pingrasp commit {git_commit(REPO)}",
        f"- date {started}; run took {elapsed / 60:.1f} min: `{python_command()}`",
        f"- OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}, "
        f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}",
        f"- synergy matrix: {cfg.synergy_note}",
        f"- repeats: {cfg.solve_count()} per solve figure, {cfg.repeats} per build figure, "
        f"{cfg.sweep_repeats} per sweep "
        f"figure, {cfg.micro_repeats} timeit runs per kinematics figure"
        + ("; **--quick: a tiny configuration, its numbers mean nothing**" if quick else ""),
        "",
    ]
    csv_path = args.csv or args.out.with_suffix(".csv")
    rep.write(args.out, csv_path, ORDER, head)
    print(f"wrote {args.out} and {csv_path} in {elapsed:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
