"""``cable-sim-node``: live cable strain, damage and life from a robot's joint states.

The node wraps :class:`cable_sim.runs.live.LiveSimulation` (built and warmed before the
node subscribes): joint states on ``joint_states`` are queued by the executor as wire
bytes and fed, in order, by one simulation thread, which also publishes the outputs (at
most ``publish_rate``, as soon as a new state is ready) and saves the state file. A
``trajectory_msgs/JointTrajectory`` on ``joint_trajectory`` (a plan) gets its life
simulated in a worker process (``ros_node.lookahead``) and latched on
``cable/predicted_life``. Services ``~/save_state`` and ``~/reset_damage``
(``std_srvs/Trigger``). With ``record`` set, inputs and outputs go to a rosbag2 MCAP bag.

Examples
--------
::

    cable-sim-node --ros-args -p scene:=scenes/paper_robot.toml -p state_file:=cable.json
"""

from ros_node._env import ensure_ament_prefix

ensure_ament_prefix()

import collections  # noqa: E402
from functools import partial  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
from pathlib import Path  # noqa: E402

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.clock import Clock, ClockType  # noqa: E402
from rclpy.event_handler import SubscriptionEventCallbacks  # noqa: E402
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from sensor_msgs.msg import JointState, PointCloud2  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from cable_sim.io.errors import InputError  # noqa: E402
from cable_sim.runs.build import make_robot  # noqa: E402
from cable_sim.runs.live import LiveSimulation  # noqa: E402
from cable_sim.scene import load_scene, variant  # noqa: E402
from ros_node.bag import JOINT_STATE_TYPE, JOINT_TRAJECTORY_TYPE, BagWriter  # noqa: E402
from ros_node.lookahead import LookaheadPool  # noqa: E402
from ros_node.parameters import ConfigError, declare_parameters, joint_map  # noqa: E402
from ros_node.planning import lookahead_loop, lookahead_message  # noqa: E402
from ros_node.persistence import load_state, remove_stale_temporaries  # noqa: E402
from ros_node.reporting import diagnostics_message  # noqa: E402
from ros_node.services import on_reset_damage, on_save_state  # noqa: E402
from ros_node.qos import JOINT_STATE_QOS, LATCHED_QOS, RELIABLE_QOS  # noqa: E402
from ros_node.ticks import OutputTick  # noqa: E402

__all__ = ["CableSimNode", "ConfigError", "main"]

PROG = "cable-sim-node"
NODE_NAME = "cable_sim"
DIAGNOSTICS_PERIOD_S = 1.0
#: Samples waiting for the simulation beyond this are dropped, oldest first (counted).
MAX_BACKLOG = 20000
#: Samples the simulation thread feeds before it looks at the outputs again.
MAX_CHUNK = 10
#: The simulation thread's longest wait for samples, s; a stream quiet for
#: ``FLUSH_AFTER`` periods (or at least this) has its last segment simulated.
IDLE_WAIT_S = 0.02
FLUSH_AFTER = 3.0

_TOPICS = {
    "strain": ("cable/strain", Float64MultiArray, RELIABLE_QOS),
    "stress": ("cable/stress", Float64MultiArray, RELIABLE_QOS),
    "damage_rate": ("cable/damage_rate", Float64MultiArray, RELIABLE_QOS),
    "damage": ("cable/damage", Float64MultiArray, RELIABLE_QOS),
    "markers": ("cable/markers", MarkerArray, RELIABLE_QOS),
    "cloud": ("cable/cloud", PointCloud2, RELIABLE_QOS),
    "points": ("cable/points", PointCloud2, RELIABLE_QOS),
    "predicted_life": ("cable/predicted_life", Float64MultiArray, LATCHED_QOS),
    "scene": ("cable/scene", String, LATCHED_QOS),
    "point_names": ("cable/point_names", String, LATCHED_QOS),
    "state": ("cable/state", String, LATCHED_QOS),
    "diagnostics": ("/diagnostics", DiagnosticArray, RELIABLE_QOS),
}


