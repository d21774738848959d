"""Another hand: the tripod grasp with SynGrasp's paradigmatic hand (urdf/paradigmatic.urdf).

    PINGRASP_SYNERGIES=/path/to/santello_synergies.csv python examples/paradigmatic_hand.py

Any URDF works the same way: pingrasp reads the spec beside it (paradigmatic.toml: the
contact links, the synergy map, the finger coordination).  Santello's matrix is defined on
this hand's joints, so its synergy map is one-to-one.  Without a synergy matrix
($PINGRASP_SYNERGIES unset) the full-joint model runs instead.
"""

from pathlib import Path

from pingrasp import Scenario, Solver
from pingrasp.synergies import find_synergies

urdf = Path(__file__).resolve().parents[1] / "urdf" / "paradigmatic.urdf"

# The tripod's initial wrist pose was chosen for the (larger) human hand.  The paradigmatic
# hand converges from it too (n_z = 5 and 15, and the full model), so it is kept here; to
# start a hand elsewhere, give the wrist pose in the palm frame [m, rad], e.g. 1 cm nearer:
#   scenario = scenario.replace(wrist_position=[0.03, -0.08, 0.09])
scenario = Scenario.load("tripod").replace(hand=str(urdf))
if find_synergies(hand=scenario.hand) is not None:
    scenario = scenario.replace(n_z=5)
else:
    print("no synergy matrix (PINGRASP_SYNERGIES unset, no default basis): full-joint model")
    scenario = scenario.replace(model="full")

solver = Solver()
hand = solver.hand(scenario)
print(f"hand: {hand.name}, {hand.n_joints} joints, contacts {list(hand.spec.contacts)}")

result = solver.solve(scenario)
print(f"model: {result.model}, n_z = {result.n_z}")
print(f"converged: {result.converged} ({result.status}, {result.iterations} iterations)")
print(f"J1 = {result.J1:.3e} m^2, J2 = {result.J2:.3e}")
print(f"contact links: {', '.join(result.contact_links)}")
print(f"coal: deepest penetration {result.verification['max_penetration']:.2e} m")
