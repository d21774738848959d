"""Postural synergies: a synergy matrix (eigen-postures) read from a file and mapped onto a hand.

A synergy basis is a mean posture ``qm`` (n,) [rad] and a matrix ``S`` (n, k)
whose columns are the eigen-postures (principal components of measured grasp
postures), ordered by decreasing variance.  With the first ``n_z`` columns, a
posture and an increment of the hand's joint angles are (paper, §2.1)::

    q = qm + S[:, :n_z] z          (a posture, z in R^n_z)
    u = S[:, :n_z] z               (Eq. (2): an increment u_{n+1} = S z_{n+1})
    q_{n+1} = F_d(S z_{n+1}, q_n)  (Eq. (3))

so the synergy amplitudes ``z`` [rad] replace the joint angles as unknowns.

pingrasp does not ship Santello's synergy matrix (M. Santello, M. Flanders,
J. F. Soechting, "Postural hand synergies for tool use", J. Neurosci. 18(23),
1998): it is data of the SynGrasp MATLAB toolbox (``SGsantelloSynergies``); the
user points pingrasp at a copy of it (or at any other matrix) through a path
argument, the scenario file, or the environment variable ``PINGRASP_SYNERGIES``.
Failing those, a hand's spec may name its own default basis (``[synergies]
default = FILE``): pingrasp's hands ship the bases derived from their own grasps
(:mod:`pingrasp.derive`), whose rows are the hand's joints (see
:func:`load_synergies` and :func:`map_onto_hand`).

File formats (chosen by suffix, see :func:`read_synergies`):

- ``.csv``: one row per joint, ``joint, mean_rad, pc1, ..., pcK`` (a header row
  is optional, ``#`` comment lines and blank lines are skipped);
- ``.npy``: an array (n, 1 + k) = [mean | components], the joint names from a
  sidecar ``<stem>.joints.txt`` (one per line) or the ``joint_names=`` argument;
- ``.npz``: arrays ``joint_names``, ``mean``, ``components`` (optional ``variance``);
- ``.mat`` or a directory: SynGrasp's own ``S_matrix.mat`` (variable ``S``) and
  ``qm.mat`` (variable ``qm``), whose rows are the joints :data:`SYNGRASP_JOINTS`.

A matrix is defined on the joints of the hand it was measured on; the hand
spec's ``[synergy_map]`` says how each joint of a pingrasp hand reads a joint of
the matrix, ``q_hand = sign * q_synergy + offset`` [rad], and
:func:`map_onto_hand` turns the basis into one over the hand's joint
coordinates.  A basis whose rows are all joints of the hand itself (a derived
basis) maps one to one, without the ``[synergy_map]``.  No joint of a particular
hand is named in this module.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import SynergyError, listing

if TYPE_CHECKING:  # pragma: no cover
    from ..model.hand import Hand, HandSpec

ENV_VAR = "PINGRASP_SYNERGIES"

# The row order of SynGrasp's synergy files (S_matrix.mat, qm.mat): the 20 joints
# of the toolbox's paradigmatic hand (SGparadigmatic), per finger thumb, index,
# middle, ring, little, four joints each.  .mat files carry no joint names, so this
# is a fact of the toolbox's file format (named here by anatomy, as the `joint`
# column of shared/data/santello_synergies.csv), not a hand of pingrasp: pingrasp's
# hands reach these names through their spec's [synergy_map].
SYNGRASP_JOINTS: tuple[str, ...] = (
    "thumb_cmc_abduction",
    "thumb_cmc_flexion",
    "thumb_mcp_flexion",
    "thumb_ip_flexion",
    "index_mcp_abduction",
    "index_mcp_flexion",
    "index_pip_flexion",
    "index_dip_flexion",
    "middle_mcp_abduction",
    "middle_mcp_flexion",
    "middle_pip_flexion",
    "middle_dip_flexion",
    "ring_mcp_abduction",
    "ring_mcp_flexion",
    "ring_pip_flexion",
    "ring_dip_flexion",
    "little_mcp_abduction",
    "little_mcp_flexion",
    "little_pip_flexion",
    "little_dip_flexion",
)

# SynGrasp's file and variable names ([qm, S] = SGsantelloSynergies loads these).
MAT_S_FILE, MAT_S_VAR = "S_matrix.mat", "S"
MAT_QM_FILE, MAT_QM_VAR = "qm.mat", "qm"

CSV_MEAN_COLUMN = "mean_rad"
SUFFIXES = (".csv", ".npy", ".npz", ".mat")

MISSING_MATRIX_HELP = f"""\
no synergy matrix given. pingrasp does not ship Santello's synergy matrix: it is data \
of the SynGrasp MATLAB toolbox (function SGsantelloSynergies, which loads the files \
{MAT_S_FILE} and {MAT_QM_FILE} of SynGrasp's utils folder), after M. Santello, \
M. Flanders and J. F. Soechting, "Postural hand synergies for tool use", \
J. Neurosci. 18(23), 1998.
Use SynGrasp's {MAT_S_FILE} and {MAT_QM_FILE} as they are (give their folder), or \
export them in MATLAB with SynGrasp on the path:
    [qm, S] = SGsantelloSynergies;   % S: 20 x 15 eigen-postures, qm: mean posture [rad]
    save('{MAT_S_FILE}', 'S'); save('{MAT_QM_FILE}', 'qm');
