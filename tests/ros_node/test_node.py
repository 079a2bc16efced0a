"""In-process tests of the cable-sim node (ros_node.node) and its messages (ros_node.messages).

References, per test: the message definitions of std_msgs/MultiArrayLayout,
visualization_msgs/Marker and diagnostic_msgs/DiagnosticStatus (field meanings and
constants); the colour map as documented in ``strain_colors``; LiveSimulation's rejection
reasons and counters (cable_sim.runs.live) for the bad-input cases; ``run_job`` on the same
samples for the look-ahead; the CSV written for the bag tool; the DESIGN rule that
``cable_sim`` never imports rclpy.
"""

from __future__ import annotations

import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
SCENE = REPO_ROOT / "scenes" / "paper_robot.toml"
OVERRIDES = ["trajectory.repeat=1"]
PAPER_POINTS = [f"elem{e}_{s}" for e in (1, 2, 3) for s in ("top", "bottom")]


def scene_point_names():
    """The paper scene's points of interest (its Table 3 points, then the default ones)."""
    from cable_sim.runs.life import scene_points
    from cable_sim.scene import load_scene
    return [p.name for p in scene_points(load_scene(SCENE, OVERRIDES))]
T0 = 1.0


# ---------------------------------------------------------------------------
# cable_sim stays ROS-free
# ---------------------------------------------------------------------------


