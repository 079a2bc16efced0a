"""``LiveSimulation``: joint samples in, strain, damage and life out, on a fixed model step.

Each sample is checked (joints, finite values, position, velocity and acceleration
limits) and timed by ``SampleClock``; accepted samples are knots of a C1 spline that the
model follows on its own step ``solver.dt``, one sample behind the newest (the segments it
steps through are final). Samples closer than one step to the previous knot are timed but
not knotted (decimated: the model cannot resolve them). Fatigue cycles are counted as the
model steps (one ``DamageAccumulator``, the offline runs' counter).

Discontinuities are confirmed by the next sample: a sample that jumps (in time: backwards,
or forwards beyond ``max_gap``; in motion: beyond a velocity or acceleration limit) is held
as a candidate; if the next sample follows it, the jump was real and the cable restarts
from its installed state at the candidate's pose (the damage is kept, the open residue
closed as half cycles, the restart counted by kind); if the next sample follows the old
motion instead, the candidate was an outlier and is rejected and counted. Either way the
simulation recovers within one sample. A solver failure, or a state whose strain is not
finite or beyond ``STRAIN_GUARD``, also restarts the cable; no such state reaches the
damage.

Times: the model's time runs only while it simulates motion (``operating_time``); a gap or a
clock jump does not advance it (a gap's length goes to ``idle_time``).
"""

import math
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from cable_sim.fatigue._rainflow_kernels import load_compiled
from cable_sim.runs.build import build, make_robot
from cable_sim.runs.dresspack import holdable_joints
from cable_sim.runs.life import scene_points
from cable_sim.runs.live.clock import SampleClock
from cable_sim.runs.live.counting import STRAIN_GUARD, StateCounter, damage_report
from cable_sim.runs.live.health import Health
from cable_sim.runs.live.install import install
from cable_sim.runs.live.joints import Rejected, joint_vector
from cable_sim.runs.live.limits import JointLimits
from cable_sim.runs.live.shape import centreline_points, point_arrays, snapshot
from cable_sim.runs.live.state import check_state, fingerprint
from cable_sim.runs.live.trajectory import LiveTrajectory
from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.fused import advance, program_for

__all__ = ["STRAIN_GUARD", "LiveSimulation"]

#: Centre-line points per element of the cable's shape.
SHAPE_PER_ELEMENT = 8
#: Model steps run at start-up to compile the kernels before the first sample.
WARM_STEPS = 3
#: Steps counted together (one batched evaluation; the count is the same in any batching).
COUNT_BATCH = 50


@dataclass
class _Sample:
    s: float            # raw time, s
    q: np.ndarray       # positions (J,)
    v: np.ndarray       # velocity since the previous sample (J,) or None
    tag: object = None
    kind: str = ""      # as a candidate: its rejection kind
    restart: str = ""   # and its restart kind if confirmed
    why: str = ""
    tau: float = 0.0    # filtered time, s


def _record(st):
    """What counting needs of a solver state, copied: ``(q, lam, v, t, fc = None)``."""
    return st.q.copy(), st.lam.copy(), st.v.copy(), st.t, None