(or write a CSV with columns joint, {CSV_MEAN_COLUMN}, pc1, ..., pc15).
Then point pingrasp at the file or folder in one of three ways:
  1. pass its path explicitly (load_synergies(path), or the command-line option);
  2. give it as the synergies value in the scenario file;
  3. set the environment variable {ENV_VAR}=/path/to/it.
Or derive a basis from the hand's own grasps (pingrasp synergies derive --hand URDF \
--out FILE) and name it in the hand's spec: [synergies] default = "FILE".
"""


def _fail(where, reason: str) -> SynergyError:
    return SynergyError(f"{where}: {reason}")


def _check_nz(n_z, k: int, where) -> int:
    if isinstance(n_z, bool) or not isinstance(n_z, (int, np.integer)):
        raise _fail(where, f"n_z = {n_z!r} must be an integer in 1..{k}")
    n_z = int(n_z)
    if not 1 <= n_z <= k:
        raise _fail(
            where,
            f"n_z = {n_z} synergies requested, but the matrix has {k} components: "
            f"n_z must be in 1..{k}",
        )
    return n_z


def _posture(mean: np.ndarray, S: np.ndarray, z, where) -> np.ndarray:
    z = np.asarray(z, dtype=float)
    k = S.shape[1]
    if z.ndim != 1 or not 1 <= z.shape[0] <= k:
        raise _fail(where, f"z must be a vector of 1..{k} synergy amplitudes, got shape {z.shape}")
    return mean + S[:, : z.shape[0]] @ z


# -- the basis ----------------------------------------------------------------------------------


@dataclass(eq=False)
class SynergyBasis:
    """A synergy matrix on the joints of the hand it was measured on.

    ``joint_names`` (n) name the rows; ``mean`` (n,) is the mean posture ``qm``
    [rad]; ``components`` (n, k) is ``S``, its columns the eigen-postures ordered
    by decreasing variance; ``variance`` (k,) the variance (eigenvalue) of each
    component if the file gives it, else None; ``source`` the file read (or a
    description).  A posture is ``q = qm + S[:, :n_z] z`` [rad], an increment
    ``u = S[:, :n_z] z`` (paper Eq. (2)).
    """

    joint_names: list[str]
    mean: np.ndarray
    components: np.ndarray
    variance: np.ndarray | None = None
    source: str = "<synergy basis>"

    def __post_init__(self) -> None:
        where = self.source
        self.joint_names = [str(n) for n in self.joint_names]
        self.mean = np.array(self.mean, dtype=float)
        self.components = np.array(self.components, dtype=float)
        n = len(self.joint_names)
        if n == 0:
            raise _fail(where, "the synergy matrix has no rows (no joint names)")
        if self.mean.shape != (n,):
            raise _fail(where, f"mean has shape {self.mean.shape}, expected ({n},) for {n} joints")
        if self.components.ndim != 2 or self.components.shape[0] != n:
            raise _fail(where, f"components have shape {self.components.shape}, expected ({n}, k)")
        if self.components.shape[1] < 1:
            raise _fail(where, "the synergy matrix has no components (columns)")
        blank = [i + 1 for i, name in enumerate(self.joint_names) if not name.strip()]
        if blank:
            raise _fail(where, f"empty joint name in row(s) {blank}")
        seen: dict[str, int] = {}
        for i, name in enumerate(self.joint_names):
            if name in seen:
                raise _fail(
                    where, f"duplicate joint name {name!r} (rows {seen[name] + 1} and {i + 1})"
                )
            seen[name] = i
        for label, arr in (("mean", self.mean), ("components", self.components)):
            bad = np.argwhere(~np.isfinite(arr))
            if bad.size:
                r = int(bad[0][0])
                raise _fail(
                    where, f"{label} of joint {self.joint_names[r]!r} is not finite ({arr[r]})"
                )
        if self.variance is not None:
            self.variance = np.array(self.variance, dtype=float).reshape(-1)
            k = self.components.shape[1]
            if self.variance.shape != (k,):
                raise _fail(where, f"variance has {self.variance.size} entries, expected {k}")
            if not np.all(np.isfinite(self.variance)):
                raise _fail(where, "variance has non-finite entries")
            tol = 1e-12 * max(1.0, float(np.max(np.abs(self.variance))))
            up = np.nonzero(np.diff(self.variance) > tol)[0]
            if up.size:
                i = int(up[0])
                raise _fail(
                    where,
                    f"components are not ordered by decreasing variance: component {i + 2} "
                    f"has variance {self.variance[i + 1]} > {self.variance[i]} "
                    f"of component {i + 1}",
                )

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def n_components(self) -> int:
        """k, the number of eigen-postures (columns of S)."""
        return self.components.shape[1]

    def row(self, joint: str) -> int:
        """Row of a joint of the matrix."""
        try:
            return self.joint_names.index(joint)
        except ValueError:
            raise _fail(
                self.source,
                f"no joint named {joint!r} in the synergy matrix; its joints: "
                f"{listing(self.joint_names, 8)}",
            ) from None

    def select(self, n_z: int) -> np.ndarray:
        """The first n_z eigen-postures, S[:, :n_z] (n, n_z); n_z in 1..k."""
        return self.components[:, : _check_nz(n_z, self.n_components, self.source)]

    def posture(self, z) -> np.ndarray:
        """q = qm + S[:, :len(z)] z [rad] on the matrix's joints."""
        return _posture(self.mean, self.components, z, self.source)


