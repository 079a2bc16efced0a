"""Builders shared by the tests: the paper's cable (Table 2) as a cantilever."""

import numpy as np

from cable_sim.mechanics.cable import Cable, ChainShape
from cable_sim.mechanics.constraints.clamp import NodeClamp
from cable_sim.mechanics.frames import FixedFrame
from cable_sim.mechanics.material import Material
from cable_sim.mechanics.section import Section
from cable_sim.mechanics.model import Model

L, W, H, RHO, E, G = 0.3, 0.02, 0.02, 4200.0, 4.0e8, 2.0e8
I_BEND = W * H**3 / 12


def paper_cable(n_elements, length=L, height=H, E_=E, G_=G, damping=0.0, kernels="numba",
                integration="poisson_split", element="ancf3243", shapes=None, **shape):
    """The paper's cable (or a variant) as one chain, or the given chain shapes."""
    shapes = shapes or [ChainShape(length, n_elements, **shape)]
    return Cable(shapes, element, Section("rectangle", W, height), Material(E_, G_, RHO), damping=damping,
                 kernels=kernels, integration=integration)


def cantilever(n_elements, loads=None, gravity=None, frame=None, mode="full", length=L,
               height=H, E_=E, G_=G, damping=0.0, kernels="numba", integration="poisson_split",
               curvature=0.0, element="ancf3243"):
    """A cable clamped at its first node; returns (cable, model)."""
    cab = paper_cable(n_elements, length, height, E_, G_, damping, kernels, integration,
                      element, curvature=curvature)
    f = np.zeros(cab.n) if loads is None else loads(cab)
    if gravity is not None:
        f = f + cab.gravity(gravity)
    nv = cab.coords_per_node
    clamp = NodeClamp(0, cab.element.vectors, cab.q_ref[:nv], frame or FixedFrame(), 0.0, mode)
    return cab, Model(cab, cab.q_ref, [clamp], f)


def tip_load(P):
    """Loads builder: force -P along z on the free end."""
    def f(cab):
        out = np.zeros(cab.n)
        out[cab.tip_offset + 2] = -P
        return out
    return f


def total_energy(cab, model, q, v):
    """Kinetic + strain energy - work potential of the constant loads, J."""
    return 0.5 * v @ (model.M_sp @ v) + cab.strain_energy(q) - model.loads @ q
