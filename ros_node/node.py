"""``cable-sim-node``: live cable strain, damage and life from a robot's joint states.

The node wraps :class:`cable_sim.runs.live.LiveSimulation`: every ``sensor_msgs/JointState`` on
``joint_states`` advances the cable model to the sample's time; at ``publish_rate`` the
node publishes strain, stress, damage rate and accumulated damage per point of interest,
and the cable as markers; about once a second ``/diagnostics`` reports the predicted life
and the solver's health. A ``trajectory_msgs/JointTrajectory`` on ``joint_trajectory``
(a planned motion) is simulated offline (``cable_sim.runs.job.run_job``) in a worker thread and
its predicted life published on ``cable/predicted_life``.

Threads: the executor runs the subscriptions (they only record and queue the samples) and
the timers; one worker thread owns the LiveSimulation and feeds it the queued samples in
order (so a slow step never makes DDS drop samples); one more runs the look-ahead jobs,
newest first. With ``record`` set, every input (the wire bytes) and output goes to a
rosbag2-compatible MCAP bag (``ros_node.bag.BagWriter``), closed on Ctrl-C / SIGTERM.

Examples
--------
::

    cable-sim-node --ros-args -p scene:=scenes/paper_robot.toml -p record:=run1
"""

from ros_node._env import ensure_ament_prefix

ensure_ament_prefix()

import collections  # noqa: E402
import math  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
from dataclasses import dataclass  # noqa: E402

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rcl_interfaces.msg import ParameterDescriptor  # noqa: E402
from rclpy.clock import Clock, ClockType  # noqa: E402
from rclpy.event_handler import SubscriptionEventCallbacks  # noqa: E402
from rclpy.exceptions import (  # noqa: E402
    InvalidParameterTypeException,
    InvalidParameterValueException,
)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import (  # noqa: E402
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from rclpy.serialization import deserialize_message  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from cable_sim.io.errors import InputError  # noqa: E402
from cable_sim.mechanics.strain import Point, PointEvaluator  # noqa: E402
from cable_sim.runs.build import make_robot  # noqa: E402
from cable_sim.runs.job import run_job  # noqa: E402
from cable_sim.runs.live import InputRejected, LiveSimulation  # noqa: E402
from cable_sim.scene import load_scene, variant  # noqa: E402
from cable_sim.solvers.errors import SolverError  # noqa: E402
from ros_node import messages as rm  # noqa: E402
from ros_node.bag import JOINT_STATE_TYPE, JOINT_TRAJECTORY_TYPE, BagWriter  # noqa: E402

__all__ = ["CableSimNode", "ConfigError", "main"]

PROG = "cable-sim-node"
NODE_NAME = "cable_sim"
#: Reliable, keep last 10: the outputs and the planned trajectory.
RELIABLE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
#: Joint states as robot drivers and cable-sim-play send them: the sensor-data profile
#: (best effort, volatile) with a deeper history than its 5: depth is local to the reader
#: (it does not affect matching) and absorbs executor stalls of up to 2 s at 100 Hz, e.g.
#: while the simulation thread holds the GIL.
JOINT_STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                             reliability=qos_profile_sensor_data.reliability,
                             durability=qos_profile_sensor_data.durability)
DIAGNOSTICS_PERIOD_S = 1.0
#: Samples waiting for the simulation beyond this are dropped, oldest first (100 s at 100 Hz).
MAX_BACKLOG = 10000
#: A throttled reminder of rejected samples at most this often, s.
REMINDER_PERIOD_S = 30.0
#: Centre-line points per element in the markers.
SHAPE_PER_ELEMENT = 8

_TOPICS = {
    "strain": ("cable/strain", Float64MultiArray),
    "stress": ("cable/stress", Float64MultiArray),
    "damage_rate": ("cable/damage_rate", Float64MultiArray),
    "damage": ("cable/damage", Float64MultiArray),
    "markers": ("cable/markers", MarkerArray),
}


class ConfigError(ValueError):
    """A bad parameter or scene; the message says which and why (exit status 2)."""


