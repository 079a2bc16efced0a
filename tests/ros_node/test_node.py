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
T0 = 1.0


def scene_point_names():
    """The paper scene's points of interest (its Table 3 points, then the default ones)."""
    from cable_sim.runs.life import scene_points
    from cable_sim.scene import load_scene
    return [p.name for p in scene_points(load_scene(REPO_ROOT / "scenes" / "paper_robot.toml"))]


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


def test_cable_markers_line_strip_and_spheres():
    """Reference: visualization_msgs/Marker.msg (LINE_STRIP uses scale.x as width, one colour
    per point; SPHERE_LIST scale is the diameter)."""
    from visualization_msgs.msg import Marker

    from ros_node.messages import cable_markers, time_msg

    shape = np.column_stack([np.linspace(0, 0.3, 25), np.zeros(25), np.full(25, 0.55)])
    strain = np.linspace(-1e-3, 1e-3, 25)
    msg = cable_markers(time_msg(5.25), shape, strain, shape[[0, 12]], [1e-3, -1e-3],
                        1e-3, 0.02)
    line, poi = msg.markers
    assert (line.ns, line.id, line.type, line.action) == ("cable", 0, Marker.LINE_STRIP,
                                                          Marker.ADD)
    assert line.header.frame_id == "world"
    assert (line.header.stamp.sec, line.header.stamp.nanosec) == (5, 250_000_000)
    assert len(line.points) == len(line.colors) == 25
    assert [line.points[24].x, line.points[24].z] == pytest.approx([0.3, 0.55])
    assert (line.colors[0].b, line.colors[0].r) == (1.0, 0.0)  # compressed end: blue
    assert (line.colors[24].r, line.colors[24].b) == (1.0, 0.0)  # stretched end: red
    assert line.scale.x == pytest.approx(0.02) and line.pose.orientation.w == 1.0
    assert (poi.ns, poi.type, len(poi.points), len(poi.colors)) == ("poi", Marker.SPHERE_LIST,
                                                                     2, 2)
    assert poi.scale.x == poi.scale.y == poi.scale.z > 0
    assert len(cable_markers(time_msg(0.0), shape, strain, None, None, 1.0, 0.02).markers) == 1
    with pytest.raises(ValueError):
        cable_markers(time_msg(0.0), shape, strain[:3], None, None, 1.0, 0.02)


def _values(status):
    return {kv.key: kv.value for kv in status.values}


def test_solver_status_warns_only_for_news_since_the_last_report():
    """Reference: diagnostic_msgs/DiagnosticStatus levels; the brief: WARN if anything was
    rejected or restarted since the last report."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from ros_node.messages import SOLVER_STATUS, solver_status

    rej = {"nan": 2, "gap": 0}
    first = solver_status(rej, 0, 100, 0.9, "non-finite position", None, {"lag_s": 0.1})
    assert (first.name, first.level) == (SOLVER_STATUS, DiagnosticStatus.WARN)
    assert "nan 2" in first.message
    assert _values(first) == {"realtime_factor": "0.9", "steps": "100", "restarts": "0",
                              "rejected_nan": "2", "rejected_gap": "0",
                              "last_error": "non-finite position", "lag_s": "0.1"}
    same = solver_status(rej, 0, 200, 0.9, "non-finite position", (rej, 0))
    assert same.level == DiagnosticStatus.OK
    restarted = solver_status(rej, 1, 300, 0.9, "gap", (rej, 0))
    assert restarted.level == DiagnosticStatus.WARN and "restarts 1" in restarted.message


def test_fatigue_and_lookahead_status_values():
    """Reference: the brief's value names; life in hours = seconds / 3600."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from ros_node.messages import FATIGUE_STATUS, fatigue_status, lookahead_status

    assert fatigue_status(None).level == DiagnosticStatus.STALE
    rep = {"method": "goodman", "critical_point": "b", "point_names": ["a", "b"],
           "predicted_life_s": 7200.0, "damage": {"goodman": np.array([1e-9, 2e-8])},
           "operating_time_s": 4.0}
    st = fatigue_status(rep)
    assert st.name == FATIGUE_STATUS and st.level == DiagnosticStatus.OK
    v = _values(st)
    assert (v["predicted_life_h"], v["critical_point"], v["method"], v["damage"]) == (
        "2.0", "b", "goodman", "2e-08")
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


