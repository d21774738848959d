"""Is it the hand or its joint ranges? Failing hold rows on SynGrasp's own hand.

    python docs/make_hold_limits.py [--starts K]
    # writes docs/results/hold/limits.md (~5 min with K = 8)

The Santello matrix is defined on the joints of the SynGrasp paradigmatic hand
(urdf/paradigmatic.urdf, an exact transcription of its Denavit-Hartenberg data; limits
+-pi, since the DH data have none).  The hold sweep runs on urdf/hand.urdf, whose thumb
differs (docs/model.md) and whose joint ranges are the published active ranges of
motion.  This solves the failing hold rows with n_z >= 3 of the tripod, the capsule and
the box (:data:`ROWS`; N = 1) from the scenario's start and K sampled starts (the
sweep's, seed 0) on three hands:

* ``hand``: urdf/hand.urdf (the sweep's hand);
* ``paradigmatic``: urdf/paradigmatic.urdf with a thumb pad added, a copy in a temporary
  folder (its spec names none: its MCP flexes the tip towards -z of ``thumb_link4``,
  its IP towards +y; the pad here is the direction halfway, (0, 1, -1) / sqrt 2, with
  the fingers' 60 degree half-angle);
* ``paradigmatic, hand's ranges``: the same with every joint limited to the range of
  the joint of urdf/hand.urdf that reads the same synergy row, carried through both
  hands' ``[synergy_map]`` (angle = (q - offset) / sign).

For each converged grasp of the unlimited paradigmatic hand, it lists the joints beyond
the ranges of urdf/hand.urdf and by how much.  No result of the package reads this page.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import Counter
from itertools import product
from pathlib import Path

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(REPO))

URDF = REPO / "urdf"
SANTELLO = REPO.parent / "shared" / "data" / "santello_synergies.csv"
OUT_MD = DOCS / "results" / "hold" / "limits.md"
#: the paradigmatic thumb's pad: between its MCP's (-z) and its IP's (+y) flexion sides
THUMB_PAD = "{ direction = [0.0, 0.7071067811865476, -0.7071067811865476], half_angle_deg = 60.0 }"
#: the failing hold rows of the sweep with n_z >= 3 whose contacts both hands have (the
#: power grasp's palm is no contact of the paradigmatic hand)
ROWS = {"tripod": (5, 4, 3), "capsule": (5, 4, 3), "box": (8, 7, 6, 5, 4, 3)}


def limits(urdf: Path) -> dict[str, tuple[float, float]]:
    """Each revolute joint's (lower, upper) [rad] from a URDF."""
    root = ET.parse(urdf).getroot()
    out = {}
    for j in root.iter("joint"):
        if (lim := j.find("limit")) is not None:
            out[j.get("name")] = (float(lim.get("lower")), float(lim.get("upper")))
    return out


def synergy_map(spec: Path) -> dict[str, tuple[str, float, float]]:
    """joint -> (synergy row, sign, offset) of a hand spec's [synergy_map]."""
    data = tomllib.loads(spec.read_text())["synergy_map"]
    return {j: (m["synergy"], float(m.get("sign", 1.0)), float(m.get("offset", 0.0)))
            for j, m in data.items()}  # fmt: skip


def hand_ranges_on_paradigmatic() -> dict[str, tuple[float, float]]:
    """The ranges of urdf/hand.urdf as paradigmatic joint angles, joint by synergy row."""
    human, ours = limits(URDF / "hand.urdf"), synergy_map(URDF / "hand.toml")
    by_row = {}
    for joint, (row, sign, offset) in ours.items():
        lo, hi = sorted(((human[joint][0] - offset) / sign, (human[joint][1] - offset) / sign))
        by_row[row] = (lo, hi)
    theirs = synergy_map(URDF / "paradigmatic.toml")  # the identity: angle = synergy angle
    assert all(sign == 1.0 and offset == 0.0 for _, sign, offset in theirs.values())
    return {j: by_row[row] for j, (row, _, _) in theirs.items()}


def paradigmatic_copy(folder: Path, ranges: dict | None) -> Path:
    """The paradigmatic spec with a thumb pad (and, with ``ranges``, those joint limits)."""
    tree = ET.parse(URDF / "paradigmatic.urdf")
    if ranges:
        for j in tree.getroot().iter("joint"):
            if j.get("name") in ranges:
                lo, hi = ranges[j.get("name")]
                j.find("limit").set("lower", repr(lo))
                j.find("limit").set("upper", repr(hi))
    name = "limited" if ranges else "free"
    tree.write(folder / f"{name}.urdf")
    spec = (URDF / "paradigmatic.toml").read_text()
    spec = spec.replace('urdf = "paradigmatic.urdf"', f'urdf = "{name}.urdf"')
    spec = spec.replace('default = "paradigmatic.synergies.csv"',
                        f'default = "{URDF / "paradigmatic.synergies.csv"}"')  # fmt: skip
    spec = spec.replace("[pads]\n", f"[pads]\nthumb = {THUMB_PAD}\n", 1)
    (folder / f"{name}.toml").write_text(spec)
    return folder / f"{name}.toml"


