"""Several cables and cable-to-cable joints through a dummy body (paper Sec. 3)."""

import numpy as np
import pytest

from cable_sim.mechanics.cable import ChainShape
from cable_sim.runs.simulate import simulate
from cable_sim.scene import SceneError, load_scene

from tests.helpers import E, H, I_BEND, L, RHO, W, paper_cable

TWO = """
[scene]
kind = "{kind}"
duration = 0.3
gravity = [0.0, 0.0, -9.81]
[cable]
length = 0.15
elements = 4
width = 0.02
height = 0.02
density = 4200.0
youngs_modulus = 4.0e8
shear_modulus = 2.0e8
[[cables]]
length = 0.15
elements = 4
origin = [{x2}, 0.0, 0.0]
[[cable_joints]]
a = [0, "end"]
b = [1, "start"]
[clamp]
mode = "full"
[solver]
error_estimate = "none"
"""


def _scene(tmp_path, kind="static", x2=0.15, element="ancf3243"):
    p = tmp_path / "two.toml"
    p.write_text(TWO.format(kind=kind, x2=x2))
    return load_scene(p, [f"cable.element=\"{element}\""])


@pytest.mark.parametrize("element, bodies", [("ancf3243", 1), ("ancf_cable", 0)])
def test_two_cables_joined_bend_like_one(tmp_path, element, bodies):
    """Reference: q L^4 / (8 E I) and the same cantilever as one 8-element cable; the
    paper's cable-to-cable coupling (a dummy body bracket-jointed to both ends; for an
    element without section vectors, equal positions and tangents) must carry moment and
    shear: the joined cable sags within 0.5 % of the continuous one."""
    two, sim, _ = simulate(_scene(tmp_path, element=element))
    one, _, _ = simulate(load_scene(tmp_path.parent / tmp_path.name / "two.toml",
                                    ["cables=[]", "cable_joints=[]", "cable.length=0.3",
                                     "cable.elements=8", f"cable.element=\"{element}\""]))
    w_two, w_one = -two["tip_position_m"][2], -one["tip_position_m"][2]
    w_ref = RHO * W * H * 9.81 * L**4 / (8 * E * I_BEND)
    assert len(sim.cable.chains) == 2 and sim.cable.n_elements == 8
    assert len(sim.model.parts) == bodies       # the dummy body, or none
    assert w_two == pytest.approx(w_one, rel=5e-3)
    assert w_two == pytest.approx(w_ref, rel=0.01)
    assert two["max_constraint_violation"] < 1e-9


@pytest.mark.parametrize("element", ["ancf3243", "ancf_cable"])
def test_joined_cables_swing_dynamically(tmp_path, element):
    """The joined cable released under gravity moves as one (tip close to the continuous
    cable's after 0.3 s) and keeps the joint closed."""
    two, sim, st = simulate(_scene(tmp_path, "dynamic", element=element))
    one, _, _ = simulate(load_scene(tmp_path / "two.toml", ["cables=[]", "cable_joints=[]",
                                                            "cable.length=0.3",
                                                            "cable.elements=8",
                                                            f"cable.element=\"{element}\""]))
    assert np.allclose(two["tip_position_m"], one["tip_position_m"], atol=1e-4)
    a, b = sim.cable.node_offset(0, "end"), sim.cable.node_offset(1, "start")
    assert np.linalg.norm(st.q[a: a + 3] - st.q[b: b + 3]) < 1e-9


def test_cable_joint_ends_must_coincide(tmp_path):
    """A joint between ends that are apart in the reference is a clear scene error."""
    with pytest.raises(SceneError, match="apart"):
        simulate(_scene(tmp_path, x2=0.2))


def test_kernels_on_two_chains_equal_the_numpy_reference():
    """Reference: the numpy element path, on a mesh of two chains (no element across the
    break); and no force couples the two chains."""
    shapes = [ChainShape(0.2, 3), ChainShape(0.1, 2, origin=(0.0, 0.1, 0.0))]
    cab_nb = paper_cable(0, shapes=shapes, damping=0.01, kernels="numba")
    cab_np = paper_cable(0, shapes=shapes, damping=0.01, kernels="numpy")
    assert cab_nb.chains == [(0, 4), (4, 3)]
    rng = np.random.default_rng(5)
    q = cab_nb.q_ref + 0.02 * rng.standard_normal(cab_nb.n)
    v = rng.standard_normal(cab_nb.n)
    f1, K1, C1 = cab_nb.internal_force_jacobians(q, v)
    f2, K2, C2 = cab_np.internal_force_jacobians(q, v)
    np.testing.assert_allclose(f1, f2, rtol=1e-11, atol=1e-9 * np.abs(f2).max())
    np.testing.assert_allclose(K1, K2, rtol=1e-11, atol=1e-10 * np.abs(K2).max())
    Kd = cab_nb.scatter_dense(K1)
    assert np.all(Kd[: 48, 48:] == 0.0)       # chain 0's nodes never see chain 1's
    q2 = q.copy()
    q2[48:] = cab_nb.q_ref[48:]               # chain 1 undeformed: no force on it
    assert np.max(np.abs(cab_nb.internal_force(q2)[48:])) < 1e-6
