"""Tripod grasp of a sphere with n_z = 5 postural synergies (the paper's Table 2, Figure 5).

    PINGRASP_SYNERGIES=/path/to/santello_synergies.csv python examples/tripod_sphere.py [OUT.html]

Synergies: $PINGRASP_SYNERGIES (e.g. Santello's), else the hand's default basis
(urdf/hand.synergies.csv).
Writes an HTML scene (default: tripod_sphere.html next to this script).
"""

import sys
from pathlib import Path

from pingrasp import Scenario, Solver
from pingrasp.synergies import find_synergies

scenario = Scenario.load("tripod")  # built-in scenarios/tripod.toml: a 6 cm sphere
if find_synergies(hand=scenario.hand) is not None:
    scenario = scenario.replace(n_z=5)
else:
    print("no synergy matrix (PINGRASP_SYNERGIES unset, no default basis): full-joint model")
    scenario = scenario.replace(model="full")

solver = Solver()
result = solver.solve(scenario)

print(f"model: {result.model}, n_z = {result.n_z}, objective {result.objective}")
print(f"IPOPT: {result.status}, {result.iterations} iterations, {result.solve_time:.2f} s")
print(f"converged: {result.converged}  J1 = {result.J1:.3e} m^2  J2 = {result.J2:.3e}")
print(f"coal: contact gap {result.verification['max_contact_gap']:.2e} m, ", end="")
print(f"penetration {result.verification['max_penetration']:.2e} m")

try:
    from pingrasp.viz.html import export_html
except ImportError:
    print("pingrasp.viz.html is not available: no HTML scene written")
else:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_suffix(".html")
    print(f"wrote {export_html(result, out, hand=solver.hand(scenario))}")
