"""Layout of the "ancf_cable" mesh constants handed to the compiled kernels.

Its own module so that the element can pack its constants without loading numba; its name
contains "numba" so that a change of the layout renews the kernel cache (``cable_sim.__init__``).
"""

import numpy as np

#: Layout of one integration point's row in ``pack``.
D1, D2, WA, WB, G0, T0, N1, N2, K0, FRAMED = 0, 4, 8, 9, 10, 11, 14, 17, 20, 22
NPACK = 23


def pack(D, wA, wB, g0, t0, n1, n2, k0, framed):
    """The ``pack`` array from the element's per-point arrays (shapes as in ANCFCable)."""
    ne, ng = wA.shape
    out = np.empty((ne, ng, NPACK))
    out[..., D1:D1 + 4] = D[:, :, 0]
    out[..., D2:D2 + 4] = D[:, :, 1]
    out[..., WA], out[..., WB], out[..., G0] = wA, wB, g0
    out[..., T0:T0 + 3], out[..., N1:N1 + 3], out[..., N2:N2 + 3] = t0, n1, n2
    out[..., K0:K0 + 2] = k0
    out[..., FRAMED] = np.asarray(framed, float)[:, None]
    return out


def kernel_arrays(dofs, pk, EA, C1, C2):
    """``(floats, ints)``: ``[EA, C1, C2, pack...]`` and ``[ne, ng, dofs...]``, contiguous."""
    ne, ng = pk.shape[0], pk.shape[1]
    floats = np.ascontiguousarray(np.concatenate([[EA, C1, C2], pk.ravel()]))
    ints = np.concatenate([[ne, ng], np.asarray(dofs).ravel()]).astype(np.int64)
    ints = np.ascontiguousarray(ints)
    return floats, ints
