"""A sweep's tasks and rows: what one solve of the sweep is asked, and what it gives.

A :class:`SweepTask` is one grasp x model x n_z x objective to solve, with the
settings its row's hash covers.  A :class:`SweepRow` is its outcome, written as
``<out_dir>/rows/<grasp>__<model>__nz<k|full>__<objective>.json``
(:func:`row_stem`) by :func:`write_row`, atomically (a temporary file in the same
folder, then ``os.replace``), and read back by :func:`read_row`.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING

from ...analysis.grasp import QUALITY_FIELDS
from ...modes import Objective
from ...result import atomic_write_text
from ..provenance import now, versions
from .jsonsafe import json_default, json_safe

if TYPE_CHECKING:  # the row module does not need the scenario module at run time
    from ..scenario import Scenario

ROW_FORMAT = "pingrasp-sweep-row/2"  # /2: rows carry the grasp analysis
#: The sweep's objectives, in its tables' order: J1 + J2 first, then J1 alone.
OBJECTIVES = (Objective.J1_J2.value, Objective.J1.value)


def row_stem(grasp: str, model: str, n_z: int | None, objective: str) -> str:
    """``<grasp>__<model>__nz<k|full>__<objective>`` (the row's file name without .json)."""
    nz = "full" if model == "full" or n_z is None else str(int(n_z))
    return f"{grasp}__{model}__nz{nz}__{objective}"


def parse_row_stem(stem: str) -> tuple[str, str, int | None, str]:
    """(grasp, model, n_z or None, objective) of a :func:`row_stem`; ValueError if it is none."""
    parts = stem.split("__")
    if len(parts) != 4 or not parts[2].startswith("nz"):
        raise ValueError(f"{stem!r} is not a sweep row's name (<grasp>__<model>__nz<k>__<obj>)")
    grasp, model, nz, objective = parts
    nz = nz.removeprefix("nz")
    return grasp, model, None if nz == "full" else int(nz), objective


@dataclass(frozen=True, eq=False)
class SweepTask:
    """One solve of a sweep: the scenario and where its row (and result) go.

    ``settings`` is :func:`~pingrasp.study.sweep.settings.scenario_settings` of the
    scenario and ``hash`` its :func:`settings_hash`; ``code`` the code digest of the
    sweep's process; ``results_dir`` where the full result goes with ``save_results``.
    """

    grasp: str
    model: str
    n_z: int | None
    objective: str
    stem: str
    scenario: Scenario
    settings: dict
    hash: str
    out_dir: str
    save_results: bool
    code: str | None
    results_dir: str
    simulate: bool = True
    restarts: int = 0

    @property
    def row_path(self) -> Path:
        return Path(self.out_dir) / "rows" / f"{self.stem}.json"

    @property
    def result_stem(self) -> Path:
        return Path(self.results_dir) / self.stem

    def result_saved(self) -> bool:
        """Whether the full result of this task is on disk (its .json and .npz)."""
        base = self.result_stem
        return base.with_suffix(".json").is_file() and base.with_suffix(".npz").is_file()


@dataclass
class SweepRow:
    """One row of a sweep, as its row file holds it.  Units: J1 [m^2], J2 [-], times [s],
    distances [m], GWS volume [N^6], epsilon [-].

    Identity: ``format`` (:data:`ROW_FORMAT`), ``key`` (:func:`row_stem`), ``grasp``,
    ``model`` ("synergy" or "full"), ``n_z`` (None for the full model), ``objective``
    ("j1+j2" or "j1"), ``settings_hash`` (sha256 of ``settings``), ``scenario``
    (:meth:`Scenario.to_dict`), ``settings`` (what the hash covers) and
    ``code_sha256`` (the code digest of the process that planned the row).

    The solve: ``hand`` (its name), ``nodes`` N, ``status`` (IPOPT's return status, or
    "error" when the solve raised or its process died), ``converged`` (pingrasp's
    verdict), ``iterations``, ``solve_time_s``, ``J`` (the objective: J1 + J2 or J1),
    ``J1_m2``, ``J2``, ``solver_success`` (IPOPT's), ``constraint_violation`` (largest,
    in the constraints' units), ``build_time_s`` (the NLP's build, once per structure
    and process), ``row_time_s`` (the whole row: solve, verification, analysis,
    files) and ``stages`` (the solve's stages, :attr:`GraspResult.info`).  A sweep with
    restarts (:func:`~pingrasp.study.sweep.run.restarted`): ``start``, the index of the
    sampled start whose result the row holds (None: the scenario's own start), and
    ``restarts``, one summary per sampled start tried (index, status, converged, J1,
    iterations, solve time); ``row_time_s`` includes them.

    Coal's check: ``contact_gap_m`` (largest separation of a contact link from the
    object), ``max_penetration_m`` (deepest penetration of any hand link) and
    ``verification`` (all of it).  The grasp analysis
    (:func:`pingrasp.analysis.grasp.quality_columns`): ``quality`` (all of it) and
    ``force_closure``, ``epsilon_l1``, ``epsilon_linf``, ``gws_volume_l1``.  Where the
    contacts lie on their digits (:func:`pingrasp.analysis.pads.pad_angles`): ``pads``
    (all of it) and ``pad_angle_max_deg``, the largest angle of a contact's normal from
    its link's pad [deg].  The physics check (:func:`pingrasp.sim.simulate`, when the
    sweep simulates): ``sim_success`` (held in every direction; None when not simulated
    or the simulation raised) and ``simulation`` (its report without the trajectory,
    or ``{"error": ...}``).

    Where and when: ``error`` and ``traceback`` (of a row that raised), ``versions``
    (the libraries'), ``finished`` (ISO 8601 time), ``pid`` (the solving process),
    ``result`` (the saved full result, relative to the sweep's folder, when saved) and
    ``resumed`` (True when read from its file instead of solved; not written).
    """

    key: str
    grasp: str
    model: str
    n_z: int | None
    objective: str
    settings_hash: str
    scenario: dict
    settings: dict
    code_sha256: str | None = None
    format: str = ROW_FORMAT
    hand: str | None = None
    nodes: int | None = None
    status: str = "error"
    converged: bool = False
    iterations: int | None = None
    solve_time_s: float | None = None
    J: float | None = None
    J1_m2: float | None = None
    J2: float | None = None
    contact_gap_m: float | None = None
    max_penetration_m: float | None = None
    quality: dict = field(default_factory=dict)
    force_closure: bool | None = None
    epsilon_l1: float | None = None
    epsilon_linf: float | None = None
    gws_volume_l1: float | None = None
    pad_angle_max_deg: float | None = None
    pads: dict = field(default_factory=dict)
    sim_success: bool | None = None
    simulation: dict = field(default_factory=dict)
    error: str | None = None
    traceback: str | None = None
    solver_success: bool | None = None
    constraint_violation: float | None = None
    build_time_s: float | None = None
    row_time_s: float | None = None
    stages: list = field(default_factory=list)
    start: int | None = None
    restarts: list = field(default_factory=list)
    verification: dict = field(default_factory=dict)
    versions: dict = field(default_factory=dict)
    finished: str | None = None
    pid: int | None = None
    result: str | None = None
    resumed: bool = False

    @property
    def failed(self) -> bool:
        """Whether the solve raised or its process died (then the row holds no numbers)."""
        return self.status == "error"

    def to_json(self) -> dict:
        """The row file's content: the fields of its layout, in the file's order."""
        keys = _FAILED_KEYS if self.failed else _SOLVED_KEYS
        out = {k: getattr(self, k) for k in keys}
        if not self.failed and self.result is not None:
            out["result"] = self.result
        return out

    @classmethod
    def from_json(cls, data: dict) -> SweepRow:
        """The row of a row file's content; ValueError when it is not a row of this format."""
        if not isinstance(data, dict) or data.get("format") != ROW_FORMAT:
            raise ValueError(f"not a {ROW_FORMAT} row")
        unknown = set(data) - _FIELDS
        if unknown:
            raise ValueError(f"unknown row field(s) {sorted(unknown)}")
        try:
            return cls(**data)
        except TypeError as exc:  # a required field is missing
            raise ValueError(str(exc)) from None

    @classmethod
    def for_task(cls, task: SweepTask, **values) -> SweepRow:
        """A row of ``task`` (its identity and settings) with ``values``."""
        return cls(
            key=task.stem, grasp=task.grasp, model=task.model, n_z=task.n_z,
            objective=task.objective, settings_hash=task.hash,
            scenario=task.settings["scenario"], settings=task.settings, code_sha256=task.code,
            **values,
        )  # fmt: skip


_IDENTITY = ("format", "key", "grasp", "model", "n_z", "objective", "settings_hash",
             "scenario", "settings", "code_sha256")  # fmt: skip
_NUMBERS = ("J", "J1_m2", "J2", "contact_gap_m", "max_penetration_m", "quality",
            *QUALITY_FIELDS, "pad_angle_max_deg", "pads", "sim_success",
            "simulation")  # fmt: skip
# the files' layouts: a solved row (result.summary(), the analysis, then the rest) and
# the row of a solve that raised (no numbers)
_SOLVED_KEYS = (*_IDENTITY, "hand", "nodes", "status", "converged", "iterations",
                "solve_time_s", *_NUMBERS, "error", "solver_success", "constraint_violation",
                "build_time_s", "row_time_s", "stages", "start", "restarts", "verification",
                "versions", "finished", "pid")  # fmt: skip
_FAILED_KEYS = (*_IDENTITY, "status", "converged", "error", "traceback", "iterations",
                "solve_time_s", "build_time_s", *_NUMBERS, "verification", "versions",
                "finished", "pid")  # fmt: skip
_FIELDS = frozenset(f.name for f in fields(SweepRow)) - {"resumed"}


def failed_row(task: SweepTask, error: str, tb: str | None = None) -> SweepRow:
    """The row of a solve that raised (or whose process died): says so, holds no numbers."""
    return SweepRow.for_task(
        task, status="error", converged=False, error=error, traceback=tb, versions=versions(),
        finished=now(), pid=os.getpid(),
    )  # fmt: skip


def write_row(path: str | Path, row: SweepRow) -> None:
    """Atomically write one row (temporary file in the same folder, then os.replace)."""
    text = json.dumps(json_safe(row.to_json()), indent=2, default=json_default, allow_nan=False)
    atomic_write_text(Path(path), text + "\n")


def read_row(path: str | Path) -> SweepRow | None:
    """A row file's row, or None when it is missing, unreadable or of another format."""
    try:
        return SweepRow.from_json(json.loads(Path(path).read_text()))
    except (OSError, ValueError):
        return None


__all__ = [
    "OBJECTIVES",
    "ROW_FORMAT",
    "SweepRow",
    "SweepTask",
    "failed_row",
    "read_row",
    "row_stem",
    "write_row",
]
