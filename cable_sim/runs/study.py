"""Work-precision study: error against run time over ladders of discretisations.

The cheapest setting within a tolerance is judged on a rung's *total* error: its own
plus the errors the scene's other settings carry (the coarsest rung of each other ladder).

Each *variant* is a ladder of runs refining one setting by factors of 2 from the scene's
own value: ``elements`` (mesh), ``dt`` (time step) and, when the material has nu > 0,
``full_integration`` (the element's other stiffness integration, on the mesh ladder).
A rung's error is measured against the ladder's reference: the Richardson extrapolation
of its three finest rungs when their observed order p is in (0.5, 8)
(``x* = x3 + (x3 - x2) / (2^p - 1)``), else the finest rung; the table says which.
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np

from cable_sim.runs.job import run_job
from cable_sim.scene import variant

QUANTITIES = ("life", "peak_strain", "tip")


@dataclass
class Rung:
    """One run of a ladder."""

    variant: str
    setting: str
    value: float
    wall_s: float
    quantity: float
    error_estimate: float
    error: float = float("nan")
    order: float = float("nan")
    reference: float = float("nan")
    total_error: float = float("nan")
    extra: dict = field(default_factory=dict)


def _quantity(job, quantity):
    s = job.summary
    if quantity == "tip":
        # displacement of the end node from its stress-free reference position
        ref = job.sim.cable.q_ref[job.sim.tip_index: job.sim.tip_index + 3]
        disp = np.array(s["tip_position_m"]) - ref
        return float(np.linalg.norm(disp)), s["error_estimate"].get("tip_position_norm_m",
                                                                   float("nan"))
    crit = s["critical_point"]
    if quantity == "life":
        m = job.life["methods"][0]
        life = s["life_repeats"][crit][m]
        est = s["error_estimate"].get("life_rel", float("nan")) * life
        return float(life), est
    pt = next(p for p in s["points"] if p["name"] == crit)
    return float(max(abs(pt["max"]), abs(pt["min"]))), float("nan")


def ladders(scene, levels=3):
    """Variant name -> list of (setting key, value) from coarse to fine."""
    c, sv = scene.cable, scene.solver
    out = {"elements": [("cable.elements", c.elements * 2**k) for k in range(levels)]}
    if scene.dynamic:
        out["dt"] = [("solver.dt", sv.dt / 2**k) for k in range(levels)]
    nu = c.youngs_modulus / (2 * c.shear_modulus) - 1
    if abs(nu) > 1e-12:
        other = "full" if c.integration == "poisson_split" else "poisson_split"
        out[f"{other}_integration"] = [("cable.elements", c.elements * 2**k)
                                       for k in range(levels)]
    return out


def default_quantity(scene):
    """``life`` for a dynamic scene with fatigue data, else ``tip``."""
    return "life" if scene.fatigue_given and scene.dynamic else "tip"


def check_quantity(scene, quantity):
    """The quantity a scene can give, before any rung runs (SceneError otherwise)."""
    from cable_sim.scene import SceneError
    if quantity not in QUANTITIES:
        raise SceneError(f"--quantity must be one of {', '.join(QUANTITIES)}")
    if quantity != "tip" and not scene.fatigue_given:
        raise SceneError(f"{scene.path}: --quantity {quantity} needs the scene's [fatigue] "
                         "section (this scene has none); use --quantity tip")
    if quantity == "life" and not scene.dynamic:
        raise SceneError(f"{scene.path}: --quantity life needs a dynamic scene (a static "
                         "one has no load cycles); use --quantity tip or peak_strain")


def rung_cost(scene, key, value):
    """Relative cost of a rung: elements times steps, against the scene's own setting."""
    c, sv = scene.cable, scene.solver
    if key == "cable.elements":
        return value / c.elements
    return sv.dt / value


