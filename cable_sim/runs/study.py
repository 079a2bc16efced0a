"""Work-precision study: error against run time over ladders of discretisations.

Each *variant* is a ladder of runs refining one setting by factors of 2 from the scene's
own value: ``elements`` (the mesh of the scene's element), ``<kind> elements`` (the same
ladder with another element kind: one line per element on the work-precision plot) and
``dt`` (the time step, dynamic scenes).

Errors of the mesh ladders are measured against one reference common to every element: the
scene's own element's (the ``elements`` ladder) when it extrapolates, else the most
converged ladder's (the smallest relative change between its two finest rungs).  Element
kinds are different models and need not converge to the same answer (a shear-deformable
section against an Euler-Bernoulli cable), so each other ladder's own converged value is
given too (``own``), with its offset from the reference.  A ladder's reference is the Richardson
extrapolation of its three finest rungs when their observed order p is in (0.5, 8)
(``x* = x3 + (x3 - x2) / (2^p - 1)``), else its finest rung; the table says which.  The
``dt`` ladder has its own reference (the time error).

The cheapest setting within a tolerance is judged on a rung's *total* error: its own plus
the time error the scene's step carries (the coarsest rung of the ``dt`` ladder).
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np

from cable_sim.mechanics.elements.registry import ELEMENT_KINDS
from cable_sim.io.progress import Progress
from cable_sim.runs.build import with_kernels
from cable_sim.runs.job import run_job
from cable_sim.scene import SceneError, variant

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


def default_quantity(scene):
    """``life`` for a dynamic scene with fatigue data, else the peak strain at its points."""
    return "life" if scene.fatigue_given and scene.dynamic else "peak_strain"


def check_quantity(scene, quantity):
    """The quantity a scene can give, before any rung runs (SceneError otherwise)."""
    if quantity not in QUANTITIES:
        raise SceneError(f"--quantity must be one of {', '.join(QUANTITIES)}")
    if quantity == "life" and not scene.fatigue_given:
        raise SceneError(f"{scene.path}: --quantity life needs the scene's [fatigue] section "
                         "(this scene has none); use --quantity peak_strain or tip")
    if quantity == "life" and not scene.dynamic:
        raise SceneError(f"{scene.path}: --quantity life needs a dynamic scene (a static "
                         "one has no load cycles); use --quantity peak_strain or tip")


def rung_cost(scene, key, value):
    """Relative cost of a rung: elements times steps, against the scene's own setting."""
    c, sv = scene.cable, scene.solver
    if key == "cable.elements":
        return value / c.elements
    return sv.dt / value


def _quantity(job, quantity):
    s = job.summary
    if quantity == "tip":
        # displacement of the end node from its stress-free reference position
        ref = job.sim.cable.q_ref[job.sim.tip_index: job.sim.tip_index + 3]
        disp = np.array(s["tip_position_m"]) - ref
        return float(np.linalg.norm(disp)), s["error_estimate"].get("tip_position_norm_m",
                                                                   float("nan"))
    if quantity == "life":
        crit = s["critical_point"]
        m = job.life["methods"][0]
        life = s["life_repeats"][crit][m]
        err = s["error_estimate"]
        est = err.get("critical_life_rel", err.get("life_rel", float("nan"))) * life
        return float(life), est
    # the largest |axial strain| at any point of interest over the run
    strains = [np.max(np.abs(v)) for k, v in job.columns.items() if k.startswith("axial_strain:")]
    return float(max(strains)), float("nan")


def ladders(scene, levels=3, elements=None):
    """Variant name -> (scene changes of the variant, list of (key, value) coarse to fine).

    ``elements``: the element kinds to compare (default: every kind; the scene's own is the
    ``elements`` ladder).
    """
    c, sv = scene.cable, scene.solver
    kinds = list(ELEMENT_KINDS) if elements is None else list(elements)
    mesh = [("cable.elements", c.elements * 2**k) for k in range(levels)]
    out = {}
    if c.element in kinds:
        out["elements"] = ({}, mesh)
    for kind in kinds:
        if kind != c.element:
            out[f"{kind} elements"] = ({"cable.element": kind, "cable.integration": "default",
                                        "cable.strain_recovery": "auto"}, mesh)
    if scene.dynamic:
        out["dt"] = ({}, [("solver.dt", sv.dt / 2**k) for k in range(levels)])
    return out


