"""Penalty contact: the compiled kernel against the numpy reference, its Jacobians against
finite differences, a cable draped over a cylinder against statics, energy in a drop."""

import math
import re

import numpy as np
import pytest

from cable_sim.mechanics.forces.contact import ContactShape, PenaltyContact
from cable_sim.mechanics.frames import FixedFrame
from cable_sim.mechanics.routing import ElementMaps
from cable_sim.runs.build import build
from cable_sim.runs.simulate import installed_state
from tests.dress.helpers import routed

CYL = {"kind": "cylinder", "radius": 0.1, "length": 0.4, "rpy": [math.pi / 2, 0.0, 0.0]}


class Spinning:
    """A frame turning about z at a constant rate (for the friction Jacobians)."""

    def state(self, t):
        from cable_sim.mechanics.frames import FrameState
        return FrameState(np.array([0.01, 0.02, 0.0]), np.eye(3), np.array([0.1, 0.0, 0.0]),
                          np.array([0.0, 0.3, 1.0]), np.zeros(3), np.zeros(3))


def _contact(kernels, friction=0.3, damping=5.0):
    sc = routed([{"name": "a", "s": 0.0}], length=0.6, elements=6)
    sim = build(sc)
    shapes = [ContactShape(k, radius=0.08, length=0.2, size=(0.2, 0.1, 0.16), frame=fr,
                           p=np.array([0.3, 0.0, -0.07]), R=np.eye(3))
              for k, fr in (("sphere", FixedFrame()), ("capsule", Spinning()),
                            ("cylinder", Spinning()), ("box", FixedFrame()))]
    fe = PenaltyContact(sim.cable, ElementMaps(sim.cable), shapes, 0.005, 1e5, damping,
                        friction, 0.05, points=5, kernels=kernels)
    rng = np.random.default_rng(7)
    q = sim.model.q0 + 0.01 * rng.standard_normal(sim.model.n)
    v = 0.2 * rng.standard_normal(sim.model.n)
    return fe, q, v


