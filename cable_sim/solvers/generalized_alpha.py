"""Implicit generalized-alpha integration of the index-3 constrained equations of motion.

Arnold & Bruls (2007), "Convergence of the generalized-alpha scheme for constrained
mechanical systems", Multibody Syst. Dyn. 18: the Chung-Hulbert scheme applied to
``M q'' + phi_q^T lam = Q(q, q', t)``, ``phi(q, t) = 0`` with the pseudo-acceleration ``a``:

    (1 - alpha_m) a_{n+1} + alpha_m a_n = (1 - alpha_f) q''_{n+1} + alpha_f q''_n
    q_{n+1} = q_n + h q'_n + h^2 (1/2 - beta) a_n + h^2 beta a_{n+1}
    q'_{n+1} = q'_n + h (1 - gamma) a_n + h gamma a_{n+1}

Newton iterates on ``q_{n+1}`` and ``lam`` with the scaled iteration matrix
``[[M + cc C + ck (K + H), phi_q^T], [phi_q, 0]]``, ``ck = 1/beta'``, ``cc = gamma' / beta'``
(Bottasso, Bauchau & Cardona 2007 scaling: its condition number stays O(1) as h -> 0).
The factorization is reused across iterations and steps while Newton contracts well
(modified Newton) and rebuilt when it does not; a step whose Newton fails is retried with
half the step, down to ``dt * 2**-max_halvings``, after which ``SolverError`` is raised.
"""

from dataclasses import dataclass

import numpy as np

from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.linear import Factorization


def _have_newton_kernels():
    """Whether the compiled Newton kernels import (numba, loaded only by a compiled stepper:
    its import and start-up cost about a second); without them the numpy path below (the
    tested reference) is used."""
    try:
        import cable_sim.solvers._newton_kernels  # noqa: F401
    except ImportError:  # numba missing
        return False
    return True


#: A factorization from an earlier iterate is rebuilt when Newton's contraction ratio exceeds
#: this (the convergence test is scaled by theta / (1 - theta), so accuracy is unaffected;
#: on the swing benchmark 0.9 needs 3x fewer factorizations than 0.5 for 0.15 more
#: iterations per step).
REFRESH_THETA = 0.9

@dataclass
class State:
    """Coordinates, velocities, accelerations, pseudo-accelerations and multipliers at ``t``."""

    t: float
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    abar: np.ndarray
    lam: np.ndarray


def alpha_coefficients(rho_inf):
    """``(alpha_m, alpha_f, beta, gamma)`` from the spectral radius at infinity (Chung-Hulbert)."""
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError(f"rho_inf must be in [0, 1], got {rho_inf}")
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 + af - am
    beta = 0.25 * (gamma + 0.5) ** 2
    return am, af, beta, gamma


