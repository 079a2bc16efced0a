"""The warnings a dress-pack engineer reads first, from a run's records.

* the bend radius below ``cable.min_bend_radius`` (default 7.5 times the section's largest
  dimension: robot cable makers ask 7.5 to 10 d for moving cables);
* a taut span: end-to-end distance over its length along the cable above
  ``checks.taut_ratio`` (a cable pulled straight between its holds; spans ending at a
  sliding guide are the retractor's, whose travel stops are checked instead);
* drive torques above the robot description's effort limits, positions beyond its limits
  and peak joint velocities beyond its velocity limits (the trajectory sampled at
  ``checks.velocity_samples`` instants: a rest-to-rest quintic peaks at 1.875 times its
  average rate, which a check of sample-to-sample rates misses);
* moving links without inertia data, or all with the same (placeholder) mass and inertia:
  the drive torques then mean little.
"""

import numpy as np

#: ``cable.min_bend_radius = 0``: this many times the section's largest dimension.
BEND_RADIUS_FACTOR = 7.5


def min_bend_radius(scene):
    """The bend-radius limit of the scene's cable, m."""
    c = scene.cable
    if c.min_bend_radius > 0:
        return c.min_bend_radius
    size = c.diameter if c.section in ("circle", "annulus") else max(c.width, c.height)
    return BEND_RADIUS_FACTOR * size


def thickness(scene):
    """The section's largest dimension, m."""
    c = scene.cable
    return c.diameter if c.section in ("circle", "annulus") else max(c.width, c.height)


def bend_warnings(scene, bending):
    """A warning when the run bends the cable tighter than its limit."""
    r, limit = bending["min_bend_radius_m"], bending["min_bend_radius_limit_m"]
    if not r < limit:
        return []
    d = thickness(scene)
    return [f"bend radius {r * 1000:.3g} mm ({r / d:.2g} d) at {bending['at']} (t = "
            f"{bending['t']:.4g} s) is below cable.min_bend_radius {limit * 1000:.3g} mm "
            f"({limit / d:.2g} d)"]


def taut_warnings(scene, spans):
    """A warning for every span pulled (nearly) straight."""
    out = []
    for name, (ratio, t) in spans.items():
        if ratio > scene.checks.taut_ratio:
            out.append(f"span {name} is taut: end-to-end distance {ratio:.3f} of its length "
                       f"along the cable (t = {t:.4g} s; checks.taut_ratio = "
                       f"{scene.checks.taut_ratio:g})")
    return out


def spring_warnings(sim, springs):
    """A warning for every spring that reached a travel stop (the route ran out of slack)."""
    out = []
    for sp in sim.route.springs:
        r = springs[sp.name]
        if sp.max_length and r["max_length_m"] > sp.max_length:
            out.append(f"spring {sp.name} reached its travel stop: length "
                       f"{r['max_length_m']:.4g} m, max_length {sp.max_length:g} m (the route "
                       "ran out of slack)")
        if sp.min_length and r["min_length_m"] < sp.min_length:
            out.append(f"spring {sp.name} reached its travel stop: length "
                       f"{r['min_length_m']:.4g} m, min_length {sp.min_length:g} m")
    return out


def _moving_links(robot):
    return [ln for name, ln in robot.links.items() if ln.parent is not None
            and ln.joint_type != "fixed"]


def inertia_warnings(robot):
    """Moving links without inertia data, or all alike."""
    moving = _moving_links(robot)
    out = []
    absent = [ln.name for ln in moving if not ln.inertial_given]
    if absent:
        out.append(f"links {', '.join(absent)} have no <inertial> in the robot description: "
                   "massless, so the drive torques leave them out")
    given = [ln for ln in moving if ln.inertial_given]
    if len(given) >= 2:
        m0, I0 = given[0].mass, given[0].inertia
        if all(ln.mass == m0 and np.array_equal(ln.inertia, I0) for ln in given[1:]):
            out.append(f"links {', '.join(ln.name for ln in given)} all have mass {m0:g} kg and "
                       "the same inertia: placeholder values, so the drive torques are not the "
                       "robot's")
    return out


def trajectory_warnings(robot, traj, samples):
    """Positions beyond the limits and peak velocities beyond the velocity limits."""
    if traj is None or not hasattr(traj, "duration"):
        return []
    times = np.linspace(0.0, traj.duration, samples)
    P, V = [], []
    for t in times:
        p, v, _ = traj(t)
        P.append(p), V.append(v)
    P, V = np.array(P), np.abs(np.array(V))
    out = []
    for j, jn in enumerate(traj.names):
        link = robot.links.get(robot.joints.get(jn, ""), None)
        if link is None:
            continue
        lo = -np.inf if link.lower is None else link.lower
        hi = np.inf if link.upper is None else link.upper
        if lo < hi and np.isfinite([lo, hi]).any():
            k = int(np.argmax(np.maximum(lo - P[:, j], P[:, j] - hi)))
            if P[k, j] < lo - 1e-9 or P[k, j] > hi + 1e-9:
                out.append(f"joint {jn} reaches {P[k, j]:.4g} at t = {times[k]:.4g} s, beyond "
                           f"its limits [{lo:.4g}, {hi:.4g}]")
        vmax = link.velocity_limit
        k = int(np.argmax(V[:, j]))
        if vmax and V[k, j] > vmax * (1 + 1e-9):
            out.append(f"joint {jn} peaks at {V[k, j]:.4g} /s at t = {times[k]:.4g} s, beyond "
                       f"its velocity limit {vmax:.4g} /s")
    return out


def effort_warnings(robot, reactions):
    """Drive torques above the effort limits (where the description gives one)."""
    out = []
    for jn, r in reactions.items():
        link = robot.links.get(robot.joints.get(jn, ""), None)
        if link is None or "peak_drive_torque" not in r or not link.effort_limit:
            continue
        if r["peak_drive_torque"] > link.effort_limit:
            unit = "N" if link.joint_type == "prismatic" else "N m"
            out.append(f"joint {jn} needs a drive torque of {r['peak_drive_torque']:.4g} {unit}, "
                       f"above its effort limit {link.effort_limit:.4g} {unit}")
    return out


def robot_warnings(scene, sim, reactions):
    """Every robot check (``checks.limits``)."""
    if sim.robot is None or not scene.checks.limits:
        return []
    robot = sim.robot.robot
    return (effort_warnings(robot, reactions)
            + trajectory_warnings(robot, sim.trajectory, scene.checks.velocity_samples)
            + inertia_warnings(robot))
