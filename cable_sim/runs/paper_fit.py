"""Fit a paper-robot scene's unpublished assumptions to the paper's Table 3.

The paper publishes the cable, the arm and the sequence of poses, not the S-N curve (a
cable maker's catalogue), the cable's route between base and arm, or the pose angles.
Here those are chosen by nonlinear least squares on log10(life) over the 18 cells of
Table 3 (``cable_sim.runs.table3``), within stated bounds, with the machinery of
``cable-sim calibrate`` (``scipy.optimize.least_squares``, trust-region reflective,
forward differences; ``fit_statistics``: standard errors, 95 % intervals, correlations,
pairs not identifiable together).

Assumptions (``ASSUMPTIONS``; each a parameter of the fit, its bounds and the scene keys
it sets):

* ``fatigue.m``, ``fatigue.Sc``: the Basquin line ``N = Nc (S / Sc)^-m`` on amplitude
  (``Sc`` fitted in log, ``Nc`` kept);
* ``clamp_x``, ``clamp_z``: where the base clamp holds the cable (``cable.origin``, world
  m; the arm's joint is at z = 0.5 m), ``clamp_angle``: the direction it leaves the clamp
  in (``cable.axis`` = (cos a, 0, sin a)), ``route_curvature``: the curvature of its
  stress-free route (``cable.curvature``, 1/m; the bracket on the arm is where the route
  ends);
* ``swing``: the arm's angle from pose 1 to pose 3 (rad), ``pose2_at``: where pose 2 lies
  between them (0 at pose 1, 1 at pose 3).  The cable is installed (stress-free) at pose 2,
  so the scene's cycle is written from there: ``positions = [[p2], [p3], [p2], [p1],
  [p2]]``, the paper's 1-2-3-2-1 read from pose 2 (a repeating cycle has no first pose;
  ``fatigue.closed = true`` counts it closed).

Plausibility and the paper's ordering are constraints, added to the 18 residuals as
penalty rows (``PENALTY`` per unit of violation; zero when met, so the fitted rms and the
statistics are those of the 18 cells): in every row the Goodman life on the paper's side of
the uncorrected one (the sign of the mean, which sets the order of the three methods);
``|swing| >= MIN_SWING``; the bracket on the arm (``BRACKET_BOX``, arm frame); the peak
strain below ``MAX_STRAIN`` (small strain, where the material model holds).

The least-squares fit is local, and Table 3's cost surface has many minima (the order of
the three methods flips with the sign of each point's mean stress, and a local step seldom
crosses such a flip); ``starts`` > 0 first draws that many route and pose sets at random
(seeded; ``draw_starts``), scores each at its best S-N line (``best_sn``: m by a bounded
scalar search, Sc in closed form), and runs a local fit from each of the ``LOCAL_FITS``
best (most rows in the paper's order, then least cost); the reported fit is the best of
those by the same rule.

A simulation is run only when a route or pose value changes: the S-N parameters re-count
the cached cycles.  Scene variants that fail (a solver error, the strain guard) score
``table3.CAP`` in every cell.
"""

import math
from dataclasses import dataclass

import numpy as np

from cable_sim.io.progress import Progress
from cable_sim.runs.calibrate import fit_statistics
from cable_sim.runs.kernel_choice import choose_kernels
from cable_sim.runs.table3 import CAP, compare, lives_from_cycles, residuals, run_cycles
from cable_sim.scene import SceneError, variant
from cable_sim.solvers.errors import SolverError


@dataclass(frozen=True)
class Assumption:
    """One fitted assumption: bounds, whether it is fitted in log10, what it means."""

    name: str
    unit: str
    low: float
    high: float
    log: bool
    help: str
    simulated: bool = True      # False: changing it only re-counts the cycles


