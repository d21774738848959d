"""Run the sweep of the paper's Tables 1 and 2 twice and write docs/results/ and docs/results.md.

    python docs/make_results.py [--jobs K] [--synergies PATH] [--force] [--no-results]
                                [--sweeps paper non_penetration objects]

Sweeps (pingrasp/study/sweep/; one solver configuration for every row, every row
started from its scenario's initial posture by the same rule, docs/formulation.md,
"How a solve starts"):

* ``paper``: both grasps (prismatic, tripod) for n_z = 15 ... 1 and the full joint
  model, each with J1+J2 and with J1 only (64 rows), as the scenario files say:
  ``non_penetration = "off"``, the paper's problem;
* ``non_penetration``: the same 64 rows with ``overrides={"non_penetration": "final"}``
  (no hand link inside the object at the grasp);
* ``objects``: the box and capsule scenarios (scenarios/box.toml, capsule.toml;
  non_penetration = "final"), n_z = 15 and the full model, both objectives (8 rows);
* ``hold``: tripod, power (scenarios/power.toml: the cylinder with the palm), capsule and
  box with ``overrides={"grasp": "hold"}`` (pads, force closure by construction,
  non-interpenetration), n_z = 15 ... 1 and the full model, J1+J2 (64 rows); a row
  that does not converge from its scenario's start tries up to HOLD_RESTARTS = 16
  sampled starts (a plan's, seed 0: ``run_sweep(restarts=...)``), the first that
  converges kept (the table says which rows and which start).

Every row carries its grasp analysis (force closure, epsilon L1 / L-infinity, GWS
volume; mu = 0.5, 8 cone edges, torques divided by the object's characteristic
length), where its contacts lie on the digits' pads, and the MuJoCo physics check
(pingrasp.sim).  Per sweep, docs/results/<sweep>/ gets <grasp>.md/.csv, summary.json and
objectives.png.  The row files and the full results (JSON + NPZ) go to the
git-ignored out/results/<sweep>/ (rows/ and results/): rows already there with the
same settings are not solved again, so an interrupted run resumes; --force
re-solves.  From the saved results come the diagnosis of every row that does not
converge (active joint limits and increment bounds, where the contacts are) and the
figures docs/results/figure4_prismatic_nz15_j1.png (the paper's Figure 4 case,
constraints off and on) and docs/results/objects.png.  The generated text replaces
what lies between the ``<!-- BEGIN sweep tables -->`` / ``<!-- END sweep tables -->``
markers of docs/results.md; the prose around them is written by hand.

The synergy matrix: --synergies, else $PINGRASP_SYNERGIES, else
../shared/data/santello_synergies.csv beside the repository.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(REPO))
from pingrasp.nlp.problem import J1_TOL, J2_TOL  # noqa: E402
from pingrasp.result import GraspResult, atomic_write_text  # noqa: E402
from pingrasp.study.sweep import (  # noqa: E402
    PAPER_TABLE_NAMES,
    PAPER_TABLES,
    SweepRow,
    grasp_markdown,
    make_tables,
    objectives_plot,
    paper_converged,
    run_sweep,
)

OUT = DOCS / "results"
CACHE = REPO / "out" / "results"  # git-ignored: row files and full results
RESULTS_MD = DOCS / "results.md"
BEGIN, END = "<!-- BEGIN sweep tables -->", "<!-- END sweep tables -->"
DEFAULT_CSV = Path(__file__).resolve().parents[2] / "shared" / "data" / "santello_synergies.csv"
OBJ_LABEL = {"j1+j2": "J1+J2", "j1": "only J1"}
PAPER_GRASPS = ("prismatic", "tripod")
OBJECT_GRASPS = ("box", "capsule")
HOLD_GRASPS = ("tripod", "power", "capsule", "box")
#: sampled starts a hold row that does not converge from its scenario's start tries
HOLD_RESTARTS = 16
SWEEPS = {
    "paper": dict(
        grasps=PAPER_GRASPS,
        overrides={},
        title="without non-interpenetration (the paper's problem: the scenario files' "
        'non_penetration = "off")',
    ),
    "non_penetration": dict(
        grasps=PAPER_GRASPS,
        overrides={"non_penetration": "final"},
        title='with non-interpenetration at the final node (overrides non_penetration = "final")',
    ),
    "objects": dict(
        grasps=tuple(str(REPO / "scenarios" / f"{g}.toml") for g in OBJECT_GRASPS),
        overrides={},
        n_z_values=(15,),
        title='box and capsule (scenarios/box.toml, capsule.toml: non_penetration = "final")',
    ),
    "hold": dict(
        grasps=("tripod", *(str(REPO / "scenarios" / f"{g}.toml") for g in HOLD_GRASPS[1:])),
        overrides={"grasp": "hold"},
        objectives=("j1+j2",),
        restarts=HOLD_RESTARTS,
        title='grasps that hold (overrides grasp = "hold": contacts on the pads, force closure '
        "by construction, non-interpenetration at the final node): tripod, power (the "
        "prismatic grasp's cylinder with the palm, scenarios/power.toml), capsule, box",
    ),
}
HOLD_FIGURE = "hold.png"
FIGURE4 = "figure4_prismatic_nz15_j1.png"
OBJECTS_FIGURE = "objects.png"
HEADER = """# Results: the sweeps of the paper's Tables 1 and 2, with and without non-penetration

