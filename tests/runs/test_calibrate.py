"""Calibration of stiffness and damping from a clamped-cable release test."""

from pathlib import Path

import numpy as np
import pytest

from cable_sim.io.errors import InputError
from cable_sim.io.tables import Measured, read_measured
from cable_sim.runs.calibrate import calibrate, simulate_displacements
from cable_sim.scene import load_scene

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "clamped_release.toml"
SHORT = ["scene.duration=0.3", "cable.elements=3"]


def _synthetic(true_E, true_tau, noise, seed=1):
    sc = load_scene(SCENE, SHORT + [f"cable.youngs_modulus={true_E}",
                                    f"cable.shear_modulus={true_E / 2}",
                                    f"cable.damping={true_tau}"])
    t = np.arange(0.0, 0.3 + 1e-9, 0.002)
    cols = [("tip", 0.3, 2), ("mid", 0.15, 2)]
    d = simulate_displacements(sc, Measured(t, np.zeros((len(t), 2)), cols))
    rng = np.random.default_rng(seed)
    return Measured(t, d * (1 + noise * rng.standard_normal(d.shape)), cols)


def test_fit_recovers_stiffness_and_damping_from_noisy_data():
    """Reference: the known E and Kelvin-Voigt time of synthetic data with 1 % noise;
    E within 1 %, damping within 10 %, and the 95 % intervals contain both."""
    meas = _synthetic(3.2e8, 1.5e-3, 0.01)
    scene = load_scene(SCENE, SHORT)             # starts from E = 4e8, tau = 2e-3
    rep = calibrate(scene, meas, ["youngs_modulus", "damping"])
    E, tau = rep["fitted"]["cable.youngs_modulus"], rep["fitted"]["cable.damping"]
    assert rep["converged"]
    assert E["value"] == pytest.approx(3.2e8, rel=0.01)
    assert tau["value"] == pytest.approx(1.5e-3, rel=0.10)
    assert E["ci95"][0] <= 3.2e8 <= E["ci95"][1]
    assert tau["ci95"][0] <= 1.5e-3 <= tau["ci95"][1]
    assert rep["not_identifiable"] == []
    assert "youngs_modulus = " in rep["scene_fragment"]


def test_stiffness_and_density_are_reported_as_not_identifiable_together():
    """Reference: released from a held tip displacement, a clamped cable's free motion
    and sag depend on E and rho only through
    E / rho (Euler-Bernoulli: omega^2 ~ E I / (rho A L^4), sag ~ rho g A L^4 / (E I)), so
    the two cannot both be identified from displacements."""
    meas = _synthetic(3.2e8, 1.5e-3, 0.01)
    scene = load_scene(SCENE, SHORT)
    rep = calibrate(scene, meas, ["youngs_modulus", "density"], max_sims=60)
    assert ["cable.youngs_modulus", "cable.density"] in rep["not_identifiable"]
    assert abs(rep["correlation"]["cable.youngs_modulus"]["cable.density"]) > 0.995


@pytest.mark.parametrize("body, needle", [
    ("t,tip@0.3:z\n0,0\n", "too few"),
    ("t,tip@0.3:z\n0,0\n0.1,nan\n0.2,0\n0.3,0\n0.4,0\n", "line 3, column 'tip@0.3:z': nan is not finite"),
    ("t,tip@0.3:z\n0,0\n0.2,0\n0.1,0\n0.3,0\n0.4,0\n", "line 4: time is not increasing"),
    ("t,tip@0.5:z\n0,0\n0.1,0\n0.2,0\n0.3,0\n0.4,0\n", "off the cable"),
    ("t,tip\n0,0\n", "must be named"),
])
def test_bad_measured_data_is_a_clear_error(tmp_path, body, needle):
    """Too few samples, NaN, non-monotonic time, a point off the cable, a bad header."""
    p = tmp_path / "m.csv"
    p.write_text(body)
    with pytest.raises(InputError, match=needle):
        read_measured(p, length=0.3, min_samples=5)


def test_shipped_measured_example_reads():
    """The shipped synthetic example (documented as such in its header) is valid input."""
    m = read_measured(ROOT / "scenes" / "clamped_release_measured.csv", 0.3)
    assert [c[0] for c in m.columns] == ["tip", "mid"] and len(m.t) > 100
