"""The simulation side of the replay: ``frames.npz`` version 2 and URDF visuals.

References: the run's own history (``history.csv`` columns, from the job's PointRecorder at
every output step), the robot's forward kinematics (``Robot.forward``, tested against a
chain composed by hand in tests/core), the reaction recorder's peaks, the URDF text
written here, and the URDF convention ``R = Rz(yaw) Ry(pitch) Rx(roll)`` as
``cable_sim.robot.rpy_matrix`` implements it.
"""

from __future__ import annotations

import numpy as np
import pytest

from cable_sim.mechanics.robot import rpy_matrix
from cable_sim.mechanics.visuals import read_visuals, resolve_mesh, rpy_transform

from tests.viz.helpers import DATA, write_stl, write_urdf_scene


@pytest.fixture(scope="module")
def frames(urdf_run):
    _, job, out = urdf_run
    with np.load(out / "frames.npz") as npz:
        return {k: npz[k] for k in npz.files}


def test_rpy_transform_is_the_urdf_convention():
    """Reference: cable_sim.robot.rpy_matrix, and a quarter turn about y by hand."""
    for rpy in ([0.1, 0.2, 0.3], [-1.0, 0.5, 2.5], [0.0, np.pi / 2, 0.0]):
        T = rpy_transform([1.0, 2.0, 3.0], rpy)
        np.testing.assert_allclose(T[:3, :3], rpy_matrix(rpy), atol=1e-15)
        np.testing.assert_array_equal(T[:3, 3], [1.0, 2.0, 3.0])
    # +z turned a quarter about y points along +x
    np.testing.assert_allclose(rpy_transform(rpy=[0, np.pi / 2, 0])[:3, :3] @ [0, 0, 1], [1, 0, 0], atol=1e-15)


def test_urdf_visuals_are_read_and_meshes_resolved(tmp_path, monkeypatch):
    """Reference: data/arm.urdf as written (kinds, sizes, origins, colours, file names)."""
    scene = write_urdf_scene(tmp_path)
    urdf = scene.parent / "urdf" / "arm.urdf"
    got = read_visuals(urdf)
    kinds = [(v.link, v.kind) for v in got.visuals]
    assert kinds == [("base", "cylinder"), ("base", "sphere"), ("arm", "box"), ("arm", "mesh"), ("arm", "mesh"),
                     ("arm", "mesh")]
    cylinder, sphere, box, pkg, rel, missing = got.visuals
    np.testing.assert_array_equal(cylinder.size, [0.04, 0.5, 0.0])
    np.testing.assert_array_equal(cylinder.origin[:3, 3], [0, 0, 0.25])
    np.testing.assert_allclose(cylinder.color, [0.6, 0.62, 0.66, 1.0])  # the named top-level material
    assert np.all(np.isnan(sphere.color))
    np.testing.assert_array_equal(box.size, [0.05, 0.06, 0.6])
    np.testing.assert_allclose(box.origin[:3, :3], rpy_matrix([0, np.pi / 2, 0]), atol=1e-15)
    np.testing.assert_allclose(box.color, [1.0, 0.5, 0.0, 0.8])
    stl = str((scene.parent / "meshes" / "tool.stl").resolve())
    assert (pkg.mesh, pkg.found) == (stl, True)  # package:// found beside the URDF's folder
    np.testing.assert_array_equal(pkg.size, [0.5, 0.5, 0.5])  # the mesh scale
    np.testing.assert_allclose(pkg.origin[:3, :3], rpy_matrix([0.1, 0.2, 0.3]), atol=1e-15)
    assert (rel.mesh, rel.found) == (stl, True)  # relative to the URDF's folder
    assert (missing.mesh, missing.found) == ("package://cable_viz_test/meshes/missing.stl", False)
    assert len(got.skipped) == 1 and "capsule" in got.skipped[0]
    # ROS_PACKAGE_PATH: a package elsewhere
    other = tmp_path / "ws" / "src"
    write_stl(other / "other_pkg" / "m" / "part.stl")
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"/nonexistent:{other}")
    assert resolve_mesh("package://other_pkg/m/part.stl", urdf.parent) == (
        str((other / "other_pkg" / "m" / "part.stl").resolve()), True)
    assert resolve_mesh(f"file://{stl}", tmp_path) == (stl, True)
    assert resolve_mesh("package://nowhere/x.stl", urdf.parent) == ("package://nowhere/x.stl", False)


