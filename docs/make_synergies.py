"""Compare the derived synergy bases with Santello's: docs/synergies.md and docs/synergies/.

    python docs/make_synergies.py [--derive] [--jobs K] [--santello CSV] [--no-sweep]
                                  [--santello-rows DIR] [--force]

1. ``--derive`` first re-derives the shipped bases, exactly as recorded in their
   sidecars: ``pingrasp synergies derive --hand urdf/<hand>.urdf --out
   urdf/<hand>.synergies.csv --seed <seed>`` for the human and the paradigmatic
   hand (the built-in family scenarios/derive/everyday.toml); without it the
   committed bases are used as they are.
2. Variance: the derived bases' variance per component (their sidecars), the
   paper's claim for Santello's (> 80 % in the first two PCs; the SynGrasp matrix
   carries no variances), and a common measure: the fraction of the derived
   grasp postures' variance (about their mean) that the first k components of
   each basis capture, Santello's mapped onto the hand by its spec's
   [synergy_map] and orthonormalised.
3. Principal angles between the derived and Santello's first-k subspaces,
   k = 1 ... 6 (scipy.linalg.subspace_angles), on the paradigmatic hand (where
   Santello's matrix applies exactly) and, for reference, the human hand.
4. The sweep of the paper's Tables 1 and 2 (pingrasp.study.sweep.run_sweep: prismatic
   and tripod, n_z = 15 ... 1, J1+J2 and only J1, on urdf/hand.urdf) with the
   derived basis and with Santello's, both run here with the same code (rows in
   docs/synergies/sweep-derived/ and sweep-santello/; an interrupted run resumes;
   ``--santello-rows DIR`` reads Santello rows made elsewhere, e.g.
   out/results/paper/rows (made by docs/make_results.py), instead).

Writes docs/synergies.md (all of it: the prose is generated with the numbers),
docs/synergies/variance.csv, capture.csv, angles.csv, sweep.csv and the plot
docs/synergies/synergies.png.  Santello's CSV: --santello, else
$PINGRASP_SYNERGIES, else ../shared/data/santello_synergies.csv.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(REPO))
from pingrasp.cli.main import main as pingrasp_main  # noqa: E402
from pingrasp.model.hand import Hand  # noqa: E402
from pingrasp.nlp.problem import J1_TOL, J2_TOL  # noqa: E402
from pingrasp.result import atomic_write_text  # noqa: E402
from pingrasp.study.sweep import SweepRow, read_row, run_sweep  # noqa: E402
from pingrasp.synergies import map_onto_hand, read_synergies  # noqa: E402

OUT = DOCS / "synergies"
MD = DOCS / "synergies.md"
HANDS = {"hand": "human hand (urdf/hand.urdf)", "paradigmatic": "paradigmatic hand"}
DEFAULT_SANTELLO = REPO.parent / "shared" / "data" / "santello_synergies.csv"
K_ANGLES = range(1, 7)
PAPER_CLAIM = 0.80  # Santello et al. 1998: > 80 % of the variance in the first two PCs


def santello_path(arg: str | None) -> Path:
    for cand in (arg, os.environ.get("PINGRASP_SYNERGIES"), DEFAULT_SANTELLO):
        if cand and Path(cand).expanduser().is_file():
            return Path(cand).expanduser().resolve()
    raise SystemExit(f"Santello's CSV not found (give --santello; looked at {DEFAULT_SANTELLO})")


def basis_file(hand: str) -> Path:
    return REPO / "urdf" / f"{hand}.synergies.csv"


def derive(hand: str, jobs: int) -> None:
    side = json.loads(basis_file(hand).with_suffix(".json").read_text())
    argv = ["synergies", "derive", "--hand", f"urdf/{hand}.urdf"]
    argv += ["--out", f"urdf/{hand}.synergies.csv", "--seed", str(side["seed"])]
    cwd = os.getcwd()
    os.chdir(REPO)  # the recorded command names the files relative to the repository
    try:
        if pingrasp_main([*argv, "--jobs", str(jobs)]) != 0:
            raise SystemExit(f"deriving the basis of {hand} failed")
    finally:
        os.chdir(cwd)


# -- the numbers --------------------------------------------------------------------------------


def orth(A: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the column space of A (SVD; drops null directions)."""
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    return U[:, s > 1e-10 * max(s[0], 1e-300)]


