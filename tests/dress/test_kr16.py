"""The shipped KR 16-2 dress pack (scenes/kr16_dresspack.toml): it warns for exactly the
limits it breaks, and each other limit is raised by the variant that breaks it (runs of
0.3 s: the trajectory checks sample the whole motion whatever the run's length)."""

import re
from pathlib import Path

import pytest

from cable_sim.runs.job import run_job
from cable_sim.scene import load_scene

SCENE = "scenes/kr16_dresspack.toml"
SHORT = ["scene.duration=0.3"]
PLACEHOLDER = "all have mass 2 kg and the same inertia"


def _warnings(*sets):
    job = run_job(load_scene(SCENE, SHORT + list(sets)), life=False)
    return job.summary["warnings"], job


def test_the_short_run_reports_bending_torsion_reactions_and_the_placeholders():
    w, job = _warnings()
    s = job.summary
    assert len(w) == 1 and PLACEHOLDER in w[0]
    assert s["bending"]["torsion_modelled"] and s["bending"]["min_bend_radius_m"] > 0
    assert set(s["mounting"]["holds"]) == {"forearm_guide", "flange"}
    assert s["springs"]["retractor"]["peak_force_N"] > 0
    assert "reaction:flange:fx" in job.columns and "spring:retractor:force" in job.columns
    assert "curvature:s0mm" in job.columns and "torsion:s840mm" in job.columns
    assert "contact:link_4" in job.columns


@pytest.mark.parametrize("sets, expect", [
    (["cable.min_bend_radius=5.0"], "bend radius"),
    # the hose first touches the wrist housing (link_5) at t = 0.73 s
    (["contact.tolerance=1e-9", "scene.duration=0.9"], "penetrates a contact shape"),
    # the cycle 1.67 times faster: A4 turns 3.14 rad in 0.9 s, peak 1.875 x 3.49 = 6.54 rad/s
    # against its 5.76 rad/s limit (its average is within it: a faster cycle's average
    # beyond the limit is the trajectory's error, not a warning); A6, 10.7 rad/s, is within
    (["trajectory.times=[0.0, 0.9, 1.8, 2.7, 3.6]"], "joint_a4 peaks at 6.5"),
    (["trajectory.positions=[[0.0, -1.5708, 1.5708, 0.0, 0.0, 0.0], [0.6, -1.3, 1.3, 1.5708,"
      " 2.4, 1.5708], [0.6, -1.3, 1.3, -1.5708, -0.45, -1.5708], [-0.4, -1.4, 1.5, 0.8, 0.3,"
      " 0.8], [0.0, -1.5708, 1.5708, 0.0, 0.0, 0.0]]"], "joint_a5 reaches 2.4"),
])
def test_each_kr16_variant_adds_its_warning(sets, expect):
    w, _ = _warnings(*sets)
    assert any(expect in x for x in w), w
    assert len([x for x in w if PLACEHOLDER not in x]) == 1, w


@pytest.mark.parametrize("sub, expect", [
    # a fixed clip at the guide's mounting arc length: two holds on one material point
    (("s = 0.84", "s = 0.25"), "clips 'forearm_guide' and 'flange' hold cable 0 at the same arc"),
    (("tangent = [1.0, 0.0, 0.0]", "tangent = [0.0, 0.0, 0.0]"),
     "clips[0].tangent must be a nonzero direction"),
    (('links = ["link_4"]', 'links = ["link_9"]'), "contact.links names unknown link(s) 'link_9'"),
])
def test_route_mistakes_are_named_before_the_mounting(tmp_path, sub, expect):
    """Reference: the scene-check promise (exit 2 naming the key): each mistake, written
    into a copy of the shipped scene, is a SceneError naming it, not a mounting failure."""
    from cable_sim.scene import SceneError

    src = Path(SCENE).read_text()
    old, new = sub
    assert f"\n{old}\n" in src
    (tmp_path / "robots").symlink_to(Path(SCENE).resolve().parent / "robots")
    bad = tmp_path / "kr16.toml"
    bad.write_text(src.replace(f"\n{old}\n", f"\n{new}\n", 1))
    with pytest.raises(SceneError, match=re.escape(expect)):
        run_job(load_scene(str(bad), SHORT), life=False)


def test_every_history_column_of_the_dress_pack_has_its_unit():
    """Reference: history.json's promise, every history.csv column's unit and meaning:
    also the dress-pack families (curvature, torsion, reactions, springs, guides, contact)."""
    from cable_sim.runs.job import history_units

    job = run_job(load_scene(SCENE, SHORT), life=False)
    units = history_units(job)["columns"]
    assert [c for c in job.columns if c not in units] == []
    assert units["curvature:s0mm"].startswith("1/m")
    assert units["reaction:flange:tz"].startswith("N m") and "joint's frame" in units[
        "reaction:flange:tz"]
    assert units["spring:retractor:force"].startswith("N,")
