"""The cable's installed (static equilibrium) state at a pose, for a start or a restart.

Newton from the stress-free reference converges for poses near the one the scene was
built at; a pose far from it (a robot that starts, or comes back, elsewhere) is reached by
continuation: intermediate poses from the last installed one, each solved from the
previous solution, at distinct times just before the install time (the kinematics cache is
keyed by time), 8, then 32, then 128 of them.
"""

import numpy as np

from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.statics import solve_static

__all__ = ["install"]


def install(sim, t, pose=None, installed=None):
    """The installed state at ``t`` with ``sim.trajectory`` holding ``pose``.

    Parameters
    ----------
    sim : cable_sim.runs.build.Simulation
    t : float
        Model time of the state, s.
    pose : array_like, optional
        Joint positions (default: the trajectory's last knot).
    installed : tuple, optional
        ``(pose, q)`` of the last install, where continuation starts.

    Returns
    -------
    state : cable_sim.solvers.generalized_alpha.State
    installed : tuple
        ``(pose, q)`` of this install.

    Raises
    ------
    SolverError
        If not even continuation finds the equilibrium.
    """
    md, traj = sim.model, sim.trajectory
    pose = np.array(traj.q[-1] if pose is None else pose, float)
    try:
        st = solve_static(md, t=t)
    except SolverError:
        if installed is None:
            raise
        p0, q_prev = installed
        for n in (8, 32, 128):
            try:
                for k in range(1, n + 1):
                    tk = t - (n - k) * 1e-7
                    traj.reset(tk, p0 + (pose - p0) * k / n)
                    st = solve_static(md, q0=q_prev if k == 1 else st.q, t=tk)
                break
            except SolverError:
                if n == 128:
                    traj.reset(t, pose)
                    raise
    return sim.stepper.initial_state(st.q, None, t), (pose.copy(), st.q.copy())
