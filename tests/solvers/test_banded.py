"""Band LU of the reordered KKT iteration matrix: its layout, storage and solves against
dense references (numpy.linalg.solve, LAPACK's dense LU, the model's dense iteration
matrix), and the choice of algebra."""

import math
import warnings

import numpy as np
import pytest
import scipy.linalg as la
from hypothesis import given, settings
from hypothesis import strategies as st

from cable_sim.mechanics.band_layout import BandMatrix, half_bandwidth, kkt_layout
from cable_sim.mechanics.model import Model
from cable_sim.runs.build import build
from cable_sim.scene import load_scene
from cable_sim.solvers._linear_kernels import factor_solve
from cable_sim.solvers.linear import Factorization

from tests.solvers.test_fused import ROOT

STAR = """
[scene]
kind = "dynamic"
duration = 0.01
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


def random_kkt(seed, nodes, c, constraints, scale):
    """A random KKT matrix ``[[A, B^T], [B, 0]]`` of a chain of ``nodes`` nodes of ``c``
    coordinates (A block-tridiagonal, symmetric, diagonally dominant, times ``scale``) and
    constraints on one node or two (anywhere on the chain: ties between far-apart nodes).

    Returns the dense matrix, the coordinate pattern and the constraints' (rows, cols).
    """
    rng = np.random.default_rng(seed)
    n = nodes * c
    rows, cols = [], []
    for k in range(nodes - 1):
        idx = np.arange(k * c, (k + 2) * c)
        rows.append(np.repeat(idx, 2 * c)), cols.append(np.tile(idx, 2 * c))
    if nodes == 1:
        idx = np.arange(c)
        rows.append(np.repeat(idx, c)), cols.append(np.tile(idx, c))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    A = np.zeros((n, n))
    A[rows, cols] = rng.normal(size=len(rows))
    A = 0.5 * (A + A.T) + 4.0 * c * np.eye(n)
    A *= scale
    cons = []
    for _ in range(constraints):
        which = rng.choice(nodes, size=min(int(rng.integers(1, 3)), nodes), replace=False)
        ccols = np.concatenate([np.arange(w * c, (w + 1) * c) for w in which])
        cons.append((int(rng.integers(1, c + 1)), ccols))
    m = sum(k for k, _ in cons)
    D = np.zeros((n + m, n + m))
    D[:n, :n] = A
    r = n
    for k, ccols in cons:
        Bc = rng.normal(size=(k, len(ccols)))
        D[r: r + k, ccols] = Bc
        D[ccols, r: r + k] = Bc.T
        r += k
    return D, rows, cols, cons


def band_of(D, layout):
    """Band storage of the dense matrix D (every nonzero) through the layout's indices."""
    i, j = np.nonzero(D)
    return layout.assemble(layout.flat(i, j), D[i, j])


KKT = st.tuples(st.integers(0, 10**6), st.integers(1, 25), st.sampled_from([3, 6, 12]),
                st.integers(0, 4), st.sampled_from([1.0, 1e-6]))


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(KKT)
def test_band_lu_equals_numpy_solve(case):
    """Reference: numpy.linalg.solve on the dense matrix.  Band LU with partial pivoting is
    backward stable: its solution differs from numpy's by round-off times the condition
    number; the compiled solve follows dgbtrs's algorithm and equals LAPACK's to round-off."""
    D, rows, cols, cons = random_kkt(*case)
    N = D.shape[0]
    L = kkt_layout(D.shape[0] - sum(k for k, _ in cons), rows, cols, cons)
    b = np.random.default_rng(case[0] + 1).normal(size=N)
    cond = np.linalg.cond(D)
    if not np.isfinite(cond) or cond > 1e12:    # a rank-deficient random B
        return
    ref = np.linalg.solve(D, b)
    F = Factorization(BandMatrix(L, band_of(D, L)))
    x = F.solve(b)
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(x - ref)) <= 1e-14 * cond * scale + 1e-300
    y = b.copy()
    factor_solve(*F.kernel_args, y)
    assert np.max(np.abs(y - x)) <= 1e-14 * cond * scale + 1e-300


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(KKT)
def test_reordering_round_trips(case):
    """Reference: the dense matrix itself.  ``pos`` is a permutation, the band storage
    gives back every entry in the original numbering, the reordered matrix's half
    bandwidth is the layout's, and no wider than without reordering."""
    D, rows, cols, cons = random_kkt(*case)
    N = D.shape[0]
    L = kkt_layout(N - sum(k for k, _ in cons), rows, cols, cons)
    assert np.array_equal(np.sort(L.pos), np.arange(N))
    np.testing.assert_array_equal(L.to_dense(band_of(D, L)), D)
    i, j = np.nonzero(D)
    assert half_bandwidth(L.pos, i, j) <= L.kl <= half_bandwidth(np.arange(N), i, j)
    inv = np.argsort(L.pos)
    P = D[np.ix_(inv, inv)]                  # the matrix in band order
    pi, pj = np.nonzero(P)
    assert np.max(np.abs(pi - pj)) <= L.kl


