"""Dense (LAPACK getrf), banded (LAPACK gbtrf on the reordered KKT matrix) and sparse
(SuperLU) algebra of the iteration matrix.

Two ladders: the swing scene from 3 to 200 elements (one chain, clamped: half bandwidth
11 after reordering at every size), and stars of k chains tied at one node (a harness
break-out: the band widens with k).  Per format: the assembly of the iteration matrix
(``Model.iteration_matrix``), its factorization, and one solve as the compiled Newton loop
does it (``_linear_kernels.factor_solve``; SuperLU's own solve for sparse).  CPU time
(``time.process_time``), median of 5 rounds: the machine is shared, and CPU time is what
one process costs.  A step of the swing scene makes ~2.7 solves and one factorization in
~20 steps (2000 steps: ~5400 iterations, 92 to 179 factorizations), so ``step`` =
(assembly + factorization) / 20 + 2.7 solves.

These figures set ``cable_sim.mechanics.model``: banded wherever its storage (3 h + 1 rows)
is no larger than the dense matrix and the half bandwidth h is at most ``BAND_WIDENING``
times the widest coupled block; otherwise dense up to ``DENSE_LIMIT`` unknowns, then sparse.

Measured (us CPU; 2 shared cores, load ~5)::

         swing  unknowns  h | dense: asm  fact  solve  step | band: asm  fact  solve  step | sparse: asm  fact  solve  step
             3        29 11 |         35    13    1.4     6 |        18     6    1.4     5 |         537    29    4.2    40
             8        59 11 |         54    36    2.7    12 |        27    14    2.0     7 |         588    45    6.1    48
            16       107 11 |         88   101    5.8    25 |        42    21    2.9    11 |         634    50   10.1    61
            32       203 11 |        171   412   18.5    79 |        72    40    4.9    19 |         736    72   17.9    89
            48       299 11 |        348  1184   38.2   180 |       104    54    6.4    25 |         787    99   23.5   108
            64       395 11 |       1261  2546   69.1   377 |       155    76    8.1    33 |         934   114   33.8   144
           128       779 11 |          -     -      -     - |       339   133   14.8    64 |        1191   211   60.1   232
           200      1211 11 |          -     -      -     - |       464   210   22.7    95 |        1446   332   98.2   354
    star k x elements
        2 x 40       503 21 |        904  4094  115.6   562 |       136   140   11.9    46 |         853   162   39.9   159
        4 x 40      1007 33 |       3982 24807  533.1  2879 |       361   466   25.7   111 |        1192   437   63.6   253
        8 x 40      2015 57 |          -     -      -     - |      1012  3154  130.3   560 |        1754  1364  127.1   499
       12 x 40      3023 81 |          -     -      -     - |      1864  5755  273.8  1120 |        2412  2327  190.0   750

Banded is the cheapest at every swing size (at 3 elements, 29 unknowns, its storage is
larger than the dense matrix and the two tie); on stars it leads SuperLU up to h = 33 (3x
the cable's band) and loses at h = 57 (5.2x), whose factorizations cost 2.3x SuperLU's.
(regenerate: ``python benchmarks/bench_linear.py``.)
"""

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from cable_sim.mechanics.model import BAND_WIDENING, DENSE_LIMIT, Model
from cable_sim.runs.build import build
from cable_sim.scene import load_scene
from cable_sim.solvers._linear_kernels import factor_solve
from cable_sim.solvers.linear import Factorization

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "cantilever_swing.toml"
SOLVES_PER_STEP, STEPS_PER_FACTOR = 2.7, 20.0
STAR_HEAD = """
[scene]
kind = "dynamic"
duration = 0.3
[cable]
length = 0.15
elements = {ne}
width = 0.02
height = 0.02
density = 4200.0
youngs_modulus = 4.0e8
shear_modulus = 2.0e8
[clamp]
mode = "full"
"""


def timed(fn, repeat):
    """Median CPU seconds per call over 5 rounds of ``repeat`` calls."""
    fn()
    rounds = []
    for _ in range(5):
        t0 = time.process_time()
        for _ in range(repeat):
            fn()
        rounds.append((time.process_time() - t0) / repeat)
    return float(np.median(rounds))


