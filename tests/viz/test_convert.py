"""Tests of the Rerun conversion of run folders (and the ``cable-sim view`` CLI).

References: the written ``.rrd`` is read back with Rerun's own recording reader
(``tests/viz/recording.py``) and compared with the source data: the run's
``frames.npz`` and ``history.csv`` (a real run of the paper robot from a URDF, and a
synthetic version-1 folder written exactly to the old contract); the colour scales are
checked against their stated definitions, evaluated here by hand; the file is checked by
``rerun rrd verify`` (the Rerun CLI).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.viz.recording import NS, Recording, path_of, rotate, unpack_rgba
from viz.blueprint import free_corner
from viz.cli import detect_source, main_view
from viz.colormap import ColorScale, diverging_colors, rainbow_colors, rainbow_hue_to_u
from viz.convert import convert_outdir, write_rrd_from_run
from viz.legend import LEGEND_SIZE, STRIP
from viz.plots import display_unit

RERUN_CLI = Path(sys.executable).with_name("rerun")


def rainbow_by_hand(u: np.ndarray) -> np.ndarray:
    """The stated rainbow: blue, cyan, green, yellow, red at u = 0, 1/4, 1/2, 3/4, 1, linear between."""
    stops = np.array([(0, 0, 255), (0, 255, 255), (0, 255, 0), (255, 255, 0), (255, 0, 0)], float)
    return np.stack([np.interp(u, np.linspace(0, 1, 5), stops[:, c]) for c in range(3)], axis=-1)


# --------------------------------------------------------------------------
# Colour scales, units, legend placement
# --------------------------------------------------------------------------


def test_colormap_endpoints_and_midpoints():
    """Reference: the stated maps: -vmax blue, 0 white, +vmax red; the rainbow's stops; hue 240 (1 - u)."""
    got = diverging_colors(np.array([-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, np.nan]), 1.0)
    expected = [(0, 0, 255), (0, 0, 255), (128, 128, 255), (255, 255, 255), (255, 128, 128),
                (255, 0, 0), (255, 255, 255)]
    np.testing.assert_array_equal(got, expected)
    u = np.linspace(0, 1, 41)
    np.testing.assert_allclose(rainbow_colors(u), rainbow_by_hand(u), atol=0.5)
    np.testing.assert_allclose(rainbow_hue_to_u(rainbow_colors(u)), u, atol=0.004)  # 8-bit rounding
    np.testing.assert_allclose(rainbow_hue_to_u(0.6 * rainbow_colors(u)), u, atol=0.006)  # shading keeps hue


def test_log_scale_of_damage():
    """Reference: u = (log10 v - log10 vmin) / 6 over six decades below the largest value."""
    scale = ColorScale.for_values("damage", "damage", "1", np.array([0.0, 1e-9, 2.5e-7]))
    assert (scale.kind, scale.vmax) == ("log", 2.5e-7) and scale.vmin == pytest.approx(2.5e-13)
    v = np.array([0.0, 1e-20, 2.5e-13, 2.5e-10, 2.5e-7, 1.0, np.nan])
    np.testing.assert_allclose(scale.position(v), [0, 0, 0, 0.5, 1, 1, np.nan])
    np.testing.assert_array_equal(scale.colors(v[:5]), rainbow_colors([0, 0, 0, 0.5, 1]))
    assert tuple(scale.colors(np.array([np.nan]))[0]) == (128, 128, 128)
    ticks = scale.ticks()
    assert ticks[-1] == (1.0, 2.5e-7) and all(t[0] < 0.9 for t in ticks[:-1])
    np.testing.assert_allclose([10 ** np.round(np.log10(v)) for _, v in ticks[:-1]], [v for _, v in ticks[:-1]])


def test_display_units():
    """Reference: SI prefixes for Pa, powers of ten for small dimensionless values."""
    assert display_unit(np.array([2e7]), "Pa") == (1e-6, "MPa")
    assert display_unit(np.array([-3e3, 1.0]), "Pa") == (1e-3, "kPa")
    factor, label = display_unit(np.array([0.0, 2.5e-7]), "1")
    assert factor == pytest.approx(1e7) and label == "x 1e-7"
    assert display_unit(np.array([0.045]), "1") == (1.0, "1")
    assert display_unit(np.array([3e-9]), "1/s")[1] == "x 1e-9 1/s"


