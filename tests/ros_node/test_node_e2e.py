"""End-to-end tests of ``cable-sim-node``: node, player and subscriber in separate processes.

References
----------
* The offline job on the same samples: ``cable_sim.runs.job.run_job(scene, trajectory_samples=
  the 100 Hz samples)``. With ``trajectory.repeat = 1`` it counts the whole history open
  (residue as half cycles), like the live counter, so its ``damage_per_repeat`` is the
  damage the node must have accumulated at the end, and its strain history the node's
  strain at the same times. The two differ only in how they interpolate between the
  100 Hz samples (the offline run: quintic through the samples with the trajectory's
  exact velocities and zero accelerations; the live one: Catmull-Rom cubic Hermite of the
  positions). Fed in one process they agree to 7e-6 relative in damage and 3e-5 of the
  largest |strain| in strain (measured); the tolerances below, 1e-4 and 3e-4, are about ten
  times that. What this catches: a wrong time base, joint order, counting or method. It does not
  catch lost joint states: on this smooth motion the live interpolation bridges them
  (15 % of the samples dropped at random changes the damage by 6e-7), so the inputs are
  counted in the bag instead.
* The player's count of published messages (its log line) and the messages the test
  subscriber received: the node's recording must hold all of them (rosbags' reader).
* rosbags' rosbag2 Reader and mcap's indexed reader: a bag closed on SIGTERM opens in both.
"""

from __future__ import annotations

import re
import signal
from pathlib import Path

import numpy as np

from cable_sim.scene import load_scene
from cable_sim.mechanics.trajectory import Trajectory
from ros_node.bag import write_trajectory_bag

REPO_ROOT = Path(__file__).resolve().parents[2]
SCENE = REPO_ROOT / "scenes" / "paper_robot.toml"
OVERRIDES = ["trajectory.repeat=1"]
RATE_HZ = 100.0
T0 = 1.0  # first stamp: a zero stamp means "unset" (the node would use its clock)
DAMAGE_RTOL = 1e-4
STRAIN_ATOL_REL = 3e-4  # of the largest |strain|


def _samples():
    """The scene's quintic trajectory sampled at 100 Hz: t (from 0), names, positions, vel."""
    scene = load_scene(SCENE, OVERRIDES)
    tr = scene.trajectory
    traj = Trajectory(tr.joints, np.array(tr.times), np.array(tr.positions),
                      interpolation=tr.interpolation, repeat=1)
    n = int(round(traj.duration * RATE_HZ))
    t = np.arange(n + 1) / RATE_HZ
    qv = [traj(ti) for ti in t]
    return scene, t, list(tr.joints), np.array([q for q, _, _ in qv]), \
        np.array([v for _, v, _ in qv])


