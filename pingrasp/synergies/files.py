"""Synergy files: read and write a :class:`~pingrasp.synergies.basis.SynergyBasis`.

Formats (chosen by suffix, see :func:`read_synergies`):

- ``.csv``: one row per joint, ``joint, mean_rad, pc1, ..., pcK`` (a header row
  is optional and, when present, must name these columns; ``#`` comment lines and
  blank lines are skipped);
- ``.npy``: an array (n, 1 + k) = [mean | components], the joint names from a
  sidecar ``<stem>.joints.txt`` (one per line) or the ``joint_names=`` argument;
- ``.npz``: arrays ``joint_names``, ``mean``, ``components`` (optional ``variance``);
- ``.mat`` or a directory: SynGrasp's own ``S_matrix.mat`` (variable ``S``) and
  ``qm.mat`` (variable ``qm``), whose rows are the joints :data:`SYNGRASP_JOINTS`.

A file that is not what its suffix says (an empty file, text named .npz, binary
bytes named .csv, an object array, a damaged .mat) is a one-line SynergyError
naming the file and what is wrong, never the parser's exception; the matrix read
is then checked as a :class:`SynergyBasis` (shapes, finite values).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..exceptions import SynergyError
from ..result import atomic_write, atomic_write_text
from .basis import SynergyBasis, fail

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


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def csv_header(k: int) -> list[str]:
    """The header of a CSV synergy file with k components: joint, mean_rad, pc1, ..., pcK."""
    return ["joint", CSV_MEAN_COLUMN] + [f"pc{j + 1}" for j in range(k)]


def _label(cell: str) -> str:
    return "".join(cell.split()).lower()  # "  Mean_Rad " and "PC 1" read as mean_rad, pc1


def _check_header(path: Path, lineno: int, cells: list[str]) -> None:
    """The header must be ``joint, mean_rad, pc1, ..., pcK`` (case and spaces aside)."""
    expected = csv_header(len(cells) - 2)
    for col, (cell, want) in enumerate(zip(cells, expected, strict=True), start=1):
        if _label(cell) != want:
            what = " (the mean posture)" if want == CSV_MEAN_COLUMN else ""
            raise fail(
                path,
                f"line {lineno}, column {col}: header label {cell!r} where {want!r}{what} is "
                f"expected; the header must read joint, {CSV_MEAN_COLUMN}, pc1, ..., "
                f"pc{len(cells) - 2}, this one reads: {', '.join(cells)}",
            )


def _csv_lines(path: Path):
    """(line number, cells) of the CSV's rows: blank and ``#`` lines skipped, cells stripped."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise fail(path, f"not a text (UTF-8) CSV file: {exc}") from None
    except OSError as exc:
        raise fail(path, f"cannot read: {exc.strerror or exc}") from None
    if "\x00" in text:
        line = text[: text.index("\x00")].count("\n") + 1
        raise fail(path, f"line {line}: a NUL byte: a binary file (or UTF-16 text), not a CSV")
    for lineno, line in enumerate(text.splitlines(), start=1):
        if line.strip() and not line.lstrip().startswith("#"):
            yield lineno, [c.strip() for c in next(csv.reader([line]))]


def _csv_values(path: Path, lineno: int, cells: list[str], header) -> list[float]:
    values = []
    for col, cell in enumerate(cells[1:], start=2):
        label = f"column {col}" + (f" ({header[col - 1]!r})" if header else "")
        if not cell:
            raise fail(path, f"line {lineno}, {label}: empty cell")
        try:
            v = float(cell)
        except ValueError:
            raise fail(path, f"line {lineno}, {label}: {cell!r} is not a number") from None
        if not math.isfinite(v):
            raise fail(path, f"line {lineno}, {label}: {cell!r} is not finite")
        values.append(v)
    return values


def _is_header(cells: list[str]) -> bool:
    return _label(cells[0]) == "joint" or not any(_is_number(c) for c in cells[1:])


def load_csv(path: str | Path) -> SynergyBasis:
    """Read ``joint, mean_rad, pc1, ..., pcK`` rows (the layout of santello_synergies.csv).

    A header row (its first cell ``joint``, or no number after it) is optional; when
    present it must read ``joint, mean_rad, pc1, ..., pcK`` (case and spaces
    aside).  Cells may carry surrounding whitespace; blank lines and lines starting
    with ``#`` are skipped.  A wrong header label, ragged rows, empty or non-numeric
    cells, NaN/inf, duplicate joint names and binary content are errors naming the
    file, line and column.  A CSV carries no variances.
    """
    path = Path(path)
    header: list[str] | None = None
    width, width_line = 0, 0
    names: list[str] = []
    rows: list[list[float]] = []
    first_line: dict[str, int] = {}
    for lineno, cells in _csv_lines(path):
        if not width:
            width, width_line = len(cells), lineno
            if width < 3:
                raise fail(
                    path,
                    f"line {lineno}: {width} column(s); expected joint, {CSV_MEAN_COLUMN}, "
                    "pc1, ..., pcK (at least 3 columns)",
                )
            if _is_header(cells):
                _check_header(path, lineno, cells)
                header = cells
                continue
        if len(cells) != width:
            raise fail(
                path,
                f"line {lineno}: {len(cells)} columns, but line {width_line} has {width} "
                "(ragged rows)",
            )
        name = cells[0]
        if not name:
            raise fail(path, f"line {lineno}, column 1: empty joint name")
        if header is None and not names and _is_number(name):
            raise fail(
                path,
                f"line {lineno}, column 1: {name!r} is a number; the first column must name "
                "the joint (layout: joint, mean_rad, pc1, ..., pcK)",
            )
        if name in first_line:
            raise fail(
                path,
                f"line {lineno}, column 1: duplicate joint name {name!r} "
                f"(first on line {first_line[name]})",
            )
        first_line[name] = lineno
        rows.append(_csv_values(path, lineno, cells, header))
        names.append(name)
    if not rows:
        what = "no data rows" if width else "the file is empty (no rows, or only comments)"
        raise fail(path, f"{what}; expected rows joint, mean_rad, pc1, ..., pcK")
    data = np.array(rows, dtype=float)
    return SynergyBasis(names, data[:, 0], data[:, 1:], None, str(path))


