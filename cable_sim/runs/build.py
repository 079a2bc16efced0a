"""From a scene to a simulation: the one reader of the scene's specs for the mechanics.

``build`` makes the cable (chains, element, section, material), the robot (inline links or
URDF) and its trajectory, the clamps, brackets and cable joints, the loads, the model and
its stepper.  Everything that needs the built objects to be checked (URDF contents, the
trajectory against the robot's joints, attachments to unknown links) fails here, before the
first step, with an error naming the file and key.
"""

from dataclasses import dataclass

import numpy as np

from cable_sim.io.tables import read_trajectory_csv
from cable_sim.mechanics.bodies import NaturalBody
from cable_sim.mechanics.cable import Cable, ChainShape
from cable_sim.mechanics.constraints.bracket import bracket, node_tie
from cable_sim.mechanics.constraints.clamp import NodeClamp
from cable_sim.mechanics.constraints.dot import Anchor, Role, perpendiculars
from cable_sim.mechanics.constraints.robot_joints import body_frame
from cable_sim.mechanics.frames import FixedFrame, RotatingFrame, SpinProfile, SwingProfile
from cable_sim.mechanics.material import Material
from cable_sim.mechanics.model import Model
from cable_sim.mechanics.robot import Link, Robot, RobotError
from cable_sim.mechanics.robot_model import RobotParts
from cable_sim.mechanics.trajectory import (Trajectory, TrajectoryError, resolve_interpolation,
                                            validate_samples)
from cable_sim.runs.dresspack import (FrozenTime, aligned_chains, build_contact, build_route,
                                      clip_targets, held_joints, hold_notice, needs_twist)
from cable_sim.runs.kernel_choice import choose_kernels
from cable_sim.scene import SceneError, variant
from cable_sim.solvers.generalized_alpha import GeneralizedAlpha


@dataclass
class Simulation:
    """Everything a run needs: the model, its stepper and what it was built from.

    ``robot`` (``RobotParts``) and ``trajectory`` are None for a scene without a robot;
    ``v0`` the initial velocities (the robot's links moving at t = 0) or None.
    """

    scene: object
    cable: Cable
    model: Model
    stepper: GeneralizedAlpha
    tip_index: int
    robot: RobotParts = None
    trajectory: object = None
    v0: np.ndarray = None
    #: the routed cable's clips, guides, springs and mounting (``runs.dresspack.Route``)
    route: object = None
    #: the mounting's model (holds moving from the manufactured shape to the route)
    mount_model: Model = None
    #: one-line notices of the build (held joints, links without contact shapes)
    notices: list = None
    #: the contact force element (``[contact]``), or None
    contact: object = None

    def tip(self, q):
        """Position of the cable's free end (last node of the last chain), world frame, m."""
        return q[self.tip_index: self.tip_index + 3].copy()


def make_cable(scene, kernels=None, targets=None):
    """The Cable of a scene's ``[cable]``, ``[[cables]]`` and ``[solver]`` sections, with
    ``kernels`` ("numba" or "numpy"; None: ``solver.kernels``, "auto" resolved without a
    trajectory), laid out from the first clips' installation poses ``targets`` in a routed
    scene."""
    c = scene.cable
    chains = [ChainShape(c.length, c.elements, c.origin, c.axis, c.width_direction,
                         c.curvature)]
    chains += [ChainShape(d.length, d.elements, d.origin, d.axis, d.width_direction,
                          d.curvature) for d in scene.cables]
    if targets:
        chains = aligned_chains(scene, chains, targets)
    return Cable(chains, c.element, scene.section_spec,
                 Material(c.youngs_modulus, c.shear_modulus, c.density), damping=c.damping,
                 kernels=kernels or choose_kernels(scene), integration=c.integration)


def clamp_frame(scene, pivot):
    """The frame the first node is clamped to in a scene without a robot (``[clamp]``)."""
    cl = scene.clamp
    if cl.motion == "fixed":
        return FixedFrame()
    if cl.motion == "swing":
        prof = SwingProfile(cl.angle, cl.swing_time, cl.start)
    else:
        prof = SpinProfile(cl.rate, cl.ramp)
    return RotatingFrame(pivot, cl.axis, prof)


