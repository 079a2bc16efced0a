"""The error estimate's companions and factors, and the warning above solver.max_error."""

import dataclasses
from pathlib import Path

import pytest

from cable_sim.runs.estimate import coarse_factor, companion_scene, error_method, order
from cable_sim.runs.job import error_warnings
from cable_sim.scene import load_scene, variant

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def _swing(**kv):
    return variant(load_scene(SCENES / "cantilever_swing.toml"), kv)


def test_coarse_companion_halves_the_mesh_and_doubles_the_step():
    sc = _swing(**{"cable.elements": 8})
    comp = companion_scene(sc, "coarse")
    assert comp.cable.elements == 4
    assert comp.solver.dt == pytest.approx(2 * sc.solver.dt)
    assert comp.solver.error_estimate == "none"
    static = variant(load_scene(SCENES / "cantilever_tip_load.toml"), {"cable.elements": 6})
    comp = companion_scene(static, "coarse")
    assert comp.cable.elements == 3 and comp.solver.dt == static.solver.dt


def test_auto_is_coarse_unless_there_is_nothing_coarser():
    assert error_method(_swing(**{"cable.elements": 4})) == "coarse"
    assert error_method(_swing(**{"cable.elements": 3})) == "both"


def test_richardson_factors():
    """Second order: a twice coarser companion moves 3 times the error (factor 1/3); an odd
    mesh's ratio n / (n // 2) > 2 is capped at 2 (the time step's ratio); ancf3243's
    pointwise clamp strain is first order (factor 1)."""
    assert coarse_factor(_swing(**{"cable.elements": 4})) == pytest.approx(1 / 3)
    assert coarse_factor(_swing(**{"cable.elements": 5})) == pytest.approx(1 / 3)
    sc = _swing(**{"cable.element": "ancf3243", "cable.strain_recovery": "pointwise",
                   "cable.integration": "default"})
    assert order(sc) == 1 and coarse_factor(sc) == pytest.approx(1.0)


def test_warning_above_max_error_names_a_mesh_from_the_estimate():
    """err ~ h^2: an estimate 4 times the limit at 8 elements needs 8 x 2 = 16 elements,
    25 % more for the estimate's own uncertainty: 20."""
    sc = _swing(**{"cable.elements": 8, "solver.max_error": 0.05})
    est = {"life_rel": 0.2, "life_point": "s0mm_top"}
    (w,) = error_warnings(sc, est)
    assert "s0mm_top" in w and "solver.max_error = 5 %" in w and "cable.elements = 20" in w
    assert error_warnings(sc, {"life_rel": 0.04, "life_point": "x"}) == []
    assert "refine the mesh" in error_warnings(sc, {"life_rel": float("inf"),
                                                    "life_point": "x"})[0]


def test_critical_life_estimate_follows_the_critical_point_across_meshes():
    """The answer is the shortest life, wherever it lies: a run whose critical point ``b``
    is one the companion lacks is compared with the companion's own shortest life (``a``),
    while the worst change over the shared points names its point."""
    from cable_sim.runs.job import life_change
    main = {"methods": ["goodman"], "critical_point": "b",
            "life_repeats": {"a": {"goodman": 1.10e6}, "b": {"goodman": 1.00e6},
                             "c": {"goodman": 5e9}}}
    comp = {"life_repeats": {"a": {"goodman": 0.94e6}, "c": {"goodman": 1e12}}}
    out = life_change(main, comp, 1.0 / 3.0)
    assert out["critical_point"] == "b"
    assert out["critical_life_rel"] == pytest.approx(0.06 / 3)
    # c changes 200x but lies beyond 1000x the critical life in both runs: not counted
    assert out["life_point"] == "a" and out["life_rel"] == pytest.approx(0.16 / 1.10 / 3)


def test_a_routed_cables_end_clip_holds_its_tip():
    """A bracket clip at the cable's end (the KR16 route's flange, s = 0.84 m) holds the
    tip: its tip estimate is zero by construction and left out; a clip inside the cable, or
    a ring the cable slides through at its end, does not."""
    from cable_sim.runs.job import tip_held
    kr = load_scene(SCENES / "kr16_dresspack.toml")
    assert tip_held(kr)
    inner = [dataclasses.replace(c, s=0.5 * c.s) if c.s == kr.cable.length else c
             for c in kr.clips]
    assert not tip_held(dataclasses.replace(kr, clips=tuple(inner)))
    ring = [dataclasses.replace(c, mode="ring") if c.s == kr.cable.length else c
            for c in kr.clips]
    assert not tip_held(dataclasses.replace(kr, clips=tuple(ring)))