def _why(exc: BaseException) -> str:
    """An exception of a file parser as one short line: its type and message."""
    text = " ".join(str(exc).split())
    text = text if len(text) <= 160 else text[:157] + "..."
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _check_real(arr: np.ndarray, label: str, where) -> None:
    if arr.dtype.kind not in "biuf":  # bool, integers, floats
        raise fail(where, f"{label} of dtype {arr.dtype}; expected real numbers")


NPY_MAGIC, ZIP_MAGIC = b"\x93NUMPY", b"PK"


def _objects_refused(where, what: str) -> SynergyError:
    return fail(
        where,
        f"{what} holds Python objects (dtype object, a pickle), which pingrasp does not "
        "load; save real numbers (dtype float)",
    )


def _load_numpy(path: Path, what: str):
    """np.load without pickles: an array or an NpzFile; SynergyError naming the file otherwise.

    The first bytes say which: numpy's magic (an .npy array) or a zip's (an .npz).
    """
    try:
        with path.open("rb") as f:
            head = f.read(len(NPY_MAGIC))
    except OSError as exc:
        raise fail(path, f"cannot read: {exc.strerror or exc}") from None
    if not head:
        raise fail(path, f"the file is empty; expected {what}")
    if not (head.startswith(NPY_MAGIC) or head.startswith(ZIP_MAGIC)):
        raise fail(
            path,
            f"not {what}: its first bytes {head!r} are neither numpy's .npy header "
            f"({NPY_MAGIC!r}) nor a zip's ({ZIP_MAGIC!r}, .npz)",
        )
    try:
        return np.load(path, allow_pickle=False)
    except ValueError as exc:
        if "allow_pickle" in str(exc):  # an object array: it needs pickle, refused
            raise _objects_refused(path, "the array") from None
        raise fail(path, f"not {what}: {_why(exc)}") from None
    except Exception as exc:  # a parser of any bytes: EOFError, BadZipFile, ...
        raise fail(path, f"not {what}: {_why(exc)}") from None


def _npz_arrays(path: Path, archive) -> dict[str, np.ndarray]:
    data = {}
    with archive as z:
        for key in z.files:
            try:
                data[key] = z[key]
            except ValueError as exc:
                if "allow_pickle" in str(exc):
                    raise _objects_refused(path, f"array {key!r}") from None
                raise fail(path, f"array {key!r} is not readable: {_why(exc)}") from None
            except Exception as exc:  # a damaged member of the zip
                raise fail(path, f"array {key!r} is not readable: {_why(exc)}") from None
    return data


def _sidecar(path: Path) -> Path:
    return path.with_suffix(".joints.txt")


def _read_names(path: Path) -> list[str]:
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise fail(path, f"cannot read the joint names: {exc}") from None
    return [s.strip() for s in lines if s.strip() and not s.lstrip().startswith("#")]


def _check_names(names, n: int, where, what: str) -> list[str]:
    names = [str(x) for x in names]
    if len(names) != n:
        raise fail(where, f"{what} gives {len(names)} joint names, but the matrix has {n} rows")
    return names