def captured(Xc: np.ndarray, A: np.ndarray) -> float:
    """Fraction of the variance of the centred postures Xc within span(A)."""
    Q = orth(A)
    return float(np.sum((Xc @ Q) ** 2) / np.sum(Xc**2))


def hand_numbers(name: str, santello) -> dict:
    from scipy.linalg import subspace_angles

    hand = Hand(name)
    path = basis_file(name)
    side = json.loads(path.with_suffix(".json").read_text())
    derived = read_synergies(path)
    D = map_onto_hand(derived, hand).S  # identity: rows are the hand's joints
    S = map_onto_hand(santello, hand).S  # through the spec's [synergy_map]
    X = np.array([g["posture_rad"] for g in side["grasps"] if g["converged"]])
    Xc = X - X.mean(axis=0)
    k_max = min(D.shape[1], S.shape[1])
    cap = [
        {"k": k, "derived": captured(Xc, D[:, :k]), "santello": captured(Xc, S[:, :k])}
        for k in range(1, k_max + 1)
    ]
    angles = []
    for k in K_ANGLES:
        a = np.degrees(np.sort(subspace_angles(D[:, :k], orth(S[:, :k]))))
        angles.append({"k": k, "angles_deg": a.tolist()})
    return {
        "name": name,
        "label": HANDS[name],
        "hand": hand,
        "side": side,
        "derived": derived,
        "santello": santello,
        "capture": cap,
        "angles": angles,
        "n_postures": len(X),
    }


def sweep_rows(args, santello: Path) -> dict[str, dict[str, SweepRow]]:
    """Rows by basis ('derived', 'santello') and row key."""
    out: dict[str, dict[str, SweepRow]] = {}
    common = dict(grasps=("prismatic", "tripod"), jobs=args.jobs, save_results=False)
    t0 = time.perf_counter()
    rows = run_sweep(
        out_dir=OUT / "sweep-derived",
        synergy_file=basis_file("hand"),
        force=args.force,
        **common,
    )
    print(f"sweep with the derived basis: {len(rows)} rows, {time.perf_counter() - t0:.0f} s")
    out["derived"] = {r.key: r for r in rows}
    if args.santello_rows:
        rows = [read_row(p) for p in sorted(Path(args.santello_rows).glob("*.json"))]
        out["santello"] = {r.key: r for r in rows if r is not None}
        print(f"Santello rows read from {args.santello_rows}: {len(out['santello'])}")
    else:
        t0 = time.perf_counter()
        rows = run_sweep(
            out_dir=OUT / "sweep-santello", synergy_file=santello, force=args.force, **common
        )
        print(f"sweep with Santello's basis: {len(rows)} rows, {time.perf_counter() - t0:.0f} s")
        out["santello"] = {r.key: r for r in rows}
    return out


# -- writing ----------------------------------------------------------------------------------