def _good(node, t):
    node.enqueue(T0 + t, ["joint_1"], [0.2 * t])


def _bad_nan(node, i):
    node.enqueue(T0 + 0.015 + 0.001 * i, ["joint_1"], [math.nan])


def _bad_unknown(node, i):
    node.enqueue(T0 + 0.015 + 0.001 * i, ["wrist"], [0.0])


def _bad_missing(node, i):
    node.enqueue(T0 + 0.015 + 0.001 * i, [], [])


def _bad_backwards(node, i):
    node.enqueue(T0 + 0.005, ["joint_1"], [0.0])


def _bad_gap(node, i):
    # max_gap 0.5 s: 1.01 s after the last sample, twice
    node.enqueue(T0 + 0.01 + 1.01 * (i + 1), ["joint_1"], [0.0])


def _raise_once(node, attr_owner, name, exc):
    original = getattr(attr_owner, name)
    armed = [True]

    def wrapper(*args, **kwargs):
        if armed[0]:
            armed[0] = False
            raise exc
        return original(*args, **kwargs)

    setattr(attr_owner, name, wrapper)


def _bad_solver(node, i):
    from cable_sim.solvers.errors import SolverError

    _raise_once(node, node.live.sim.stepper, "step",
                SolverError("Newton did not converge (injected)"))
    node.enqueue(T0 + 0.015 + 0.001 * i, ["joint_1"], [0.003])


def _bad_unexpected(node, i):
    _raise_once(node, node.live, "feed", RuntimeError("injected bug"))
    node.enqueue(T0 + 0.015 + 0.001 * i, ["joint_1"], [0.003])


