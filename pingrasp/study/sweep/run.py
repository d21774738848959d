"""Running a sweep: its tasks, resuming, solving each row, and the worker processes.

Every row starts from the scenario's initial posture by the rule of
:meth:`GraspProblem.solve`, independently of the other rows, with one solver
configuration for all (the scenario's ``[solver]`` section or ``overrides``), so a
row's result does not depend on the order, on ``jobs`` or on resuming.

Resuming: a row whose file exists, parses, and carries the same ``settings_hash``
(:mod:`.settings`) is not solved again.  Rows that *raised* (status ``"error"``) are
not results and are retried on the next run; rows that IPOPT failed to solve are
results and are kept.  ``force=True`` re-solves everything.

Parallel runs: ``jobs > 1`` runs rows in :class:`~pingrasp.study.pool.ProcessPool`
workers, each with one :class:`~pingrasp.study.scenario.Solver` for its lifetime, so
hands, synergy matrices and NLPs are loaded/built once per worker.  One NLP serves
every row of a grasp's synergy model (n_z and the objective are solve-time choices),
another its full model; rows are submitted grasp by grasp, largest n_z first.  An
exception in a row is recorded as a failed row with its message and traceback; a row
whose process dies is retried alone, and recorded as failed if it kills its process
again.  With ``jobs=1`` the rows run in this process.
"""

from __future__ import annotations

import os
import time
import traceback
from pathlib import Path

from ...analysis.grasp import quality_columns
from ...exceptions import SynergyError
from ..pool import Failure, ProcessPool
from ..progress import ProgressBar
from ..provenance import code_digest, now, versions
from ..scenario import Scenario
from ..solver import Solver
from .rows import OBJECTIVES, SweepRow, SweepTask, failed_row, read_row, row_stem, write_row
from .settings import scenario_settings, settings_hash


def solve_task(task: SweepTask, solver: Solver) -> SweepRow:
    """Solve one row, write it (and its result) atomically, return it; never raises Exception."""
    t0 = time.perf_counter()
    try:
        result = solver.solve(task.scenario)
        columns, result = quality_columns(result)
        s = result.summary()
        row = SweepRow.for_task(
            task, hand=s["hand"], nodes=s["nodes"], status=s["status"],
            converged=s["converged"], iterations=s["iterations"],
            solve_time_s=s["solve_time_s"], J=s["J"], J1_m2=s["J1_m2"], J2=s["J2"],
            contact_gap_m=s.get("contact_gap_m"), max_penetration_m=s.get("max_penetration_m"),
            **columns, error=None, solver_success=result.solver_success,
            constraint_violation=result.constraint_violation, build_time_s=result.build_time,
            row_time_s=time.perf_counter() - t0, stages=result.info.get("stages", []),
            verification=result.verification, versions=versions(), finished=now(),
            pid=os.getpid(),
        )  # fmt: skip
        if task.save_results:
            result.save(task.result_stem)
            row.result = os.path.relpath(task.result_stem, task.out_dir)
    except Exception as exc:  # noqa: BLE001 - a row's failure is recorded, never fatal
        row = failed_row(task, f"{type(exc).__name__}: {exc}", traceback.format_exc())
    write_row(task.row_path, row)
    return row


_WORKER_SOLVER: Solver | None = None


def solve_in_worker(task: SweepTask) -> SweepRow:
    """A worker process's solve: one Solver per process, reused across its rows."""
    global _WORKER_SOLVER
    if _WORKER_SOLVER is None:
        _WORKER_SOLVER = Solver()
    return solve_task(task, _WORKER_SOLVER)


def plan_tasks(
    grasps,
    out_dir: Path,
    results_dir: Path,
    *,
    n_z_values,
    objectives,
    include_full: bool,
    overrides: dict,
    save_results: bool,
) -> list[SweepTask]:
    """The sweep's tasks in sweep order: per grasp, per objective every n_z, then the full
    model per objective."""
    code = code_digest()
    tasks: list[SweepTask] = []
    for grasp in grasps:
        base = Scenario.load(grasp, **overrides)
        variants = [(obj, "synergy", k) for obj in objectives for k in n_z_values]
        if include_full:
            variants += [(obj, "full", None) for obj in objectives]
        for obj, model, k in variants:
            sc = (
                base.replace(objective=obj, model=model)
                if model == "full"
                else base.replace(objective=obj, n_z=k)
            )
            if sc.model == "synergy" and sc.synergy_source() is None:
                from ...synergies import MISSING_MATRIX_HELP

                raise SynergyError(MISSING_MATRIX_HELP.rstrip())
            settings = scenario_settings(sc)
            tasks.append(SweepTask(
                grasp=base.name, model=sc.model, n_z=sc.n_z, objective=sc.objective,
                stem=row_stem(base.name, sc.model, sc.n_z, sc.objective), scenario=sc,
                settings=settings, hash=settings_hash(settings), out_dir=str(out_dir),
                save_results=bool(save_results), code=code, results_dir=str(results_dir),
            ))  # fmt: skip
    stems = [t.stem for t in tasks]
    if len(set(stems)) != len(stems):
        raise ValueError("two rows of this sweep have the same name (a grasp given twice?)")
    return tasks