class LiveSimulation:
    """Feed joint samples, read strain, stress, damage and predicted life per point.

    Building the model and compiling its kernels happens here, before the first sample.

    Parameters
    ----------
    scene : cable_sim.scene.Scene
        A robot scene.
    joint_map : dict, optional
        Incoming joint name -> scene joint name.
    max_gap : float
        Longest interval between samples that the motion is interpolated over, s.
    acceleration_limit : float
        Joint acceleration beyond which a sample is rejected (0: none), rad/s^2 or m/s^2.
    """

    def __init__(self, scene, joint_map=None, max_gap=0.5, acceleration_limit=0.0):
        self.scene, self.fat = scene, scene.fatigue
        self.joint_map = dict(joint_map or {})
        self.max_gap = float(max_gap)
        self.dt = scene.solver.dt
        self.methods = list(self.fat.methods)
        self.points = scene_points(scene)
        self.point_names = [p.name for p in self.points]
        self.fingerprint = fingerprint(scene, self.points)
        robot = make_robot(scene)
        if robot is None:
            raise ValueError(f"{scene.path}: the live simulation needs a robot scene")
        self.robot = robot
        self.joints = list(robot.joint_names)
        self._known, self._held = set(robot.joints), holdable_joints(scene, robot)
        self.limits = JointLimits.of_robot(robot, self.joints, acceleration_limit)
        self.health = Health()
        self.clock = SampleClock(self.max_gap)
        self._last = self._pending = None
        self._tags = deque()
        self._stamped, self._lost_before = True, 0
        self.operating_s = self.idle_s = 0.0
        self._latest, self._qbuf = None, []
        self._installed = None       # (pose, static coordinates) of the last install
        self._warm()

    # --- set-up -----------------------------------------------------------------------------
    def _warm(self):
        """Build the model at the scene's first pose and run a few steps and counts, so
        that every kernel is compiled before the first sample arrives."""
        tr = self.scene.trajectory
        q0 = np.zeros(len(self.joints))
        if tr.times and list(tr.joints) == self.joints:
            q0 = np.asarray(tr.positions[0], float)
        self.sim = build(self.scene, trajectory=LiveTrajectory(self.joints, 0.0, q0))
        cab = self.sim.cable
        self._ncab = cab.n
        el = cab.element
        self.counter = StateCounter(self.scene, self.sim, self.points)  # checks the points
        k = cab.n_elements * SHAPE_PER_ELEMENT + len(cab.shapes)
        self._shape_strain = el.strain_operator(
            *point_arrays(centreline_points(cab, k, SHAPE_PER_ELEMENT)))
        self._install(0.0)
        self._program = program_for(self.sim.stepper)
        for _ in range(WARM_STEPS):
            self.state = self.sim.stepper.step(self.state, self.dt)
        if self._program is not None:           # load the compiled loop now, not at a sample
            load_compiled()                     # and the counter's: a run without end
            self._program.refresh_trajectory()
            self.state, _ = advance(self.sim.stepper, self._program, self.state, self.dt, 1)
        scratch, self.counter.damage = self.counter.damage, self.counter.fresh()
        self._observe([_record(self.state)] * 3)
        self.snapshot()
        self.counter.damage = scratch
        self._latest = None
        self._t_warm = self.state.t

    def _install(self, t, pose=None):
        self.state, self._installed = install(self.sim, t, pose, self._installed)

    # --- input ------------------------------------------------------------------------------
    def _joint_vector(self, names, positions):
        return joint_vector(names, positions, self.joints, self._known, self.joint_map,
                            self.health.ignored_joints, self._held)

    def feed(self, stamp, names, positions, receive_time=None, tag=None):
        """Offer one joint sample; the model advances as far as the samples allow.

        Parameters
        ----------
        stamp : float or None
            The sample's header stamp, s; None when it has none (see ``SampleClock``).
        names, positions : sequence
            Joint names (as the robot calls them) and positions, rad or m.
        receive_time : float, optional
            When it arrived on the caller's clock, s (needed for unstamped samples).
        tag : object, optional
            Returned as ``latest["tag"]`` while the state shown belongs to this sample
            (the node passes the message's stamp, to copy it into its outputs).

        Returns
        -------
        str
            ``"accepted"``, ``"decimated"``, ``"pending"`` (held until the next sample
            confirms a jump), ``"restarted"`` (a confirmed jump), or the kind it was
            rejected as (``REJECT_KINDS``). Counters are in ``health``.
        """
        h = self.health
        h.received += 1
        self._stamped = stamp is not None
        p = None
        try:
            s = self.clock.raw_time(stamp, receive_time)
            if not math.isfinite(s):
                raise Rejected("nan", "non-finite sample time")
            self.clock.arrived()
            p = self.clock.propose(s) if self._last is not None else None
            if p is not None and p.prev_tau is not None:
                self._retime_last(p.prev_tau)
            q = self._joint_vector(names, positions)
            why = self.limits.position_violation(q)
            if why:
                raise Rejected("position_limit", why)
        except Rejected as exc:
            if p is not None and p.kind == "ok":  # its time is good: the clock keeps it
                self.clock.commit(p)
            return self._reject(exc.kind, str(exc))
        if self._last is None:
            return self._guarded(self._begin, _Sample(s, q, None, tag))
        kind, why, v = self._check(p, q)
        if kind == "":
            self._drop_pending()
            return self._accept(p, q, v, tag)
        if kind == "time_backwards":
            return self._reject(kind, why)
        c = self._pending
        if c is not None and self._follows(c, s, q):
            self._pending = None
            if self._guarded(self._restart_at, c) == "install_failed":
                return "install_failed"
            p = self.clock.propose(s)
            kind, why, v = self._check(p, q)
            if kind:
                self._reject(kind, why)
            else:
                self._accept(p, q, v, tag)
            return "restarted"
        self._drop_pending()
        restart = "position_jump" if kind.endswith("_limit") else kind
        if p.kind == "ok":
            self.clock.commit(p)
        self._pending = _Sample(s, q, None, tag, kind, restart, why)
        return "pending"

    def _retime_last(self, tau):
        """The previous sample's filtered time was revised (see ``SampleClock``): move it,
        and its knot (not simulated yet), if it was the last accepted sample."""
        last = self._last
        if last.s != self.clock.s:
            return
        T_old, T = last.tau - self._offset, tau - self._offset
        last.tau = tau
        traj = self.sim.trajectory
        if len(traj.t) > 1 and traj.t[-1] == T_old and T > traj.t[-2] and T > self.state.t:
            traj.t[-1] = T
        if self._tags and self._tags[-1][0] == T_old:
            self._tags[-1] = (T, self._tags[-1][1])

    def _guarded(self, start, c):
        """Run ``_begin`` or ``_restart_at``; when the installed state cannot be found at
        the sample's pose, count a solver failure and start again at the next sample."""
        try:
            return start(c)
        except SolverError as exc:
            h = self.health
            h.restarts["solver_failure"] += 1
            h.last_error = f"no installed state at the pose {c.q.tolist()}: {exc}"
            self._last, self._pending = None, None
            self.clock = SampleClock(self.max_gap)
            return "install_failed"

    def _check(self, p, q):
        """``(kind, why, velocity)`` of a sample (time proposal ``p``, positions ``q``)
        against the last accepted one; kind ``""`` when it is fine."""
        last = self._last
        if p.kind != "ok":
            d = p.s - self.clock.s
            return p.kind, (f"sample time {p.s:.6f} s is {abs(d):.6g} s "
                            f"{'after' if d > 0 else 'before'} the previous one"), None
        dt = p.tau - last.tau
        v = (q - last.q) / dt
        a = None if last.v is None else (v - last.v) / dt
        kind, why = self.limits.motion_violation(v, a)
        return kind, why, v

    def _follows(self, c, s, q):
        d = s - c.s
        if not 0.0 < d <= self.max_gap:
            return False
        return self.limits.motion_violation((q - c.q) / d, None)[0] == ""

    def _drop_pending(self):
        if self._pending is not None:
            c, self._pending = self._pending, None
            self._reject(c.kind, f"{c.why} (an outlier: the next sample did not follow it)")

    def _reject(self, kind, why):
        self.health.rejected[kind] += 1
        self.health.last_error = why
        return kind

    def _accept(self, p, q, v, tag):
        h = self.health
        self.clock.commit(p)
        if self._stamped:  # an unstamped stream's times are receive times: no grid
            h.lost = self._lost_before + self.clock.lost
        self._last = _Sample(p.s, q, v, tau=p.tau)
        T = p.tau - self._offset
        self._tags.append((T, tag))
        traj = self.sim.trajectory
        if T - traj.t[-1] < self.dt * (1.0 - 1e-9):
            h.decimated += 1
            return "decimated"
        traj.add(T, q)
        h.accepted += 1
        self._advance(traj.final_until)
        return "accepted"

    def _begin(self, c):
        """The first sample: install the cable at its pose, one step after the warm-up."""
        T = max(self._t_warm, self.state.t) + self.dt  # after any time the model has seen
        self._offset = c.s - T
        self.clock.commit(self.clock.propose(c.s))
        self._last = _Sample(c.s, c.q, None, tau=c.s)
        self.health.accepted += 1
        self._reinstall(T, c.q, c.tag, close=False)
        return "accepted"

    def _restart_at(self, c):
        """A confirmed jump: finish the old motion, restart the cable at the candidate."""
        h = self.health
        self.flush()
        h.restarts[c.restart] += 1
        h.last_error = f"{c.why} (confirmed by the next sample: cable restarted)"
        if c.restart == "gap":
            self.idle_s += c.s - self._last.s
        T = self.state.t + self.dt
        self._offset = c.s - T
        self.clock.reset(c.s)
        self.clock.arrived()  # the sample that confirmed the jump, accepted next
        self._lost_before = h.lost - self.clock.lost
        self._last = _Sample(c.s, c.q, None, tau=c.s)
        h.accepted += 1
        self._reinstall(T, c.q, c.tag)

    def _reinstall(self, T, q, tag, close=True):
        self._count_buffered()
        if close:  # the history was cut: its residue closes as half cycles
            self.counter.damage.close_residue()
        self.sim.trajectory.reset(T, q)
        self.sim.stepper.forget_factorization()
        self._install(T, q)
        self._tags.clear()
        self._tags.append((T, tag))
        self._observe([_record(self.state)])

    # --- stepping ---------------------------------------------------------------------------
    def flush(self):
        """Step to the grid point nearest the newest knot (the stream paused: its last
        segment is taken as final, the pose held after it)."""
        if self._last is not None:
            self._advance(self.sim.trajectory.t[-1] + 0.5 * self.dt)

    def _advance(self, target):
        n = int(math.floor((target - self.state.t) / self.dt + 1e-6))
        if n <= 0:
            return
        h = self.health
        t0 = time.perf_counter()
        states = []
        done, failure = 0, ""
        try:
            if self._program is not None:
                # the steps in one compiled call through the spline's final segments
                self._program.refresh_trajectory()
                try:
                    state, (T, Q, V, L, FC) = advance(self.sim.stepper, self._program,
                                                      self.state, self.dt, n)
                except SolverError as exc:  # the steps before the failure are counted
                    if exc.partial is None:
                        raise
                    (state, (T, Q, V, L, FC)), failure = exc.partial, f"solver failure: {exc}"
                fit = np.all(np.isfinite(Q), axis=1)
                done = len(T) if fit.all() else int(np.argmin(fit))
                states = list(zip(Q[:done], L[:done], V[:done], T[:done], FC[:done]))
                if done < len(T):
                    failure = f"non-finite coordinates at t = {T[done]:.6g} s"
                else:
                    self.state = state
            else:
                for i in range(n):
                    st = self.sim.stepper.step(self.state, self.dt)
                    if not np.all(np.isfinite(st.q)):
                        failure = f"non-finite coordinates at t = {st.t:.6g} s"
                        break
                    self.state = st
                    states.append(_record(st))
                    done += 1
        except SolverError as exc:
            failure = f"solver failure: {exc}"
        kind = "solver_failure" if failure.startswith("solver") else "model_guard"
        if done:
            self.operating_s += done * self.dt
            h.steps += done
            self._qbuf += states
            self._qbuf_t = self.state.t
            if failure or len(self._qbuf) >= COUNT_BATCH:
                guard = self._count_buffered(timed=False)
                if guard and not failure:
                    failure, kind = guard, "model_guard"
        h.wall_s += time.perf_counter() - t0
        if failure:
            self._recover(kind, failure)

    def _count_buffered(self, timed=True):
        """Count the buffered states; a guard failure restarts the cable (returns why)."""
        if not self._qbuf:
            return ""
        t0 = time.perf_counter()
        states, self._qbuf = self._qbuf, []
        why = self._observe(states, self._qbuf_t)
        if timed:
            self.health.wall_s += time.perf_counter() - t0
            if why:
                self._recover("model_guard", why)
        return why

    def _recover(self, kind, why):
        """Restart the cable at the newest pose after a failure (damage kept)."""
        h = self.health
        h.restarts[kind] += 1
        h.last_error = why
        traj = self.sim.trajectory
        T = max(traj.t[-1], self.state.t + self.dt)
        tag = self._tags[-1][1] if self._tags else None
        self._offset += traj.t[-1] - T  # later samples keep their spacing after T
        self._reinstall(T, traj.q[-1], tag)

    def _observe(self, states, t_end=None):
        """Count the model states ``(q, lam, v, t)`` of the steps up to ``t_end`` (the
        current time when None); returns why a state was not fit to count, or ``""``."""
        q, lam, v, t, fc = zip(*states)
        fc = None if any(f is None for f in fc) else np.stack(fc)
        n, why, last = self.counter.count(np.stack(q), np.stack(lam), np.stack(v),
                                          np.stack(t), fc)
        if n:
            T = (self.state.t if t_end is None else t_end) - (len(states) - n) * self.dt
            # a state belongs to the newest sample within half a step of it
            while len(self._tags) > 1 and self._tags[1][0] <= T + 0.5 * self.dt:
                self._tags.popleft()
            self._latest = {"t": T, "tag": self._tags[0][1] if self._tags else None, **last}
        return why

    # --- outputs ----------------------------------------------------------------------------
    @property
    def latest(self):
        """The newest counted state: model time ``t``, the ``tag`` of its sample, and per
        point ``strain`` (axial), ``stress`` (axial, Pa) and ``counted`` (scaled); None
        before the first sample."""
        self._count_buffered()
        return self._latest

    def damage(self):
        """Accumulated damage per method, (P,): full cycles plus the residue as half cycles."""
        self._count_buffered()
        return self.counter.damage.damage()

    def operating_time(self):
        """Seconds of simulated motion (restored from a state file, plus this run's)."""
        return self.operating_s

    def report(self):
        """Damage, damage rate per operating second, predicted life and remaining life (s)
        of the critical point (first method), operating and idle time."""
        return damage_report(self.damage(), self.operating_s, self.idle_s, self.methods[0],
                             self.point_names)

    def snapshot(self):
        """The state shown now, for drawing (see ``cable_sim.runs.live.shape.snapshot``)."""
        self._count_buffered()
        return snapshot(self.sim, self.state, self._shape_strain, self.points,
                        SHAPE_PER_ELEMENT)

    def lag(self):
        """Model seconds from the state counted last to the newest accepted sample (one
        sample period while the model keeps up)."""
        if self._last is None or self._latest is None:
            return 0.0
        return max(0.0, self._last.tau - self._offset - self._latest["t"])

    def realtime_factor(self):
        """Simulated seconds per wall second spent stepping and counting (this run)."""
        w = self.health.wall_s
        return self.health.steps * self.dt / w if w > 0 else math.nan

    # --- persistent state -------------------------------------------------------------------
    def get_state(self):
        """What a restart needs to go on: damage, residue, operating and idle time."""
        self._count_buffered()
        return {"version": 1, "fingerprint": self.fingerprint, "points": self.point_names,
                "methods": self.methods, "operating_time_s": self.operating_s,
                "idle_time_s": self.idle_s, "accumulator": self.counter.damage.get_state()}

    def set_state(self, data):
        """Go on from ``get_state`` data; ValueError naming what does not match."""
        check_state(data, self.fingerprint, self.point_names, self.methods)
        self.counter.damage.set_state(data["accumulator"])
        self.operating_s = float(data["operating_time_s"])
        self.idle_s = float(data["idle_time_s"])

    def reset_damage(self):
        """Forget the damage, the residue and the operating and idle time."""
        self._count_buffered()
        self.counter.damage.reset()
        self.operating_s = self.idle_s = 0.0
