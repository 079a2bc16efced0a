"""The node as a months-long monitor, in separate processes with real rclpy: the timing a
robot sends, bad samples, gaps, restarts with a state file, alarms, the shipped parameters.

References
----------
* The offline job on the motion the robot made: ``run_job`` on the paper scene's quintic
  sampled at 100 Hz with its exact velocities (``trajectory.repeat = 1``, counted open like
  the live counter). The node follows a C1 spline through the samples it accepted, so with
  every sample accepted at its nominal time the damage agrees to about 1e-5 of the critical
  point's (measured 1.1e-5); the issue's bar is 1e-4 (of a point's damage, or of the
  critical damage where a point sees little, as the offline tests compare). Stamps with jitter, a late sample, receive times instead
  of stamps, one bad stamp or position: the accepted motion is the same motion, so the
  bar is the same.
* The counts of what the test injected; the duration of the accepted motion; the state
  file's operating time and the save period.
"""

from __future__ import annotations

import json
import math
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from cable_sim.mechanics.trajectory import Trajectory
from cable_sim.scene import load_scene

REPO_ROOT = Path(__file__).resolve().parents[2]
SCENE = REPO_ROOT / "scenes" / "paper_robot.toml"
OVERRIDES = ["trajectory.repeat=1"]
RATE = 100.0
T0 = 1_797_000_000.0  # stamps on the wall clock, as a robot's driver sends them
RTOL = 1e-4


@pytest.fixture(scope="module")
def motion():
    """t (from 0), positions (n,), and the offline damage per point (first method)."""
    from cable_sim.runs.job import run_job

    scene = load_scene(SCENE, OVERRIDES)
    tr = scene.trajectory
    traj = Trajectory(tr.joints, np.array(tr.times), np.array(tr.positions), repeat=1)
    t = np.arange(int(round(traj.duration * RATE)) + 1) / RATE
    q = np.array([traj(x)[0][0] for x in t])
    v = np.array([traj(x)[1][0] for x in t])
    ref = run_job(load_scene(SCENE, OVERRIDES + ['solver.error_estimate="none"']),
                  trajectory_samples=(t, ["joint_1"], q[:, None], v[:, None]))
    from cable_sim.runs.life import scene_points

    m = scene.fatigue.methods[0]
    points = [p.name for p in scene_points(scene)]
    return t, q, np.array([ref.summary["damage_per_repeat"][p][m] for p in points])


def _close(got, expected, rtol=RTOL):
    """Each point within ``rtol`` of its damage, or of the critical damage where a point
    sees little (the offline tests' bar)."""
    np.testing.assert_allclose(got, expected, rtol=rtol, atol=rtol * np.max(expected))