def resumed_row(task: SweepTask) -> SweepRow | None:
    """The task's row from its file when it need not be solved again (else None)."""
    old = read_row(task.row_path)
    if old is None or old.settings_hash != task.hash or old.failed:
        return None
    if task.save_results and not task.result_saved():
        return None
    old.resumed = True
    return old


def label(row: SweepRow) -> str:
    """The progress bar's label of a finished row."""
    verdict = "converged" if row.converged else row.status
    return f"{row.key}: {verdict}"


def run_parallel(todo: list[SweepTask], jobs: int, bar: ProgressBar):
    """Yield the rows of ``todo`` as worker processes finish them."""
    for i, outcome in ProcessPool(jobs).run(solve_in_worker, todo):
        if isinstance(outcome, Failure):
            task = todo[i]
            if outcome.died:
                outcome = failed_row(task, f"worker process died while solving this row "
                                           f"({outcome.error})")  # fmt: skip
            else:
                outcome = failed_row(task, outcome.error, outcome.traceback)
            write_row(task.row_path, outcome)
        bar.advance(label(outcome))
        yield outcome


def run_sweep(
    grasps=("prismatic", "tripod"),
    out_dir: str | Path = "sweep",
    *,
    n_z_values=range(15, 0, -1),
    objectives=OBJECTIVES,
    include_full: bool = True,
    synergy_file: str | Path | None = None,
    jobs: int = 1,
    progress: bool = True,
    overrides: dict | None = None,
    save_results: bool = True,
    results_dir: str | Path | None = None,
    force: bool = False,
) -> list[SweepRow]:
    """Solve every grasp x n_z x objective (+ the full model), writing one row file per solve.

    ``grasps``: built-in scenario names or scenario files; ``overrides``: scenario
    settings applied to every row (``Scenario.replace``; not model, n_z or
    objective); ``synergy_file``: the synergy matrix (else the scenario's value,
    $PINGRASP_SYNERGIES or the hand's default basis, as :func:`pingrasp.solve` finds
    it); ``results_dir``: where the full results go with ``save_results`` (default
    ``out_dir/results``; e.g. a git-ignored folder, to keep the bulky NPZ files out of
    a committed ``out_dir``).  Returns the rows in sweep order; rows found on disk with
    the same settings are returned as they are (with ``resumed`` True) and not solved.
    See the module docstring.
    """
    out_dir = Path(out_dir)
    (out_dir / "rows").mkdir(parents=True, exist_ok=True)
    results_dir = out_dir / "results" if results_dir is None else Path(results_dir)
    overrides = dict(overrides or {})
    bad = {"model", "n_z", "objective"} & set(overrides)
    if bad:
        raise ValueError(f"overrides may not set {sorted(bad)}: the sweep sets them per row")
    if synergy_file is not None:
        synergy_file = Path(synergy_file).expanduser().resolve()
        if not synergy_file.is_file():
            raise SynergyError(f"{synergy_file}: synergy matrix not found")
        overrides["synergy_file"] = str(synergy_file)
    tasks = plan_tasks(
        grasps, out_dir, results_dir, n_z_values=[int(k) for k in n_z_values],
        objectives=tuple(objectives), include_full=include_full, overrides=overrides,
        save_results=save_results,
    )  # fmt: skip
    rows: dict[str, SweepRow] = {}
    for t in tasks:
        old = None if force else resumed_row(t)
        if old is not None:
            rows[t.stem] = old
    todo = [t for t in tasks if t.stem not in rows]
    bar = ProgressBar(len(tasks), progress, done=len(tasks) - len(todo))
    bar.show(f"{bar.done} rows already done" if bar.done else "starting")
    try:
        if jobs <= 1 or len(todo) <= 1:
            solver = Solver()
            for t in todo:
                bar.show(f"solving {t.stem}")
                rows[t.stem] = solve_task(t, solver)
                bar.advance(label(rows[t.stem]))
        else:
            for row in run_parallel(todo, int(jobs), bar):
                rows[row.key] = row
    finally:
        bar.close()
    return [rows[t.stem] for t in tasks]


__all__ = ["OBJECTIVES", "plan_tasks", "resumed_row", "run_sweep", "solve_task"]
