"""A small synergy sweep: the tripod grasp for a few numbers of synergies n_z.

    PINGRASP_SYNERGIES=/path/to/santello_synergies.csv python examples/synergy_sweep.py [N ...]

Prints one table row per n_z (default 15 8 4 2 1), as in the paper's Table 2.  One Solver
builds one NLP for all of them (n_z only changes bounds) and one for the full model.
Synergies: $PINGRASP_SYNERGIES (e.g. Santello's), else the hand's default basis.
The whole sweep of the paper is `pingrasp sweep` (pingrasp.study.sweep.run_sweep).
"""

import sys

from pingrasp import Scenario, Solver
from pingrasp.synergies import find_synergies

n_z_values = [int(a) for a in sys.argv[1:]] or [15, 8, 4, 2, 1]
scenario = Scenario.load("tripod")
if find_synergies(hand=scenario.hand) is None:
    print("PINGRASP_SYNERGIES is not set (no synergy matrix): full-joint model only")
    n_z_values = []

solver = Solver()
print(f"{'n_z':>4} | {'J1 [m^2]':>10} | {'J2 [-]':>10} | {'iter':>4} | {'time [s]':>8} | converged")
for n_z in n_z_values + ["full"]:
    if n_z == "full":
        sc = scenario.replace(model="full")
    else:
        sc = scenario.replace(n_z=n_z)
    r = solver.solve(sc)
    print(
        f"{n_z:>4} | {r.J1:10.2e} | {r.J2:10.2e} | {r.iterations:4d} | {r.solve_time:8.2f} | "
        f"{'yes' if r.converged else 'no'}"
    )
