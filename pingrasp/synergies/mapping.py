"""A synergy basis mapped onto a hand's joint coordinates (the spec's ``[synergy_map]``).

A matrix is defined on the joints of the hand it was measured on; the hand
spec's ``[synergy_map]`` says how each joint of a pingrasp hand reads a joint of
the matrix, ``q_hand = sign * q_synergy + offset`` [rad], and
:func:`map_onto_hand` turns the basis into one over the hand's joint
coordinates.  A basis whose rows are all joints of the hand itself (a derived
basis) maps one to one, without the ``[synergy_map]``.  No joint of a particular
hand is named in this module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import listing
from .basis import SynergyBasis, checked_n_z, fail, posture_of

if TYPE_CHECKING:  # pragma: no cover
    from ..model.hand import Hand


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
        return self.S[:, : checked_n_z(n_z, self.n_components, self._where)]

    def posture(self, z) -> np.ndarray:
        """Joint coordinates q = mean + S[:, :len(z)] z [rad]."""
        return posture_of(self.mean, self.S, z, self._where)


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
        raise fail(
            where,
            f"the hand's spec has no [synergy_map] entries matching the synergy matrix's joint "
            f"names ({basis.source}); the spec maps to: {listing(targets, 5)}; the matrix has: "
            f"{listing(basis.joint_names, 5)}",
        )
    dropped = [name for name in basis.joint_names if name not in used]
    return MappedSynergies(S, mean, dropped, unmapped, basis, list(hand.joint_names))