def _csv(rows: list[list]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def _pct(x: float) -> str:
    return f"{100 * x:.1f}"


def _sci(x) -> str:
    return "n/a" if x is None else f"{x:.2e}"


def variance_section(hands: list[dict]) -> tuple[str, str]:
    n = max(len(h["side"]["variance_rad2"]) for h in hands)
    head = "| k |" + "".join(
        f" {h['name']}: variance [rad^2] | explained [%] | cumulative [%] |" for h in hands
    )
    lines = [head, "|---|" + "---|---|---|" * len(hands)]
    table = [["k"] + [f"{h['name']}_{c}" for h in hands for c in ("variance_rad2", "explained",
                                                                     "cumulative")]]  # fmt: skip
    for k in range(n):
        cells, row = [], [k + 1]
        for h in hands:
            s = h["side"]
            if k < len(s["variance_rad2"]):
                v, e, c = s["variance_rad2"][k], s["explained"][k], s["cumulative"][k]
                cells += [f"{v:.3e}", _pct(e), _pct(c)]
                row += [repr(v), repr(e), repr(c)]
            else:
                cells += ["", "", ""]
                row += ["", "", ""]
        lines.append(f"| {k + 1} | " + " | ".join(cells) + " |")
        table.append(row)
    return "\n".join(lines), _csv(table)


def capture_section(hands: list[dict]) -> tuple[str, str]:
    n = max(len(h["capture"]) for h in hands)
    head = "| k |" + "".join(
        f" {h['name']}: derived [%] | {h['name']}: Santello [%] |" for h in hands
    )
    lines = [head, "|---|" + "---|---|" * len(hands)]
    table = [["k"] + [f"{h['name']}_{b}" for h in hands for b in ("derived", "santello")]]
    for k in range(n):
        cells, row = [], [k + 1]
        for h in hands:
            c = h["capture"][k] if k < len(h["capture"]) else None
            cells += ["", ""] if c is None else [_pct(c["derived"]), _pct(c["santello"])]
            row += ["", ""] if c is None else [repr(c["derived"]), repr(c["santello"])]
        lines.append(f"| {k + 1} | " + " | ".join(cells) + " |")
        table.append(row)
    return "\n".join(lines), _csv(table)


def angles_section(hands: list[dict]) -> tuple[str, str]:
    lines = ["| hand | k | principal angles [deg], smallest to largest |", "|---|---|---|"]
    table = [["hand", "k", "angles_deg"]]
    for h in hands:
        for a in h["angles"]:
            text = ", ".join(f"{x:.1f}" for x in a["angles_deg"])
            lines.append(f"| {h['name']} | {a['k']} | {text} |")
            table.append([h["name"], a["k"], " ".join(repr(x) for x in a["angles_deg"])])
    return "\n".join(lines), _csv(table)


def _ok(row: SweepRow | None) -> bool | None:
    if row is None or row.failed:
        return None
    return bool(row.converged)


def _mark(v: bool | None) -> str:
    return "not run" if v is None else ("yes" if v else "**no**")


def sweep_section(rows: dict[str, dict[str, SweepRow]]) -> tuple[str, str, dict]:
    from pingrasp.study.sweep import row_stem

    lines, table, summary = [], [], {}
    table.append(["grasp", "n_z", "objective", "basis", "converged", "status", "J1_m2", "J2"])
    for grasp in ("prismatic", "tripod"):
        lines += [
            f"#### {grasp}",
            "",
            "| n_z | J1+J2: derived | J1 [m^2] | J2 [-] | J1+J2: Santello | J1 [m^2] | J2 [-] "
            "| only J1: derived | J1 [m^2] | only J1: Santello | J1 [m^2] |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for nz in [*range(15, 0, -1), None]:
            model = "full" if nz is None else "synergy"
            cells = ["full" if nz is None else str(nz)]
            for obj in ("j1+j2", "j1"):
                for basis in ("derived", "santello"):
                    r = rows[basis].get(row_stem(grasp, model, nz, obj))
                    ok = _ok(r)
                    cells.append(_mark(ok))
                    cells.append(_sci(None if r is None else r.J1_m2))
                    if obj == "j1+j2":
                        cells.append(_sci(None if r is None else r.J2))
                    summary.setdefault((grasp, obj, basis), {})[nz] = ok
                    table.append([grasp, "full" if nz is None else nz, obj, basis,
                                  "" if ok is None else int(ok),
                                  "" if r is None else r.status,
                                  "" if r is None else r.J1_m2,
                                  "" if r is None else r.J2])  # fmt: skip
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines), _csv(table), summary


def _smallest_run(conv: dict) -> int | None:
    """The smallest n_z such that every n_z' >= it (up to 15) converged; None if 15 fails."""
    best = None
    for nz in range(15, 0, -1):
        if conv.get(nz):
            best = nz
        else:
            break
    return best


def sweep_verdict(summary: dict) -> str:
    out = []
    for grasp in ("prismatic", "tripod"):
        for obj in ("j1+j2", "j1"):
            d, s = (
                summary.get((grasp, obj, "derived"), {}),
                summary.get((grasp, obj, "santello"), {}),
            )
            dn, sn = _smallest_run(d), _smallest_run(s)
            fail_d = [nz for nz in range(15, 0, -1) if d.get(nz) is False]
            fail_s = [nz for nz in range(15, 0, -1) if s.get(nz) is False]
            label = "J1 + J2" if obj == "j1+j2" else "only J1"
            if dn is None or sn is None:
                cmp = "cannot be compared (n_z = 15 did not converge with one of the bases)"
            elif dn < sn:
                cmp = (
                    f"the derived basis closes the grasp with fewer synergies: every n_z from "
                    f"15 down to {dn} converges, Santello's down to {sn}"
                )
            elif dn > sn:
                cmp = (
                    f"the derived basis does **not** close it with as few synergies: every n_z "
                    f"from 15 down to {dn} converges, Santello's down to {sn}"
                )
            else:
                cmp = f"both bases converge for every n_z from 15 down to {dn}"
            extra = (
                f" (not converged: derived n_z = {fail_d or 'none'}; Santello n_z = "
                f"{fail_s or 'none'})"
            )
            out.append(f"- **{grasp}, {label}**: {cmp}{extra}.")
    return "\n".join(out)


def plot(hands: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
    colours = {"hand": "C0", "paradigmatic": "C1"}
    for h in hands:
        c = colours[h["name"]]
        cum = h["side"]["cumulative"]
        ax1.plot(range(1, len(cum) + 1), [100 * x for x in cum], "-o", ms=4, color=c,
                 label=f"derived basis, {h['name']} (its own PCA)")  # fmt: skip
        cap = h["capture"]
        ax1.plot([x["k"] for x in cap], [100 * x["santello"] for x in cap], "--s", ms=3,
                 color=c, alpha=0.7,
                 label=f"Santello's first k PCs on the derived postures, {h['name']}")  # fmt: skip
    ax1.axhline(100 * PAPER_CLAIM, color="k", lw=0.8, ls=":")
    ax1.plot([2], [100 * PAPER_CLAIM], "k^", ms=8,
             label="Santello et al. 1998: > 80 % in 2 PCs (their postures)")  # fmt: skip
    ax1.set_xlabel("number of components k")
    ax1.set_ylabel("cumulative variance of the derived postures [%]")
    ax1.set_ylim(0, 102)
    ax1.set_xticks(range(1, 17))
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=7, loc="lower right")
    ax1.set_title("variance explained")
    for h in hands:
        c = colours[h["name"]]
        ks = [a["k"] for a in h["angles"]]
        ax2.plot(ks, [a["angles_deg"][0] for a in h["angles"]], "-o", color=c, ms=4,
                 label=f"smallest, {h['name']}")  # fmt: skip
        ax2.plot(ks, [a["angles_deg"][-1] for a in h["angles"]], "--s", color=c, ms=4,
                 label=f"largest, {h['name']}")  # fmt: skip
        for a in h["angles"]:
            ax2.plot([a["k"]] * len(a["angles_deg"]), a["angles_deg"], ".", color=c, alpha=0.5)
    ax2.set_xlabel("subspace dimension k")
    ax2.set_ylabel("principal angle [deg]")
    ax2.set_ylim(0, 92)
    ax2.set_xticks(list(K_ANGLES))
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=7)
    ax2.set_title("principal angles: derived vs Santello's first k PCs (dots: all k angles)")
    fig.tight_layout()
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def _p(text: str) -> str:
    """A prose paragraph, wrapped (tables and lists are written as they are)."""
    return textwrap.fill(" ".join(text.split()), width=92, break_on_hyphens=False)


