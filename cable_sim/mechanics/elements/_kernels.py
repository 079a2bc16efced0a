"""The compiled force kernel of every element kind, chosen by number (``base.ForceKernel``).

The fused stepper's Newton loop calls ``element_force`` without knowing the element; a new
kind adds its kernel here under its ``registry.KERNEL_IDS`` number.
"""

from cable_sim.mechanics.elements import _ancf3243_numba as _k3243
from cable_sim.mechanics.elements import _ancf3333_numba as _k3333
from cable_sim.mechanics.elements import _ancf_cable_numba as _kcable
from cable_sim.mechanics.jit import njit


@njit
def element_force(kind, q, v, tau, floats, ints):
    """Internal force of the whole mesh, (n,), of element kind ``kind``."""
    if kind == 0:
        return _k3243.kernel_force(q, v, tau, floats, ints)
    if kind == 1:
        return _k3333.kernel_force(q, v, tau, floats, ints)
    if kind == 2:
        return _kcable.kernel_force(q, v, tau, floats, ints)
    raise ValueError("unknown element kernel")
