"""The paper's Table 3 cell by cell: a scene's lives against Yoon, Park & Yim (2008).

Table 3 of Yoon, Park & Yim, *Fatigue life prediction of a cable harness in an industrial
robot using dynamic simulation*, J. Mech. Sci. Tech. 22 (2008) 484-489, gives the life in
repeats of the motion cycle at six points (top and bottom of each of its three elements)
for three mean-stress methods (Goodman, Gerber, none): 18 numbers.  A scene whose
``[[points]]`` carry the paper's names (``elem1_top`` ... ``elem3_bottom``) is compared
with them here: the residual of every cell in log10(life), their rms, and whether each row
orders the three methods as the paper does.

What the paper's numbers themselves say (one dominant cycle per point, ``x = mean / Su``):
``life_goodman / life_none = (1 - x)^m`` and ``life_gerber / life_none = (1 - x|x|)^m``
when compressive means are credited (``fatigue.compressive_mean = "credit"``); rows A, C
and E give m = 7.2, 6.8 and 6.9 on amplitude, rows C and E a compressive mean (both
corrections *lengthen* the life there).
"""

import numpy as np

from cable_sim.fatigue.damage import miner_damage
from cable_sim.runs.job import run_job
from cable_sim.runs.life import make_curve, material
from cable_sim.scene import SceneError, variant

#: The methods of Table 3, in its column order.
METHODS = ("goodman", "gerber", "none")

#: Table 3: row letter, point name, life in repeats for (goodman, gerber, none).
PAPER_TABLE3 = (
    ("A", "elem1_top", (1.99e5, 6.07e5, 7.46e5)),
    ("B", "elem1_bottom", (9.95e6, 1.15e7, 1.15e7)),
    ("C", "elem2_top", (9.62e6, 5.84e6, 5.57e6)),
    ("D", "elem2_bottom", (1.21e6, 1.63e6, 1.66e6)),
    ("E", "elem3_top", (8.67e6, 5.46e6, 5.25e6)),
    ("F", "elem3_bottom", (1.29e6, 2.17e6, 2.25e6)),
)

#: Table 3's point names, row order.
POINTS = tuple(name for _, name, _ in PAPER_TABLE3)

#: Residual of a cell whose model life is infinite or zero (log10 units): large, finite.
CAP = 5.0


def paper_log_lives():
    """log10 of Table 3, shape (6, 3): rows A-F, columns goodman, gerber, none."""
    return np.log10(np.array([v for _, _, v in PAPER_TABLE3]))


def check_points(scene):
    """SceneError unless the scene counts every point of Table 3 and every method."""
    names = {p.name for p in scene.points}
    missing = [n for n in POINTS if n not in names]
    if missing:
        raise SceneError(f"{scene.path}: Table 3 needs [[points]] named {', '.join(missing)}")
    lacking = [m for m in METHODS if m not in scene.fatigue.methods]
    if lacking:
        raise SceneError(f"{scene.path}: fatigue.methods lacks {', '.join(lacking)} (Table 3 "
                         "compares goodman, gerber and none)")


def run_cycles(scene, progress=False):
    """Run ``scene`` (no error-estimate companions, only its own points) and return the
    counted cycles ``{point: (c, 3) [range, mean, count]}`` of Table 3's points and the run
    summary.  The cycles are scaled by ``fatigue.stress_factor``."""
    check_points(scene)
    sc = variant(scene, {"solver.error_estimate": "none", "fatigue.default_points": False})
    res = run_job(sc, life=True, progress=progress)
    return {n: res.life["cycles"][n] for n in POINTS}, res.summary


def lives_from_cycles(cycles, fat):
    """Life in repeats per point and method, shape (6, 3), from counted cycles and the
    ``[fatigue]`` spec ``fat`` (its curve, strengths and compressive-mean convention)."""
    curve, mat = make_curve(fat), material(fat)
    out = np.empty((len(POINTS), len(METHODS)))
    for i, name in enumerate(POINTS):
        for j, m in enumerate(METHODS):
            d = miner_damage(cycles[name], curve, m, **mat)
            out[i, j] = 1.0 / d if d > 0 else np.inf
    return out


