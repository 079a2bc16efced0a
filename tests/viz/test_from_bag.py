"""Tests of the Rerun conversion of bags recorded by the ROS node.

References: bags written here with the project's own writer (``ros_node.bag.BagWriter``),
holding node-like messages as ``viz/from_bag.py``'s contract says (robot markers, output
ticks that share a log time, stale repeats after the input stops, wall-clock diagnostics),
read back with Rerun's recording reader (``tests/viz/recording.py``) and compared with the
messages written; ``rerun rrd verify`` checks the file.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.viz.helpers import REPO, write_stl
from tests.viz.recording import NS, Recording, rotate, unpack_rgba
from viz.cli import detect_source, main_view
from viz.convert import convert_bag

pytest.importorskip("visualization_msgs.msg", reason="ROS 2 message packages are not installed")

RERUN_CLI = Path(sys.executable).with_name("rerun")
WALL_NS = 1_797_000_000 * NS  # the recorder's (and the node's) wall clock
POINTS = ["elem1_top", "elem1_bottom", "elem2_top", "elem2_bottom"]
SAMPLES = 60  # joint samples, 100 Hz, stamped from 1 s
EVERY = 5  # an output tick every 5th sample
STALE = 3  # repeats of the last state after the input stops


def _time(ns: int):
    from builtin_interfaces.msg import Time

    return Time(sec=ns // NS, nanosec=ns % NS)


def centre_line(i: int) -> np.ndarray:
    x = np.linspace(0.0, 0.3, 17)
    return np.c_[x - 0.05, 0.0 * x, 0.5 - 0.1 * np.sin(0.01 * i) * x]


def write_contract_bag(path: Path, mesh: Path, robot: bool = True, poi_text: bool = True) -> dict:
    """A bag as the node records it under viz/from_bag.py's contract."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import Point
    from sensor_msgs.msg import JointState
    from std_msgs.msg import ColorRGBA, Float64MultiArray, MultiArrayDimension
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    from visualization_msgs.msg import Marker, MarkerArray

    from ros_node.bag import BagWriter

    topics = {
        "/robot1/joint_states": "sensor_msgs/msg/JointState",
        "/robot1/cable/markers": "visualization_msgs/msg/MarkerArray",
        "/robot1/cable/strain": "std_msgs/msg/Float64MultiArray",
        "/robot1/cable/damage": "std_msgs/msg/Float64MultiArray",
        "/robot1/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
        "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
        "/chatter": "std_msgs/msg/String",
    }
    dims = [MultiArrayDimension(label=",".join(POINTS), size=len(POINTS), stride=len(POINTS))]
    out = {"ticks": [], "joint": [], "diag": []}

    def marker(ns, mid, mtype, stamp, text=""):
        m = Marker(ns=ns, id=mid, type=mtype, action=Marker.ADD, text=text)
        m.header.stamp = _time(stamp)
        m.header.frame_id = "world"
        m.pose.orientation.w = 1.0
        return m

    with BagWriter(path) as bag:
        for name, type_name in topics.items():
            bag.add_topic(name, type_name)
        for i in range(SAMPLES):
            stamp = NS + i * 10_000_000
            log = WALL_NS + stamp + 2_000_000
            js = JointState(name=["joint_1"], position=[0.01 * i])
            js.header.stamp = _time(stamp)
            bag.write("/robot1/joint_states", js, log)
            out["joint"].append((stamp, log))
        ticks = [(i, NS + i * 10_000_000) for i in range(0, SAMPLES, EVERY)]
        ticks += [ticks[-1]] * STALE  # the node repeats its last state after the input stops
        for k, (i, stamp) in enumerate(ticks):
            log = WALL_NS + NS + i * 10_000_000 + 300_000_000 + 40_000_000 * k  # the node's lag grows
            pts = centre_line(i)
            cable = marker("cable", 0, Marker.LINE_STRIP, stamp)
            cable.scale.x = 0.0226
            cable.points = [Point(x=p[0], y=p[1], z=p[2]) for p in pts]
            cable.colors = [ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)] * len(pts)
            poi = marker("poi", 0, Marker.SPHERE_LIST, stamp, ",".join(POINTS) if poi_text else "")
            poi_xyz = pts[[0, 0, 8, 8]] + np.array([[0, 0, 0.01], [0, 0, -0.01], [0, 0, 0.01], [0, 0, -0.01]])
            poi.points = [Point(x=p[0], y=p[1], z=p[2]) for p in poi_xyz]
            markers = [cable, poi]
            if robot:
                base = marker("robot", 1, Marker.CUBE, stamp, "base")
                base.pose.position.z = 0.25
                base.scale.x, base.scale.y, base.scale.z = 0.1, 0.1, 0.5
                base.color = ColorRGBA(r=0.6, g=0.6, b=0.6, a=1.0)
                arm = marker("robot", 2, Marker.CYLINDER, stamp, "arm")
                angle = 0.01 * i
                arm.pose.orientation.w, arm.pose.orientation.y = np.cos((np.pi / 2 + angle) / 2), np.sin(
                    (np.pi / 2 + angle) / 2)
                arm.pose.position.x, arm.pose.position.z = 0.3, 0.5
                arm.scale.x, arm.scale.y, arm.scale.z = 0.06, 0.06, 0.6
                tool = marker("robot", 3, Marker.MESH_RESOURCE, stamp, "arm")
                tool.mesh_resource = f"file://{mesh}"
                tool.pose.position.x = 0.6
                tool.scale.x = tool.scale.y = tool.scale.z = 0.5
                lost = marker("robot", 4, Marker.MESH_RESOURCE, stamp, "arm")
                lost.mesh_resource = "file:///nonexistent/part.stl"
                bones = marker("robot", 5, Marker.LINE_LIST, stamp)
                bones.points = [Point(), Point(z=0.5), Point(z=0.5), Point(x=0.6, z=0.5)]
                bones.scale.x = 0.02
                markers += [base, arm, tool, lost, bones]
            bag.write("/robot1/cable/markers", MarkerArray(markers=markers), log)
            strain = Float64MultiArray(data=[1e-3 * np.sin(0.1 * i + j) for j in range(len(POINTS))])
            strain.layout.dim = dims
            bag.write("/robot1/cable/strain", strain, log)
            damage = Float64MultiArray(data=[1e-7 * i, 2e-9 * i, 3e-11 * i, 1e-12 * i])
            damage.layout.dim = dims
            bag.write("/robot1/cable/damage", damage, log)
            out["ticks"].append({"stamp": stamp, "log": log, "centre": pts, "strain": list(strain.data),
                                 "damage": list(damage.data), "i": i, "stale": k >= len(ticks) - STALE})
        traj = JointTrajectory(joint_names=["joint_1"], points=[
            JointTrajectoryPoint(positions=[0.1 * k], time_from_start=_duration(k)) for k in range(3)])
        traj_log = WALL_NS + NS + 205_000_000
        bag.write("/robot1/joint_trajectory", traj, traj_log)  # stamp 0: starts on receipt
        out["traj_log"] = traj_log
        for d, log in enumerate((WALL_NS + 500_000_000, WALL_NS + NS + 700_000_000, WALL_NS + 3 * NS)):
            fatigue = DiagnosticStatus(level=DiagnosticStatus.OK, name="cable_sim: fatigue", message="ok",
                                       values=[KeyValue(key="critical_point", value="elem1_top"),
                                               KeyValue(key="predicted_life_h", value="7427.58"),
                                               KeyValue(key="method", value="goodman")])
            diag = DiagnosticArray(status=[fatigue])
            diag.header.stamp = _time(log + 1000)  # the node's wall clock
            bag.write("/diagnostics", diag, log)
            out["diag"].append(log)
        bag.write("/chatter", b"\x00\x01\x00\x00\x03\x00\x00\x00hi\x00", WALL_NS)
    return out


