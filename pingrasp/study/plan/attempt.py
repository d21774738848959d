"""One attempt of a plan: its task, its solve and checks, and its index row.

:func:`solve_attempt` draws the attempt's start (:mod:`.sampling`), places the wrist
along the start's approach (:func:`~pingrasp.study.approach.approach_wrist`), solves
the scenario's NLP from there (one NLP per worker: the
:class:`~pingrasp.study.solver.Solver`'s cache), verifies it as every solve is
(:func:`~pingrasp.study.solver.verified`: coal, and in hold mode the hold check),
analyses it (force closure, epsilon L1 at the sweep's settings: :func:`quality`;
pad angles), optionally simulates
it in MuJoCo (the sweep's :func:`~pingrasp.study.sweep.run.simulation_columns`),
saves the result as ``grasps/<id>.json/.npz`` (atomically) and returns its
:mod:`.index` row.  It never raises an Exception: an attempt that raised gets the
row :func:`failed_row` (status ``error``, retried by the next run).
"""

from __future__ import annotations

import dataclasses
import time
import traceback
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ...analysis.grasp import QUALITY, analyse_result
from ...analysis.pads import pad_angles
from ..scenario import Scenario
from ..solver import Solver, process_solver
from ..sweep.run import simulation_columns
from .index import grasp_stem
from .sampling import StartSpace, draw_pose, sample_start


@dataclass(frozen=True, eq=False)
class AttemptTask:
    """Attempt ``index`` of the plan in ``folder``: its scenario (the plan's mode and N),
    where its starts come from, the seed, whether it is simulated, its settings hash."""

    id: str
    index: int
    seed: int
    scenario: Scenario
    space: StartSpace
    folder: str
    simulate: bool
    hash: str


def start_columns(task: AttemptTask, posture=None) -> dict:
    """The row's identity and start columns (the posture when known)."""
    obj = task.scenario.make_object()
    _, u, roll, standoff = draw_pose(task.space, task.seed, task.index,
                                     obj.characteristic_length)  # fmt: skip
    return {"id": task.id, "index": task.index, "seed": task.seed, "approach_x": u[0],
            "approach_y": u[1], "approach_z": u[2], "roll_rad": roll, "standoff_m": standoff,
            "posture_rad": None if posture is None else list(posture),
            "settings_hash": task.hash}  # fmt: skip


def failed_row(task: AttemptTask, error: str) -> dict:
    """The row of an attempt that raised or whose process died: no numbers."""
    return {**start_columns(task), "status": "error", "converged": False, "error": error}


def solve_start(task: AttemptTask, solver: Solver):
    """(result, start): the attempt's grasp solved and verified from its start."""
    sc = task.scenario
    prob = solver.problem(sc)
    obj = sc.make_object()
    start = sample_start(task.space, task.seed, task.index, length=obj.characteristic_length,
                         hand=prob.hand, synergies=prob.synergies, n_z=sc.n_z)  # fmt: skip
    plan_info = {"id": task.id, "index": task.index, "seed": task.seed, **start.pose()}
    return solver.solve_from(sc, start, plan=plan_info), start


def quality(result):
    """(force closure and epsilon L1 at the sweep's :data:`QUALITY`, result): the hold
    check's own analysis when it ran at those settings (hold mode), else
    :func:`analyse_result` without the L-infinity hull (its cost is most of the
    analysis; the plan does not rank by it), stored in the result's ``quality``."""
    hold = result.info.get("hold_check")
    if hold and hold["mu"] == QUALITY["mu"] and hold["edges"] == QUALITY["edges"]:
        return {"force_closure": hold["force_closure"], "epsilon_l1": hold["epsilon_l1"]}, result
    q = analyse_result(result, mu=QUALITY["mu"], m=QUALITY["edges"], normals=QUALITY["normals"],
                       compute_linf=False)  # fmt: skip
    return {
        "force_closure": q["force_closure"],
        "epsilon_l1": q["epsilon_l1"],
    }, dataclasses.replace(result, quality=q)


def solve_attempt(task: AttemptTask, solver: Solver) -> dict:
    """The attempt solved, checked and saved: its index row (module docstring)."""
    t0 = time.perf_counter()
    try:
        result, start = solve_start(task, solver)
        columns, result = quality(result)
        pads = pad_angles(solver.hand(task.scenario), result.contact_links,
                          result.contact_coordinates)  # fmt: skip
        sim, result = simulation_columns(result) if task.simulate else ({}, result)
        result.save(grasp_stem(task.folder, task.id))
        v = result.verification
        return {
            **start_columns(task, start.posture), "status": result.status,
            "converged": bool(result.converged), "J1_m2": result.J1, "J2": result.J2,
            "max_penetration_m": v.get("max_penetration"),
            "contact_gap_m": v.get("max_contact_gap"),
            "force_closure": columns["force_closure"], "epsilon_l1": columns["epsilon_l1"],
            "pad_angle_max_deg": pads["max_deg"], "sim_success": sim.get("sim_success"),
            "time_s": time.perf_counter() - t0, "iterations": int(result.iterations),
            "contact_points_m": np.asarray(result.contact_points, float).ravel().tolist(),
            "wrist_pose": wrist_pose(result.q_final), "error": None,
        }  # fmt: skip
    except Exception as exc:  # noqa: BLE001 - an attempt's failure is recorded, never fatal
        row = failed_row(task, f"{type(exc).__name__}: {exc}")
        row["traceback"] = traceback.format_exc()
        return row


def wrist_pose(q: np.ndarray) -> list[float]:
    """The free-flyer wrist's pose (x y z qx qy qz qw) of a configuration q."""
    return pin.SE3ToXYZQUAT(pin.XYZQUATToSE3(np.asarray(q[:7], dtype=float))).tolist()


def attempt_in_worker(task: AttemptTask) -> dict:
    """A worker's attempt: one Solver (hence one NLP per structure) per process."""
    return solve_attempt(task, process_solver())


__all__ = ["AttemptTask", "attempt_in_worker", "failed_row", "solve_attempt", "start_columns",
           "wrist_pose"]  # fmt: skip
