"""``fatigue.compressive_mean`` from the scene to the life: the key reaches every counter
(the batch life table, the streaming accumulator of the node, ``cable-sim fatigue``).

Reference: one cycle counted by hand, range 2 sa about a mean sm < 0, on a Basquin line:
``N = Nc (Sc / sigma_ar)^m`` with ``sigma_ar`` the formula of the docs (Goodman
``sa / (1 - sm/Su)``, Gerber ``sa / (1 + (sm/Su)^2)``) or ``sa`` without credit.
"""

import json

import numpy as np
import pytest

from cable_sim.fatigue.accumulator import DamageAccumulator
from cable_sim.fatigue.assessment import life_table
from cable_sim.runs.life import make_curve, material
from cable_sim.scene import load_scene, variant
from tests.cli.conftest import SCENES, cli, inputs  # noqa: F401 (fixture)

SA, SM = 20e6, -46e6          # Pa, after the stress factor


def _scene(mode):
    sc = load_scene(SCENES / "paper_robot.toml")
    return variant(sc, {"fatigue.compressive_mean": mode, "fatigue.stress_factor": 1.0})


def _by_hand(fat, sigma_ar):
    return fat.Nc * (fat.Sc / sigma_ar) ** fat.m


@pytest.mark.parametrize("mode", ["tension_only", "credit"])
def test_scene_key_reaches_the_life_table(mode):
    fat = _scene(mode).fatigue
    assert material(fat)["compressive_mean"] == mode
    x = SM / fat.Su
    # one closed cycle between SM - SA and SM + SA
    t = np.array([0.0, 1.0, 2.0])
    s = np.array([[SM - SA], [SM + SA], [SM - SA]])
    res = life_table(t, s, ["p"], make_curve(fat), fat.methods, material(fat), closed=True)
    life = res["life_repeats"]["p"]
    credit = mode == "credit"
    assert life["none"] == pytest.approx(_by_hand(fat, SA), rel=1e-12)
    assert life["goodman"] == pytest.approx(_by_hand(fat, SA / (1 - x) if credit else SA),
                                            rel=1e-12)
    assert life["gerber"] == pytest.approx(_by_hand(fat, SA / (1 + x * x) if credit else SA),
                                           rel=1e-12)


def test_streaming_accumulator_credits_as_the_batch_count():
    """The node's accumulator with the credit convention equals the batch count."""
    fat = _scene("credit").fatigue
    rng = np.random.default_rng(3)
    s = (np.cumsum(rng.normal(size=(400, 2)), axis=0) * 2e6 - 30e6)
    acc = DamageAccumulator(2, make_curve(fat), fat.methods, material(fat))
    for block in np.array_split(s, 7):
        acc.push(block)
    t = np.arange(len(s), dtype=float)
    res = life_table(t, s, ["a", "b"], make_curve(fat), fat.methods, material(fat))
    for m in fat.methods:
        np.testing.assert_allclose(acc.damage()[m],
                                   [res["damage_per_repeat"][n][m] for n in "ab"], rtol=1e-12)


def test_default_is_tension_only():
    sc = load_scene(SCENES / "cantilever_swing.toml")
    assert sc.fatigue.compressive_mean == "tension_only"


def test_fatigue_command_option_and_scene(inputs):
    """``cable-sim fatigue --compressive-mean credit`` (and a scene with the key) lengthens
    the Goodman life of a compressive history; the option overrides the scene."""
    (inputs / "h.csv").write_text("t,s\n0,-60e6\n1,-20e6\n2,-60e6\n")
    base = ["fatigue", "h.csv", "--column", "s", "--basquin", "m=7,Sc=50e6,Nc=1e6",
            "--Su", "230e6", "--repeating", "--json"]
    rc, out, err = cli(*base)
    assert rc == 0, err
    clip = json.loads(out)["life_repeats"]
    rc, out, err = cli(*base, "--compressive-mean", "credit")
    assert rc == 0, err
    cred = json.loads(out)["life_repeats"]
    assert clip["goodman"] == pytest.approx(clip["none"], rel=1e-12)
    assert cred["goodman"] == pytest.approx(clip["none"] * (1 + 40e6 / 230e6) ** 7, rel=1e-12)
    assert cred["gerber"] == pytest.approx(clip["none"] * (1 + (40e6 / 230e6) ** 2) ** 7,
                                           rel=1e-12)
    rc, out, err = cli("fatigue", "h.csv", "--column", "s", "--compressive-mean", "sometimes",
                       "--basquin", "m=7,Sc=50e6,Nc=1e6")
    assert rc == 2 and "compressive" in err
