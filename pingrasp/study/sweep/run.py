"""Running a sweep: its tasks, resuming, solving each row, and the worker processes.

Every row starts from the scenario's initial posture by the rule of
:meth:`GraspProblem.solve`, independently of the other rows, with one solver
configuration for all (the scenario's ``[solver]`` section or ``overrides``), so a
row's result does not depend on the order, on ``jobs`` or on resuming.  With
``restarts`` R > 0 a row that does not converge from that start is solved again from
up to R starts of a plan (:func:`restarted`: sampled approach, roll, stand-off and
posture, seed :data:`RESTART_SEED`), the first that converges kept: still a function
of the row alone.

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
again.  With ``jobs=1`` the rows run in this process.  With ``scheduler`` (or
``$PINGRASP_SCHEDULER``) the rows go to a Dask cluster instead
(:func:`~pingrasp.study.engine.open_engine`; its workers keep one Solver each as the
pool's do, and write the rows, so the folder must be on a file system they share).

One sweep per folder: :func:`run_sweep` holds the folder's lock (:mod:`.lock`) while
it plans and solves, so a second sweep into the same folder fails at once
(:class:`~pingrasp.study.sweep.lock.SweepBusy`).  Holding it, it first removes the
temporary files that a killed sweep left in its folders.

Interruptions: every finished row is in its file (written atomically) before the next
starts, so nothing finished is lost.  ``KeyboardInterrupt`` (Ctrl-C) stops a parallel
sweep within a second: the rows not started are cancelled, the workers killed (the rows
they were solving are lost and solved by the next run) and the exception re-raised.
With ``jobs=1`` the row being solved is finished and written first
(:func:`interrupts_between_rows`: CasADi would swallow the interrupt inside IPOPT).  A
sweep killed outright (``kill -9``) takes its workers with it
(:mod:`~pingrasp.study.pool`); the next run resumes.
"""

from __future__ import annotations

import os
import signal
import threading
import time
import traceback
from contextlib import closing, contextmanager
from pathlib import Path

from ...analysis.grasp import quality_columns
from ...analysis.pads import pad_angles
from ...exceptions import PingraspError, SynergyError
from ...result import remove_stale_temporaries
from ..engine import open_engine, scheduler_address
from ..pool import Failure, remove_dead_pool_folders
from ..progress import ProgressBar
from ..provenance import code_digest, now, versions
from ..scenario import Scenario
from ..solver import Solver, process_solver
from .lock import sweep_lock
from .rows import OBJECTIVES, SweepRow, SweepTask, failed_row, read_row, row_stem, write_row
from .settings import scenario_settings, settings_hash


def solve_task(task: SweepTask, solver: Solver) -> SweepRow:
    """Solve one row, write it (and its result) atomically, return it; never raises Exception."""
    t0 = time.perf_counter()
    try:
        result, start, tried = restarted(task, solver, solver.solve(task.scenario))
        columns, result = quality_columns(result)
        pads = pad_angles(solver.hand(task.scenario), result.contact_links,
                          result.contact_coordinates)  # fmt: skip
        sim, result = simulation_columns(result) if task.simulate else ({}, result)
        s = result.summary()
        row = SweepRow.for_task(
            task, hand=s["hand"], nodes=s["nodes"], status=s["status"],
            converged=s["converged"], iterations=s["iterations"],
            solve_time_s=s["solve_time_s"], J=s["J"], J1_m2=s["J1_m2"], J2=s["J2"],
            contact_gap_m=s.get("contact_gap_m"), max_penetration_m=s.get("max_penetration_m"),
            **columns, pad_angle_max_deg=pads["max_deg"], pads=pads, **sim, error=None,
            solver_success=result.solver_success,
            constraint_violation=result.constraint_violation, build_time_s=result.build_time,
            row_time_s=time.perf_counter() - t0, stages=result.info.get("stages", []),
            start=start, restarts=tried, verification=result.verification, versions=versions(),
            finished=now(),
            pid=os.getpid(),
        )  # fmt: skip
        if task.save_results:
            task.row_path.unlink(missing_ok=True)  # no old row beside a half-replaced result
            result.save(task.result_stem)
            row.result = os.path.relpath(task.result_stem, task.out_dir)
    except Exception as exc:  # noqa: BLE001 - a row's failure is recorded, never fatal
        row = failed_row(task, f"{type(exc).__name__}: {exc}", traceback.format_exc())
    write_row(task.row_path, row)
    return row


#: the seed of a sweep's sampled starts (start i of a row is the plan's attempt i of seed 0)
RESTART_SEED = 0


def restart_starts(solver: Solver, sc, count: int) -> list:
    """The sampled starts 0 ... count-1 a failed row of ``sc`` is solved again from: a
    plan's attempts (:func:`~pingrasp.study.plan.sampling.sample_start`) in the default
    start space with seed :data:`RESTART_SEED` (no solve: the draws only)."""
    from ..plan.sampling import StartSpace, sample_start  # the plan package imports this one

    prob = solver.problem(sc)
    length = sc.make_object().characteristic_length
    return [sample_start(StartSpace(), RESTART_SEED, i, length=length, hand=prob.hand,
                         synergies=prob.synergies, n_z=sc.n_z) for i in range(count)]  # fmt: skip


