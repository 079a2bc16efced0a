"""Table 3 as the paper computed it (issue 20): the comparison, the fit, the shipped scene.

References: the paper's Table 3 (Yoon, Park & Yim 2008) as printed; closed-form lives of
one counted cycle; a synthetic Table 3 made by the model itself at known parameters (the
fit must return them); the README's printed table (the shipped scene must reproduce it).
"""

import math
import re

import numpy as np
import pytest

from cable_sim.runs import paper_fit, table3
from cable_sim.scene import SceneError, load_scene, variant
from tests.cli.conftest import ROOT, SCENES, cli

SCENE = SCENES / "paper_table3.toml"
#: the paper's cycle compressed to 1 s (0.25 s moves): cheap, the same structure
FAST = {"trajectory.times": [0.0, 0.25, 0.5, 0.75, 1.0]}


def test_paper_table_as_printed():
    """Table 3's 18 numbers and its row order."""
    assert table3.POINTS == ("elem1_top", "elem1_bottom", "elem2_top", "elem2_bottom",
                             "elem3_top", "elem3_bottom")
    t = 10 ** table3.paper_log_lives()
    assert t[0].tolist() == pytest.approx([1.99e5, 6.07e5, 7.46e5])
    assert t[2].tolist() == pytest.approx([9.62e6, 5.84e6, 5.57e6])
    assert t[5].tolist() == pytest.approx([1.29e6, 2.17e6, 2.25e6])


def test_table3_implies_m_and_credited_compression():
    """Rows C and E solved for (x, m) from Goodman / none = (1 - x)^m and Gerber / none =
    (1 + x^2)^m (x < 0): m = 6.8 and 6.9, as the issue derives; row A (x > 0, Gerber
    (1 - x^2)^m): m = 7.2."""
    from scipy.optimize import brentq
    t = 10 ** table3.paper_log_lives()

    def solve(row, sign):
        g, gb = t[row, 0] / t[row, 2], t[row, 1] / t[row, 2]
        f = (lambda x: math.log(1 + x * x) / math.log(1 + x) - math.log(gb) / math.log(g)) \
            if sign < 0 else \
            (lambda x: math.log(1 - x * x) / math.log(1 - x) - math.log(gb) / math.log(g))
        x = brentq(f, 1e-4, 0.9)
        return x, math.log(g) / math.log(1 + x if sign < 0 else 1 - x)
    assert solve(0, +1) == pytest.approx((0.168, 7.2), abs=0.05)
    assert solve(2, -1)[1] == pytest.approx(6.8, abs=0.1)
    assert solve(4, -1)[1] == pytest.approx(6.9, abs=0.1)


def test_ordering_rule():
    """A pair the paper separates must be in its order; a pair it prints equal (row B's
    Gerber = none, 1.15e7) may fall either way."""
    assert table3.ordering_matches([1, 2, 3], [1.99e5, 6.07e5, 7.46e5])
    assert not table3.ordering_matches([1, 3, 2], [1.99e5, 6.07e5, 7.46e5])
    assert table3.ordering_matches([1, 3, 2], [9.95e6, 1.15e7, 1.15e7])
    assert table3.ordering_matches([1, 2, 3], [9.95e6, 1.15e7, 1.15e7])
    assert not table3.ordering_matches([3, 2, 1], [9.95e6, 1.15e7, 1.15e7])
    assert table3.ordering_matches([3, 2, 1], [9.62e6, 5.84e6, 5.57e6])


def test_lives_from_cycles_closed_form():
    """One cycle of amplitude sa about sm < 0 at every point, credit convention: the none,
    Goodman and Gerber lives are Nc (Sc / s)^m for s = sa, sa / (1 - x), sa / (1 + x^2)."""
    fat = load_scene(SCENE).fatigue
    sa, sm = 30e6, -40e6
    cycles = {n: np.array([[2 * sa, sm, 1.0]]) for n in table3.POINTS}
    lives = table3.lives_from_cycles(cycles, fat)
    x = sm / fat.Su
    want = [fat.Nc * (fat.Sc / s) ** fat.m for s in (sa / (1 - x), sa / (1 + x * x), sa)]
    np.testing.assert_allclose(lives, np.tile(want, (6, 1)), rtol=1e-12)
    r = table3.residuals(lives)
    assert r[0, 2] == pytest.approx(math.log10(want[2] / 7.46e5), rel=1e-12)
    inf = table3.residuals(np.full((6, 3), np.inf))
    assert np.all(inf == table3.CAP)