ASSUMPTIONS = {a.name: a for a in (
    Assumption("fatigue.m", "", 5.0, 15.0, False, "Basquin inverse slope on amplitude "
               "(metals, conductor copper: 5 to 15)", simulated=False),
    Assumption("fatigue.Sc", "Pa", 1e6, 1e9, True, "Basquin amplitude at Nc cycles",
               simulated=False),
    Assumption("clamp_x", "m", -0.3, 0.3, False, "base clamp, x (the joint at x = 0)"),
    Assumption("clamp_z", "m", 0.1, 0.7, False, "base clamp, z (the joint at z = 0.5)"),
    Assumption("clamp_angle", "rad", -math.pi, math.pi, False,
               "direction the cable leaves the clamp in, from +x towards +z"),
    Assumption("route_curvature", "1/m", -12.0, 12.0, False,
               "curvature of the stress-free route (+: towards the section's top)"),
    Assumption("swing", "rad", -1.5, 1.5, False, "arm angle from pose 1 to pose 3"),
    Assumption("pose2_at", "", 0.0, 1.0, False, "pose 2 between pose 1 (0) and pose 3 (1)"),
)}

#: Plausibility: the smallest swing between poses 1 and 3, rad (a working motion).
MIN_SWING = 0.1
#: Plausibility: the bracket's box in the arm's frame, m: along the arm (its drawn 0.6 m),
#: and off its line.
BRACKET_BOX = ((0.0, 0.6), 0.2)
#: Plausibility: the largest principal strain (the St. Venant-Kirchhoff material is a
#: small-strain model; run summaries warn above 0.1).
MAX_STRAIN = 0.1
#: The least |log10(goodman / none)| on the paper's side in every row.
ORDER_MARGIN = 0.05
#: Penalty per unit of violation (log10 units per unit; lengths in cm, strain in %).
PENALTY = 30.0
#: With random starts: how many of the best start a local fit (the budget is shared).
LOCAL_FITS = 3

#: The default fit: every assumption but the clamp's direction.  Gravity aside (the cable's
#: 0.5 kg), turning the whole route about the arm's joint leaves every stress as it is, so
#: clamp_angle and the clamp's position are not identifiable together; the route is fitted
#: with the clamp's direction kept as the scene has it.
DEFAULT_FIT = tuple(n for n in ASSUMPTIONS if n != "clamp_angle")

#: The cycle from pose 2 (installed): the waypoint -> pose it holds.
CYCLE = (2, 3, 2, 1, 2)


def check_cycle(scene):
    """SceneError unless the scene's waypoints are the cycle 2-3-2-1-2 on one joint."""
    pos = [tuple(p) for p in scene.trajectory.positions]
    ok = (len(pos) == len(CYCLE) and all(len(p) == 1 for p in pos)
          and pos[0] == pos[2] == pos[4])
    if not ok:
        raise SceneError(f"{scene.path}: the Table 3 fit needs trajectory.positions = "
                         "[[p2], [p3], [p2], [p1], [p2]] (one joint, the cycle read from "
                         "pose 2, where the cable is installed)")
    if not scene.has_robot or scene.attach.end_link in ("", "ground"):
        raise SceneError(f"{scene.path}: the Table 3 fit needs the cable's end bracketed to "
                         "the robot's arm (attach.end_link)")


def _poses(scene):
    """Poses 1, 2, 3 of the cycle 2-3-2-1-2, rad."""
    p = [x[0] for x in scene.trajectory.positions]
    return p[3], p[0], p[1]


def current(scene, name):
    """The scene's value of an assumption."""
    c = scene.cable
    if name.startswith("fatigue."):
        return getattr(scene.fatigue, name.split(".", 1)[1])
    if name == "clamp_x":
        return c.origin[0]
    if name == "clamp_z":
        return c.origin[2]
    if name == "clamp_angle":
        return math.atan2(c.axis[2], c.axis[0])
    if name == "route_curvature":
        return c.curvature
    p1, p2, p3 = _poses(scene)
    if name == "swing":
        return p3 - p1
    return (p2 - p1) / (p3 - p1) if p3 != p1 else 0.5


