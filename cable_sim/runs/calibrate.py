"""Identify cable parameters from a measured clamped-cable test (paper Sec. 5, Fig. 7).

The paper finds the homogenised cable's stiffness by trial and error against high-speed
camera displacements; here the chosen scene keys are fitted by nonlinear least squares
(``scipy.optimize.least_squares``, trust-region reflective with bounds, forward-difference
Jacobian: one simulation per parameter per Jacobian), in log space for positive keys.

Measured data (``cable_sim.io.tables.read_measured``): CSV with a ``t`` column and one column
per tracked point and component, named ``<name>@<s>:<x|y|z>``: ``s`` the point's arc length from the cable's first node (m),
the value its displacement from its stress-free reference position along that world axis
(m).  Uncertainty: the covariance ``s^2 (J^T J)^-1`` at the optimum (``s^2`` the residual
variance), standard errors, 95 % intervals (Student t), correlations; a parameter pair whose
correlation exceeds 0.995 in magnitude, or a rank-deficient J, is reported as not
identifiable from these data.
"""

import dataclasses
import math

import numpy as np

from cable_sim.io.progress import Progress
from cable_sim.runs.kernel_choice import choose_kernels
from cable_sim.runs.simulate import simulate
from cable_sim.scene import SECTIONS, SceneError, variant
from cable_sim.solvers.errors import SolverError


class Tracker:
    """Observer: world positions of material points at given arc lengths on the axis."""

    def __init__(self, cable, arc_lengths):
        L = np.concatenate([[0.0], np.cumsum(cable.element.lengths)])
        s = np.asarray(arc_lengths, float)
        e = np.clip(np.searchsorted(L, s, side="right") - 1, 0, cable.n_elements - 1)
        self.cable, self.e, self.xi = cable, e, (s - L[e]) / cable.element.lengths[e]
        X0 = cable.element.element_vectors(cable.q_ref)
        self.ref = cable.element.positions_at(X0, self.e, self.xi)
        self.t, self.disp = [], []

    def __call__(self, sim, state):
        X = self.cable.element.element_vectors(state.q[: self.cable.n])
        self.t.append(state.t)
        self.disp.append(self.cable.element.positions_at(X, self.e, self.xi) - self.ref)


def _key(name):
    return name if "." in name else f"cable.{name}"


def _value(scene, key):
    sec, name = key.split(".", 1)
    entry = SECTIONS.get(sec)
    if entry is None or entry[2] or name not in {f.name for f in
                                                 dataclasses.fields(entry[1])}:
        raise SceneError(f"--fit: unknown scene key {key}")
    return getattr(getattr(scene, entry[0]), name)


def trial_scene(scene, keys, values):
    """The scene with fitted keys set (Poisson's ratio kept when E is fitted alone)."""
    changes = dict(zip(keys, values))
    if "cable.youngs_modulus" in changes and "cable.shear_modulus" not in changes:
        nu = scene.cable.youngs_modulus / (2 * scene.cable.shear_modulus) - 1
        changes["cable.shear_modulus"] = changes["cable.youngs_modulus"] / (2 * (1 + nu))
    return variant(scene, changes)


def simulate_displacements(scene, meas):
    """Simulated displacements at the measured times and columns, shape (n, c)."""
    trk = {}

    def setup(sim):
        trk["t"] = Tracker(sim.cable, [c[1] for c in meas.columns])
        return [trk["t"]]
    sc = variant(scene, {"scene.duration": float(meas.t[-1]), "solver.error_estimate": "none"})
    simulate(sc, setup=setup)
    tr = trk["t"]
    t = np.array(tr.t)
    D = np.array(tr.disp)                       # (n_sim, c, 3)
    out = np.empty((len(meas.t), len(meas.columns)))
    for j, (_, _, ax) in enumerate(meas.columns):
        out[:, j] = np.interp(meas.t, t, D[:, j, ax])
    return out


