"""Where a solve starts: the cold start, and the 1-node grasp lifted to N nodes.

Pure functions of a built problem's public layouts and a solution: nothing here
writes onto a problem (docs/formulation.md, "How a solve starts").

* :func:`cold_start`: no motion (u = 0, q_n = q_0), contacts facing the object,
  planes between each shape and the object at q_0;
* :func:`lift`: a 1-node grasp spread evenly over the N nodes, a start that is
  already a grasp of the N-node problem;
* :func:`lift_multipliers`: the 1-node solve's multipliers carried along the chain,
  which make that start a KKT point of the N-node problem.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.contacts import facing_angle, pad_start
from .blocks.hold import starting_forces


def cold_start(prob, obj, q0: np.ndarray, trajectory=None, planes: bool = True) -> np.ndarray:
    """x0 of a cold start of ``prob``: no motion, contacts facing ``obj``, planes at q_0
    (``planes`` False: left at 0, for a stage without planes whose grasp places them)."""
    lay = prob.x_layout
    x0 = np.zeros(prob.n_variables)
    for b in lay.select("configuration"):
        x0[b.slice] = q0
    m = prob.hand.model
    d = m.createData()
    pin.forwardKinematics(m, d, q0)
    pin.updateFramePlacements(m, d)
    first = lay.one("contacts").start
    for k, s in enumerate(prob.surfaces):
        oMf = d.oMf[s.frame_id]
        to_obj = oMf.rotation.T @ (obj.position - oMf.translation)
        if prob.pads is not None:  # a hold problem: start at the pad's centre
            x0[first + 2 * k : first + 2 * k + 2] = pad_start(s)
        else:
            x0[first + 2 * k] = facing_angle(s, to_obj)
    if planes:
        guess_planes(prob, x0, obj, trajectory)
    return x0


def guess_forces(prob, x0: np.ndarray, p: np.ndarray) -> None:
    """Set a hold problem's forces in ``x0`` to their start at x0's contacts
    (:func:`~pingrasp.nlp.blocks.hold.starting_forces`)."""
    set_forces(prob, x0, starting_forces(prob.evaluate(x0, p)["wrench_basis"], prob.hold))


def set_forces(prob, x0: np.ndarray, lam) -> None:
    """Write a hold problem's forces unknowns (12 rows, one per disturbance) into ``x0``."""
    for b, row in zip(prob.x_layout.select("forces"), lam, strict=True):
        x0[b.slice] = row


def guess_planes(prob, x0: np.ndarray, obj, trajectory=None) -> None:
    """Set the planes of ``x0`` between each shape and the object at each node's posture.

    ``trajectory`` (N + 1, nq): the postures; without it every node's plane is guessed
    at the posture of node 1 in ``x0``.
    """
    if prob.separation is None:
        return
    lay = prob.x_layout
    q_first = x0[lay.slice("configuration", 1)]
    names = [p.name for p in prob.separation.primitives]
    cache: dict[int, np.ndarray] = {}
    for b in lay.select("plane"):
        if b.node not in cache:
            q = trajectory[b.node] if trajectory is not None else q_first
            cache[b.node] = prob.separation.initial_guess(q, obj)
        i = names.index(b.tag)
        x0[b.slice] = cache[b.node][4 * i : 4 * i + 4]


def coarse_increment(prob, coarse_x: np.ndarray) -> np.ndarray:
    """The 1-node grasp's increment u_1 = [w_1; joint increments] (Pinocchio's v)."""
    lay = prob.coarse.x_layout
    a1 = coarse_x[lay.slice("increment", 1)]
    joints = a1 if prob.S is None else prob.S @ a1
    if lay.select("residual"):  # the joints' residual off the synergies
        joints = joints + coarse_x[lay.slice("residual", 1)]
    return np.r_[coarse_x[lay.slice("wrist", 1)], joints]


#: the unknowns of a node's step: each node of a lifted start takes 1 / N of the 1-node
#: problem's (a residual only where the problem has one)
STEPS = ("wrist", "increment", "residual")


def terminal_blocks(layout, coarse_layout) -> list:
    """The unknowns of the whole problem, not of a node (contacts, hold forces), that the
    1-node problem has too (a block added to a problem's own blocks it has not): a 1-node
    grasp's are those of its N-node problem."""
    return [b for b in layout if b.node is None and coarse_layout.select(b.name, None, b.tag)]