def test_legend_goes_to_the_emptiest_corner():
    """Reference: where the samples are not: a rising curve leaves the top left free, a falling one the
    top right (and bottom left: ties go right-top first)."""
    t = np.linspace(0, 8, 200)
    assert free_corner([(t, t**3)]) == "LeftTop"
    assert free_corner([(t, 1 - t**3)]) == "RightTop"


# --------------------------------------------------------------------------
# A real run: frames.npz version 2 (the paper robot from a URDF, tests/viz/conftest.py)
# --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def run_rrd(urdf_run, tmp_path_factory):
    _, job, out = urdf_run
    rrd = tmp_path_factory.mktemp("run_rrd") / "run.rrd"
    result = convert_outdir(out, rrd, labels=["elem2_top", "elem1_bottom"])
    with np.load(out / "frames.npz") as npz:
        frames = {k: npz[k] for k in npz.files}
    return rrd, result, frames, job, Recording(rrd)


def test_recording_is_named_after_the_scene_and_verifies(run_rrd):
    """Reference: the scene file's stem; the Rerun CLI, ``rerun rrd verify`` (0.41)."""
    rrd, result, _, _, rec = run_rrd
    assert rec.name == result.name == "arm_scene"
    assert result.color_by == "damage" and result.frames == 2001
    done = subprocess.run([str(RERUN_CLI), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr


def test_cable_tube_follows_the_centre_line_at_the_section_size(run_rrd):
    """Reference: frames.npz ``cable`` (float32) and ``section_size``: a capsule a segment, r = sqrt(w h / pi)."""
    _, _, frames, _, rec = run_rrd
    starts = rec.rows("/world/cable", "Capsules3D:translations", static=False)
    quats = rec.rows("/world/cable", "Capsules3D:quaternions", static=False)
    lengths = rec.rows("/world/cable", "Capsules3D:lengths", static=False)
    assert len(starts) == len(frames["t"])
    np.testing.assert_allclose([r[0] / NS for r in starts], frames["t"], atol=1e-9)
    for i in (0, 700, len(starts) - 1):
        c = frames["cable"][i]
        np.testing.assert_allclose(starts[i][1], c[:-1].astype(np.float32), atol=1e-7)
        ends = np.array(starts[i][1]) + np.array(lengths[i][1])[:, None] * rotate(np.array(quats[i][1]), [0, 0, 1])
        np.testing.assert_allclose(ends, c[1:], atol=1e-6)  # each capsule ends where the next begins: no seams
    assert rec.static("/world/cable", "Capsules3D:radii") == [pytest.approx(np.sqrt(0.02 * 0.02 / np.pi))]


def test_cable_colours_follow_the_damage_scale(run_rrd):
    """Reference: the rainbow's stops on log10(damage), six decades below the run's largest damage."""
    _, _, frames, _, rec = run_rrd
    damage = frames["damage"]
    vmax = damage.max()
    assert rec.static("/world/cable", "vmax") == [vmax]
    rows = rec.rows("/world/cable", "Capsules3D:colors", static=False)
    for i in (10, 900, len(rows) - 1):
        with np.errstate(divide="ignore"):
            u = np.clip((np.log10(np.maximum(damage[i], 1e-300)) - np.log10(vmax / 1e6)) / 6, 0, 1)
        np.testing.assert_allclose(unpack_rgba(rows[i][1])[:, :3], rainbow_by_hand(u), atol=0.51)
    # at the end the clamp's segment carries the largest damage: pure red
    assert tuple(unpack_rgba(rows[-1][1])[0, :3]) == (255, 0, 0)


def test_legend_image_and_critical_marker(run_rrd):
    """Reference: the scale's colours along the strip; the critical point's value on it over time."""
    _, _, frames, _, rec = run_rrd
    blob = rec.static("/legend/scale", "Image:buffer")
    fmt = rec.static("/legend/scale", "Image:format")[0]
    width, height = LEGEND_SIZE
    assert (fmt["width"], fmt["height"]) == (width, height)
    image = np.frombuffer(bytes(blob[0]), dtype=np.uint8).reshape(height, width, 3)
    left, top, right, bottom = STRIP
    x = np.arange(left, right)
    np.testing.assert_allclose(image[(top + bottom) // 2, x], rainbow_by_hand((x - left + 0.5) / (right - left)),
                               atol=0.51)
    marker = rec.rows("/legend/critical", "Points2D:positions", static=False)
    j = list(frames["poi_names"]).index("elem1_top")
    value = frames["damage"][:, frames["poi_segment"][j]]
    with np.errstate(divide="ignore"):
        u = np.clip((np.log10(np.maximum(value, 1e-300)) - np.log10(frames["damage"].max() / 1e6)) / 6, 0, 1)
    np.testing.assert_allclose([r[1][0][0] for r in marker], left + u * (right - left), atol=1e-3)


def test_critical_point_ring_pointer_and_labels(run_rrd, urdf_run, tmp_path, monkeypatch):
    """Reference: frames.npz ``poi_axis`` of the summary's critical point; the labels asked for."""
    _, _, frames, job, rec = run_rrd
    crit = job.summary["critical_point"]
    j = list(frames["poi_names"]).index(crit)
    rings = rec.rows("/world/critical/ring", "LineStrips3D:strips", static=False)
    radius = np.sqrt(0.02 * 0.02 / np.pi)
    for i in (0, len(rings) - 1):
        ring = np.array(rings[i][1][0])
        np.testing.assert_allclose(ring[:-1].mean(axis=0), frames["poi_axis"][i, j], atol=1e-6)
        np.testing.assert_allclose(np.linalg.norm(ring - frames["poi_axis"][i, j], axis=1), 1.6 * radius, rtol=1e-5)
    label = rec.static("/world/critical/label", "Points3D:labels")[0]
    assert label.startswith(f"{crit}: critical point, life ")
    assert rec.static("/world/labels", "Points3D:labels") == ["elem2_top", "elem1_bottom"]
    # a label closer than the gap to one already placed is left out: elem2_bottom's anchor is
    # 8 radii (0.09 m) from elem2_top's, and 0.15 m from the critical point's label
    import viz.run_cable

    extent = np.linalg.norm(np.ptp(np.concatenate([frames["cable"].reshape(-1, 3),
                                                   frames["links"].reshape(-1, 3)]), axis=0))
    monkeypatch.setattr(viz.run_cable, "LABEL_GAP", 0.12 / extent)
    result = convert_outdir(urdf_run[2], tmp_path / "gap.rrd", labels=["elem2_top", "elem2_bottom"])
    assert Recording(tmp_path / "gap.rrd").static("/world/labels", "Points3D:labels") == ["elem2_top"]
    assert any("label elem2_bottom: not drawn, it would overlap another label" in n for n in result.notes)
    # every point on the tube's surface, named on hover
    assert rec.static("/world/poi", "Points3D:labels") == list(frames["poi_names"])
    poi = np.array(rec.rows("/world/poi", "Points3D:positions", static=False)[-1][1])
    np.testing.assert_allclose(np.linalg.norm(poi - frames["poi_axis"][-1], axis=1), radius, rtol=1e-5)


def test_robot_poses_and_shapes(run_rrd):
    """Reference: frames.npz ``link_poses`` and the URDF's visuals (data/arm.urdf)."""
    _, result, frames, _, rec = run_rrd
    for ln, name in enumerate(frames["link_names"]):
        tr = rec.rows(path_of("world", "robot", str(name)), "Transform3D:translation", static=False)
        mat = rec.rows(path_of("world", "robot", str(name)), "Transform3D:mat3x3", static=False)
        for i in (0, 1000, len(tr) - 1):
            np.testing.assert_allclose(tr[i][1][0], frames["link_poses"][i, ln, :3, 3], atol=1e-6)
            # Rerun stores 3x3 matrices column-major
            np.testing.assert_allclose(np.reshape(mat[i][1][0], (3, 3)).T, frames["link_poses"][i, ln, :3, :3], atol=1e-6)
    assert rec.static("/world/robot/base/shape_0", "Cylinders3D:lengths") == [pytest.approx(0.5)]
    assert rec.static("/world/robot/base/shape_0", "Cylinders3D:radii") == [pytest.approx(0.04)]
    np.testing.assert_allclose(rec.static("/world/robot/base/shape_0", "Transform3D:translation")[0], [0, 0, 0.25])
    assert rec.static("/world/robot/base/shape_1", "Ellipsoids3D:half_sizes") == [pytest.approx([0.05] * 3)]
    np.testing.assert_allclose(rec.static("/world/robot/arm/shape_0", "Boxes3D:half_sizes"), [[0.025, 0.03, 0.3]])
    color = unpack_rgba(rec.static("/world/robot/arm/shape_0", "Boxes3D:colors"))[0]
    assert tuple(color[:3]) == (255, 128, 0) and color[3] < 255  # the URDF's orange, see-through
    assert len(rec.static("/world/robot/arm/shape_1", "Asset3D:blob")[0]) > 100  # the STL, embedded
    np.testing.assert_allclose(rec.static("/world/robot/arm/shape_1", "Transform3D:scale")[0], [0.5, 0.5, 0.5])
    # the missing mesh: the arm's skeleton capsule (0.6 m to the tool's joint), said once
    assert rec.static("/world/robot/arm/shape_3", "Capsules3D:lengths") == [pytest.approx(0.6)]
    assert result.notes == ["robot: 1 mesh file(s) not found (first: package://cable_viz_test/meshes/missing.stl); "
                            "those links are drawn as capsules of their skeleton"]


def test_plots_in_display_units_with_the_critical_point_shown(run_rrd):
    """Reference: history.csv in MPa and 1e-k; the blueprint hides the other points' series."""
    _, _, frames, _, rec = run_rrd
    history = run_rrd[1].source
    head = (Path(history) / "history.csv").read_text().split("\n", 1)[0].split(",")
    columns = dict(zip(head, np.loadtxt(Path(history) / "history.csv", delimiter=",", skiprows=1).T, strict=True))
    names = list(frames["poi_names"])
    t, stress = rec.series("/plots/abs_max_principal/elem1_top")
    np.testing.assert_allclose(stress, columns["abs_max_principal:elem1_top"] * 1e-6, rtol=1e-14)
    np.testing.assert_allclose(t, columns["t"], atol=1e-9)
    dmg = np.concatenate([columns[f"damage:{n}"] for n in names])
    exponent = int(np.floor(np.log10(dmg.max())))
    _, damage = rec.series("/plots/damage/elem1_top")
    np.testing.assert_allclose(damage, columns["damage:elem1_top"] * 10.0**-exponent, rtol=1e-14)
    _, force = rec.series("/plots/reaction_force/start_clamp")
    np.testing.assert_allclose(force, np.linalg.norm(frames["reaction_force"][:, 0], axis=1), rtol=1e-12)
    hidden = rec.hidden()
    for group in ("abs_max_principal", "damage"):
        assert {f"/plots/{group}/{n}" for n in names if n != "elem1_top"} <= hidden
        assert f"/plots/{group}/elem1_top" not in hidden
    titles = rec.view_names()
    assert titles["/plots/abs_max_principal"] == "Cable stress, signed abs-max principal (counted), MPa"
    assert titles["/plots/damage"] == f"Accumulated damage (Miner sum, goodman), x 1e{exponent}"
    assert titles["/plots/reaction_force"] == "Attachment reaction force |F|, N"


def test_blueprint_opens_on_the_3d_view_beside_the_two_main_plots(run_rrd):
    """Reference: the layout asked for (3-D with its legend, two plots, tabs of the rest)."""
    _, _, _, _, rec = run_rrd
    views = rec.views()
    assert views["/world"] == "3D" and views["/legend"] == "2D"
    assert views["/plots/abs_max_principal"] == views["/plots/damage"] == "TimeSeries"
    assert views["/summary"] == "TextDocument"
    rows = rec.blueprint_rows()
    containers = [c for c in rows.values() if "ContainerBlueprint:container_kind" in c]
    kinds = sorted(c["ContainerBlueprint:container_kind"][0] for c in containers)
    assert kinds == [1, 2, 3, 3]  # one Tabs (kind 1) of everything else, one Horizontal, two Verticals
    assert "/world/cable/nodes" in rec.hidden()  # inside the tube


# --------------------------------------------------------------------------
# Version 1 folders, errors, the CLI
# --------------------------------------------------------------------------


def write_v1_folder(path: Path, n: int = 5, k: int = 9) -> dict:
    """A frames.npz of version 1 (no ``version``), with a summary and a history."""
    path.mkdir(parents=True, exist_ok=True)
    t = np.linspace(0.0, 2.0, n)
    s = np.linspace(0.0, 0.3, k)
    cable = np.stack([np.broadcast_to(s, (n, k)), np.zeros((n, k)), 0.05 * np.sin(t)[:, None] * s], axis=-1)
    counted = 2.0e6 * np.cos(t)[:, None] * np.ones(k - 1)
    links = np.zeros((n, 1, 2, 3))
    links[:, 0, 1] = [0.0, 0.0, 0.3]
    frames = {"t": t, "cable": cable, "nodes": cable[:, ::4], "counted": counted,
              "poi_names": np.array(["elem1_top", "elem2 top"]), "poi_positions": cable[:, [0, 4]],
              "link_names": np.array(["base"]), "links": links, "events_t": np.array([0.5]),
              "events_text": np.array(["step rejected, dt halved"]), "quantity": np.array("abs_max_principal")}
    np.savez(path / "frames.npz", **frames)
    (path / "summary.json").write_text(json.dumps({"critical_point": "elem1_top", "scene": "scenes/old.toml"}))
    (path / "history.csv").write_text("t,tip_x,tip_y,tip_z,abs_max_principal:elem1_top,damage:elem1_top\n"
                                      "0,0.3,0,0,1e6,0\n2,0.3,0,0,2e6,1e-7\n")
    return frames


def test_version_1_folder_still_converts(tmp_path):
    """Reference: the version-1 contract: stress colours (diverging), links as capsules, a stated radius."""
    frames = write_v1_folder(tmp_path / "out")
    result = convert_outdir(tmp_path / "out", tmp_path / "v1.rrd")
    rec = Recording(tmp_path / "v1.rrd")
    assert rec.name == "old" and result.color_by == "stress"
    colors = rec.rows("/world/cable", "Capsules3D:colors", static=False)
    np.testing.assert_array_equal(unpack_rgba(colors[0][1])[:, :3], diverging_colors(frames["counted"][0], 2.0e6))
    base = rec.rows("/world/robot/base", "Capsules3D:lengths", static=False)
    assert base[0][1] == [pytest.approx(0.3)]
    assert any("states no section" in note for note in result.notes)
    assert [r[1][0] for r in rec.rows("/log", "TextLog:text", static=False)] == ["step rejected, dt halved"]


def test_minimal_folder_and_errors(tmp_path):
    """Reference: the contract's optional parts, a newer version, a field the frames lack."""
    out = tmp_path / "out"
    out.mkdir()
    t = np.array([0.0, 0.1])
    cable = np.array([[[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 0, 0], [1, 0, 1], [2, 0, 2]]], dtype=float)
    np.savez(out / "frames.npz", t=t, cable=cable)
    result = write_rrd_from_run(out, tmp_path / "x" / "run.rrd")
    assert result.plot_groups == [] and result.time_range == [0.0, 0.1] and result.name == "out"
    colors = Recording(tmp_path / "x" / "run.rrd").rows("/world/cable", "Capsules3D:colors", static=False)
    assert set(unpack_rgba(colors[0][1])[:, 0]) == {128}  # nothing to colour by: grey
    assert not list(tmp_path.glob("x/.*partial"))
    with pytest.raises(ValueError, match="holds no 'damage' per segment"):
        convert_outdir(out, tmp_path / "d.rrd", color_by="damage")
    np.savez(out / "frames.npz", t=t, cable=cable, version=np.array(3))
    with pytest.raises(ValueError, match="frames.npz version 3 is not one this viz reads"):
        convert_outdir(out, tmp_path / "v3.rrd")
    assert not (tmp_path / "v3.rrd").exists()


@pytest.mark.parametrize(
    ("arrays", "message"),
    [
        ({"t": np.zeros(2), "cable": np.zeros((2, 4, 3)), "counted": np.zeros((2, 4))}, "'counted' has shape (2, 4)"),
        ({"t": np.zeros(2), "cable": np.zeros((3, 4, 3))}, "'cable' has shape (3, 4, 3)"),
        ({"cable": np.zeros((2, 4, 3))}, "missing array 't'"),
        ({"t": np.zeros(1), "cable": np.zeros((1, 2, 3)), "poi_names": np.array(["a"])}, "given together"),
        ({"t": np.zeros(1), "cable": np.zeros((1, 2, 3)), "link_names": np.array([1]),
          "links": np.zeros((1, 1, 2, 3))}, "must hold strings"),
        ({"t": np.zeros(1), "cable": np.zeros((1, 3, 3)), "damage": np.zeros((1, 3))}, "'damage' has shape (1, 3)"),
        ({"t": np.zeros(1), "cable": np.zeros((1, 2, 3)), "link_names": np.array(["a"]), "links": np.zeros((1, 1, 2, 3)),
          "visual_link": np.array([2])}, "'visual_link' indexes beyond"),
    ],
)
def test_malformed_frames_are_named(tmp_path, arrays, message):
    """Reference: the contract's shapes; the error names the file and the array."""
    np.savez(tmp_path / "frames.npz", **arrays)
    with pytest.raises(ValueError, match="frames.npz") as info:
        convert_outdir(tmp_path, tmp_path / "run.rrd")
    assert message in str(info.value)
    assert not (tmp_path / "run.rrd").exists()


def test_malformed_history_and_summary(tmp_path):
    """Reference: the contract's history header (``t`` first) and summary (an object)."""
    (tmp_path / "summary.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="summary.json: expected a JSON object"):
        convert_outdir(tmp_path, tmp_path / "run.rrd")
    (tmp_path / "summary.json").write_text("{}")
    (tmp_path / "history.csv").write_text("time,tip_x\n0,1\n")
    with pytest.raises(ValueError, match="history.csv: the header must start with 't'"):
        convert_outdir(tmp_path, tmp_path / "run.rrd")


def test_view_cli_on_a_run_folder(urdf_run, tmp_path, capsys):
    """Reference: the CLI contract: ``cable-sim view OUTDIR -o run.rrd``, --json, --color-by, --label."""
    _, _, out = urdf_run
    assert detect_source(out) == "run"
    assert main_view([str(out), "-o", str(tmp_path / "v.rrd"), "--json", "--color-by", "strain",
                      "--label", "elem3_top"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["kind"] == "run" and report["name"] == "arm_scene" and report["color_by"] == "strain"
    assert "abs_max_principal" in report["plot_groups"] and "damage" in report["plot_groups"]
    rec = Recording(tmp_path / "v.rrd")
    assert rec.static("/world/labels", "Points3D:labels") == ["elem3_top"]
    assert rec.static("/world/cable", "colormap") == ["blue-white-red"]
    assert main_view([str(out), "-o", str(tmp_path / "w.rrd"), "--label", "nope"]) == 1
    assert "--label names unknown point(s) nope" in capsys.readouterr().err


def test_view_cli_rejects_neither_and_both(tmp_path, capsys):
    """Reference: the CLI contract: a clear message and exit status 2."""
    (tmp_path / "empty").mkdir()
    with pytest.raises(SystemExit) as info:
        main_view([str(tmp_path / "empty")])
    assert info.value.code == 2
    assert "neither a run folder" in capsys.readouterr().err
    both = tmp_path / "both"
    write_v1_folder(both)
    (both / "x.mcap").write_bytes(b"")
    assert detect_source(both) == "both"
    with pytest.raises(SystemExit) as info:
        main_view([str(both)])
    assert info.value.code == 2 and "--kind" in capsys.readouterr().err
    assert main_view([str(both), "--kind", "run", "-o", str(tmp_path / "b.rrd")]) == 0
    assert main_view([str(both), "--kind", "run"]) == 0  # default output beside the source
    assert (tmp_path / "both.rrd").is_file() and "open it with: rerun" in capsys.readouterr().out


def test_view_cli_reports_bad_content_with_status_1(tmp_path, capsys):
    """Reference: the CLI contract: conversion errors are one line on stderr, status 1."""
    (tmp_path / "frames.npz").write_bytes(b"not a zip")
    assert main_view([str(tmp_path), "-o", str(tmp_path / "r.rrd")]) == 1
    assert capsys.readouterr().err.startswith("cable-sim view: error:")
