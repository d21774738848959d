"""Where a contact point may be: outside the object's core, inside its contact region.

Rows per contact point rho_i, each >= 0:

* |d_i|^2 - (f r_core)^2, d_i the direction of J2 (from the object's centre or axis
  to rho_i) [m^2]: paper Eq. (5) is undefined where d_i = 0, and an iterate that
  pushes a digit through the centre flips the sign of its J2 term; inactive
  wherever J1 = 0 (f = :data:`CORE_FRACTION` of the object's core radius);
* the object's own contact region (:meth:`GraspObject.contact_region`, e.g. a
  cylinder's mantle between its end caps).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .base import Block, Construction

# contact points stay outside this fraction of the object's core radius
CORE_FRACTION = 0.5


@dataclass(frozen=True, eq=False)
class ContactRegion(Block):
    """The core exclusion and the object's contact region, for every contact point."""

    core_fraction: float = CORE_FRACTION

    def terminal(self, c: Construction) -> None:
        obj = c.object_type
        core = self.core_fraction * obj.core_radius(c.P_obj)
        for k, x in enumerate(c.points):
            d = obj.centre_direction(x, c.P_obj)
            for expr in [ca.dot(d, d) - core**2, *obj.contact_region(x, c.P_obj)]:
                c.g.add("region", expr, 0.0, np.inf, tag=k)
