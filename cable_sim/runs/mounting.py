"""Mounting a routed cable: the installed state of a dress pack.

The cable starts in its manufactured (stress-free) shape, laid out from its first clip.
Phase 1 (displacement stepping): every hold is a frame moving from where the manufactured
shape has it to its place on the robot at t = 0 (``routing.MountFrame``; the continuation
parameter is passed to the static solver as the time, the robot's joints are frozen at
t = 0), with the loads growing in proportion; sliding guides hold their arc length.  Then the loads and springs
with the guides still holding (``CoordinateLock``).  Each step is a static
equilibrium from the last; a step whose Newton fails is halved.  Phase 2: the real
constraints (guides free to slide), gravity and springs (both ramped together, springs
by their ``scale``, when the full loads do not converge at once) and contact.

The mounting leaves the pre-stress of the route: ``mounting_report`` gives the holds'
reactions and the peak bending strain and curvature the installed cable carries.
"""

import numpy as np

from cable_sim.mechanics.model import Model
from cable_sim.runs.dresspack import CoordinateLock
from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.linear import Factorization
from cable_sim.solvers.statics import solve_static

MIN_STEP = 1.0 / 4096
#: Stiffness on a guide's arc length at the first release step (then softened to 0), N/m.
RELEASE_STIFFNESS = 1.0e3


class SlideSpring:
    """A spring on one coordinate (a guide's arc length) towards a value, a force element."""

    def __init__(self, index, value, stiffness=0.0):
        self.index, self.value, self.stiffness = int(index), float(value), stiffness

    def forces(self, q, v, t):
        Q = np.zeros(len(q))
        Q[self.index] = -self.stiffness * (q[self.index] - self.value)
        return Q

    def jacobians(self, q, v, t):
        i = np.array([self.index])
        return self.forces(q, v, t), i, i, np.array([self.stiffness]), np.zeros(1)


class Equilibrium:
    """A static equilibrium: coordinates, multipliers, Newton iterations, steps taken."""

    def __init__(self, q, lam, newton_iterations=0, mount_steps=0):
        self.q, self.lam = q, lam
        self.newton_iterations, self.mount_steps = newton_iterations, mount_steps


def _residual(model, q, lam, t):
    return np.concatenate([model.phi_q(q, t).T @ lam - model.forces(q, None, t),
                           model.phi(q, t)])


def newton(model, q, lam, t, tol=1e-10, max_iter=40):
    """``_newton`` with Deuflhard's test, retried with the residual test when it fails (the
    first is the faster on a stiff cable, 20x on the KR16 route's mounting; the second gets
    a guide's release from a straight, flat start that the first stalls on)."""
    try:
        return _newton(model, q, lam, t, tol, max_iter, natural=True)
    except SolverError:
        return _newton(model, q, lam, t, tol, max_iter, natural=False)


def _newton(model, q, lam, t, tol=1e-10, max_iter=40, natural=True):
    """Static Newton from ``(q, lam)`` (the multipliers of the last step: the constraints'
    Hessian term is right from the first iteration, which the static solver's zero start
    is not, and a guide's slide needs it), damped by a backtracking line search that takes a
    step when (``natural``, Deuflhard's natural monotonicity test, as the static solver) the
    simplified correction at the trial point shrinks, or else its residual;
    SolverError when it does not converge."""
    n = model.n
    res = _residual(model, q, lam, t)
    for it in range(1, max_iter + 1):
        A, _ = model.iteration_matrix(q, None, t, cm=0.0, ck=1.0, cc=0.0, lam=lam)
        try:
            fact = Factorization(A)
            d = fact.solve(-res)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            raise SolverError(f"singular tangent ({exc})") from None
        if not np.all(np.isfinite(d)):
            raise SolverError("non-finite Newton correction")
        if np.max(np.abs(d[:n])) <= tol:
            return q + d[:n], lam + d[n:], it
        dn, r0, alpha = np.linalg.norm(d), np.linalg.norm(res), 1.0
        for _ in range(12 if natural else 10):
            qt, lt = q + alpha * d[:n], lam + alpha * d[n:]
            rt = _residual(model, qt, lt, t)
            if not np.all(np.isfinite(rt)):
                pass
            elif natural and np.linalg.norm(fact.solve(-rt)) <= (1 - 0.5 * alpha) * dn:
                break
            elif not natural and np.linalg.norm(rt) < (1.0 - 1e-4 * alpha) * r0:
                break
            alpha *= 0.5
        else:
            # no decrease even for tiny steps (the slide of a straight cable is flat to
            # first order): the full step, which Newton's own contraction then judges
            qt, lt = q + d[:n], lam + d[n:]
            rt = _residual(model, qt, lt, t)
        q, lam, res = qt, lt, rt
    raise SolverError(f"no convergence in {max_iter} Newton iterations")


