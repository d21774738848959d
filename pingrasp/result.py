"""GraspResult: what one solve produced, saved as JSON (for people) and NPZ (arrays).

``save(stem)`` writes ``stem.json`` and ``stem.npz``, each atomically (written to
a temporary file, then renamed), so an interrupted run never leaves a half file.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

ARRAY_FIELDS = (
    "q_final",
    "trajectory",
    "wrist_increments",
    "joint_increments",
    "synergy_amplitudes",
    "contact_coordinates",
    "contact_points",
    "contact_normals",
    "x",
)


@dataclass(frozen=True)
class GraspResult:
    """One solve. SI units: J1 [m^2], J2 [-], times [s], points [m], angles [rad].

    ``status`` is IPOPT's return status; ``converged`` is pingrasp's own verdict
    (J1 <= 1e-12 m^2, for J1 + J2 also |J2| <= 1e-10, and every constraint held to
    1e-8), independent of IPOPT's.
    ``verification`` holds coal's independent distances (see
    :mod:`pingrasp.analysis.verify`), ``quality`` the grasp analysis
    (:mod:`pingrasp.analysis.quality`), ``info`` how the solve ran (and, from a
    :class:`~pingrasp.study.solver.Solver`, the scenario's settings).

    Complete at construction and immutable: a step that adds to a result makes a
    new one, ``dataclasses.replace(result, verification=...)``.
    """

    hand: str
    urdf: str
    object: dict
    contacts: list[str]
    contact_links: list[str]
    model: str  # "synergy" or "full"
    n_z: int | None
    nodes: int
    objective: str
    status: str
    solver_success: bool
    converged: bool
    iterations: int
    solve_time: float
    build_time: float
    J: float
    J1: float
    J2: float
    constraint_violation: float
    q_final: np.ndarray
    trajectory: np.ndarray
    wrist_increments: np.ndarray
    joint_increments: np.ndarray
    synergy_amplitudes: np.ndarray | None
    contact_coordinates: np.ndarray
    contact_points: np.ndarray
    contact_normals: np.ndarray
    x: np.ndarray
    info: dict = field(default_factory=dict)
    verification: dict = field(default_factory=dict)
    quality: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """The scalar facts, as in a table row."""
        out = {
            "hand": self.hand,
            "model": self.model,
            "n_z": self.n_z,
            "nodes": self.nodes,
            "objective": self.objective,
            "status": self.status,
            "converged": self.converged,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time,
            "J": self.J,
            "J1_m2": self.J1,
            "J2": self.J2,
        }
        v = self.verification
        if v:
            out["contact_gap_m"] = v.get("max_contact_gap")
            out["max_penetration_m"] = v.get("max_penetration")
        return out

    def to_json_dict(self) -> dict:
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ARRAY_FIELDS:
                if f.name in ("x", "trajectory", "joint_increments", "wrist_increments"):
                    continue  # in the NPZ only
                value = None if value is None else np.asarray(value).tolist()
            out[f.name] = value
        return out

    def save(self, stem: str | Path) -> tuple[Path, Path]:
        stem = Path(stem)
        stem.parent.mkdir(parents=True, exist_ok=True)
        jpath, npath = stem.with_suffix(".json"), stem.with_suffix(".npz")
        text = json.dumps(self.to_json_dict(), indent=2, default=_jsonable)
        atomic_write_text(jpath, text + "\n")
        arrays = {
            k: np.asarray(getattr(self, k)) for k in ARRAY_FIELDS if getattr(self, k) is not None
        }
        fd, tmp = tempfile.mkstemp(dir=npath.parent, suffix=".npz.tmp")
        os.close(fd)
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, npath)
        return jpath, npath

    @classmethod
    def load(cls, path: str | Path) -> GraspResult:
        """Load from ``stem``, ``stem.json`` or ``stem.npz`` (both files must exist)."""
        from .exceptions import PingraspError

        p = Path(path)
        stem = p.with_suffix("") if p.suffix in (".json", ".npz") else p
        jpath, npath = stem.with_suffix(".json"), stem.with_suffix(".npz")
        for f in (jpath, npath):
            if not f.is_file():
                raise PingraspError(f"{f}: result file not found (a result is a .json + .npz pair)")
        try:
            data = json.loads(jpath.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise PingraspError(f"{jpath}: not a valid result file ({exc})") from None
        if not isinstance(data, dict):
            raise PingraspError(
                f"{jpath}: not a pingrasp result (a JSON {type(data).__name__}, not an object)"
            )
        if not zipfile.is_zipfile(npath):
            raise PingraspError(
                f"{npath}: not a NumPy .npz archive (a result is a .json + .npz pair)"
            )
        try:
            with np.load(npath) as npz:
                for k in ARRAY_FIELDS:
                    data[k] = npz[k] if k in npz.files else None
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise PingraspError(f"{npath}: unreadable result arrays ({exc})") from None
        names = {f.name for f in fields(cls)}
        missing = names - set(data)
        if missing:
            raise PingraspError(f"{jpath}: not a result file, missing {sorted(missing)}")
        return cls(**{k: v for k, v in data.items() if k in names})


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file so that readers see the old or the new content, never half."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)