def apply(scene, values):
    """The scene with assumption values ``{name: value}`` set (every check re-run)."""
    c = scene.cable
    origin, axis = list(c.origin), list(c.axis)
    changes = {}
    for name, v in values.items():
        if name.startswith("fatigue."):
            changes[name] = float(v)
        elif name == "clamp_x":
            origin[0] = float(v)
        elif name == "clamp_z":
            origin[2] = float(v)
        elif name == "clamp_angle":
            axis = [math.cos(v), 0.0, math.sin(v)]
        elif name == "route_curvature":
            changes["cable.curvature"] = float(v)
    changes["cable.origin"] = origin
    changes["cable.axis"] = axis
    if "swing" in values or "pose2_at" in values:
        p2 = _poses(scene)[1]
        sw = float(values.get("swing", current(scene, "swing")))
        f = float(values.get("pose2_at", current(scene, "pose2_at")))
        p = {1: p2 - f * sw, 2: p2, 3: p2 + (1.0 - f) * sw}
        changes["trajectory.positions"] = [[p[k]] for k in CYCLE]
    return variant(scene, changes)


def bracket_on_arm(scene):
    """Where the route puts the bracket, in the frame of the link that holds it at pose 2
    (the installed pose), m."""
    from cable_sim.mechanics.cable import ChainShape
    from cable_sim.runs.build import make_robot
    c = scene.cable
    shape = ChainShape(c.length, c.elements, c.origin, c.axis, c.width_direction,
                       c.curvature)
    end = shape.frames([c.length])[0][0]
    robot = make_robot(scene)
    q = dict(zip(scene.trajectory.joints, scene.trajectory.positions[0]))
    zero = {j: 0.0 for j in q}
    st = robot.forward(q, zero, zero)[scene.attach.end_link]
    return st.R.T @ (end - st.p)


