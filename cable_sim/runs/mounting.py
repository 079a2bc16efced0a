"""Mounting a routed cable: the installed state of a dress pack.

The cable starts in its manufactured (stress-free) shape, laid out from its first clip.
Phase 1 (displacement stepping): every hold is a frame moving from where the manufactured
shape has it to its place on the robot at t = 0 (``routing.MountFrame``; the continuation
parameter is passed to the static solver as the time, the robot's joints are frozen at
t = 0), with no loads; sliding guides hold their arc length.  Each step is a static
equilibrium from the last; a step whose Newton fails is halved.  Phase 2: the real
constraints (guides free to slide), gravity (the static solver's load stepping), springs
(ramped by their ``scale`` when the full force does not converge at once) and contact.

The mounting leaves the pre-stress of the route: ``mounting_report`` gives the holds'
reactions and the peak bending strain and curvature the installed cable carries.
"""

import numpy as np

from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.statics import solve_static

MIN_STEP = 1.0 / 4096


def _continue(solve, steps, what):
    """Advance a parameter from 0 to 1 in ``steps`` steps, halving failed ones; returns the
    number of accepted steps."""
    lam, d, done = 0.0, 1.0 / steps, 0
    while lam < 1.0 - 1e-12:
        trial = min(1.0, lam + d)
        try:
            solve(trial)
        except SolverError as exc:
            d *= 0.5
            if d < MIN_STEP:
                raise SolverError(f"mounting: {what} stopped at {lam:.4g} of the way ({exc})")
            continue
        lam, done = trial, done + 1
        d = min(2 * d, 1.0 / steps)
    return done


def mount(sim):
    """The installed state of a routed simulation (a ``StaticResult``-like object with
    ``q, lam, newton_iterations``) and the steps taken."""
    md, mm = sim.model, sim.mount_model
    state = {"q": mm.q0.copy(), "its": 0}

    def phase1(lam):
        st = solve_static(mm, q0=state["q"], t=lam)
        state["q"], state["its"] = st.q, state["its"] + st.newton_iterations

    steps1 = _continue(phase1, sim.scene.mount.steps, "moving the holds to the route")
    springs = sim.route.springs
    final = {}

    def phase2(mu):
        for sp in springs:
            sp.scale = mu
        st = solve_static(md, q0=state["q"], t=0.0)
        state["q"], state["its"] = st.q, state["its"] + st.newton_iterations
        final["st"] = st

    try:
        phase2(1.0)
        steps2 = 1
    except SolverError:
        steps2 = _continue(phase2, 8, "loading the springs")
    finally:
        for sp in springs:
            sp.scale = 1.0
    st = final["st"]
    st.newton_iterations = state["its"]
    st.mount_steps = steps1 + steps2
    return st


def mounting_report(sim, q, lam):
    """The installed state's pre-stress: holds' reactions, springs, peak bending."""
    md = sim.model
    rows, r = {}, 0
    for c in md.constraints:
        rows[id(c)] = slice(r, r + c.m)
        r += c.m
    holds = {}
    for c in sim.route.clips:
        F, tau = c.reaction(q, 0.0, lam[rows[id(c)]])
        R = c.hold_rotation(q, 0.0)
        holds[c.name] = {"force_N": float(np.linalg.norm(F)),
                         "torque_Nm": float(np.linalg.norm(tau)),
                         "force_local_N": (R.T @ F).tolist(),
                         "torque_local_Nm": (R.T @ tau).tolist()}
        if hasattr(c, "s_index"):
            holds[c.name]["s_m"] = c.position(q)
    springs = {}
    for sp in sim.route.springs:
        length, T, _ = sp.state(q, None, 0.0)
        springs[sp.name] = {"length_m": length, "force_N": T}
    return {"holds": holds, "springs": springs,
            "strain_energy_J": sim.cable.strain_energy(q[: sim.cable.n])}


def slid_lengths(sim, q):
    """Guide name -> how far the cable slid through it since mounting, m (+: towards its
    end)."""
    return {g.name: g.position(q) - s0 for g, s0 in zip(sim.route.guides, sim.route.slide_q0)}
