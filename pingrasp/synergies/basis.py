"""SynergyBasis: a synergy matrix (mean posture qm, eigen-postures S) on the joints it names.

A synergy basis is a mean posture ``qm`` (n,) [rad] and a matrix ``S`` (n, k)
whose columns are the eigen-postures (principal components of measured grasp
postures), ordered by decreasing variance.  With the first ``n_z`` columns, a
posture and an increment of the hand's joint angles are (paper, §2.1)::

    q = qm + S[:, :n_z] z          (a posture, z in R^n_z)
    u = S[:, :n_z] z               (Eq. (2): an increment u_{n+1} = S z_{n+1})
    q_{n+1} = F_d(S z_{n+1}, q_n)  (Eq. (3))

so the synergy amplitudes ``z`` [rad] replace the joint angles as unknowns.
A basis is checked when it is made: real finite numbers, one row per named joint;
:meth:`SynergyBasis.check_independent` checks that its columns are linearly
independent (each eigen-posture a new direction, so that ``z`` is unique;
:data:`RANK_RTOL`), as every solve does when it maps the basis onto its hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import SynergyError, listing


def fail(where, reason: str) -> SynergyError:
    return SynergyError(f"{where}: {reason}")


def checked_n_z(n_z, k: int, where) -> int:
    if isinstance(n_z, bool) or not isinstance(n_z, (int, np.integer)):
        raise fail(where, f"n_z = {n_z!r} must be an integer in 1..{k}")
    n_z = int(n_z)
    if not 1 <= n_z <= k:
        raise fail(
            where,
            f"n_z = {n_z} synergies requested, but the matrix has {k} components: "
            f"n_z must be in 1..{k}",
        )
    return n_z


def posture_of(mean: np.ndarray, S: np.ndarray, z, where) -> np.ndarray:
    z = np.asarray(z, dtype=float)
    k = S.shape[1]
    if z.ndim != 1 or not 1 <= z.shape[0] <= k:
        raise fail(where, f"z must be a vector of 1..{k} synergy amplitudes, got shape {z.shape}")
    return mean + S[:, : z.shape[0]] @ z


# Components are linearly dependent when a column adds less than this fraction of the
# matrix's largest singular value as a new direction (a duplicated column, a zero
# column, a sum of others): the amplitudes z are then not unique (docs: synergies).
RANK_RTOL = 1e-9


def real_array(values, label: str, where) -> np.ndarray:
    """``values`` as a float array; SynergyError naming ``label`` if they are not real numbers."""
    try:
        arr = np.asarray(values)
        if arr.dtype.kind == "O":  # e.g. a list mixing ints and floats: numbers or not
            arr = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise fail(where, f"{label} is not an array of real numbers") from None
    if arr.dtype.kind not in "biuf":  # bool, integers, floats (not complex, text, dates)
        raise fail(where, f"{label} holds {arr.dtype} values; expected real numbers")
    return np.array(arr, dtype=float)


def check_shapes(names: list[str], mean: np.ndarray, components: np.ndarray, where) -> None:
    n = len(names)
    if n == 0:
        raise fail(where, "the synergy matrix has no rows (no joint names)")
    if mean.shape != (n,):
        raise fail(where, f"mean has shape {mean.shape}, expected ({n},) for {n} joints")
    if components.ndim != 2 or components.shape[0] != n:
        flipped = components.ndim == 2 and components.shape[1] == n
        hint = " (transposed? the rows are the joints)" if flipped else ""
        raise fail(where, f"components have shape {components.shape}, expected ({n}, k){hint}")
    if components.shape[1] < 1:
        raise fail(where, "the synergy matrix has no components (columns)")


def check_names(names: list[str], where) -> None:
    blank = [i + 1 for i, name in enumerate(names) if not name.strip()]
    if blank:
        raise fail(where, f"empty joint name in row(s) {blank}")
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in seen:
            raise fail(where, f"duplicate joint name {name!r} (rows {seen[name] + 1} and {i + 1})")
        seen[name] = i


def check_variance(variance: np.ndarray, k: int, where) -> None:
    if variance.shape != (k,):
        raise fail(where, f"variance has {variance.size} entries, expected {k}")
    if not np.all(np.isfinite(variance)):
        raise fail(where, "variance has non-finite entries")
    tol = 1e-12 * max(1.0, float(np.max(np.abs(variance))))
    up = np.nonzero(np.diff(variance) > tol)[0]
    if up.size:
        i = int(up[0])
        raise fail(
            where,
            f"components are not ordered by decreasing variance: component {i + 2} "
            f"has variance {variance[i + 1]} > {variance[i]} of component {i + 1}",
        )


def dependent_components(S: np.ndarray, rtol: float = RANK_RTOL) -> list[int]:
    """The first linearly dependent set of columns of ``S`` (0-based), [] if they are independent.

    Columns are added in order; the first one that adds no new direction (a singular
    value <= ``rtol`` times S's largest) closes the set: the columns with weight in
    the null vector of the columns so far (one index: a zero column).
    """
    n, k = S.shape
    sv = np.linalg.svd(S, compute_uv=False)
    scale = float(sv[0]) if sv.size else 0.0
    if k <= n and scale > 0 and sv[-1] > rtol * scale:
        return []
    for j in range(1, k + 1):
        _, s, vt = np.linalg.svd(S[:, :j], full_matrices=True)
        if s.size < j or s[-1] <= rtol * scale:
            v = np.abs(vt[-1])
            return [int(i) for i in np.nonzero(v > 1e-6 * v.max())[0]]
    return []  # pragma: no cover - the full matrix was found deficient above


def check_rank(S: np.ndarray, where) -> None:
    """SynergyError naming the components of ``S`` that are linearly dependent (if any)."""
    dep = dependent_components(S)
    if not dep:
        return
    n, k = S.shape
    sv = np.linalg.svd(S, compute_uv=False)
    rank = int(np.sum(sv > RANK_RTOL * sv[0])) if sv.size and sv[0] > 0 else 0
    names = listing([f"pc{i + 1}" for i in dep], 8)
    if len(dep) == 1:
        what = f"component {names} (column {dep[0] + 1} of S) is a zero column"
    else:
        what = f"components {names} (columns of S) are linearly dependent"
    more = f"; {k} components on {n} joints cannot be independent" if k > n else ""
    raise fail(
        where,
        f"{what} (rank {rank} of {k} components{more}): each eigen-posture must add a "
        "direction, else the synergy amplitudes z are not unique; remove or fix the column",
    )


@dataclass(eq=False)
class SynergyBasis:
    """A synergy matrix on the joints of the hand it was measured on.

    ``joint_names`` (n) name the rows; ``mean`` (n,) is the mean posture ``qm``
    [rad]; ``components`` (n, k) is ``S``, its columns the eigen-postures ordered
    by decreasing variance; ``variance`` (k,) the variance (eigenvalue) of each
    component if the file gives it, else None; ``source`` the file read (or a
    description).  A posture is ``q = qm + S[:, :n_z] z`` [rad], an increment
    ``u = S[:, :n_z] z`` (paper Eq. (2)).  Made only valid: anything else is a
    SynergyError naming ``source`` (and the joint or components).
    """

    joint_names: list[str]
    mean: np.ndarray
    components: np.ndarray
    variance: np.ndarray | None = None
    source: str = "<synergy basis>"

    def __post_init__(self) -> None:
        where = self.source
        self.joint_names = [str(n) for n in self.joint_names]
        self.mean = real_array(self.mean, "mean", where)
        self.components = real_array(self.components, "components", where)
        check_shapes(self.joint_names, self.mean, self.components, where)
        check_names(self.joint_names, where)
        for label, arr in (("mean", self.mean), ("components", self.components)):
            bad = np.argwhere(~np.isfinite(arr))
            if bad.size:
                r = int(bad[0][0])
                raise fail(
                    where, f"{label} of joint {self.joint_names[r]!r} is not finite ({arr[r]})"
                )
        if self.variance is not None:
            self.variance = real_array(self.variance, "variance", where).reshape(-1)
            check_variance(self.variance, self.components.shape[1], where)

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
            raise fail(
                self.source,
                f"no joint named {joint!r} in the synergy matrix; its joints: "
                f"{listing(self.joint_names, 8)}",
            ) from None

    def select(self, n_z: int) -> np.ndarray:
        """The first n_z eigen-postures, S[:, :n_z] (n, n_z); n_z in 1..k."""
        return self.components[:, : checked_n_z(n_z, self.n_components, self.source)]

    def posture(self, z) -> np.ndarray:
        """q = qm + S[:, :len(z)] z [rad] on the matrix's joints."""
        return posture_of(self.mean, self.components, z, self.source)

    def check_independent(self) -> SynergyBasis:
        """This basis if its components are linearly independent; else SynergyError naming them.

        Not checked at construction: a solve checks it when it maps the basis onto its
        hand, after the rows the hand needs (a missing row is named as such first).
        """
        check_rank(self.components, self.source)
        return self