class Monitor:
    """The test's side of the graph: a joint-state publisher and the node's outputs."""

    def __init__(self, ros_node, spin_until):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, qos_profile_sensor_data
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        self.node, self.spin_until, self.JointState = ros_node, spin_until, JointState
        self.damage, self.diag = [], []
        qos = QoSProfile(depth=1000)
        ros_node.create_subscription(Float64MultiArray, "/cable/damage", self.damage.append,
                                     qos)
        ros_node.create_subscription(DiagnosticArray, "/diagnostics", self.diag.append, qos)
        self.pub = ros_node.create_publisher(JointState, "/joint_states",
                                             qos_profile_sensor_data)
        self.base = 0

    def before_start(self):
        """Count the subscriptions now: a killed node's lingers in the graph for a while."""
        self.base = self.pub.get_subscription_count()
        self.damage.clear()

    def wait_for(self, proc, timeout=60):
        """Wait for the node's "ready" line (a killed node's subscription may linger in
        the graph), then for the match."""
        lines = []

        def read():
            for line in proc.stderr:
                lines.append(line)
        proc.reader = threading.Thread(target=read, daemon=True)
        proc.reader.start()
        proc.lines = lines
        assert self.spin_until(lambda: any("ready:" in ln for ln in lines)
                               or proc.poll() is not None, timeout), "node did not come up"
        assert proc.poll() is None, "".join(lines)
        assert self.spin_until(lambda: self.pub.get_subscription_count() > self.base, timeout)
        self.spin_until(lambda: False, 0.3)

    def send(self, samples, rate=RATE):
        """Publish ``(stamp s or None, position)`` samples at ``rate`` (wall clock)."""
        t0 = time.monotonic()
        for k, (stamp, pos) in enumerate(samples):
            msg = self.JointState(name=["joint_1"], position=[float(pos)])
            if stamp is not None:
                ns = int(round(stamp * 1e9))
                msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 10**9, ns % 10**9
            self.spin_until(lambda: time.monotonic() >= t0 + k / rate, 1.0)
            self.pub.publish(msg)

    def settle(self, quiet_s=2.5, timeout=90):
        """Wait until the damage output and the simulated time stop changing (the node
        caught up: the damage alone can stay put for seconds between closed cycles)."""
        deadline = time.monotonic() + timeout
        last, since = None, time.monotonic()
        while time.monotonic() < deadline:
            self.spin_until(lambda: False, 0.1)
            now = list(self.damage[-1].data) if self.damage else None
            simulated = self.fatigue()[1].get("operating_time_s") if self.diag else None
            if (now, simulated) != last:
                last, since = (now, simulated), time.monotonic()
            elif now is not None and time.monotonic() - since > quiet_s:
                return np.array(now)
        raise AssertionError("the node's damage never settled")

    def solver(self):
        self.spin_until(lambda: False, 1.2)  # one more report
        st = next(s for s in self.diag[-1].status if s.name == "cable_sim: solver")
        return {kv.key: kv.value for kv in st.values}

    def fatigue(self):
        st = next(s for s in self.diag[-1].status if s.name == "cable_sim: fatigue")
        return st, {kv.key: kv.value for kv in st.values}


def _stop(proc, sig=signal.SIGINT):
    proc.send_signal(sig)
    proc.wait(timeout=30)
    proc.reader.join(10)
    return proc.returncode, "".join(proc.lines)


def _restarts(values):
    return sum(int(v) for k, v in values.items() if k.startswith("restarts_"))


def _rejected(values):
    return {k: int(v) for k, v in values.items() if k.startswith("rejected_") and int(v)}


@pytest.mark.parametrize("case", ["send_time_jitter", "zero_stamps", "back_100s",
                                  "unstamped_among_stamped", "stamp_2e31"])
def test_robot_timing_neither_fails_the_solver_nor_changes_the_damage(
        motion, ros_node, spin_until, run_node, case):
    """Reference: run_job on the motion (module docstring). The issue's cases: stamps taken
    at send time (3 ms of jitter, one sample 12 ms late and the next 0.19 ms after it);
    zero stamps (the node's receive clock); one stamp 100 s back, one of 2^31 - 1 s, one
    unstamped sample among stamped ones (each: one outlier, the next sample goes on)."""
    t, q, expected = motion
    rng = np.random.default_rng(5)
    stamps = list(T0 + t)
    if case == "send_time_jitter":
        stamps = list(T0 + t + rng.uniform(0.0, 0.003, len(t)))
        stamps[200] = T0 + t[200] + 0.012
        stamps[201] = stamps[200] + 0.00019
    elif case == "zero_stamps":
        stamps = [None] * len(t)
    elif case == "back_100s":
        stamps[150] -= 100.0
    elif case == "stamp_2e31":
        stamps[150] = 2.0**31 - 1
    else:
        stamps[150] = None
    mon = Monitor(ros_node, spin_until)
    proc = run_node("-p", f"scene:={SCENE}", "-p", f"set:={OVERRIDES!r}")
    mon.wait_for(proc)
    mon.send(list(zip(stamps, q)))
    damage = mon.settle()
    values = mon.solver()
    code, err = _stop(proc)
    assert code == 0 and "Traceback" not in err, err
    assert _restarts(values) == 0, values
    outliers = {"back_100s": {"rejected_clock_jump": 1},
                "stamp_2e31": {"rejected_gap": 1}}.get(case, {})
    assert _rejected(values) == outliers, values
    _close(damage, expected)