def test_compiled_contact_equals_the_numpy_reference():
    """Reference: the vectorised numpy kernel (every shape kind, friction and damping)."""
    a, q, v = _contact("numba")
    b, _, _ = _contact("numpy")
    fa = a.evaluate(q, v, 0.3)
    fb = b.evaluate(q, v, 0.3)
    assert np.abs(fa[0]).max() > 0          # some points are in contact
    for x, y in zip(fa, fb):
        assert np.allclose(x, y, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("friction", [0.0, 0.3])
def test_contact_jacobians_match_finite_differences(friction):
    """Reference: central differences of the generalized force in q and v."""
    fe, q, v = _contact("numba", friction)
    Q, rows, cols, K, C = fe.jacobians(q, v, 0.3)
    n = len(q)
    Kd, Cd = np.zeros((n, n)), np.zeros((n, n))
    np.add.at(Kd, (rows, cols), K)
    np.add.at(Cd, (rows, cols), C)
    h = 1e-8
    for c in range(n):
        dq = np.zeros(n)
        dq[c] = h
        dK = -(fe.forces(q + dq, v, 0.3) - fe.forces(q - dq, v, 0.3)) / (2 * h)
        # velocities: a larger step (the force is smooth in v on the scale of the slip
        # speed, 0.05 m/s), above the round-off of forces of hundreds of N
        dC = -(fe.forces(q, v + 1e3 * dq, 0.3) - fe.forces(q, v - 1e3 * dq, 0.3)) / (2e3 * h)
        assert np.allclose(Kd[:, c], dK, atol=1e-5 * np.abs(K).max())
        assert np.allclose(Cd[:, c], dC, atol=1e-5 * max(np.abs(C).max(), 1e-9))


def test_cable_over_a_cylinder_presses_it_with_the_end_tensions():
    """Reference: statics. A 1 m cable pinned at its middle on top of a cylinder (radius
    0.1 m, axis y), both ends pulled down by T = 5 N (constant-force springs far below), no
    gravity: the contact forces sum to 2 T downwards within 2 % (the pin carries the rest), the pressure on the wrapped arc is T / (R + r) within 5 % (measured 4 % low), and no point penetrates more than
    the stated tolerance (a tenth of the thickness)."""
    T, R, r, k = 5.0, 0.1, 0.005, 1e6
    # the pin where the contact's own equilibrium puts the cable (the penetration that
    # carries the pressure T / (R + r)): elsewhere it would carry that pressure itself
    sink = T / (R + r) / k
    sc = routed([{"name": "top", "s": 0.5, "mode": "pinned",
                  "position": [0.0, 0.0, R + r - sink]}],
                length=1.0, elements=40,
                springs=[{"name": "left", "s": 0.0, "law": "constant", "preload": T,
                          "position": [-R - r, 0.0, -100.0]},
                         {"name": "right", "s": 1.0, "law": "constant", "preload": T,
                          "position": [R + r, 0.0, -100.0]}],
                contact={"enabled": True, "stiffness": k, "points": 4}, shapes=[CYL])
    sim = build(sc)
    st = installed_state(sc, sim)
    fe = sim.contact
    f, _, _, gap, sf = fe.evaluate(st.q, None, 0.0)
    total = sf.sum(axis=0)                      # force on the cable from the cylinder
    assert total[2] == pytest.approx(2 * T, rel=0.02)
    assert abs(total[0]) < 0.02 * T
    assert gap.max() < 0.1 * 2 * r
    x, _ = fe.points(st.q, None)
    top = (x[:, 2] > 0.05) & (np.abs(x[:, 0]) > 0.02) & (np.abs(x[:, 0]) < 0.07)  # off pin, ends
    share = fe.k[top] / k                       # the length each point stands for
    assert share == pytest.approx(1.0 / 40 / 5)  # 25 mm elements, points 5 mm apart (radius)
    per_length = np.linalg.norm(f[top], axis=1) / share
    assert np.median(per_length) == pytest.approx(T / (R + r), rel=0.05)   # measured -4 %


@pytest.mark.parametrize("elements, spacing, points", [(8, 0.0, 25), (8, 0.05, 4), (40, 0.0, 5),
                                                       (40, 0.02, 4)])
def test_contact_points_are_spaced_along_the_cable_not_per_element(elements, spacing, points):
    """Reference: the rule ``max(contact.points, ceil(l_e / spacing))`` (spacing 0: the
    radius, 5 mm): a 1 m cable on 8 or 40 elements is sampled as finely, so the patch where
    it rests on a link is resolved on a coarse mesh as on a fine one (3 points per 0.105 m
    element moved the KR16 bracket's axial force 9 N against 32 elements)."""
    sc = routed([{"name": "top", "s": 0.5, "mode": "pinned", "position": [0.0, 0.0, 0.2]}],
                length=1.0, elements=elements,
                contact={"enabled": True, "stiffness": 1e6, "points": 4, "spacing": spacing},
                shapes=[CYL])
    fe = build(sc).contact
    assert len(fe.element) == elements * points
    assert fe.k == pytest.approx(1e6 / elements / points)


@pytest.mark.parametrize("kernels, duration, expect", [("auto", 10.0, "numba"),
                                                       ("auto", 0.001, "numpy"),
                                                       ("numpy", 10.0, "numpy")])
def test_contact_runs_the_kernels_the_run_chose(kernels, duration, expect):
    """``solver.kernels = "auto"`` resolved once for the run (``kernel_choice``): the contact
    points take the cable's kernels (they took the numpy reference whenever the scene said
    "auto": 30 % of a KR16 run)."""
    sc = routed([{"name": "top", "s": 0.5, "mode": "pinned", "position": [0.0, 0.0, 0.2]}],
                length=1.0, elements=8, contact={"enabled": True, "stiffness": 1e6},
                shapes=[CYL], kind="dynamic", scene_extra={"duration": duration},
                solver={"kernels": kernels})
    sim = build(sc)
    assert sim.cable.element.kernels == expect and sim.contact.kernels == expect


def test_energy_is_conserved_in_a_drop_onto_a_cylinder():
    """Reference: conservation. A free straight cable (no support) dropped 2 cm across a
    cylinder, no damping or friction, rho_inf = 1: kinetic + strain + gravity + penalty
    energy drift below 1 % of the fall's potential energy through the impact and rebound."""
    from cable_sim.mechanics.model import Model
    from cable_sim.mechanics.robot import rpy_matrix
    from cable_sim.solvers.generalized_alpha import GeneralizedAlpha
    R, r, drop = 0.1, 0.005, 0.02
    sc = routed([{"name": "a", "s": 0.0}], length=0.5, elements=10,
                cable_extra={"origin": [-0.25, 0.0, R + r + drop]}, mount={"align": False})
    cable = build(sc).cable
    cyl = ContactShape("cylinder", R, 0.4, frame=FixedFrame(), R=rpy_matrix([math.pi / 2, 0, 0]))
    fe = PenaltyContact(cable, ElementMaps(cable), [cyl], r, 2e5, points=4)
    g = np.array([0.0, 0.0, -9.81])
    md = Model(cable, cable.q_ref, [], cable.gravity(g), force_elements=[fe])
    stepper = GeneralizedAlpha(md, rho_inf=1.0, tol=1e-10)
    st = stepper.initial_state(cable.q_ref)
    energy, deepest = [], 0.0
    for _ in range(1000):                       # 0.2 s: the fall (64 ms), impact, rebound
        st = stepper.step(st, 2e-4)
        gap = fe.evaluate(st.q, st.v, st.t)[3]
        deepest = max(deepest, gap.max())
        energy.append(0.5 * st.v @ (md.M_sp @ st.v) + cable.strain_energy(st.q)
                      - md.loads @ st.q + 0.5 * np.sum(fe.k * np.maximum(gap, 0.0) ** 2))
    assert deepest > 0                          # it hit the cylinder
    assert np.ptp(energy) < 0.01 * cable.total_mass * 9.81 * drop


@pytest.mark.parametrize("geometry, expect", [
    ('<cylinder length="0.2"/>', "<cylinder> has no radius"),
    ('<sphere radius="abc"/>', "could not convert"),
    ('<capsule radius="0.1" length="nan"/>', "length = 'nan' is not a finite size"),
])
def test_a_bad_urdf_collision_names_its_link(tmp_path, geometry, expect):
    """Reference: the bad-input promise: a malformed <collision> is a RobotError (exit 2)
    naming the file and the link, not a TypeError traceback; an unknown tag is skipped
    with its reason."""
    from cable_sim.mechanics.collision import read_collision_shapes
    from cable_sim.mechanics.robot import RobotError

    urdf = tmp_path / "r.urdf"
    urdf.write_text(f'<robot name="r"><link name="arm"><collision><geometry>{geometry}'
                    '</geometry></collision></link></robot>')
    with pytest.raises(RobotError, match=f"link 'arm'.*{re.escape(expect)}"):
        read_collision_shapes(urdf)
    urdf.write_text('<robot name="r"><link name="arm"><collision><geometry><cone r="1"/>'
                    '</geometry></collision></link></robot>')
    assert read_collision_shapes(urdf) == ([], [("arm", "<cone> is not a shape contact knows")])
