"""GraspResult: what one solve produced, saved as JSON (for people) and NPZ (arrays).

``save(stem)`` writes ``stem.json`` and ``stem.npz``, each atomically (written to
a temporary file, then renamed), so an interrupted run never leaves a half file.

Atomic writes of every file pingrasp writes (:func:`atomic_write`,
:func:`atomic_write_text`, :func:`atomic_write_bytes`): a uniquely named temporary
file in the target's folder, removed on failure, renamed over the target on
success; modes follow the umask, as ``open()``'s do.
"""

from __future__ import annotations

import json
import math
import os
import re
import secrets
import zipfile
from contextlib import contextmanager, suppress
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
    "times",
    "velocities",
    "torques",
)
#: array fields in the NPZ only (not in the JSON)
NPZ_ONLY = ("x", "trajectory", "joint_increments", "wrist_increments", "velocities", "torques")
#: fields a result file may lack (older results, kinematic solves): their defaults apply
OPTIONAL_FIELDS = frozenset({"simulation", "times", "velocities", "torques"})


@dataclass(frozen=True)
class GraspResult:
    """One solve. SI units: J1 [m^2], J2 [-], times [s], points [m], angles [rad].

    ``status`` is IPOPT's return status; ``converged`` is pingrasp's own verdict
    (J1 <= 1e-12 m^2, for J1 + J2 also |J2| <= 1e-10, and every constraint held to
    1e-8), independent of IPOPT's; from a :class:`~pingrasp.study.solver.Solver`
    with non-interpenetration on it also needs coal's check of the grasp
    (``info["nlp_converged"]`` keeps the NLP's verdict, ``info["coal_check"]`` the check).
    ``verification`` holds coal's independent distances (see
    :mod:`pingrasp.analysis.verify`), ``quality`` the grasp analysis
    (:mod:`pingrasp.analysis.quality`), ``info`` how the solve ran (and, from a
    :class:`~pingrasp.study.solver.Solver`, the scenario's settings), ``simulation``
    the physics check in MuJoCo (:mod:`pingrasp.sim`; empty until one is run; a
    result file without it loads with it empty).  An optimal control solve
    (:mod:`pingrasp.nlp.ocp`) also has ``times`` (N + 1,) [s] of the nodes 0 ... N,
    ``velocities`` (N + 1, nv) (Pinocchio's v at each node: wrist twist in its frame
    [m/s, rad/s], joint rates [rad/s]; node 0 at rest) and ``torques`` (N, n_joints)
    [N m] (the joint torques at nodes 1 ... N); a kinematic one has None.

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
    simulation: dict = field(default_factory=dict)
    times: np.ndarray | None = None
    velocities: np.ndarray | None = None
    torques: np.ndarray | None = None

    def model_label(self) -> str:
        """ "full model", or "n_z = k" (with the residual bound of a posture allowed off
        the synergies): what the figures and the HTML say of the model."""
        if self.n_z is None:
            return "full model"
        residual = (self.info or {}).get("residual")
        tail = f", residual <= {residual['bound_rad']:g} rad" if residual else ""
        if residual and residual.get("patterns"):
            tail += f" on {', '.join(residual['patterns'])}"
        return f"n_z = {self.n_z}{tail}"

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
        if self.simulation:
            out["simulation_success"] = self.simulation.get("success")
        return out

    def to_json_dict(self) -> dict:
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ARRAY_FIELDS:
                if f.name in NPZ_ONLY:
                    continue  # in the NPZ only
                value = None if value is None else np.asarray(value).tolist()
            out[f.name] = value
        return out

    def save(self, stem: str | Path) -> tuple[Path, Path]:
        stem = Path(stem)
        stem.parent.mkdir(parents=True, exist_ok=True)
        jpath, npath = stem.with_suffix(".json"), stem.with_suffix(".npz")
        text = json.dumps(self.to_json_dict(), indent=2, default=json_default)
        atomic_write_text(jpath, text + "\n")
        arrays = {
            k: np.asarray(getattr(self, k)) for k in ARRAY_FIELDS if getattr(self, k) is not None
        }
        with atomic_write(npath, binary=True) as fh:
            np.savez(fh, **arrays)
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
        missing = names - set(data) - OPTIONAL_FIELDS
        if missing:
            raise PingraspError(f"{jpath}: not a result file, missing {sorted(missing)}")
        return cls(**{k: v for k, v in data.items() if k in names})


def json_default(o):
    """``json.dumps(default=...)``: numpy arrays and scalars as Python values, paths as text."""
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def plain(value, strict: bool = False):
    """``value`` with numpy scalars and arrays as Python numbers and lists, keys as text;
    ``strict``: NaN and infinities become None too (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): plain(v, strict) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v, strict) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist(), strict)
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if strict and isinstance(value, float) and not math.isfinite(value):
        return None
    return value


#: a temporary file of :func:`atomic_write`: ``.<name>.<pid>.<12 hex digits>.tmp``
TEMPORARY_NAME = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.(?P<token>[0-9a-f]{12})\.tmp$")


def temporary_path(path: str | Path) -> Path:
    """A fresh name for a temporary file of ``path``, in its folder (hidden, with this
    process's pid and a random token: two writers of one file never share it)."""
    path = Path(path)
    return path.with_name(f".{path.name[:100]}.{os.getpid()}.{secrets.token_hex(6)}.tmp")


def _create_temporary(path: Path) -> tuple[Path, int]:
    """Create a new temporary file of ``path``; its mode is 0666 less the umask, as open()'s."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        tmp = temporary_path(path)
        try:
            return tmp, os.open(tmp, flags, 0o666)
        except FileExistsError:  # pragma: no cover - 48 random bits collided
            continue
    raise FileExistsError(f"{path}: no free temporary name in its folder")  # pragma: no cover


@contextmanager
def atomic_write(path: str | Path, *, binary: bool = False, encoding: str = "utf-8"):
    """Open ``path`` for writing so that readers see its old or its new content, never half.

    Yields a file object of a new temporary file in ``path``'s folder (a unique name,
    :func:`temporary_path`), flushed to disk and renamed over ``path`` when the block
    ends; if the block raises (or the process is interrupted), the temporary file is
    removed and ``path`` is left as it was.  The file's mode follows the umask, as a
    file made by ``open()`` would (0644 under umask 022); a file it replaces does not
    keep its old mode.  A process killed with SIGKILL may leave its temporary file
    behind: :func:`remove_stale_temporaries` removes it.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp, fd = _create_temporary(path)
    try:
        with os.fdopen(fd, "wb" if binary else "w", encoding=None if binary else encoding) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file (UTF-8) atomically: :func:`atomic_write`."""
    with atomic_write(path) as fh:
        fh.write(text)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write a binary file atomically: :func:`atomic_write`."""
    with atomic_write(path, binary=True) as fh:
        fh.write(data)


def process_alive(pid: int) -> bool:
    """Whether a process with this pid exists (on this machine)."""
    if pid <= 0:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    except OSError:  # pragma: no cover - e.g. Windows without such a process
        return False
    return True


def remove_stale_temporaries(folder: str | Path) -> list[Path]:
    """Remove the temporary files of :func:`atomic_write` in ``folder`` whose writer is dead
    (left by a process killed while it wrote); returns what it removed."""
    removed = []
    try:
        entries = list(Path(folder).iterdir())
    except OSError:
        return removed
    for p in entries:
        m = TEMPORARY_NAME.match(p.name)
        if m is None or process_alive(int(m["pid"])) or not p.is_file():
            continue
        with suppress(FileNotFoundError):
            p.unlink()
            removed.append(p)
    return removed