def restarted(task: SweepTask, solver: Solver, result):
    """(result, start, tried): a row that did not converge from its scenario's start solved
    again from up to ``task.restarts`` sampled starts, stopping at the first that converges.

    Start i is a plan's attempt i (:func:`~pingrasp.study.plan.sampling.sample_start`,
    the default start space, seed :data:`RESTART_SEED`), solved with the row's scenario
    (its N, mode, objective, model): the first converged result and its start's index,
    else the scenario-start result and None; ``tried`` summarises every sampled start
    solved.  A row that converged, or a task without restarts, is returned as it is."""
    if result.converged or task.restarts <= 0:
        return result, None, []
    sc = task.scenario
    tried = []
    for i, start in enumerate(restart_starts(solver, sc, task.restarts)):
        again = solver.solve_from(sc, start, restart={"index": i, "seed": RESTART_SEED,
                                                      **start.pose()})  # fmt: skip
        tried.append({"index": i, "status": again.status, "converged": bool(again.converged),
                      "J1_m2": again.J1, "iterations": int(again.iterations),
                      "solve_time_s": again.solve_time})  # fmt: skip
        if again.converged:
            return again, i, tried
    return result, None, tried


def simulation_columns(result):
    """A row's physics check of ``result`` (:func:`pingrasp.sim.simulate`): (columns, result
    with its ``simulation`` set).  A simulation that raises is recorded, never fatal."""
    import dataclasses

    from ...sim import simulate

    try:
        report = simulate(result).to_dict()
    except Exception as exc:  # noqa: BLE001 - the row says so, the sweep goes on
        return {
            "sim_success": None,
            "simulation": {"error": f"{type(exc).__name__}: {exc}"},
        }, result
    brief = {k: v for k, v in report.items() if k != "trajectory"}
    return {"sim_success": bool(report["success"]), "simulation": brief}, dataclasses.replace(
        result, simulation=report
    )


