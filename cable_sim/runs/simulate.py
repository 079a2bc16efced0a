"""Running a scene once: the installed state, then the stepper in a loop with observers.

Observers are callables ``observer(sim, state)``: called at t = 0 and every
``solver.output_every`` steps (and at the end), or at every step when they say
``every_step = True`` (what fatigue counts must not be thinned by the output stride).
"""

import time

import numpy as np

from cable_sim.io.progress import Progress
from cable_sim.mechanics.constraints.clamp import NodeClamp
from cable_sim.mechanics.constraints.dot import Role
from cable_sim.mechanics.frames import FixedFrame
from cable_sim.mechanics.model import Model
from cable_sim.runs.build import build
from cable_sim.runs.observers import StateBlock, StrainGuard, observe
from cable_sim.runs.twist import check_twist
from cable_sim.scene import SceneError
from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.fused import advance, program_for
from cable_sim.solvers.generalized_alpha import State
from cable_sim.solvers.statics import solve_static


def simulate(scene, observers=(), progress=False, trajectory_samples=None, setup=None,
             label=""):
    """Solve a scene once; returns (summary dict without error estimate, simulation, state).

    The installed state is the static equilibrium at t = 0; a dynamic scene then steps the
    same incremental stepper to its duration.  ``setup(sim)`` may return more observers
    (those that need the built model).  ``progress`` reports on stderr under ``label``.
    """
    t_start = time.perf_counter()
    sim = build(scene, trajectory_samples)
    if scene.dynamic:
        check_twist(scene, sim, run_duration(scene, sim))
    observers = list(observers) + (list(setup(sim)) if setup else [])
    every_step = [ob for ob in observers if getattr(ob, "every_step", False)]
    at_output = [ob for ob in observers if not getattr(ob, "every_step", False)]
    md = sim.model
    guard = StrainGuard(sim.cable, scene.solver.max_strain)
    st = _installed(scene, sim)
    newton = st.newton_iterations
    if scene.load.release:
        # the installed state carried the tip force; the motion starts without it
        md.loads[sim.tip_index: sim.tip_index + 3] -= scene.load.tip_force
    steps, t_end = 0, 0.0
    max_phi = float(np.max(np.abs(md.phi(st.q, 0.0)), initial=0.0))
    if not scene.dynamic:
        state = State(0.0, st.q, np.zeros(md.n), np.zeros(md.n), np.zeros(md.n), st.lam)
        guard(sim, state, force=True)
        for ob in observers:
            ob(sim, state)
    else:
        state = sim.stepper.initial_state(st.q, sim.v0, 0.0)
        guard(sim, state, force=True)
        for ob in observers:
            ob(sim, state)
        dt = scene.solver.dt
        duration = run_duration(scene, sim)
        n_steps = int(round(duration / dt))
        if n_steps < 1:
            raise SceneError(f"{scene.path}: the run of {duration:g} s is shorter than one "
                             f"step of solver.dt = {dt:g} s")
        every = scene.solver.output_every
        prog = Progress(duration, "s simulated", label, enabled=progress)
        program = program_for(sim.stepper)
        k = 0
        rows = []
        while k < n_steps:
            if program is not None:
                # many steps in one compiled call, handed to the observers as a block
                nb = min(BLOCK, n_steps - k)
                state, (T, Q, V, L, FC) = advance(sim.stepper, program, state, dt, nb)
                block = StateBlock(T, Q, V, L, FC)
            else:
                nb = 1
                state = sim.stepper.step(state, dt)
                rows.append(state)
            max_phi = max(max_phi, sim.stepper.last_phi)
            if not np.all(np.isfinite(state.q)):
                raise SolverError(f"non-finite coordinates at t={state.t:.6g} s")
            k += nb
            if program is None:
                if len(rows) < BLOCK and k < n_steps:
                    prog.update(state.t)
                    continue
                block, rows = _block(md, rows), []
            steps_ = np.arange(k - len(block.t) + 1, k + 1)
            keep = (steps_ % every == 0) | (steps_ == n_steps)
            _flush(sim, block, keep, every_step, at_output, guard, last=k == n_steps)
            prog.update(state.t)
        prog.close()
        steps, t_end = n_steps, state.t
        newton += sim.stepper.stats["newton_iterations"]
    summary = {
        "scene": scene.path,
        "kind": scene.scene.kind,
        # the run alone; run_job and the commands replace run_time_s by what a user waits for
        "run_time_s": time.perf_counter() - t_start,
        "solve_time_s": time.perf_counter() - t_start,
        "simulated_time_s": t_end,
        "steps": steps,
        "newton_iterations": int(newton),
        "tip_position_m": sim.tip(state.q).tolist(),
        "max_constraint_violation": max_phi,
        "peak_strain": guard.peak,
        "warnings": strain_warnings(guard.peak),
        "notices": list(sim.notices or []),
        "solver": {"factorizations": sim.stepper.stats["factorizations"],
                   "rejected_steps": sim.stepper.stats["rejected_steps"],
                   "linear": md.linear,
                   "kernels": sim.cable.element.kernels},
    }
    return summary, sim, state