def write_md(hands, santello: Path, var_md, cap_md, ang_md, sweep_md, verdict) -> str:
    para = next(h for h in hands if h["name"] == "paradigmatic")
    human = next(h for h in hands if h["name"] == "hand")
    fam = human["side"]
    out = [
        "# Hand-specific synergies: the derived default bases and Santello's",
        _p(
            "Generated by `python docs/make_synergies.py` (do not edit by hand; `--derive` "
            "re-derives the bases first). Units: radians, variances in rad^2, J1 in m^2, J2 "
            "dimensionless."
        ),
        "## The data and where it comes from",
        _p(
            "The paper (§4) ends on a drawback of the SynGrasp/Santello matrix: it does not fit "
            "the hand model (no flexion at the ring and little CMC joints, a universal-joint "
            'thumb), and "a kinematically appropriate synergy matrix must be used". pingrasp '
            "therefore derives each hand's basis from that hand's own grasps "
            "(`pingrasp/study/derive.py`, `pingrasp synergies derive`) and ships it as the hand's "
            "default:"
        ),
        "\n".join(
            ["| hand | basis | provenance | command |", "|---|---|---|---|"]
            + [
                f"| {h['label']} | `urdf/{h['name']}.synergies.csv` | "
                f"`urdf/{h['name']}.synergies.json` | `{h['side']['command']}` |"
                for h in hands
            ]
        ),
        _p(
            'Each hand\'s spec names its basis (`[synergies] default = "hand.synergies.csv"`, '
            "relative to the spec); `load_synergies` falls back to it after an explicit path, "
            "the scenario's `synergy_file` and `$PINGRASP_SYNERGIES`, so `pingrasp solve "
            "tripod --synergies 5` runs without Santello's file. The rows are the hand's own "
            "joints, so `map_onto_hand` maps them one to one (no `[synergy_map]`). The CSV "
            "(joint, mean_rad, pc1 ... pcK) opens with comment lines saying how it was made; "
            "the JSON sidecar holds the command, seed, family hash, versions, code hash, the "
            "variance of every component and every grasp (object, outcome, final posture)."
        ),
        _p(
            f"**How.** The family `scenarios/derive/everyday.toml` (sha256 "
            f"`{fam['family_sha256']}`, seed {fam['seed']}) names grasp types by contact "
            "roles: pinch (thumb, index), tripod (thumb, index, middle), quadrupod (+ ring) and "
            "five-finger, each with spheres, boxes, cylinders and capsules of everyday sizes "
            "(marbles and pens for the pinch up to apples and bottles for the whole hand), "
            "placed in front of the hand's grasp frame (computed from the contact links at the "
            "rest posture; see the docstring of `pingrasp.study.derive`). Every grasp is solved "
            "with "
            "the full joint model, J1 + J2, the spec's coordination (DIP = 2/3 PIP, MCP bands) "
            f"at each of N = {fam['nodes']} nodes, non_penetration = "
            f'"{fam["non_penetration"]}", started from the rest posture (the 1-node grasp, '
            "then N nodes; docs/formulation.md, 'How a solve starts'). The converged "
            "ones (J1 <= 1e-12 m^2, |J2| <= 1e-10, constraints to 1e-8) give the postures, and "
            "their principal components (SVD of the centred posture matrix) the basis: the mean "
            "posture and the eigen-postures by decreasing variance, without the directions of "
            "zero variance (singular value below 1e-6 of the largest). With DIP = 2/3 PIP on "
            "four fingers the postures of a 20-joint hand span at most 16 directions, so a "
            "basis has at most 16 components, and an n_z beyond its size is a clear error "
            "(`n_z must be in 1 ... K`)."
        ),
        "\n".join(
            [
                "| hand | grasps planned | converged | per grasp type (converged / planned) "
                "| components |",
                "|---|---|---|---|---|",
            ]
            + [
                f"| {h['name']} | {h['side']['grasps_planned']} | "
                f"{h['side']['grasps_converged']} | "
                + ", ".join(
                    f"{k} {v['converged']}/{v['planned']}"
                    for k, v in h["side"]["per_grasp_type"].items()
                )
                + f" | {h['side']['components']} |"
                for h in hands
            ]
        ),
        _p(f"Versions: {', '.join(f'{k} {v}' for k, v in fam['versions'].items())}."),
        _p(spread_text(hands)),
        "## Variance explained",
        _p(
            "Each derived basis, its own principal components (the variance of a component is "
            "the eigenvalue of the postures' covariance; `docs/synergies/variance.csv`):"
        ),
        var_md,
    ]
    c2 = {h["name"]: h["side"]["cumulative"][1] for h in hands}
    above = min(c2.values()) > PAPER_CLAIM
    out.append(
        _p(
            "Santello's matrix (SynGrasp's `SGsantelloSynergies`) carries no variances; the "
            "paper (§2.1) reports Santello's finding that the first two PCs account for more "
            "than 80 % of the variance of the measured postures. The derived bases' first two "
            f"components account for {_pct(c2['hand'])} % (human hand) and "
            f"{_pct(c2['paradigmatic'])} % (paradigmatic hand) of their grasp postures' "
            "variance"
            + (
                ", also above 80 %."
                if above
                else ": below Santello's 80 %. The family's grasps (four grasp types with two to "
                "five contacts, four kinds of object, sizes from a marble to an apple, the "
                "wrist free to move) vary along more directions than the imagined grasps of "
                "Santello's subjects; the first 80 % takes "
                + " and ".join(
                    f"{next(k + 1 for k, c in enumerate(h['side']['cumulative']) if c > 0.8)} "
                    f"components ({h['name']})"
                    for h in hands
                )
                + "."
            )
        )
    )

    def at(h, k):
        return h["capture"][k - 1]

    out += [
        _p(
            "**A common measure.** Santello's postures are not available, but the derived grasp "
            "postures are: the table gives the fraction of their variance (about their mean) "
            "within the span of the first k components of each basis, Santello's mapped onto "
            "the hand by its `[synergy_map]` and orthonormalised (its columns are not "
            "orthonormal on the 20 joints). The derived basis is the best k-dimensional "
            "subspace for this measure by construction (PCA); the question is how far "
            "Santello's is from it (`docs/synergies/capture.csv`):"
        ),
        cap_md,
        _p(
            f"With k = 2, Santello's subspace holds {_pct(at(para, 2)['santello'])} % of the "
            "paradigmatic hand's derived postures' variance (the derived basis "
            f"{_pct(at(para, 2)['derived'])} %), with k = 5 {_pct(at(para, 5)['santello'])} % "
            f"({_pct(at(para, 5)['derived'])} %); on the human hand "
            f"{_pct(at(human, 2)['santello'])} % and {_pct(at(human, 5)['santello'])} % "
            f"({_pct(at(human, 2)['derived'])} % and {_pct(at(human, 5)['derived'])} %)."
        ),
        "## Principal angles",
        _p(
            "Between the span of the first k derived components and the span of Santello's "
            "first k (scipy.linalg.subspace_angles, Santello's columns orthonormalised first), "
            "k = 1 ... 6. On the paradigmatic hand Santello's matrix applies exactly (its rows "
            "are this hand's joints); the human hand reads it through its `[synergy_map]` as "
            "well (`docs/synergies/angles.csv`). 0 deg: a shared direction; 90 deg: orthogonal."
        ),
        ang_md,
        "![Variance explained and principal angles](synergies/synergies.png)",
        "## The Tables 1 and 2 sweep with each basis",
        _p(
            "`pingrasp.study.sweep.run_sweep` on urdf/hand.urdf: the prismatic grasp of a cylinder "
            "(Table 1) and the tripod grasp of a sphere (Table 2), n_z = 15 ... 1, J1 + J2 and "
            "J1 alone, plus the full joint model; the same scenarios, code and solver settings "
            "for both bases, each synergy solve starting from its basis's mean posture. "
            f"Converged = J1 <= {J1_TOL:g} m^2 and, for J1 + J2, |J2| <= {J2_TOL:g}. "
            f"Santello's rows use `{santello.name}` (sha256 `{_sha(santello)}`). Rows: "
            "`docs/synergies/sweep-derived/rows/`, `docs/synergies/sweep-santello/rows/`; every "
            "value in `docs/synergies/sweep.csv`."
        ),
        sweep_md,
        _p(
            "**Where the derived basis closes grasps with fewer synergies than Santello's, and "
            "where it does not** (the smallest n_z down to which every n_z from 15 converges):"
        ),
        verdict,
        _p(
            "What the first components move (the human hand; Santello's read through the "
            "spec's `[synergy_map]`), the five largest entries of each unit eigen-posture:"
        ),
        loadings_table(human),
    ]
    return "\n\n".join(x.rstrip("\n") for x in out) + "\n"


