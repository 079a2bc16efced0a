"""``njit`` with the project's compilation flags, for every numba kernel.

Fused multiply-add only: no reassociation, whose vectorised reductions depend on the
arrays' memory alignment and made the same run differ in the last bits between processes
(batch runs must be reproducible); no ``nnan``/``ninf``: the stepper relies on non-finite
values propagating so that it can reject a step.  Kernels are cached on disk.
"""

from numba import njit as _njit

FAST = {"contract"}


def njit(fn):
    """``numba.njit`` with the cache and the floating-point flags above."""
    return _njit(cache=True, fastmath=FAST)(fn)