# -- reading files ------------------------------------------------------------------------------


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def load_csv(path: str | Path) -> SynergyBasis:
    """Read ``joint, mean_rad, pc1, ..., pcK`` rows (the layout of santello_synergies.csv).

    A header row (recognised by a non-numeric second cell) is optional; cells may
    carry surrounding whitespace; blank lines and lines starting with ``#`` are
    skipped.  Ragged rows, empty or non-numeric cells, NaN/inf and duplicate joint
    names are errors naming the file, line and column.  A CSV carries no variances.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _fail(path, f"not a text (UTF-8) CSV file: {exc}") from None
    except OSError as exc:
        raise _fail(path, f"cannot read: {exc.strerror or exc}") from None
    header: list[str] | None = None
    width: int | None = None
    width_line = 0
    names: list[str] = []
    rows: list[list[float]] = []
    first_line: dict[str, int] = {}
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = [c.strip() for c in next(csv.reader([line]))]
        if width is None:
            width, width_line = len(cells), lineno
            if width < 3:
                raise _fail(
                    path,
                    f"line {lineno}: {width} column(s); expected joint, {CSV_MEAN_COLUMN}, "
                    "pc1, ..., pcK (at least 3 columns)",
                )
            if not any(_is_number(c) for c in cells[1:]):  # a header row
                header = cells
                continue
        if len(cells) != width:
            raise _fail(
                path,
                f"line {lineno}: {len(cells)} columns, but line {width_line} has {width} "
                "(ragged rows)",
            )
        name = cells[0]
        if not name:
            raise _fail(path, f"line {lineno}, column 1: empty joint name")
        if header is None and not names and _is_number(name):
            raise _fail(
                path,
                f"line {lineno}, column 1: {name!r} is a number; the first column must name "
                "the joint (layout: joint, mean_rad, pc1, ..., pcK)",
            )
        if name in first_line:
            raise _fail(
                path,
                f"line {lineno}, column 1: duplicate joint name {name!r} "
                f"(first on line {first_line[name]})",
            )
        first_line[name] = lineno
        values = []
        for col, cell in enumerate(cells[1:], start=2):
            label = f"column {col}" + (f" ({header[col - 1]!r})" if header else "")
            if not cell:
                raise _fail(path, f"line {lineno}, {label}: empty cell")
            try:
                v = float(cell)
            except ValueError:
                raise _fail(path, f"line {lineno}, {label}: {cell!r} is not a number") from None
            if not math.isfinite(v):
                raise _fail(path, f"line {lineno}, {label}: {cell!r} is not finite")
            values.append(v)
        names.append(name)
        rows.append(values)
    if not rows:
        raise _fail(path, "no data rows (expected joint, mean_rad, pc1, ..., pcK)")
    data = np.array(rows, dtype=float)
    return SynergyBasis(names, data[:, 0], data[:, 1:], None, str(path))


def _sidecar(path: Path) -> Path:
    return path.with_suffix(".joints.txt")


def _read_names(path: Path) -> list[str]:
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise _fail(path, f"cannot read the joint names: {exc}") from None
    return [s.strip() for s in lines if s.strip() and not s.lstrip().startswith("#")]


def _check_names(names, n: int, where, what: str) -> list[str]:
    names = [str(x) for x in names]
    if len(names) != n:
        raise _fail(where, f"{what} gives {len(names)} joint names, but the matrix has {n} rows")
    return names


def load_npy(path: str | Path, joint_names: list[str] | None = None) -> SynergyBasis:
    """Read an .npy array (n, 1 + k) = [mean | S]; joint names from the argument or the sidecar.

    The sidecar is ``<stem>.joints.txt`` beside the array, one joint name per line.
    """
    path = Path(path)
    try:
        arr = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise _fail(path, f"not a readable .npy array: {exc}") from None
    if not isinstance(arr, np.ndarray) or arr.ndim != 2 or arr.shape[1] < 2:
        raise _fail(
            path,
            f"array of shape {getattr(arr, 'shape', '?')}; expected (n, 1 + k): the mean "
            "posture in column 0, then the k components",
        )
    if not np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.complexfloating):
        raise _fail(path, f"array of dtype {arr.dtype}; expected real numbers")
    n = arr.shape[0]
    if joint_names is not None:
        names = _check_names(joint_names, n, path, "joint_names=")
    else:
        side = _sidecar(path)
        if not side.is_file():
            raise _fail(
                path,
                f"an .npy array carries no joint names: write them to {side} (one per line, "
                "in row order) or pass joint_names=",
            )
        names = _check_names(_read_names(side), n, side, "the sidecar")
    return SynergyBasis(names, arr[:, 0], arr[:, 1:], None, str(path))


def load_npz(path: str | Path, joint_names: list[str] | None = None) -> SynergyBasis:
    """Read an .npz with arrays ``joint_names``, ``mean``, ``components`` (and ``variance``).

    ``variance`` is optional; ``joint_names=`` overrides the names in the archive.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise _fail(path, f"not a readable .npz archive: {exc}") from None
    need = ["mean", "components"] + ([] if joint_names is not None else ["joint_names"])
    missing = [k for k in need if k not in data]
    if missing:
        raise _fail(
            path,
            f"missing array(s) {missing}; an .npz synergy file holds joint_names, mean, "
            f"components (and optionally variance); this one holds {sorted(data)}",
        )
    mean = np.asarray(data["mean"])
    comps = np.asarray(data["components"])
    for label, a in (("mean", mean), ("components", comps)):
        if not np.issubdtype(a.dtype, np.number) or np.issubdtype(a.dtype, np.complexfloating):
            raise _fail(path, f"array {label!r} of dtype {a.dtype}; expected real numbers")
    mean = mean.reshape(-1)
    if comps.ndim != 2:
        raise _fail(path, f"components of shape {comps.shape}; expected (n, k)")
    n = comps.shape[0]
    if joint_names is not None:
        names = _check_names(joint_names, n, path, "joint_names=")
    else:
        names = _check_names(np.asarray(data["joint_names"]).reshape(-1), n, path, "joint_names")
    variance = data.get("variance")
    return SynergyBasis(names, mean, comps, variance, str(path))