class GeneralizedAlpha:
    """Incremental stepper: ``step(state, dt) -> state`` (one code path for live and offline).

    Parameters
    ----------
    model : cable_sim.mechanics.model.Model
    rho_inf : float
        Spectral radius at infinite frequency, 1 (no numerical damping) down to 0.
    tol : float
        Newton tolerance on the coordinate correction (m for positions, 1 for gradients).
    constraint_tol : float
        Largest constraint violation a step is accepted with (m for positions).
    max_iter : int
        Newton iterations per attempt.
    max_halvings : int
        Step halvings allowed before giving up.
    newton : {"modified", "full"}
        Reuse the factorization while it contracts, or rebuild it every iteration.
    compiled : bool or None
        Use the compiled Newton update on the dense path (numpy path otherwise); None: when
        the element's kernels are compiled (``kernels = "numba"``).
    """

    def __init__(self, model, rho_inf=0.8, tol=1e-10, max_iter=12, max_halvings=10,
                 newton="modified", compiled=None, constraint_tol=1e-10):
        self.model = model
        if compiled is None:
            compiled = model.cable.element.kernels == "numba"
        self.compiled = compiled and _have_newton_kernels()
        # The fully compiled step: cable-only models with linear constraints, dense or
        # banded algebra, an element with a compiled force kernel.
        self._kernel = model.cable.element.kernel
        self._fused = (self.compiled and not model.parts and not model.force_elements
                       and model.linear != "sparse"
                       and model.linear_constraints and newton == "modified"
                       and self._kernel is not None)
        self.rho_inf = rho_inf
        self.am, self.af, self.beta, self.gamma = alpha_coefficients(rho_inf)
        self.tol, self.max_iter, self.max_halvings = tol, max_iter, max_halvings
        self.constraint_tol = constraint_tol
        self.newton = newton
        self._fact, self._fact_h = None, None
        #: max |phi| of the last accepted step (checked there against tol)
        self.last_phi = 0.0
        self.stats = {"steps": 0, "newton_iterations": 0, "factorizations": 0,
                      "rejected_steps": 0}

    def forget_factorization(self):
        """Drop the reused factorization (the model restarts from another state)."""
        self._fact, self._fact_h = None, None

    def initial_state(self, q0, v0=None, t0=0.0):
        """A consistent start: accelerations and multipliers from Eq. 12 at ``t0``."""
        md = self.model
        v0 = np.zeros(md.n) if v0 is None else np.asarray(v0, float)
        A, Q = md.iteration_matrix(q0, v0, t0, cm=1.0, ck=0.0, cc=0.0)
        rhs = np.concatenate([Q, md.gamma(q0, v0, t0)])
        sol = Factorization(A).solve(rhs)
        if not np.all(np.isfinite(sol)):
            raise SolverError(f"initial accelerations are not finite at t={t0} "
                              "(singular mass or constraint Jacobian)")
        a0 = sol[: md.n]
        return State(t0, np.array(q0, float), v0.copy(), a0, a0.copy(), sol[md.n:])

    def step(self, state, dt):
        """Advance by ``dt`` (internally halving the step if Newton fails)."""
        target = state.t + dt
        h = dt
        halvings = 0
        while state.t < target - 1e-12 * dt:
            h = min(h, target - state.t)
            new, reason = self._attempt(state, h)
            if new is None:
                self.stats["rejected_steps"] += 1
                halvings += 1
                if halvings > self.max_halvings:
                    raise SolverError(
                        f"Newton did not converge at t={state.t:.6g} s even with "
                        f"dt={h:.3g} s ({reason}); the scene is too stiff for dt={dt:g} s "
                        "or diverges (check loads, drives and material)")
                h *= 0.5
                continue
            state = new
        self.stats["steps"] += 1
        return state

    def _attempt_fused(self, s, h, t1, q, v, qdd, abar, lam, fresh, ck, cc, bp):
        """``_attempt`` with the Newton loop in one compiled call (same logic)."""
        md = self.model
        B, g = md.linear_system(t1)
        tau = md.cable.element.damping
        kern = self._kernel
        gamma, beta = self.gamma, self.beta
        it, prev, refreshed = 0, 0.0, False
        while True:
            if fresh:
                A, _ = md.iteration_matrix(q, v, t1, cm=1.0, ck=ck, cc=cc, lam=lam)
                self._fact = Factorization(A)
                self._fact_h = h
                self.stats["factorizations"] += 1
                refreshed, fresh = True, False
            f = self._fact
            from cable_sim.solvers._newton_kernels import cable_newton
            code, it_new, err, phimax = cable_newton(
                q, v, qdd, abar, lam, md.M_band, md.loads, B, md.B_ptr, md.B_cols, g,
                kern.kind, kern.floats, kern.ints, tau, *f.kernel_args, ck, bp,
                gamma / (beta * h), 1.0 / (beta * h * h), self.tol, self.constraint_tol,
                self.max_iter, refreshed, it, prev, REFRESH_THETA)
            self.stats["newton_iterations"] += it_new - it
            it, prev = it_new, err
            if code == 0:
                self.last_phi = phimax
                return State(t1, q, v, qdd, abar, lam), None
            if code == 1:
                fresh = True
                continue
            self._fact = None
            return None, {2: "Newton diverged", 3: "non-finite Newton correction",
                          4: f"no convergence in {self.max_iter} Newton iterations "
                             f"(last |dq|={err:.3g})"}[code]

    def _attempt(self, s, h):
        md = self.model
        am, af, beta, gamma = self.am, self.af, self.beta, self.gamma
        t1 = s.t + h
        bp = (1.0 - am) / (beta * h * h * (1.0 - af))
        ck, cc = 1.0 / bp, gamma * h * (1.0 - af) / (1.0 - am)
        lam = s.lam.copy()
        # A factorization for a slightly different step (a live caller's sample jitter) is
        # still a good modified-Newton matrix; a much different one is rebuilt.
        fresh = (self._fact is None or abs(h / self._fact_h - 1.0) > 0.05
                 or self.newton == "full")
        if self._fused:
            from cable_sim.solvers._newton_kernels import predict
            q, v, qdd, abar = predict(s.q, s.v, s.a, s.abar, h, am, beta, gamma)
            return self._attempt_fused(s, h, t1, q, v, qdd, abar, lam, fresh, ck, cc, bp)
        # Predictor: the true acceleration keeps its last value.
        qdd = s.a.copy()
        abar = (af * s.a - am * s.abar + (1.0 - af) * qdd) / (1.0 - am)
        q = s.q + h * s.v + h * h * (0.5 - beta) * s.abar + h * h * beta * abar
        v = s.v + h * (1.0 - gamma) * s.abar + h * gamma * abar
        n = md.n
        refreshed = False
        prev = None
        for it in range(self.max_iter):
            if fresh:
                A, Q = md.iteration_matrix(q, v, t1, cm=1.0, ck=ck, cc=cc, lam=lam)
                try:
                    self._fact = Factorization(A)
                except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
                    self._fact = None
                    return None, f"singular iteration matrix ({exc})"
                self._fact_h = h
                self.stats["factorizations"] += 1
                refreshed, fresh = True, self.newton == "full"
            else:
                Q = md.forces(q, v, t1)
            J = md.phi_q(q, t1)
            phi = md.phi(q, t1)
            self.stats["newton_iterations"] += 1
            if self.compiled and self._fact.dense:
                from cable_sim.solvers._newton_kernels import newton_update
                err = newton_update(md.M, J, lam, Q, phi, qdd, q, v, abar, self._fact.lu,
                                    self._fact.piv, ck, bp, gamma / (beta * h),
                                    1.0 / (beta * h * h))
                if err < 0.0:
                    self._fact = None
                    return None, "non-finite Newton correction"
            else:
                r = md.M_sp @ qdd + J.T @ lam - Q
                d = self._fact.solve(np.concatenate([-ck * r, -phi]))
                if not np.all(np.isfinite(d)):
                    self._fact = None
                    return None, "non-finite Newton correction"
                dq = d[:n]
                q += dq
                qdd += bp * dq
                v += (gamma / (beta * h)) * dq
                abar += dq / (beta * h * h)
                lam += bp * d[n:]
                err = np.max(np.abs(dq)) if n else 0.0
            theta = err / prev if prev else 0.0
            prev = err
            if theta >= 1.0 or (theta > REFRESH_THETA and not refreshed):
                if refreshed and theta >= 1.0:
                    self._fact = None
                    return None, f"Newton diverged (contraction {theta:.2f})"
                fresh = True
                continue
            safety = max(1.0, theta / (1.0 - theta)) if theta > 0 else 1.0
            if (err * safety <= self.tol
                    and np.max(np.abs(phi), initial=0.0) <= 1e3 * self.constraint_tol):
                phimax = np.max(np.abs(md.phi(q, t1)), initial=0.0)
                if phimax <= self.constraint_tol:
                    self.last_phi = float(phimax)
                    return State(t1, q, v, qdd, abar, lam), None
            if it >= 4 and not refreshed:
                fresh = True  # slow contraction on an old factorization: rebuild it
        self._fact = None if refreshed else self._fact
        return None, f"no convergence in {self.max_iter} Newton iterations (last |dq|={err:.3g})"