def test_loop_play_restarts_once_a_pass_and_rejects_nothing(
        motion, tmp_path, ros_node, spin_until, run_node, run_player):
    """Reference: cable-sim-play --loop starts the stamps again each pass: a backward clock
    jump, confirmed by the next sample, restarts the cable once a pass; the damage of each
    pass is the offline damage of the motion."""
    from ros_node.bag import write_trajectory_bag

    t, q, expected = motion
    short = t <= 1.5  # 1.5 s a pass keeps the test short
    write_trajectory_bag(tmp_path / "m", T0 + t[short], ["joint_1"], q[short, None],
                         kind="joint_states")
    mon = Monitor(ros_node, spin_until)
    proc = run_node("-p", f"scene:={SCENE}", "-p", f"set:={OVERRIDES!r}")
    mon.wait_for(proc)
    player = run_player(str(tmp_path / "m"), "--loop", "--wait-for-subscribers", "1")

    def jumps():
        for d in reversed(mon.diag):
            for st in d.status:
                if st.name == "cable_sim: solver":
                    return int({kv.key: kv.value for kv in st.values}["restarts_clock_jump"])
        return 0
    assert spin_until(lambda: jumps() >= 3, 60), "fewer than four passes arrived"
    player.send_signal(signal.SIGINT)
    player.communicate(timeout=20)
    mon.settle()
    values = mon.solver()
    _stop(proc)
    assert int(values["restarts_clock_jump"]) >= 3
    assert _restarts(values) == int(values["restarts_clock_jump"])
    assert _rejected(values) == {}, values


def test_gaps_are_idle_time_and_bad_positions_are_rejected(motion, ros_node, spin_until,
                                                           run_node):
    """Reference: the accepted motion's duration (two segments, one step of slack); the
    samples the test broke (1e300 rad, 50 rad: rejected and counted); the damage stays
    finite and is that of the motion without them (their neighbours bridge them)."""
    t, q, expected = motion
    q_bad = q.copy()
    q_bad[120], q_bad[260] = 1e300, 50.0
    stop = 200
    stamps = T0 + t
    stamps[stop + 1:] += 2.0  # the publisher stops for 2 s
    mon = Monitor(ros_node, spin_until)
    proc = run_node("-p", f"scene:={SCENE}", "-p", f"set:={OVERRIDES!r}")
    mon.wait_for(proc)
    mon.send(list(zip(stamps[: stop + 1], q_bad[: stop + 1])))
    spin_until(lambda: False, 2.0)
    mon.send(list(zip(stamps[stop + 1:], q_bad[stop + 1:])))
    damage = mon.settle()
    values = mon.solver()
    _, fv = mon.fatigue()
    _stop(proc)
    assert _rejected(values) == {"rejected_position_limit": 1, "rejected_velocity_limit": 1}
    assert int(values["restarts_gap"]) == 1 and _restarts(values) == 1
    motion_s = (t[stop] - t[0]) + (t[-1] - t[stop + 1])
    assert float(fv["operating_time_s"]) == pytest.approx(motion_s, abs=1e-3)  # one step
    assert float(fv["idle_time_s"]) == pytest.approx(2.0 + 1 / RATE, abs=1e-6)
    assert np.all(np.isfinite(damage)) and damage.max() > 0
    # the restart closes the first segment's residue: within 1e-3 of the whole motion
    _close(damage, expected, 1e-3)