def spread_text(hands: list[dict]) -> str:
    """Which joints the derived postures spread over most, and the hands' limits."""
    parts = []
    for h in hands:
        X = np.array([g["posture_rad"] for g in h["side"]["grasps"] if g["converged"]])
        sd = X.std(axis=0)
        names = h["side"]["joints"]
        top = np.argsort(-sd, kind="stable")[:3]
        joints = ", ".join(
            f"{names[j]} (sd {sd[j]:.2f}, {X[:, j].min():.2f} ... {X[:, j].max():.2f})" for j in top
        )
        hand = h["hand"]
        free = bool(np.all(hand.lower <= -math.pi + 1e-9) and np.all(hand.upper >= math.pi - 1e-9))
        note = (
            " Its URDF limits every joint to [-pi, pi] only (SynGrasp's paradigmatic hand has "
            "no joint limits), so its grasps may take abductions and thumb angles a human hand "
            "cannot, and its basis carries them."
            if free
            else ""
        )
        parts.append(
            f"The {len(X)} derived postures of the {h['label']} spread most over {joints} "
            f"[rad].{note}"
        )
    return " ".join(parts)


def loadings_table(h: dict, k: int = 2, top: int = 5) -> str:
    hand = h["hand"]
    D = map_onto_hand(h["derived"], hand).S
    S = map_onto_hand(h["santello"], hand).S
    names = hand.joint_names
    lines = ["| component | derived | Santello |", "|---|---|---|"]
    for j in range(k):
        cells = []
        for M in (D, S):
            v = M[:, j] / np.linalg.norm(M[:, j])
            idx = np.argsort(-np.abs(v), kind="stable")[:top]
            cells.append(", ".join(f"{names[i]} {v[i]:+.2f}" for i in idx))
        lines.append(f"| pc{j + 1} | {cells[0]} | {cells[1]} |")
    return "\n".join(lines)