def run_study(scene, quantity=None, levels=3, progress=False, elements=None):
    """Run every ladder; returns (rungs, references) with errors and observed orders.

    ``progress``: report on stderr (``io.progress.Progress``) in units of the scene's own
    run's cost (elements times steps), so the time left is estimated from the rungs done.
    """
    quantity = quantity or default_quantity(scene)
    check_quantity(scene, quantity)
    life = quantity == "life"
    rungs, refs = [], {}
    # Warm-up (compiled kernels, imports) so the first rung's time is not inflated.
    warm = {"solver.error_estimate": "none"}
    if scene.dynamic:
        warm.update({"scene.duration": 10 * scene.solver.dt, "trajectory.repeat": 1})
    plan = ladders(scene, levels, elements)
    total = sum(rung_cost(scene, k, v) for _, ladder in plan.values() for k, v in ladder)
    # one choice of "auto" kernels for every rung (their times are compared): for the whole
    # study, ``total`` runs of the scene's cost
    scene = with_kernels(scene, repeats=total)
    bar = Progress(total, "runs of the scene's cost", "study", enabled=bool(progress))
    done = 0.0
    for changes, _ in plan.values():
        run_job(variant(scene, {**changes, **warm}), life=False)
    rows = {}
    for name, (changes, ladder) in plan.items():
        sc0 = variant(scene, changes) if changes else scene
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
        rows[name] = row
        refs[name] = _reference(row)
    bar.close(note="done")
    mesh = [n for n in rows if n != "dt"]
    if mesh:
        own = "elements" in mesh and refs["elements"]["method"] == "richardson"
        best = "elements" if own else min(mesh, key=lambda n: _last_change(rows[n]))
        common = dict(refs[best], ladder=best)
        for n in mesh:
            refs[n] = common if n == best else dict(common, own=refs[n])
    for name, row in rows.items():
        for r in row:
            r.reference = refs[name]["value"]
            r.error = abs(r.quantity - r.reference) / max(abs(r.reference), 1e-300)
        for a, b in zip(row, row[1:]):
            if a.error > 0 and b.error > 0:
                b.order = math.log2(a.error / b.error)
        rungs += row
    # the scene's step carries its time error into every mesh rung (and vice versa: the
    # scene's own mesh error into every dt rung)
    time_err = rows["dt"][0].error if "dt" in rows else 0.0
    mesh_err = rows["elements"][0].error if "elements" in rows else 0.0
    for r in rungs:
        r.total_error = r.error + (mesh_err if r.variant == "dt" else time_err)
    return rungs, refs


def _last_change(row):
    x = [r.quantity for r in row]
    return abs(x[-1] - x[-2]) / max(abs(x[-1]), 1e-300) if len(x) > 1 else math.inf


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
             f"{'variant':<22}{'setting':<16}{'value':>10}{'wall s':>9}{'quantity':>13}"
             f"{'error':>10}{'total':>10}{'order':>7}{'estimate':>10}"]
    for r in rungs:
        est = r.error_estimate / abs(r.reference) if r.reference else float("nan")
        lines.append(f"{r.variant:<22}{r.setting:<16}{r.value:>10.4g}{r.wall_s:>9.2f}"
                     f"{r.quantity:>13.5g}{r.error:>10.2e}{r.total_error:>10.2e}"
                     f"{r.order:>7.2f}{est:>10.2e}")
    shown = set()
    for v, ref in refs.items():
        key = (ref["value"], ref.get("ladder"))
        if key in shown:
            continue
        shown.add(key)
        users = [u for u, rf in refs.items() if (rf["value"], rf.get("ladder")) == key]
        lines.append(f"reference for {', '.join(users)}: {ref['value']:.6g} ({_how(ref)}"
                     + (f", of the {ref['ladder']} ladder" if "ladder" in ref else "") + ")")
    for v, ref in refs.items():
        if "own" in ref:
            o = ref["own"]
            lines.append(f"{v} on their own converge to {o['value']:.6g} ({_how(o)}): "
                         f"{100 * (o['value'] / ref['value'] - 1):+.1f} % from the reference")
    if tolerance is not None:
        best = cheapest(rungs, tolerance)
        lines.append(f"cheapest setting within {100 * tolerance:g} %: " +
                     (f"{best.variant} {best.setting} = {best.value:g} ({best.wall_s:.2f} s, "
                      f"total error {best.total_error:.2e})" if best else "none of the rungs"))
    return "\n".join(lines)


def _how(ref):
    return ref["method"] + (f", observed order {ref['order']:.2f}"
                            if ref["method"] == "richardson" else "")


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
            for r in rr:
                ax.annotate(f"{r.value:g}", (r.wall_s, r.error), fontsize=6,
                            textcoords="offset points", xytext=(3, 3))
            drawn += 1
    if tolerance:
        ax.axhline(tolerance, color="grey", ls="--", lw=0.8, label=f"tolerance {tolerance:g}")
    ax.set_xlabel("run time, s")
    ax.set_ylabel(f"relative error of {quantity}")
    ax.set_title("work-precision (points: elements or dt)")
    ax.grid(True, which="both", lw=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return drawn
