"""Linear solves of the iteration matrix: dense LU (LAPACK getrf), band LU with partial
pivoting (LAPACK gbtrf, on ``band_layout`` storage) or sparse LU (SuperLU)."""

import warnings

import numpy as np
import scipy.linalg as la
import scipy.linalg.lapack as lapack
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cable_sim.mechanics.band_layout import BandMatrix

#: factors the compiled Newton loops are handed when there are none (Fortran order, as
#: real factors are, so that no second specialization of the kernels is loaded)
NO_FACTORS = (np.zeros((2, 2), order="F"), np.zeros(1, np.int64), np.zeros(1, np.int64), -1, -1)


class Factorization:
    """LU factors of an iteration matrix: ``kind`` is ``"dense"``, ``"banded"`` or
    ``"sparse"`` (by the matrix given: ndarray, ``BandMatrix`` or scipy sparse).

    ``solve(b)`` returns the solution in the original numbering; ``kernel_args`` are the
    factors as ``_linear_kernels.factor_solve`` takes them (dense and banded only).
    """

    def __init__(self, A):
        if isinstance(A, BandMatrix):
            self._init_band(A)
        elif sp.issparse(A):
            self.kind = "sparse"
            self._lu = spla.splu(A)
            self.solve = self._lu.solve
        else:
            self.kind = "dense"
            self._lu = la.lu_factor(A, check_finite=False)
            self.lu, self.piv = self._lu[0], self._lu[1].astype(np.int64)
            self.kernel_args = (self.lu, self.piv, NO_FACTORS[2], -1, -1)
            self.solve = lambda b: la.lu_solve(self._lu, b, check_finite=False)
        self.dense = self.kind == "dense"

    def _init_band(self, A):
        L = A.layout
        self.kind = "banded"
        lu, piv, info = lapack.dgbtrf(A.ab, L.kl, L.ku, overwrite_ab=1)
        if info < 0:
            raise ValueError(f"dgbtrf: illegal argument {-info}")
        if info > 0:
            # as scipy's lu_factor: warn; the solve then gives non-finite values, which the
            # stepper rejects like a dense singular matrix's
            warnings.warn(f"Diagonal number {info} is exactly zero. Singular matrix.",
                          la.LinAlgWarning, stacklevel=3)
        self.layout, self.lu, self._piv32 = L, lu, piv
        self.piv = piv.astype(np.int64)
        self.kernel_args = (lu, self.piv, L.pos, L.kl, L.ku)
        self.solve = self._band_solve

    def _band_solve(self, b):
        L = self.layout
        y = np.empty(L.N)
        y[L.pos] = b
        x, info = lapack.dgbtrs(self.lu, L.kl, L.ku, y, self._piv32, overwrite_b=1)
        return x[L.pos]
