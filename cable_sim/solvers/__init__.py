"""Solvers of the assembled model: the generalized-alpha stepper (with compiled Newton
kernels), static equilibrium, and the linear algebra of the iteration matrix."""
