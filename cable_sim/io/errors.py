"""The errors every command reports: bad input (exit status 2) and a model or solver that
cannot go on (exit status 3; defined here, below the numerics, so that a force element can
raise it too)."""


class InputError(ValueError):
    """Input that cannot be used; the message names the file and the key, line or sample."""


class SolverError(RuntimeError):
    """The solver cannot go on; the message names the cause, time and step size.

    ``partial``: what a multi-step call had done before it failed, when it says (the
    compiled loop's ``(last accepted state, block of its steps)``), else None.
    """

    partial = None
