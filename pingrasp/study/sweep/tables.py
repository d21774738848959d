"""A sweep's tables and summary: per grasp ``<grasp>.md`` and ``<grasp>.csv``, and ``summary.json``.

The tables have the paper's layout (``n_z | J1+J2 | J1 | J2 | only J1``), then for each
objective the status, pingrasp's verdict, iterations, solve time [s], coal's contact gap
[m] and penetration [m], force closure, epsilon L1 and L-infinity [-] and the GWS volume
[N^6]; the full joint model is the last line.  A cell never is blank: a row that was not
run says "not run", a row that raised says "error".  Units: J1 [m^2], J2 [-] (J1 + J2 is
summed as in the paper).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ...analysis.grasp import QUALITY
from ...nlp.problem import J1_TOL, J2_TOL
from ...result import atomic_write_text
from ..provenance import code_digest, cpu_model, now, versions
from .jsonsafe import json_safe
from .paper import PAPER_TABLE_NAMES
from .rows import OBJECTIVES, SweepRow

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
    ("max pad angle [deg]", "pad_angle_max_deg"),
    ("simulated hold", "sim_success"),
)
OBJECTIVE_LABELS = {"j1+j2": "J1+J2", "j1": "only J1"}


def table_columns() -> list[str]:
    cols = list(J_COLUMNS)
    for obj in OBJECTIVES:
        cols += [f"{OBJECTIVE_LABELS[obj]}: {name}" for name, _ in DETAIL_FIELDS]
    return cols


def _sci(v) -> str:
    return f"{v:.2e}"


def _cell(row: SweepRow | None, field: str, for_csv: bool = False) -> str:
    """One table cell: the value, or a plain word when there is none (never blank)."""
    if row is None:
        return "not run"
    if row.status == "error" and field not in ("status", "converged"):
        return "error"
    v = getattr(row, field)
    if field == "status":
        if row.status == "error":
            msg = (row.error or "").splitlines()[0] if row.error else ""
            msg = msg.replace("|", "/")
            return f"error: {msg[:120]}" if msg else "error"
        return str(v)
    if field == "converged":
        return "yes" if v else "no"
    if v is None:
        return "n/a"
    if field in ("force_closure", "sim_success"):
        return "yes" if v else "no"
    if field == "iterations":
        return str(int(v))
    if for_csv:
        return repr(float(v))
    if field == "solve_time_s":
        return f"{v:.2f}"
    if field == "pad_angle_max_deg":
        return f"{v:.0f}"
    if field in ("contact_gap_m", "max_penetration_m", "epsilon_l1", "epsilon_linf",
                 "gws_volume_l1"):  # fmt: skip
        return "0" if v == 0 else _sci(v)
    return _sci(v)


def grasp_rows(rows: list[SweepRow], grasp: str) -> tuple[list, dict]:
    """The table's lines (n_z descending, then 'full') and the rows by (line, objective)."""
    by = {}
    for r in rows:
        if r.grasp != grasp:
            continue
        line = "full" if r.model == "full" else int(r.n_z)
        by[(line, r.objective)] = r
    nz = sorted({k for k, _ in by if k != "full"}, reverse=True)
    lines = nz + (["full"] if any(k == "full" for k, _ in by) else [])
    return lines, by


def table_lines(rows: list[SweepRow], grasp: str, for_csv: bool = False) -> list[list[str]]:
    """The cells of one grasp's table, one list per line, in :func:`table_columns` order."""
    lines, by = grasp_rows(rows, grasp)
    out = []
    for line in lines:
        both, only = by.get((line, "j1+j2")), by.get((line, "j1"))
        cells = [str(line), _cell(both, "J", for_csv), _cell(both, "J1_m2", for_csv),
                 _cell(both, "J2", for_csv), _cell(only, "J1_m2", for_csv)]  # fmt: skip
        for r in (both, only):
            cells += [_cell(r, f, for_csv) for _, f in DETAIL_FIELDS]
        out.append(cells)
    return out


def markdown_table(rows: list[SweepRow], grasp: str) -> str:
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
    "hand link (coal, independent of the NLP). Grasp analysis "
    "(pingrasp.analysis.grasp.analyse_result) "
    "of every row's final contacts: hard point contacts with Coulomb friction, force closure "
    "= the origin strictly inside the grasp wrench space, epsilon = Ferrari-Canny quality "
    "(radius of the largest origin-centred ball in the GWS per 1 N of total (L1) or "
    "per-contact (Linf) normal force; 0 without force closure), GWS volume of the L1 space "
    "(wrenches in N, torques divided by L); rows that did not converge are analysed as they "
    "ended. max pad angle = the largest angle of a contact's normal from its digit's pad "
    "(the hand spec's [pads]: 0 at the pulp's centre, 60 at a fingertip pad's edge, 180 on "
    "the back; pingrasp.analysis.pads). simulated hold = the MuJoCo physics check "
    "(pingrasp.sim, docs/simulation.md): the object held against 1 N pushes along +-x, "
    "+-y, +-z, moving < 2 cm and turning < 15 deg. 'full' = the full joint model (no "
    "synergies)."
)