# kind counted, the reason logged (LiveSimulation's own words), whether the cable restarts
BAD_INPUTS = {
    "nan": (_bad_nan, "nan", "non-finite position for joint(s) joint_1", False),
    "unknown_joint": (_bad_unknown, "unknown_joint", "unknown joint(s) wrist", False),
    "missing_joint": (_bad_missing, "missing_joint", "joint(s) missing: joint_1", False),
    "time_backwards": (_bad_backwards, "time_backwards", "is not after the last one", False),
    "gap": (_bad_gap, "gap", "gap of 1.01 s in the joint samples", True),
    "solver_failure": (_bad_solver, "solver_failure", "solver failure: Newton did not "
                       "converge (injected)", True),
    "unexpected": (_bad_unexpected, "solver_failure", "unexpected RuntimeError: injected bug",
                   False),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_is_survived_explained_and_counted(make_node, capfd, case):
    """Reference: LiveSimulation's rejection kinds and reasons; the node logs the first of
    each kind once, counts every one in /diagnostics and keeps publishing newer states."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from ros_node.messages import SOLVER_STATUS

    bad, kind, reason, restarts = BAD_INPUTS[case]
    node = make_node(publish_rate=50.0)
    node.publish_diagnostics()  # baseline report
    _good(node, 0.0)
    _good(node, 0.01)
    assert node.wait_idle(30)
    for i in range(2):
        bad(node, i)
        assert node.wait_idle(30)
    t_last = 2.5 if case == "gap" else 0.05
    _good(node, t_last)
    assert node.wait_idle(30)

    diag = node.publish_diagnostics()
    solver = next(s for s in diag.status if s.name == SOLVER_STATUS)
    values = _values(solver)
    assert values[f"rejected_{kind}"] == "2", values
    assert solver.level == DiagnosticStatus.WARN and kind in solver.message
    assert int(values["restarts"]) == (2 if restarts else 0)
    quiet = next(s for s in node.publish_diagnostics().status if s.name == SOLVER_STATUS)
    assert quiet.level == DiagnosticStatus.OK  # nothing new since the last report

    msgs = node.publish_outputs()  # still publishing, the newest state
    stamp = msgs["markers"].markers[0].header.stamp
    assert stamp.sec + stamp.nanosec * 1e-9 == pytest.approx(T0 + t_last, abs=1e-9)
    assert np.all(np.isfinite(msgs["strain"].data)) and len(msgs["damage"].data) == len(scene_point_names())

    err = capfd.readouterr().err
    said = [line for line in err.splitlines() if reason in line]
    assert len(said) == 1, err  # logged once, the repeat only counted


def test_outputs_and_diagnostics_reach_a_subscriber(make_node, ros_node, spin_until):
    """Reference: the topic contract (names, types, labels) and the joint_states path:
    stamped samples timed by their header, a zero stamp by the node's clock."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from visualization_msgs.msg import MarkerArray

    from ros_node.messages import point_names

    node = make_node(publish_rate=50.0)
    got = {"strain": [], "damage_rate": [], "markers": [], "diag": []}
    qos = QoSProfile(depth=100)
    ros_node.create_subscription(Float64MultiArray, "/cable/strain", got["strain"].append, qos)
    ros_node.create_subscription(Float64MultiArray, "/cable/damage_rate",
                                 got["damage_rate"].append, qos)
    ros_node.create_subscription(MarkerArray, "/cable/markers", got["markers"].append, qos)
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
        spin_until(lambda: False, 0.3)
        for i in range(5):
            msg = JointState(name=["joint_1"], position=[0.002 * i])
            msg.header.stamp.sec, msg.header.stamp.nanosec = 1, 10_000_000 * i
            pub.publish(msg)
            spin_until(lambda: False, 0.01)

        def stamp_of(m):
            s = m.markers[0].header.stamp
            return s.sec + s.nanosec * 1e-9

        assert spin_until(lambda: got["markers"] and stamp_of(got["markers"][-1])
                          == pytest.approx(1.04, abs=1e-9), 30)
        assert spin_until(lambda: got["diag"], 5)
        # an unstamped sample: the node's clock (now, far after 1.04 s): a gap
        pub.publish(JointState(name=["joint_1"], position=[0.0]))
        now = time.time()
        assert spin_until(lambda: stamp_of(got["markers"][-1]) > 1.5, 30)
        assert stamp_of(got["markers"][-1]) == pytest.approx(now, abs=2.0)
    finally:
        spin_node.set()
        th.join(5)
        executor.shutdown()
    assert point_names(got["strain"][-1]) == scene_point_names()
    assert len(got["damage_rate"][-1].data) == len(scene_point_names())
    names = {s.name for s in got["diag"][-1].status}
    assert names == {"cable_sim: fatigue", "cable_sim: solver", "cable_sim: planned trajectory"}
    assert node.live.health.rejected["gap"] == 1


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
    from ros_node.messages import LOOKAHEAD_STATUS, point_names

    node = make_node(joint_names=["shoulder:joint_1"])
    t, pos = [0.0, 0.3, 0.6], [[0.0], [0.1], [0.0]]
    out = node.run_lookahead(_trajectory_msg(["shoulder"], t, pos))
    ref = run_job(load_scene(SCENE, OVERRIDES + ["solver.error_estimate=none"]),
                  trajectory_samples=(np.array(t), ["joint_1"], np.array(pos), None))
    assert point_names(out) == scene_point_names()
    expected = [ref.summary["life_repeats"][p]["goodman"] for p in scene_point_names()]
    # the same samples up to the message's integer nanoseconds: equal to rounding
    np.testing.assert_allclose(out.data, expected, rtol=1e-9)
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