def _loadmat(path: Path, var: str) -> np.ndarray:
    import scipy.io

    if not path.is_file():
        raise _fail(path, f"SynGrasp file not found (expected beside its partner, variable {var})")
    try:
        data = scipy.io.loadmat(str(path))
    except NotImplementedError as exc:  # MATLAB v7.3 = HDF5
        raise _fail(
            path,
            f"cannot read this MATLAB file ({exc}); save it in the v7 format: "
            f"save('{path.name}', '{var}', '-v7')",
        ) from None
    except (OSError, ValueError, TypeError) as exc:
        raise _fail(path, f"not a readable MATLAB .mat file: {exc}") from None
    if var not in data:
        found = sorted(k for k in data if not k.startswith("__"))
        raise _fail(path, f"no variable {var!r} in this .mat file; it holds {found}")
    arr = np.asarray(data[var])
    if not np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.complexfloating):
        raise _fail(path, f"variable {var!r} of type {arr.dtype}; expected a real matrix")
    return arr.astype(float)


def load_mat(
    path: str | Path,
    qm_path: str | Path | None = None,
    *,
    joint_names: list[str] | None = None,
) -> SynergyBasis:
    """Read SynGrasp's ``S_matrix.mat`` (variable ``S``, n x k) and ``qm.mat`` (``qm``, n values).

    ``path`` is the folder holding both, or either file (the other is looked for
    beside it), or ``S_matrix.mat`` with ``qm_path`` given.  A single .mat holding
    both ``S`` and ``qm`` also works.  The rows are named ``joint_names`` or, by
    default, :data:`SYNGRASP_JOINTS` (SynGrasp's paradigmatic-hand order, n = 20).
    """
    path = Path(path)
    if path.is_dir():
        s_path = path / MAT_S_FILE
        if not s_path.is_file():
            found = sorted(p.name for p in path.glob("*.mat"))
            raise _fail(
                path,
                f"no {MAT_S_FILE} in this folder (a SynGrasp synergy folder holds "
                f"{MAT_S_FILE} and {MAT_QM_FILE}); .mat files here: {found or 'none'}",
            )
        q_path = Path(qm_path) if qm_path is not None else path / MAT_QM_FILE
    elif path.name == MAT_QM_FILE and qm_path is None:
        s_path, q_path = path.parent / MAT_S_FILE, path
    else:
        s_path = path
        q_path = Path(qm_path) if qm_path is not None else None
    import scipy.io

    if q_path is None:  # a file named otherwise: S and qm in it, or qm.mat beside it
        if not s_path.is_file():
            raise _fail(s_path, "file not found")
        try:
            names_in = {v[0] for v in scipy.io.whosmat(str(s_path))}
        except (NotImplementedError, OSError, ValueError, TypeError):
            names_in = set()
        q_path = s_path if MAT_QM_VAR in names_in else s_path.parent / MAT_QM_FILE
    S = _loadmat(s_path, MAT_S_VAR)
    qm = _loadmat(q_path, MAT_QM_VAR)
    if S.ndim != 2:
        raise _fail(s_path, f"{MAT_S_VAR} has shape {S.shape}; expected (n joints, k synergies)")
    n = S.shape[0]
    if qm.ndim > 2 or (qm.ndim == 2 and 1 not in qm.shape) or qm.size != n:
        raise _fail(
            q_path,
            f"{MAT_QM_VAR} has shape {qm.shape}; expected {n} x 1 or 1 x {n} (n = {n}, the rows "
            f"of {MAT_S_VAR})",
        )
    where = f"{s_path} + {q_path}" if q_path != s_path else str(s_path)
    if joint_names is not None:
        names = _check_names(joint_names, n, where, "joint_names=")
    elif n == len(SYNGRASP_JOINTS):
        names = list(SYNGRASP_JOINTS)
    else:
        raise _fail(
            where,
            f"{MAT_S_VAR} has {n} rows, but SynGrasp's paradigmatic hand has "
            f"{len(SYNGRASP_JOINTS)} joints; .mat files carry no joint names, so pass "
            "joint_names= (in row order)",
        )
    return SynergyBasis(names, qm.reshape(-1), S, None, where)