def test_cable_sim_imports_without_rclpy(subprocess_env):
    """Reference: DESIGN.md (cable_sim never imports rclpy)."""
    code = ("import cable_sim, cable_sim.runs.live, cable_sim.runs.job, cable_sim.cli, sys; "
            "assert 'rclpy' not in sys.modules, 'rclpy imported'")
    proc = subprocess.run([sys.executable, "-c", code], env=subprocess_env, cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr


# ---------------------------------------------------------------------------
# message builders
# ---------------------------------------------------------------------------


def test_point_array_is_labelled_one_value_per_point():
    """Reference: std_msgs/MultiArrayLayout.msg: dim[0].stride is the total size, data_offset
    the padding at the front; here one dimension of P points."""
    from ros_node.messages import point_array, point_names

    POINTS = PAPER_POINTS
    msg = point_array(np.arange(6.0) * 1e-3, POINTS)
    (dim,) = msg.layout.dim
    assert (dim.label, dim.size, dim.stride) == (",".join(POINTS), 6, 6)
    assert msg.layout.data_offset == 0
    assert list(msg.data) == pytest.approx(np.arange(6.0) * 1e-3)
    assert point_names(msg) == POINTS
    with pytest.raises(ValueError, match="5 values for 6"):
        point_array(np.zeros(5), POINTS)
    with pytest.raises(ValueError, match="commas"):
        point_array([1.0], ["a,b"])


def test_strain_colors_are_blue_white_red_and_symmetric():
    """Reference: the map documented in strain_colors (linear, symmetric about zero)."""
    from ros_node.messages import strain_colors

    rgb = [(c.r, c.g, c.b, c.a) for c in
           strain_colors([-2e-3, -1e-3, -5e-4, 0.0, 5e-4, 1e-3, 3e-3, math.nan], 1e-3)]
    np.testing.assert_allclose(rgb, [(0, 0, 1, 1), (0, 0, 1, 1), (0.5, 0.5, 1, 1), (1, 1, 1, 1),
                                 (1, 0.5, 0.5, 1), (1, 0, 0, 1), (1, 0, 0, 1),
                                 (0.5, 0.5, 0.5, 1)], atol=1e-7)
    v = np.linspace(-1e-3, 1e-3, 7)
    pos = [(c.r, c.g, c.b) for c in strain_colors(v, 1e-3)]
    neg = [(c.b, c.g, c.r) for c in strain_colors(-v, 1e-3)]
    np.testing.assert_allclose(pos, neg)  # red for +e is blue for -e
    with pytest.raises(ValueError):
        strain_colors([0.0], 0.0)


def _snapshot():
    shape = np.column_stack([np.linspace(0, 0.3, 25), np.zeros(25), np.full(25, 0.55)])
    return {"shape": shape, "shape_strain": np.linspace(-1e-3, 1e-3, 25),
            "shape_stress": np.linspace(-4e5, 4e5, 25), "poi_xyz": shape[[0, 12]],
            "links": np.array([[[0, 0, 0], [0, 0, 0.5]], [[0, 0, 0.5], [0, 0, 0.5]]]),
            "link_names": ["base", "stub"], "point_names": ["a", "b"]}


def test_scene_markers_by_namespace_with_the_input_stamp():
    """Reference: visualization_msgs/Marker.msg (LINE_STRIP and LINE_LIST use scale.x as the
    width, SPHERE_LIST scale is the diameter, one colour per point); the namespaces of the
    README's node section; the stamp copied as integers."""
    from visualization_msgs.msg import Marker

    from ros_node.outputs import header, scene_markers

    hdr = header(1_797_000_000, 123_456_789, "base_link")
    msg = scene_markers(hdr, _snapshot(), np.array([1e-3, -1e-3]), 1e-3, 0.02, 1)
    by_ns = {m.ns: m for m in msg.markers}
    assert sorted(by_ns) == ["cable", "critical", "points", "robot"]  # the stub draws nothing
    for m in msg.markers:
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (1_797_000_000, 123_456_789)
        assert m.header.frame_id == "base_link" and m.action == Marker.ADD
    line, pts, text, robot = by_ns["cable"], by_ns["points"], by_ns["critical"], by_ns["robot"]
    assert line.type == Marker.LINE_STRIP and line.scale.x == pytest.approx(0.02)
    assert len(line.points) == len(line.colors) == 25
    assert (line.colors[0].b, line.colors[0].r) == (1.0, 0.0)  # compressed end: blue
    assert (line.colors[24].r, line.colors[24].b) == (1.0, 0.0)  # stretched end: red
    assert pts.type == Marker.SPHERE_LIST and len(pts.points) == len(pts.colors) == 2
    assert text.type == Marker.TEXT_VIEW_FACING and text.text == "b"
    assert robot.type == Marker.LINE_LIST and robot.id == 0 and len(robot.points) == 2
    assert robot.points[1].z == pytest.approx(0.5)


def test_point_clouds_hold_every_field():
    """Reference: sensor_msgs/PointCloud2 and PointField (offsets, datatypes, point_step),
    read back with numpy as RViz and Foxglove read it."""
    from sensor_msgs.msg import PointField

    from ros_node.outputs import cloud, header

    xyz = np.arange(12.0).reshape(4, 3)
    damage = np.array([1e-9, 2e-30, 0.0, 5.0])
    msg = cloud(header(3, 4, "world"), xyz, [("strain", np.ones(4) * 1e-3, np.float32),
                                              ("damage", damage, np.float64)])
    assert (msg.height, msg.width, msg.is_bigendian) == (1, 4, False)
    fields = {f.name: f for f in msg.fields}
    assert [f.name for f in msg.fields] == ["x", "y", "z", "strain", "damage"]
    assert fields["damage"].datatype == PointField.FLOAT64
    assert fields["x"].datatype == PointField.FLOAT32 and msg.point_step == 24
    dt = np.dtype({"names": [f.name for f in msg.fields],
                   "formats": ["<f4" if f.datatype == PointField.FLOAT32 else "<f8"
                               for f in msg.fields],
                   "offsets": [f.offset for f in msg.fields], "itemsize": msg.point_step})
    rec = np.frombuffer(bytes(msg.data), dt)
    np.testing.assert_array_equal(rec["z"], xyz[:, 2])
    np.testing.assert_array_equal(rec["damage"], damage)


def test_joint_state_parser_equals_rclpy():
    """Reference: rclpy.serialization.deserialize_message of the same bytes."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from ros_node.bag import serialize_cdr
    from ros_node.inputs import parse_joint_state

    for names, pos, frame in ((["joint_1"], [0.25], ""),
                              (["a", "bb", "ccc"], [1.0, -2.5, 3e300], "base"), ([], [], "x")):
        msg = JointState(name=names, position=pos, velocity=[0.0] * len(pos))
        msg.header.frame_id = frame
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1_797_000_001, 999_999_999
        data = serialize_cdr(msg)
        got = parse_joint_state(data)
        ref = deserialize_message(data, JointState)
        assert (got.sec, got.nanosec) == (ref.header.stamp.sec, ref.header.stamp.nanosec)
        assert got.names == list(ref.name)
        np.testing.assert_array_equal(got.positions, np.array(ref.position))
    assert parse_joint_state(serialize_cdr(JointState())).stamped is False


def _values(status):
    return {kv.key: kv.value for kv in status.values}


def test_solver_status_warns_only_for_news_since_the_last_report():
    """Reference: diagnostic_msgs/DiagnosticStatus levels; WARN if a counter grew since the
    last report."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from ros_node.diagnostics import SOLVER_STATUS, solver_status

    counts = {"rejected_nan": 2, "restarts_gap": 0}
    first = solver_status(counts, None, "non-finite position", {"lag_s": 0.1})
    assert (first.name, first.level) == (SOLVER_STATUS, DiagnosticStatus.WARN)
    assert "rejected_nan 2" in first.message
    assert _values(first) == {"rejected_nan": "2", "restarts_gap": "0",
                              "last_error": "non-finite position", "lag_s": "0.1"}
    assert solver_status(counts, counts, "").level == DiagnosticStatus.OK
    restarted = solver_status({**counts, "restarts_gap": 1}, counts, "gap")
    assert restarted.level == DiagnosticStatus.WARN and "restarts_gap 1" in restarted.message


@pytest.mark.parametrize("left_h, level", [(5000.0, 0), (500.0, 1), (50.0, 2), (0.0, 2)])
def test_fatigue_alarms_follow_the_remaining_life(left_h, level):
    """Reference: the brief: WARN below warn_life_h, ERROR below error_life_h (1000, 100 h)."""
    from ros_node.diagnostics import FATIGUE_STATUS, fatigue_status

    rep = {"method": "goodman", "critical_point": "b", "point_names": ["a", "b"],
           "predicted_life_s": 7200.0 + left_h * 3600, "remaining_life_s": left_h * 3600,
           "damage": {"goodman": np.array([1e-9, 2e-8])}, "operating_time_s": 4.0,
           "idle_time_s": 1.0}
    st = fatigue_status(rep, 1000.0, 100.0)
    assert st.name == FATIGUE_STATUS and st.level == bytes([level])
    v = _values(st)
    assert (v["remaining_life_h"], v["critical_point"], v["damage_b"]) == (
        repr(left_h), "b", "2e-08")
    assert fatigue_status(None).level == bytes([3])  # STALE


def test_lookahead_status_values():
    """Reference: the brief's value names."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from ros_node.diagnostics import lookahead_status

    failed = lookahead_status("failed", None, "unknown joint 'x'")
    assert failed.level == DiagnosticStatus.ERROR and "unknown joint" in failed.message
    res = {"points": ["a", "b"], "method": "none", "critical_point": "a", "cycle_time_s": 4.0,
           "life_repeats": {"a": {"none": 1e5}, "b": {"none": math.inf}}}
    v = _values(lookahead_status("done", res))
    assert (v["life_repeats_a"], v["life_repeats_b"], v["predicted_life_repeats"]) == (
        "100000.0", "inf", "100000.0")


def test_trajectory_samples_from_a_joint_trajectory():
    """Reference: trajectory_msgs/JointTrajectory (time_from_start per point)."""
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from ros_node.messages import trajectory_samples

    msg = JointTrajectory(joint_names=["shoulder"])
    for i in range(3):
        msg.points.append(JointTrajectoryPoint(positions=[0.1 * i], velocities=[0.2],
                                               time_from_start=Duration(sec=i, nanosec=5)))
    t, names, pos, vel = trajectory_samples(msg, {"shoulder": "joint_1"})
    assert names == ["joint_1"]
    np.testing.assert_allclose(t, [5e-9, 1 + 5e-9, 2 + 5e-9])
    np.testing.assert_allclose(pos[:, 0], [0.0, 0.1, 0.2])
    np.testing.assert_allclose(vel[:, 0], 0.2)
    msg.points[1].velocities = []
    assert trajectory_samples(msg)[3] is None
    msg.points[2].positions = [0.0, 1.0]
    with pytest.raises(ValueError, match="point 2 has 2 positions"):
        trajectory_samples(msg)


# ---------------------------------------------------------------------------
# the node in process
# ---------------------------------------------------------------------------


@pytest.fixture
def make_node(ros_isolation):
    """Return ``make(**parameters)``: a CableSimNode in a context of its own."""
    import rclpy
    from rclpy.parameter import Parameter

    from ros_node.node import CableSimNode

    made = []

    def make(**params):
        params.setdefault("scene", str(SCENE))
        params.setdefault("set", OVERRIDES)
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        try:
            node = CableSimNode(context=ctx, parameter_overrides=[
                Parameter(k, value=v) for k, v in params.items()])
        except BaseException:
            rclpy.shutdown(context=ctx)
            raise
        made.append((node, ctx))
        return node

    yield make
    for node, ctx in made:
        node.destroy_node()
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize("params, message", [
    ({"scene": ""}, "parameter 'scene' is required"),
    ({"scene": "nope.toml"}, "nope.toml: no such scene file"),
    ({"scene": str(REPO_ROOT / "scenes" / "cantilever_swing.toml")}, "needs a robot scene"),
    ({"error_life_h": 2000.0}, "'error_life_h' .* must not exceed 'warn_life_h'"),
    ({"save_period": -1.0}, "'save_period' must be > 0"),
    ({"set": ["solver.bogus=1"]}, "unknown key solver.bogus"),
    ({"publish_rate": 0.0}, "'publish_rate' must be > 0"),
    ({"publish_rate": "fast"}, "'publish_rate' must be a number"),
    ({"joint_names": ["shoulder"]}, "is not 'robot_name:scene_name'"),
    ({"joint_names": ["shoulder:elbow"]}, "'elbow', which is not a joint of the scene"),
])
def test_bad_parameters_are_clear_errors(make_node, params, message):
    """Reference: the node's parameter contract (each error names the parameter or key)."""
    from ros_node.node import ConfigError

    with pytest.raises(ConfigError, match=message):
        make_node(**params)


def test_record_into_a_non_empty_directory_is_refused(make_node, tmp_path):
    from ros_node.node import ConfigError

    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "x").write_text("keep me")
    with pytest.raises(ConfigError, match="parameter 'record'"):
        make_node(record=str(tmp_path / "old"))
    assert (tmp_path / "old" / "x").read_text() == "keep me"