@dataclass(frozen=True)
class Snapshot:
    """The outputs of the live simulation at one moment, taken by the simulation thread.

    Attributes
    ----------
    t : float
        Time of the state on the joint-state clock, s.
    strain, stress : ndarray, shape (P,)
        Axial strain (1) and axial stress (Pa) at the points of interest.
    report : dict
        ``LiveSimulation.report()`` plus ``operating_time_s``.
    shape : ndarray, shape (k, 3)
        Cable centre line, world frame, m.
    shape_strain : ndarray, shape (k,)
        Axial strain on the top surface (z = +h/2) at the centre-line points.
    poi_xyz : ndarray, shape (P, 3)
        Points of interest, world frame, m.
    """

    t: float
    strain: np.ndarray
    stress: np.ndarray
    report: dict
    shape: np.ndarray
    shape_strain: np.ndarray
    poi_xyz: np.ndarray


@dataclass(frozen=True)
class HealthView:
    """A copy of ``LiveSimulation.health`` and the node's own counters, for /diagnostics."""

    rejected: dict
    restarts: int
    steps: int
    realtime_factor: float
    last_error: str
    sim_t: float


def _descriptor(description, dynamic=False):
    return ParameterDescriptor(description=description, read_only=True,
                               dynamic_typing=dynamic)