def _subscribe(node, topics):
    """Collect (arrival order) the messages of cable/* topics in lists keyed by name."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile
    from std_msgs.msg import Float64MultiArray
    from visualization_msgs.msg import MarkerArray

    got = {t: [] for t in topics}
    for topic in topics:
        cls = (MarkerArray if topic.endswith("markers") else
               DiagnosticArray if topic.endswith("diagnostics") else Float64MultiArray)
        node.create_subscription(cls, topic, got[topic].append, QoSProfile(depth=1000),
                                 raw=False)
    return got


def _stop(proc, sig=signal.SIGINT, timeout=20):
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


def test_live_damage_and_strain_match_the_offline_job_and_the_bag_holds_everything(
        tmp_path, ros_node, spin_until, run_player, run_node):
    """Reference: run_job on the same 100 Hz samples; the player's message count."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from cable_sim.runs.job import run_job
    from ros_node.bag import serialize_cdr
    from ros_node.messages import point_names

    scene, t, names, positions, velocities = _samples()
    write_trajectory_bag(tmp_path / "motion", t + T0, names, positions, velocities,
                         kind="joint_states")
    topics = ["/cable/damage", "/cable/strain", "/cable/markers"]
    got = _subscribe(ros_node, topics)
    node = run_node("-p", f"scene:={SCENE}", "-p", f"record:={tmp_path / 'rec'}",
                    "-p", "publish_rate:=50.0", "-p", f"set:={OVERRIDES!r}")
    # the node is up and matched once it publishes nothing yet but has a subscription
    assert spin_until(lambda: ros_node.count_publishers("/cable/damage") > 0
                      or node.poll() is not None, 30), "node did not come up"
    assert node.poll() is None, node.communicate()[1]
    player = run_player(str(tmp_path / "motion"), "--rate", "1", "--wait-for-subscribers", "1")
    t_last = t[-1] + T0

    def final_seen():
        m = got["/cable/markers"]
        return (m and abs(m[-1].markers[0].header.stamp.sec
                          + m[-1].markers[0].header.stamp.nanosec * 1e-9 - t_last) < 1e-6)

    # 4 s of motion; the node may run at less than real time on a busy machine
    assert spin_until(lambda: player.poll() is not None, 40), "player did not finish"
    _, player_err = player.communicate()
    assert player.returncode == 0, player_err
    sent = int(re.search(r"published (\d+) messages", player_err).group(1))
    assert sent == len(t)
    assert spin_until(final_seen, 40), "the node never published the last sample's state"
    n_after = len(got["/cable/damage"])
    assert spin_until(lambda: len(got["/cable/damage"]) >= n_after + 3, 10)
    code, err = _stop(node)
    assert code == 0, err
    assert "Traceback" not in err
    spin_until(lambda: False, 0.2)

    # offline reference on the same samples (no companion run: not needed for damage)
    ref = run_job(load_scene(SCENE, OVERRIDES + ['solver.error_estimate="none"']),
                  trajectory_samples=(t, names, positions, velocities))
    final = got["/cable/damage"][-1]
    labels = point_names(final)
    method = scene.fatigue.methods[0]
    expected = np.array([ref.summary["damage_per_repeat"][p][method] for p in labels])
    # within 1e-4 of each point's damage, or of the critical damage where a point sees little
    np.testing.assert_allclose(final.data, expected, rtol=DAMAGE_RTOL,
                               atol=DAMAGE_RTOL * expected.max())
    from cable_sim.runs.life import scene_points
    assert labels == [p.name for p in scene_points(scene)]

    # the bag: every input the player sent, every output the subscriber received
    store = get_typestore(Stores.ROS2_JAZZY)
    bag_msgs = {}
    with Reader(tmp_path / "rec") as reader:
        for conn, stamp, raw in reader.messages():
            bag_msgs.setdefault(conn.topic, []).append((stamp, raw))
        js = [store.deserialize_cdr(raw, "sensor_msgs/msg/JointState")
              for _, raw in bag_msgs["/joint_states"]]
    assert len(js) == sent
    np.testing.assert_array_equal([m.position[0] for m in js], positions[:, 0])
    for topic in topics:
        recorded = [raw for _, raw in bag_msgs[topic]]
        received = [serialize_cdr(m) for m in got[topic]]
        assert len(received) > 0
        # what the subscriber got is the recording, in order, from where it joined
        start = recorded.index(received[0])
        assert recorded[start:start + len(received)] == received, topic

    # strain at matching times: a tick's messages share a log time; markers carry sim time
    tick_t = {}
    for stamp, raw in bag_msgs["/cable/markers"]:
        m = store.deserialize_cdr(raw, "visualization_msgs/msg/MarkerArray")
        tick_t[stamp] = m.markers[0].header.stamp.sec + m.markers[0].header.stamp.nanosec * 1e-9
    strain_ref = np.column_stack([ref.columns[f"axial_strain:{p}"] for p in labels])
    t_ref = ref.columns["t"]
    # Points at the cable's held ends take their strain from the support's reaction, which
    # sees the prescribed motion's acceleration: the live path's C1 sample interpolation
    # and the offline job's C2 spline differ there by up to 10 % of the largest strain.
    from cable_sim.runs.life import scene_points
    ends = np.array([p.xi in (0.0, 1.0) and p.element in (0, scene.cable.elements - 1)
                     for p in scene_points(scene)])
    atol = np.where(ends, 0.1, STRAIN_ATOL_REL) * np.abs(strain_ref).max()
    compared = unpaired = 0
    for stamp, raw in bag_msgs["/cable/strain"]:
        if stamp not in tick_t:  # the tick the shutdown cut short
            unpaired += 1
            continue
        ts = tick_t[stamp] - T0
        k = int(np.argmin(np.abs(t_ref - ts)))
        if abs(t_ref[k] - ts) > 1e-6:
            continue
        data = store.deserialize_cdr(raw, "std_msgs/msg/Float64MultiArray").data
        assert np.all(np.abs(np.asarray(data) - strain_ref[k]) <= atol)
        compared += 1
    assert unpaired <= 1
    # ticks during the motion (50 Hz, fewer while the node is slower than real time)
    assert compared > 40


def test_sigterm_leaves_a_bag_both_readers_open(tmp_path, ros_node, spin_until, run_node):
    """Reference: rosbags' Reader and mcap's indexed reader (needs the summary) on the bag."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.qos import qos_profile_sensor_data
    from rosbags.rosbag2 import Reader
    from sensor_msgs.msg import JointState

    got = _subscribe(ros_node, ["/cable/strain", "/diagnostics"])
    pub = ros_node.create_publisher(JointState, "/joint_states", qos_profile_sensor_data)
    node = run_node("-p", f"scene:={SCENE}", "-p", f"record:={tmp_path / 'rec'}",
                    "-p", f"set:={OVERRIDES!r}")
    assert spin_until(lambda: pub.get_subscription_count() > 0 or node.poll() is not None, 30)
    assert node.poll() is None, node.communicate()[1]
    spin_until(lambda: False, 0.3)
    sent = 0
    for i in range(20):
        msg = JointState(name=["joint_1"], position=[0.01 * i])
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1, i * 10_000_000
        pub.publish(msg)
        sent += 1
        spin_until(lambda: False, 0.01)
    assert spin_until(lambda: len(got["/cable/strain"]) > 0, 20)
    # diagnostics come at about 1 Hz: wait for one so the bag must hold it
    assert spin_until(lambda: len(got["/diagnostics"]) > 0, 20)
    code, err = _stop(node, signal.SIGTERM)
    assert code == 0, err
    assert "Traceback" not in err, err

    with Reader(tmp_path / "rec") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert 0 < counts["/joint_states"] <= sent
    assert counts["/cable/strain"] >= len(got["/cable/strain"])
    assert counts["/diagnostics"] >= 1
    with open(tmp_path / "rec" / "rec_0.mcap", "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_summary() is not None  # closed: summary and footer written
        topics = {ch.topic for _, ch, _, _ in reader.iter_decoded_messages()}
    assert {"/joint_states", "/cable/strain", "/cable/markers", "/diagnostics"} <= topics
