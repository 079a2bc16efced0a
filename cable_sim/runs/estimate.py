"""Error estimates from companion runs: the same scene at twice the step, on twice the mesh.

* ``step_doubling``: the scene at 2 dt; generalized-alpha is second order, so
  ``err(dt) ~ |x(dt) - x(2 dt)| / (2^2 - 1)`` (Richardson).  Time error only.
* ``mesh_doubling``: the scene with twice the elements; with the element's order 2
  (``cable-sim study`` measures it), ``err(n) ~ |x(n) - x(2n)| * 4 / 3``.  Mesh error.
* ``both`` (``auto`` for dynamic scenes): both companions; the estimate is the root sum of
  squares of the two, each also reported (``time``, ``mesh``).
"""

import time

import numpy as np

from cable_sim.runs.simulate import simulate
from cable_sim.scene import variant
from cable_sim.solvers.errors import SolverError

#: Richardson factors of the companions: ``err ~ |x - x_companion| * factor``.
FACTORS = {"step_doubling": 1.0 / 3.0, "mesh_doubling": 4.0 / 3.0}


def error_method(scene):
    """The error-estimate method a scene asks for (``auto`` picks by scene kind)."""
    m = scene.solver.error_estimate
    if m == "auto":
        return "both" if scene.dynamic else "mesh_doubling"
    return m


def companion_scene(scene, method):
    """The coarser (time) or finer (mesh) companion of a scene for the error estimate."""
    changes = {"solver.error_estimate": "none"}
    if method == "step_doubling":
        changes.update({"solver.dt": 2.0 * scene.solver.dt, "solver.output_every": 1})
    else:
        changes["cable.elements"] = 2 * scene.cable.elements
    return variant(scene, changes)


def estimate_error(scene, summary, trajectory_samples=None, setup=None, companion_hook=None,
                   progress=False):
    """Error estimate of the tip position (and, through the hook, the life) from companions.

    ``setup(sim)`` gives a companion's observers; ``companion_hook(companion_sim, factor)``
    may add entries (e.g. the life's error from the companion's point histories).
    """
    method = error_method(scene)
    if method == "none":
        return {"method": "none"}
    parts = ["step_doubling", "mesh_doubling"] if method == "both" else [method]
    found = {}
    t0 = time.perf_counter()
    for m in parts:
        comp = companion_scene(scene, m)
        label = "error estimate (2 dt)" if m == "step_doubling" else "error estimate (2x mesh)"
        try:
            cs, csim, _ = simulate(comp, trajectory_samples=trajectory_samples, setup=setup,
                                   progress=progress, label=label)
        except SolverError as exc:
            return {"method": method, "error": f"{m} companion run failed: {exc}"}
        diff = np.array(summary["tip_position_m"]) - np.array(cs["tip_position_m"])
        one = {"tip_position_m": (np.abs(diff) * FACTORS[m]).tolist(),
               "tip_position_norm_m": float(np.linalg.norm(diff) * FACTORS[m])}
        if companion_hook is not None:
            one.update(companion_hook(csim, FACTORS[m]))
        found[m] = one
    if len(parts) == 1:
        out = dict(found[parts[0]])
    else:
        t_, m_ = found["step_doubling"], found["mesh_doubling"]
        out = {"tip_position_m": np.hypot(t_["tip_position_m"], m_["tip_position_m"]).tolist(),
               "tip_position_norm_m": float(np.hypot(t_["tip_position_norm_m"],
                                                     m_["tip_position_norm_m"])),
               "time": t_, "mesh": m_}
        for key, where in (("life_rel", "life_point"), ("reaction_rel", "reaction_joint"),
                           ("critical_life_rel", None)):
            if key in t_ and key in m_:
                out[key] = float(np.hypot(t_[key], m_[key]))
                if where:   # named after the larger part
                    out[where] = (t_ if t_[key] > m_[key] else m_)[where]
        for key in ("life_method", "critical_point"):
            if key in m_:
                out[key] = m_[key]
        if "reactions_rel" in t_ and "reactions_rel" in m_:
            out["reactions_rel"] = {
                jn: {k: float(np.hypot(v, m_["reactions_rel"].get(jn, {}).get(k, 0.0)))
                     for k, v in r.items()} for jn, r in t_["reactions_rel"].items()}
    out["method"] = method
    out["companion_run_time_s"] = time.perf_counter() - t0
    return out


def run(scene, observers=(), progress=False, trajectory_samples=None, setup=None,
        companion_setup=None, companion_hook=None):
    """Solve a scene and attach its error estimate; returns (summary, sim, final state)."""
    summary, sim, state = simulate(scene, observers, progress, trajectory_samples, setup)
    summary["error_estimate"] = estimate_error(scene, summary, trajectory_samples,
                                               companion_setup, companion_hook, progress)
    return summary, sim, state