def analysis_line(rows: list[SweepRow], grasp: str) -> str:
    """The grasp-analysis settings of a grasp's table (friction, cone edges, torque scaling)."""
    q = next(
        (r.quality for r in rows if r.grasp == grasp and (r.quality or {}).get("mu")
         is not None), None,
    )  # fmt: skip
    if q is None:
        return ""
    return (
        f"Grasp analysis: mu = {q['mu']:g}, {q['n_edges']} friction-cone edges, torques about "
        f"the object's centre divided by L = {q['char_length']:g} m ({q['char_length_name']}), "
        f"{q['normals']} normals."
    )


def restarts_line(rows: list[SweepRow], grasp: str) -> str:
    """Which rows of a grasp's table tried sampled starts, and which start each kept."""
    tried = [r for r in rows if r.grasp == grasp and r.restarts]
    if not tried:
        return ""

    def name(r: SweepRow) -> str:
        return ("full" if r.model == "full" else f"n_z = {r.n_z}") + (
            f" ({OBJECTIVE_LABELS[r.objective]})" if len({x.objective for x in rows}) > 1 else ""
        )

    kept = [f"{name(r)} from start {r.start} ({len(r.restarts)} tried, row "
            f"{r.row_time_s:.1f} s)" for r in tried if r.start is not None]  # fmt: skip
    lost = [f"{name(r)} ({len(r.restarts)})" for r in tried if r.start is None]
    out = ("Restarts: a row that did not converge from the scenario's start was solved "
           "from sampled starts (a plan's, seed 0; its iterations and solve time are the "
           "kept solve's, its row time includes every start).")  # fmt: skip
    if kept:
        out += " Converged from a sampled start: " + "; ".join(kept) + "."
    if lost:
        out += " No start converged: " + ", ".join(lost) + " (starts tried)."
    return out


def grasp_markdown(rows: list[SweepRow], grasp: str, heading: str = "#") -> str:
    paper = PAPER_TABLE_NAMES.get(grasp)
    title = f"{heading} {grasp}" + (f" (paper's {paper})" if paper else "")
    line = analysis_line(rows, grasp)
    line = f"{line}\n\n" if line else ""
    again = restarts_line(rows, grasp)
    again = f"\n\n{again}" if again else ""
    return f"{title}\n\n{line}{markdown_table(rows, grasp)}{again}\n\n{TABLE_NOTE}\n"


def grasps_of(rows: list[SweepRow]) -> list[str]:
    seen = []
    for r in rows:
        if r.grasp not in seen:
            seen.append(r.grasp)
    return seen


def quality_summary(rows: list[SweepRow]) -> dict:
    """Per grasp and objective: force-closure counts and epsilon ranges (all / converged rows)."""
    out: dict = {}
    for g in grasps_of(rows):
        for o in OBJECTIVES:
            sel = [r for r in rows if r.grasp == g and r.objective == o
                   and r.force_closure is not None]  # fmt: skip
            if not sel:
                continue
            conv = [r for r in sel if r.converged]
            entry = {
                "rows": len(sel),
                "force_closure": sum(bool(r.force_closure) for r in sel),
                "converged": len(conv),
                "force_closure_converged": sum(bool(r.force_closure) for r in conv),
                "no_force_closure_converged": sorted(r.key for r in conv
                                                     if not r.force_closure),
            }  # fmt: skip
            for f in ("epsilon_l1", "epsilon_linf", "gws_volume_l1"):
                vals = [getattr(r, f) for r in conv if r.force_closure]
                vals = [v for v in vals if v is not None]
                entry[f"{f}_range_converged_fc"] = [min(vals), max(vals)] if vals else None
            out[f"{g}/{o}"] = entry
    return out


def total_build_time(rows: list[SweepRow]) -> float:
    """Seconds of NLP builds: each row carries its structure's build time, counted once per
    process (rows of one grasp and model solved by one process share one build)."""
    builds = {}
    for r in rows:
        builds[(r.grasp, r.model, r.pid)] = r.build_time_s or 0.0
    return float(sum(builds.values()))


def row_counts(rows: list[SweepRow]) -> dict:
    """Per grasp, objective and model ("synergy" or "full"): rows, converged, errors."""
    counts: dict = {}
    for r in rows:
        c = counts.setdefault(r.grasp, {}).setdefault(r.objective, {})
        key = "full" if r.model == "full" else "synergy"
        entry = c.setdefault(key, {"converged": 0, "rows": 0, "errors": 0})
        entry["rows"] += 1
        entry["converged"] += bool(r.converged)
        entry["errors"] += r.status == "error"
    return counts


