"""The ROS node fed at a robot's rate: real-time factor, output latency, losses.

Starts ``cable-sim-node`` in its own process on the paper scene (or ``--scene``, with
``--set`` overrides), publishes the scene's motion (its 4 s cycle, repeated) as stamped
``sensor_msgs/JointState`` from this process at ``--rate`` Hz for ``--duration`` s, listens
to ``cable/markers`` and ``/diagnostics``, and prints:

* the node's real-time factor (simulated seconds per wall second of stepping and counting,
  from /diagnostics) and its steps;
* the output latency: from the moment a sample was published to the moment the markers
  carrying its stamp arrived (p50, p95, max over the run; outputs come at most
  ``publish_rate`` = 20 Hz, so a sample waits up to 50 ms for its tick);
* losses: samples sent, received by the node, lost on the way as the node counted them from
  the stamps, and the true count (sent - received); ``--drop P`` leaves out a fraction of
  the samples (stamps go on) to check the count.

Examples
--------
::

    python benchmarks/bench_node.py                       # 500 Hz, 60 s, the paper scene
    python benchmarks/bench_node.py --set cable.elements=6 --duration 30
"""

import argparse
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ros_node._env import ensure_ament_prefix  # noqa: E402

ensure_ament_prefix()

import numpy as np  # noqa: E402


def _values(status):
    return {kv.key: kv.value for kv in status.values}


def main(argv=None):
    """Run the benchmark; prints one table. Returns 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "paper_robot.toml"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--drop", type=float, default=0.0, metavar="P",
                    help="leave out this fraction of the samples at random (a lossy "
                    "transport the node must count from the stamps)")
    ap.add_argument("--drain", type=float, default=60.0,
                    help="longest wait for the node to catch up after the last sample, s")
    args = ap.parse_args(argv)

    os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 100 + 101))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    from cable_sim.mechanics.trajectory import Trajectory
    from cable_sim.scene import load_scene

    scene = load_scene(args.scene, args.set)
    tr = scene.trajectory
    traj = Trajectory(tr.joints, np.array(tr.times), np.array(tr.positions),
                      interpolation=tr.interpolation, repeat=10**6)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    node_cmd = [sys.executable, "-m", "ros_node.node", "--ros-args", "-p",
                f"scene:={args.scene}", "-p", "publish_rate:=20.0"]
    if args.set:
        node_cmd += ["-p", f"set:={args.set!r}"]
    t_start = time.monotonic()
    proc = subprocess.Popen(node_cmd, env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    rclpy.init()
    me = rclpy.create_node(f"bench_node_{os.getpid()}")
    sent_at = {}
    arrivals = []
    diags = []

    def on_markers(msg):
        now = time.monotonic()
        for m in msg.markers:
            if m.ns == "cable":
                arrivals.append(((m.header.stamp.sec, m.header.stamp.nanosec), now))
    me.create_subscription(MarkerArray, "/cable/markers", on_markers, QoSProfile(depth=100))
    me.create_subscription(DiagnosticArray, "/diagnostics", diags.append, QoSProfile(depth=10))
    pub = me.create_publisher(JointState, "/joint_states", qos_profile_sensor_data)
    ex = SingleThreadedExecutor()
    ex.add_node(me)
    stop = threading.Event()
    th = threading.Thread(target=lambda: [ex.spin_once(timeout_sec=0.01)
                                          for _ in iter(stop.is_set, True)], daemon=True)
    th.start()
    while pub.get_subscription_count() == 0:
        if proc.poll() is not None:
            print(proc.stderr.read(), file=sys.stderr)
            return 1
        time.sleep(0.05)
    ready_s = time.monotonic() - t_start
    time.sleep(0.5)
    n = int(args.duration * args.rate)
    skip = np.random.default_rng(1).random(n) < args.drop
    skip[0] = skip[-1] = False
    base = int(time.time())  # stamps: whole seconds of now + k / rate
    names = list(tr.joints)
    t0 = time.monotonic()
    for k in range(n):
        dt = t0 + k / args.rate - time.monotonic()
        if dt > 0:  # one sleep a sample: the publisher must not eat the node's CPU
            time.sleep(dt)
        ts = k / args.rate
        msg = JointState(name=names, position=[float(x) for x in traj(ts)[0]])
        ns = int(round(ts * 1e9))
        msg.header.stamp.sec, msg.header.stamp.nanosec = base + ns // 10**9, ns % 10**9
        if skip[k]:
            continue
        sent_at[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = time.monotonic()
        pub.publish(msg)
    send_s = time.monotonic() - t0
    last = max(sent_at)
    deadline = time.monotonic() + args.drain
    while time.monotonic() < deadline and not any(s >= last for s, _ in arrivals[-5:]):
        time.sleep(0.1)
    time.sleep(2.5)  # two more diagnostics
    stop.set()
    th.join(2)
    proc.terminate()
    proc.communicate(timeout=30)
    first = {}
    for s, now in arrivals:  # a state is published again while no newer one comes
        first.setdefault(s, now)
    lat = np.array([now - sent_at[s] for s, now in first.items() if s in sent_at])
    solver = next((s for d in reversed(diags) for s in d.status if s.name.endswith("solver")),
                  None)
    v = _values(solver) if solver is not None else {}
    received = int(v.get("received_samples", 0))
    print(f"bench_node: {Path(args.scene).name} {' '.join(args.set) or '(default mesh)'}, "
          f"{args.rate:g} Hz for {args.duration:g} s ({n} samples sent in {send_s:.1f} s)")
    print(f"  node ready (model warm, subscribed) {ready_s:.1f} s after start")
    print(f"  real-time factor {float(v.get('realtime_factor', 'nan')):.2f} "
          f"({v.get('steps', '?')} steps)")
    if len(lat):
        print(f"  output latency p50 {np.percentile(lat, 50) * 1e3:.1f} ms, p95 "
              f"{np.percentile(lat, 95) * 1e3:.1f} ms, max {lat.max() * 1e3:.1f} ms "
              f"({len(lat)} states published)")
    print(f"  the node's own: receive to publish p50 "
          f"{float(v.get('latency_p50_s', 'nan')) * 1e3:.1f} ms, p95 "
          f"{float(v.get('latency_p95_s', 'nan')) * 1e3:.1f} ms (its last {2000} samples)")
    if args.drop:
        print(f"  left out on purpose: {int(skip.sum())}")
    print(f"  samples: stamped {n}, received {received}, lost on the way {n - received} "
          f"(the node counted {v.get('lost_samples', '?')} from the stamps, the middleware "
          f"{v.get('middleware_lost_samples', '?')}); dropped {v.get('dropped_samples', '?')}, "
          f"decimated {v.get('decimated_samples', '?')}, restarts "
          f"{sum(int(x) for k, x in v.items() if k.startswith('restarts_'))}")
    me.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
