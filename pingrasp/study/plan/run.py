"""``plan()``: K ranked grasps of a scenario (or of each of many), resumable, on disk.

:func:`plan` draws K starts from the seed (:mod:`.sampling`), solves and checks
each (:mod:`.attempt`, through :func:`~.engine.run_attempts`), writes every
attempt's result (``grasps/<id>.json/.npz``) and, after every attempt, the index
(``index.csv``, :mod:`.index`), then ranks the set (:mod:`.ranking`) and writes the
gallery of the best (``gallery.html``, :mod:`.gallery`).  It returns the
:class:`GraspSet`.

Several scenarios (a dataset: objects x hands x modes) run as one plan: each in its
own folder ``DIR/<scenario file's stem>/`` with its own index and gallery, their
attempts in one queue (so ``jobs`` workers stay busy across scenarios).

Resuming: an attempt whose row in the index carries the same settings hash
(:func:`~.settings.attempt_hash`), did not raise, and whose result files exist is
not solved again; every other attempt is.  A killed plan loses at most the attempts
that were running.  One plan per folder at a time: the sweep's lock
(:mod:`pingrasp.study.sweep.lock`); a second plan into a busy folder raises
:class:`PlanBusy` at once.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ...exceptions import PingraspError, SynergyError
from ...modes import whole_number
from ...result import GraspResult, remove_stale_temporaries
from ..engine import scheduler_address
from ..pool import remove_dead_pool_folders
from ..progress import ProgressBar
from ..sweep.lock import SweepBusy, sweep_lock
from .attempt import AttemptTask
from .engine import run_attempts
from .gallery import write_gallery
from .index import GRASPS, grasp_saved, grasp_stem, read_index, write_index
from .ranking import Tolerances, rank_rows
from .settings import PlanSettings, attempt_hash, load_plan, plan_base_settings

#: how many grasps the gallery shows by default
DEFAULT_GALLERY = 12


class PlanBusy(PingraspError):
    """Another plan (or sweep) is running in this folder."""


@dataclass
class GraspSet:
    """A plan's grasps: every attempt's row (:mod:`.index`), in index order, and where
    they are.  ``elapsed_s``: this run's wall time; ``solved``: attempts solved by this
    run (the others were resumed)."""

    name: str
    folder: Path
    rows: list[dict]
    settings: PlanSettings
    elapsed_s: float = 0.0
    solved: int = 0
    gallery: Path | None = None
    resumed_ids: list[str] = field(default_factory=list)

    def distinct(self) -> list[dict]:
        """The distinct kept grasps, best first."""
        return sorted((r for r in self.rows if r.get("rank") is not None),
                      key=lambda r: r["rank"])  # fmt: skip

    def best(self, m: int = DEFAULT_GALLERY) -> list[GraspResult]:
        """The ``m`` best grasps' results, loaded from their files."""
        return [GraspResult.load(grasp_stem(self.folder, r["id"])) for r in self.distinct()[:m]]

    def summary(self) -> dict:
        """Counts, shares and rates of the set (see docs/plan.md)."""
        rows = self.rows
        conv = [r for r in rows if r.get("converged")]
        distinct = self.distinct()
        holding = [r for r in distinct if r.get("force_closure")]
        times = [r["time_s"] for r in rows if r.get("time_s") is not None]
        per_s = (lambda n: n / self.elapsed_s) if self.elapsed_s > 0 and self.solved else None
        resumed = set(self.resumed_ids)
        new_conv = sum(1 for r in conv if r["id"] not in resumed)
        return {
            "name": self.name, "attempts": len(rows), "converged": len(conv),
            "kept": sum(1 for r in rows if r.get("kept")), "distinct": len(distinct),
            "holding": len(holding),
            "fc_share": (sum(1 for r in conv if r.get("force_closure")) / len(conv)
                         if conv else None),
            "errors": sum(1 for r in rows if r.get("status") == "error"),
            "solved": self.solved, "elapsed_s": self.elapsed_s,
            "attempts_per_s": per_s(self.solved) if per_s else None,
            "converged_per_s": per_s(new_conv) if per_s else None,
            "median_time_s": float(np.median(times)) if times else None,
        }  # fmt: skip