def beyond(q: np.ndarray, names: list[str], ranges: dict) -> dict[str, float]:
    """Joints of posture q beyond ``ranges`` and by how much [deg]."""
    out = {}
    for name, v in zip(names, q, strict=True):
        lo, hi = ranges[name]
        if (d := max(lo - v, v - hi, 0.0)) > 1e-3:
            out[name] = float(np.degrees(d))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=8, help="sampled starts per row (default 8)")
    args = ap.parse_args(argv)
    os.environ.setdefault("PINGRASP_SYNERGIES", str(SANTELLO))
    from pingrasp.study.provenance import code_digest
    from pingrasp.study.scenario import Scenario
    from pingrasp.study.solver import Solver
    from pingrasp.study.sweep.run import restart_starts

    solver = Solver()
    ranges = hand_ranges_on_paradigmatic()
    lines = []
    with tempfile.TemporaryDirectory() as tmp:
        hands = {
            "hand": "hand",
            "paradigmatic": str(paradigmatic_copy(Path(tmp), None)),
            "paradigmatic, hand's ranges": str(paradigmatic_copy(Path(tmp), ranges)),
        }
        for (grasp, n_z), (label, hand) in product(
            [(g, n) for g, ns in ROWS.items() for n in ns], hands.items()
        ):
            base = Scenario.load(
                grasp if grasp == "tripod" else str(REPO / "scenarios" / f"{grasp}.toml")
            )
            sc = base.replace(grasp="hold", n_z=n_z, nodes=1, hand=hand)
            starts = [None] + restart_starts(solver, sc, args.starts)
            res = [solver.solve(sc) if s is None else solver.solve_from(sc, s) for s in starts]
            ok = [r for r in res if r.converged]
            best = min(r.J1 for r in res)
            eps = [r.info["hold_check"]["epsilon_l1"] for r in ok]
            grasps, most, worst = Counter(), {}, []
            if label == "paradigmatic":
                names = solver.hand(sc).joint_names
                for r in ok:
                    b = beyond(r.q_final[7:], names, ranges)
                    grasps.update(b.keys())
                    for j, d in b.items():
                        most[j] = max(most.get(j, 0.0), d)
                    worst.append(max(b.values(), default=0.0))
            rows = synergy_map(URDF / "paradigmatic.toml")
            cells = [grasp, label, str(n_z), f"{len(ok)} of {len(res)}", f"{best:.1e}",
                     f"{np.median(eps):.3f}" if eps else "-",
                     ", ".join(f"{rows[j][0]} ({k}, up to {most[j]:.0f} deg)"
                               for j, k in grasps.most_common()) or "-",
                     f"{min(worst):.0f} ... {max(worst):.0f}" if worst else "-"]  # fmt: skip
            lines.append("| " + " | ".join(cells) + " |")
            print(lines[-1], flush=True)
    OUT_MD.write_text(
        "# Failing hold rows on SynGrasp's own hand, with and without human ranges\n\n"
        f"Made by `python docs/make_hold_limits.py --starts {args.starts}` (code digest "
        f"`{code_digest()[:12]}`; the script's docstring says what each hand is). The hold "
        "rows with n_z >= 3 that the sweep does not converge, but the power grasp's (the "
        "paradigmatic hand has no palm contact): Santello's matrix, N = 1, from the "
        "scenario's start and "
        f"{args.starts} sampled starts (the sweep's, seed 0). *beyond hand.urdf's ranges*: "
        "over the converged grasps of the unlimited paradigmatic hand, the joints outside "
        "the range of the joint of urdf/hand.urdf that reads the same synergy row (in how "
        "many grasps, and the largest excess), by the synergy row the joint reads, and "
        "the range of each grasp's largest excess.\n\n"
        "| grasp | hand | n_z | converged | best J1 [m^2] | epsilon L1 (median) | "
        "beyond hand.urdf's ranges (grasps) | each grasp's largest excess [deg] |\n"
        "|---|---|---|---|---|---|---|---|\n" + "\n".join(lines) + "\n"
    )
    print(f"wrote {OUT_MD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