def test_entry_outside_the_band_is_refused():
    """Reference: the layout's own half bandwidth: an entry beyond it has no slot."""
    D, rows, cols, cons = random_kkt(3, 6, 3, 0, 1.0)
    L = kkt_layout(D.shape[0], rows, cols, cons)
    with pytest.raises(ValueError, match="outside the band"):
        L.flat(np.array([0]), np.array([D.shape[0] - 1]))


def test_singular_band_matrix_warns_and_gives_non_finite_solutions():
    """Reference: scipy.linalg.lu_factor on the same singular matrix (warns; its solve is
    not finite), which the stepper rejects as a non-finite Newton correction."""
    D, rows, cols, cons = random_kkt(5, 4, 3, 1, 1.0)
    n = D.shape[0] - cons[0][0]
    D[:, 0] = D[0, :] = 0.0                   # coordinate 0 touches nothing
    L = kkt_layout(n, rows, cols, cons)
    b = np.ones(D.shape[0])
    with warnings.catch_warnings(record=True) as wd:
        warnings.simplefilter("always")
        dense = la.lu_solve(la.lu_factor(D, check_finite=False), b)
    with pytest.warns(la.LinAlgWarning):
        F = Factorization(BandMatrix(L, band_of(D, L)))
    assert any(issubclass(w.category, la.LinAlgWarning) for w in wd)
    with np.errstate(all="ignore"):
        assert not np.all(np.isfinite(dense))
        assert not np.all(np.isfinite(F.solve(b)))


def _scene(name, overrides=()):
    return load_scene(ROOT / "scenes" / name, list(overrides))


@pytest.mark.parametrize("scene, overrides", [
    ("cantilever_swing.toml", ["cable.elements=16"]),
    ("cantilever_swing.toml", ["cable.elements=8", "cable.element=\"ancf3243\""]),
    ("paper_robot.toml", []),
])
def test_layout_keeps_the_cable_band(scene, overrides):
    """Reference: the cable's half bandwidth in node order, coordinates a node times nodes
    an element minus one (ancf_cable 6 x 2 - 1 = 11, ancf3243 12 x 2 - 1 = 23): the clamp's
    and bracket's multipliers, placed beside their node, do not widen it."""
    md = build(_scene(scene, overrides)).model
    c = md.cable
    assert md.linear == "banded"
    assert md.layout.kl == c.coords_per_node * c.element.nodes_per_element - 1 == c.band


def _two_chains(tmp_path, element, ne=6):
    from tests.mechanics.test_cables import TWO
    p = tmp_path / "two.toml"
    p.write_text(TWO.format(kind="dynamic", x2=0.15))
    return load_scene(p, [f"cable.element=\"{element}\"", f"cable.elements={ne}",
                          f"cables=[{{length=0.15, elements={ne}, origin=[0.15, 0.0, 0.0]}}]"])