def read_synergies(path: str | Path, *, joint_names: list[str] | None = None) -> SynergyBasis:
    """Read a synergy file, its format chosen by suffix (.csv, .npy, .npz, .mat or a folder)."""
    path = Path(path).expanduser()
    if not path.exists():
        raise _fail(path, "synergy matrix file not found")
    if path.is_dir():
        return load_mat(path, joint_names=joint_names)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        basis = load_csv(path)
        if joint_names is not None:
            names = _check_names(joint_names, basis.n_joints, path, "joint_names=")
            basis = SynergyBasis(names, basis.mean, basis.components, None, basis.source)
        return basis
    if suffix == ".npy":
        return load_npy(path, joint_names)
    if suffix == ".npz":
        return load_npz(path, joint_names)
    if suffix == ".mat":
        return load_mat(path, joint_names=joint_names)
    raise _fail(
        path,
        f"unknown synergy file format {path.suffix or '(no suffix)'!r}; supported: "
        f"{', '.join(SUFFIXES)} or a folder with SynGrasp's {MAT_S_FILE} and {MAT_QM_FILE}",
    )


# -- where the matrix comes from ----------------------------------------------------------------


def hand_spec_of(hand: Hand | HandSpec | str | Path | None) -> HandSpec | None:
    """The spec of ``hand``: a Hand, a HandSpec, or a built-in name / URDF / spec path.

    A URDF path finds its spec beside it (``<stem>.toml``), as :class:`Hand` does;
    None when there is none.
    """
    from ..model.hand import Hand, HandSpec, resolve_hand_path

    if hand is None:
        return None
    if isinstance(hand, Hand):
        return hand.spec
    if isinstance(hand, HandSpec):
        return hand
    path = resolve_hand_path(hand)
    spec = path if path.suffix == ".toml" else path.with_suffix(".toml")
    return HandSpec.load(spec) if spec.is_file() else None