#: Steps handed to the observers at once.
BLOCK = 256


def _block(model, states):
    return StateBlock(np.array([s.t for s in states]), np.array([s.q for s in states]),
                      np.array([s.v for s in states]), np.array([s.lam for s in states]),
                      np.array([model.constraint_forces(s.q, s.t, s.lam) for s in states]))


def _flush(sim, block, keep, every_step, at_output, guard, last):
    """Observers' share of a block of steps: every step, or the output steps (``keep``)."""
    for ob in every_step:
        observe(ob, sim, block)
    if keep.any():
        out = block if keep.all() else block.select(keep)
        guard.observe(sim, out, force=last)
        for ob in at_output:
            observe(ob, sim, out)


def strain_warnings(peak):
    """The summary's warnings about the run's largest strain (empty when small)."""
    if peak["value"] <= peak["small_strain_limit"]:
        return []
    return [f"peak strain {peak['value']:.3g} at {peak['point']} (t = {peak['t']:.4g} s) is "
            f"beyond small strain ({peak['small_strain_limit']:g}): the St. Venant-Kirchhoff "
            "material is a small-strain model; read the results as indicative"]


def free_joints(sim):
    """Joints of the robot that the trajectory does not drive (free: no spring or damper)."""
    if sim.robot is None or sim.trajectory is None:
        return []
    return [jn for jn in sim.robot.robot.joint_names if jn not in sim.trajectory.names]


def _installed(scene, sim):
    """The installed state; a failure caused by a free joint names it (bad input)."""
    import warnings
    with warnings.catch_warnings():
        # a singular tangent is reported as the solver's one-line error, not as warnings
        warnings.simplefilter("ignore")
        try:
            return installed_state(scene, sim)
        except SolverError as exc:
            free = free_joints(sim)
            n = sim.cable.n_elements
            if not free and n > 100:
                raise SolverError(f"{exc}; with {n} elements the static solver's tolerance "
                                  "meets the round-off of the tangent (a few hundred elements "
                                  "is its limit): use fewer elements") from None
            if not free:
                raise
            raise SceneError(
                f"{scene.path}: the trajectory does not drive joint(s) {', '.join(free)} "
                f"({getattr(sim.trajectory, 'source', 'trajectory')} drives "
                f"{', '.join(sim.trajectory.names) or 'none'}): a free joint has no spring or "
                f"damper, so the cable has no installed state ({exc}); drive it") from None


def installed_state(scene, sim):
    """Static equilibrium at t = 0; with ``load.release`` and a ``tip_displacement``, the
    equilibrium with the free end held there (a hand-deflected cable before release)."""
    md = sim.model
    if sim.route is not None:
        from cable_sim.runs.mounting import mount
        return mount(sim)
    disp = np.asarray(scene.load.tip_displacement, float)
    if not (scene.load.release and np.any(disp != 0.0)):
        return solve_static(md, t=0.0)
    i = sim.tip_index
    q_hold = md.q0.copy()
    q_hold[i: i + 3] += disp
    nv = md.cable.coords_per_node
    hold = NodeClamp(i, md.cable.element.vectors, q_hold[i: i + nv], FixedFrame(), 0.0,
                     "position", "hold", Role("hold", node=i))
    held = Model(md.cable, md.q0, md.constraints + [hold], md.loads, md.parts,
                 force_elements=md.force_elements)
    st = solve_static(held, t=0.0, first_increment=0.1)
    st.lam = st.lam[: md.m]
    return st


def run_duration(scene, sim):
    """``scene.duration``, or for a robot scene without one, all repeats of its trajectory."""
    d = scene.scene.duration
    if d <= 0 and sim.trajectory is not None:
        d = sim.trajectory.duration
    return d
