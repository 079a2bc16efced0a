"""The solver's error (exit status 3): it cannot go on (``cable_sim.io.errors``)."""

from cable_sim.io.errors import SolverError

__all__ = ["SolverError"]