def calibrate(scene, meas, keys, bounds=None, max_sims=400, progress=False):
    """Fit ``keys`` of ``scene`` to ``meas``; returns a dict report (see module docstring)."""
    from scipy.optimize import least_squares   # slow imports, only when fitting
    keys = [_key(k) for k in keys]
    x0 = []
    for k in keys:
        v = _value(scene, k)
        if not isinstance(v, float) or v <= 0:
            raise SceneError(f"--fit: {k} = {v!r} must be a positive number in the scene "
                             "(it is the starting value)")
        x0.append(math.log(v))
    x0 = np.array(x0)
    lo = np.array([math.log(b[0]) if bounds and k in bounds else x - math.log(100.0)
                   for k, x, b in zip(keys, x0, [bounds.get(k) if bounds else None for k in keys])])
    hi = np.array([math.log(b[1]) if bounds and k in bounds else x + math.log(100.0)
                   for k, x, b in zip(keys, x0, [bounds.get(k) if bounds else None for k in keys])])
    scale = max(float(np.sqrt(np.mean(meas.values**2))), 1e-12)
    # one choice of "auto" kernels for every trial: at least the start and a finite-difference
    # Jacobian, len(keys) + 1 simulations of the measured duration
    trial = variant(scene, {"scene.duration": float(meas.t[-1]), "solver.error_estimate": "none"})
    scene = variant(scene, {"solver.kernels": choose_kernels(trial, repeats=len(keys) + 1)})
    count = {"n": 0}
    best = {"cost": np.inf, "x": x0.copy()}
    prog = Progress(max_sims, "simulations (budget)", "calibrate", enabled=progress)

    def residual(x):
        sc = trial_scene(scene, keys, [float(math.exp(xv)) for xv in x])
        count["n"] += 1
        try:
            r = (simulate_displacements(sc, meas) - meas.values).ravel() / scale
        except SolverError:
            return np.full(meas.values.size, 1e3)
        c = float(r @ r)
        if c < best["cost"]:
            best.update(cost=c, x=x.copy())
        prog.update(count["n"], note=f"rms residual {math.sqrt(best['cost'] / r.size) * scale:.3g} m")
        return r

    res = least_squares(residual, x0, bounds=(lo, hi), method="trf", x_scale=1.0,
                        diff_step=1e-4, max_nfev=max_sims, xtol=1e-10, ftol=1e-10)
    prog.close()
    x = res.x if res.cost * 2 <= best["cost"] + 1e-30 else best["x"]
    J = res.jac * scale                          # d(residual in m) / d(log p)
    r_m = res.fun * scale
    m = r_m.size
    st = fit_statistics(J, r_m, keys)
    fitted = {}
    for i, k in enumerate(keys):
        fitted[k] = {"value": float(math.exp(x[i])), "start": float(math.exp(x0[i])),
                     "std_error": float(math.exp(x[i]) * st["std"][i]),
                     "ci95": [float(math.exp(x[i] - st["t95"] * st["std"][i])),
                              float(math.exp(x[i] + st["t95"] * st["std"][i]))]}
    corr, unident = st["correlation"], st["not_identifiable"]
    converged = res.success and res.status > 0 and count["n"] < max_sims
    fragment = "\n".join(f"{k} = {fitted[k]['value']:.6g}" for k in keys)
    return {"fitted": fitted, "rms_residual_m": float(math.sqrt(np.mean(r_m**2))),
            "simulations": count["n"], "converged": bool(converged),
            "message": res.message if converged else f"did not converge: {res.message} "
                                                     "(best point found is reported)",
            "correlation": corr, "not_identifiable": unident, "samples": int(m),
            "scene_fragment": fragment,
            "set_arguments": [f"--set {k}={fitted[k]['value']:.6g}" for k in keys]}


def fit_statistics(J, r, names, max_correlation=0.995):
    """Uncertainty of a least-squares optimum from its Jacobian ``J`` (m, p) and residuals
    ``r`` (m,): the covariance ``s^2 (J^T J)^-1`` (``s^2 = r.r / (m - p)``), standard errors
    ``std`` of the parameters as ``J`` differentiates them, the Student-t factor ``t95``
    of 95 % intervals, ``correlation`` ``{a: {b: value}}``, and the pairs ``names`` that
    are ``not_identifiable`` together (correlation beyond ``max_correlation`` in
    magnitude, or a rank-deficient ``J``)."""
    from scipy.stats import t as student_t
    m, p = J.shape
    dof = max(m - p, 1)
    s2 = float(r @ r) / dof
    sv = np.linalg.svd(J, compute_uv=False)
    rank_ok = sv[-1] > 1e-8 * sv[0] if len(sv) and sv[0] > 0 else False
    cov = np.linalg.pinv(J.T @ J) * s2
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    corr = cov / np.outer(sd, sd) if np.all(sd > 0) else np.full((p, p), np.nan)
    unident = [[names[i], names[j]] for i in range(p) for j in range(i + 1, p)
               if not rank_ok or abs(corr[i, j]) > max_correlation]
    return {"std": sd, "t95": float(student_t.ppf(0.975, dof)), "dof": dof,
            "correlation": {names[i]: {names[j]: float(corr[i, j]) for j in range(p)}
                            for i in range(p)},
            "not_identifiable": unident, "rank_ok": bool(rank_ok)}


def plot_fit(path, scene, meas, report):
    """``fit.png``: measured and simulated displacement of every tracked column."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    sc = trial_scene(scene, list(report["fitted"]), [f["value"] for f in report["fitted"].values()])
    sim = simulate_displacements(sc, meas)
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=100)
    for j, (name, s, axis) in enumerate(meas.columns):
        lab = f"{name} (s = {s:g} m, {'xyz'[axis]})"
        ax.plot(meas.t, meas.values[:, j], ".", ms=3, label=f"measured {lab}")
        ax.plot(meas.t, sim[:, j], "-", lw=1.2, label=f"simulated {lab}")
    ax.set_xlabel("t, s")
    ax.set_ylabel("displacement, m")
    ax.set_title("calibration: " + ", ".join(f"{k.split('.')[-1]} = {v['value']:.4g}"
                                              for k, v in report["fitted"].items()))
    ax.legend(fontsize=7)
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