class CableSimNode(Node):
    """ROS 2 node around a :class:`cable_sim.runs.live.LiveSimulation`.

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node` (e.g. ``context``, ``parameter_overrides``).

    Raises
    ------
    ConfigError
        If a parameter is missing or invalid, the scene cannot be loaded, or the
        recording cannot be created.

    Attributes
    ----------
    live : cable_sim.runs.live.LiveSimulation
        The wrapped simulation; only the simulation thread touches it.
    bag : ros_node.bag.BagWriter or None
        The recording, if ``record`` is set.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.bag = None
        self._closed = False
        self._threads = []
        try:
            self._configure()
            self._start()
        except BaseException:
            self.close()
            super().destroy_node()
            raise

    # --- parameters ---------------------------------------------------------------------
    def _declare(self, name, default, description, dynamic=False):
        try:
            return self.declare_parameter(name, default, _descriptor(description, dynamic)).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            raise ConfigError(f"parameter {name!r}: {exc}") from None

    def _number(self, name, default, description, positive=True):
        value = self._declare(name, default, description, dynamic=True)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"parameter {name!r} must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value) or (value <= 0 if positive else value < 0):
            raise ConfigError(f"parameter {name!r} must be {'> 0' if positive else '>= 0'}, "
                              f"got {value:g}")
        return value

    def _strings(self, name, description):
        value = self._declare(name, [], description, dynamic=True)
        if value is None or (isinstance(value, (list, tuple, bytes)) and len(value) == 0):
            return []
        if not (isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)):
            raise ConfigError(f"parameter {name!r} must be a string array, got {value!r}")
        return list(value)

    def _configure(self):
        scene_path = self._declare("scene", "", "Scene file (TOML) of the robot and cable; "
                                   "required")
        overrides = self._strings("set", "Scene overrides 'dotted.key=value', as "
                                  "cable-sim --set (e.g. ['trajectory.repeat=1'])")
        pairs = self._strings("joint_names", "Joint name map 'robot_name:scene_name' per "
                              "joint whose names differ; empty when they agree")
        self.publish_rate = self._number("publish_rate", 20.0, "Rate of the cable/* outputs, "
                                         "Hz")
        self.max_gap = self._number("max_gap", 0.5, "Longest gap between joint samples that "
                                    "is interpolated, s; a longer one restarts the cable from "
                                    "its installed state (damage kept)")
        self.strain_scale = self._number("strain_scale", 0.0, "Strain drawn fully red/blue in "
                                         "cable/markers; 0: the largest |strain| so far",
                                         positive=False)
        record = self._declare("record", "", "Bag directory to record inputs and outputs to "
                               "(must not exist, or be empty); empty: no recording")
        if not scene_path:
            raise ConfigError("parameter 'scene' is required: pass --ros-args -p "
                              "scene:=path/to/scene.toml")
        try:
            self.scene = load_scene(scene_path, overrides)
            robot = make_robot(self.scene)
            if robot is None:
                raise ConfigError(f"{scene_path}: the node needs a robot scene ([[links]] "
                                  "and [trajectory]); this one is a cantilever")
            self.joint_map = _joint_map(pairs, robot.joint_names)
            self.live = LiveSimulation(self.scene, joint_map=self.joint_map,
                                       max_gap=self.max_gap)
        except ConfigError:
            raise
        except (InputError, ValueError) as exc:  # scene, trajectory and robot errors
            raise ConfigError(str(exc)) from None
        except OSError as exc:
            raise ConfigError(f"{scene_path}: {exc}") from None
        self.point_names = [p.name for p in self.live.points]
        self.method = self.live.methods[0]
        # the look-ahead runs the planned trajectory for trajectory.repeat repeats (the
        # scene's duration would cut it) and skips the companion run of the error estimate
        self._job_scene = variant(self.scene, {"scene.duration": 0.0,
                                               "solver.error_estimate": "none"})
        if record:
            try:
                self.bag = BagWriter(record)
            except (OSError, ValueError) as exc:
                raise ConfigError(f"parameter 'record': cannot create the bag: {exc}") from None

    # --- set-up ---------------------------------------------------------------------------
    def _start(self):
        log = self.get_logger()
        self._cond = threading.Condition()
        self._backlog = collections.deque(maxlen=MAX_BACKLOG)
        self._busy = False
        self._stop = False
        self._received = 0
        self._dropped = 0
        self._last_input_t = float("nan")
        self._snapshot = None
        self._snapshot_wall = 0.0
        self._scale_peak = 0.0
        self._shape_rec = None
        self._logged_kinds = set()
        self._logged_errors = set()
        self._logged_ignored = set()
        self._callback_errors = 0
        self._counter_lock = threading.Lock()
        self._health = self._health_view()
        self._prev_report = None
        self._reminder = ({}, time.monotonic())
        self._job_pending = None
        self._job_superseded = 0
        self._job_state, self._job_result, self._job_error = "idle", None, ""

        self.publishers_by_key = {}
        for key, (topic, cls) in _TOPICS.items():
            self.publishers_by_key[key] = self.create_publisher(cls, topic, RELIABLE_QOS)
        self.publishers_by_key["predicted_life"] = self.create_publisher(
            Float64MultiArray, "cable/predicted_life", RELIABLE_QOS)
        self.publishers_by_key["diagnostics"] = self.create_publisher(
            DiagnosticArray, "/diagnostics", RELIABLE_QOS)
        # raw: the wire bytes are what the bag records; deserialized here for the model
        self._lost = 0
        self.joint_state_sub = self.create_subscription(
            JointState, "joint_states", self._on_joint_state, JOINT_STATE_QOS, raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=self._on_lost))
        self.trajectory_sub = self.create_subscription(
            JointTrajectory, "joint_trajectory", self._on_trajectory, RELIABLE_QOS, raw=True)
        if self.bag is not None:
            for pub in self.publishers_by_key.values():
                self.bag.add_topic(pub.topic_name, _type_name(pub.msg_type), RELIABLE_QOS)
        # timers on the steady clock: outputs keep flowing with use_sim_time and no /clock
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / self.publish_rate, self._guard(self.publish_outputs), clock=steady)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._guard(self.publish_diagnostics),
                          clock=steady)
        for target, name in ((self._simulation_loop, "simulation"),
                             (self._lookahead_loop, "look-ahead")):
            th = threading.Thread(target=target, name=f"cable_sim {name}", daemon=True)
            th.start()
            self._threads.append(th)
        log.info(f"scene {self.scene.path}: points {', '.join(self.point_names)}; "
                 f"method {self.method}; publishing at {self.publish_rate:g} Hz"
                 + (f"; recording to {self.bag.path}" if self.bag is not None else ""))

    # --- helpers --------------------------------------------------------------------------
    def _now_ns(self):
        return self.get_clock().now().nanoseconds

    def _record(self, topic, type_name, data, log_time_ns, qos=None):
        """Write one message to the bag (declaring an input topic on its first message)."""
        bag = self.bag
        if bag is None or bag.closed:
            return
        try:
            if qos is not None:
                bag.add_topic(topic, type_name, qos)
            bag.write(topic, data, max(0, log_time_ns))
        except ValueError:
            if not bag.closed:  # closing on shutdown races the last callbacks
                raise

    def _offered_qos(self, topic, fallback):
        """The QoS profiles the topic's publishers offer (rosbag2 records these)."""
        profiles = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
        return profiles or fallback

    def _guard(self, fn):
        """Wrap a callback: an unexpected exception is logged, counted and survived."""
        def call(*args):
            try:
                return fn(*args)
            except Exception as exc:  # noqa: BLE001 - the node must stay up
                self._unexpected(fn.__name__, exc)
        return call

    def _unexpected(self, where, exc):
        with self._counter_lock:
            self._callback_errors += 1
        key = (where, type(exc).__name__)
        if key not in self._logged_errors:
            self._logged_errors.add(key)
            self.get_logger().error(
                f"unexpected error in {where} (counted as a solver failure; later ones of "
                f"this kind are only counted): {exc}\n{traceback.format_exc()}")

    # --- inputs ---------------------------------------------------------------------------
    def _on_joint_state(self, data):
        try:
            recv_ns = self._now_ns()
            topic = self.joint_state_sub.topic_name
            first = self._received == 0
            self._received += 1
            self._record(topic, JOINT_STATE_TYPE, data, recv_ns,
                         self._offered_qos(topic, JOINT_STATE_QOS) if first else None)
            msg = deserialize_message(data, JointState)
            t = rm.stamp_seconds(msg.header.stamp)
            if t is None:  # unset stamp: the receive time on the node's clock
                t = recv_ns * 1e-9
            self.enqueue(t, list(msg.name), list(msg.position))
        except Exception as exc:  # noqa: BLE001
            self._unexpected("joint_states callback", exc)

    def _on_lost(self, info):
        with self._counter_lock:
            self._lost = int(info.total_count)

    def enqueue(self, t, names, positions):
        """Queue one joint sample for the simulation thread (oldest dropped when full).

        Parameters
        ----------
        t : float
            Sample time, s.
        names : list of str
            Joint names as the robot calls them.
        positions : list of float
            Joint positions, rad or m.
        """
        with self._cond:
            if len(self._backlog) == self._backlog.maxlen:
                self._dropped += 1
            self._backlog.append((t, names, positions))
            self._last_input_t = t
            self._cond.notify_all()

    def _on_trajectory(self, data):
        try:
            topic = self.trajectory_sub.topic_name
            self._record(topic, JOINT_TRAJECTORY_TYPE, data, self._now_ns(),
                         self._offered_qos(topic, RELIABLE_QOS))
            msg = deserialize_message(data, JointTrajectory)
            with self._cond:
                if self._job_pending is not None:
                    self._job_superseded += 1
                self._job_pending = msg  # newest wins
                self._cond.notify_all()
        except Exception as exc:  # noqa: BLE001
            self._unexpected("joint_trajectory callback", exc)

    # --- the simulation thread ------------------------------------------------------------
    def wait_idle(self, timeout):
        """Wait until every queued sample has been fed; returns False on timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: not self._backlog and not self._busy, timeout)

    def _simulation_loop(self):
        period = 1.0 / self.publish_rate
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._backlog or self._stop, timeout=0.5)
                if self._stop:
                    return
                if not self._backlog:
                    continue
                t, names, positions = self._backlog.popleft()
                self._busy = True
                more = bool(self._backlog)
            try:
                self.feed(t, names, positions)
                now = time.monotonic()
                if self.live.latest is not None and (not more or
                                                     now - self._snapshot_wall >= period):
                    self._snapshot = self._take_snapshot()
                    self._snapshot_wall = now
            except Exception as exc:  # noqa: BLE001
                self._unexpected("snapshot", exc)
            finally:
                self._health = self._health_view()
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()

    def feed(self, t, names, positions):
        """Feed one sample to the live simulation, logging and counting what goes wrong.

        Runs in the simulation thread. A rejected sample (``InputRejected``) is counted
        under its kind; gaps and solver failures are counted by the simulation itself
        (which restarts the cable); an unexpected exception is counted as a solver failure.
        The first occurrence of each kind is logged with its reason, later ones only
        counted (and summed up in a reminder at most every 30 s).
        """
        health = self.live.health
        before = dict(health.rejected)
        reason = ""
        try:
            self.live.feed(t, names, positions)
        except InputRejected as exc:
            health.rejected[exc.kind] = health.rejected.get(exc.kind, 0) + 1
            health.last_error = reason = str(exc)
        except Exception as exc:  # noqa: BLE001 - bad input must never kill the node
            health.rejected["solver_failure"] += 1
            health.last_error = f"unexpected {type(exc).__name__}: {exc}"
            key = ("feed", type(exc).__name__)
            if key not in self._logged_errors:
                self._logged_errors.add(key)
                self.get_logger().error(
                    f"joint_states: {health.last_error} (counted as a solver failure; "
                    f"later ones only counted)\n{traceback.format_exc()}")
            return
        new_ignored = health.ignored_joints - self._logged_ignored
        if new_ignored:
            self._logged_ignored |= new_ignored
            self.get_logger().warning(
                f"joint_states: ignoring joint(s) the scene does not model: "
                f"{', '.join(sorted(new_ignored))} (map names with the joint_names parameter)")
        for kind, n in health.rejected.items():
            if n > before.get(kind, 0) and kind not in self._logged_kinds:
                self._logged_kinds.add(kind)
                why = reason or health.last_error
                action = ("cable restarted from its installed state, damage kept"
                          if kind in ("gap", "solver_failure") else "sample ignored")
                self.get_logger().warning(
                    f"joint_states: {kind}: {why} ({action}; further '{kind}' events are "
                    "counted in /diagnostics)")

    def _health_view(self):
        h = self.live.health
        rejected = dict(h.rejected)
        with self._counter_lock:
            rejected["solver_failure"] += self._callback_errors
        rtf = self.live.realtime_factor()
        return HealthView(rejected, h.restarts, h.steps, rtf, h.last_error,
                          self.live.operating_time())

    def _take_snapshot(self):
        live = self.live
        rep = live.report()
        rep["operating_time_s"] = live.operating_time()
        out = live.latest
        cab = live.sim.cable
        q = live.state.q[: cab.n]
        shape = live.cable_shape()
        if self._shape_rec is None or self._shape_rec.cable is not cab:
            self._shape_rec = PointEvaluator(cab, _centreline_points(cab, len(shape)))
        shape_strain = self._shape_rec.evaluate(live.state.q)[2]["axial_strain"]
        el = cab.element
        pts = live.points
        poi = el.positions_at(el.element_vectors(q), [p.element for p in pts],
                              [p.xi for p in pts], [p.y for p in pts], [p.z for p in pts])
        return Snapshot(float(out["t"]), out["strain"].copy(), out["stress"].copy(), rep,
                        shape, shape_strain, poi)

    # --- outputs --------------------------------------------------------------------------
    def output_messages(self, snap):
        """The messages of one publish tick, keyed as ``publishers_by_key``.

        Parameters
        ----------
        snap : Snapshot
            The outputs to publish.

        Returns
        -------
        dict
            ``strain``, ``stress``, ``damage_rate``, ``damage`` (Float64MultiArray) and
            ``markers`` (MarkerArray).
        """
        rep, names, m = snap.report, self.point_names, self.method
        peak = max(float(np.max(np.abs(snap.strain), initial=0.0)),
                   float(np.max(np.abs(snap.shape_strain), initial=0.0)))
        self._scale_peak = max(self._scale_peak, peak)
        scale = self.strain_scale or self._scale_peak or 1e-6
        return {
            "strain": rm.point_array(snap.strain, names),
            "stress": rm.point_array(snap.stress, names),
            "damage_rate": rm.point_array(rep["damage_rate"][m], names),
            "damage": rm.point_array(rep["damage"][m], names),
            "markers": rm.cable_markers(rm.time_msg(snap.t), snap.shape, snap.shape_strain,
                                        snap.poi_xyz, snap.strain, scale,
                                        self.scene.cable.width),
        }

    def publish_outputs(self):
        """Publish (and record) the latest outputs; nothing before the first sample.

        Returns
        -------
        dict or None
            The messages published (see :meth:`output_messages`).
        """
        snap = self._snapshot
        if snap is None:
            return None
        msgs = self.output_messages(snap)
        now = self._now_ns()  # one log time for the tick: the bag pairs them by it
        for key, msg in msgs.items():
            pub = self.publishers_by_key[key]
            pub.publish(msg)
            self._record(pub.topic_name, None, msg, now)
        return msgs

    def diagnostics_message(self):
        """The /diagnostics message now: fatigue, solver and planned-trajectory statuses.

        The solver status is WARN when a counter grew since the previous call.
        """
        h = self._health
        snap = self._snapshot
        with self._cond:
            extra = {"received_samples": self._received, "backlog_samples": len(self._backlog),
                     "dropped_samples": self._dropped,
                     "lag_s": (self._last_input_t - self.live.t_start - h.sim_t
                               if self.live.t_start is not None else 0.0)}
            job = (self._job_state, self._job_result, self._job_error)
        with self._counter_lock:
            extra["lost_samples"] = self._lost  # the middleware's count (best effort)
            extra["callback_errors"] = self._callback_errors
        solver = rm.solver_status(h.rejected, h.restarts, h.steps, h.realtime_factor,
                                  h.last_error, self._prev_report, extra)
        self._prev_report = (dict(h.rejected), h.restarts)
        self._remind(h.rejected)
        statuses = [rm.fatigue_status(snap.report if snap is not None else None), solver,
                    rm.lookahead_status(*job)]
        return rm.diagnostic_array(self.get_clock().now().to_msg(), statuses)

    def publish_diagnostics(self):
        """Publish (and record) :meth:`diagnostics_message`; returns it."""
        msg = self.diagnostics_message()
        pub = self.publishers_by_key["diagnostics"]
        pub.publish(msg)
        self._record(pub.topic_name, None, msg, self._now_ns())
        return msg

    def _remind(self, rejected):
        counts, since = self._reminder
        if time.monotonic() - since < REMINDER_PERIOD_S:
            return
        grown = {k: n - counts.get(k, 0) for k, n in rejected.items() if n > counts.get(k, 0)}
        if grown:
            self.get_logger().warning(
                f"in the last {time.monotonic() - since:.0f} s: "
                + ", ".join(f"{k} x{n}" for k, n in grown.items()) + " (see /diagnostics)")
        self._reminder = (dict(rejected), time.monotonic())

    # --- the look-ahead thread ------------------------------------------------------------
    def _lookahead_loop(self):
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._job_pending is not None or self._stop,
                                    timeout=0.5)
                if self._stop:
                    return
                msg, self._job_pending = self._job_pending, None
                if msg is None:
                    continue
                self._job_state = "running"
            self.run_lookahead(msg)

    def run_lookahead(self, msg):
        """Predict the life of a planned trajectory and publish it on cable/predicted_life.

        Runs ``run_job`` on the scene with the message's points as its trajectory (repeated
        ``trajectory.repeat`` times); a bad trajectory or a solver failure is logged and
        reported in /diagnostics (level ERROR), the node goes on.

        Parameters
        ----------
        msg : trajectory_msgs.msg.JointTrajectory
            The planned motion.

        Returns
        -------
        std_msgs.msg.Float64MultiArray or None
            The published life per point (in repeats, first method), None on failure.
        """
        log = self.get_logger()
        try:
            samples = rm.trajectory_samples(msg, self.joint_map)
            t0 = time.perf_counter()
            res = run_job(self._job_scene, life=True, trajectory_samples=samples)
        except (ValueError, SolverError) as exc:  # TrajectoryError, SceneError included
            with self._cond:
                self._job_state, self._job_error = "failed", str(exc)
            log.warning(f"joint_trajectory: no life prediction: {exc}")
            return None
        except Exception as exc:  # noqa: BLE001
            with self._cond:
                self._job_state, self._job_error = "failed", f"unexpected: {exc}"
            self._unexpected("look-ahead", exc)
            return None
        s = res.summary
        life = s["life_repeats"]
        result = {"points": self.point_names, "life_repeats": life, "method": self.method,
                  "critical_point": s["critical_point"], "cycle_time_s": s["cycle_time_s"]}
        out = rm.point_array([life[p][self.method] for p in self.point_names], self.point_names)
        pub = self.publishers_by_key["predicted_life"]
        pub.publish(out)
        self._record(pub.topic_name, None, out, self._now_ns())
        with self._cond:
            self._job_state, self._job_result, self._job_error = "done", result, ""
            if self._job_pending is not None:
                self._job_state = "running"
        crit = s["critical_point"]
        log.info(f"joint_trajectory: critical point {crit}, {life[crit][self.method]:.4g} "
                 f"repeats of {s['cycle_time_s']:g} s ({self.method}); "
                 f"{time.perf_counter() - t0:.1f} s to compute")
        return out

    # --- shutdown -------------------------------------------------------------------------
    def close(self, timeout=2.0):
        """Stop the worker threads and close the bag (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if hasattr(self, "_cond"):
            with self._cond:
                self._stop = True
                self._cond.notify_all()
            deadline = time.monotonic() + timeout
            for th in self._threads:  # a running look-ahead is not waited for (daemon)
                if th.name.endswith("simulation"):
                    th.join(max(0.0, deadline - time.monotonic()))
        if self.bag is not None:
            self.bag.close()
            text = f"recording closed: {self.bag.path} ({self.bag.message_count} messages)"
            if self.context.ok():
                self.get_logger().info(text)
            else:  # after Ctrl-C the context is shut down: rosout is gone
                print(f"{PROG}: {text}", file=sys.stderr)

    def destroy_node(self):
        """Close (threads, bag), then destroy the ROS node."""
        self.close()
        return super().destroy_node()


def _joint_map(pairs, scene_joints):
    """``{robot_name: scene_name}`` from the ``joint_names`` parameter's pairs."""
    out = {}
    for pair in pairs:
        src, sep, dst = pair.partition(":")
        if not (sep and src and dst):
            raise ConfigError(f"parameter 'joint_names': {pair!r} is not "
                              "'robot_name:scene_name'")
        if dst not in scene_joints:
            raise ConfigError(f"parameter 'joint_names': {pair!r} maps to {dst!r}, which is "
                              f"not a joint of the scene ({', '.join(scene_joints)})")
        if src in out:
            raise ConfigError(f"parameter 'joint_names': {src!r} is mapped twice")
        out[src] = dst
    return out


def _type_name(cls):
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def _centreline_points(cable, k):
    """Top-surface points (z = +h/2) at the ``k`` centre-line points of ``cable_shape``."""
    ne = cable.n_elements
    per = (k - 1) // ne
    h = 2 * cable.element.section.extent_z
    pts = [Point(f"c{i}", min(i // per, ne - 1), (i - min(i // per, ne - 1) * per) / per,
                 0.0, 0.5 * h) for i in range(k)]
    return pts


def main(args=None):
    """Run ``cable-sim-node`` until Ctrl-C or SIGTERM.

    Parameters
    ----------
    args : list of str, optional
        Command line for ``rclpy.init`` (``sys.argv`` when None); node parameters go
        after ``--ros-args`` (``-p scene:=...``).

    Returns
    -------
    int
        0 after Ctrl-C / SIGTERM (the bag closed), 2 on bad parameters or arguments.
    """
    stop = threading.Event()
    try:
        # our own handlers: a signal only ends the spin loop, then the node closes its bag
        # and the context shuts down in order (rclpy's handlers would shut the context
        # down under the running executor and the worker threads)
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - rcl's errors for malformed --ros-args
        print(f"{PROG}: error: bad ROS arguments: {exc}", file=sys.stderr)
        return 2
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            previous[sig] = signal.signal(sig, lambda signum, frame: stop.set())
        except ValueError:  # not the main thread: the caller handles signals
            break
    node = None
    executor = None
    try:
        try:
            node = CableSimNode()
        except ConfigError as exc:
            print(f"{PROG}: error: {exc}", file=sys.stderr)
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if executor is not None:
            executor.shutdown()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


if __name__ == "__main__":
    sys.exit(main())