def test_bad_urdf_numbers_name_the_file_and_link(tmp_path):
    """Reference: the module's error contract."""
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r"><link name="l"><visual><geometry><box size="1 2"/></geometry>'
                   "</visual></link></robot>")
    with pytest.raises(ValueError, match="bad.urdf: link 'l' visual 0 box size"):
        read_visuals(bad)
    with pytest.raises(ValueError, match="cannot read the URDF"):
        read_visuals(tmp_path / "none.urdf")


def test_frames_version_2_keys_and_shapes(frames, urdf_run):
    """Reference: the contract in cable_sim/runs/frames.py (keys, shapes, strings)."""
    _, job, _ = urdf_run
    n, k = frames["cable"].shape[:2]
    assert int(frames["version"]) == 2
    assert str(frames["scene_name"]) == "arm_scene"
    assert str(frames["scene_description"]) == "Paper robot from a URDF with visuals"
    assert str(frames["section_shape"]) == "rectangle"
    np.testing.assert_array_equal(frames["section_size"], [0.02, 0.02])
    assert k == 3 * 8 + 1 and n == len(job.columns["t"])  # every output step: stride 1
    for name in ("counted", "strain", "damage", "damage_rate"):
        assert frames[name].shape == (n, k - 1), name
    assert list(frames["link_names"]) == ["base", "arm", "tool"]
    assert frames["link_poses"].shape == (n, 3, 4, 4)
    assert str(frames["damage_method"]) == "goodman"
    assert str(frames["critical_point"]) == job.summary["critical_point"] == "elem1_top"
    assert not frames["segment_gap"].any()


def test_frames_points_follow_the_history(frames, urdf_run):
    """Reference: history.csv's counted quantity and damage at every point (same samples)."""
    _, job, _ = urdf_run
    names = list(frames["poi_names"])
    for j, name in enumerate(names):
        np.testing.assert_array_equal(frames["poi_counted"][:, j], job.columns[f"abs_max_principal:{name}"])
        # the streaming count's total equals the history's at the end (both count all samples)
        np.testing.assert_allclose(frames["poi_damage"][-1, j], job.columns[f"damage:{name}"][-1], rtol=1e-12)
    # a point's axis point is on the centre line, its surface point h/2 off it
    j = names.index("elem1_top")
    np.testing.assert_allclose(frames["poi_axis"][:, j], frames["cable"][:, 0], atol=1e-15)
    off = np.linalg.norm(frames["poi_positions"][:, j] - frames["poi_axis"][:, j], axis=-1)
    np.testing.assert_allclose(off, 0.01, rtol=2e-2)  # h/2, up to the section's stretch
    assert list(frames["poi_segment"]) == [0, 0, 12, 12, 20, 20]  # xi 0 of element 1, middles of 2 and 3


def test_frames_fields_per_segment(frames):
    """Reference: damage accumulates (never falls), its rate is damage / elapsed time, fields are finite."""
    damage, t = frames["damage"], frames["t"]
    assert np.all(np.diff(damage, axis=0) >= 0)
    assert damage[-1, 0] > 100 * damage[-1, -1] > 0  # the clamp's end takes the damage
    np.testing.assert_allclose(frames["damage_rate"][1:], damage[1:] / (t[1:, None] - t[0]), rtol=1e-12)
    assert np.all(frames["damage_rate"][0] == 0)
    assert np.all(np.isfinite(frames["strain"])) and np.abs(frames["strain"]).max() < 0.1


def test_frames_link_poses_and_reactions(frames, urdf_run):
    """Reference: Robot.forward at each frame's joint angle; the reaction recorder's peaks."""
    _, job, _ = urdf_run
    parts = job.sim.robot
    for i in (0, 400, len(frames["t"]) - 1):
        t = frames["t"][i]
        q = dict(zip(parts.trajectory.names, parts.trajectory(t)[0], strict=True))
        states = parts.robot.forward(q)
        for ln, name in enumerate(frames["link_names"]):
            np.testing.assert_allclose(frames["link_poses"][i, ln, :3, :3], states[name].R, atol=1e-14)
            np.testing.assert_allclose(frames["link_poses"][i, ln, :3, 3], states[name].p, atol=1e-14)
    # the arm's skeleton runs to its child's joint origin (0.6 m along the arm)
    arm = list(frames["link_names"]).index("arm")
    np.testing.assert_allclose(np.linalg.norm(frames["links"][:, arm, 1] - frames["links"][:, arm, 0], axis=-1),
                               0.6, atol=1e-12)
    peaks = job.summary["joint_reactions"]
    for j, name in enumerate(frames["reaction_names"]):
        assert np.linalg.norm(frames["reaction_force"][:, j], axis=-1).max() == pytest.approx(
            peaks[name]["peak_force_N"], rel=1e-12)
        assert np.linalg.norm(frames["reaction_torque"][:, j], axis=-1).max() == pytest.approx(
            peaks[name]["peak_torque_Nm"], rel=1e-12)