@pytest.mark.parametrize("case", ["swing", "paper", "two chains, body", "two chains, tie"])
def test_banded_iteration_matrix_equals_the_dense_one(case, tmp_path):
    """Reference: Model.iteration_matrix of the same model with dense algebra (mass,
    element Jacobians, bodies, constraint Jacobians and Hessians: the two chains of
    ancf3243 join through a body bracket-jointed to both ends, whose dot rows are
    nonlinear), at a perturbed state with nonzero multipliers."""
    sc = {"swing": lambda: _scene("cantilever_swing.toml", ["cable.elements=12"]),
          "paper": lambda: _scene("paper_robot.toml", ["cable.elements=10"]),
          "two chains, body": lambda: _two_chains(tmp_path, "ancf3243"),
          "two chains, tie": lambda: _two_chains(tmp_path, "ancf_cable")}[case]()
    base = build(sc).model
    dense, band = (Model(base.cable, base.q0, base.constraints, base.loads, parts=base.parts,
                         linear=lin) for lin in ("dense", "banded"))
    rng = np.random.default_rng(7)
    q = base.q0 + 1e-3 * rng.normal(size=base.n)
    v, lam = rng.normal(size=base.n), rng.normal(size=base.m)
    for cm, ck, cc in ((1.0, 3e-7, 2e-5), (0.0, 1.0, 0.0)):
        Ad, Qd = dense.iteration_matrix(q, v, 0.3, cm, ck, cc, lam=lam)
        Ab, Qb = band.iteration_matrix(q, v, 0.3, cm, ck, cc, lam=lam)
        assert isinstance(Ab, BandMatrix)
        np.testing.assert_allclose(Ab.toarray(), Ad, rtol=1e-13, atol=1e-13 * np.abs(Ad).max())
        np.testing.assert_allclose(Qb, Qd, rtol=1e-14, atol=1e-14 * np.abs(Qd).max())
        b = rng.normal(size=Ad.shape[0])
        x = Factorization(Ab).solve(b)
        ref = la.lu_solve(la.lu_factor(Ad), b)
        np.testing.assert_allclose(x, ref, rtol=0, atol=1e-12 * np.linalg.cond(Ad)
                                   * np.abs(ref).max())


def _star(tmp_path, k, ne):
    txt = STAR.format(ne=ne)
    for i in range(1, k):
        a = math.pi * i / k
        txt += (f"[[cables]]\nlength = 0.15\nelements = {ne}\norigin = [0.0, 0.0, 0.0]\n"
                f"axis = [{-math.cos(a):.6f}, {math.sin(a):.6f}, 0.0]\n"
                "width_direction = [0.0, 0.0, 1.0]\n")
    for i in range(1, k):
        txt += f'[[cable_joints]]\na = [0, "start"]\nb = [{i}, "start"]\n'
    p = tmp_path / f"star{k}.toml"
    p.write_text(txt)
    return load_scene(p, [])


@pytest.mark.parametrize("what, expected", [
    ("swing 3", "dense"), ("swing 16", "banded"), ("swing 200", "banded"),
    ("star 4 x 40", "banded"), ("star 8 x 40", "sparse"),
    ("swing 200, linear sparse", "sparse"), ("swing 16, linear dense", "dense")])
def test_auto_chooses_the_cheapest_algebra(what, expected, tmp_path):
    """Reference: benchmarks/bench_linear.py's measured table: at 3 elements (29 unknowns)
    band storage is larger than the dense matrix (the two tie); banded leads dense and
    SuperLU from 8 elements to 200 and on stars of 4 chains (half bandwidth 33, 3x the
    cable's); SuperLU leads at 8 chains (57, 5.2x).  An explicit solver.linear is kept."""
    if what.startswith("star"):
        k, ne = (int(x) for x in what.split()[1::2])
        md = build(_star(tmp_path, k, ne)).model
    else:
        ne = int(what.split()[1].rstrip(","))
        ov = [f"cable.elements={ne}"]
        if "linear" in what:
            ov.append(f"solver.linear=\"{what.split()[-1]}\"")
        md = build(_scene("cantilever_swing.toml", ov)).model
    assert md.linear == expected
    assert (md.M is None) == (expected != "dense")   # no dense n x n off the dense path
