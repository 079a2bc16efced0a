"""Element kinds by name (plain data: the scene loader checks ``cable.element`` against it
without importing the compiled kernels)."""

import importlib

#: ``cable.element`` value -> "module:class" of its implementation.
ELEMENT_KINDS = {
    "ancf3243": "cable_sim.mechanics.elements.ancf3243:ANCF3243",
    "ancf3333": "cable_sim.mechanics.elements.ancf3333:ANCF3333",
    "ancf_cable": "cable_sim.mechanics.elements.ancf_cable:ANCFCable",
}

#: kind -> its nodal vectors (the class's ``vectors``, here as data for the scene checks)
VECTORS = {
    "ancf3243": ("r", "r_x", "r_y", "r_z"),
    "ancf3333": ("r", "r_y", "r_z"),
    "ancf_cable": ("r", "r_x"),
}

#: kind -> its stiffness integration schemes, the default first (``cable.integration``)
INTEGRATIONS = {
    "ancf3243": ("poisson_split", "full"),
    "ancf3333": ("reduced", "poisson_split", "reduced_shear", "full", "chrono"),
    "ancf_cable": ("reduced", "reduced4", "full", "exudyn"),
}


#: kind -> number of its compiled force kernel in ``_kernels.element_force``
KERNEL_IDS = {kind: i for i, kind in enumerate(ELEMENT_KINDS)}


def element_class(kind):
    """The element class of a kind name (imported on first use)."""
    module, _, name = ELEMENT_KINDS[kind].partition(":")
    return getattr(importlib.import_module(module), name)