class CableSimNode(Node):
    """ROS 2 node around a :class:`cable_sim.runs.live.LiveSimulation`.

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node` (e.g. ``context``, ``parameter_overrides``).

    Raises
    ------
    ConfigError
        If a parameter is missing or invalid, the scene or the state file cannot be
        loaded, or the recording cannot be created.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.bag = self.lookahead = None
        self._closed = False
        self._threads = []
        self._tmp = None
        try:
            self._configure()
            self._start()
        except BaseException:
            self.close(save=False)
            super().destroy_node()
            raise

    # --- set-up -----------------------------------------------------------------------------
    def _load_scene(self, cfg):
        overrides = list(cfg.overrides)
        if cfg.robot_description:
            self._tmp = tempfile.TemporaryDirectory(prefix="cable_sim_node_")
            urdf = Path(self._tmp.name) / "robot_description.urdf"
            urdf.write_text(cfg.robot_description, encoding="utf-8")
            overrides.append(f"robot.urdf={str(urdf)!r}")
        try:
            scene = load_scene(cfg.scene, overrides)
        except (InputError, ValueError) as exc:
            text = str(exc)
            if cfg.robot_description and "robot.urdf or [[links]]" in text:
                text = (f"parameter 'robot_description': {cfg.scene} has inline [[links]]; "
                        "a robot description replaces robot.urdf only")
            raise ConfigError(text) from None
        except OSError as exc:
            raise ConfigError(f"{cfg.scene}: {exc}") from None
        if not scene.has_robot:
            raise ConfigError(f"{cfg.scene}: the node needs a robot scene ([[links]] or "
                              "robot.urdf, and [trajectory]); this one is a cantilever")
        return scene

    def _configure(self):
        self.cfg = cfg = declare_parameters(self)
        self.scene = self._load_scene(cfg)
        self.get_logger().info(f"scene {self.scene.path}: building and warming the model")
        try:
            self.joint_map = joint_map(cfg.joint_names, make_robot(self.scene).joint_names)
            self.live = LiveSimulation(self.scene, self.joint_map, cfg.max_gap,
                                       cfg.acceleration_limit)
        except ConfigError:
            raise
        except (InputError, ValueError) as exc:
            raise ConfigError(str(exc)) from None
        self.point_names = list(self.live.point_names)
        self.method = self.live.methods[0]
        self.restored = None
        if cfg.state_file:
            remove_stale_temporaries(cfg.state_file)
            try:
                self.restored = load_state(cfg.state_file, self.live)
            except ValueError as exc:
                raise ConfigError(f"parameter 'state_file': {exc}") from None
        self._job_scene = variant(self.scene, {"scene.duration": 0.0,
                                               "solver.error_estimate": "none"})
        if cfg.record:
            try:
                self.bag = BagWriter(cfg.record)
            except (OSError, ValueError) as exc:
                raise ConfigError(f"parameter 'record': cannot create the bag: {exc}") from None

    def _start(self):
        cfg, log = self.cfg, self.get_logger()
        self._cond = threading.Condition()
        self._live_lock = threading.RLock()
        self._backlog = collections.deque()
        self._stop, self._drain_until = False, 0.0
        self._received = self._dropped = self._lost = self._callback_errors = 0
        self._counter_lock = threading.Lock()
        self._logged = set()
        self._prev_counters = None
        self._reminder = ({}, time.monotonic())
        self._job = {"pending": None, "state": "idle", "result": None, "error": ""}
        self.publishers_by_key = {k: self.create_publisher(cls, topic, qos)
                                  for k, (topic, cls, qos) in _TOPICS.items()}
        if self.bag is not None:
            for k, (_, cls, qos) in _TOPICS.items():
                pub = self.publishers_by_key[k]
                self.bag.add_topic(pub.topic_name, _type_name(cls), qos)
        self.tick = OutputTick(self)
        self._publish_latched()
        self.lookahead = LookaheadPool(self._job_scene)
        self.create_service(Trigger, "~/save_state", partial(on_save_state, self))
        self.create_service(Trigger, "~/reset_damage", partial(on_reset_damage, self))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._guard(self.publish_diagnostics),
                          clock=steady)
        for target, name in ((self._simulation_loop, "simulation"),
                             (self._lookahead_loop, "look-ahead")):
            th = threading.Thread(target=target, name=f"cable_sim {name}", daemon=True)
            th.start()
            self._threads.append(th)
        # subscribe last: the model is built and warm, every sample from now on is used
        self.joint_state_sub = self.create_subscription(
            JointState, "joint_states", self._on_joint_state, JOINT_STATE_QOS, raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=self._on_lost))
        self.trajectory_sub = self.create_subscription(
            JointTrajectory, "joint_trajectory", self._on_trajectory, RELIABLE_QOS, raw=True)
        resumed = ("" if self.restored is None else
                   f"; resumed from {cfg.state_file} ({self.live.operating_time():.1f} s of "
                   "operation)")
        log.info(f"ready: points {', '.join(self.point_names)}; method {self.method}; "
                 f"frame {cfg.frame_id}{resumed}"
                 + (f"; recording to {self.bag.path}" if self.bag is not None else ""))

    def _publish_latched(self):
        text = Path(self.scene.path).read_text(encoding="utf-8")
        if self.cfg.overrides:
            text = ("# cable-sim-node ran this scene with --set "
                    + " ".join(self.cfg.overrides) + "\n" + text)
        self.publish("scene", String(data=text))
        self.publish("point_names", String(data=",".join(self.point_names)))

    # --- helpers ----------------------------------------------------------------------------
    def _now_ns(self):
        return self.get_clock().now().nanoseconds

    def publish(self, key, msg, log_time_ns=None):
        """Publish ``msg`` on the topic of ``key`` and record it (one log time a tick)."""
        pub = self.publishers_by_key[key]
        pub.publish(msg)
        self._record(pub.topic_name, None, msg, self._now_ns() if log_time_ns is None
                     else log_time_ns)

    def _record(self, topic, type_name, data, log_time_ns, qos=None):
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
        profiles = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
        return profiles or fallback

    def _guard(self, fn):
        def call(*args):
            try:
                return fn(*args)
            except Exception as exc:  # noqa: BLE001 - the node must stay up
                self._unexpected(fn.__name__, exc)
        return call

    def _unexpected(self, where, exc):
        with self._counter_lock:
            self._callback_errors += 1
        key = ("error", where, type(exc).__name__)
        if key not in self._logged:
            self._logged.add(key)
            self.get_logger().error(
                f"unexpected error in {where} (counted in callback_errors; later ones of "
                f"this kind are only counted): {exc}\n{traceback.format_exc()}")

    # --- inputs -----------------------------------------------------------------------------
    def _on_joint_state(self, data):
        recv_ns, mono_ns = self._now_ns(), time.monotonic_ns()
        try:
            first = self._received == 0
            self._received += 1
            topic = self.joint_state_sub.topic_name
            self._record(topic, JOINT_STATE_TYPE, data, recv_ns,
                         self._offered_qos(topic, JOINT_STATE_QOS) if first else None)
            self.enqueue(data, recv_ns, mono_ns)
        except Exception as exc:  # noqa: BLE001
            self._unexpected("joint_states callback", exc)

    def _on_lost(self, info):
        with self._counter_lock:
            self._lost = int(info.total_count)

    def enqueue(self, data, recv_ns, mono_ns=None):
        """Queue one serialized JointState for the simulation thread.

        Parameters
        ----------
        data : bytes
            The CDR bytes as received.
        recv_ns : int
            Receive time on the node clock, ns (the time of an unstamped sample).
        mono_ns : int, optional
            Receive time on the monotonic clock, ns (latency figures).
        """
        with self._cond:
            if len(self._backlog) >= MAX_BACKLOG:
                self._backlog.popleft()
                self._dropped += 1
            self._backlog.append((data, recv_ns, time.monotonic_ns() if mono_ns is None
                                  else mono_ns))
            self._cond.notify_all()

    def _on_trajectory(self, data):
        try:
            topic = self.trajectory_sub.topic_name
            self._record(topic, JOINT_TRAJECTORY_TYPE, data, self._now_ns(),
                         self._offered_qos(topic, RELIABLE_QOS))
            msg = deserialize_message(data, JointTrajectory)
            with self._cond:
                self._job["pending"] = msg  # newest wins
                self._cond.notify_all()
        except Exception as exc:  # noqa: BLE001
            self._unexpected("joint_trajectory callback", exc)

    # --- the simulation thread --------------------------------------------------------------
    def wait_idle(self, timeout):
        """Wait until every queued sample has been fed; returns False on timeout."""
        deadline = time.monotonic() + timeout
        with self._cond:
            ok = self._cond.wait_for(lambda: not self._backlog and not self.tick.busy,
                                     timeout)
        with self._live_lock:  # a batch taken just before may still be running
            pass
        return ok and time.monotonic() <= deadline + 1.0

    def _simulation_loop(self):
        last_sample = time.monotonic()
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._backlog or self._stop, IDLE_WAIT_S)
                if self._stop and (not self._backlog or time.monotonic() > self._drain_until):
                    return  # on shutdown the queued samples are fed first (for a while)
                # a chunk at a time, so the outputs go out between chunks of a backlog
                batch = [self._backlog.popleft()
                         for _ in range(min(len(self._backlog), MAX_CHUNK))]
                self.tick.busy = bool(batch)
            try:
                with self._live_lock:
                    now = time.monotonic()
                    if batch:
                        last_sample = now
                        for item in batch:
                            try:
                                self.tick.feed(*item)
                            except Exception as exc:  # noqa: BLE001 - one bad sample
                                self._unexpected("joint_states", exc)
                    elif now - last_sample > max(IDLE_WAIT_S, FLUSH_AFTER * self.tick.period):
                        self.live.flush()
                    self.tick.publish_if_due()
                    self.tick.save_if_due()
            except Exception as exc:  # noqa: BLE001
                self._unexpected("simulation", exc)
            finally:
                with self._cond:
                    self.tick.busy = False
                    self._cond.notify_all()

    # --- diagnostics ------------------------------------------------------------------------
    def diagnostics_message(self):
        """The /diagnostics message now: fatigue, solver and planned-trajectory statuses."""
        return diagnostics_message(self)

    def publish_diagnostics(self):
        """Publish (and record) :meth:`diagnostics_message`; returns it."""
        msg = self.diagnostics_message()
        self.publish("diagnostics", msg)
        return msg

    # --- the look-ahead -------------------------------------------------------------------
    def _lookahead_loop(self):
        lookahead_loop(self)

    def run_lookahead(self, msg):
        """Predict the life of a planned trajectory (in the worker process) and publish it
        latched on cable/predicted_life; returns the message, None on failure."""
        return lookahead_message(self, msg)

    # --- shutdown ---------------------------------------------------------------------------
    def close(self, timeout=10.0, save=True):
        """Feed the queued samples (at most ``timeout`` s), stop the threads, save the
        state, close the bag and the worker (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if hasattr(self, "_cond"):
            with self._cond:
                self._stop = True
                self._drain_until = time.monotonic() + timeout
                self._cond.notify_all()
            deadline = time.monotonic() + timeout
            for th in self._threads:
                if th.name.endswith("simulation"):
                    th.join(max(0.0, deadline - time.monotonic()))
        if save and hasattr(self, "tick") and self.cfg.state_file:
            try:
                with self._live_lock:
                    self.tick.save()
                self._say(f"state saved to {self.cfg.state_file}")
            except Exception as exc:  # noqa: BLE001
                self._say(f"state not saved: {exc}")
        if self.lookahead is not None:
            self.lookahead.close()
        if self.bag is not None:
            self.bag.close()
            self._say(f"recording closed: {self.bag.path} ({self.bag.message_count} messages)")
        if self._tmp is not None:
            self._tmp.cleanup()

    def _say(self, text):
        if self.context.ok():
            self.get_logger().info(text)
        else:  # after Ctrl-C the context is shut down: rosout is gone
            print(f"{PROG}: {text}", file=sys.stderr)

    def destroy_node(self):
        """Close (threads, state, bag), then destroy the ROS node."""
        self.close()
        return super().destroy_node()


def _type_name(cls):
    return f"{cls.__module__.split('.')[0]}/{'srv' if 'srv' in cls.__module__ else 'msg'}/" \
           f"{cls.__name__}"


def main(args=None):
    """Run ``cable-sim-node`` until Ctrl-C or SIGTERM.

    Returns
    -------
    int
        0 after Ctrl-C / SIGTERM (state saved, bag closed), 2 on bad parameters.
    """
    stop = threading.Event()
    try:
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
    # the executor thread must get the interpreter back quickly from the simulation thread
    # (5 ms by default: at 500 Hz samples would wait in the middleware's queue)
    sys.setswitchinterval(0.0005)
    node = executor = None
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
