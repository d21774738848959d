"""Postural synergies: a synergy matrix (eigen-postures) read from a file and mapped onto a hand.

One concept per module:

- :mod:`.basis`: :class:`SynergyBasis`, the matrix on the joints it was measured on
  (``q = qm + S[:, :n_z] z``, increments ``u = S[:, :n_z] z``, paper Eq. (2));
- :mod:`.files`: reading and writing it (CSV, NPY, NPZ, SynGrasp's .mat);
- :mod:`.resolve`: where it comes from (:func:`find_synergies`: an explicit path, the
  scenario's value, ``$PINGRASP_SYNERGIES``, the hand's default basis);
- :mod:`.mapping`: :class:`MappedSynergies`, the basis over a hand's joint coordinates
  through its spec's ``[synergy_map]``.
"""

from .basis import SynergyBasis
from .files import (
    CSV_MEAN_COLUMN,
    MAT_QM_FILE,
    MAT_QM_VAR,
    MAT_S_FILE,
    MAT_S_VAR,
    SUFFIXES,
    SYNGRASP_JOINTS,
    load_csv,
    load_mat,
    load_npy,
    load_npz,
    read_synergies,
    save_synergies,
)
from .mapping import MappedSynergies, is_hand_basis, map_onto_hand
from .resolve import (
    ENV_VAR,
    MISSING_MATRIX_HELP,
    default_synergy_path,
    find_synergies,
    hand_spec_of,
    load_synergies,
)

__all__ = [
    "CSV_MEAN_COLUMN",
    "ENV_VAR",
    "MAT_QM_FILE",
    "MAT_QM_VAR",
    "MAT_S_FILE",
    "MAT_S_VAR",
    "MISSING_MATRIX_HELP",
    "SUFFIXES",
    "SYNGRASP_JOINTS",
    "MappedSynergies",
    "SynergyBasis",
    "default_synergy_path",
    "find_synergies",
    "hand_spec_of",
    "is_hand_basis",
    "load_csv",
    "load_mat",
    "load_npy",
    "load_npz",
    "load_synergies",
    "map_onto_hand",
    "read_synergies",
    "save_synergies",
]
