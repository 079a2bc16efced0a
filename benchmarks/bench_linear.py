"""Dense (LAPACK) against sparse (SuperLU) factorization of the iteration matrix.

Prints factor and solve times of the swing scene's iteration matrix for growing meshes;
the crossover sets ``cable_sim.mechanics.model.DENSE_LIMIT`` (unknowns = coordinates + multipliers).
"""

import time
from pathlib import Path

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cable_sim.runs.build import build
from cable_sim.mechanics.model import DENSE_LIMIT
from cable_sim.scene import load_scene

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "cantilever_swing.toml"


def timed(fn, repeat):
    """Mean seconds per call."""
    t0 = time.perf_counter()
    for _ in range(repeat):
        out = fn()
    return (time.perf_counter() - t0) / repeat, out


if __name__ == "__main__":
    print(f"DENSE_LIMIT = {DENSE_LIMIT} unknowns")
    print(f"{'elements':>8} {'unknowns':>8} {'dense factor us':>16} {'dense solve us':>15} "
          f"{'sparse factor us':>17} {'sparse solve us':>16}")
    for ne in (4, 8, 16, 24, 32, 64, 128):
        md = build(load_scene(SCENE, [f"cable.elements={ne}", "solver.linear=\"dense\""])).model
        A, _ = md.iteration_matrix(md.q0, np.zeros(md.n), 0.0, 1.0, 1e-6, 1e-3)
        As = sp.csc_matrix(A)
        b = np.ones(A.shape[0])
        rep = max(3, int(2e4 / ne))
        td, F = timed(lambda: la.lu_factor(A, check_finite=False), max(3, rep // 50))
        ts, S = timed(lambda: spla.splu(As), max(3, rep // 50))
        tds, _ = timed(lambda: la.lu_solve(F, b, check_finite=False), rep // 10)
        tss, _ = timed(lambda: S.solve(b), rep // 10)
        print(f"{ne:>8} {A.shape[0]:>8} {td * 1e6:>16.0f} {tds * 1e6:>15.1f} {ts * 1e6:>17.0f} "
              f"{tss * 1e6:>16.1f}", flush=True)