def default_synergy_path(hand: Hand | HandSpec | str | Path | None) -> Path | None:
    """The hand's default basis (its spec's ``[synergies] default``), or None if it names none.

    ``hand``: as :func:`hand_spec_of`.  A default the spec names but that does not
    exist is a SynergyError naming the spec.
    """
    spec = hand_spec_of(hand)
    if spec is None or spec.default_synergies is None:
        return None
    p = Path(spec.default_synergies)
    if not p.exists():
        raise _fail(
            p,
            f"the hand's default synergy basis (the [synergies] default of {spec.path}) "
            "is not there: no such file",
        )
    return p


def find_synergies(
    path: str | Path | None = None,
    scenario_value: str | Path | None = None,
    *,
    hand: Hand | HandSpec | str | Path | None = None,
) -> Path | None:
    """The synergy file to use, or None when none is given (the caller runs the full model).

    Resolution order: the explicit ``path``; then ``scenario_value`` (the scenario
    file's value, which the caller resolves against the scenario's folder; an empty
    string counts as not given); then the environment variable ``PINGRASP_SYNERGIES``
    (empty counts as unset); then, when ``hand`` is given (a Hand, HandSpec, or a
    built-in name / URDF / spec path), the hand's default basis named by its spec
    (:func:`default_synergy_path`).  A given path that does not exist is a
    SynergyError naming it and where it came from.
    """
    if path is not None and str(path).strip() == "":
        raise SynergyError("synergy matrix path: an empty path was given")
    env = os.environ.get(ENV_VAR, "")
    for value, origin in (
        (path, "the path given"),
        (scenario_value, "the scenario's synergies value"),
        (env, f"environment variable {ENV_VAR}"),
    ):
        if value is None or str(value).strip() == "":
            continue
        p = Path(str(value).strip()).expanduser()
        if not p.exists():
            raise _fail(p, f"synergy matrix not found (from {origin}): no such file or folder")
        return p
    return default_synergy_path(hand)


