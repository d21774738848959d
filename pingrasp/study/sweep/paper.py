"""The paper's printed values: Table 1 (prismatic grasp) and Table 2 (tripod grasp).

Per grasp and n_z: (J1 + J2, its J1 [m^2], its J2 [-], J1 when only J1 is minimised
[m^2]), as printed; :func:`paper_converged` judges a printed value by pingrasp's
convergence thresholds.
"""

from __future__ import annotations

from ...nlp.problem import J1_TOL, J2_TOL

# Transcribed from the paper (shared/paper.md), Table 1 (prismatic 2-finger grasp of a
# cylinder) and Table 2 (tripod grasp of a sphere), as printed (decimal commas read as
# points).  Per n_z: (J1+J2, its J1 [m^2], its J2 [-], J1 when only J1 is minimised [m^2]);
# None where the paper has no value (Table 1, n_z = 2 and 1: "the optimiser could not
# obtain solutions").  Some printed values are negative (J2 and so J1+J2, although
# Eq. (5) is a sum of 1 + cos terms >= 0), and two printed sums disagree in sign with
# their components (Table 1 n_z = 13: 2.41e-12 + (-1.55e-11) printed as +1.31e-11;
# Table 2 n_z = 13: 4.79e-14 + 3.19e-12 printed as -3.14e-12): kept as printed.
# The paper gives no values for the full joint model.
PAPER_TABLES: dict[str, dict[int, tuple[float | None, float | None, float | None, float]]] = {
    "prismatic": {  # Table 1
        15: (-6.06e-14, 2.10e-12, -2.16e-12, 1.46e-13),
        14: (-2.87e-12, 1.04e-12, -3.92e-12, 7.01e-14),
        13: (1.31e-11, 2.41e-12, -1.55e-11, 7.83e-14),
        12: (-1.56e-12, 2.23e-12, -3.79e-12, 2.17e-13),
        11: (2.00e-12, 2.00e-12, -2.11e-15, 1.70e-13),
        10: (5.82e-10, 2.92e-12, 5.79e-10, 2.21e-13),
        9: (-1.67e-13, 2.79e-12, -2.96e-12, 3.01e-13),
        8: (9.89e-12, 9.96e-12, -7.04e-14, 1.24e-13),
        7: (-4.21e-12, 2.91e-12, -7.12e-12, 1.29e-13),
        6: (4.63e-12, 5.80e-12, -1.17e-12, 1.02e-13),
        5: (3.32e-12, 6.09e-12, -2.77e-12, 4.85e-13),
        4: (8.64e-09, 8.65e-09, -1.57e-11, 2.40e-12),
        3: (1.06e-05, 1.06e-05, 2.72e-10, 1.29e-13),
        2: (None, None, None, 8.93e-14),
        1: (None, None, None, 1.18e-13),
    },
    "tripod": {  # Table 2
        15: (-2.80e-09, 4.03e-13, -2.80e-09, 4.13e-13),
        14: (3.49e-13, 3.53e-13, -3.77e-15, 2.06e-12),
        13: (-3.14e-12, 4.79e-14, 3.19e-12, 1.32e-14),
        12: (-7.05e-11, 7.13e-14, -7.06e-11, 3.75e-13),
        11: (-1.49e-09, 2.58e-13, -1.49e-09, 4.76e-12),
        10: (1.81e-12, 1.84e-12, -3.20e-14, 7.70e-17),
        9: (-3.70e-11, 2.98e-14, -3.70e-11, 3.38e-13),
        8: (3.35e-10, 5.74e-14, 3.35e-10, 1.38e-12),
        7: (-2.09e-11, 1.14e-13, -2.10e-11, 9.56e-12),
        6: (2.46e-12, 2.45e-12, 1.11e-15, 3.75e-11),
        5: (-7.85e-11, 2.02e-13, -7.87e-11, 4.56e-13),
        4: (-3.79e-11, 8.45e-13, -3.87e-11, 7.12e-13),
        3: (-1.49e-11, 1.54e-12, -1.64e-11, 2.78e-22),
        2: (1.01e-08, 1.01e-08, 1.18e-12, 2.51e-10),
        1: (2.15e-07, 2.15e-07, 4.68e-11, 6.99e-13),
    },
}
PAPER_TABLE_NAMES = {"prismatic": "Table 1", "tripod": "Table 2"}


def paper_converged(grasp: str, n_z: int, objective: str) -> bool | None:
    """The paper's value judged by pingrasp's thresholds (None: the paper has no value).

    ``objective``: ``"j1"`` judges the only-J1 value (J1 <= J1_TOL [m^2]), ``"j1+j2"``
    the J1 + J2 solve's J1 and |J2| (<= J2_TOL [-]).
    """
    entry = PAPER_TABLES.get(grasp, {}).get(n_z)
    if entry is None:
        return None
    total, j1, j2, only_j1 = entry
    if objective == "j1":
        return only_j1 <= J1_TOL
    if j1 is None:
        return None
    return j1 <= J1_TOL and abs(j2) <= J2_TOL


__all__ = ["PAPER_TABLES", "PAPER_TABLE_NAMES", "paper_converged"]