def sweep_summary(rows: list[SweepRow], meta: dict | None = None) -> dict:
    """Counts of converged rows per grasp/objective/model, times, versions, CPU, date."""
    counts = row_counts(rows)
    code = code_digest()
    ok = [r for r in rows if r.converged and r.contact_gap_m is not None]
    gap = max(ok, key=lambda r: r.contact_gap_m) if ok else None
    okp = [r for r in rows if r.converged and r.max_penetration_m is not None]
    pen = max(okp, key=lambda r: r.max_penetration_m) if okp else None
    return json_safe({
        "rows": len(rows),
        "converged": sum(bool(r.converged) for r in rows),
        "counts": counts,
        "not_converged": [
            {"row": r.key, "status": r.status, "J1_m2": r.J1_m2,
             "J2": r.J2, "error": r.error, "starts_tried": len(r.restarts)}
            for r in rows if not r.converged
        ],
        "converged_from_sampled_start": [
            {"row": r.key, "start": r.start, "starts_tried": len(r.restarts)}
            for r in rows if r.converged and r.start is not None
        ],
        "ipopt_not_successful": [
            {"row": r.key, "status": r.status, "converged": bool(r.converged)}
            for r in rows if r.status != "error" and not r.solver_success
        ],
        "penetration_over_1mm": {
            f"{g}/{o}": sorted(
                r.key for r in rows if r.grasp == g and r.objective == o
                and (r.max_penetration_m or 0.0) > 1e-3
            )
            for g in grasps_of(rows) for o in OBJECTIVES
        },
        "penetration_over_1e-4_m_converged": sorted(
            r.key for r in rows if r.converged
            and (r.max_penetration_m or 0.0) > 1e-4
        ),
        "rows_from_other_code": sum(r.code_sha256 != code for r in rows),
        "code_sha256": code,
        "max_contact_gap_converged_m": None if gap is None else gap.contact_gap_m,
        "max_contact_gap_converged_row": None if gap is None else gap.key,
        "max_penetration_converged_m": None if pen is None else pen.max_penetration_m,
        "max_penetration_converged_row": None if pen is None else pen.key,
        "non_penetration": sorted({(r.scenario or {}).get("non_penetration") or "?"
                                   for r in rows}),
        "quality_settings": dict(QUALITY),
        "quality": quality_summary(rows),
        "total_solve_time_s": sum(r.solve_time_s or 0.0 for r in rows),
        "total_build_time_s": total_build_time(rows),
        "thresholds": {"J1_m2": J1_TOL, "abs_J2": J2_TOL},
        "versions": versions(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "date": now(),
        **(meta or {}),
    })  # fmt: skip


def _written_by_make_tables(path: Path) -> bool:
    """Whether ``path`` looks like a table of :func:`make_tables` (so it may be removed)."""
    try:
        with open(path, encoding="utf-8") as fh:
            head = fh.read(4096)
    except (OSError, UnicodeDecodeError):
        return False
    if path.suffix == ".csv":
        return head.startswith(",".join(J_COLUMNS[:2]) + ",")
    return head.startswith("# ") and ("| " + " | ".join(J_COLUMNS[:2]) + " |") in head


def stale_tables(out_dir: str | Path, grasps: list[str]) -> list[Path]:
    """The tables in ``out_dir`` of grasps that an earlier summary there named and ``grasps``
    does not: left by an earlier, larger sweep (only files that look like its tables)."""
    out_dir = Path(out_dir)
    try:
        old = json.loads((out_dir / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    if not isinstance(old, dict):
        return []
    names = set(old.get("counts") or {}) | {Path(t).stem for t in old.get("tables") or []}
    out = []
    for g in sorted(names - set(grasps)):
        for ext in (".md", ".csv"):
            p = out_dir / f"{g}{ext}"
            if Path(p.name).stem == g and p.is_file() and _written_by_make_tables(p):
                out.append(p)
    return out


def make_tables(rows: list[SweepRow], out_dir: str | Path, *, meta: dict | None = None) -> dict:
    """Write ``<grasp>.md`` and ``<grasp>.csv`` per grasp and ``summary.json``; return the summary.

    ``meta``: extra facts for summary.json (e.g. the sweep's wall time and jobs).

    The tables of grasps that an earlier summary in ``out_dir`` had and these rows do
    not (a smaller sweep into the folder of a larger one) are removed, so that the
    folder's tables are the summary's: read beside it they would pass for results of
    this sweep.  Nothing is lost: they are made from row files, which stay (a sweep of
    those grasps resumes them and writes their tables again in seconds).
    summary.json lists its ``tables`` and the ``removed_stale_tables``.
    """
    import csv
    import io

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    grasps, written = grasps_of(rows), []
    for grasp in grasps:
        atomic_write_text(out_dir / f"{grasp}.md", grasp_markdown(rows, grasp))
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(table_columns())
        w.writerows(table_lines(rows, grasp, for_csv=True))
        atomic_write_text(out_dir / f"{grasp}.csv", buf.getvalue())
        written += [f"{grasp}.md", f"{grasp}.csv"]
    removed = []
    for p in stale_tables(out_dir, grasps):
        p.unlink(missing_ok=True)
        removed.append(p.name)
    summary = sweep_summary(rows, meta)
    summary.update(tables=written, removed_stale_tables=removed)
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


__all__ = ["grasp_markdown", "grasp_rows", "grasps_of", "make_tables", "markdown_table",
           "quality_summary", "row_counts", "stale_tables", "sweep_summary", "table_columns",
           "table_lines",
           "total_build_time"]  # fmt: skip
