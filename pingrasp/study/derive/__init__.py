"""Hand-specific synergies: the principal components of the hand's own grasps.

Santello's eigen-postures were measured on human hands and fit a model hand only
through a joint correspondence (paper §4: "a kinematically appropriate synergy
matrix must be used").  Here a hand derives its own basis:

1. a seeded *family* (TOML, e.g. ``scenarios/derive/everyday.toml``) names grasp
   types by contact roles of the hand's spec and, per type, objects (sphere,
   cylinder, box, capsule, any registered type) with size ranges and placements
   relative to the hand (:class:`Family`);
2. every grasp is solved with the full joint model (objective J1 + J2, paper
   Eqs. (4)-(5), the spec's finger coordination at every node, by default no hand
   link inside the object at the grasp), cold-started from the rest posture;
3. the final joint postures of the converged grasps, X (m grasps x n joints)
   [rad], give the basis (:func:`principal_components`): the mean posture
   qm = mean of the rows, and the right singular vectors of the centred matrix
   X - qm = U Sigma V^T, ordered by decreasing singular value, as eigen-postures
   S = V, each with its variance sigma_j^2 / (m - 1) [rad^2] (the eigenvalues of
   the postures' covariance, as Santello's PCA).  Components whose singular value
   is below ``RANK_RTOL`` times the largest are left out: with DIP = 2/3 PIP
   imposed on four fingers the postures of a 20-joint hand span at most 16
   directions, and the coupled directions carry only the solver's constraint
   tolerance.

Where the objects go (:func:`grasp_frame`), for any hand and without a number of
a particular hand in the code: at the rest posture, with the wrist at the
origin, the contact point of each contact role is the centre of its contact
surface.  The hand *closes* along the joint motion that brings all the spec's
contact points together fastest, g = -grad_q sum_i |p_i - p_mean|^2; each point
then moves along v_i = J_i g (J_i its Jacobian), and the approach axis ``a`` is
the mean of the unit v_i: the direction the digits close in, into the grasp
(the spec's rest posture must be open: the digits not yet past each other).
The origin ``c`` of a grasp type's frame is the centroid of *its* contact
points; ``across`` is a x f normalised, f the direction from the wrist to the
centroid of all contact points (across the palm; when a and f are parallel, the
direction of the contact points' largest spread across a).  An object is placed
with its centre on c + a t, its near side ``standoff`` beyond c (t = standoff +
the object's half-extent along a, from its support function), shifted across a
by up to ``lateral``; an axis-shaped object lies across a.  If any link of the
hand (coal's distances at the rest posture) is then nearer the object than
``clearance``, the object moves on along a in steps of 2 mm until none is.  So
the hand starts backed away from the object by at least the standoff, touching
nothing, and reaches for it.

Reproducibility: the draws come from numpy's PCG64 seeded by (seed, grasp type,
object entry); the grasps are solved independently (cold start, one NLP per
structure), in worker processes for ``jobs > 1``, and collected in plan order,
so the files do not depend on ``jobs``, on timing or on dict order.  The files
hold no dates or times.  Units: metres, radians.
"""

from .derivation import DeriveReport, derive_synergies
from .family import DEFAULT_FAMILY, Family, FamilyError, GraspType, ObjectEntry
from .files import FORMAT, basis_csv, provenance, read_variance, sidecar_path, write_basis
from .pca import RANK_RTOL, principal_components
from .placement import GraspFrame, PlannedGrasp, closing_axis, grasp_frame, plan_grasps
from .solve import solve_grasps

__all__ = [
    "DEFAULT_FAMILY", "FORMAT", "RANK_RTOL", "DeriveReport", "Family", "FamilyError",
    "GraspFrame", "GraspType", "ObjectEntry", "PlannedGrasp", "basis_csv", "closing_axis",
    "derive_synergies", "grasp_frame", "plan_grasps", "principal_components", "provenance",
    "read_variance", "sidecar_path", "solve_grasps", "write_basis",
]  # fmt: skip