def _at_once_or_continue(solve, steps, what):
    """``solve(1.0)`` in one step, else by ``_continue``; the number of accepted steps."""
    try:
        solve(1.0)
        return 1
    except SolverError:
        return _continue(solve, steps, what)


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
    state = {"q": mm.q0.copy(), "lam": np.zeros(mm.m), "its": 0}
    full = mm.loads.copy()

    def phase1(lam):
        # the loads (gravity) grow with the holds' travel: a sagging cable pushed end-on
        # bends on, where a perfectly straight one would have to buckle (a bifurcation)
        mm.loads[:] = lam * full
        q, mult, its = newton(mm, state["q"], state["lam"], lam)
        state.update(q=q, lam=mult, its=state["its"] + its)

    steps1 = _continue(phase1, sim.scene.mount.steps, "moving the holds to the route")
    locks = [c for c in mm.constraints if isinstance(c, CoordinateLock)]
    scaled = sim.route.springs + ([sim.contact] if sim.contact is not None else [])
    if locks:
        # loaded with the guides still holding their arc lengths: a straight cable in a
        # guide has no stiffness along the slide (the configurational force M^2 / 2EI is
        # zero with its derivative), so the slide is released from a bent state
        held = Model(md.cable, md.q0, md.constraints + locks, md.loads.copy(), md.parts,
                     force_elements=md.force_elements)
        try:
            st = solve_static(held, q0=state["q"], t=0.0)
            state.update(q=st.q, lam=st.lam[: md.m], its=state["its"] + st.newton_iterations)
        except SolverError:
            held_lam = {"lam": np.zeros(held.m)}

            def locked(mu):
                # springs, contact and loads together (a cable mounted into a shape is
                # pushed out gradually)
                for sp in scaled:
                    sp.scale = mu
                held.loads[:] = mu * md.loads
                q, mult, its = newton(held, state["q"], held_lam["lam"], 0.0)
                held_lam["lam"] = mult
                state.update(q=q, lam=mult[: md.m], its=state["its"] + its)
            try:
                _continue(locked, 8, "loading the route with the guides held")
            finally:
                for sp in scaled:
                    sp.scale = 1.0
    else:
        state["lam"] = np.zeros(md.m)
    springs = scaled
    final = {}
    loads = md.loads.copy()

    def phase2(mu):
        # springs and loads together: a guide's cable pulled by a spring alone may have no
        # equilibrium (it slides out) until the loads that hold it are there too
        for sp in springs:
            sp.scale = mu
        md.loads[:] = mu * loads
        if locks:
            q, mult, its = newton(md, state["q"], state["lam"], 0.0)
            st = Equilibrium(q, mult, its)
        else:
            st = solve_static(md, q0=state["q"], t=0.0, min_increment=1.0)
        state.update(q=st.q, lam=st.lam, its=state["its"] + st.newton_iterations)
        final["st"] = st

    def release(mu):
        # the guides let go gradually: a spring on each arc length, softened to nothing
        for lk in soft:
            lk.stiffness = RELEASE_STIFFNESS * (1.0 / mu - 1.0)
        q, mult, its = newton(soft_model, state["q"], state["lam"], 0.0)
        state.update(q=q, lam=mult, its=state["its"] + its)
        final["st"] = Equilibrium(q, mult, its)

    try:
        if locks:
            soft = [SlideSpring(lk.cols[0], lk.value) for lk in locks]
            soft_model = Model(md.cable, md.q0, md.constraints, md.loads, md.parts,
                               force_elements=md.force_elements + soft)
            steps2 = _at_once_or_continue(release, 4, "releasing the guides")
        else:
            steps2 = _at_once_or_continue(phase2, 8, "loading the springs and the loads")
    finally:
        for sp in springs:
            sp.scale = 1.0
        md.loads[:] = loads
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