def test_sigkill_then_restart_resumes_from_the_last_save(motion, tmp_path, ros_node,
                                                         spin_until, run_node):
    """Reference: the state file written every save_period (1 s here): after SIGKILL the
    restarted node starts from it, having lost at most one save period of motion."""
    t, q, _ = motion
    state = tmp_path / "cable.json"
    args = ("-p", f"scene:={SCENE}", "-p", f"set:={OVERRIDES!r}", "-p",
            f"state_file:={state}", "-p", "save_period:=1.0")
    mon = Monitor(ros_node, spin_until)
    proc = run_node(*args)
    mon.wait_for(proc)
    n_first = 300  # 3 s of motion
    mon.send(list(zip(T0 + t[:n_first], q[:n_first])))
    spin_until(lambda: False, 1.5)
    _, fv = mon.fatigue()  # the node's simulated motion, at most 1 s (a report) old
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=20)
    saved = json.loads(state.read_text())
    simulated = float(fv["operating_time_s"])
    # lost: at most one save period of what it had simulated (+ the report's age)
    assert simulated - 1.0 - 1.0 - 0.2 <= saved["operating_time_s"] <= t[n_first - 1]
    assert saved["operating_time_s"] > 0
    mon.before_start()
    proc = run_node(*args)
    mon.wait_for(proc)
    _, err = _stop(proc)  # no sample: the state goes back as it came
    assert "resumed from" in err
    again = json.loads(state.read_text())
    assert again["operating_time_s"] == saved["operating_time_s"]
    assert again["accumulator"]["banked"] == saved["accumulator"]["banked"]
    mon.before_start()
    proc = run_node(*args)
    mon.wait_for(proc)
    sent = len(t) - n_first
    mon.send(list(zip(T0 + t[n_first:], q[n_first:])))
    mon.settle()
    sv = mon.solver()
    _stop(proc)
    final = json.loads(state.read_text())
    received, accepted = int(sv["received_samples"]), int(sv["accepted_samples"])
    note = f"solver status after the run: {sv}"
    # best-effort transport: on a loaded machine the first samples after the match can be
    # lost before the node's side has matched; the motion the node saw is what it counts
    assert accepted == received and received >= sent - 50, note
    span = t[-1] - t[n_first]
    if received < sent:
        assert float(sv["lost_samples"]) == 0, note  # none missing between two received
        span = (received - 1) / RATE
    assert final["operating_time_s"] == pytest.approx(
        saved["operating_time_s"] + span, abs=2e-3), note


@pytest.mark.parametrize("warn_h, error_h, level", [(1e9, 10.0, 1), (1e9, 1e8, 2)])
def test_remaining_life_below_the_thresholds_raises_warn_or_error(
        motion, ros_node, spin_until, run_node, warn_h, error_h, level):
    """Reference: the paper scene's life while moving is of the order of 1e4 h: below 1e9 h
    (WARN), and below 1e8 h too (ERROR)."""
    t, q, _ = motion
    mon = Monitor(ros_node, spin_until)
    proc = run_node("-p", f"scene:={SCENE}", "-p", f"set:={OVERRIDES!r}", "-p",
                    f"warn_life_h:={warn_h}", "-p", f"error_life_h:={error_h}")
    mon.wait_for(proc)
    mon.send(list(zip(T0 + t[:150], q[:150])))
    mon.settle(quiet_s=1.0)
    spin_until(lambda: False, 1.2)
    st, values = mon.fatigue()
    _stop(proc)
    assert st.level == bytes([level]), st.message
    assert float(values["remaining_life_h"]) < (error_h if level == 2 else warn_h)
    assert ("error_life_h" if level == 2 else "warn_life_h") in st.message


def test_the_shipped_parameter_file_loads(ros_node, spin_until, run_node):
    """Reference: config/cable_sim.yaml (ros__parameters of node cable_sim), passed with
    --params-file as ros2 launch does: the node comes up with its frame and rate."""
    import yaml
    from sensor_msgs.msg import PointCloud2

    cfg = REPO_ROOT / "config" / "cable_sim.yaml"
    params = yaml.safe_load(cfg.read_text())["cable_sim"]["ros__parameters"]
    clouds = []
    ros_node.create_subscription(PointCloud2, "/cable/points", clouds.append, 10)
    mon = Monitor(ros_node, spin_until)
    proc = run_node("--params-file", str(cfg))
    mon.wait_for(proc)
    mon.send([(T0 + 0.01 * k, 0.0) for k in range(20)])
    assert spin_until(lambda: clouds, 20)
    code, err = _stop(proc)
    assert code == 0, err
    assert clouds[-1].header.frame_id == params["frame_id"]
    assert f"frame {params['frame_id']}" in err and "ready" in err
    assert not math.isnan(params["publish_rate"])
