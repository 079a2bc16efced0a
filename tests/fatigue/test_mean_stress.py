"""Mean-stress corrections against their formulas written out by hand."""

import math
import warnings

import numpy as np
import pytest

from cable_sim.fatigue import MEAN_STRESS_METHODS, equivalent_amplitude

SU, SY, SF, GAMMA = 216e6, 48e6, 500e6, 0.6
PARAMS = {"Su": SU, "Sy": SY, "sigma_f": SF, "gamma": GAMMA}


def _by_hand(method, sa, sm):
    """The textbook formula for one cycle (Dowling 2013, ch. 9), compression per the docs."""
    smax = sm + sa
    if method == "none":
        return sa
    if method == "goodman":
        return sa / (1 - max(sm, 0) / SU)
    if method == "gerber":
        return sa / (1 - (max(sm, 0) / SU) ** 2)
    if method == "soderberg":
        return sa / (1 - max(sm, 0) / SY)
    if method == "morrow":
        return sa / (1 - sm / SF)
    if method == "swt":
        return math.sqrt(smax * sa) if smax > 0 else 0.0
    if method == "walker":
        return smax ** (1 - GAMMA) * sa**GAMMA if smax > 0 else 0.0
    raise AssertionError(method)


@pytest.mark.parametrize("method", MEAN_STRESS_METHODS)
@pytest.mark.parametrize("sm", [-30e6, 0.0, 10e6, 40e6])
def test_formulas(method, sm):
    """Each method equals its formula, tensile, zero and compressive means."""
    sa = 20e6
    got = equivalent_amplitude(sa, sm, method, **PARAMS)
    assert isinstance(got, float)
    assert got == pytest.approx(_by_hand(method, sa, sm), rel=1e-14)


def test_compressive_mean_treatment():
    """Goodman/Gerber/Soderberg ignore compression, Morrow credits it, SWT/Walker use sigma_max."""
    sa, sm = 20e6, -60e6
    for method in ("goodman", "gerber", "soderberg"):
        assert equivalent_amplitude(sa, sm, method, **PARAMS) == sa
    assert equivalent_amplitude(sa, sm, "morrow", **PARAMS) < sa
    assert equivalent_amplitude(sa, sm, "swt") == 0.0  # sigma_max = -40 MPa
    assert equivalent_amplitude(sa, sm, "walker", gamma=GAMMA) == 0.0


def test_walker_with_half_is_swt():
    """Walker with gamma = 1/2 is SWT (Walker 1970; Dowling et al. 2009)."""
    sa, sm = np.array([10e6, 30e6]), np.array([5e6, 50e6])
    np.testing.assert_allclose(equivalent_amplitude(sa, sm, "walker", gamma=0.5),
                               equivalent_amplitude(sa, sm, "swt"), rtol=1e-14)


def test_mean_at_or_beyond_strength_is_failure_without_warnings():
    """Mean >= Su (Sy, sigma_f') gives an infinite amplitude, with no NaN and no warning."""
    sm = np.array([SU, 2 * SU, 10 * SU])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for method in ("goodman", "gerber"):
            assert np.all(equivalent_amplitude(10e6, sm, method, Su=SU) == np.inf)
        assert np.all(equivalent_amplitude(10e6, [SY, SU], "soderberg", Sy=SY) == np.inf)
        assert equivalent_amplitude(10e6, SF, "morrow", sigma_f=SF) == np.inf
        assert equivalent_amplitude(0.0, SU, "goodman", Su=SU) == np.inf


def test_broadcasting():
    """Amplitudes and means broadcast; shapes follow numpy's rules."""
    out = equivalent_amplitude(np.full((3, 1), 10e6), np.linspace(0, 50e6, 4), "goodman", Su=SU)
    assert out.shape == (3, 4)


def test_bad_input():
    """Unknown methods, missing parameters, negative amplitudes and NaN are rejected."""
    with pytest.raises(ValueError, match="unknown"):
        equivalent_amplitude(1.0, 0.0, "smith")
    with pytest.raises(ValueError, match="needs Su"):
        equivalent_amplitude(1.0, 0.0, "goodman")
    with pytest.raises(ValueError, match="needs Sy"):
        equivalent_amplitude(1.0, 0.0, "soderberg", Su=SU)
    with pytest.raises(ValueError, match="gamma"):
        equivalent_amplitude(1.0, 0.0, "walker", gamma=1.5)
    with pytest.raises(ValueError, match=">= 0"):
        equivalent_amplitude(-1.0, 0.0, "none")
    with pytest.raises(ValueError, match="NaN"):
        equivalent_amplitude(1.0, np.nan, "none")


