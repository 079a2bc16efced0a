"""Linear solves of the iteration matrix: dense LU (LAPACK) or sparse LU (SuperLU)."""

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class Factorization:
    """LU factors of an iteration matrix, dense (LAPACK) or sparse (SuperLU)."""

    def __init__(self, A):
        self.dense = not sp.issparse(A)
        if not self.dense:
            self._lu = spla.splu(A)
            self.solve = self._lu.solve
        else:
            self._lu = la.lu_factor(A, check_finite=False)
            self.lu, self.piv = self._lu[0], self._lu[1].astype(np.int64)
            self.solve = lambda b: la.lu_solve(self._lu, b, check_finite=False)