def test_frames_visuals(frames):
    """Reference: data/arm.urdf: the visuals in order, the mesh paths, no visual for the tool."""
    links = list(frames["link_names"])
    kinds = [(links[i], str(k)) for i, k in zip(frames["visual_link"], frames["visual_kind"], strict=True)]
    assert kinds == [("base", "cylinder"), ("base", "sphere"), ("arm", "box"), ("arm", "mesh"), ("arm", "mesh"),
                     ("arm", "mesh")]
    meshes = [str(m) for m in frames["visual_mesh"]]
    assert meshes[3].endswith("cable_viz_test/meshes/tool.stl") and meshes[3].startswith("/")
    assert meshes[5] == "package://cable_viz_test/meshes/missing.stl"
    np.testing.assert_array_equal(frames["visual_size"][0], [0.04, 0.5, 0.0])


def test_inline_links_give_segments_and_chains_give_gaps(tmp_path):
    """Reference: scenes/paper_robot.toml's draw_to; two chains (tests/core/test_cables.py's scene)."""
    from cable_sim.runs.job import run_job
    from cable_sim.scene import load_scene

    from tests.mechanics.test_cables import TWO

    job = run_job(load_scene(DATA.parents[2] / "scenes" / "paper_robot.toml",
                             ["trajectory.repeat=1", "solver.dt=4e-3", "solver.error_estimate=none"]),
                  life=False, frames=True)
    job.frames.save(tmp_path / "paper.npz", critical_point="elem2_top")
    with np.load(tmp_path / "paper.npz") as f:
        assert list(f["visual_kind"]) == ["segment", "segment"]
        np.testing.assert_array_equal(f["visual_size"], [[0, 0, 0.5], [0.6, 0, 0]])
        assert str(f["critical_point"]) == "elem2_top"  # as given
    (tmp_path / "two.toml").write_text(TWO.format(kind="static", x2=0.15))
    job = run_job(load_scene(tmp_path / "two.toml"), life=False, frames=True)
    job.frames.save(tmp_path / "two.npz")
    with np.load(tmp_path / "two.npz") as f:
        gap = f["segment_gap"]
        assert f["cable"].shape[1] == 2 * (4 * 8 + 1) and gap.sum() == 1 and gap[32]
        assert np.isnan(f["counted"][:, 32]).all() and np.isfinite(f["counted"][:, :32]).all()
        nodes = f["nodes"][0]
        np.testing.assert_allclose(f["cable"][0, 32], nodes[4], atol=1e-14)  # chain 1's end node
        np.testing.assert_allclose(f["cable"][0, 33], nodes[5], atol=1e-14)  # chain 2's first node
        assert f["link_names"].size == 0 and f["visual_kind"].size == 0


def test_link_poses_of_a_dynamic_body(tmp_path):
    """Reference: Robot.forward at the driven angle; a dynamic arm follows its drive to the constraint
    tolerance (the README's prescribed-vs-dynamic check), so its pose from natural coordinates must too."""
    from cable_sim.runs.job import run_job
    from cable_sim.scene import load_scene

    job = run_job(load_scene(DATA.parents[2] / "scenes" / "paper_robot.toml",
                             ["trajectory.repeat=1", "solver.dt=4e-3", "solver.error_estimate=none",
                              "robot.mode='dynamic'", "scene.duration=1.2"]), life=False, frames=True)
    job.frames.save(tmp_path / "f.npz")
    parts = job.sim.robot
    assert not parts.prescribed["arm"]
    with np.load(tmp_path / "f.npz") as f:
        for i in (0, 150, len(f["t"]) - 1):
            q = dict(zip(parts.trajectory.names, parts.trajectory(f["t"][i])[0], strict=True))
            arm = parts.robot.forward(q)["arm"]
            np.testing.assert_allclose(f["link_poses"][i, 1, :3, :3], arm.R, atol=1e-8)
            np.testing.assert_allclose(f["link_poses"][i, 1, :3, 3], arm.p, atol=1e-8)