def _inertia(vals):
    if len(vals) == 3:
        return np.diag(vals)
    ixx, iyy, izz, ixy, ixz, iyz = vals
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def make_robot(scene):
    """The scene's Robot (inline ``[[links]]`` or ``robot.urdf``), or None."""
    src = scene.path
    base = scene.robot.base_origin
    if scene.robot.urdf:
        from cable_sim.mechanics.urdf import load_urdf   # xml.etree: 10 ms, URDF scenes only
        return load_urdf(scene.robot.urdf, base)   # its errors name the URDF file
    if not scene.links:
        return None
    links = []
    for i, d in enumerate(scene.links):
        try:
            links.append(Link(name=d.name, parent=d.parent or None, joint=d.joint or None,
                              joint_type=d.type, origin=d.origin, rpy=d.rpy, axis=d.axis,
                              mass=d.mass, com=d.com, inertia=_inertia(d.inertia),
                              velocity_limit=d.velocity_limit or None,
                              effort_limit=d.effort_limit or None, lower=d.lower, upper=d.upper,
                              length_hint=np.asarray(d.draw_to, float)))
        except RobotError as exc:
            raise SceneError(f"{src}: links[{i}]: {exc}") from None
    try:
        return Robot(links, base)
    except RobotError as exc:
        raise SceneError(f"{src}: links: {exc}") from None


def make_trajectory(scene, robot, samples=None):
    """The scene's Trajectory, validated against the robot (TrajectoryError on bad data).

    ``samples`` (t, names, positions, velocities) replace the scene's own waypoints (a
    trajectory from a bag or a ROS message; the caller reads bags).
    """
    tr = scene.trajectory
    vel = None
    if samples is not None:
        t, names, P, vel = samples[:4]
        where = samples[4] if len(samples) > 4 else "trajectory"
    elif tr.bag:
        raise SceneError(f"{scene.path}: trajectory.bag = {tr.bag}: bags are read by the "
                         "command line (cable-sim run/life) and passed in as samples")
    elif tr.csv:
        t, names, P = read_trajectory_csv(tr.csv)
        where = tr.csv
    elif tr.times:
        t, names, P = tr.times, list(tr.joints), np.asarray(tr.positions, float)
        vel = np.asarray(tr.velocities, float) if tr.velocities else None
        where = f"{scene.path} [trajectory]"
    else:
        raise SceneError(f"{scene.path}: a robot scene needs a [trajectory] (times and "
                         "positions, csv or bag)")
    validate_samples(t, list(names), P, vel, known_joints=set(robot.joint_names),
                     velocity_limits=robot.velocity_limits(), source=where)
    _check_magnitudes(np.asarray(t, float), np.asarray(P, float), tr.repeat, where)
    held, values = held_joints(scene, robot, list(names))
    if held:
        # undriven joints held at their installation values: constant columns
        P = np.hstack([np.asarray(P, float), np.tile(values, (len(t), 1))])
        if vel is not None:
            vel = np.hstack([np.asarray(vel, float), np.zeros((len(t), len(held)))])
        names = list(names) + held
    traj = Trajectory(list(names), np.asarray(t, float), np.asarray(P, float), vel,
                      resolve_interpolation(tr.interpolation, t), tr.repeat, source=where,
                      held=dict(zip(held, values)))
    return traj


def with_kernels(scene, trajectory_samples=None, repeats=1):
    """``scene`` with ``solver.kernels = "auto"`` resolved (``kernel_choice``) for ``repeats``
    runs of its cost, so that its variants (a study's rungs) run the same kernels.  Left
    "auto" when its trajectory fails to build (``build`` then says why)."""
    if scene.solver.kernels != "auto":
        return scene
    traj = None
    if scene.dynamic and scene.scene.duration <= 0 and scene.has_robot:
        try:
            traj = make_trajectory(scene, make_robot(scene), trajectory_samples)
        except ValueError:
            return scene
    return variant(scene, {"solver.kernels": choose_kernels(scene, traj, repeats)})


def _check_magnitudes(t, P, repeat, where):
    """Times and positions a run can step through (the schema's bounds for files and bags)."""
    from cable_sim.scene.sections import MAX_TIME
    span = float(t[-1] - t[0]) * repeat
    if not span <= MAX_TIME or not np.abs(t).max() <= MAX_TIME:
        raise TrajectoryError(f"{where}: times up to {np.abs(t).max():.3g} s ({span:.3g} s with "
                              f"the repeats) exceed {MAX_TIME:g} s of simulated time")
    big = np.argwhere(~(np.abs(P) <= 1e6))
    if big.size:
        i, j = big[0]
        raise TrajectoryError(f"{where}: sample {i} (t={t[i]:g} s): position {P[i, j]:.3g} is "
                              "beyond 1e6 (rad or m)")


