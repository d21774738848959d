"""The synergy sweep behind the paper's Tables 1 and 2, its tables and its plot.

:func:`run_sweep` solves every grasp (default: the built-in ``prismatic`` and
``tripod`` scenarios) for every number of synergies ``n_z`` (15 ... 1) and both
objectives (``j1+j2`` and ``j1``), plus the full joint model of each grasp with
both objectives: 2 x (15 x 2 + 2) = 64 rows.

The parts, one module each:

* :mod:`.rows`: a task (:class:`SweepTask`) and its row (:class:`SweepRow`, one file
  ``out_dir/rows/<grasp>__<model>__nz<k|full>__<objective>.json`` per solve, written
  atomically); with ``save_results`` (default) the full
  :class:`~pingrasp.result.GraspResult` (its ``quality`` filled in) is saved as
  ``<results_dir>/<stem>.json/.npz`` (``results_dir`` defaults to ``out_dir/results``).
* :mod:`.settings`: what decides a row (:func:`scenario_settings`) and its hash
  (:func:`settings_hash`), by which an interrupted sweep resumes.
* :mod:`.run`: :func:`run_sweep`, resuming, the rows in
  :class:`~pingrasp.study.pool.ProcessPool` workers with crash isolation; Ctrl-C
  stops it within a second, keeping every finished row.
* :mod:`.lock`: one sweep per folder at a time (:func:`sweep_lock`; a second sweep
  into a busy folder raises :class:`SweepBusy`).
* :mod:`.tables`: ``<grasp>.md`` / ``<grasp>.csv`` in the paper's layout and
  ``summary.json`` (:func:`make_tables`; an earlier sweep's tables of other grasps
  are removed).
* :mod:`.plot`: the objectives against ``n_z`` with the paper's values
  (:func:`objectives_plot`).
* :mod:`.paper`: the paper's printed Tables 1 and 2 (:data:`PAPER_TABLES`).

Every row's result is analysed by :func:`pingrasp.analysis.grasp.analyse_result`
with one setting for the whole sweep (:data:`QUALITY`: Coulomb friction mu = 0.5,
friction cones linearised by 8 edges, torques about the object's centre divided by
its characteristic length L, the fingers' normals).  Rows that did not converge are
analysed too (their contact points need not lie on the object).

Units: J1 [m^2], J2 [-] (J1 + J2 is summed as in the paper), times [s], distances [m].
"""

from __future__ import annotations

from ...analysis.grasp import QUALITY, analyse_result, object_normals
from ..provenance import code_digest
from .lock import SweepBusy, sweep_lock
from .paper import PAPER_TABLE_NAMES, PAPER_TABLES, paper_converged
from .plot import objectives_plot
from .rows import (
    OBJECTIVES,
    ROW_FORMAT,
    SweepRow,
    SweepTask,
    parse_row_stem,
    read_row,
    row_stem,
    write_row,
)
from .run import run_sweep
from .settings import scenario_settings, settings_hash
from .tables import grasp_markdown, make_tables, stale_tables, sweep_summary, total_build_time

__all__ = [
    "OBJECTIVES",
    "PAPER_TABLES",
    "PAPER_TABLE_NAMES",
    "QUALITY",
    "ROW_FORMAT",
    "SweepBusy",
    "SweepRow",
    "SweepTask",
    "analyse_result",
    "code_digest",
    "grasp_markdown",
    "make_tables",
    "object_normals",
    "objectives_plot",
    "paper_converged",
    "read_row",
    "parse_row_stem",
    "row_stem",
    "run_sweep",
    "scenario_settings",
    "settings_hash",
    "stale_tables",
    "sweep_lock",
    "sweep_summary",
    "total_build_time",
    "write_row",
]
