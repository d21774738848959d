"""SynergyBasis: a synergy matrix (mean posture qm, eigen-postures S) on the joints it names.

A synergy basis is a mean posture ``qm`` (n,) [rad] and a matrix ``S`` (n, k)
whose columns are the eigen-postures (principal components of measured grasp
postures), ordered by decreasing variance.  With the first ``n_z`` columns, a
posture and an increment of the hand's joint angles are (paper, §2.1)::

    q = qm + S[:, :n_z] z          (a posture, z in R^n_z)
    u = S[:, :n_z] z               (Eq. (2): an increment u_{n+1} = S z_{n+1})
    q_{n+1} = F_d(S z_{n+1}, q_n)  (Eq. (3))

so the synergy amplitudes ``z`` [rad] replace the joint angles as unknowns.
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
            raise fail(where, "the synergy matrix has no rows (no joint names)")
        if self.mean.shape != (n,):
            raise fail(where, f"mean has shape {self.mean.shape}, expected ({n},) for {n} joints")
        if self.components.ndim != 2 or self.components.shape[0] != n:
            raise fail(where, f"components have shape {self.components.shape}, expected ({n}, k)")
        if self.components.shape[1] < 1:
            raise fail(where, "the synergy matrix has no components (columns)")
        blank = [i + 1 for i, name in enumerate(self.joint_names) if not name.strip()]
        if blank:
            raise fail(where, f"empty joint name in row(s) {blank}")
        seen: dict[str, int] = {}
        for i, name in enumerate(self.joint_names):
            if name in seen:
                raise fail(
                    where, f"duplicate joint name {name!r} (rows {seen[name] + 1} and {i + 1})"
                )
            seen[name] = i
        for label, arr in (("mean", self.mean), ("components", self.components)):
            bad = np.argwhere(~np.isfinite(arr))
            if bad.size:
                r = int(bad[0][0])
                raise fail(
                    where, f"{label} of joint {self.joint_names[r]!r} is not finite ({arr[r]})"
                )
        if self.variance is not None:
            self.variance = np.array(self.variance, dtype=float).reshape(-1)
            k = self.components.shape[1]
            if self.variance.shape != (k,):
                raise fail(where, f"variance has {self.variance.size} entries, expected {k}")
            if not np.all(np.isfinite(self.variance)):
                raise fail(where, "variance has non-finite entries")
            tol = 1e-12 * max(1.0, float(np.max(np.abs(self.variance))))
            up = np.nonzero(np.diff(self.variance) > tol)[0]
            if up.size:
                i = int(up[0])
                raise fail(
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