def test_missing_scene_exits_2_with_one_line(subprocess_env):
    """Reference: the exit-status contract (2, one line on stderr, no traceback)."""
    proc = subprocess.run([sys.executable, "-m", "ros_node.node"], env=subprocess_env,
                          cwd=REPO_ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "cable-sim-node: error: parameter 'scene' is required: pass --ros-args -p "
        "scene:=path/to/scene.toml"]


def _send(node, t, positions, names=("joint_1",), stamped=True, recv_ns=None):
    from sensor_msgs.msg import JointState

    from ros_node.bag import serialize_cdr

    msg = JointState(name=list(names), position=list(positions))
    if stamped:
        sec, ns = divmod(int(round((T0 + t) * 1e9)), 1_000_000_000)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, ns
    node.enqueue(serialize_cdr(msg), recv_ns if recv_ns is not None
                 else int((100.0 + t) * 1e9))


def _good(node, t):
    _send(node, t, [0.2 * t])


# kind counted, what is sent in the place of the sample at t, the reason logged
# (LiveSimulation's words); the samples around it are good, 10 ms apart
BAD_INPUTS = {
    "nan": ("rejected_nan", lambda n, t: _send(n, t, [math.nan]),
            "non-finite position for joint(s) joint_1"),
    "unknown_joint": ("rejected_unknown_joint", lambda n, t: _send(n, t, [0.0], ["wrist"]),
                      "unknown joint(s) wrist"),
    "missing_joint": ("rejected_missing_joint", lambda n, t: _send(n, t, [], []),
                      "joint(s) missing: joint_1"),
    "time_backwards": ("rejected_time_backwards", lambda n, t: _send(n, t - 0.015, [0.001]),
                       "before the previous one"),
    "position_1e300": ("rejected_position_limit", lambda n, t: _send(n, t, [1e300]),
                       "is outside [-10000, 10000]"),
    "velocity_50rad": ("rejected_velocity_limit", lambda n, t: _send(n, t, [50.0]),
                       "(limit 3) since the last sample"),
    "stamp_back_100s": ("rejected_clock_jump", lambda n, t: _send(n, t - 100.0, [0.004]),
                        "before the previous one"),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_is_survived_explained_and_counted(make_node, capfd, case):
    """Reference: LiveSimulation's rejection kinds and reasons; the node logs the first of
    each kind once, counts every one in /diagnostics and keeps publishing newer states,
    stamped with their samples' stamps; the damage stays finite."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from ros_node.diagnostics import FATIGUE_STATUS, SOLVER_STATUS

    key, bad, reason = BAD_INPUTS[case]
    node = make_node(publish_rate=50.0)
    node.publish_diagnostics()  # baseline report
    for i in range(10):
        if i in (2, 6):  # the second time: counted, not logged
            bad(node, 0.01 * i)
        else:
            _good(node, 0.01 * i)
    assert node.wait_idle(30)
    node.live.flush()
    msgs = node.tick.publish()
    diag = node.publish_diagnostics()
    solver = next(s for s in diag.status if s.name == SOLVER_STATUS)
    values = _values(solver)
    assert values[key] == "2", values
    assert solver.level == DiagnosticStatus.WARN and key in solver.message
    assert sum(int(v) for k, v in values.items() if k.startswith("restarts_")) == 0
    quiet = next(s for s in node.publish_diagnostics().status if s.name == SOLVER_STATUS)
    assert quiet.level == DiagnosticStatus.OK  # nothing new since the last report
    stamp = next(m for m in msgs["markers"].markers if m.ns == "cable").header.stamp
    assert (stamp.sec, stamp.nanosec) == (1, 90_000_000)  # the last sample's, exactly
    assert np.all(np.isfinite(msgs["strain"].data)) and len(msgs["damage"].data) == len(scene_point_names())
    fatigue = next(s for s in diag.status if s.name == FATIGUE_STATUS)
    assert math.isfinite(float(_values(fatigue)["damage"]))
    err = capfd.readouterr().err
    said = [line for line in err.splitlines() if reason in line]
    assert len(said) == 1, err  # logged once, the repeat only counted


def test_gap_and_solver_failure_restart_once_each(make_node, monkeypatch):
    """Reference: the brief: a gap beyond max_gap (confirmed by the next sample) and a
    solver failure restart the cable from its installed state, damage kept."""
    from cable_sim.solvers.errors import SolverError

    node = make_node()
    for i in range(20):
        _good(node, 0.01 * i)
    for i in range(3):  # 2 s later: a gap
        _good(node, 2.2 + 0.01 * i)
    assert node.wait_idle(30)
    from cable_sim.runs.live import simulation

    original, compiled = node.live.sim.stepper.step, simulation.advance
    calls = [0]

    def failing(step):
        def wrapped(*args):
            calls[0] += 1
            if calls[0] == 1:
                raise SolverError("Newton did not converge (injected)")
            return step(*args)
        return wrapped
    # the per-step stepper and the compiled loop (the one this scene uses)
    monkeypatch.setattr(node.live.sim.stepper, "step", failing(original))
    monkeypatch.setattr(simulation, "advance", failing(compiled))
    for i in range(3, 8):
        _good(node, 2.2 + 0.01 * i)
    assert node.wait_idle(30)
    h = node.live.health
    assert h.restarts["gap"] == 1 and h.restarts["solver_failure"] == 1
    assert "Newton did not converge (injected)" in h.last_error
    assert np.all(np.isfinite(node.live.damage()[node.method]))


def test_an_unexpected_error_is_counted_and_the_node_goes_on(make_node, monkeypatch):
    """Reference: the node's contract: a bug in a callback is logged once and counted."""
    node = make_node()
    original = node.tick.feed
    armed = [True]

    def buggy(*args):
        if armed[0]:
            armed[0] = False
            raise RuntimeError("injected bug")
        return original(*args)
    monkeypatch.setattr(node.tick, "feed", buggy)
    for i in range(5):
        _good(node, 0.01 * i)
    assert node.wait_idle(30)
    diag = node.diagnostics_message()
    solver = next(s for s in diag.status if s.name == "cable_sim: solver")
    assert _values(solver)["callback_errors"] == "1"
    assert node.live.health.accepted >= 1  # the samples after it were fed


def test_services_save_and_reset_the_damage(make_node, tmp_path):
    """Reference: std_srvs/Trigger semantics; the state file holds what the node holds."""
    import json

    from std_srvs.srv import Trigger

    from ros_node.services import on_reset_damage, on_save_state

    state = tmp_path / "state" / "cable.json"
    node = make_node(state_file=str(state))
    for i in range(100):
        _good(node, 0.01 * i)
    assert node.wait_idle(30)
    res = on_save_state(node, Trigger.Request(), Trigger.Response())
    assert res.success, res.message
    data = json.loads(state.read_text())
    assert data["operating_time_s"] == pytest.approx(node.live.operating_time())
    assert data["points"] == scene_point_names()
    res = on_reset_damage(node, Trigger.Request(), Trigger.Response())
    assert res.success
    assert json.loads(state.read_text())["operating_time_s"] == 0.0
    assert np.all(node.live.damage()[node.method] == 0)


def test_a_state_file_of_another_cable_is_a_clear_error(make_node, tmp_path):
    from ros_node.node import ConfigError

    state = tmp_path / "cable.json"
    node = make_node(state_file=str(state))
    node.destroy_node()  # saves on shutdown
    assert state.exists()
    with pytest.raises(ConfigError, match="parameter 'state_file'.*another cable"):
        make_node(state_file=str(state), set=OVERRIDES + ["cable.youngs_modulus=5e8"])


def test_outputs_and_diagnostics_reach_a_subscriber(make_node, ros_node, spin_until):
    """Reference: the topic contract (names, types, stamps, latching) and the joint_states
    path: stamped samples timed by their header, copied into the outputs' stamps; an
    unstamped sample among them falls in line (the stamp rule)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import JointState, PointCloud2
    from std_msgs.msg import Float64MultiArray, String
    from visualization_msgs.msg import MarkerArray

    from ros_node.messages import point_names
    from ros_node.qos import LATCHED_QOS

    node = make_node(publish_rate=50.0)
    got = {"strain": [], "markers": [], "points": [], "diag": [], "scene": [], "names": []}
    qos = QoSProfile(depth=100)
    ros_node.create_subscription(Float64MultiArray, "/cable/strain", got["strain"].append, qos)
    ros_node.create_subscription(MarkerArray, "/cable/markers", got["markers"].append, qos)
    ros_node.create_subscription(PointCloud2, "/cable/points", got["points"].append, qos)
    ros_node.create_subscription(DiagnosticArray, "/diagnostics", got["diag"].append, qos)
    pub = ros_node.create_publisher(JointState, "/joint_states", qos_profile_sensor_data)
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    spin_node = threading.Event()

    def spin():
        while not spin_node.is_set():
            executor.spin_once(timeout_sec=0.02)

    th = threading.Thread(target=spin, daemon=True)
    th.start()
    try:
        assert spin_until(lambda: pub.get_subscription_count() > 0, 20)
        # latched: a subscriber that comes after the publication still gets them
        ros_node.create_subscription(String, "/cable/scene", got["scene"].append, LATCHED_QOS)
        ros_node.create_subscription(String, "/cable/point_names", got["names"].append,
                                     LATCHED_QOS)
        spin_until(lambda: False, 0.3)
        for i in range(8):
            msg = JointState(name=["joint_1"], position=[0.002 * i])
            if i != 5:
                msg.header.stamp.sec, msg.header.stamp.nanosec = 1, 10_000_000 * i
            pub.publish(msg)
            spin_until(lambda: False, 0.01)

        def stamps():
            return {(m.header.stamp.sec, m.header.stamp.nanosec) for a in got["markers"]
                    for m in a.markers if m.ns == "cable"}
        assert spin_until(lambda: (1, 70_000_000) in stamps(), 30), stamps()
        assert spin_until(lambda: got["diag"] and got["scene"] and got["names"], 10)
    finally:
        spin_node.set()
        th.join(5)
        executor.shutdown()
    assert all(s[0] == 1 for s in stamps())  # the unstamped sample fell in line
    assert point_names(got["strain"][-1]) == scene_point_names()
    assert got["names"][-1].data == ",".join(scene_point_names())
    assert "[[links]]" in got["scene"][-1].data
    assert got["points"][-1].width == len(scene_point_names()) and got["points"][-1].header.frame_id == "world"
    names = {s.name for s in got["diag"][-1].status}
    assert names == {"cable_sim: fatigue", "cable_sim: solver", "cable_sim: planned trajectory"}
    h = node.live.health
    assert h.restart_count == 0 and sum(h.rejected.values()) == 0


def _trajectory_msg(names, t, positions):
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    msg = JointTrajectory(joint_names=names)
    for ti, p in zip(t, positions):
        sec, ns = divmod(int(round(ti * 1e9)), 1_000_000_000)
        msg.points.append(JointTrajectoryPoint(positions=list(p),
                                               time_from_start=Duration(sec=sec, nanosec=ns)))
    return msg


def test_lookahead_life_equals_run_job_and_bad_trajectories_are_reported(make_node):
    """Reference: cable_sim.runs.job.run_job on the same samples (life in repeats, first method)."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from cable_sim.runs.job import run_job
    from cable_sim.scene import load_scene
    from ros_node.diagnostics import LOOKAHEAD_STATUS
    from ros_node.messages import point_names

    node = make_node(joint_names=["shoulder:joint_1"])
    t, pos = [0.0, 0.3, 0.6], [[0.0], [0.1], [0.0]]
    out = node.run_lookahead(_trajectory_msg(["shoulder"], t, pos))
    ref = run_job(load_scene(SCENE, OVERRIDES + ["solver.error_estimate=none"]),
                  trajectory_samples=(np.array(t), ["joint_1"], np.array(pos), None))
    assert point_names(out) == scene_point_names()
    expected = [ref.summary["life_repeats"][p]["goodman"] for p in scene_point_names()]
    # the same samples up to the message's integer nanoseconds, run in the node's worker
    # process: equal to rounding (1e-9 relative on the lives of 1e35 repeats, where the
    # damage is round-off)
    np.testing.assert_allclose(out.data, expected, rtol=1e-6)
    status = next(s for s in node.diagnostics_message().status if s.name == LOOKAHEAD_STATUS)
    assert _values(status)["critical_point"] == ref.summary["critical_point"]

    assert node.run_lookahead(_trajectory_msg(["wrist"], t, pos)) is None
    status = next(s for s in node.diagnostics_message().status if s.name == LOOKAHEAD_STATUS)
    assert status.level == DiagnosticStatus.ERROR and "wrist" in status.message


def test_lookahead_runs_one_at_a_time_newest_wins(make_node):
    """Reference: the brief: one job at a time, a newer trajectory replaces a waiting one."""
    from ros_node.bag import serialize_cdr

    node = make_node()
    started, release, ran = threading.Event(), threading.Event(), []

    def fake(msg):
        ran.append(msg.points[-1].positions[0])
        started.set()
        release.wait(10)

    node.run_lookahead = fake
    t = [0.0, 1.0]
    node._on_trajectory(serialize_cdr(_trajectory_msg(["joint_1"], t, [[0.0], [0.1]])))
    assert started.wait(10)
    for q in (0.2, 0.3, 0.4):  # arrive while the first job runs
        node._on_trajectory(serialize_cdr(_trajectory_msg(["joint_1"], t, [[0.0], [q]])))
    release.set()
    deadline = time.monotonic() + 10
    while len(ran) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.1)
    assert ran == pytest.approx([0.1, 0.4])