def test_assumptions_round_trip_through_the_scene():
    """apply() then current() gives back every value; the cycle keeps pose 2 installed."""
    sc = load_scene(SCENE)
    vals = {"fatigue.m": 6.1, "fatigue.Sc": 4.2e7, "clamp_x": -0.07, "clamp_z": 0.52,
            "clamp_angle": 0.3, "route_curvature": 2.5, "swing": 0.65, "pose2_at": 0.4}
    new = paper_fit.apply(sc, vals)
    for k, v in vals.items():
        assert paper_fit.current(new, k) == pytest.approx(v, abs=1e-12)
    p = [x[0] for x in new.trajectory.positions]
    assert p[0] == p[2] == p[4] and p[1] - p[0] == pytest.approx(0.39)   # pose 3
    assert p[3] - p[0] == pytest.approx(-0.26)                            # pose 1
    with pytest.raises(SceneError, match="unknown assumption"):
        paper_fit.fit_table3(sc, ["clamp_y"])
    bad = variant(sc, {"trajectory.positions": [[0.0], [0.3], [0.6], [0.3], [0.0]]})
    with pytest.raises(SceneError, match="cycle read from"):
        paper_fit.fit_table3(bad, ["fatigue.m"])


def test_fit_recovers_known_parameters_of_a_synthetic_table():
    """Reference: a Table 3 made by the model itself (1 s cycle) at m = 6.5, Sc = 45 MPa,
    swing = 0.55 rad, with 2 % noise on every life (seed 1); fitted from m = 8, Sc = 70
    MPa, swing = 0.45 (without the paper's constraints): each within 2 % of the truth and
    inside its 95 % interval.  The stress amplitude is near proportional to the swing, so Sc
    and swing are flagged as not identifiable together (|correlation| > 0.995) while m is
    not (the Table 3 fit reports the same pair)."""
    truth = {"fatigue.m": 6.5, "fatigue.Sc": 45e6, "swing": 0.55}
    # paper_robot.toml's route, independent of the shipped fit
    base = paper_fit.apply(variant(load_scene(SCENE), FAST), {
        "clamp_x": -0.05, "clamp_z": 0.5, "clamp_angle": 0.0, "route_curvature": 0.0,
        "pose2_at": 0.5, "swing": 0.6})
    sc_true = paper_fit.apply(base, truth)
    cycles, _ = table3.run_cycles(sc_true)
    rng = np.random.default_rng(1)
    target = (np.log10(table3.lives_from_cycles(cycles, sc_true.fatigue))
              + np.log10(1 + 0.02 * rng.standard_normal((6, 3))))
    start = paper_fit.apply(base, {"fatigue.m": 8.0, "fatigue.Sc": 70e6, "swing": 0.45})
    rep = paper_fit.fit_table3(start, list(truth), max_sims=40, target=target,
                               constrain=False)
    assert rep["converged"], rep["message"]
    assert rep["simulations"] <= 40
    for k, v in truth.items():
        f = rep["fitted"][k]
        assert f["value"] == pytest.approx(v, rel=0.02), k
        assert f["ci95"][0] <= v <= f["ci95"][1], (k, f)
    assert rep["not_identifiable"] == [["fatigue.Sc", "swing"]]


def test_best_sn_recovers_a_known_line():
    """Reference: a Table 3 made in closed form from two cycles a point (amplitudes and
    means differing, so m is identifiable) at m = 6.5, Sc = 45 MPa; best_sn from m = 8,
    Sc = 70 MPa returns both (m by a scalar search, Sc in closed form), and Sc alone at
    m = 6.5."""
    fat = load_scene(SCENE).fatigue
    rng = np.random.default_rng(3)
    cycles = {n: np.array([[rng.uniform(20e6, 60e6), rng.uniform(-30e6, 30e6), 1.0],
                           [rng.uniform(60e6, 90e6), rng.uniform(-30e6, 30e6), 2.0]])
              for n in table3.POINTS}
    from dataclasses import replace
    target = np.log10(table3.lives_from_cycles(cycles, replace(fat, m=6.5, Sc=45e6)))
    got = paper_fit.best_sn(cycles, replace(fat, m=8.0, Sc=70e6),
                            ["fatigue.m", "fatigue.Sc"], target)
    assert got["fatigue.m"] == pytest.approx(6.5, abs=2e-3)
    assert got["fatigue.Sc"] == pytest.approx(45e6, rel=2e-3)
    got = paper_fit.best_sn(cycles, replace(fat, m=6.5, Sc=70e6), ["fatigue.Sc"], target)
    assert got == {"fatigue.Sc": pytest.approx(45e6, rel=1e-9)}