def _duration(k: int):
    from builtin_interfaces.msg import Duration

    return Duration(sec=k, nanosec=0)


@pytest.fixture(scope="module")
def bag_rrd(tmp_path_factory):
    root = tmp_path_factory.mktemp("bag")
    mesh = root / "tool.stl"
    write_stl(mesh)
    expected = write_contract_bag(root / "bag1", mesh)
    rrd = root / "bag.rrd"
    result = convert_bag(root / "bag1", rrd)
    return root / "bag1", rrd, result, expected, Recording(rrd)


def kept(expected: dict) -> list[dict]:
    return [t for t in expected["ticks"] if not t["stale"]]


def test_bag_recording_name_and_verify(bag_rrd):
    """Reference: the bag folder's name, not "bag bag"; ``rerun rrd verify``."""
    _, rrd, result, _, rec = bag_rrd
    assert rec.name == result.name == "bag1"
    done = subprocess.run([str(RERUN_CLI), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr


def test_bag_timeline_is_the_input_stamps_without_stale_repeats(bag_rrd):
    """Reference: the marker stamps written, from the first joint stamp; the stale ticks left out."""
    _, _, result, expected, rec = bag_rrd
    ticks = kept(expected)
    t = rec.times("/world/cable", "Capsules3D:translations")
    np.testing.assert_array_equal(np.round(t * NS).astype(np.int64), [x["stamp"] - NS for x in ticks])
    assert result.frames == len(ticks) and any(f"{STALE} output tick(s) whose stamp did not advance" in n
                                               for n in result.notes)
    logs = rec.times("/world/cable", "Capsules3D:translations", timeline="log_time")
    np.testing.assert_array_equal(logs, [x["log"] for x in ticks])
    joints_t = rec.times("/plots/joints/joint_1", "Scalars:scalars")
    np.testing.assert_allclose(joints_t, [(s - NS) / NS for s, _ in expected["joint"]], atol=1e-9)


def test_plot_cursor_and_3d_view_show_the_same_instant(bag_rrd):
    """Reference: at every step the strain sample's stamp equals the marker's (same log time in the bag)."""
    _, _, _, expected, rec = bag_rrd
    ticks = kept(expected)
    cable_t = rec.rows("/world/cable", "Capsules3D:translations", static=False)
    for name in POINTS:
        for group in ("strain", "damage"):
            rows = rec.rows(f"/plots/{group}/{name}", "Scalars:scalars", static=False)
            assert [r[0] for r in rows] == [r[0] for r in cable_t], (group, name)
            logs = rec.times(f"/plots/{group}/{name}", "Scalars:scalars", timeline="log_time")
            np.testing.assert_array_equal(logs, [x["log"] for x in ticks])
    _, strain = rec.series("/plots/strain/elem2_top")
    exponent = np.floor(np.log10(max(abs(v) for x in ticks for v in x["strain"])))  # shown in 1e<exponent>
    np.testing.assert_allclose(strain * 10.0**exponent, [x["strain"][2] for x in ticks], rtol=1e-12)


def test_diagnostics_and_trajectory_on_the_input_clock(bag_rrd):
    """Reference: each status at the output tick logged last before it (0 before any); a stamp-0 plan at the
    newest joint sample logged before it."""
    _, _, _, expected, rec = bag_rrd
    ticks = kept(expected)
    want = []
    for log in expected["diag"]:
        before = [x["stamp"] for x in ticks if x["log"] <= log]
        want.append((before[-1] - NS) / NS if before else 0.0)
    np.testing.assert_allclose(rec.times("/log", "TextLog:text"), want, atol=1e-9)
    np.testing.assert_array_equal(rec.times("/log", "TextLog:text", timeline="log_time"), expected["diag"])
    assert max(want) < 1.0  # not 1.8e9 s
    start = max(s for s, log in expected["joint"] if log <= expected["traj_log"]) - NS
    np.testing.assert_allclose(rec.times("/plots/trajectory/joint_1", "Scalars:scalars"),
                               [start / NS + k for k in range(3)], atol=1e-9)


def test_bag_cable_tube_and_colours_by_damage(bag_rrd):
    """Reference: the LINE_STRIP points, scale.x as diameter, each segment holding its nearest station's damage."""
    _, _, result, expected, rec = bag_rrd
    ticks = kept(expected)
    assert result.color_by == "damage"
    starts = rec.rows("/world/cable", "Capsules3D:translations", static=False)
    quats = rec.rows("/world/cable", "Capsules3D:quaternions", static=False)
    lengths = rec.rows("/world/cable", "Capsules3D:lengths", static=False)
    radii = rec.rows("/world/cable", "Capsules3D:radii", static=False)
    colors = rec.rows("/world/cable", "Capsules3D:colors", static=False)
    vmax = max(max(x["damage"]) for x in ticks)
    for k in (1, len(ticks) - 1):
        c = ticks[k]["centre"]
        np.testing.assert_allclose(starts[k][1], c[:-1], atol=1e-7)
        ends = np.array(starts[k][1]) + np.array(lengths[k][1])[:, None] * rotate(np.array(quats[k][1]), [0, 0, 1])
        np.testing.assert_allclose(ends, c[1:], atol=1e-6)
        assert radii[k][1] == [pytest.approx(0.0113)]
        # stations: vertex 0 (elem1 top and bottom: the larger damage) and vertex 8 (elem2)
        d = ticks[k]["damage"]
        station = np.where(np.arange(16) + 0.5 < 4, max(d[0], d[1]), max(d[2], d[3]))
        u = np.clip((np.log10(station) - np.log10(vmax / 1e6)) / 6, 0, 1)
        from tests.viz.test_convert import rainbow_by_hand

        np.testing.assert_allclose(unpack_rgba(colors[k][1])[:, :3], rainbow_by_hand(u), atol=0.51)


def test_bag_critical_point_and_legend(bag_rrd):
    """Reference: the fatigue status's critical_point, at its poi marker's station; its value on the legend."""
    _, _, _, expected, rec = bag_rrd
    ticks = kept(expected)
    ring = np.array(rec.rows("/world/critical/ring", "LineStrips3D:strips", static=False)[-1][1][0])
    np.testing.assert_allclose(ring[:-1].mean(axis=0), ticks[-1]["centre"][0], atol=1e-6)
    label = rec.rows("/world/critical/label", "Points3D:labels", static=False)[-1][1]
    assert label == ["elem1_top: critical point, predicted life 7.43e+03 h (goodman)"]
    assert len(rec.rows("/legend/critical", "Points2D:positions", static=False)) == len(ticks)
    assert rec.static("/legend/scale", "field") == ["damage"]
    views = rec.views()
    assert views["/world"] == "3D" and views["/plots/strain"] == views["/plots/damage"] == "TimeSeries"
    assert {f"/plots/strain/{n}" for n in POINTS[1:]} <= rec.hidden()
    assert rec.view_names()["/plots/damage"].startswith("Accumulated damage (Miner sum, goodman)")


def test_bag_robot_from_its_markers(bag_rrd):
    """Reference: the robot markers written: poses, box and cylinder sizes, a mesh file, a skeleton."""
    _, _, result, expected, rec = bag_rrd
    ticks = kept(expected)
    base = rec.rows("/world/robot/base/id1", "Transform3D:translation", static=False)
    assert len(base) == len(ticks)
    np.testing.assert_allclose(base[0][1][0], [0, 0, 0.25])
    np.testing.assert_allclose(rec.rows("/world/robot/base/id1/shape", "Boxes3D:half_sizes", static=False)[0][1],
                               [[0.05, 0.05, 0.25]])
    arm = rec.rows("/world/robot/arm/id2", "Transform3D:mat3x3", static=False)
    i = ticks[-1]["i"]
    R = np.reshape(arm[-1][1][0], (3, 3)).T
    angle = np.pi / 2 + 0.01 * i
    np.testing.assert_allclose(R @ [0, 0, 1], [np.sin(angle), 0, np.cos(angle)], atol=1e-6)
    assert rec.rows("/world/robot/arm/id2/shape", "Cylinders3D:radii", static=False)[0][1] == [pytest.approx(0.03)]
    assert rec.rows("/world/robot/arm/id2/shape", "Cylinders3D:lengths", static=False)[0][1] == [pytest.approx(0.6)]
    assert len(rec.rows("/world/robot/arm/id3/shape", "Asset3D:blob", static=False)[0][1][0]) > 100
    bones = rec.rows("/world/robot/id5/shape", "Capsules3D:lengths", static=False)[0][1]
    assert bones == [pytest.approx(0.5), pytest.approx(0.6)]
    assert sum("mesh file(s) not found (first: /nonexistent/part.stl)" in n for n in result.notes) == 1
    color = unpack_rgba(rec.rows("/world/robot/base/id1/shape", "Boxes3D:colors", static=False)[0][1])[0]
    assert tuple(color[:3]) == (153, 153, 153) and color[3] < 255


def test_bag_of_todays_node_without_robot(tmp_path):
    """Reference: a bag without robot markers or poi names: a one-line note, the world axes, names from the arrays."""
    mesh = tmp_path / "m.stl"
    write_stl(mesh)
    write_contract_bag(tmp_path / "today", mesh, robot=False, poi_text=False)
    result = convert_bag(tmp_path / "today", tmp_path / "today.rrd")
    rec = Recording(tmp_path / "today.rrd")
    assert [n for n in result.notes if n.startswith("robot:")] == [
        "robot: the bag has no robot markers (namespace 'robot' on cable/markers); drawn without the robot"]
    assert len(rec.static("/world/base", "Arrows3D:vectors")) == 3
    assert not any(e.startswith("/world/robot") for e in rec.entities())
    assert rec.rows("/world/poi", "Points3D:labels", static=False)[0][1] == POINTS  # the arrays' order
    assert rec.rows("/world/critical/label", "Points3D:labels", static=False)


def test_bag_colour_by_markers_and_a_bare_mcap(bag_rrd, tmp_path):
    """Reference: --color-by markers keeps the node's colours (white here); the bare file converts the same."""
    bag_dir, _, _, expected, _ = bag_rrd
    result = convert_bag(next(bag_dir.glob("*.mcap")), tmp_path / "bare.rrd", color_by="markers")
    rec = Recording(tmp_path / "bare.rrd")
    assert rec.name == "bag1" and result.color_by == "markers"
    colors = rec.rows("/world/cable", "Capsules3D:colors", static=False)
    assert set(map(tuple, unpack_rgba(colors[-1][1])[:, :3])) == {(255, 255, 255)}
    assert "/legend/scale" not in rec.entities()


REAL = Path(__file__).parent / "data" / "node_run2"


def test_a_real_node_recording(tmp_path):
    """Reference: a bag the node recorded here (``cable-sim-node`` fed 2 s of the paper scene's motion at
    100 Hz by ``cable-sim-play``, then left running, data/node_run2): its own joint stamps and positions;
    then the same bag with the contract's robot markers added (tests/viz/node_robot.py)."""
    from ros_node.bag import read_messages

    from tests.viz.node_robot import add_robot_markers

    joints, ticks = {}, 0
    for topic, _, _, msg in read_messages(REAL, ["/joint_states", "/cable/markers"]):
        if topic == "/joint_states":
            joints[msg.header.stamp.sec * NS + msg.header.stamp.nanosec] = msg.position[0]
        else:
            ticks += 1
    first = min(joints)
    result = convert_bag(REAL, tmp_path / "real.rrd")
    rec = Recording(tmp_path / "real.rrd")
    assert rec.name == "node_run2" and result.time_range == [0.0, pytest.approx(2.0)]
    cable = rec.rows("/world/cable", "Capsules3D:translations", static=False)
    stamps = [r[0] + first for r in cable]
    assert set(stamps) <= set(joints)  # every 3-D frame is at one of the joint samples' stamps
    assert stamps == sorted(set(stamps)) and result.frames < ticks  # advancing: the repeats at rest went
    assert any("whose stamp did not advance" in n for n in result.notes)
    strain = rec.rows("/plots/strain/elem1_top", "Scalars:scalars", static=False)
    assert [r[0] for r in strain] == [r[0] for r in cable]  # the plot cursor and the 3-D view: one instant
    assert rec.times("/log", "TextLog:text").max() <= 2.0 + 1e-9  # diagnostics on the input clock, not 1.8e9 s
    assert any(n.startswith("robot: the bag has no robot markers") for n in result.notes)
    # the node as the contract asks: robot markers with every tick
    assert add_robot_markers(REAL, tmp_path / "with_robot", REPO / "scenes" / "paper_robot.toml") == ticks
    result = convert_bag(tmp_path / "with_robot", tmp_path / "robot.rrd")
    rec = Recording(tmp_path / "robot.rrd")
    assert not any(n.startswith("robot:") for n in result.notes)
    arm = rec.rows("/world/robot/arm/id1", "Transform3D:mat3x3", static=False)
    assert len(arm) == result.frames
    for t, mat in arm[:: max(1, len(arm) // 5)]:
        q = joints[t + first]  # the arm turns about y by joint_1: its x axis goes to (cos q, 0, -sin q)
        np.testing.assert_allclose(np.reshape(mat[0], (3, 3)).T[:, 0], [np.cos(q), 0, -np.sin(q)], atol=1e-6)
    assert rec.rows("/world/robot/arm/id1/shape", "Capsules3D:lengths", static=False)[0][1] == [pytest.approx(0.6)]


def test_bag_cut_short_keeps_its_finished_chunks(tmp_path):
    """Reference: a recorder that died: the file has no footer and ends inside a record."""
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    from ros_node.bag import BagWriter

    with BagWriter(tmp_path / "b", chunk_size=256, compression="none") as bag:
        bag.add_topic("/cable/strain", "std_msgs/msg/Float64MultiArray")
        for i in range(40):
            msg = Float64MultiArray(data=[float(i)] * 8)
            msg.layout.dim = [MultiArrayDimension(label=",".join(f"p{j}" for j in range(8)))]
            bag.write("/cable/strain", msg, (i + 1) * NS)
    file = next((tmp_path / "b").glob("*.mcap"))
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
    with pytest.warns(UserWarning, match="ends early"):
        convert_bag(cut, tmp_path / "cut.rrd")
    t, values = Recording(tmp_path / "cut.rrd").series("/plots/strain/p3")
    assert 5 < len(values) < 40
    np.testing.assert_array_equal(values, np.arange(len(values)))
    np.testing.assert_allclose(t, np.arange(len(values)), atol=1e-9)  # no markers, no joints: log time


def test_bag_without_node_topics_is_an_error(tmp_path):
    """Reference: the node's topic contract; the message lists what the bag holds."""
    from std_msgs.msg import String

    from ros_node.bag import BagWriter

    with BagWriter(tmp_path / "b") as bag:
        bag.add_topic("/chatter", "std_msgs/msg/String")
        bag.write("/chatter", String(data="hi"), 1)
    with pytest.raises(ValueError, match=r"topics present: /chatter \(std_msgs/msg/String\)"):
        convert_bag(tmp_path / "b", tmp_path / "b.rrd")


def test_view_cli_on_a_bag(bag_rrd, tmp_path, capsys):
    """Reference: the conversion of the same bag through the API."""
    bag_dir, _, _, expected, _ = bag_rrd
    shutil.copytree(bag_dir, tmp_path / "bag1")
    assert detect_source(tmp_path / "bag1") == "bag"
    assert main_view([str(tmp_path / "bag1")]) == 0
    assert (tmp_path / "bag1.rrd").is_file()
    out = capsys.readouterr().out
    assert f"(bag 'bag1': {len(kept(expected))} frames" in out and "note: time:" in out