def solve_in_worker(task: SweepTask) -> SweepRow:
    """A worker process's solve: one Solver per process, reused across its rows."""
    return solve_task(task, process_solver())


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
    simulate: bool = True,
    restarts: int = 0,
) -> list[SweepTask]:
    """The sweep's tasks in sweep order: per grasp, per objective every n_z, then the full
    model per objective; ``restarts``: sampled starts a row that does not converge tries
    (:func:`restarted`; part of the settings, hence the hash, when > 0)."""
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
            if simulate:  # a row solved without the physics check is not one with it
                settings["simulation"] = True
            if restarts > 0:
                from ..plan.sampling import StartSpace

                settings["restarts"] = {"starts": int(restarts), "seed": RESTART_SEED,
                                        "space": StartSpace().to_dict()}  # fmt: skip
            tasks.append(SweepTask(
                grasp=base.name, model=sc.model, n_z=sc.n_z, objective=sc.objective,
                stem=row_stem(base.name, sc.model, sc.n_z, sc.objective), scenario=sc,
                settings=settings, hash=settings_hash(settings), out_dir=str(out_dir),
                save_results=bool(save_results), code=code, results_dir=str(results_dir),
                simulate=bool(simulate), restarts=int(restarts),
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


def worker_solver() -> Solver | None:
    """This process's worker Solver (None before its first row): what a worker reuses."""
    return process_solver(create=False)


def run_parallel(todo: list[SweepTask], jobs: int, bar: ProgressBar, scheduler: str | None = None):
    """Yield the rows of ``todo`` as the engine's workers finish them (``jobs`` local worker
    processes, or the Dask cluster of ``scheduler``: :func:`~pingrasp.study.engine.open_engine`)."""
    with closing(open_engine(jobs, scheduler).run(solve_in_worker, todo)) as outcomes:
        yield from _rows_of(outcomes, todo, bar)


def _rows_of(outcomes, todo: list[SweepTask], bar: ProgressBar):
    """The pool's outcomes as rows (a failure's row written here)."""
    for i, outcome in outcomes:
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
    simulate: bool = True,
    scheduler: str | None = None,
    restarts: int = 0,
) -> list[SweepRow]:
    """Solve every grasp x n_z x objective (+ the full model), writing one row file per solve.

    ``grasps``: built-in scenario names or scenario files; ``overrides``: scenario
    settings applied to every row (``Scenario.replace``; not model, n_z or
    objective); ``synergy_file``: the synergy matrix (else the scenario's value,
    $PINGRASP_SYNERGIES or the hand's default basis, as :func:`pingrasp.solve` finds
    it); ``simulate``: each row also gets the MuJoCo physics check
    (:func:`pingrasp.sim.simulate`; columns ``sim_success`` and ``simulation``);
    ``results_dir``: where the full results go with ``save_results`` (default
    ``out_dir/results``; e.g. a git-ignored folder, to keep the bulky NPZ files out of
    a committed ``out_dir``); ``scheduler``: a Dask scheduler's address (else
    ``$PINGRASP_SCHEDULER``), whose workers solve the rows and write them (``out_dir``
    must be on a file system they share), or ``"local"`` (:mod:`~pingrasp.study.engine`);
    ``restarts``: a row that does not converge from its scenario's start tries up to
    this many sampled starts, a plan's (:func:`restarted`; 0: none, the paper's sweeps).
    Returns the rows in sweep order; rows found on disk with the same settings are
    returned as they are (with ``resumed`` True) and not solved.
    Raises :class:`~pingrasp.study.sweep.lock.SweepBusy` at once when another sweep
    runs in ``out_dir``.  See the module docstring.
    """
    out_dir = Path(out_dir)
    try:
        (out_dir / "rows").mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a file, or below one; no permission
        raise PingraspError(f"{out_dir}: cannot make the sweep's folder there "
                            f"({exc.strerror or exc})") from None  # fmt: skip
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
    folders = (out_dir, out_dir / "rows", results_dir)
    scheduler = scheduler_address(scheduler)  # a malformed address fails before any row
    with sweep_lock(out_dir):
        remove_leftovers(folders)
        try:
            tasks = plan_tasks(
                grasps, out_dir, results_dir, n_z_values=[int(k) for k in n_z_values],
                objectives=tuple(objectives), include_full=include_full, overrides=overrides,
                save_results=save_results, simulate=simulate, restarts=int(restarts),
            )  # fmt: skip
            return solve_tasks(tasks, jobs=int(jobs), progress=progress, force=force,
                               scheduler=scheduler)  # fmt: skip
        finally:  # e.g. after Ctrl-C: the temporary files of the killed workers
            remove_leftovers(folders)


def remove_leftovers(folders) -> None:
    """Remove what dead processes left: their temporary files in the sweep's folders and
    the marker folders of their pools."""
    for folder in folders:
        remove_stale_temporaries(folder)
    remove_dead_pool_folders()


@contextmanager
def interrupts_between_rows(bar: ProgressBar | None = None):
    """Ctrl-C in a sweep that solves in this process: noted, acted on between rows.

    CasADi turns a ``KeyboardInterrupt`` raised inside IPOPT's callbacks into a failed
    function evaluation (a warning) and IPOPT goes on, so a Ctrl-C would be lost, or
    worse change the row.  While the block runs, the first SIGINT only sets a flag: the
    row being solved ends as it would have, is written, and ``check()`` (yielded; call it
    after each row) raises ``KeyboardInterrupt``.  A second SIGINT raises at once.
    Installed only in the main thread over Python's default handler (else a no-op).
    """
    hits: list[int] = []

    def check() -> None:
        if hits:
            raise KeyboardInterrupt

    def note(signum, frame) -> None:
        hits.append(signum)
        if len(hits) > 1:
            raise KeyboardInterrupt
        if bar is not None:
            bar.show("interrupted: stopping after this row (Ctrl-C again to stop now)")

    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):  # fmt: skip
        yield check
        return
    previous = signal.signal(signal.SIGINT, note)
    try:
        yield check
    finally:
        signal.signal(signal.SIGINT, previous)


def solve_tasks(tasks: list[SweepTask], *, jobs: int, progress: bool, force: bool,
                scheduler: str | None = None):  # fmt: skip
    """The rows of ``tasks`` in their order: resumed from their files, or solved (on the
    cluster of ``scheduler`` when given, else in this process with ``jobs == 1``, else
    in ``jobs`` workers)."""
    rows: dict[str, SweepRow] = {}
    for t in tasks:
        old = None if force else resumed_row(t)
        if old is not None:
            rows[t.stem] = old
    todo = [t for t in tasks if t.stem not in rows]
    bar = ProgressBar(len(tasks), progress, done=len(tasks) - len(todo))
    bar.show(f"{bar.done} rows already done" if bar.done else "starting")
    try:
        if scheduler is None and (jobs <= 1 or len(todo) <= 1):
            solver = Solver()
            with interrupts_between_rows(bar) as check:
                for t in todo:
                    bar.show(f"solving {t.stem}")
                    rows[t.stem] = solve_task(t, solver)
                    bar.advance(label(rows[t.stem]))
                    check()
        else:
            with closing(run_parallel(todo, jobs, bar, scheduler)) as solved:
                for row in solved:
                    rows[row.key] = row
    finally:
        bar.close()
    return [rows[t.stem] for t in tasks]


__all__ = [
    "OBJECTIVES",
    "RESTART_SEED",
    "restart_starts",
    "plan_tasks",
    "restarted",
    "resumed_row",
    "run_sweep",
    "solve_task",
    "solve_tasks",
]
