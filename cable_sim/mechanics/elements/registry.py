"""Element kinds by name (plain data: the scene loader checks ``cable.element`` against it
without importing the compiled kernels)."""

import importlib

#: ``cable.element`` value -> "module:class" of its implementation.
ELEMENT_KINDS = {
    "ancf3243": "cable_sim.mechanics.elements.ancf3243:ANCF3243",
}


#: kind -> number of its compiled force kernel in ``_kernels.element_force``
KERNEL_IDS = {kind: i for i, kind in enumerate(ELEMENT_KINDS)}


def element_class(kind):
    """The element class of a kind name (imported on first use)."""
    module, _, name = ELEMENT_KINDS[kind].partition(":")
    return getattr(importlib.import_module(module), name)
