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

from collections.abc import Iterable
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
    their initial value, ``mean`` there being the hand's rest posture; those of
    them that expect a row the matrix lacks (allowed explicitly) are ``missing``.
    Matrix joints no hand joint reads are ``dropped``.
    """

    S: np.ndarray
    mean: np.ndarray
    dropped: list[str] = field(default_factory=list)
    unmapped: list[str] = field(default_factory=list)
    basis: SynergyBasis | None = None
    hand_joints: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)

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


def _allowed(allow_missing: bool | Iterable[str], hand: Hand) -> set[str] | None:
    """The hand joints that may lack a row (None: all of them); each must be a hand joint."""
    if allow_missing is True:
        return None
    if allow_missing is False:
        return set()
    if isinstance(allow_missing, str):
        allow_missing = [allow_missing]
    names = set()
    for joint in allow_missing:
        hand.joint_id(str(joint), "allow_missing: the hand joints the matrix may lack")
        names.add(str(joint))
    return names


def _check_missing(basis: SynergyBasis, hand: Hand, missing: dict[str, str], allowed) -> None:
    """SynergyError naming the hand joints that expect a row the matrix lacks (not allowed)."""
    if allowed is None:
        return
    bad = {joint: reads for joint, reads in missing.items() if joint not in allowed}
    if not bad:
        return
    what = ", ".join(
        joint if joint == reads else f"{joint} (reads {reads!r})" for joint, reads in bad.items()
    )
    zero = "add the row(s) (a row of zeros holds a joint still)"
    if is_hand_basis(basis, hand):
        why = f"a basis of the hand's own joints needs a row for each: {zero}"
    else:
        why = (
            f"the spec's [synergy_map] ({hand.spec.path}) maps them to these rows: {zero}, or "
            "leave the joint(s) out of the [synergy_map] to keep them unmapped on purpose"
        )
    raise fail(basis.source, f"the synergy matrix has no row for hand joint(s) {what}; {why}")


def map_onto_hand(
    basis: SynergyBasis, hand: Hand, *, allow_missing: bool | Iterable[str] = False
) -> MappedSynergies:
    """Map a basis onto ``hand``'s joint coordinates through ``hand.spec.synergy_map``.

    A basis whose rows all name joints of the hand (e.g. one derived from its own
    grasps, :mod:`pingrasp.study.derive`) maps one to one: row ``joint`` goes to that
    joint, sign +1, offset 0, whatever the ``[synergy_map]`` says (the map is for
    matrices measured on another hand).  Otherwise: two hand joints may read the
    same matrix joint (its row is copied).  A hand joint that is not in the map
    gets a zero row (the spec says so) and is listed in ``unmapped``; matrix
    joints no hand joint reads are listed in ``dropped``.  If no hand joint reads
    any matrix joint, SynergyError.

    A hand joint that expects a row the matrix lacks (its ``[synergy_map]`` entry
    names a joint the matrix does not have; for the hand's own basis, any hand
    joint without a row) is ``missing``: it too gets a zero row.
    ``allow_missing``: False (the default) makes any missing joint a SynergyError
    naming it, and then linearly dependent components too
    (:meth:`SynergyBasis.check_independent`): a matrix states a frozen joint with a
    row of zeros, a spec by leaving the joint out of its map.  The names of hand
    joints that may be missing allow those; True allows every one (for reports such
    as ``check-hand``, which list them).
    """
    allowed = _allowed(allow_missing, hand)
    rows = {name: i for i, name in enumerate(basis.joint_names)}
    if is_hand_basis(basis, hand):  # (matrix joint, sign, offset) of each hand joint
        links = {joint: (joint, 1.0, 0.0) for joint in hand.joint_names}
    else:
        links = {j: (m.synergy, m.sign, m.offset) for j, m in hand.spec.synergy_map.items()}
    S = np.zeros((hand.n_joints, basis.n_components))
    mean = np.array(hand.rest_posture(), dtype=float)
    used: set[str] = set()
    unmapped: list[str] = []
    missing: dict[str, str] = {}
    for joint in hand.joint_names:
        synergy, sign, offset = links.get(joint, (None, 1.0, 0.0))
        if synergy not in rows:
            unmapped.append(joint)
            if synergy is not None:
                missing[joint] = synergy
            continue
        r, j = rows[synergy], hand.v_index(joint, "[synergy_map]")
        S[j] = sign * basis.components[r]
        mean[j] = sign * basis.mean[r] + offset
        used.add(synergy)
    if not used:
        _no_match(basis, hand)
    _check_missing(basis, hand, missing, allowed)
    if allowed is not None:  # a solve's mapping: z must be unique
        basis.check_independent()
    dropped = [name for name in basis.joint_names if name not in used]
    return MappedSynergies(S, mean, dropped, unmapped, basis, list(hand.joint_names), list(missing))


def _no_match(basis: SynergyBasis, hand: Hand) -> None:
    smap = hand.spec.synergy_map
    where = hand.spec.path if hand.spec.path is not None else hand.urdf_path
    targets = sorted({link.synergy for link in smap.values()})
    raise fail(
        where,
        f"the hand's spec has no [synergy_map] entries matching the synergy matrix's joint "
        f"names ({basis.source}); the spec maps to: {listing(targets, 5)}; the matrix has: "
        f"{listing(basis.joint_names, 5)}",
    )