def residuals(lives, target=None):
    """log10(model / paper) per cell, shape (6, 3); infinite or zero lives at +-CAP.
    ``target``: other log10 lives, shape (6, 3), in place of the paper's."""
    ref = paper_log_lives() if target is None else np.asarray(target, float)
    with np.errstate(divide="ignore"):
        r = np.log10(lives) - ref
    return np.clip(np.nan_to_num(r, nan=CAP, posinf=CAP, neginf=-CAP), -CAP, CAP)


def _rank(values, digits=None):
    """Pairwise order of a row: +1, -1 or 0 (equal to ``digits`` significant digits)."""
    v = np.array([float(f"{x:.{digits - 1}e}") for x in values]) if digits else np.asarray(values)
    return np.sign(v[:, None] - v[None, :])


def ordering_matches(model_row, paper_row):
    """True when the model orders the three methods as the paper: every pair the paper
    separates (at its 3 significant digits) is in the same order; a pair it prints equal
    (row B: Gerber = none, 1.15e7) may fall either way."""
    p, m = _rank(paper_row, 3), _rank(model_row)
    strict = p != 0
    return bool(np.all(m[strict] == p[strict]))


def compare(lives):
    """Every cell against the paper: ``cells`` (row, point, method, paper, model,
    residual), ``rms_log10`` over the 18 cells, ``ordering`` per row (True when it
    matches) and ``ordering_all``."""
    r = residuals(lives)
    cells, order = [], {}
    for i, (row, name, paper) in enumerate(PAPER_TABLE3):
        for j, m in enumerate(METHODS):
            cells.append({"row": row, "point": name, "method": m, "paper": paper[j],
                          "model": float(lives[i, j]), "residual_log10": float(r[i, j])})
        order[row] = ordering_matches(lives[i], paper)
    return {"cells": cells, "rms_log10": float(np.sqrt(np.mean(r**2))),
            "max_abs_log10": float(np.abs(r).max()), "ordering": order,
            "ordering_all": all(order.values())}


def converged_variant(scene, elements=16):
    """The same scene on the default element and a converged mesh (the strain recovered
    as that element does best): what the paper's discretisation error is measured against
    (README, "Work-precision": 16 elements within 2 % of 32 on the paper's motion)."""
    return variant(scene, {"cable.element": "ancf_cable", "cable.elements": elements,
                           "cable.strain_recovery": "auto"})


def format_comparison(cmp, other=None, labels=("model", "converged")):
    """The 18 cells as a table: paper, this model, residual (and a second model's)."""
    head = f"{'row':<4}{'point':<14}{'method':<9}{'paper':>11}{labels[0]:>12}{'log10 res':>11}"
    if other is not None:
        head += f"{labels[1]:>12}{'log10 res':>11}"
    lines = [head]
    cells2 = other["cells"] if other is not None else [None] * len(cmp["cells"])
    for c, c2 in zip(cmp["cells"], cells2):
        line = (f"{c['row']:<4}{c['point']:<14}{c['method']:<9}{c['paper']:>11.3e}"
                f"{c['model']:>12.3e}{c['residual_log10']:>+11.3f}")
        if c2 is not None:
            line += f"{c2['model']:>12.3e}{c2['residual_log10']:>+11.3f}"
        lines.append(line)
    for name, res in ((labels[0], cmp), (labels[1], other)):
        if res is None:
            continue
        bad = [k for k, ok in res["ordering"].items() if not ok]
        lines.append(f"{name}: rms of log10(life) over 18 cells {res['rms_log10']:.3f} "
                     f"(a factor {10 ** res['rms_log10']:.2f}), largest {res['max_abs_log10']:.3f}; "
                     "ordering of the three methods as the paper's in "
                     f"{6 - len(bad)}/6 rows" + (f" (not in {', '.join(bad)})" if bad else ""))
    return "\n".join(lines)
