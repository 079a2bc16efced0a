"""Error estimates from companion runs: the same scene coarser in time and mesh, or at twice
the step, or on twice the mesh.

* ``coarse`` (``auto``): one companion on half the elements and, for a dynamic scene, at
  twice the step: both errors are second order (the elements' with their strain recovery,
  generalized-alpha's), so both grow 4 times and ``err ~ |x - x_coarse| / (r^2 - 1)``
  (``r = 2``; ``r = n / (n // 2)`` capped at 2 for an odd mesh, which errs on the large
  side).  It costs about a quarter of the run, where the two companions below cost 2.5
  runs; ``cable-sim study`` shows how close it is (README).
* ``step_doubling``: the scene at 2 dt; generalized-alpha is second order, so
  ``err(dt) ~ |x(dt) - x(2 dt)| / (2^2 - 1)`` (Richardson).  Time error only.
* ``mesh_doubling``: the scene with twice the elements; with the element's order 2
  (``cable-sim study`` measures it), ``err(n) ~ |x(n) - x(2n)| * 4 / 3``.  Mesh error.
* ``both`` (``auto`` for dynamic scenes): both companions; the estimate is the root sum of
  squares of the two, each also reported (``time``, ``mesh``).
"""

import dataclasses
import time

import numpy as np

from cable_sim.runs.simulate import simulate
from cable_sim.scene import variant
from cable_sim.scene.checks import check_scene
from cable_sim.solvers.errors import SolverError

#: Richardson factors of the companions: ``err ~ |x - x_companion| * factor``.
FACTORS = {"step_doubling": 1.0 / 3.0, "mesh_doubling": 4.0 / 3.0}

#: Order of convergence in h of the points' strain: every element with its default
#: recovery converges as h^2 (``cable-sim study``, README); ancf3243's pointwise strain
#: at a clamp as h.
ORDER, ORDER_POINTWISE_3243 = 2, 1


#: Fewest elements of a chain for the ``coarse`` companion: its half-mesh must still bend
#: like the cable (one element does not: the paper's 3 ancf3243 elements against 1 moved
#: the life 8e4 times).
MIN_COARSE = 4


def error_method(scene):
    """The error-estimate method a scene asks for (``auto``: ``coarse``, or ``both`` for a
    mesh too coarse to halve, ``MIN_COARSE``)."""
    m = scene.solver.error_estimate
    if m == "auto":
        m = "coarse"
    if m == "coarse" and min_elements(scene) < MIN_COARSE:
        return "both" if scene.dynamic else "mesh_doubling"
    return m


def min_elements(scene):
    """The fewest elements of any chain of the scene."""
    return min([scene.cable.elements] + [c.elements for c in scene.cables])


def order(scene):
    """The convergence order in h the estimate assumes for the scene's element."""
    from cable_sim.runs.life import strain_recovery
    if scene.cable.element == "ancf3243" and not strain_recovery(scene):
        return ORDER_POINTWISE_3243
    return ORDER


def coarse_factor(scene):
    """Richardson factor of the ``coarse`` companion (see the module docstring): the mesh
    error grows ``r^p`` times, the time error (second order, ``p <= 2``) at least as much."""
    n = scene.cable.elements
    return 1.0 / (min(n / (n // 2), 2.0) ** order(scene) - 1.0)


def companion_scene(scene, method):
    """The companion of a scene for the error estimate: coarser (``coarse``: half the
    elements of every chain, twice the step), coarser in time or finer in mesh."""
    changes = {"solver.error_estimate": "none"}
    if method in ("step_doubling", "coarse") and scene.dynamic:
        changes.update({"solver.dt": 2.0 * scene.solver.dt, "solver.output_every": 1})
    scale = {"coarse": 0.5, "mesh_doubling": 2.0}.get(method)
    if scale is None:
        return variant(scene, changes)
    changes["cable.elements"] = int(scene.cable.elements * scale)
    new = variant(scene, changes)
    if scene.cables:
        new = dataclasses.replace(new, cables=tuple(
            dataclasses.replace(c, elements=int(c.elements * scale)) for c in scene.cables))
        check_scene(new)
    return new


def factor_of(scene, method):
    """``err ~ |x - x_companion| * factor`` for a companion method."""
    return coarse_factor(scene) if method == "coarse" else FACTORS[method]


LABELS = {"step_doubling": "error estimate (2 dt)", "mesh_doubling": "error estimate (2x mesh)",
          "coarse": "error estimate (half mesh, 2 dt)"}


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
        label = LABELS[m] if scene.dynamic or m != "coarse" else "error estimate (half mesh)"
        try:
            cs, csim, _ = simulate(comp, trajectory_samples=trajectory_samples, setup=setup,
                                   progress=progress, label=label)
        except SolverError as exc:
            return {"method": method, "error": f"{m} companion run failed: {exc}"}
        diff = np.array(summary["tip_position_m"]) - np.array(cs["tip_position_m"])
        f = factor_of(scene, m)
        one = {"tip_position_m": (np.abs(diff) * f).tolist(),
               "tip_position_norm_m": float(np.linalg.norm(diff) * f)}
        if companion_hook is not None:
            one.update(companion_hook(csim, f))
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
