"""Prismatic 2-finger grasp of a cylinder (the paper's Table 1 and Figures 3-4).

    PINGRASP_SYNERGIES=/path/to/santello_synergies.csv python examples/prismatic_cylinder.py

Thumb, index and middle close on a cylinder of 5 cm diameter lying across the palm,
driven by all 15 synergies and minimising J1 + J2 (paper Figure 3).  Without a synergy
matrix ($PINGRASP_SYNERGIES unset) the full-joint model runs instead.
"""

from pingrasp import Scenario, Solver
from pingrasp.synergies import find_synergies

scenario = Scenario.load("prismatic")  # built-in scenarios/prismatic.toml
if find_synergies(hand=scenario.hand) is not None:
    scenario = scenario.replace(n_z=15, objective="j1+j2")
else:
    print("no synergy matrix (PINGRASP_SYNERGIES unset, no default basis): full-joint model")
    scenario = scenario.replace(model="full")

result = Solver().solve(scenario)

print(f"model: {result.model}, n_z = {result.n_z}, object: {result.object['type']}")
print(f"converged: {result.converged} ({result.status}, {result.iterations} iterations)")
print(f"J1 = {result.J1:.3e} m^2, J2 = {result.J2:.3e}")
for name, point in zip(result.contacts, result.contact_points, strict=True):
    print(f"  contact {name:<7} at {point.round(4)} m")

# The NLP closes the gap of the contact links only; coal checks every link, and
# the ring and little fingers (not contacts here) may sink into the cylinder.
v = result.verification
print(
    f"coal: contact gap {v['max_contact_gap']:.2e} m, deepest penetration "
    f"{v['max_penetration']:.2e} m ({', '.join(v['penetrating_links']) or 'no link'})"
)