def run_study(scene, quantity="life", levels=3, progress=False):
    """Run every ladder; returns (rungs, references) with errors and observed orders.

    ``progress``: report on stderr (``io.progress.Progress``) in units of the scene's own
    run's cost (elements times steps), so the time left is estimated from the rungs done.
    """
    from cable_sim.io.progress import Progress
    check_quantity(scene, quantity)
    base = scene
    life = quantity != "tip"
    all_ladders = ladders(scene, levels)
    total = sum(rung_cost(scene, k, v) for ladder in all_ladders.values() for k, v in ladder)
    bar = Progress(total, "runs of the scene's cost", "study", enabled=bool(progress))
    done = 0.0
    rungs, refs = [], {}
    # Warm-up (compiled kernels, imports) so the first rung's time is not inflated.
    warm = {"solver.error_estimate": "none"}
    if scene.dynamic:
        warm.update({"scene.duration": 10 * scene.solver.dt, "trajectory.repeat": 1})
    run_job(variant(base, warm), life=False)
    for name, ladder in all_ladders.items():
        sc0 = base
        if name.endswith("_integration"):
            sc0 = variant(base, {"cable.integration": name.replace("_integration", "")})
        row = []
        for key, value in ladder:
            sc = variant(sc0, {key: value})
            bar.update(done, note=f"running {name}: {key} = {value:g}")
            t0 = time.perf_counter()
            job = run_job(sc, life=life)
            wall = time.perf_counter() - t0
            done += rung_cost(scene, key, value)
            bar.update(done, note=f"done {name}: {key} = {value:g}")
            q, est = _quantity(job, quantity)
            row.append(Rung(name, key, value, job.summary["run_time_s"], q, est,
                            extra={"total_wall_s": wall}))
        refs[name] = _reference(row)
        for r in row:
            r.reference = refs[name]["value"]
            r.error = abs(r.quantity - r.reference) / max(abs(r.reference), 1e-300)
        for a, b in zip(row, row[1:]):
            if a.error > 0 and b.error > 0:
                b.order = math.log2(a.error / b.error)
        rungs += row
    bar.close(note="done")
    # A rung refines one setting; its other settings stay at the scene's own values, whose
    # errors (the coarsest rung of each other ladder) add to its own.
    base_err = {v: next(r.error for r in rungs if r.variant == v) for v in refs}
    for r in rungs:
        r.total_error = r.error + sum(e for v, e in base_err.items()
                                      if v != r.variant and not v.endswith("_integration")
                                      and not r.variant.endswith("_integration"))
    return rungs, refs


def _reference(row):
    x = [r.quantity for r in row]
    if len(x) >= 3:
        d1, d2 = abs(x[-2] - x[-3]), abs(x[-1] - x[-2])
        if d1 > 0 and d2 > 0:
            p = math.log2(d1 / d2)
            if 0.5 < p < 8:
                return {"value": x[-1] + (x[-1] - x[-2]) / (2**p - 1), "method": "richardson",
                        "order": p}
    return {"value": x[-1], "method": "finest rung", "order": float("nan")}


def cheapest(rungs, tolerance):
    """The rung with the least wall time whose total error (its own plus the scene's other
    settings' errors) is within ``tolerance``, or None."""
    ok = [r for r in rungs if r.total_error <= tolerance]
    return min(ok, key=lambda r: r.wall_s) if ok else None


def format_study(rungs, refs, quantity, tolerance=None):
    """The study's table (one row per rung)."""
    lines = [f"work-precision study of {quantity} (errors relative to the reference; "
             "'estimate' is the run's own error_estimate)",
             f"{'variant':<20}{'setting':<18}{'value':>10}{'wall s':>9}{'quantity':>13}"
             f"{'error':>10}{'total':>10}{'order':>7}{'estimate':>10}"]
    for r in rungs:
        est = r.error_estimate / abs(r.reference) if r.reference else float("nan")
        lines.append(f"{r.variant:<20}{r.setting:<18}{r.value:>10.4g}{r.wall_s:>9.2f}"
                     f"{r.quantity:>13.5g}{r.error:>10.2e}{r.total_error:>10.2e}"
                     f"{r.order:>7.2f}{est:>10.2e}")
    for v, ref in refs.items():
        lines.append(f"reference for {v}: {ref['value']:.6g} ({ref['method']}"
                     + (f", observed order {ref['order']:.2f})" if ref["method"] == "richardson"
                        else ")"))
    if tolerance is not None:
        best = cheapest(rungs, tolerance)
        lines.append(f"cheapest setting within {100 * tolerance:g} %: " +
                     (f"{best.variant} {best.setting} = {best.value:g} ({best.wall_s:.2f} s, "
                      f"total error {best.total_error:.2e})" if best else "none of the rungs"))
    return "\n".join(lines)


def write_csv(path, rungs):
    """``study.csv``."""
    import csv
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", "setting", "value", "wall_s", "quantity", "error",
                    "total_error", "order", "error_estimate_rel"])
        for r in rungs:
            est = r.error_estimate / abs(r.reference) if r.reference else float("nan")
            w.writerow([r.variant, r.setting, r.value, r.wall_s, r.quantity, r.error,
                        r.total_error, r.order, est])


def plot(path, rungs, quantity, tolerance=None):
    """``study.png``: error against run time, log-log, one line per variant; returns the
    number of variant lines drawn (a rung with zero error cannot be drawn on a log axis)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    drawn = 0
    for v in dict.fromkeys(r.variant for r in rungs):
        rr = [r for r in rungs if r.variant == v and r.error > 0]
        if rr:
            ax.loglog([r.wall_s for r in rr], [r.error for r in rr], "o-", label=v)
            drawn += 1
    if tolerance:
        ax.axhline(tolerance, color="grey", ls="--", lw=0.8, label=f"tolerance {tolerance:g}")
    ax.set_xlabel("run time, s")
    ax.set_ylabel(f"relative error of {quantity}")
    ax.set_title("work-precision")
    ax.grid(True, which="both", lw=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return drawn