@dataclass
class _Job:
    """One scenario of a plan while it runs."""

    name: str
    folder: Path
    settings: PlanSettings
    tasks: list[AttemptTask]
    rows: dict[str, dict]
    resumed: list[str]
    lines: dict[str, str] = field(default_factory=dict)  # the index's line of each row


def plan(scenario, grasps: int, seed: int = 0, out: str | Path = "plan", **options) -> GraspSet:
    """K = ``grasps`` ranked grasps of one scenario (a name, a file or a Scenario) in
    ``out``; see :func:`plan_many` for the options."""
    return plan_many([scenario], grasps, seed, out, **options)[0]


def plan_many(scenarios, grasps: int, seed: int = 0, out: str | Path = "plan", *,
              jobs: int = 1, simulate: bool | None = None, gallery: int = DEFAULT_GALLERY,
              tolerances: Tolerances | None = None, progress: bool = False,
              force: bool = False, scheduler: str | None = None, compile: bool = False,
              closing_nlp: bool = False, **plan_keys) -> list[GraspSet]:  # fmt: skip
    """A plan of K attempts per scenario (module docstring).

    ``plan_keys``: the ``[plan]`` keys (approach, half_angle_deg, standoff_range,
    posture_sigma, grasp, nodes), over each scenario's own; ``simulate``: also the
    MuJoCo check (a kept grasp must then hold in it); ``gallery``: how many grasps
    the gallery shows (0: none); ``force``: solve every attempt again; ``scheduler``:
    a Dask scheduler's address whose workers solve (else ``$PINGRASP_SCHEDULER``, else
    ``jobs`` local processes); ``compile``: the NLPs' derivatives as compiled code
    (``SolverOptions.compile``: the same grasps, the same index and hashes, faster
    after a first compile); ``closing_nlp``: ``SolverOptions.closing_nlp`` (another
    IPOPT path: other grasps, another settings hash).
    """
    k = whole_number(grasps, "grasps (the number of attempts K)")
    seed = whole_number(seed, "seed", least=0)
    jobs = whole_number(jobs, "jobs")
    scheduler = scheduler_address(scheduler)  # a malformed address fails before any attempt
    loaded = [load_plan(s, simulate=simulate, **plan_keys) for s in scenarios]
    if compile or closing_nlp:
        loaded = [(sc.replace(solver=replace(sc.solver, compile=compile or sc.solver.compile,
                                             closing_nlp=closing_nlp or sc.solver.closing_nlp)),
                   st) for sc, st in loaded]  # fmt: skip
    if not loaded:
        raise PingraspError("no scenario to plan")
    for sc, _ in loaded:
        if sc.model == "synergy" and sc.synergy_source() is None:
            from ...synergies import MISSING_MATRIX_HELP

            raise SynergyError(MISSING_MATRIX_HELP.rstrip())
    out = Path(out)
    names, folders = plan_folders(out, [sc for sc, _ in loaded])
    try:
        with sweep_lock(out):
            jobs_ = [make_job(sc, st, n, f, k, seed, force)
                     for (sc, st), n, f in zip(loaded, names, folders, strict=True)]  # fmt: skip
            return run_jobs(jobs_, jobs, progress, gallery, tolerances or Tolerances(), scheduler)
    except SweepBusy as exc:
        raise PlanBusy(f"{exc.folder}: another plan or sweep is running in this folder "
                       f"(pid {exc.pid or 'unknown'}); wait for it to end or plan into "
                       "another folder") from None  # fmt: skip