def test_bag_from_csv_tool(tmp_path, capsys):
    """Reference: the CSV written; read back with ros_node.bag.read_joint_samples."""
    from ros_node.bag import list_topics, read_joint_samples, read_messages
    from ros_node.tools import main

    csv = tmp_path / "m.csv"
    csv.write_text("t,joint_1\n0.0,0.0\n0.5,0.1\n1.0,0.3\n")
    assert main([str(csv), str(tmp_path / "bag")]) == 0
    s = read_joint_samples(tmp_path / "bag", "/joint_states")
    np.testing.assert_allclose(s.t, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(s.positions[:, 0], [0.0, 0.1, 0.3])
    first = next(iter(list_topics(tmp_path / "bag").values()))
    assert first.message_count == 3
    # the CSV starts at t = 0, an unset stamp in ROS: the stamps start at 1 s
    _, _, _, msg = next(read_messages(tmp_path / "bag"))
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1, 0)
    assert main([str(tmp_path / "nope.csv"), str(tmp_path / "bag2")]) == 2
    assert "no such trajectory CSV file" in capsys.readouterr().err


URDF = """<robot name="paper_arm">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0.3 0 0"/><mass value="10"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.2" velocity="3.0" effort="300"/>
  </joint>
</robot>"""


def test_robot_description_parameter_gives_the_robot_and_its_limits(make_node, tmp_path):
    """Reference: the URDF's <limit>: a sample beyond upper = 1.2 rad is rejected; the
    robot_state_publisher convention (the URDF text as a parameter)."""
    import re

    text = SCENE.read_text()
    text = re.sub(r"\[\[links\]\].*?(?=\n\[(?!\[links))", "", text, flags=re.S)
    scene = tmp_path / "urdf_scene.toml"
    scene.write_text(text)
    node = make_node(scene=str(scene), robot_description=URDF)
    assert node.live.limits.upper[0] == 1.2 and node.live.limits.velocity[0] == 3.0
    for i in range(5):
        _good(node, 0.01 * i)
    _send(node, 0.05, [1.5])
    assert node.wait_idle(30)
    assert node.live.health.rejected["position_limit"] == 1


