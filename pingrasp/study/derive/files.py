"""The derived basis's files: the CSV and its provenance sidecar."""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

import numpy as np

from ...exceptions import SynergyError
from ...model.hand import Hand
from ...synergies import CSV_MEAN_COLUMN, SynergyBasis
from ..provenance import code_digest, file_digest, versions

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass

from .derivation import DeriveReport

FORMAT = "pingrasp-derived-synergies/1"


def sidecar_path(out: str | Path) -> Path:
    """The provenance file beside a basis file: ``<stem>.json`` (hand.synergies.csv -> .json)."""
    return Path(out).with_suffix(".json")


def provenance(hand: Hand, basis: SynergyBasis, report: DeriveReport, command: str) -> dict:
    """The sidecar's content: how the basis was made, every grasp (the converged ones with
    their final posture [rad] over ``joints``), the variances; no dates or times."""
    grasps = []
    for g, o in zip(report.planned, report.outcomes, strict=True):
        entry = {"index": g.index, "grasp": g.grasp, "contacts": list(g.contacts),
                 "object": g.object, "status": o.get("status"),
                 "converged": bool(o.get("converged"))}  # fmt: skip
        for key in ("iterations", "J1", "J2", "constraint_violation", "error"):
            if key in o:
                entry[key] = o[key]
        if o.get("converged"):
            entry["posture_rad"] = o["posture"]
        grasps.append(entry)
    spec = hand.spec.path
    return {
        "format": FORMAT,
        "command": command,
        "hand": hand.name,
        "urdf": hand.urdf_path.name,
        "urdf_sha256": file_digest(hand.urdf_path),
        "spec": None if spec is None else Path(spec).name,
        "spec_sha256": file_digest(spec),
        "family": report.family,
        "family_file": None if not report.extra.get("family_file") else
        Path(report.extra["family_file"]).name,
        "family_sha256": report.extra.get("family_sha256"),
        "seed": report.seed,
        "nodes": report.extra.get("nodes"),
        "objective": "j1+j2",
        "model": "full (the spec's coordination at every node)",
        "non_penetration": report.extra.get("non_penetration"),
        "versions": versions(),
        "code_sha256": code_digest(),
        "joints": basis.joint_names,
        "grasps_planned": len(report.planned),
        "grasps_converged": report.converged,
        "per_grasp_type": report.counts(),
        "skipped_grasp_types": report.skipped,
        "components": basis.n_components,
        "rank_rtol": report.pca["rank_rtol"],
        "variance_rad2": report.pca["variance_rad2"],
        "explained": report.pca["explained"],
        "cumulative": report.pca["cumulative"],
        "variance_dropped_rad2": report.pca["variance_dropped_rad2"],
        "units": "radians; variance in rad^2; object sizes and positions in metres (wrist frame)",
        "grasps": grasps,
    }  # fmt: skip


def basis_csv(basis: SynergyBasis, header: list[str]) -> str:
    """The CSV text the loader reads (``joint, mean_rad, pc1..pcK``), after ``#`` comment lines."""
    buf = io.StringIO()
    for line in header:
        buf.write(f"# {line}\n" if line else "#\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["joint", CSV_MEAN_COLUMN] + [f"pc{j + 1}" for j in range(basis.n_components)])
    for i, name in enumerate(basis.joint_names):
        w.writerow([name] + [repr(float(v)) for v in (basis.mean[i], *basis.components[i])])
    return buf.getvalue()


def write_basis(
    hand: Hand, basis: SynergyBasis, report: DeriveReport, out: str | Path, command: str
) -> tuple[Path, Path]:
    """Write the basis CSV and its provenance sidecar ``<stem>.json``; returns both paths."""
    from ...result import atomic_write_text

    out = Path(out)
    if out.suffix.lower() != ".csv":
        raise SynergyError(f"{out}: a derived basis is written as .csv (joint, mean_rad, pc...)")
    side = sidecar_path(out)
    var = ", ".join(f"{v:.4g}" for v in report.pca["variance_rad2"])
    cum = ", ".join(f"{c:.4f}" for c in report.pca["cumulative"])
    header = [
        f"Synergy basis of {hand.name} derived from its own grasps (pingrasp.derive).",
        f"command: {command}",
        f"family {report.family} (sha256 {report.extra.get('family_sha256')}), seed {report.seed}",
        f"{report.converged} of {len(report.planned)} full-model J1+J2 grasps converged; "
        f"{basis.n_components} components (rank of the postures)",
        f"variance [rad^2] per component: {var}",
        f"cumulative fraction of the variance: {cum}",
        f"rows: the hand's joints; mean_rad = mean posture [rad]; pc<j> = eigen-posture j "
        f"(unit vector). Provenance: {side.name}",
    ]
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, basis_csv(basis, header))
    doc = provenance(hand, basis, report, command)
    atomic_write_text(side, json.dumps(doc, indent=1, allow_nan=False) + "\n")
    return out, side


def read_variance(path: str | Path) -> np.ndarray | None:
    """The per-component variance [rad^2] from a basis's sidecar, or None if it has none."""
    side = sidecar_path(path)
    if not side.is_file():
        return None
    try:
        data = json.loads(side.read_text())
    except ValueError:
        return None
    v = data.get("variance_rad2") if isinstance(data, dict) else None
    return None if v is None else np.array(v, dtype=float)
