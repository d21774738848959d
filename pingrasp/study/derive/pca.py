"""The basis: principal components of the converged grasps' postures."""

from __future__ import annotations

import sys

import numpy as np

from ...exceptions import SynergyError
from ...synergies import SynergyBasis

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass


RANK_RTOL = 1e-6  # singular values below this fraction of the largest are not components


def principal_components(
    postures: np.ndarray,
    joint_names: list[str],
    *,
    rtol: float = RANK_RTOL,
    source: str = "<derived>",
) -> tuple[SynergyBasis, dict]:
    """PCA of postures (m x n) [rad]: the mean and eigen-postures by decreasing variance.

    X - qm = U Sigma V^T (SVD of the centred postures); component j is V[:, j] with
    variance sigma_j^2 / (m - 1) [rad^2]; components with sigma_j <= rtol sigma_1 are
    left out (the rank of the postures).  Each component's sign makes its largest
    entry (the first of equals) positive.  Returns the basis and a dict with the
    variances of every direction, the explained fractions and the rank.
    """
    X = np.asarray(postures, dtype=float)
    if X.ndim != 2 or X.shape[1] != len(joint_names):
        raise SynergyError(f"postures must be (m, {len(joint_names)}), got {X.shape}")
    m = X.shape[0]
    if m < 2:
        raise SynergyError(f"a principal component analysis needs >= 2 postures, got {m}")
    mean = X.mean(axis=0)
    _, s, Vt = np.linalg.svd(X - mean, full_matrices=False)
    variance_all = s**2 / (m - 1)
    total = float(variance_all.sum())
    if not total > 0:
        raise SynergyError("the postures are all the same: no component has any variance")
    rank = int(np.sum(s > rtol * s[0]))
    V = Vt[:rank].T.copy()
    for j in range(rank):
        k = int(np.argmax(np.abs(V[:, j])))
        if V[k, j] < 0:
            V[:, j] = -V[:, j]
    basis = SynergyBasis(list(joint_names), mean, V, variance_all[:rank], source)
    info = {
        "grasps": m,
        "rank": rank,
        "rank_rtol": rtol,
        "singular_values": s.tolist(),
        "variance_rad2": variance_all[:rank].tolist(),
        "variance_dropped_rad2": variance_all[rank:].tolist(),
        "explained": (variance_all[:rank] / total).tolist(),
        "cumulative": np.cumsum(variance_all[:rank] / total).tolist(),
    }
    return basis, info