def test_robot_description_with_inline_links_is_a_clear_error(make_node):
    from ros_node.node import ConfigError

    with pytest.raises(ConfigError, match="robot_description.*inline"):
        make_node(robot_description=URDF)


def test_launch_file_starts_the_node_with_the_shipped_parameters():
    """Reference: launch_ros.actions.Node's arguments (package, executable, parameters); the
    files the launch file names are shipped (setup.py installs them)."""
    import ast

    launch = REPO_ROOT / "launch" / "cable_sim.launch.py"
    tree = ast.parse(launch.read_text())
    calls = {n.func.id: n for n in ast.walk(tree) if isinstance(n, ast.Call)
             and isinstance(n.func, ast.Name)}
    kw = {k.arg: k.value for k in calls["Node"].keywords}
    assert (kw["package"].value, kw["executable"].value, kw["name"].value) == (
        "cable_sim", "cable-sim-node", "cable_sim")
    assert (REPO_ROOT / "config" / "cable_sim.yaml").is_file()
    assert (REPO_ROOT / "resource" / "cable_sim").is_file()
    setup = (REPO_ROOT / "setup.py").read_text()
    assert "launch/*.launch.py" in setup and "config/*.yaml" in setup
    pyproject = (REPO_ROOT / "pyproject.toml").read_text()
    assert 'cable-sim-node = "ros_node.node:main"' in pyproject
    try:
        import launch_ros  # noqa: F401
    except ImportError:
        return  # the PyPI wheels carry no launch packages; a colcon workspace has them
    ns = {}
    exec(compile(launch.read_text(), str(launch), "exec"), ns)  # noqa: S102
    assert ns["generate_launch_description"]() is not None
