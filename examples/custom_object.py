"""Your own object: a sphere of your size and pose, moved and resized without rebuilding.

    PINGRASP_SYNERGIES=/path/to/santello_synergies.csv python examples/custom_object.py

The object's pose and dimensions are parameters of the NLP, not part of its structure, so
one Solver builds the NLP once and re-solves it for every object of the same type.
Synergies: $PINGRASP_SYNERGIES (e.g. Santello's), else the hand's default basis
(urdf/hand.synergies.csv).
Units: metres.
"""

import time

from pingrasp import Scenario, Solver
from pingrasp.synergies import find_synergies

base = Scenario.load("tripod")
if find_synergies(hand=base.hand) is not None:
    base = base.replace(n_z=5)
else:
    print("no synergy matrix (PINGRASP_SYNERGIES unset, no default basis): full-joint model")
    base = base.replace(model="full")
print(f"model: {base.model}, n_z = {base.n_z}")

objects = {
    "6 cm sphere at the origin": {"type": "sphere", "radius": 0.03, "position": [0, 0, 0]},
    "moved by (1, 1, -1) cm": {"type": "sphere", "radius": 0.03, "position": [0.01, 0.01, -0.01]},
    "resized to 5 cm": {"type": "sphere", "radius": 0.025, "position": [0.01, 0.01, -0.01]},
    "7 cm, at the origin": {"type": "sphere", "radius": 0.035, "position": [0, 0, 0]},
}

solver = Solver()
problems = set()
for label, obj in objects.items():
    scenario = base.replace(object=obj)
    t0 = time.perf_counter()
    result = solver.solve(scenario)
    wall = time.perf_counter() - t0
    problems.add(id(solver.problem(scenario)))
    print(
        f"{label:<26} converged {result.converged!s:<5} J1 = {result.J1:.1e} m^2  "
        f"solve {result.solve_time:.2f} s, wall {wall:.2f} s"
    )

print(
    f"NLPs built for {len(objects)} objects: {len(problems)} "
    f"(in {result.build_time:.2f} s, part of the first wall time)"
)
