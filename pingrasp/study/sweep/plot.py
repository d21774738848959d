"""The sweep's plot: the objectives against n_z per grasp, with the paper's values.

J1 [m^2] and J2 [-] on one log axis; values <= 0 (J2 ~ -1e-16 from roundoff, some of
the paper's printed values) are drawn at :data:`FLOOR`.
"""

from __future__ import annotations

import math
from pathlib import Path

from ...nlp.problem import J1_TOL, J2_TOL
from ...result import atomic_write
from .paper import PAPER_TABLE_NAMES, PAPER_TABLES
from .rows import SweepRow
from .tables import grasp_rows, grasps_of

FLOOR = 1e-30  # plot floor for values <= 0 (log scale)


def _floor(v):
    """(value for a log axis, whether it was clipped): values <= 0 drawn at FLOOR."""
    if v is None or not math.isfinite(v):
        return None, False
    return (v, False) if v > 0 else (FLOOR, True)


#: (label, objective, field, index in the paper's tuple, colour, marker size)
SERIES = (
    ("J1+J2", "j1+j2", "J", 0, "C0", 8),
    ("J1 of J1+J2", "j1+j2", "J1_m2", 1, "C1", 5),
    ("J2 of J1+J2", "j1+j2", "J2", 2, "C2", 5),
    ("only J1", "j1", "J1_m2", 3, "C3", 5),
)


def _points(lines, by, obj: str, field: str, x_full: float) -> list:
    """(x, y, clipped, converged) of one series: the rows that did not raise."""
    pts = []
    for line in lines:
        r = by.get((line, obj))
        if r is None or r.status == "error":
            continue
        y, clipped = _floor(getattr(r, field))
        if y is not None:
            x = x_full if line == "full" else line
            pts.append((x, y, clipped, bool(r.converged)))
    return pts


def _draw_series(ax, pts, paper: dict, pidx: int, colour: str, ms: int, x_full: float) -> bool:
    """One series here (solid, markers) and the paper's (dashed); whether a value was clipped."""
    any_clipped = False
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
    return any_clipped


def _draw_grasp(ax, rows: list[SweepRow], grasp: str) -> bool:
    """One grasp's axes; whether a value was clipped."""
    lines, by = grasp_rows(rows, grasp)
    paper = PAPER_TABLES.get(grasp, {})
    nz_all = sorted({k for k in lines if k != "full"} | set(paper))
    x_full = max(nz_all, default=15) + 1.5
    any_clipped = False
    for _, obj, field, pidx, colour, ms in SERIES:
        pts = _points(lines, by, obj, field, x_full)
        any_clipped |= _draw_series(ax, pts, paper, pidx, colour, ms, x_full)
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
    return any_clipped


def _legend(fig, any_clipped: bool) -> None:
    from matplotlib.lines import Line2D

    handles, labels = [], []
    for label, _, _, _, colour, _ in SERIES:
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


def objectives_plot(rows: list[SweepRow], path: str | Path) -> Path:
    """PNG: J1+J2 (and its J1, J2) and only J1 against n_z, per grasp, with the paper's values."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    grasps = grasps_of(rows) or ["(no rows)"]
    fig, axes = plt.subplots(
        1, len(grasps), figsize=(max(7.0, 6.4 * len(grasps)), 6.4), squeeze=False, sharey=True
    )
    any_clipped = False
    for ax, grasp in zip(axes[0], grasps, strict=True):
        any_clipped |= _draw_grasp(ax, rows, grasp)
    axes[0][0].set_ylabel("objective value (J1 [m^2], J2 [-])")
    _legend(fig, any_clipped)
    fig.tight_layout(rect=(0, 0.14, 1, 0.9))
    try:
        with atomic_write(path, binary=True) as fh:  # a unique temporary name: no race
            fig.savefig(fh, format="png", dpi=120)
    finally:
        plt.close(fig)
    return path


__all__ = ["FLOOR", "objectives_plot"]