def test_random_starts_are_seeded_and_put_the_bracket_on_the_arm():
    """draw_starts: the same seed gives the same draws, another seed others; every draw is
    inside the bounds, its swing at least MIN_SWING, its bracket in BRACKET_BOX."""
    sc = load_scene(SCENE)
    names = ["fatigue.m", "clamp_x", "clamp_z", "clamp_angle", "route_curvature", "swing",
             "pose2_at"]
    d = paper_fit.draw_starts(sc, names, 20, seed=5)
    assert d == paper_fit.draw_starts(sc, names, 20, seed=5)
    assert d != paper_fit.draw_starts(sc, names, 20, seed=6)
    (lo, hi), off = paper_fit.BRACKET_BOX
    for v in d:
        assert "fatigue.m" not in v and len(v) == 6
        for k, x in v.items():
            assert paper_fit.ASSUMPTIONS[k].low <= x <= paper_fit.ASSUMPTIONS[k].high
        assert v["swing"] >= paper_fit.MIN_SWING
        b = paper_fit.bracket_on_arm(paper_fit.apply(sc, v))
        assert lo <= b[0] <= hi and abs(b[2]) <= off


def test_random_starts_pick_a_draw_in_the_right_basin():
    """Reference: a Table 3 made by the model itself (1 s cycle) at pose2_at = 0.2, where
    every mean has the sign of its stress at pose 3.  From pose2_at = 0.8 (every mean's
    sign the other way: the order of the methods wrong in all six rows) with 8 random
    starts (seed 1): the local fit starts from a draw (the scene's own value ranks last,
    0 rows in order), and ends with pose2_at within 0.02 of the truth and all six rows in
    the target's order."""
    base = paper_fit.apply(variant(load_scene(SCENE), FAST), {
        "clamp_x": -0.05, "clamp_z": 0.5, "clamp_angle": 0.0, "route_curvature": 0.0,
        "swing": 0.6})
    truth = paper_fit.apply(base, {"pose2_at": 0.2})
    cycles, _ = table3.run_cycles(truth)
    target = np.log10(table3.lives_from_cycles(cycles, truth.fatigue))
    start = paper_fit.apply(base, {"pose2_at": 0.8})
    c0, _ = table3.run_cycles(start)
    assert paper_fit.rows_in_order(table3.lives_from_cycles(c0, start.fatigue), target) == 0
    rep = paper_fit.fit_table3(start, ["pose2_at"], max_sims=30, target=target,
                               constrain=False, starts=8, seed=1)
    draws = [d["pose2_at"] for d in paper_fit.draw_starts(start, ["pose2_at"], 8, seed=1)]
    f = rep["fitted"]["pose2_at"]
    assert f["start"] in draws and f["start"] < 0.5, (f, draws)
    assert f["value"] == pytest.approx(0.2, abs=0.02)
    lives = np.array([[c["model"] for c in rep["comparison"]["cells"] if c["point"] == n]
                      for n in table3.POINTS])
    assert paper_fit.rows_in_order(lives, target) == 6
    assert rep["draws"] == 8 and rep["simulations"] >= 8


def _readme_table():
    """The README's Table 3 comparison: {(point, method): (paper, model)}."""
    text = (ROOT / "README.md").read_text()
    block = text[text.index("<!-- table3:begin -->"):text.index("<!-- table3:end -->")]
    rows = {}
    for m in re.finditer(r"^\|\s*([A-F])\s*\|\s*(elem\d_\w+)\s*\|\s*(\w+)\s*\|\s*([\d.e+-]+)"
                         r"\s*\|\s*([\d.e+-]+)\s*\|", block, re.M):
        rows[(m.group(2), m.group(3))] = (float(m.group(4)), float(m.group(5)))
    return rows


def test_shipped_scene_reproduces_the_readme_table():
    """The shipped scenes/paper_table3.toml gives the README's 18 lives (to their 3
    printed digits), the rms the README states, and the paper's order of the three methods
    in all six rows (the issue's hard goal; the rms goal, < 0.3, is not reached: README)."""
    sc = load_scene(SCENE)
    cycles, _ = table3.run_cycles(sc)
    cmp = table3.compare(table3.lives_from_cycles(cycles, sc.fatigue))
    printed = _readme_table()
    assert len(printed) == 18
    for c in cmp["cells"]:
        paper, model = printed[(c["point"], c["method"])]
        assert paper == pytest.approx(c["paper"], rel=1e-12)
        assert model == pytest.approx(c["model"], rel=6e-3), c
    text = (ROOT / "README.md").read_text()
    assert cmp["ordering"] == dict.fromkeys("ABCDEF", True), cmp["ordering"]
    assert f"rms of log10(life) over the 18 cells {cmp['rms_log10']:.3f}" in text
    assert "the paper's order in 6/6 rows" in text