Generated by `python docs/make_results.py --jobs 2` (see `pingrasp/study/sweep/`); everything
between the markers below is rewritten by it, the rest is written by hand.
"""


def synergy_path(arg: str | None) -> Path:
    for cand in (arg, os.environ.get("PINGRASP_SYNERGIES"), DEFAULT_CSV):
        if cand:
            return Path(cand).expanduser().resolve()
    return DEFAULT_CSV  # pragma: no cover


def git_state() -> dict:
    def run(*args):
        try:
            return subprocess.run(
                ["git", *args], cwd=REPO, capture_output=True, text=True, timeout=10
            ).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    return {"commit": run("rev-parse", "HEAD") or None, "dirty": bool(run("status", "--porcelain"))}


def _yn(v) -> str:
    return "no value" if v is None else ("yes" if v else "no")


def _sci(v) -> str:
    return "-" if v is None else f"{v:.2e}"


def _here(row: SweepRow | None) -> str:
    if row is None:
        return "not run"
    if row.status == "error":
        return "error"
    if row.converged:
        return "yes"
    return f"no ({row.status}, J1 {_sci(row.J1_m2)})"


def _by(rows: list[SweepRow], grasp: str) -> dict:
    return {(r.n_z, r.objective): r for r in rows if r.grasp == grasp}


def _count(rows, grasp, obj, model="synergy") -> tuple[int, int]:
    sel = [r for r in rows if r.grasp == grasp and r.objective == obj and r.model == model]
    return sum(bool(r.converged) for r in sel), len(sel)


# -- the comparison with the paper ---------------------------------------------------------


def comparison(runs: dict[str, list[SweepRow]], grasp: str) -> str:
    """Row by row: the paper's value judged by pingrasp's thresholds, and both sweeps here."""
    off, on = _by(runs["paper"], grasp), _by(runs.get("non_penetration", []), grasp)
    paper = PAPER_TABLES.get(grasp, {})
    nz = sorted({k for k, _ in off if k is not None} | set(paper), reverse=True)
    head = (
        "| n_z | J1+J2: paper J1 [m^2] | paper J2 [-] | paper within thresholds | "
        "here, constraints off | here, constraints on | only J1: paper J1 [m^2] | "
        "paper within threshold | here, constraints off | here, constraints on |"
    )
    lines = [head, "|" + "|".join("---" for _ in range(10)) + "|"]
    for k in nz + [None]:
        p = paper.get(k, (None, None, None, None))
        if k is None and (None, "j1+j2") not in off:
            continue
        words = "(no paper value)" if k is None else "no value"
        pc_both = paper_converged(grasp, k, "j1+j2") if k is not None else None
        pc_only = paper_converged(grasp, k, "j1") if k is not None else None
        cells = [
            "full" if k is None else str(k),
            _sci(p[1]) if p[1] is not None else words,
            _sci(p[2]),
            _yn(pc_both) if k is not None else "-",
            _here(off.get((k, "j1+j2"))),
            _here(on.get((k, "j1+j2"))) if on else "not run",
            _sci(p[3]) if p[3] is not None else words,
            _yn(pc_only) if k is not None else "-",
            _here(off.get((k, "j1"))),
            _here(on.get((k, "j1"))) if on else "not run",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    words = []
    for obj, label in (("j1+j2", "J1+J2"), ("j1", "only J1")):
        n_paper = sum(1 for k in paper if paper_converged(grasp, k, obj))
        n_value = sum(1 for k in paper if paper_converged(grasp, k, obj) is not None)
        agree = [
            bool(off[(k, obj)].converged) == paper_converged(grasp, k, obj)
            for k in paper
            if paper_converged(grasp, k, obj) is not None and (k, obj) in off
        ]
        text = (
            f"{label}: the paper has a value for {n_value} of {len(paper)} n_z, {n_paper} of "
            f"them within pingrasp's thresholds; here {_count(runs['paper'], grasp, obj)[0]} "
            f"of {_count(runs['paper'], grasp, obj)[1]} synergy rows converge without the "
            "constraints"
        )
        if on:
            c, n = _count(runs["non_penetration"], grasp, obj)
            text += f" and {c} of {n} with them"
        text += (
            f"; without the constraints the verdicts agree with the paper's on {sum(agree)} of "
            f"the {len(agree)} n_z that both have."
        )
        words.append(text)
    name = PAPER_TABLE_NAMES.get(grasp, "the paper")
    return (
        f"### {grasp}: here vs the paper's {name}\n\n" + "\n".join(lines) + "\n\n"
        + "\n".join(f"- {w}" for w in words) + "\n"
    )  # fmt: skip


# -- what the constraints change -------------------------------------------------------------


def _stats(rows: list[SweepRow], grasp: str, obj: str) -> dict:
    sel = [r for r in rows if r.grasp == grasp and r.objective == obj]
    ok = [r for r in sel if r.converged]
    its = [r.iterations for r in sel if r.iterations is not None]
    fc = [r for r in ok if r.force_closure]
    eps = [r.epsilon_l1 for r in fc if r.epsilon_l1 is not None]
    epsi = [r.epsilon_linf for r in fc if r.epsilon_linf is not None]
    return {
        "converged": f"{len(ok)}/{len(sel)}",
        "iterations": f"{int(np.median(its))}" if its else "-",
        "time": sum(r.solve_time_s or 0.0 for r in sel),
        "pen": max((r.max_penetration_m or 0.0 for r in ok), default=None),
        "gap": max((r.contact_gap_m or 0.0 for r in ok), default=None),
        "fc": f"{len(fc)}/{len(ok)}",
        "eps": f"{min(eps):.3g} ... {max(eps):.3g}" if eps else "-",
        "epsi": f"{min(epsi):.3g} ... {max(epsi):.3g}" if epsi else "-",
    }


def changes_table(runs: dict[str, list[SweepRow]]) -> str:
    off, on = runs["paper"], runs.get("non_penetration")
    if not on:
        return ""
    head = (
        "| grasp | objective | constraints | converged (of 16) | median iterations | "
        "total solve time [s] | max penetration, converged rows [m] | max coal contact gap, "
        "converged rows [m] | force closure (of converged) | epsilon L1, force-closure rows | "
        "epsilon Linf, force-closure rows |"
    )
    lines = [head, "|" + "|".join("---" for _ in range(11)) + "|"]
    for g in PAPER_GRASPS:
        for obj in ("j1+j2", "j1"):
            for label, rows in (("off", off), ("on", on)):
                s = _stats(rows, g, obj)
                lines.append(
                    f"| {g} | {OBJ_LABEL[obj]} | {label} | {s['converged']} | {s['iterations']} | "
                    f"{s['time']:.1f} | {_sci(s['pen'])} | {_sci(s['gap'])} | {s['fc']} | "
                    f"{s['eps']} | {s['epsi']} |"
                )
    return "\n".join(lines) + "\n"


def _median(values) -> str:
    values = [v for v in values if v is not None]
    return f"{np.median(values):.3g}" if values else "-"


def modes_table(runs: dict[str, list[SweepRow]]) -> str:
    """The three modes side by side: per grasp, the J1+J2 rows of each sweep."""
    head = (
        "| grasp | mode (sweep) | J1+J2 rows converged | of them: force closure | median "
        "epsilon L1 (force closure) | median max pad angle [deg] | contacts all in their pads "
        "| simulated hold | penetration > 1e-4 m |"
    )
    lines = [head, "|" + "|".join("---" for _ in range(9)) + "|"]
    plan = [("tripod", ("paper", "non_penetration", "objects", "hold")),
            ("prismatic", ("paper", "non_penetration")), ("power", ("hold",)),
            ("capsule", ("objects", "hold")), ("box", ("objects", "hold"))]  # fmt: skip
    for grasp, modes in plan:
        for mode in modes:
            sel = [r for r in runs.get(mode, []) if r.grasp == grasp and r.objective == "j1+j2"]
            if not sel:
                continue
            ok = [r for r in sel if r.converged]
            fc = [r for r in ok if r.force_closure]
            inside = [r for r in ok if (r.pads or {}).get("inside")]
            sim = [r for r in ok if r.sim_success]
            pen = [r for r in ok if (r.max_penetration_m or 0.0) > 1e-4]
            lines.append(
                f"| {grasp} | {mode} | {len(ok)}/{len(sel)} | {len(fc)}/{len(ok)} | "
                f"{_median(r.epsilon_l1 for r in fc)} | "
                f"{_median(r.pad_angle_max_deg for r in ok)} | {len(inside)}/{len(ok)} | "
                f"{len(sim)}/{len(ok)} | {len(pen)}/{len(ok)} |"
            )
    return "\n".join(lines) + "\n"


# -- why a row fails -----------------------------------------------------------------------------


def diagnose(result: GraspResult, hand) -> dict:
    """Facts about a result: open contacts, active joint limits and bounds, digit ends."""
    import casadi as ca

    from pingrasp.model.objects import make_object
    from pingrasp.nlp.problem import ReachBounds

    obj = make_object(result.object)
    P = ca.DM(obj.params())
    facts: dict = {}
    gaps = {}
    for c, x in zip(result.contacts, np.asarray(result.contact_points), strict=True):
        g = float(np.linalg.norm(np.array(obj.residual(ca.DM(x), P)).ravel()))
        gaps[c] = -g if obj.contains(x) else g
    facts["contact_distance_m"] = gaps
    facts["joint_limits"] = [f"{name} {side}" for name, side, _ in
                             hand.joints_at_limits(result.q_final)]  # fmt: skip
    ends = []
    for c, xi in zip(result.contacts, np.asarray(result.contact_coordinates), strict=True):
        s = hand.surface(c)
        if s.kind != "cylinder":
            continue
        T = np.asarray(s.placement)
        tip = 1.0 if float(T[:3, 2] @ T[:3, 3]) >= 0 else -1.0  # +b runs away from the joint
        if abs(xi[1]) >= s.half_length - 1e-6:
            ends.append(f"{c} ({'tip' if xi[1] * tip > 0 else 'proximal'} end)")
    facts["contact_on_segment_end"] = ends
    b = ReachBounds(**(result.info or {}).get("bounds", {}))
    N = result.nodes
    w = np.abs(np.asarray(result.wrist_increments))
    step = np.r_[np.full(3, b.translation / N), np.full(3, b.rotation / N)]
    facts["wrist_bounds_active"] = int((w >= step * (1 - 1e-6)).sum())
    if result.synergy_amplitudes is not None:
        a, lim = np.abs(np.asarray(result.synergy_amplitudes)), b.synergy / N
    else:
        a, lim = np.abs(np.asarray(result.joint_increments)), b.joint / N
    facts["amplitude_bounds_active"] = int((a >= lim * (1 - 1e-6)).sum())
    v = result.verification or {}
    facts["penetrating_links"] = v.get("penetrating_links", [])
    contact = set(result.contact_links)
    others = {k: d for k, d in (v.get("link_distances") or {}).items() if k not in contact}
    facts["nearest_links"] = sorted(others.items(), key=lambda kv: kv[1])[:3]
    facts["stages"] = [
        f"{st.get('status')} (J1 {_sci(st.get('J1_m2'))})" for st in result.info.get("stages", [])
    ]
    return facts


def diagnosis_text(row: SweepRow, facts: dict | None, unconstrained: SweepRow | None = None) -> str:
    head = (
        f"`{row.key}`: {row.status}, {row.iterations} iterations, "
        f"J1 = {_sci(row.J1_m2)} m^2, J2 = {_sci(row.J2)}"
    )
    if row.status == "error":
        return f"{head}; error: {row.error}"
    if facts is None:
        return head + " (no saved result to examine)"
    parts = []
    dist = ", ".join(f"{c} {v * 1e3:+.3f} mm" for c, v in facts["contact_distance_m"].items())
    parts.append(f"contact distances to the surface {dist}")
    parts.append(
        "joint limits active at the grasp: "
        + (", ".join(facts["joint_limits"]) if facts["joint_limits"] else "none")
    )
    if facts["contact_on_segment_end"]:
        parts.append(
            "contact on the distal segment's end: " + ", ".join(facts["contact_on_segment_end"])
        )
    parts.append(
        f"increment bounds active: {facts['wrist_bounds_active']} wrist, "
        f"{facts['amplitude_bounds_active']} synergy/joint (over all nodes)"
    )
    if facts["stages"]:
        parts.append("first stage (without the planes): " + "; ".join(facts["stages"]))
    if facts["nearest_links"]:
        near = ", ".join(f"{k} {d * 1e3:+.2f} mm" for k, d in facts["nearest_links"])
        parts.append(f"nearest other links: {near}")
    if facts["penetrating_links"]:
        parts.append("penetrating links: " + ", ".join(facts["penetrating_links"]))
    if unconstrained is not None:
        links = ", ".join((unconstrained.verification or {}).get("penetrating_links", []))
        parts.append(
            f"without the constraints (sweep `paper`) this row is "
            f"{'converged' if unconstrained.converged else 'not converged'}, penetrating "
            f"{(unconstrained.max_penetration_m or 0) * 1e3:.1f} mm ({links or 'no link'})"
        )
    return head + "; " + "; ".join(parts)


def rows_span(rows: list[SweepRow]) -> float | None:
    """Wall time of the solves behind the rows [s]: first start to last finish.

    From the rows' own records (``finished`` and ``row_time_s``), so it stays right when
    a later run resumes every row instead of solving it.
    """
    import datetime as dt

    starts, ends = [], []
    for r in rows:
        if not r.finished or r.row_time_s is None:
            continue
        end = dt.datetime.fromisoformat(r.finished).timestamp()
        starts.append(end - r.row_time_s)
        ends.append(end)
    return max(ends) - min(starts) if ends else None


def _result_of(name: str, key: str) -> GraspResult | None:
    stem = CACHE / name / "results" / key
    try:
        return GraspResult.load(stem)
    except Exception:  # noqa: BLE001 - a missing or unreadable result: no diagnosis
        return None


def failures(name: str, rows: list[SweepRow], hand, unconstrained: list | None = None) -> list[str]:
    """A diagnosis of every row that does not converge (with the same row without the planes)."""
    other = {r.key: r for r in unconstrained or []}
    out = []
    for r in rows:
        if r.converged:
            continue
        res = _result_of(name, r.key)
        facts = None if res is None else diagnose(res, hand)
        out.append(diagnosis_text(r, facts, other.get(r.key)))
    return out


# -- figures ---------------------------------------------------------------------------------


def figures(runs: dict[str, list[SweepRow]]) -> list[str]:
    """The Figure 4 case (constraints off and on) and the box/capsule grasps; returns notes."""
    from pingrasp.viz.figures import grasp_figure

    notes = []
    key = "prismatic__synergy__nz15__j1"
    pair = [_result_of(n, key) for n in ("paper", "non_penetration") if n in runs]
    if len(pair) == 2 and all(pair):
        grasp_figure(pair, OUT / FIGURE4)
        notes.append(FIGURE4)
    keys = [f"{g}__synergy__nz15__j1+j2" for g in OBJECT_GRASPS]
    keys += [f"{g}__full__nzfull__j1+j2" for g in OBJECT_GRASPS]
    objs = [_result_of("objects", k) for k in keys] if "objects" in runs else []
    if objs and all(objs):
        grasp_figure(objs, OUT / OBJECTS_FIGURE)
        notes.append(OBJECTS_FIGURE)
    held = [_result_of("hold", f"{g}__full__nzfull__j1+j2") for g in HOLD_GRASPS]
    held += [_result_of("hold", "tripod__synergy__nz15__j1+j2")]
    held = [r for r in held if r is not None and r.converged] if "hold" in runs else []
    if held:
        grasp_figure(held, OUT / HOLD_FIGURE)
        notes.append(HOLD_FIGURE)
    return notes


# -- the generated section --------------------------------------------------------------------


def sweep_header(name: str, rows: list[SweepRow], summary: dict) -> str:
    v = summary["versions"]
    q = summary["quality_settings"]
    return (
        f"Sweep `{name}`, {SWEEPS[name]['title']}: {summary['rows']} rows, "
        f"{summary['converged']} converged (J1 <= {J1_TOL:g} m^2 and, for J1+J2, "
        f"|J2| <= {J2_TOL:g}, every constraint to 1e-8). Wall time "
        f"{summary.get('wall_time_s') or float('nan'):.0f} s (first start to last finish of "
        f"the rows' solves) with {summary.get('jobs', '?')} worker(s) (solves "
        f"{summary['total_solve_time_s']:.1f} s, NLP builds "
        f"{summary['total_build_time_s']:.1f} s), on {summary['cpu']} ({summary['cpu_count']} "
        f"CPUs), {summary['date']}; pingrasp {v['pingrasp']}, casadi {v['casadi']}, pinocchio "
        f"{v['pinocchio']}, coal {v['coal']}. Over converged rows: largest coal contact gap "
        f"{_sci(summary['max_contact_gap_converged_m'])} m "
        f"({summary['max_contact_gap_converged_row']}), deepest penetration "
        f"{_sci(summary['max_penetration_converged_m'])} m "
        f"({summary['max_penetration_converged_row']}). Grasp analysis: mu = {q['mu']:g}, "
        f"{q['edges']} cone edges, {q['normals']} normals. Rows solved by other pingrasp code "
        f"than the tree's: {summary['rows_from_other_code']}. Files: `docs/results/{name}/` "
        f"(`<grasp>.md/.csv`, `summary.json`, `objectives.png`).\n"
    )


def results_section(runs: dict, summaries: dict, diag: dict, notes: list[str]) -> str:
    parts = [
        "One solver configuration for every row of every sweep, no tuning per row; every "
        "row starts from its scenario's initial posture by the same rule, independently of "
        "the other rows (`GraspProblem.solve`: the 1-node grasp first, from no motion, then "
        "the N = 10 problem from it spread over the nodes; with the constraints on, the "
        "1-node grasp is itself solved without the planes first, then with them; "
        "docs/formulation.md, 'How a solve starts'); a hold row that does not converge from "
        f"there is solved again from up to {HOLD_RESTARTS} sampled starts, the same for "
        "every row, and keeps the first that converges (its table says which). Iterations "
        "and solve times are summed over the stages. Row files and full results of the "
        "last run are in the git-ignored `out/results/<sweep>/`.\n"
    ]
    if "paper" in runs:
        parts += ["## Comparison with the paper, row by row\n"]
        parts += [comparison(runs, g) for g in PAPER_GRASPS]
    if "non_penetration" in runs and "paper" in runs:
        parts += ["## The constraints off and on, per grasp and objective\n", changes_table(runs)]
        if FIGURE4 in notes:
            parts += [
                "The paper's Figure 4 case, prismatic grasp with n_z = 15 and J1 only: "
                "constraints off (top) and on (bottom).\n",
                f"![Figure 4 case, constraints off and on](results/{FIGURE4})\n",
            ]
    if "hold" in runs:
        parts += [
            "## The three modes side by side: touch (the paper's), non-interpenetration, hold\n",
            "Per grasp and sweep, the J1+J2 rows (n_z = 15 ... 1 and the full model; the "
            "`objects` sweep: n_z = 15 and the full model). Pads: the hand spec's `[pads]` "
            "(fingertips 60 deg, the palm's face); only the hold mode asks for them. "
            "Simulated hold: `pingrasp.sim` (docs/simulation.md) on every converged row.\n",
            modes_table(runs),
        ]
        if HOLD_FIGURE in notes:
            parts += [
                "Hold grasps (the full model of each grasp, and the tripod with n_z = 15, "
                "where they converged):\n",
                f"![hold grasps](results/{HOLD_FIGURE})\n",
            ]
    for name in ("paper", "non_penetration", "objects", "hold"):
        if name not in runs:
            continue
        rows, summary = runs[name], summaries[name]
        parts += [
            f"## Sweep `{name}`: {SWEEPS[name]['title']}\n",
            sweep_header(name, rows, summary),
        ]
        parts.append(f"![objectives against n_z](results/{name}/objectives.png)\n")
        for grasp in dict.fromkeys(r.grasp for r in rows):
            parts.append(grasp_markdown(rows, grasp, heading="###"))
        parts.append(f"### `{name}`: rows that do not converge\n")
        parts.append("\n".join(f"- {t}" for t in diag[name]) + "\n" if diag[name] else "None.\n")
        pen = summary["penetration_over_1mm"]
        n_of = {k: sum(1 for r in rows if r.grasp + "/" + r.objective == k) for k in pen}
        parts.append(
            "Rows penetrating by more than 1 mm (coal, every hand link against the object): "
            + "; ".join(f"{k.replace('/', ', ')} {len(v)} of {n_of[k]}" for k, v in pen.items())
            + ".\n"
        )
    if OBJECTS_FIGURE in notes:
        parts += [
            "Box and capsule (rows: box n_z = 15, capsule n_z = 15, box full model, capsule "
            "full model; J1+J2, constraints on):\n",
            f"![box and capsule grasps](results/{OBJECTS_FIGURE})\n",
        ]
    parts.append(
        "Paper values are transcribed in `pingrasp/study/sweep/paper.py` (PAPER_TABLES) as "
        "printed; "
        "'within thresholds' applies pingrasp's thresholds to them (the paper itself calls "
        "its values of order 1e-12 acceptable and leaves Table 1's J1+J2 rows for n_z = 2, 1 "
        "empty: no solution).\n"
    )
    return "\n".join(parts).rstrip() + "\n"


def write_results_md(section: str) -> None:
    text = RESULTS_MD.read_text() if RESULTS_MD.is_file() else HEADER + f"\n{BEGIN}\n{END}\n"
    if BEGIN not in text or END not in text:
        text = text.rstrip() + f"\n\n{BEGIN}\n{END}\n"
    pattern = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END), re.S)
    text = pattern.sub(lambda _: f"{BEGIN}\n{section}{END}", text, count=1)
    atomic_write_text(RESULTS_MD, text)


def sweep(name: str, out_dir: Path, synergy_file: Path, *, jobs: int = 2, **options):
    """Run sweep ``name`` of :data:`SWEEPS` as this script defines it (its grasps, n_z values,
    objectives, overrides and restarts) into ``out_dir``: the one definition that this
    script, docs/make_simulation.py and tests/test_committed_results.py run.
    ``options``: further :func:`run_sweep` keywords (``progress``, ``save_results``,
    ``force``, or ``n_z_values``, ``grasps`` and ``include_full`` for a subset)."""
    cfg = SWEEPS[name]
    keys = dict(grasps=cfg["grasps"], n_z_values=cfg.get("n_z_values", range(15, 0, -1)),
                objectives=cfg.get("objectives", ("j1+j2", "j1")), overrides=cfg["overrides"],
                restarts=cfg.get("restarts", 0))  # fmt: skip
    keys.update(options)
    grasps = keys.pop("grasps")
    return run_sweep(grasps, out_dir, synergy_file=synergy_file, jobs=jobs, **keys)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--synergies", help="the synergy matrix (default: see above)")
    ap.add_argument("--force", action="store_true", help="re-solve rows already done")
    ap.add_argument("--no-results", action="store_true", help="do not save the full results")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--sweeps", nargs="+", choices=list(SWEEPS), default=list(SWEEPS))
    args = ap.parse_args(argv)
    csv = synergy_path(args.synergies)
    if not csv.is_file():
        print(f"synergy matrix not found: {csv} (give --synergies or $PINGRASP_SYNERGIES)",
              file=sys.stderr)  # fmt: skip
        return 2
    from pingrasp.model.hand import Hand

    runs, summaries, diag = {}, {}, {}
    hand = Hand("hand")
    command = "python docs/make_results.py " + " ".join(sys.argv[1:] if argv is None else argv)
    for name in args.sweeps:
        cfg = SWEEPS[name]
        t0 = time.perf_counter()
        rows = sweep(name, CACHE / name, csv, jobs=args.jobs, progress=not args.no_progress,
                     save_results=not args.no_results, force=args.force)  # fmt: skip
        wall = time.perf_counter() - t0
        solved = sum(not r.resumed for r in rows)
        meta = {"sweep": name, "overrides": cfg["overrides"], "wall_time_s": rows_span(rows),
                "wall_time_this_run_s": wall, "jobs": args.jobs, "rows_solved_this_run": solved,
                "git": git_state(), "command": command}  # fmt: skip
        summary = make_tables(rows, OUT / name, meta=meta)
        objectives_plot(rows, OUT / name / "objectives.png")
        runs[name], summaries[name] = rows, summary
        unconstrained = runs.get("paper") if name == "non_penetration" else None
        diag[name] = failures(name, rows, hand, unconstrained)
        print(f"{name}: {summary['converged']}/{summary['rows']} rows converged; {solved} solved "
              f"in {wall:.1f} s (solves {summary['total_solve_time_s']:.1f} s)")  # fmt: skip
        for key, c in summary["quality"].items():
            print(f"  {key:16s} converged {c['converged']}/{c['rows']}, force closure "
                  f"{c['force_closure_converged']}/{c['converged']}")  # fmt: skip
        if summary["rows_from_other_code"]:
            print(f"warning: {summary['rows_from_other_code']} rows were solved by other "
                  "pingrasp code than this tree's; --force re-solves them",
                  file=sys.stderr)  # fmt: skip
    notes = figures(runs)
    if set(SWEEPS) <= set(runs):
        write_results_md(results_section(runs, summaries, diag, notes))
        atomic_write_text(OUT / "failures.json", json.dumps(diag, indent=2) + "\n")
    else:
        print("docs/results.md not rewritten (it needs every sweep)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