def lift(prob, coarse, obj, q0: np.ndarray) -> np.ndarray:
    """The 1-node grasp ``coarse`` (a GraspResult) spread evenly over ``prob``'s N nodes.

    Node n is q_0 (+) (n / N) u_1 with u_1 the 1-node increment: the wrist moves
    along the screw exp(n w_1 / N), the joints linearly, every step is u_1 / N.
    This is feasible for the N-node problem whenever u_1 is for the 1-node one: the
    step bounds are the totals divided by N, the joint limits hold on the segment
    between two postures within them, and the final posture, contacts and
    final-node planes are those of the 1-node grasp.
    """
    N, lay, clay = prob.nodes, prob.x_layout, prob.coarse.x_layout
    v = coarse_increment(prob, coarse.x)
    x0 = np.zeros(prob.n_variables)
    traj = [q0]
    steps = [name for name in STEPS if clay.select(name, 1)]
    for n in range(1, N + 1):
        for name in steps:
            x0[lay.slice(name, n)] = coarse.x[clay.slice(name, 1)] / N
        q_n = lay.slice("configuration", n)
        x0[q_n] = pin.integrate(prob.hand.model, q0, v * (n / N))
        traj.append(x0[q_n])
    for b in terminal_blocks(lay, clay):
        x0[b.slice] = coarse.x[clay.one(b.name, None, b.tag).slice]
    guess_planes(prob, x0, obj, np.vstack(traj))
    final = {b.tag: b.slice for b in clay.select("plane")}
    for b in lay.select("plane", N):
        if b.tag in final:
            x0[b.slice] = coarse.x[final[b.tag]]
    return x0


def lift_multipliers(prob, coarse, x0: np.ndarray):
    """The 1-node solution's multipliers carried over to its spread start x0 (planes off).

    ``coarse``: the 1-node :class:`~pingrasp.nlp.problem.Solution`.  Returns
    (lam_g, lam_x) for IPOPT, or None where the 1-node problem's rows do not map onto
    ``prob``'s, or the warm stage does not take multipliers.  KKT of the chain q_n =
    integrate(q_(n-1), u_n) with J at the final node only: the final node's chain
    multiplier (costate) is the 1-node problem's, as are the multipliers of its
    coordination rows and of the rows after the nodes (contacts); an earlier node's
    costate is lambda_n = A_n^T lambda_(n+1), with A_n = d integrate(q_n, u_(n+1)) /
    dq_n along the spread start (the identity for the joints); coordination rows of
    earlier nodes get 0.  Bound multipliers: the contacts' and the final posture's
    are the 1-node problem's, and each node's increment bound multipliers are those of
    the 1-node increment (exact for the joints, whose costate is the same at every
    node).  At this start the KKT residual is the 1-node solve's, so IPOPT stops
    without an iteration.
    """
    g, cg, N = prob.g_layout, prob.coarse.g_layout, prob.nodes
    final_rows, coarse_rows = g.stage_extent(N), cg.stage_extent(1)
    tail, coarse_tail = g.terminal_start, cg.terminal_start
    if (
        not prob.options.warm_central
        or prob.chain_jacobian is None
        or final_rows.stop - final_rows.start != coarse_rows.stop - coarse_rows.start
        or g.size - tail != cg.size - coarse_tail
    ):
        return None
    lg1, lx1 = coarse.lam_g, coarse.lam_x
    lam_g = np.zeros(g.size)
    lam_g[tail:] = lg1[coarse_tail:]
    lam_g[final_rows] = lg1[coarse_rows]
    lay, clay = prob.x_layout, prob.coarse.x_layout
    v = coarse_increment(prob, coarse.result.x) / N
    lam = lg1[cg.slice("chain", 1)]
    for n in range(N - 1, 0, -1):  # node n's costate from node n + 1's
        q_n = x0[lay.slice("configuration", n)]
        lam = np.array(prob.chain_jacobian(q_n, v)).T @ lam
        lam_g[g.slice("chain", n)] = lam
    lam_x = np.zeros(prob.n_variables)
    for b in terminal_blocks(lay, clay):
        lam_x[b.slice] = lx1[clay.one(b.name, None, b.tag).slice]
    for n in range(1, N + 1):
        for name in STEPS:
            if clay.select(name, 1):
                lam_x[lay.slice(name, n)] = lx1[clay.slice(name, 1)]
    lam_x[lay.slice("configuration", N)] = lx1[clay.slice("configuration", 1)]
    return lam_g, lam_x


def minimum_jerk(tau: np.ndarray) -> np.ndarray:
    """s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5: the minimum-jerk profile (Flash and Hogan 1985)."""
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