def load_synergies(
    path: str | Path | None = None,
    *,
    scenario_value: str | Path | None = None,
    joint_names: list[str] | None = None,
    hand: Hand | HandSpec | str | Path | None = None,
) -> SynergyBasis:
    """Load the synergy matrix: ``path``, else the scenario's value, else $PINGRASP_SYNERGIES,
    else the default basis of ``hand`` (named by its spec; see :func:`find_synergies`).

    When none is found this raises a SynergyError that explains where Santello's
    matrix comes from (SynGrasp's ``SGsantelloSynergies``), how to point pingrasp
    at it, and how to derive a hand's own basis; callers that fall back to the full
    joint model use :func:`find_synergies` instead.
    """
    found = find_synergies(path, scenario_value, hand=hand)
    if found is None:
        raise SynergyError(MISSING_MATRIX_HELP.rstrip())
    return read_synergies(found, joint_names=joint_names)


# -- writing files ------------------------------------------------------------------------------


def save_synergies(basis: SynergyBasis, path: str | Path) -> Path:
    """Write a basis as .csv (``joint, mean_rad, pc1..pcK``; exact round trip), .npz or .npy.

    The CSV holds no variances (use .npz to keep them); .npy writes the array
    [mean | S] and the joint names to the sidecar ``<stem>.joints.txt``.
    """
    path = Path(path).expanduser()
    suffix = path.suffix.lower()
    if suffix == ".csv":
        k = basis.n_components
        with path.open("w", newline="", encoding="utf-8") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["joint", CSV_MEAN_COLUMN] + [f"pc{j + 1}" for j in range(k)])
            for i, name in enumerate(basis.joint_names):
                values = [basis.mean[i], *basis.components[i]]
                w.writerow([name] + [repr(float(v)) for v in values])
    elif suffix == ".npz":
        arrays = {
            "joint_names": np.array(basis.joint_names, dtype=str),
            "mean": basis.mean,
            "components": basis.components,
        }
        if basis.variance is not None:
            arrays["variance"] = basis.variance
        with path.open("wb") as f:
            np.savez(f, **arrays)
    elif suffix == ".npy":
        with path.open("wb") as f:
            np.save(f, np.column_stack([basis.mean, basis.components]))
        _sidecar(path).write_text("\n".join(basis.joint_names) + "\n", encoding="utf-8")
    else:
        raise _fail(path, f"cannot write synergy format {path.suffix!r}; use .csv, .npz or .npy")
    return path


# -- onto a hand --------------------------------------------------------------------------------