def build(scene, trajectory_samples=None, trajectory=None):
    """Build the Simulation of a scene: a robot scene if it has links, else a cantilever.

    ``trajectory_samples`` (t, names, positions, velocities) replaces the scene's own
    trajectory (ROS messages, bags); ``trajectory`` gives a ready trajectory object (with
    ``names`` and ``__call__(t) -> (q, qd, qdd)``, e.g. the live one of the ROS node).
    """
    try:
        return _build(scene, trajectory_samples, trajectory)
    except (SceneError, TrajectoryError, RobotError):
        raise
    except ValueError as exc:
        # the element, the bodies and the joints check what the schema cannot (a reference
        # shape that inverts, inertia violating the triangle inequality, ...)
        raise SceneError(f"{scene.path}: {exc}") from None


def _build(scene, samples, traj):
    robot = make_robot(scene)
    if robot is not None and traj is None:
        traj = make_trajectory(scene, robot, samples)
    # the trajectory first: a robot scene's run length, which chooses the kernels
    targets = clip_targets(scene, robot, traj) if scene.routed else None
    kernels = choose_kernels(scene, traj)
    cable = make_cable(scene, kernels, targets)
    g = np.asarray(scene.scene.gravity, float)
    parts = None
    q_parts, v_parts, bodies = [], [], []
    notices = []
    if isinstance(traj, Trajectory) and traj.held:
        notices.append(hold_notice(list(traj.held), list(traj.held.values())))
    if robot is not None:
        try:
            parts = RobotParts(robot, traj, g, scene.robot.mode, cable.n)
        except RobotError as exc:
            raise SceneError(f"{scene.path}: {exc}") from None
        q_parts, v_parts, bodies = list(parts.q0_parts), list(parts.v0_parts), list(parts.bodies)
    offset = cable.n + sum(b.n for b in bodies)
    q0 = np.concatenate([cable.q_ref] + q_parts)
    jbodies, jq, jcons = junctions(scene, cable, q0, offset)
    q0 = np.concatenate([q0] + jq)
    bodies += jbodies
    route = None
    if scene.routed:
        why = needs_twist(scene, robot, traj, targets) if not cable.has_vector("r_y") else None
        if why:
            raise SceneError(f"{scene.path}: {why}")
        route = build_route(scene, cable, parts, q0, len(q0), targets)
        q0 = np.concatenate([q0, np.asarray(route.slide_q0, float)])
    loads = np.zeros(len(q0))
    if np.any(g != 0.0):  # a scene builds only what it needs
        loads[: cable.n] += cable.gravity(g)
        for b in bodies:
            loads[b.offset: b.offset + 3] += b.m * g
    tip = cable.tip_offset
    loads[tip: tip + 3] += scene.load.tip_force
    cons = attachments(scene, parts, cable, q0)
    robot_cons = list(parts.constraints) if parts is not None else []
    cons += robot_cons + jcons
    slides = route.slides if route is not None else []
    forces = []
    mount_model = None
    if route is not None:
        cons += route.clips
        forces += route.springs
        mount_model = Model(cable, q0, [FrozenTime(c) for c in robot_cons + jcons]
                            + route.mount_constraints, loads.copy(),
                            parts=bodies + slides, linear=scene.solver.linear)
    contact = None
    if scene.contact.enabled:
        # "auto" resolved: the contact kernel compiled where the cable's are
        contact, more = build_contact(scene, cable, parts, robot, kernels)
        forces.append(contact)
        notices += more
    model = Model(cable, q0, cons, loads, parts=bodies + slides, linear=scene.solver.linear,
                  force_elements=forces)
    sv = scene.solver
    stepper = GeneralizedAlpha(model, rho_inf=sv.rho_inf, tol=sv.tol, newton=sv.newton,
                               constraint_tol=sv.constraint_tol)
    v0 = None
    if parts is not None:
        v0 = np.concatenate([np.zeros(cable.n)] + v_parts + [np.zeros(12)] * len(jbodies)
                            + [np.zeros(len(slides))])
    return Simulation(scene, cable, model, stepper, tip, parts, traj, v0, route, mount_model,
                      notices, contact)


def _anchor(scene, parts, link, where):
    if parts is not None:
        try:
            return parts.anchor(link)
        except RobotError as exc:
            raise SceneError(f"{scene.path}: {where} = {link!r}: {exc}") from None
    if link == "ground":
        return Anchor.of_frame(FixedFrame(), "ground")
    raise SceneError(f"{scene.path}: {where} = {link!r}: this scene has no robot (only "
                     "'ground')")


def attach_end(cable, anchor, off, mode, name, q0, link, where):
    """A clamp (all nodal vectors, prescribed anchors only) or a bracket of the node at ``off``."""
    if mode == "clamp":
        if anchor.kind != "frame":
            raise SceneError(f"{where} = 'clamp' needs a prescribed link; use 'bracket' for "
                             f"the dynamic link {link!r}")
        nv = cable.coords_per_node
        return NodeClamp(off, cable.element.vectors, q0[off: off + nv], anchor.frame, 0.0,
                         "full", name, Role("clamp", link=link, node=off))
    return bracket(anchor, cable, off, q0, 0.0, name, link=link)