def _sha(path: Path) -> str:
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--derive", action="store_true", help="re-derive the shipped bases first")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--santello", help="Santello's CSV (default: ../shared/data/...)")
    ap.add_argument("--santello-rows", help="read Santello's sweep rows from this folder")
    ap.add_argument("--no-sweep", action="store_true", help="leave out the sweep (faster)")
    ap.add_argument("--force", action="store_true", help="re-solve sweep rows found on disk")
    args = ap.parse_args(argv)
    santello = santello_path(args.santello)
    OUT.mkdir(parents=True, exist_ok=True)
    if args.derive:
        for name in HANDS:
            t0 = time.perf_counter()
            derive(name, args.jobs)
            print(f"derived {name}: {time.perf_counter() - t0:.0f} s")
    S = read_synergies(santello)
    hands = [hand_numbers(name, S) for name in HANDS]
    var_md, var_csv = variance_section(hands)
    cap_md, cap_csv = capture_section(hands)
    ang_md, ang_csv = angles_section(hands)
    atomic_write_text(OUT / "variance.csv", var_csv)
    atomic_write_text(OUT / "capture.csv", cap_csv)
    atomic_write_text(OUT / "angles.csv", ang_csv)
    plot(hands, OUT / "synergies.png")
    if args.no_sweep:
        sweep_md, verdict = "(sweep left out: run without --no-sweep)\n", "(not run)"
    else:
        rows = sweep_rows(args, santello)
        sweep_md, sweep_csv, summary = sweep_section(rows)
        atomic_write_text(OUT / "sweep.csv", sweep_csv)
        verdict = sweep_verdict(summary)
    atomic_write_text(MD, write_md(hands, santello, var_md, cap_md, ang_md, sweep_md, verdict))
    print(
        f"wrote {MD} and {OUT}/ (variance.csv, capture.csv, angles.csv, sweep.csv, synergies.png)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