def load_npy(path: str | Path, joint_names: list[str] | None = None) -> SynergyBasis:
    """Read an .npy array (n, 1 + k) = [mean | S]; joint names from the argument or the sidecar.

    The sidecar is ``<stem>.joints.txt`` beside the array, one joint name per line.
    """
    path = Path(path)
    arr = _load_numpy(path, "an .npy array")
    if not isinstance(arr, np.ndarray):
        arr.close()
        raise fail(path, "an .npz archive (zip), not an .npy array: name it .npz")
    if arr.ndim != 2 or arr.shape[1] < 2:
        raise fail(
            path,
            f"array of shape {arr.shape}; expected (n, 1 + k): the mean posture in column 0, "
            "then the k components",
        )
    _check_real(arr, "the array", path)
    n = arr.shape[0]
    if joint_names is not None:
        names = _check_names(joint_names, n, path, "joint_names=")
    else:
        side = _sidecar(path)
        if not side.is_file():
            raise fail(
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
    archive = _load_numpy(path, "an .npz archive")
    if isinstance(archive, np.ndarray):
        raise fail(path, "an .npy array, not an .npz archive (zip): name it .npy")
    data = _npz_arrays(path, archive)
    need = ["mean", "components"] + ([] if joint_names is not None else ["joint_names"])
    missing = [k for k in need if k not in data]
    if missing:
        raise fail(
            path,
            f"missing array(s) {missing}; an .npz synergy file holds joint_names, mean, "
            f"components (and optionally variance); this one holds {sorted(data)}",
        )
    mean = np.asarray(data["mean"])
    comps = np.asarray(data["components"])
    for label, a in (("mean", mean), ("components", comps)):
        _check_real(a, f"array {label!r}", path)
    mean = mean.reshape(-1)
    if comps.ndim != 2:
        raise fail(path, f"components of shape {comps.shape}; expected (n, k)")
    n = comps.shape[0]
    if joint_names is not None:
        names = _check_names(joint_names, n, path, "joint_names=")
    else:
        names = _check_names(np.asarray(data["joint_names"]).reshape(-1), n, path, "joint_names")
    variance = data.get("variance")
    if variance is not None:
        _check_real(np.asarray(variance), "array 'variance'", path)
    return SynergyBasis(names, mean, comps, variance, str(path))


def _loadmat(path: Path, var: str) -> np.ndarray:
    import scipy.io

    if not path.is_file():
        raise fail(path, f"SynGrasp file not found (expected beside its partner, variable {var})")
    try:
        data = scipy.io.loadmat(str(path))
    except NotImplementedError as exc:  # MATLAB v7.3 = HDF5
        raise fail(
            path,
            f"cannot read this MATLAB file ({exc}); save it in the v7 format: "
            f"save('{path.name}', '{var}', '-v7')",
        ) from None
    except OSError as exc:
        if exc.strerror:
            raise fail(path, f"cannot read: {exc.strerror}") from None
        raise fail(path, f"not a readable MATLAB .mat file ({_why(exc)})") from None
    except Exception as exc:  # scipy's parser on any bytes: IndexError, MatReadError, ...
        raise fail(path, f"not a readable MATLAB .mat file ({_why(exc)})") from None
    if var not in data:
        found = sorted(k for k in data if not k.startswith("__"))
        raise fail(path, f"no variable {var!r} in this .mat file; it holds {found}")
    arr = np.asarray(data[var])
    if not np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.complexfloating):
        raise fail(path, f"variable {var!r} of type {arr.dtype}; expected a real matrix")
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
            raise fail(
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
            raise fail(s_path, "file not found")
        try:
            names_in = {v[0] for v in scipy.io.whosmat(str(s_path))}
        except Exception:  # not readable: _loadmat below says why, naming the file
            names_in = set()
        q_path = s_path if MAT_QM_VAR in names_in else s_path.parent / MAT_QM_FILE
    S = _loadmat(s_path, MAT_S_VAR)
    qm = _loadmat(q_path, MAT_QM_VAR)
    if S.ndim != 2:
        raise fail(s_path, f"{MAT_S_VAR} has shape {S.shape}; expected (n joints, k synergies)")
    n = S.shape[0]
    if S.shape[1] == qm.size != n:
        raise fail(
            s_path,
            f"{MAT_S_VAR} has shape {S.shape} and {MAT_QM_VAR} {qm.size} values: {MAT_S_VAR} "
            f"looks transposed (its rows must be the joints: save {MAT_S_VAR}' instead)",
        )
    if qm.ndim > 2 or (qm.ndim == 2 and 1 not in qm.shape) or qm.size != n:
        raise fail(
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
        raise fail(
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
        raise fail(path, "synergy matrix file not found")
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
    raise fail(
        path,
        f"unknown synergy file format {path.suffix or '(no suffix)'!r}; supported: "
        f"{', '.join(SUFFIXES)} or a folder with SynGrasp's {MAT_S_FILE} and {MAT_QM_FILE}",
    )


def save_synergies(basis: SynergyBasis, path: str | Path) -> Path:
    """Write a basis as .csv (``joint, mean_rad, pc1..pcK``; exact round trip), .npz or .npy.

    The CSV holds no variances (use .npz to keep them); .npy writes the array
    [mean | S] and the joint names to the sidecar ``<stem>.joints.txt``.
    """
    path = Path(path).expanduser()
    suffix = path.suffix.lower()
    if suffix == ".csv":
        k = basis.n_components
        with atomic_write(path) as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(csv_header(k))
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
        with atomic_write(path, binary=True) as f:
            np.savez(f, **arrays)
    elif suffix == ".npy":
        with atomic_write(path, binary=True) as f:
            np.save(f, np.column_stack([basis.mean, basis.components]))
        atomic_write_text(_sidecar(path), "\n".join(basis.joint_names) + "\n")
    else:
        raise fail(path, f"cannot write synergy format {path.suffix!r}; use .csv, .npz or .npy")
    return path