def star_scene(folder, k, ne):
    """A scene file of k chains of ``ne`` elements, all starting at the origin, tied there
    (``[[cable_joints]]``), chain 0 clamped."""
    txt = STAR_HEAD.format(ne=ne)
    for i in range(1, k):
        a = math.pi * i / k
        txt += (f"[[cables]]\nlength = 0.15\nelements = {ne}\norigin = [0.0, 0.0, 0.0]\n"
                f"axis = [{-math.cos(a):.6f}, {math.sin(a):.6f}, 0.0]\n"
                "width_direction = [0.0, 0.0, 1.0]\n")
    for i in range(1, k):
        txt += f'[[cable_joints]]\na = [0, "start"]\nb = [{i}, "start"]\n'
    path = Path(folder) / f"star{k}.toml"
    path.write_text(txt)
    return path


def measure(base, linear, repeat):
    """(assembly, factorization, solve) CPU seconds and the model, for one format."""
    md = Model(base.cable, base.q0, base.constraints, base.loads, parts=base.parts,
               linear=linear)
    q, v, lam = md.q0, np.zeros(md.n), np.zeros(md.m)

    def assemble():
        return md.iteration_matrix(q, v, 0.0, 1.0, 1e-6, 1e-3, lam=lam)[0]

    ta = timed(assemble, max(3, repeat // 10))
    A = assemble()
    if md.linear == "banded":
        ab0 = A.ab.copy(order="F")

        def factor():               # dgbtrf overwrites the band storage: restore it first
            A.ab[:] = ab0
            return Factorization(A)
    else:
        def factor():
            return Factorization(A)
    tf = timed(factor, max(3, repeat // 10))
    F = factor()
    b = np.ones(md.n + md.m)
    if F.kind == "sparse":
        ts = timed(lambda: F.solve(b), repeat)
    else:
        args = F.kernel_args
        x = b.copy()

        def solve():
            x[:] = b
            factor_solve(*args, x)
        ts = timed(solve, repeat)
    return (ta, tf, ts), md


def row(label, base, repeat, dense_max=1500):
    """One table row: the three formats of one model."""
    N = base.n + base.m
    cols, half = [], "-"
    for linear, w in (("dense", 10), ("banded", 9), ("sparse", 11)):
        if linear == "dense" and N > dense_max:
            cols.append(f"{'-':>{w}} {'-':>5} {'-':>6} {'-':>5}")
            continue
        (ta, tf, ts), md = measure(base, linear, repeat)
        if md.layout is not None:
            half = md.layout.kl
        step = (ta + tf) / STEPS_PER_FACTOR + SOLVES_PER_STEP * ts
        cols.append(f"{ta * 1e6:>{w}.0f} {tf * 1e6:>5.0f} {ts * 1e6:>6.1f} {step * 1e6:>5.0f}")
    print(f"{label:>10} {N:>9} {half:>2} | " + " | ".join(cols), flush=True)


if __name__ == "__main__":
    print(f"DENSE_LIMIT = {DENSE_LIMIT} unknowns, BAND_WIDENING = {BAND_WIDENING}; us CPU")
    print(f"{'swing':>10} {'unknowns':>9} {'h':>2} | {'dense: asm':>10} {'fact':>5} "
          f"{'solve':>6} {'step':>5} | {'band: asm':>9} {'fact':>5} {'solve':>6} {'step':>5} | "
          f"{'sparse: asm':>11} {'fact':>5} {'solve':>6} {'step':>5}")
    for ne in (3, 8, 16, 32, 48, 64, 128, 200):
        md = build(load_scene(SCENE, [f"cable.elements={ne}"])).model
        row(str(ne), md, max(3, int(4000 / ne)), dense_max=400)
    print("star k x elements")
    with tempfile.TemporaryDirectory() as tmp:
        for k in (2, 4, 8, 12):
            md = build(load_scene(star_scene(tmp, k, 40), [])).model
            row(f"{k} x 40", md, 20)