def test_table3_command(tmp_path):
    """``cable-sim table3`` prints all 18 cells and the rms; --json has them."""
    rc, out, err = cli("table3", str(SCENE), "--converged", "0", "--quiet")
    assert rc == 0, err
    assert out.count("elem") == 18 and "rms of log10(life) over 18 cells" in out
    rc, out, err = cli("table3", str(SCENES / "cantilever_swing.toml"), "--quiet")
    assert rc == 2 and "elem1_top" in err


def _slopes(scene, dtheta=0.01):
    """Axial stress per radian at the six points (Pa / rad, before the stress factor) for a
    slow turn of the arm by ``dtheta`` from the installed pose (linear response)."""
    sc = variant(scene, {"trajectory.times": [0.0, 0.5], "trajectory.positions": [[0.0],
                                                                                   [dtheta]],
                         "fatigue.quantity": "axial_stress", "fatigue.closed": False,
                         "solver.error_estimate": "none"})
    from cable_sim.runs.job import run_job
    res = run_job(sc, life=True)
    c = res.columns
    s = np.array([c[f"counted:{n}"][-1] - c[f"counted:{n}"][0] for n in table3.POINTS])
    return s / dtheta


def _bending_axial(s):
    """Bending (top - bottom) / 2 and axial (top + bottom) / 2 parts per element."""
    return (s[0::2] - s[1::2]) / 2, (s[0::2] + s[1::2]) / 2


def test_straight_route_element_curvatures_lie_on_a_line():
    """Reference: beam statics.  A cable loaded only at its ends carries a moment linear in
    arc length; with three ANCF 3243 elements each element's bending strain is one number
    (its section gradients are linear along it), so the three lie on a line: M1 - 2 M2 + M3
    = 0 (measured within 6 % of the largest).  Table 3's pattern, bending +0.16, -0.82,
    -0.81 (README, m = 7, each surface's sign that of its mean), is 1.0 off that line, 1.2
    times its largest value."""
    sc = paper_fit.apply(load_scene(SCENE), {"clamp_x": -0.225, "clamp_z": 0.495,
                                              "clamp_angle": 0.0, "route_curvature": 0.0})
    M, N = _bending_axial(_slopes(sc))
    assert abs(M[0] - 2 * M[1] + M[2]) < 0.06 * np.abs(M).max()
    paper = np.array([0.16, -0.82, -0.81])
    assert abs(paper[0] - 2 * paper[1] + paper[2]) / np.abs(paper).max() > 1.2


def test_curved_route_bends_the_pattern_only_with_a_large_axial_part():
    """A curved route (curvature -4 1/m, leaving the clamp upwards) placed so that the
    element bending is exactly Table 3's pattern (+1, -1, -1: the clamp position solved
    from three runs, the response being affine in it) carries an axial stress of at least
    0.4 of the bending in every element: Table 3's amplitudes read without their means'
    signs (element 1 bent, axial 0.06 to 0.19 of the bending) are out of reach too (read
    with them, element 1 is carried by its tension instead: README)."""
    base = paper_fit.apply(load_scene(SCENE), {"clamp_angle": math.pi / 2,
                                               "route_curvature": -4.0})
    c0, h = np.array([-0.15, 0.2]), 0.04
    runs = [c0, c0 + [h, 0.0], c0 + [0.0, h]]
    MN = [_bending_axial(_slopes(paper_fit.apply(base, {"clamp_x": x, "clamp_z": z})))
          for x, z in runs]
    M0, Mx, Mz = MN[0][0], (MN[1][0] - MN[0][0]) / h, (MN[2][0] - MN[0][0]) / h
    A = np.array([[Mx[0] + Mx[1], Mz[0] + Mz[1]], [Mx[1] - Mx[2], Mz[1] - Mz[2]]])
    d = np.linalg.solve(A, -np.array([M0[0] + M0[1], M0[1] - M0[2]]))
    x, z = c0 + d
    M, N = _bending_axial(_slopes(paper_fit.apply(base, {"clamp_x": x, "clamp_z": z})))
    np.testing.assert_allclose(M / M[0], [1.0, -1.0, -1.0], atol=0.05)
    assert np.all(np.abs(N / M) > 0.4), N / M
