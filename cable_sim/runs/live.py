"""The live face of the simulator, without ROS: joint samples in, strain and damage out.

``LiveSimulation`` advances the same model and incremental stepper as offline runs, at the
pace of incoming joint samples (the ROS node feeds it ``sensor_msgs/JointState``), and
counts fatigue cycles as they arrive (``StreamingRainflow``: the same cycles as counting
the whole history at once).  Bad input is rejected with a reason and counted; a solver
failure restarts the cable from its installed state at the current pose, keeping the
damage accumulated so far.
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np

from cable_sim.fatigue.accumulator import DamageAccumulator
from cable_sim.mechanics.strain import PointEvaluator
from cable_sim.runs.build import build, make_robot
from cable_sim.runs.life import make_curve, material, scene_points, strain_recovery
from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.statics import solve_static


class InputRejected(ValueError):
    """A joint sample that cannot be used; ``kind`` names the counter it goes to."""

    def __init__(self, kind, message):
        super().__init__(message)
        self.kind = kind


class LiveTrajectory:
    """Joint motion from samples as they arrive: cubic Hermite between the last samples,
    velocities by central differences (Catmull-Rom; C1), the last sample held after it."""

    def __init__(self, names, t0, q0):
        self.names = list(names)
        self.t = [float(t0)]
        self.q = [np.asarray(q0, float)]

    def add(self, t, q):
        """Append a sample (time must increase)."""
        self.t.append(float(t))
        self.q.append(np.asarray(q, float))
        if len(self.t) > 8:  # only the last few samples are ever interpolated
            del self.t[0], self.q[0]

    def reset(self, t, q):
        """Forget the past (after a gap): hold ``q`` from ``t``."""
        self.t, self.q = [float(t)], [np.asarray(q, float)]

    def _slope(self, k):
        t, q = self.t, self.q
        if len(t) == 1:
            return np.zeros_like(q[0])
        if k == 0:
            return (q[1] - q[0]) / (t[1] - t[0])
        if k == len(t) - 1:
            return (q[k] - q[k - 1]) / (t[k] - t[k - 1])
        return (q[k + 1] - q[k - 1]) / (t[k + 1] - t[k - 1])

    def __call__(self, t):
        """Positions, velocities, accelerations at ``t``."""
        ts = self.t
        z = np.zeros(len(self.names))
        if t >= ts[-1] or len(ts) == 1:
            return self.q[-1].copy(), z, z
        if t <= ts[0]:
            return self.q[0].copy(), z, z
        k = int(np.searchsorted(ts, t, side="right")) - 1
        h = ts[k + 1] - ts[k]
        s = (t - ts[k]) / h
        p0, p1 = self.q[k], self.q[k + 1]
        m0, m1 = self._slope(k) * h, self._slope(k + 1) * h
        h00, h10, h01, h11 = 2*s**3 - 3*s**2 + 1, s**3 - 2*s**2 + s, -2*s**3 + 3*s**2, s**3 - s**2
        d00, d10, d01, d11 = 6*s**2 - 6*s, 3*s**2 - 4*s + 1, -6*s**2 + 6*s, 3*s**2 - 2*s
        e00, e10, e01, e11 = 12*s - 6, 6*s - 4, -12*s + 6, 6*s - 2
        q = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1
        qd = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / h
        qdd = (e00 * p0 + e10 * m0 + e01 * p1 + e11 * m1) / h**2
        return q, qd, qdd


@dataclass
class Health:
    """Counters of what went wrong, for /diagnostics."""

    rejected: dict = field(default_factory=lambda: {"nan": 0, "unknown_joint": 0,
                                                    "missing_joint": 0, "time_backwards": 0,
                                                    "gap": 0, "solver_failure": 0})
    last_error: str = ""
    ignored_joints: set = field(default_factory=set)
    restarts: int = 0
    steps: int = 0
    newton_iterations: int = 0
    wall_s: float = 0.0


class LiveSimulation:
    """Feed joint samples, read strain, stress, damage and predicted life per point.

    Parameters
    ----------
    scene : cable_sim.scene.Scene
        A robot scene (``cable_sim.scene.load_scene``).
    joint_map : dict, optional
        Incoming joint name -> scene joint name (robots often name joints differently).
    max_gap : float
        Seconds between samples beyond which the motion is not interpolated: the cable
        restarts from its installed state at the new pose (counted as a ``gap``).
    """

    def __init__(self, scene, joint_map=None, max_gap=0.5):
        self.scene = scene
        self.joint_map = dict(joint_map or {})
        self.max_gap = float(max_gap)
        self.fat = scene.fatigue
        self.methods = list(self.fat.methods)
        self.points = scene_points(scene)
        self.health = Health()
        self.sim = None
        self.state = None
        self.t_start = None
        self._damage = DamageAccumulator(len(self.points), make_curve(self.fat), self.methods,
                                         material(self.fat), self.fat.hysteresis)
        self.latest = None

    # --- input ------------------------------------------------------------------------------
    def _map(self, names, positions):
        names = [self.joint_map.get(n, n) for n in names]
        positions = np.asarray(positions, float)
        if len(names) != len(positions):
            raise InputRejected("nan", f"{len(names)} names but {len(positions)} positions")
        return names, positions

    def _order(self, names, positions, driven, known):
        unknown = [n for n in names if n not in known]
        missing = [j for j in driven if j not in names]
        if missing and unknown:
            raise InputRejected("unknown_joint", f"unknown joint(s) {', '.join(unknown)} and "
                                f"joint(s) missing: {', '.join(missing)} (the scene has "
                                f"{', '.join(sorted(known))}; map names with the joint_names "
                                "parameter)")
        if missing:
            raise InputRejected("missing_joint", f"joint(s) missing: {', '.join(missing)}")
        # Joints the scene does not model (a gripper, an external axis) are ignored, and
        # remembered so the node can say so once.
        self.health.ignored_joints.update(unknown)
        idx = [names.index(j) for j in driven]
        q = positions[idx]
        bad = [driven[i] for i in np.where(~np.isfinite(q))[0]]
        if bad:
            raise InputRejected("nan", f"non-finite position for joint(s) {', '.join(bad)}")
        return q

    def feed(self, t, names, positions):
        """Advance to the sample at ``t`` (s); returns the latest outputs (a dict).

        Raises
        ------
        InputRejected
            For a bad sample (nothing advanced); ``kind`` names its counter.
        """
        names, positions = self._map(names, positions)
        if not math.isfinite(t):
            raise InputRejected("nan", "non-finite sample time")
        if self.sim is None:
            return self._start(t, names, positions)
        traj = self.sim.trajectory
        q = self._order(names, positions, traj.names, set(self.sim.robot.robot.joints))
        t_rel = t - self.t_start
        if t_rel <= self.state.t:
            raise InputRejected("time_backwards", f"sample time {t:.6f} s is not after the "
                                f"last one ({self.state.t + self.t_start:.6f} s)")
        if t_rel - traj.t[-1] > self.max_gap:
            self.health.rejected["gap"] += 1
            self._restart(t_rel, q, f"gap of {t_rel - traj.t[-1]:.3g} s in the joint samples")
            return self.latest
        traj.add(t_rel, q)
        dt = self.scene.solver.dt
        n = max(1, int(math.ceil((t_rel - self.state.t) / dt - 1e-9)))
        h = (t_rel - self.state.t) / n
        t0 = time.perf_counter()
        try:
            for _ in range(n):
                self.state = self.sim.stepper.step(self.state, h)
                self._observe()
        except SolverError as exc:
            self.health.rejected["solver_failure"] += 1
            self._restart(t_rel, q, f"solver failure: {exc}")
        self.health.wall_s += time.perf_counter() - t0
        self.health.steps += n
        return self.latest

    # --- model ------------------------------------------------------------------------------
    def _start(self, t, names, positions):
        robot = make_robot(self.scene)
        if robot is None:
            raise ValueError(f"{self.scene.path}: the live simulation needs a robot scene")
        driven = robot.joint_names
        q = self._order(names, positions, driven, set(robot.joints))
        self.t_start = float(t)
        traj = LiveTrajectory(driven, 0.0, q)
        self.sim = build(self.scene, trajectory=traj)
        self._install(0.0)
        return self.latest

    def _install(self, t):
        md = self.sim.model
        st = solve_static(md, t=t)
        self.state = self.sim.stepper.initial_state(st.q, None, t)
        self._rec = PointEvaluator(self.sim.cable, self.points, strain_recovery(self.scene),
                                   self.sim.model)
        self._observe()

    def _restart(self, t_rel, q, why):
        self.health.restarts += 1
        self.health.last_error = why
        self.sim.trajectory.reset(t_rel, q)
        self.sim.stepper.forget_factorization()
        # The history before the restart stays counted: its residue closes as half cycles.
        self._damage.close_residue()
        self._install(t_rel)

    def _observe(self):
        st = self.state
        eps, S, qty = self._rec.evaluate(st.q, st.lam, st.v, st.t)
        counted = qty[self.fat.quantity] * self.fat.stress_factor
        self._damage.push(counted[None, :])
        self.latest = {"t": self.state.t + self.t_start, "sim_t": self.state.t,
                       "strain": qty["axial_strain"].copy(), "stress": qty["axial_stress"].copy(),
                       "counted": counted, "quantity": self.fat.quantity}

    # --- outputs ----------------------------------------------------------------------------
    def damage(self):
        """Accumulated damage per point and method (full cycles + residue as half cycles)."""
        return self._damage.damage()

    def operating_time(self):
        """Simulated seconds since the first sample."""
        return 0.0 if self.state is None else self.state.t

    def report(self):
        """Damage, damage rate per second, predicted life (s) and the critical point."""
        dmg = self.damage()
        T = self.operating_time()
        m = self.methods[0]
        rate = {k: (v / T if T > 0 else np.zeros_like(v)) for k, v in dmg.items()}
        j = int(np.argmax(rate[m])) if len(self.points) else 0
        life_s = 1.0 / rate[m][j] if rate[m][j] > 0 else float("inf")
        return {"damage": dmg, "damage_rate": rate, "method": m,
                "critical_point": self.points[j].name, "predicted_life_s": life_s,
                "point_names": [p.name for p in self.points]}

    def cable_shape(self):
        """Centre line (k, 3) and the counted quantity at the points along it."""
        cab = self.sim.cable
        return cab.centerline(self.state.q[: cab.n], 8)

    def realtime_factor(self):
        """Simulated seconds per wall second spent stepping."""
        w = self.health.wall_s
        return self.operating_time() / w if w > 0 else float("nan")
