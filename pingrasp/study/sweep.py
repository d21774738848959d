"""The synergy sweep behind the paper's Tables 1 and 2, its tables and its plot.

:func:`run_sweep` solves every grasp (default: the built-in ``prismatic`` and
``tripod`` scenarios) for every number of synergies ``n_z`` (15 ... 1) and both
objectives (``j1+j2`` and ``j1``), plus the full joint model of each grasp with
both objectives: 2 x (15 x 2 + 2) = 64 rows.

Rows
    Each finished solve writes its row at once, atomically (a temporary file in
    the same folder, then ``os.replace``), as
    ``out_dir/rows/<grasp>__<model>__nz<k|full>__<objective>.json``: the
    result's summary (status, converged, iterations, solve time, J, J1, J2, coal
    gap and penetration), the grasp analysis (:func:`analyse_result`: force
    closure, epsilon L1 and L-infinity, GWS volumes), the scenario's settings,
    coal's verification and a ``settings_hash``.  With ``save_results``
    (default) the full :class:`~pingrasp.result.GraspResult` (its ``quality``
    filled in) is saved first as ``<results_dir>/<stem>.json/.npz``
    (``results_dir`` defaults to ``out_dir/results``), so figures can be made
    later.

Grasp analysis
    Every row's result is analysed by :func:`analyse_result` with one setting
    for the whole sweep (:data:`QUALITY`): Coulomb friction mu = 0.5, friction
    cones linearised by 8 edges, torques about the object's centre divided by
    its characteristic length L (:attr:`GraspObject.characteristic_length`:
    the radius of a sphere, cylinder or capsule, half the diagonal of a box),
    normals as the result stores them (the finger surfaces' outward normals,
    which at a closed contact point into the object: :mod:`pingrasp.quality`'s
    convention).  Rows that did not converge are analysed too (their contact
    points need not lie on the object: read those numbers with that in mind).

Resuming
    A row whose file exists, parses, and carries the same ``settings_hash`` is
    not solved again: an interrupted sweep resumes where it stopped.  The hash
    covers the scenario dict (:meth:`Scenario.to_dict`, with its
    ``non_penetration``), the increment bounds, the IPOPT options, the content
    of the hand's URDF and spec, the content of the synergy matrix (not its
    path), the grasp-analysis settings and this module's :data:`ROW_FORMAT`;
    any change re-solves the row.  Rows that *raised* (status ``"error"``) are not
    results and are retried on the next run; rows that IPOPT failed to solve are
    results and are kept.  ``force=True`` re-solves everything.

Solver configuration
    One configuration for every row, the scenario's ``[solver]`` section (or
    ``overrides``), never tuned per row.  No warm start from other rows: every
    row starts from the scenario's initial posture by the rule of
    :meth:`GraspProblem.solve` (the 1-node grasp from no motion, contacts facing
    the object, then the N-node problem from it), independently of the other
    rows, so a row's result does not depend on the order, on ``jobs`` or on
    resuming.

Parallel runs
    ``jobs > 1`` runs rows in ``spawn`` worker processes
    (``concurrent.futures.ProcessPoolExecutor``).  Each worker keeps one
    :class:`~pingrasp.scenario.Solver` for its lifetime, so hands, synergy
    matrices and NLPs are loaded/built once per worker and reused.  One NLP
    serves every row of a grasp's synergy model (``n_z`` and the objective are
    solve-time choices), another its full model, so a worker builds at most one
    per structure it meets; rows are submitted grasp by grasp, largest ``n_z``
    first.  An exception in a row is
    recorded as a failed row with its message and traceback; a worker that dies
    (e.g. a crash in native code) is detected, the rows it was running are
    retried alone in a fresh process, and a row that kills its process again is
    recorded as failed.  With ``jobs=1`` the rows run in this process.

Tables and plot
    :func:`make_tables` writes per grasp ``<grasp>.md`` / ``<grasp>.csv`` in the
    paper's layout (``n_z | J1+J2 | J1 | J2 | only J1``, then status, verdict,
    iterations, time, coal gap, penetration, force closure, epsilon L1 and
    L-infinity and GWS volume for each objective; the full model last) and
    ``summary.json``.  :func:`objectives_plot` draws the
    objectives against ``n_z`` with the paper's values (:data:`PAPER_TABLES`).

Units: J1 [m^2], J2 [-] (J1 + J2 is summed as in the paper), times [s],
distances [m].
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing as mp
import os
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..exceptions import SynergyError
from ..nlp.problem import J1_TOL, J2_TOL
from ..result import atomic_write_text
from .provenance import code_digest, cpu_model, file_digest, now, versions
from .scenario import Scenario
from .solver import Solver

ROW_FORMAT = "pingrasp-sweep-row/2"  # /2: rows carry the grasp analysis
OBJECTIVES = ("j1+j2", "j1")
#: The grasp analysis of every row: friction coefficient, cone edges, which normals.
QUALITY = {"mu": 0.5, "edges": 8, "normals": "finger"}
FLOOR = 1e-30  # plot floor for values <= 0 (log scale)

# -- the paper's values ---------------------------------------------------------------------
# Transcribed from the paper (shared/paper.md), Table 1 (prismatic 2-finger grasp of a
# cylinder) and Table 2 (tripod grasp of a sphere), as printed (decimal commas read as
# points).  Per n_z: (J1+J2, its J1 [m^2], its J2 [-], J1 when only J1 is minimised [m^2]);
# None where the paper has no value (Table 1, n_z = 2 and 1: "the optimiser could not
# obtain solutions").  Some printed values are negative (J2 and so J1+J2, although
# Eq. (5) is a sum of 1 + cos terms >= 0), and two printed sums disagree in sign with
# their components (Table 1 n_z = 13: 2.41e-12 + (-1.55e-11) printed as +1.31e-11;
# Table 2 n_z = 13: 4.79e-14 + 3.19e-12 printed as -3.14e-12): kept as printed.
# The paper gives no values for the full joint model.
PAPER_TABLES: dict[str, dict[int, tuple[float | None, float | None, float | None, float]]] = {
    "prismatic": {  # Table 1
        15: (-6.06e-14, 2.10e-12, -2.16e-12, 1.46e-13),
        14: (-2.87e-12, 1.04e-12, -3.92e-12, 7.01e-14),
        13: (1.31e-11, 2.41e-12, -1.55e-11, 7.83e-14),
        12: (-1.56e-12, 2.23e-12, -3.79e-12, 2.17e-13),
        11: (2.00e-12, 2.00e-12, -2.11e-15, 1.70e-13),
        10: (5.82e-10, 2.92e-12, 5.79e-10, 2.21e-13),
        9: (-1.67e-13, 2.79e-12, -2.96e-12, 3.01e-13),
        8: (9.89e-12, 9.96e-12, -7.04e-14, 1.24e-13),
        7: (-4.21e-12, 2.91e-12, -7.12e-12, 1.29e-13),
        6: (4.63e-12, 5.80e-12, -1.17e-12, 1.02e-13),
        5: (3.32e-12, 6.09e-12, -2.77e-12, 4.85e-13),
        4: (8.64e-09, 8.65e-09, -1.57e-11, 2.40e-12),
        3: (1.06e-05, 1.06e-05, 2.72e-10, 1.29e-13),
        2: (None, None, None, 8.93e-14),
        1: (None, None, None, 1.18e-13),
    },
    "tripod": {  # Table 2
        15: (-2.80e-09, 4.03e-13, -2.80e-09, 4.13e-13),
        14: (3.49e-13, 3.53e-13, -3.77e-15, 2.06e-12),
        13: (-3.14e-12, 4.79e-14, 3.19e-12, 1.32e-14),
        12: (-7.05e-11, 7.13e-14, -7.06e-11, 3.75e-13),
        11: (-1.49e-09, 2.58e-13, -1.49e-09, 4.76e-12),
        10: (1.81e-12, 1.84e-12, -3.20e-14, 7.70e-17),
        9: (-3.70e-11, 2.98e-14, -3.70e-11, 3.38e-13),
        8: (3.35e-10, 5.74e-14, 3.35e-10, 1.38e-12),
        7: (-2.09e-11, 1.14e-13, -2.10e-11, 9.56e-12),
        6: (2.46e-12, 2.45e-12, 1.11e-15, 3.75e-11),
        5: (-7.85e-11, 2.02e-13, -7.87e-11, 4.56e-13),
        4: (-3.79e-11, 8.45e-13, -3.87e-11, 7.12e-13),
        3: (-1.49e-11, 1.54e-12, -1.64e-11, 2.78e-22),
        2: (1.01e-08, 1.01e-08, 1.18e-12, 2.51e-10),
        1: (2.15e-07, 2.15e-07, 4.68e-11, 6.99e-13),
    },
}
PAPER_TABLE_NAMES = {"prismatic": "Table 1", "tripod": "Table 2"}


def paper_converged(grasp: str, n_z: int, objective: str) -> bool | None:
    """The paper's value judged by pingrasp's thresholds (None: the paper has no value)."""
    entry = PAPER_TABLES.get(grasp, {}).get(n_z)
    if entry is None:
        return None
    total, j1, j2, only_j1 = entry
    if objective == "j1":
        return only_j1 <= J1_TOL
    if j1 is None:
        return None
    return j1 <= J1_TOL and abs(j2) <= J2_TOL


# -- grasp analysis -------------------------------------------------------------------------


def characteristic_length_name(obj) -> str:
    """What :attr:`GraspObject.characteristic_length` is for this object, in words."""
    if obj.kind == "box":
        return "half the box's diagonal"
    return f"the {obj.kind}'s {obj.dim_names[0]}"


def object_normals(obj, points: np.ndarray) -> np.ndarray:
    """Unit normals of the object's surface at ``points``, pointing into the object.

    Minus the direction d of J2 (paper Eq. (5)): from the centre (a cylinder: its axis)
    to the point, as :meth:`GraspObject.centre_direction` defines it.
    """
    import casadi as ca

    P = ca.DM(obj.params())
    out = []
    for x in np.asarray(points, dtype=float).reshape(-1, 3):
        d = -np.array(obj.centre_direction(ca.DM(x), P), dtype=float).ravel()
        out.append(d / np.linalg.norm(d))
    return np.array(out).reshape(-1, 3)


def analyse_result(
    result,
    *,
    mu: float = QUALITY["mu"],
    m: int = QUALITY["edges"],
    normals: str = QUALITY["normals"],
    compute_linf: bool | str = True,
) -> dict:
    """Force closure, epsilon (L1, L-infinity) and GWS volumes of a result's grasp.

    The one place where a :class:`~pingrasp.result.GraspResult` meets
    :func:`pingrasp.quality.analyse_grasp` (the sweep and ``pingrasp analyse`` use it).
    Contacts: the result's contact points; ``normals="finger"`` (default) takes the
    result's ``contact_normals`` as they are: each finger surface's OUTWARD normal,
    which at a closed contact points into the object, as quality.py wants
    (``"object"``: the object surface's inward normals at the points instead; they
    agree when J2 = 0).  Torques about the object's centre divided by its
    characteristic length L [m].  The L-infinity hull is skipped (NaN fields) when
    ``compute_linf`` is False or its Minkowski sum would be too large, and with
    ``compute_linf="if_closure"`` when the grasp is not in force closure (then
    ``epsilon_linf`` is 0.0, the value it has without force closure).

    Returns :meth:`GraspQuality.to_dict` plus ``normals``, ``char_length_name``,
    ``object`` (a description), ``normal_angle_max_deg`` (largest angle between the
    finger's and the object's normal over the contacts), ``linf_computed`` and
    ``linf_skipped`` (why not, or None).  Raises ValueError when the result holds no
    contacts or on invalid settings.
    """
    from ..analysis.quality import MAX_MINKOWSKI_POINTS, analyse_grasp
    from ..model.objects import make_object

    if normals not in ("finger", "object"):
        raise ValueError(f"normals must be 'finger' or 'object', got {normals!r}")
    if result.contact_points is None or result.contact_normals is None:
        raise ValueError("the result holds no contact points or normals")
    obj = make_object(result.object)
    points = np.asarray(result.contact_points, dtype=float).reshape(-1, 3)
    finger = np.asarray(result.contact_normals, dtype=float).reshape(-1, 3)
    surface = object_normals(obj, points)
    cos = np.sum(surface * finger, axis=1) / np.linalg.norm(finger, axis=1)
    worst = float(np.degrees(np.arccos(np.clip(cos.min(), -1.0, 1.0))))
    nc = len(points)
    k = 1 if mu == 0 else m
    n_sum = (k + 1) ** nc
    skipped = None
    if not compute_linf:
        skipped = "not asked"
    elif n_sum > MAX_MINKOWSKI_POINTS:
        skipped = f"{n_sum} Minkowski points > {MAX_MINKOWSKI_POINTS}"
    q = analyse_grasp(
        points,
        finger if normals == "finger" else surface,
        obj.position,
        obj.characteristic_length,
        mu=mu,
        m=m,
        compute_linf=compute_linf if skipped is None else False,
    )
    if skipped is None and compute_linf == "if_closure" and not q.force_closure:
        skipped = "no force closure"
    out = q.to_dict()
    out.update(
        normals=normals,
        char_length_name=characteristic_length_name(obj),
        object=obj.describe(),
        normal_angle_max_deg=worst,
        linf_computed=skipped is None,
        linf_skipped=skipped,
    )
    return out


QUALITY_FIELDS = ("force_closure", "epsilon_l1", "epsilon_linf", "gws_volume_l1")


def _quality_columns(result) -> dict:
    """The row's grasp analysis: ``quality`` (all of it) and the table's fields at top level."""
    try:
        # epsilon Linf is 0 without force closure: its hull (most of the analysis
        # time) is computed only for the rows in force closure
        q = analyse_result(
            result, mu=QUALITY["mu"], m=QUALITY["edges"], normals=QUALITY["normals"],
            compute_linf="if_closure",
        )  # fmt: skip
    except ValueError as exc:  # e.g. no contacts: the row says so, the sweep goes on
        return {"quality": {"error": str(exc)}, **{f: None for f in QUALITY_FIELDS}}
    result.quality = q
    return {"quality": q, **{f: q[f] for f in QUALITY_FIELDS}}


# -- rows -----------------------------------------------------------------------------------


def row_stem(grasp: str, model: str, n_z: int | None, objective: str) -> str:
    """``<grasp>__<model>__nz<k|full>__<objective>`` (the row's file name without .json)."""
    nz = "full" if model == "full" or n_z is None else str(int(n_z))
    return f"{grasp}__{model}__nz{nz}__{objective}"


def _synergy_path(sc: Scenario) -> Path | None:
    from ..synergies import find_synergies

    return find_synergies(None, sc.synergy_file)


def scenario_settings(sc: Scenario) -> dict:
    """Everything that decides a row's result, as JSON data (what the row's hash covers)."""
    from ..model.hand import resolve_hand_path

    hand_path = resolve_hand_path(sc.hand)
    hand_files = {}
    for p in sorted({hand_path, hand_path.with_suffix(".urdf"), hand_path.with_suffix(".toml")}):
        digest = file_digest(p)
        if digest:
            hand_files[p.name] = digest
    settings = {
        "scenario": sc.to_dict(),
        "spec": None if sc.spec is None else Path(sc.spec).name,
        "spec_sha256": file_digest(Path(sc.spec)) if sc.spec else None,
        "hand_files_sha256": hand_files,
        "bounds": asdict(sc.bounds),
        "solver": sc.solver.ipopt(),
        "other": _other_fields(sc),
        "synergy_sha256": None,
        "synergy_file": None,
        "quality": dict(QUALITY),
        "row_format": ROW_FORMAT,
    }
    if sc.model == "synergy":
        path = _synergy_path(sc)
        settings["synergy_file"] = None if path is None else str(path)
        settings["synergy_sha256"] = file_digest(path)
    return settings


# Scenario fields covered above (or not deciding the result: name of the file, prose)
_COVERED = {"name", "hand", "contacts", "object", "objective", "model", "n_z", "nodes",
            "wrist_position", "wrist_rpy", "posture", "bounds", "solver", "spec",
            "synergy_file", "description", "path"}  # fmt: skip


def _other_fields(sc: Scenario) -> dict:
    """Scenario settings that to_dict() does not hold (future fields change the hash too)."""
    from dataclasses import fields, is_dataclass

    out = {}
    for f in fields(sc):
        if f.name in _COVERED:
            continue
        v = getattr(sc, f.name)
        out[f.name] = _clean(asdict(v) if is_dataclass(v) else v)
    return out


def settings_hash(settings: dict) -> str:
    """sha256 of the settings, paths left out (a moved synergy file is the same matrix)."""
    keyed = {k: v for k, v in settings.items() if k != "synergy_file"}
    text = json.dumps(keyed, sort_keys=True, default=_jsonable)
    return hashlib.sha256(text.encode()).hexdigest()


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _clean(value):
    """JSON-safe: NaN/inf become None (strict JSON), numpy scalars become Python ones."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_row(path: Path, row: dict) -> None:
    """Atomically write one row (temporary file in the same folder, then os.replace)."""
    text = json.dumps(_clean(row), indent=2, default=_jsonable, allow_nan=False)
    atomic_write_text(path, text + "\n")


def read_row(path: Path) -> dict | None:
    """A row file's content, or None when it is missing or unreadable."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("format") == ROW_FORMAT else None


def _base_row(task: dict) -> dict:
    return {
        "format": ROW_FORMAT,
        "key": task["stem"],
        "grasp": task["grasp"],
        "model": task["model"],
        "n_z": task["n_z"],
        "objective": task["objective"],
        "settings_hash": task["hash"],
        "scenario": task["settings"]["scenario"],
        "settings": task["settings"],
        "code_sha256": task.get("code"),
    }


def failed_row(task: dict, error: str, tb: str | None = None) -> dict:
    """The row of a solve that raised (or whose process died): says so, holds no numbers."""
    row = _base_row(task)
    row.update(
        status="error",
        converged=False,
        error=error,
        traceback=tb,
        iterations=None,
        solve_time_s=None,
        build_time_s=None,
        J=None,
        J1_m2=None,
        J2=None,
        contact_gap_m=None,
        max_penetration_m=None,
        quality={},
        **{f: None for f in QUALITY_FIELDS},
        verification={},
        versions=versions(),
        finished=now(),
        pid=os.getpid(),
    )
    return row


def _solve_task(task: dict, solver: Solver) -> dict:
    """Solve one row, write it (and its result) atomically, return it; never raises Exception."""
    out_dir = Path(task["out_dir"])
    t0 = time.perf_counter()
    try:
        result = solver.solve(task["scenario"])
        row = _base_row(task)
        row.update(result.summary())
        row.update(_quality_columns(result))
        row.update(
            error=None,
            solver_success=result.solver_success,
            constraint_violation=result.constraint_violation,
            build_time_s=result.build_time,
            row_time_s=time.perf_counter() - t0,
            stages=result.info.get("stages", []),
            verification=result.verification,
            versions=versions(),
            finished=now(),
            pid=os.getpid(),
        )
        if task["save_results"]:
            stem = Path(task["results_dir"]) / task["stem"]
            result.save(stem)
            row["result"] = os.path.relpath(stem, out_dir)
    except Exception as exc:  # noqa: BLE001 - a row's failure is recorded, never fatal
        row = failed_row(task, f"{type(exc).__name__}: {exc}", traceback.format_exc())
    write_row(out_dir / "rows" / f"{task['stem']}.json", row)
    return row


_WORKER_SOLVER: Solver | None = None


def _worker(task: dict) -> dict:
    """Entry point of a worker process: one Solver per process, reused across its rows."""
    global _WORKER_SOLVER
    if _WORKER_SOLVER is None:
        _WORKER_SOLVER = Solver()
    marker = Path(task["out_dir"]) / "rows" / f".{task['stem']}.running"
    marker.write_text(str(os.getpid()))
    try:
        return _solve_task(task, _WORKER_SOLVER)
    finally:
        marker.unlink(missing_ok=True)


# -- progress -------------------------------------------------------------------------------


class _Progress:
    """``[#####.....] 12/64  tripod__synergy__nz3__j1  0:45`` on stderr, when it is a TTY."""

    def __init__(self, total: int, enabled: bool, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = bool(enabled) and total > 0 and _isatty(self.stream)
        self.total, self.done, self.t0 = total, 0, time.perf_counter()
        self.current = ""

    def show(self, current: str | None = None) -> None:
        if current is not None:
            self.current = current
        if not self.enabled:
            return
        width = 24
        filled = int(width * self.done / self.total) if self.total else width
        elapsed = int(time.perf_counter() - self.t0)
        text = (
            f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
            f"{elapsed // 60}:{elapsed % 60:02d}  {self.current}"
        )
        try:
            cols = os.get_terminal_size(self.stream.fileno()).columns
        except (OSError, ValueError, AttributeError):
            cols = 100
        self.stream.write("\r" + text[: cols - 1].ljust(cols - 1))
        self.stream.flush()

    def advance(self, current: str) -> None:
        self.done += 1
        self.show(current)

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def _isatty(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


# -- the sweep ------------------------------------------------------------------------------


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
) -> list[dict]:
    """Solve every grasp x n_z x objective (+ the full model), writing one row file per solve.

    ``grasps``: built-in scenario names or scenario files; ``overrides``: scenario
    settings applied to every row (``Scenario.replace``; not model, n_z or
    objective); ``synergy_file``: the synergy matrix (else the scenario's value or
    $PINGRASP_SYNERGIES); ``results_dir``: where the full results go with
    ``save_results`` (default ``out_dir/results``; e.g. a git-ignored folder, to keep
    the bulky NPZ files out of a committed ``out_dir``).  Returns the rows (dicts, as
    in the row files) in sweep order; rows found on disk with the same settings are
    returned as they are (with ``"resumed": True``) and not solved.  See the module docstring.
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
    objectives = tuple(objectives)
    n_z_values = [int(k) for k in n_z_values]

    code = code_digest()
    tasks: list[dict] = []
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
            if sc.model == "synergy" and _synergy_path(sc) is None:
                from ..synergies import MISSING_MATRIX_HELP

                raise SynergyError(MISSING_MATRIX_HELP.rstrip())
            settings = scenario_settings(sc)
            tasks.append({
                "grasp": base.name, "model": sc.model, "n_z": sc.n_z, "objective": sc.objective,
                "stem": row_stem(base.name, sc.model, sc.n_z, sc.objective),
                "scenario": sc, "settings": settings, "hash": settings_hash(settings),
                "out_dir": str(out_dir), "save_results": bool(save_results), "code": code,
                "results_dir": str(results_dir),
            })  # fmt: skip
    stems = [t["stem"] for t in tasks]
    if len(set(stems)) != len(stems):
        raise ValueError("two rows of this sweep have the same name (a grasp given twice?)")

    rows: dict[str, dict] = {}
    todo: list[dict] = []
    for t in tasks:
        old = None if force else read_row(out_dir / "rows" / f"{t['stem']}.json")
        if old is not None and old.get("settings_hash") == t["hash"] and old["status"] != "error":
            if not save_results or _result_saved(results_dir, t["stem"]):
                old["resumed"] = True
                rows[t["stem"]] = old
                continue
        todo.append(t)

    bar = _Progress(len(tasks), progress)
    bar.done = len(tasks) - len(todo)
    bar.show(f"{bar.done} rows already done" if bar.done else "starting")
    try:
        if jobs <= 1 or len(todo) <= 1:
            solver = Solver()
            for t in todo:
                bar.show(f"solving {t['stem']}")
                rows[t["stem"]] = _solve_task(t, solver)
                bar.advance(_label(rows[t["stem"]]))
        else:
            for row in _run_parallel(todo, int(jobs), bar):
                rows[row["key"]] = row
    finally:
        bar.close()
    return [rows[s] for s in stems]


def _result_saved(results_dir: Path, stem: str) -> bool:
    base = Path(results_dir) / stem
    return base.with_suffix(".json").is_file() and base.with_suffix(".npz").is_file()


def _label(row: dict) -> str:
    verdict = "converged" if row.get("converged") else row.get("status", "?")
    return f"{row['key']}: {verdict}"


def _run_parallel(todo: list[dict], jobs: int, bar: _Progress):
    """Yield the rows of ``todo`` as worker processes finish them (see module docstring)."""
    ctx = mp.get_context("spawn")
    rows_dir = Path(todo[0]["out_dir"]) / "rows"
    pending = list(todo)
    isolated: list[dict] = []
    while pending or isolated:
        if isolated:  # a row that was running when a worker died: alone in a fresh process
            t = isolated.pop(0)
            batch, workers = [t], 1
        else:
            batch, workers, pending = pending, min(jobs, len(pending)), []
        finished: set[str] = set()
        broken: str | None = None
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
            futures = {ex.submit(_worker, t): t for t in batch}
            for f in as_completed(futures):
                t = futures[f]
                try:
                    row = f.result()
                except BrokenProcessPool as exc:
                    broken = str(exc) or "a worker process died"
                    continue
                except Exception as exc:  # noqa: BLE001 - e.g. the task could not be pickled
                    row = failed_row(t, f"{type(exc).__name__}: {exc}", traceback.format_exc())
                    write_row(rows_dir / f"{t['stem']}.json", row)
                finished.add(t["stem"])
                bar.advance(_label(row))
                yield row
        if broken is None:
            continue
        left = [t for t in batch if t["stem"] not in finished]
        suspects = {t["stem"] for t in left if (rows_dir / f".{t['stem']}.running").exists()}
        for t in left:
            (rows_dir / f".{t['stem']}.running").unlink(missing_ok=True)
        if workers == 1 and len(batch) == 1:  # it died alone: this row kills its process
            row = failed_row(batch[0], f"worker process died while solving this row ({broken})")
            write_row(rows_dir / f"{batch[0]['stem']}.json", row)
            bar.advance(_label(row))
            yield row
            continue
        if not suspects:  # cannot tell which row did it: try each alone
            suspects = {t["stem"] for t in left}
        isolated += [t for t in left if t["stem"] in suspects]
        pending += [t for t in left if t["stem"] not in suspects]


# -- tables ---------------------------------------------------------------------------------

J_COLUMNS = ("n_z", "J1+J2", "J1 [m^2]", "J2 [-]", "only J1 [m^2]")
DETAIL_FIELDS = (
    ("status", "status"),
    ("converged", "converged"),
    ("iterations", "iterations"),
    ("solve time [s]", "solve_time_s"),
    ("coal contact gap [m]", "contact_gap_m"),
    ("max penetration [m]", "max_penetration_m"),
    ("force closure", "force_closure"),
    ("epsilon L1 [-]", "epsilon_l1"),
    ("epsilon Linf [-]", "epsilon_linf"),
    ("GWS volume L1 [N^6]", "gws_volume_l1"),
)
OBJECTIVE_LABELS = {"j1+j2": "J1+J2", "j1": "only J1"}


def table_columns() -> list[str]:
    cols = list(J_COLUMNS)
    for obj in OBJECTIVES:
        cols += [f"{OBJECTIVE_LABELS[obj]}: {name}" for name, _ in DETAIL_FIELDS]
    return cols


def _sci(v) -> str:
    return f"{v:.2e}"


def _cell(row: dict | None, field: str, for_csv: bool = False) -> str:
    """One table cell: the value, or a plain word when there is none (never blank)."""
    if row is None:
        return "not run"
    if row.get("status") == "error" and field not in ("status", "converged"):
        return "error"
    v = row.get(field)
    if field == "status":
        if row.get("status") == "error":
            msg = (row.get("error") or "").splitlines()[0] if row.get("error") else ""
            msg = msg.replace("|", "/")
            return f"error: {msg[:120]}" if msg else "error"
        return str(v)
    if field == "converged":
        return "yes" if v else "no"
    if v is None:
        return "n/a"
    if field == "force_closure":
        return "yes" if v else "no"
    if field == "iterations":
        return str(int(v))
    if for_csv:
        return repr(float(v))
    if field == "solve_time_s":
        return f"{v:.2f}"
    if field in ("contact_gap_m", "max_penetration_m", "epsilon_l1", "epsilon_linf",
                 "gws_volume_l1"):  # fmt: skip
        return "0" if v == 0 else _sci(v)
    return _sci(v)


def _grasp_rows(rows: list[dict], grasp: str) -> tuple[list, dict]:
    """The table's lines (n_z descending, then 'full') and the rows by (line, objective)."""
    by = {}
    for r in rows:
        if r["grasp"] != grasp:
            continue
        line = "full" if r["model"] == "full" else int(r["n_z"])
        by[(line, r["objective"])] = r
    nz = sorted({k for k, _ in by if k != "full"}, reverse=True)
    lines = nz + (["full"] if any(k == "full" for k, _ in by) else [])
    return lines, by


def table_lines(rows: list[dict], grasp: str, for_csv: bool = False) -> list[list[str]]:
    """The cells of one grasp's table, one list per line, in :func:`table_columns` order."""
    lines, by = _grasp_rows(rows, grasp)
    out = []
    for line in lines:
        both, only = by.get((line, "j1+j2")), by.get((line, "j1"))
        cells = [str(line), _cell(both, "J", for_csv), _cell(both, "J1_m2", for_csv),
                 _cell(both, "J2", for_csv), _cell(only, "J1_m2", for_csv)]  # fmt: skip
        for r in (both, only):
            cells += [_cell(r, f, for_csv) for _, f in DETAIL_FIELDS]
        out.append(cells)
    return out


def markdown_table(rows: list[dict], grasp: str) -> str:
    cols = table_columns()
    text = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    text += ["| " + " | ".join(c) + " |" for c in table_lines(rows, grasp)]
    return "\n".join(text)


TABLE_NOTE = (
    "J1 + J2 is the objective of the J1+J2 solve (J1 [m^2] and J2 [-] summed as in the "
    "paper), J1 and J2 its two terms; only J1 is J1 of the solve that minimises J1 alone. "
    f"converged = pingrasp's verdict: J1 <= {J1_TOL:g} m^2 and, for J1+J2, "
    f"|J2| <= {J2_TOL:g} (not IPOPT's status). coal contact gap = the largest separation "
    "of a contact link from the object, max penetration = the deepest penetration of any "
    "hand link (coal, independent of the NLP). Grasp analysis (pingrasp.sweep.analyse_result) "
    "of every row's final contacts: hard point contacts with Coulomb friction, force closure "
    "= the origin strictly inside the grasp wrench space, epsilon = Ferrari-Canny quality "
    "(radius of the largest origin-centred ball in the GWS per 1 N of total (L1) or "
    "per-contact (Linf) normal force; 0 without force closure), GWS volume of the L1 space "
    "(wrenches in N, torques divided by L); rows that did not converge are analysed as they "
    "ended. 'full' = the full joint model (no synergies)."
)


def analysis_line(rows: list[dict], grasp: str) -> str:
    """The grasp-analysis settings of a grasp's table (friction, cone edges, torque scaling)."""
    q = next(
        (r["quality"] for r in rows if r["grasp"] == grasp and (r.get("quality") or {}).get("mu")
         is not None), None,
    )  # fmt: skip
    if q is None:
        return ""
    return (
        f"Grasp analysis: mu = {q['mu']:g}, {q['n_edges']} friction-cone edges, torques about "
        f"the object's centre divided by L = {q['char_length']:g} m ({q['char_length_name']}), "
        f"{q['normals']} normals."
    )


def grasp_markdown(rows: list[dict], grasp: str, heading: str = "#") -> str:
    paper = PAPER_TABLE_NAMES.get(grasp)
    title = f"{heading} {grasp}" + (f" (paper's {paper})" if paper else "")
    line = analysis_line(rows, grasp)
    line = f"{line}\n\n" if line else ""
    return f"{title}\n\n{line}{markdown_table(rows, grasp)}\n\n{TABLE_NOTE}\n"


def _grasps(rows: list[dict]) -> list[str]:
    seen = []
    for r in rows:
        if r["grasp"] not in seen:
            seen.append(r["grasp"])
    return seen


def quality_summary(rows: list[dict]) -> dict:
    """Per grasp and objective: force-closure counts and epsilon ranges (all / converged rows)."""
    out: dict = {}
    for g in _grasps(rows):
        for o in OBJECTIVES:
            sel = [r for r in rows if r["grasp"] == g and r["objective"] == o
                   and r.get("force_closure") is not None]  # fmt: skip
            if not sel:
                continue
            conv = [r for r in sel if r.get("converged")]
            entry = {
                "rows": len(sel),
                "force_closure": sum(bool(r["force_closure"]) for r in sel),
                "converged": len(conv),
                "force_closure_converged": sum(bool(r["force_closure"]) for r in conv),
                "no_force_closure_converged": sorted(r["key"] for r in conv
                                                     if not r["force_closure"]),
            }  # fmt: skip
            for f in ("epsilon_l1", "epsilon_linf", "gws_volume_l1"):
                vals = [r[f] for r in conv if r["force_closure"] and r.get(f) is not None]
                entry[f"{f}_range_converged_fc"] = [min(vals), max(vals)] if vals else None
            out[f"{g}/{o}"] = entry
    return out


def total_build_time(rows: list[dict]) -> float:
    """Seconds of NLP builds: each row carries its structure's build time, counted once per
    process (rows of one grasp and model solved by one process share one build)."""
    builds = {}
    for r in rows:
        builds[(r.get("grasp"), r.get("model"), r.get("pid"))] = r.get("build_time_s") or 0.0
    return float(sum(builds.values()))


def sweep_summary(rows: list[dict], meta: dict | None = None) -> dict:
    """Counts of converged rows per grasp/objective/model, times, versions, CPU, date."""
    counts: dict = {}
    for r in rows:
        c = counts.setdefault(r["grasp"], {}).setdefault(r["objective"], {})
        key = "full" if r["model"] == "full" else "synergy"
        entry = c.setdefault(key, {"converged": 0, "rows": 0, "errors": 0})
        entry["rows"] += 1
        entry["converged"] += bool(r.get("converged"))
        entry["errors"] += r.get("status") == "error"
    code = code_digest()
    ok = [r for r in rows if r.get("converged") and r.get("contact_gap_m") is not None]
    gap = max(ok, key=lambda r: r["contact_gap_m"]) if ok else None
    okp = [r for r in rows if r.get("converged") and r.get("max_penetration_m") is not None]
    pen = max(okp, key=lambda r: r["max_penetration_m"]) if okp else None
    return _clean({
        "rows": len(rows),
        "converged": sum(bool(r.get("converged")) for r in rows),
        "counts": counts,
        "not_converged": [
            {"row": r["key"], "status": r.get("status"), "J1_m2": r.get("J1_m2"),
             "J2": r.get("J2"), "error": r.get("error")}
            for r in rows if not r.get("converged")
        ],
        "ipopt_not_successful": [
            {"row": r["key"], "status": r.get("status"), "converged": bool(r.get("converged"))}
            for r in rows if r.get("status") != "error" and not r.get("solver_success")
        ],
        "penetration_over_1mm": {
            f"{g}/{o}": sorted(
                r["key"] for r in rows if r["grasp"] == g and r["objective"] == o
                and (r.get("max_penetration_m") or 0.0) > 1e-3
            )
            for g in _grasps(rows) for o in OBJECTIVES
        },
        "penetration_over_1e-4_m_converged": sorted(
            r["key"] for r in rows if r.get("converged")
            and (r.get("max_penetration_m") or 0.0) > 1e-4
        ),
        "rows_from_other_code": sum(r.get("code_sha256") != code for r in rows),
        "code_sha256": code,
        "max_contact_gap_converged_m": None if gap is None else gap["contact_gap_m"],
        "max_contact_gap_converged_row": None if gap is None else gap["key"],
        "max_penetration_converged_m": None if pen is None else pen["max_penetration_m"],
        "max_penetration_converged_row": None if pen is None else pen["key"],
        "non_penetration": sorted({(r.get("scenario") or {}).get("non_penetration") or "?"
                                   for r in rows}),
        "quality_settings": dict(QUALITY),
        "quality": quality_summary(rows),
        "total_solve_time_s": sum(r.get("solve_time_s") or 0.0 for r in rows),
        "total_build_time_s": total_build_time(rows),
        "thresholds": {"J1_m2": J1_TOL, "abs_J2": J2_TOL},
        "versions": versions(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "date": now(),
        **(meta or {}),
    })  # fmt: skip


def make_tables(rows: list[dict], out_dir: str | Path, *, meta: dict | None = None) -> dict:
    """Write ``<grasp>.md`` and ``<grasp>.csv`` per grasp and ``summary.json``; return the summary.

    ``meta``: extra facts for summary.json (e.g. the sweep's wall time and jobs).
    """
    import csv
    import io

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for grasp in _grasps(rows):
        atomic_write_text(out_dir / f"{grasp}.md", grasp_markdown(rows, grasp))
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(table_columns())
        w.writerows(table_lines(rows, grasp, for_csv=True))
        atomic_write_text(out_dir / f"{grasp}.csv", buf.getvalue())
    summary = sweep_summary(rows, meta)
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


# -- plot -----------------------------------------------------------------------------------


def _floor(v):
    """(value for a log axis, whether it was clipped): values <= 0 drawn at FLOOR."""
    if v is None or not math.isfinite(v):
        return None, False
    return (v, False) if v > 0 else (FLOOR, True)


def objectives_plot(rows: list[dict], path: str | Path) -> Path:
    """PNG: J1+J2 (and its J1, J2) and only J1 against n_z, per grasp, with the paper's values."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    grasps = _grasps(rows) or ["(no rows)"]
    fig, axes = plt.subplots(
        1, len(grasps), figsize=(max(7.0, 6.4 * len(grasps)), 6.4), squeeze=False, sharey=True
    )
    series = (  # (label, objective, field, paper index, colour, marker size)
        ("J1+J2", "j1+j2", "J", 0, "C0", 8),
        ("J1 of J1+J2", "j1+j2", "J1_m2", 1, "C1", 5),
        ("J2 of J1+J2", "j1+j2", "J2", 2, "C2", 5),
        ("only J1", "j1", "J1_m2", 3, "C3", 5),
    )
    any_clipped = False
    for ax, grasp in zip(axes[0], grasps, strict=True):
        lines, by = _grasp_rows(rows, grasp)
        paper = PAPER_TABLES.get(grasp, {})
        nz_all = sorted({k for k in lines if k != "full"} | set(paper))
        x_full = max(nz_all, default=15) + 1.5
        for _, obj, field, pidx, colour, ms in series:
            pts = []  # (x, y, clipped, converged)
            for line in lines:
                r = by.get((line, obj))
                if r is None or r.get("status") == "error":
                    continue
                y, clipped = _floor(r.get(field))
                if y is not None:
                    x = x_full if line == "full" else line
                    pts.append((x, y, clipped, bool(r.get("converged"))))
            syn = sorted(p for p in pts if p[0] != x_full)
            if syn:
                ax.plot([p[0] for p in syn], [p[1] for p in syn], "-", color=colour, lw=1.2)
            for x, y, clipped, ok in pts:
                ax.plot([x], [y], "v" if clipped else "o", ms=ms, color=colour,
                        mfc=colour if ok else "none")  # fmt: skip
                any_clipped |= clipped
            ppts = sorted((k, abs(v[pidx])) for k, v in paper.items() if v[pidx] is not None)
            if ppts:
                ax.plot([k for k, _ in ppts], [v if v > 0 else FLOOR for _, v in ppts], "--",
                        marker="s", ms=3, color=colour, alpha=0.5, lw=1)  # fmt: skip
        ax.axhline(J1_TOL, color="k", lw=0.8, ls=":")
        ax.axhline(J2_TOL, color="grey", lw=0.8, ls="-.")
        ax.set_yscale("log")
        ax.set_ylim(FLOOR / 10, 1e2)
        ticks, labels = list(nz_all), [str(k) for k in nz_all]
        if "full" in lines:
            ticks.append(x_full)
            labels.append("full")
        if ticks:
            ax.set_xticks(ticks, labels, fontsize=8)
        ax.set_xlabel("number of synergies n_z  (full = full joint model)")
        paper_name = PAPER_TABLE_NAMES.get(grasp)
        ax.set_title(grasp + (f" (paper's {paper_name})" if paper_name else ""))
        ax.grid(True, which="major", alpha=0.3)
    axes[0][0].set_ylabel("objective value (J1 [m^2], J2 [-])")
    handles, labels = [], []
    for label, _, _, _, colour, _ in series:
        handles += [Line2D([], [], color=colour, marker="o", lw=1.2),
                    Line2D([], [], color=colour, marker="s", ms=3, ls="--", alpha=0.5)]  # fmt: skip
        labels += [f"{label} (here)", f"|{label}| (paper)"]
    handles += [
        Line2D([], [], color="k", lw=0.8, ls=":"),
        Line2D([], [], color="grey", lw=0.8, ls="-."),
        Line2D([], [], ls="", marker="o", mfc="none", color="k"),
        Line2D([], [], ls="", marker="v", color="k"),
    ]
    labels += [
        f"J1 threshold {J1_TOL:g} m^2",
        f"|J2| threshold {J2_TOL:g}",
        "hollow marker: not converged",
        f"value <= 0, drawn at {FLOOR:g}",
    ]
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7.5, frameon=False)
    fig.text(
        0.5, 0.985,
        "Objectives against the number of synergies: here (solid, markers) and the paper's "
        "Tables 1-2\n(dashed; absolute values, as some of the paper's J2 and J1+J2 are negative)."
        f"\nValues <= 0 (here J2 ~ -1e-16 from roundoff) are clipped to {FLOOR:g} (triangles)"
        + ("." if any_clipped else "; none here."),
        ha="center", va="top", fontsize=8,
    )  # fmt: skip
    fig.tight_layout(rect=(0, 0.14, 1, 0.9))
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    os.replace(tmp, path)
    return path


__all__ = [
    "PAPER_TABLES",
    "QUALITY",
    "analyse_result",
    "object_normals",
    "make_tables",
    "objectives_plot",
    "paper_converged",
    "read_row",
    "row_stem",
    "run_sweep",
    "scenario_settings",
    "settings_hash",
    "sweep_summary",
]
