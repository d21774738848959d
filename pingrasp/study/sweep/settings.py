"""What decides a sweep row's result, as JSON data, and its hash.

:func:`scenario_settings` collects the scenario dict (:meth:`Scenario.to_dict`, with
its ``non_penetration``), the increment bounds, the IPOPT options, the content of
the hand's URDF and spec, the content of the synergy matrix
(:meth:`Scenario.synergy_source`: the scenario's file, else $PINGRASP_SYNERGIES, else
the hand's default basis; its path too, which the hash leaves out), a mesh object's
file by name and content (its path too, left out of the hash), the grasp-analysis
settings (:data:`~pingrasp.analysis.grasp.QUALITY`) and the row format;
:func:`settings_hash` is the sha256 a row carries.  A row on disk with another hash
is solved again.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, fields, is_dataclass
from pathlib import Path

from ...analysis.grasp import QUALITY
from ..provenance import file_digest
from .jsonsafe import json_default, json_safe
from .rows import ROW_FORMAT

# Scenario fields covered by scenario_settings (or not deciding the result: the name of
# the file, prose)
COVERED = frozenset({"name", "hand", "contacts", "object", "objective", "model", "n_z",
                     "nodes", "wrist_position", "wrist_rpy", "posture", "bounds", "solver",
                     "spec", "synergy_file", "description", "path", "approach", "roll",
                     "standoff", "grasp", "hold"})  # fmt: skip


def _hand_files(sc) -> dict:
    """sha256 of the hand's files (its URDF and spec beside it), by file name."""
    from ...model.hand import resolve_hand_path

    hand_path = resolve_hand_path(sc.hand)
    out = {}
    for p in sorted({hand_path, hand_path.with_suffix(".urdf"), hand_path.with_suffix(".toml")}):
        digest = file_digest(p)
        if digest:
            out[p.name] = digest
    return out


def other_fields(sc) -> dict:
    """Scenario settings that to_dict() does not hold (future fields change the hash too)."""
    out = {}
    for f in fields(sc):
        if f.name in COVERED:
            continue
        v = getattr(sc, f.name)
        out[f.name] = json_safe(asdict(v) if is_dataclass(v) else v)
    return out


def _object_file(scenario: dict) -> str | None:
    """A mesh object's file path, replaced in ``scenario`` (the :meth:`Scenario.to_dict`)
    by the file's name and the sha256 of its bytes: where the mesh lies does not decide
    a result, its content does (a moved checkout, a cluster that mounts the folder
    elsewhere: the same rows).  None for an object without a file."""
    obj = scenario.get("object")
    path = obj.get("file") if isinstance(obj, dict) else None
    if not path:
        return None
    scenario["object"] = {**obj, "file": Path(path).name, "file_sha256": file_digest(path)}
    return str(path)


def bounds_settings(bounds) -> dict:
    """The increment bounds as JSON data; a residual of 0 (none) left out, so that the
    rows made before the residual existed keep their hashes."""
    out = asdict(bounds)
    if not out.get("residual"):
        out.pop("residual", None)
    if not out.get("residual_joints"):
        out.pop("residual_joints", None)
    return out


def scenario_settings(sc) -> dict:
    """Everything that decides a row's result, as JSON data (what the row's hash covers)."""
    scenario = sc.to_dict()
    mesh = _object_file(scenario)
    settings = {
        "scenario": scenario,
        "spec": None if sc.spec is None else Path(sc.spec).name,
        "spec_sha256": file_digest(Path(sc.spec)) if sc.spec else None,
        "hand_files_sha256": _hand_files(sc),
        "bounds": bounds_settings(sc.bounds),
        "solver": sc.solver.ipopt(),
        "other": other_fields(sc),
        "synergy_sha256": None,
        "synergy_file": None,
        "quality": dict(QUALITY),
        "row_format": ROW_FORMAT,
    }
    if mesh is not None:
        settings["object_file"] = mesh
    if sc.solver.closing_nlp:  # another IPOPT path, other grasps (absent: the hashes before it)
        settings["closing_nlp"] = True
    if sc.model == "synergy":
        path = sc.synergy_source()
        settings["synergy_file"] = None if path is None else str(path)
        settings["synergy_sha256"] = file_digest(path)
    return settings


#: the settings that are paths: shown in a row, left out of its hash
PATHS = ("synergy_file", "object_file")


def settings_hash(settings: dict) -> str:
    """sha256 of the settings, paths left out (a moved synergy file is the same matrix, a
    moved mesh the same object: their contents are hashed)."""
    keyed = {k: v for k, v in settings.items() if k not in PATHS}
    text = json.dumps(keyed, sort_keys=True, default=json_default)
    return hashlib.sha256(text.encode()).hexdigest()


__all__ = ["other_fields", "scenario_settings", "settings_hash"]