@dataclass(eq=False)
class MappedSynergies:
    """A synergy basis over a hand's joint coordinates (``hand.n_joints`` rows, v order).

    ``S`` (n_joints, k) and ``mean`` (n_joints,) [rad]: for a hand joint j that the
    spec's ``[synergy_map]`` maps to matrix joint r with ``sign`` and ``offset``,
    ``S[j] = sign * S_matrix[r]`` and ``mean[j] = sign * qm[r] + offset``, so that
    ``q_hand = mean + S[:, :n_z] z`` and increments ``u = S[:, :n_z] z`` (Eq. (2)).
    Hand joints the matrix does not reach (``unmapped``) have zero rows: they keep
    their initial value, ``mean`` there being the hand's rest posture.  Matrix
    joints no hand joint reads are ``dropped``.
    """

    S: np.ndarray
    mean: np.ndarray
    dropped: list[str] = field(default_factory=list)
    unmapped: list[str] = field(default_factory=list)
    basis: SynergyBasis | None = None
    hand_joints: list[str] = field(default_factory=list)

    @property
    def n_components(self) -> int:
        return self.S.shape[1]

    @property
    def _where(self) -> str:
        return self.basis.source if self.basis is not None else "<mapped synergies>"

    def select(self, n_z: int) -> np.ndarray:
        """S[:, :n_z] over the hand's joint coordinates (n_joints, n_z); n_z in 1..k."""
        return self.S[:, : _check_nz(n_z, self.n_components, self._where)]

    def posture(self, z) -> np.ndarray:
        """Joint coordinates q = mean + S[:, :len(z)] z [rad]."""
        return _posture(self.mean, self.S, z, self._where)


def is_hand_basis(basis: SynergyBasis, hand: Hand) -> bool:
    """Whether every row of the basis names a joint of the hand (a basis of the hand itself)."""
    names = set(hand.joint_names)
    return all(name in names for name in basis.joint_names)


def map_onto_hand(basis: SynergyBasis, hand: Hand) -> MappedSynergies:
    """Map a basis onto ``hand``'s joint coordinates through ``hand.spec.synergy_map``.

    A basis whose rows all name joints of the hand (e.g. one derived from its own
    grasps, :mod:`pingrasp.derive`) maps one to one: row ``joint`` goes to that
    joint, sign +1, offset 0, whatever the ``[synergy_map]`` says (the map is for
    matrices measured on another hand).  Otherwise: two hand joints may read the
    same matrix joint (its row is copied).  A hand joint that is not in the map, or
    whose synergy joint the matrix lacks, gets a zero row and is listed in
    ``unmapped``; matrix joints no hand joint reads are listed in ``dropped``.  If
    no hand joint reads any matrix joint, SynergyError.
    """
    n, k = hand.n_joints, basis.n_components
    S = np.zeros((n, k))
    mean = np.array(hand.rest_posture(), dtype=float)
    rows = {name: i for i, name in enumerate(basis.joint_names)}
    if is_hand_basis(basis, hand):
        unmapped = []
        for joint in hand.joint_names:
            if joint not in rows:
                unmapped.append(joint)
                continue
            j = hand.v_index(joint, "synergy basis")
            S[j] = basis.components[rows[joint]]
            mean[j] = basis.mean[rows[joint]]
        return MappedSynergies(S, mean, [], unmapped, basis, list(hand.joint_names))
    smap = hand.spec.synergy_map
    used: set[str] = set()
    unmapped: list[str] = []
    for joint in hand.joint_names:
        link = smap.get(joint)
        if link is None or link.synergy not in rows:
            unmapped.append(joint)
            continue
        r, j = rows[link.synergy], hand.v_index(joint, "[synergy_map]")
        S[j] = link.sign * basis.components[r]
        mean[j] = link.sign * basis.mean[r] + link.offset
        used.add(link.synergy)
    if not used:
        where = hand.spec.path if hand.spec.path is not None else hand.urdf_path
        targets = sorted({link.synergy for link in smap.values()})
        raise _fail(
            where,
            f"the hand's spec has no [synergy_map] entries matching the synergy matrix's joint "
            f"names ({basis.source}); the spec maps to: {listing(targets, 5)}; the matrix has: "
            f"{listing(basis.joint_names, 5)}",
        )
    dropped = [name for name in basis.joint_names if name not in used]
    return MappedSynergies(S, mean, dropped, unmapped, basis, list(hand.joint_names))
