"""The solver's error (exit status 3): it cannot go on."""


class SolverError(RuntimeError):
    """The solver cannot go on; the message names the cause, time and step size."""