def violations(scene, lives, peak_strain):
    """The constraints' violations, each >= 0 (0: met), in the units ``PENALTY`` weighs:
    ordering per row (log10), swing (rad / 0.01), bracket (cm), strain (%)."""
    from cable_sim.runs.table3 import paper_log_lives
    side = np.sign(paper_log_lives()[:, 0] - paper_log_lives()[:, 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.nan_to_num(np.log10(lives[:, 0] / lives[:, 2]), nan=0.0, posinf=CAP,
                              neginf=-CAP)
    order = np.maximum(0.0, ORDER_MARGIN - side * ratio)
    swing = max(0.0, MIN_SWING - abs(current(scene, "swing"))) * 100.0
    b = bracket_on_arm(scene)
    (lo, hi), off = BRACKET_BOX
    box = (max(0.0, lo - b[0]) + max(0.0, b[0] - hi)
           + max(0.0, abs(b[2]) - off) + abs(b[1])) * 100.0
    strain = max(0.0, peak_strain - MAX_STRAIN) * 100.0
    return np.concatenate([order, [swing, box, strain]])


def rows_in_order(lives, target=None):
    """How many rows of ``lives`` (6, 3) order the three methods as Table 3 (or as
    ``target``, log10 lives) does (``table3.ordering_matches``)."""
    from cable_sim.runs.table3 import ordering_matches, paper_log_lives
    ref = 10.0 ** (paper_log_lives() if target is None else np.asarray(target, float))
    return sum(ordering_matches(m, p) for m, p in zip(lives, ref))


def draw_starts(scene, names, n, seed=1):
    """``n`` random values of the simulated assumptions in ``names`` (a list of dicts; the
    others keep the scene's values), each putting the bracket in ``BRACKET_BOX`` (drawn
    again until it does: geometry only, no simulation).  Uniform within the bounds, except
    the swing: log-uniform in [MIN_SWING, its bound] (the swing's sign only swaps poses 1
    and 3, the same closed cycle).  ``seed``: numpy's default generator."""
    rng = np.random.default_rng(seed)
    geo = [nm for nm in names if ASSUMPTIONS[nm].simulated]
    (lo, hi), off = BRACKET_BOX
    out, tries = [], 0
    while len(out) < n and geo:
        tries += 1
        if tries > 1000 * n:
            raise SceneError(f"{scene.path}: no draw of {', '.join(geo)} puts the bracket "
                             "on the arm (BRACKET_BOX)")
        v = {}
        for nm in geo:
            a = ASSUMPTIONS[nm]
            v[nm] = (math.exp(rng.uniform(math.log(MIN_SWING), math.log(a.high)))
                     if nm == "swing" else rng.uniform(a.low, a.high))
        b = bracket_on_arm(apply(scene, v))
        if lo <= b[0] <= hi and abs(b[2]) <= off and abs(b[1]) < 1e-9:
            out.append(v)
    return out


def best_sn(cycles, fat, names, target=None):
    """The S-N line in ``names`` (``fatigue.m``, ``fatigue.Sc``; others kept) that fits
    ``cycles`` to Table 3 (or to ``target``, log10 lives (6, 3)) best, within the bounds:
    ``{name: value}``.  On a Basquin line every life scales as Sc^m, so at given m the best
    log10 Sc is closed-form (the mean residual over m); m by a bounded scalar search."""
    from dataclasses import replace

    from scipy.optimize import minimize_scalar
    from cable_sim.runs.table3 import paper_log_lives
    a_m, a_s = ASSUMPTIONS["fatigue.m"], ASSUMPTIONS["fatigue.Sc"]
    ref = paper_log_lives() if target is None else np.asarray(target, float)

    def at(m):
        f = replace(fat, m=float(m))
        with np.errstate(divide="ignore"):
            r = np.log10(lives_from_cycles(cycles, f)) - ref
        if not np.all(np.isfinite(r)):
            return np.inf, f.Sc
        if "fatigue.Sc" not in names:
            return float(np.mean(r ** 2)), f.Sc
        lsc = np.clip(math.log10(f.Sc) - r.mean() / m, math.log10(a_s.low),
                      math.log10(a_s.high))
        r = r + m * (lsc - math.log10(f.Sc))
        return float(np.mean(r ** 2)), 10.0 ** lsc
    m = fat.m
    if "fatigue.m" in names:
        m = minimize_scalar(lambda m: at(m)[0], bounds=(a_m.low, a_m.high),
                            method="bounded", options={"xatol": 1e-3}).x
    out = {"fatigue.Sc": at(m)[1]} if "fatigue.Sc" in names else {}
    return {**({"fatigue.m": float(m)} if "fatigue.m" in names else {}), **out}


def _to_x(name, v):
    return math.log10(v) if ASSUMPTIONS[name].log else float(v)


def _from_x(name, x):
    return 10.0 ** x if ASSUMPTIONS[name].log else float(x)


def fit_table3(scene, names=DEFAULT_FIT, max_sims=300, progress=False, diff_step=1e-3,
               target=None, constrain=True, starts=0, seed=1):
    """Fit ``names`` (keys of ``ASSUMPTIONS``) of ``scene`` to Table 3, starting from the
    scene's values, or with ``starts`` > 0 from the best of the scene's values and that many
    random draws (``draw_starts(seed)``, one simulation each, on top of ``max_sims``).
    ``target``: log10 lives (6, 3) to fit instead of the paper's (a test with known
    parameters); ``constrain``: add the constraints' penalty rows.

    Returns a dict: ``fitted`` ``{name: {value, start, std_error, ci95, unit}}``,
    ``comparison`` (``table3.compare`` at the optimum), ``rms_log10``, ``simulations``,
    ``converged``, ``message``, ``correlation``, ``not_identifiable``, ``scene`` (the
    fitted Scene).
    """
    from scipy.optimize import least_squares
    unknown = [n for n in names if n not in ASSUMPTIONS]
    if unknown:
        raise SceneError(f"--fit: unknown assumption(s) {', '.join(unknown)} (known: "
                         f"{', '.join(ASSUMPTIONS)})")
    check_cycle(scene)
    # one choice of "auto" kernels for every trial, at the budget's number of runs
    scene = variant(scene, {"solver.kernels": choose_kernels(scene, repeats=max_sims)})
    names = list(names)
    start = {n: current(scene, n) for n in names}
    x0 = np.array([_to_x(n, start[n]) for n in names])
    lo = np.array([_to_x(n, ASSUMPTIONS[n].low) for n in names])
    hi = np.array([_to_x(n, ASSUMPTIONS[n].high) for n in names])
    outside = [n for n, x, a, b in zip(names, x0, lo, hi) if not a <= x <= b]
    if outside:
        raise SceneError(f"{scene.path}: start value outside the fit's bounds: "
                         + ", ".join(f"{n} = {start[n]:g} not in [{ASSUMPTIONS[n].low:g}, "
                                     f"{ASSUMPTIONS[n].high:g}]" for n in outside))
    geo = [i for i, n in enumerate(names) if ASSUMPTIONS[n].simulated]
    cache, count = {}, {"sims": 0}
    best = {"cost": np.inf, "x": x0.copy()}
    prog = Progress(max_sims + starts, "simulations (budget)", "table3 fit",
                    enabled=progress)

    def trial(x):
        sc = apply(scene, {n: _from_x(n, v) for n, v in zip(names, x)})
        k = tuple(np.round(x[geo], 12))
        if k not in cache:
            count["sims"] += 1
            try:
                cyc, summ = run_cycles(sc)
                cache[k] = (cyc, summ["peak_strain"]["value"])
            except (SolverError, SceneError):
                cache[k] = None
            prog.update(count["sims"], note=f"rms {math.sqrt(best['cost'] / 18):.3f}")
        return sc, cache[k]

    n_pen = 9 if constrain else 0

    def residual(x):
        sc, found = trial(x)
        if found is None:
            return np.full(18 + n_pen, CAP)
        lives = lives_from_cycles(found[0], sc.fatigue)
        r = residuals(lives, target).ravel()
        c = float(r @ r)
        if constrain:
            pen = PENALTY * violations(sc, lives, found[1])
            r = np.concatenate([r, pen])
            c += float(pen @ pen)
        if c < best["cost"]:
            best.update(cost=c, x=x.copy())
        return r

    x_starts = [x0]
    if starts:
        x_starts = _best_starts(scene, names, x0, lo, hi, starts, seed, trial, residual,
                                target, LOCAL_FITS)
    drawn = count["sims"]                  # the draws are not the local fits' budget
    # each Jacobian costs one simulation per route or pose parameter
    max_nfev = max(2, max_sims // len(x_starts) // max(1, len(geo) + 1))
    fits = []
    for xs in x_starts:
        best.update(cost=np.inf, x=xs.copy())
        res = least_squares(residual, xs, bounds=(lo, hi), method="trf", x_scale="jac",
                            diff_step=diff_step, max_nfev=max_nfev, xtol=1e-8, ftol=1e-8)
        xf = res.x if 2 * res.cost <= best["cost"] + 1e-30 else best["x"]
        sc, found = trial(xf)
        rows = (rows_in_order(lives_from_cycles(found[0], sc.fatigue), target)
                if found is not None else -1)
        # the most rows in the table's order first (the hard goal), then the cost
        fits.append((-rows, min(best["cost"], 2 * res.cost), len(fits), xs, res, dict(best)))
    prog.close()
    *_, xs, res, best = min(fits, key=lambda f: f[:3])
    start = {n: _from_x(n, v) for n, v in zip(names, xs)}
    at_optimum = 2 * res.cost <= best["cost"] + 1e-30
    x = res.x if at_optimum else best["x"]
    # the statistics of the 18 cells (the penalty rows are zero where the constraints hold),
    # from the optimizer's Jacobian: at its final point, which may not be the best one seen
    st = fit_statistics(res.jac[:18], res.fun[:18], names)
    fitted = {}
    for i, n in enumerate(names):
        a, half = x[i], st["t95"] * st["std"][i]
        v = _from_x(n, a)
        # log parameters: the std error of the value from d(log10 v) = dv / (v ln 10)
        se = v * math.log(10) * st["std"][i] if ASSUMPTIONS[n].log else st["std"][i]
        fitted[n] = {"value": v, "start": start[n], "std_error": float(se),
                     "ci95": [_from_x(n, a - half), _from_x(n, a + half)],
                     "unit": ASSUMPTIONS[n].unit, "at_bound": bool(a <= lo[i] + 1e-9
                                                                  or a >= hi[i] - 1e-9)}
    sc, found = trial(x)
    cmp = viol = None
    if found is not None:
        lives = lives_from_cycles(found[0], sc.fatigue)
        cmp = compare(lives)
        v = violations(sc, lives, found[1])
        viol = {"ordering": v[:6].tolist(), "swing": float(v[6]), "bracket": float(v[7]),
                "strain": float(v[8]), "met": bool(np.all(v == 0.0)),
                "peak_strain": found[1], "bracket_on_arm_m": bracket_on_arm(sc).tolist()}
    converged = bool(res.status > 0 and count["sims"] - drawn < max_sims)
    return {"fitted": fitted, "comparison": cmp, "constraints": viol,
            "rms_log10": cmp["rms_log10"] if cmp else float("nan"),
            "simulations": count["sims"], "draws": starts, "converged": converged,
            "message": res.message if converged else
            f"did not converge: {res.message} (best point found is reported)",
            "correlation": st["correlation"], "not_identifiable": st["not_identifiable"],
            "statistics_at": "the reported point" if at_optimum else
            "the optimizer's final point (a better point seen on the way is reported)",
            "scene": sc}


def _best_starts(scene, names, x0, lo, hi, n, seed, trial, residual, target, k):
    """The starts of the local fits: the best ``k`` of the scene's values and ``n`` random
    draws, each at its best S-N line: first those with the table's order in the most rows
    (what a local fit seldom changes: a row's order flips only where its mean stress
    changes sign), then by the least cost (18 cells and penalty rows)."""
    cands = [x0] + [np.array([_to_x(nm, d.get(nm, _from_x(nm, x)))
                              for nm, x in zip(names, x0)])
                    for d in draw_starts(scene, names, n, seed)]
    scored = []
    for x in cands:
        sc, found = trial(x)
        if found is None:
            continue
        sn = best_sn(found[0], sc.fatigue, names, target)
        x = np.clip([_to_x(nm, sn.get(nm, _from_x(nm, v))) for nm, v in zip(names, x)],
                    lo, hi)
        r = residual(x)
        sc = apply(scene, {nm: _from_x(nm, v) for nm, v in zip(names, x)})
        rows = rows_in_order(lives_from_cycles(found[0], sc.fatigue), target)
        scored.append((-rows, float(r @ r), len(scored), x))
    scored.sort(key=lambda t: t[:3])
    return [t[3] for t in scored[:k]] or [x0]


def scene_fragment(scene):
    """The fitted assumptions as the scene file's lines (to paste into a scene)."""
    c, f, tr = scene.cable, scene.fatigue, scene.trajectory
    vec = ", ".join(f"{v:.6g}" for v in c.origin)
    ax = ", ".join(f"{v:.6g}" for v in c.axis)
    pos = ", ".join(f"[{p[0]:.6g}]" for p in tr.positions)
    return "\n".join([
        "[cable]", f"origin = [{vec}]", f"axis = [{ax}]", f"curvature = {c.curvature:.6g}",
        "[trajectory]", f"positions = [{pos}]",
        "[fatigue]", f"m = {f.m:.6g}", f"Sc = {f.Sc:.6g}"])
