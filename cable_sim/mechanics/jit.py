"""``njit`` with the project's compilation flags, for every numba kernel.

Fused multiply-add only: no reassociation, whose vectorised reductions depend on the
arrays' memory alignment and made the same run differ in the last bits between processes
(batch runs must be reproducible); no ``nnan``/``ninf``, and numpy's error model: the
stepper relies on non-finite values propagating (a division by zero gives inf/nan rather
than raising inside a kernel) so that it can reject a step.  Kernels are cached on disk.
"""

from numba import njit as _njit

FAST = {"contract"}
ERRORS = "numpy"


def njit(fn):
    """``numba.njit`` with the cache and the floating-point flags above."""
    return _njit(cache=True, fastmath=FAST, error_model=ERRORS)(fn)


def inline(fn):
    """``njit`` inlined into its callers at the IR level: a call passing arrays updates their
    reference counts (atomic operations), which cost more than a small helper's arithmetic."""
    return _njit(cache=True, fastmath=FAST, error_model=ERRORS, inline="always")(fn)