def plan_folders(out: Path, scenarios) -> tuple[list[str], list[Path]]:
    """Each scenario's name (its file's stem, else its name: the ids' prefix) and folder:
    ``out`` for one scenario, ``out/<name>`` for several."""
    names = [Path(sc.path).stem if getattr(sc, "path", None) else sc.name for sc in scenarios]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise PingraspError(f"two scenarios of the plan have the same name {dup}: each "
                            "needs a folder of its own (rename a file)")  # fmt: skip
    folders = [out] if len(scenarios) == 1 else [out / n for n in names]
    for f in folders:
        try:
            (f / GRASPS).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise PingraspError(f"{f}: cannot make the plan's folder there "
                                f"({exc.strerror or exc})") from None  # fmt: skip
    return names, folders


def make_job(sc, settings: PlanSettings, name: str, folder: Path, k: int, seed: int,
             force: bool) -> _Job:  # fmt: skip
    """A scenario's attempts, those done already (same hash, result on disk) resumed.

    The attempts are 0 ... K - 1 and every later one the folder holds with the same
    settings: a plan with a smaller K than the folder's keeps the others in its index
    and its set (it never drops a finished attempt; ``force`` solves 0 ... K - 1 again)."""
    for f in (folder, folder / GRASPS):
        remove_stale_temporaries(f)
    base = plan_base_settings(sc, settings)

    def task(i: int) -> AttemptTask:
        return AttemptTask(id=f"{name}-{i:05d}", index=i, seed=seed, scenario=sc,
                           space=settings.space, folder=str(folder), simulate=settings.simulate,
                           hash=attempt_hash(base, seed, i))  # fmt: skip

    found = {r["id"]: r for r in read_index(folder)}
    later = sorted({r["index"] for r in found.values()
                    if isinstance(r.get("index"), int) and r["index"] >= k})  # fmt: skip
    tasks = [task(i) for i in range(k)]
    rows = {}
    for t in tasks + [task(i) for i in later]:
        r = None if force and t.index < k else found.get(t.id)
        if (r and r.get("settings_hash") == t.hash and r.get("status") != "error"
                and grasp_saved(folder, t.id)):  # fmt: skip
            if t.index >= k:
                tasks.append(t)
            rows[t.id] = r
    return _Job(name, folder, settings, tasks, rows, list(rows))


def run_jobs(jobs_: list[_Job], jobs: int, progress: bool, gallery: int,
             tolerances: Tolerances, scheduler: str | None = None) -> list[GraspSet]:  # fmt: skip
    """Solve every attempt not resumed, writing each job's index after each; then rank."""
    remove_dead_pool_folders()
    todo = [(j, t) for j in jobs_ for t in j.tasks if t.id not in j.rows]
    total = sum(len(j.tasks) for j in jobs_)
    bar = ProgressBar(total, progress, done=total - len(todo))
    bar.show(f"{bar.done} attempts already done" if bar.done else "starting")
    t0 = time.perf_counter()
    try:
        for i, row in run_attempts([t for _, t in todo], jobs, bar, scheduler):
            job = todo[i][0]
            job.rows[row["id"]] = row
            write_index(job.folder, list(job.rows.values()), job.lines)
            bar.advance(f"{row['id']}: {'converged' if row.get('converged') else row['status']}")
    finally:
        bar.close()
    elapsed = time.perf_counter() - t0
    return [finish(j, elapsed, gallery, tolerances) for j in jobs_]


def finish(job: _Job, elapsed: float, gallery: int, tolerances: Tolerances) -> GraspSet:
    """Rank a job's rows, write its final index and gallery: its GraspSet."""
    rows = rank_rows([job.rows[t.id] for t in job.tasks], job.settings.simulate, tolerances)
    write_index(job.folder, rows)
    page = write_gallery(job.folder, rows, gallery, job.name)
    return GraspSet(name=job.name, folder=job.folder, rows=rows, settings=job.settings,
                    elapsed_s=elapsed, solved=len(job.tasks) - len(job.resumed),
                    gallery=page, resumed_ids=job.resumed)  # fmt: skip


__all__ = ["DEFAULT_GALLERY", "GraspSet", "PlanBusy", "plan", "plan_many"]
