"""Static equilibrium by Newton's method with load stepping and a backtracking line search.

Solves ``Q(q) - phi_q^T lam = 0`` (applied loads scaled by ``s`` in (0, 1]), ``phi(q) = 0``.
The load factor ``s`` grows adaptively from a first increment; a load step whose Newton
fails is retried with half the increment.
"""

from dataclasses import dataclass

import numpy as np

from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.linear import Factorization


@dataclass
class StaticResult:
    """Equilibrium coordinates, multipliers and solver counts."""

    q: np.ndarray
    lam: np.ndarray
    newton_iterations: int
    load_steps: int


def solve_static(model, q0=None, t=0.0, first_increment=1.0, tol=1e-10, max_iter=30,
                 min_increment=1e-4):
    """Equilibrium of ``model`` under its full loads at time ``t`` (drives frozen).

    Raises
    ------
    SolverError
        When even the smallest load increment does not converge; names the load factor.
    """
    q = model.q0.copy() if q0 is None else np.array(q0, float)
    lam = np.zeros(model.m)
    s, ds = 0.0, min(1.0, first_increment)
    total_it = steps = 0
    while s < 1.0 - 1e-14:
        s_try = min(1.0, s + ds)
        ok, q_new, lam_new, its, why = _newton(model, q, lam, t, s_try, tol, max_iter)
        total_it += its
        if ok:
            q, lam, s = q_new, lam_new, s_try
            steps += 1
            ds = min(1.0, ds * (2.0 if its < 8 else 1.0))
        else:
            ds *= 0.5
            if ds < min_increment:
                raise SolverError(f"static equilibrium not found: Newton failed at load factor "
                                  f"{s_try:.4g} with increment {2 * ds:.2g} ({why})")
    return StaticResult(q, lam, total_it, steps)


def _residual(model, q, lam, t, s):
    Q = model.forces(q, None, t, load_scale=s)
    J = model.phi_q(q, t)
    return np.concatenate([J.T @ lam - Q, model.phi(q, t)])


def _newton(model, q, lam, t, s, tol, max_iter):
    n = model.n
    q, lam = q.copy(), lam.copy()
    scale = max(np.max(np.abs(model.loads)) * s, 1e-300)
    res = _residual(model, q, lam, t, s)
    for it in range(1, max_iter + 1):
        A, _ = model.iteration_matrix(q, None, t, cm=0.0, ck=1.0, cc=0.0, lam=lam)
        try:
            fact = Factorization(A)
            d = fact.solve(-res)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            return False, q, lam, it, (f"singular tangent ({exc}): a mechanism, e.g. an "
                                       "undriven joint or a clamp that leaves a free rotation, "
                                       "has no static equilibrium to converge to")
        if not np.all(np.isfinite(d)):
            return False, q, lam, it, "non-finite Newton correction"
        if np.max(np.abs(d[:n])) <= tol:
            # Converged: the residual is at its round-off floor, where no line search can
            # make progress.
            return True, q + d[:n], lam + d[n:], it, ""
        # Deuflhard's natural monotonicity test (affine invariant): the simplified Newton
        # correction at the trial point must shrink.  A plain residual-norm test rejects
        # good steps, because the stiff axial forces of a bending cable grow mid-step.
        dn = np.linalg.norm(d)
        alpha = 1.0
        for _ in range(12):
            qt, lt = q + alpha * d[:n], lam + alpha * d[n:]
            rt = _residual(model, qt, lt, t, s)
            if np.all(np.isfinite(rt)):
                dbar = fact.solve(-rt)
                if np.linalg.norm(dbar) <= (1.0 - 0.5 * alpha) * dn:
                    break
            alpha *= 0.5
        else:
            return False, q, lam, it, "line search found no decrease of the Newton correction"
        q, lam, res = qt, lt, rt
        if (np.max(np.abs(res[n:]), initial=0.0) <= tol
                and np.max(np.abs(res[:n])) <= 1e-12 * scale):
            return True, q, lam, it, ""
    return False, q, lam, max_iter, f"no convergence in {max_iter} iterations"