def attachments(scene, parts, cable, q0):
    """Clamps and brackets holding the chains' ends: ``[clamp]`` in a scene without a robot,
    ``[attach]`` for the first cable of a robot scene, and each ``[[cables]]`` entry's."""
    src = scene.path
    cons = []
    routed0 = any(c.chain == 0 for c in scene.clips)
    if routed0:
        pass        # the route's clips hold the first cable
    elif parts is None:
        nv = cable.coords_per_node
        frame = clamp_frame(scene, cable.q_ref[:3])
        cons.append(NodeClamp(0, cable.element.vectors, cable.q_ref[:nv], frame, 0.0,
                              scene.clamp.mode, "clamp", Role("clamp", link="ground", node=0)))
    else:
        at = scene.attach
        ends = [("start", at.start_link, at.start_mode)]
        if at.end_link:
            ends.append(("end", at.end_link, at.end_mode))
        for label, link, mode in ends:
            anchor = _anchor(scene, parts, link, f"attach.{label}_link")
            cons.append(attach_end(cable, anchor, cable.node_offset(0, label), mode,
                                   f"{label}_{mode}", q0, link, f"{src}: attach.{label}_mode"))
    for i, d in enumerate(scene.cables):
        if any(c.chain == i + 1 for c in scene.clips):
            continue
        for label, link, mode in (("start", d.start_link, d.start_mode),
                                  ("end", d.end_link, d.end_mode)):
            if not link:
                continue
            anchor = _anchor(scene, parts, link, f"cables[{i}].{label}_link")
            cons.append(attach_end(cable, anchor, cable.node_offset(i + 1, label), mode,
                                   f"cable{i + 1}_{label}_{mode}", q0, link,
                                   f"{src}: cables[{i}].{label}_mode"))
    return cons


def junctions(scene, cable, q0, offset):
    """Bodies, their initial coordinates and constraints for ``[[cable_joints]]``.

    With section vectors (ancf3243, ancf3333) each joint is the paper's coupling: a small
    rigid body bracket-jointed to both ends.  Without them (ancf_cable) a body's twist would
    be a free mechanism, so the two ends are tied directly: equal positions and equal
    tangents (the joined cable is one smooth cable there).  The ends must coincide in the
    reference configuration.
    """
    src = scene.path
    bodies, q_parts, cons = [], [], []
    with_body = cable.has_vector("r_y")
    for i, j in enumerate(scene.cable_joints):
        oa, ob = cable.node_offset(*j.a), cable.node_offset(*j.b)
        gap = float(np.linalg.norm(q0[oa: oa + 3] - q0[ob: ob + 3]))
        if gap > 1e-9:
            raise SceneError(f"{src}: cable_joints[{i}]: the two ends are {gap:.3g} m apart in "
                             "the reference configuration; they must coincide")
        if not with_body:
            cons.append(node_tie(cable, oa, ob, f"cable_joint{i}"))
            continue
        R = _junction_axes(cable, q0, oa)
        body = NaturalBody(f"junction{i}", j.mass, j.inertia * np.eye(3), offset=offset)
        bodies.append(body)
        q_parts.append(NaturalBody.coordinates(q0[oa: oa + 3], R))
        offset += 12
    qfull = np.concatenate([q0] + q_parts) if q_parts else q0
    for i, (j, body) in enumerate(zip(scene.cable_joints, bodies)):
        anchor = Anchor.of_body(body, np.zeros(3), body.name)
        cons.append(body_frame(body.offset, f"{body.name}.frame"))
        for side in ("a", "b"):
            off = cable.node_offset(*getattr(j, side))
            cons.append(bracket(anchor, cable, off, qfull, 0.0, f"cable_joint{i}.{side}"))
    return bodies, q_parts, cons


def _junction_axes(cable, q0, off):
    """An orthonormal frame at a chain end from the node's direction vectors (tangent first)."""
    vecs = [q0[cable.vector_offset(off, v): cable.vector_offset(off, v) + 3]
            for v in cable.element.vectors if v != "r"]
    if len(vecs) == 1:                      # r_x only
        vecs = [vecs[0], *perpendiculars(vecs[0])]
    elif len(vecs) == 2:                    # r_y, r_z: the tangent is normal to the section
        vecs = [np.cross(vecs[0], vecs[1]), *vecs]
    Q, Rr = np.linalg.qr(np.array(vecs[:3]).T)
    return Q * np.sign(np.diag(Rr))