def _credit_by_hand(method, sa, sm):
    """The formulas carried into compression (``compressive_mean = "credit"``): Goodman's
    and Soderberg's lines as written, Gerber's parabola mirrored, 1 + (sm/Su)^2 (the
    convention of FE-Fatigue's plain Goodman and Gerber that Yoon et al. 2008 Table 3 shows)."""
    if method == "goodman":
        return sa / (1 - sm / SU)
    if method == "gerber":
        return sa / (1 - (sm / SU) ** 2) if sm >= 0 else sa / (1 + (sm / SU) ** 2)
    if method == "soderberg":
        return sa / (1 - sm / SY)
    return _by_hand(method, sa, sm)


@pytest.mark.parametrize("method", MEAN_STRESS_METHODS)
@pytest.mark.parametrize("sm", [-60e6, -30e6, 0.0, 10e6, 40e6])
def test_credit_formulas(method, sm):
    """compressive_mean = "credit" equals the carried-over formula; tensile means and the
    other methods are the same as with the default."""
    sa = 20e6
    got = equivalent_amplitude(sa, sm, method, compressive_mean="credit", **PARAMS)
    assert got == pytest.approx(_credit_by_hand(method, sa, sm), rel=1e-14)
    if sm >= 0 or method not in ("goodman", "gerber", "soderberg"):
        assert got == equivalent_amplitude(sa, sm, method, **PARAMS)


def test_credit_closed_form_values():
    """Round numbers: sm = -Su/2 gives Goodman sa / 1.5 and Gerber sa / 1.25; sm = -Sy
    gives Soderberg sa / 2 (no static failure on the compressive side, however large)."""
    sa = 30e6
    assert equivalent_amplitude(sa, -SU / 2, "goodman", Su=SU,
                                compressive_mean="credit") == pytest.approx(20e6, rel=1e-15)
    assert equivalent_amplitude(sa, -SU / 2, "gerber", Su=SU,
                                compressive_mean="credit") == pytest.approx(24e6, rel=1e-15)
    assert equivalent_amplitude(sa, -SY, "soderberg", Sy=SY,
                                compressive_mean="credit") == pytest.approx(15e6, rel=1e-15)
    big = equivalent_amplitude(sa, np.array([-SU, -10 * SU]), "gerber", Su=SU,
                               compressive_mean="credit")
    np.testing.assert_allclose(big, [sa / 2, sa / 101], rtol=1e-15)


def test_credit_life_ratios_of_table3_row_c():
    """One cycle at sm = -0.083 Su on a Basquin line of m = 6.85: Goodman and Gerber lives
    over the uncorrected are (1 + 0.083)^m = 1.727 and (1 + 0.083^2)^m = 1.048, the
    ratios of Yoon et al. (2008) Table 3 row C (9.62e6 / 5.57e6 and 5.84e6 / 5.57e6)."""
    from cable_sim.fatigue import BasquinCurve, miner_damage
    curve = BasquinCurve(m=6.85, Sc=50e6, Nc=1e6)
    cyc = [[2 * 20e6, -0.083 * SU, 1.0]]
    life = {m: 1 / miner_damage(cyc, curve, m, Su=SU, compressive_mean="credit")
            for m in ("goodman", "gerber", "none")}
    assert life["goodman"] / life["none"] == pytest.approx(9.62e6 / 5.57e6, rel=0.01)
    assert life["gerber"] / life["none"] == pytest.approx(5.84e6 / 5.57e6, rel=0.01)
    default = 1 / miner_damage(cyc, curve, "goodman", Su=SU)
    assert default == pytest.approx(life["none"], rel=1e-14)


def test_bad_compressive_mean():
    with pytest.raises(ValueError, match="compressive_mean"):
        equivalent_amplitude(1.0, -1.0, "goodman", Su=SU, compressive_mean="ignore")