def _steps(prob, x: np.ndarray, layout) -> np.ndarray:
    """(N, 6 + k) steps [w_n; a_n] of a solution ``x`` with the chain's blocks in ``layout``."""
    return np.vstack([np.r_[x[layout.slice("wrist", n)], x[layout.slice("increment", n)]]
                      for n in range(1, prob.nodes + 1)])  # fmt: skip


def dynamic_start(prob, x_kin: np.ndarray, kin_layout, obj, q0, sel, retime: bool = True):
    """x0 of an optimal control problem ``prob`` (a ReachOCP) from a kinematic x.

    Every block the two problems share (by name, node, tag and size) is copied.
    ``retime``: the kinematic reach (constant speed) is spread over nodes 1 ... N - 1
    by the minimum-jerk profile, u_n = (s(n / (N-1)) - s((n-1) / (N-1))) sum_m u_m,
    and node N is at rest (the OCP's zero final velocity); the configurations are
    integrated again (the final one is the kinematic grasp when its steps are equal,
    as the lifted 1-node grasp's are).  The torques are the inverse dynamics of the
    start (synergy model: their least-squares synergy torques on the first n_z).
    """
    lay, N = prob.x_layout, prob.nodes
    x0 = np.zeros(prob.n_variables)
    for b in lay:
        src = kin_layout.select(b.name, b.node, b.tag)
        if len(src) == 1 and src[0].size == b.size:
            x0[b.slice] = x_kin[src[0].slice]
    if retime:
        _retime(prob, x0, q0)
    steps = _steps(prob, x0, lay)
    _set_torques(prob, x0, steps, sel)
    if prob.separation is not None and sel.planes.value == "all":
        traj = np.vstack([q0] + [x0[lay.slice("configuration", n)] for n in range(1, N + 1)])
        guess_planes(prob, x0, obj, traj)
    return x0


def _retime(prob, x0: np.ndarray, q0: np.ndarray) -> None:
    """Move x0's reach along its own path with the minimum-jerk timing, at rest at node N.

    Node n's configuration is the path's at arc parameter s(n / (N-1)) (fractional
    node index N s: the step into that node scaled), node N = node N - 1; the steps
    are then Pinocchio's ``difference`` of successive configurations.
    """
    lay, N, m = prob.x_layout, prob.nodes, prob.hand.model
    steps = _steps(prob, x0, lay)
    path = [q0] + [x0[lay.slice("configuration", n)].copy() for n in range(1, N + 1)]
    s = minimum_jerk(np.arange(N) / (N - 1)) * N
    new = [q0]
    for n in range(1, N):
        k = min(int(np.floor(s[n])), N - 1)
        new.append(pin.integrate(m, path[k], (s[n] - k) * _expand(prob, steps[k])))
    new.append(new[-1])
    for n in range(1, N + 1):
        x0[lay.slice("configuration", n)] = new[n]
        u = pin.difference(m, new[n - 1], new[n])
        x0[lay.slice("wrist", n)] = u[:6]
        a = u[6:] if prob.S is None else np.linalg.lstsq(prob.S, u[6:], rcond=None)[0]
        x0[lay.slice("increment", n)] = a


def _expand(prob, r: np.ndarray) -> np.ndarray:
    return r if prob.S is None else np.r_[r[:6], prob.S @ r[6:]]


def _set_states(prob, x0, steps, q0) -> None:
    lay, q = prob.x_layout, q0
    for n, u in enumerate(steps, start=1):
        x0[lay.slice("wrist", n)] = u[:6]
        x0[lay.slice("increment", n)] = u[6:]
        q = pin.integrate(prob.hand.model, q, _expand(prob, u))
        x0[lay.slice("configuration", n)] = q


def _set_torques(prob, x0, steps, sel) -> None:
    lay, dt = prob.x_layout, prob.dt
    rnea = prob.dyn.function("rnea")
    r = np.vstack([np.zeros(steps.shape[1]), steps / dt])
    for n in range(1, prob.nodes + 1):
        q = x0[lay.slice("configuration", n)]
        v, a = _expand(prob, r[n]), _expand(prob, (r[n] - r[n - 1]) / dt)
        tau = np.array(rnea(q, v, a)).ravel()[6:]
        if prob.S is not None:
            tz = np.zeros(prob.S.shape[1])
            tz[: sel.n_z] = np.linalg.lstsq(prob.S[:, : sel.n_z], tau, rcond=None)[0]
            tau = tz
        x0[lay.slice("torques", n)] = tau
