"""Part A: Section constants, section quadrature and Material, against closed forms."""

import numpy as np
import pytest
from math import gamma

from cable_sim.mechanics.material import Material
from cable_sim.mechanics.section import Section

D, DI, WD, HT = 0.012, 0.007, 0.03, 0.01
SECTIONS = [Section("rectangle", width=WD, height=HT), Section("circle", diameter=D),
            Section("annulus", diameter=D, inner_diameter=DI)]


def exact_monomial(sec, a, b):
    """Closed-form integral of y^a z^b over the section."""
    if sec.shape == "rectangle":
        def line(n, size):
            return 0.0 if n % 2 else 2.0 * (size / 2) ** (n + 1) / (n + 1)
        return line(a, sec.width) * line(b, sec.height)
    if a % 2 or b % 2:
        return 0.0
    ang = 2.0 * gamma((a + 1) / 2) * gamma((b + 1) / 2) / gamma((a + b + 2) / 2)
    ro, ri = sec.diameter / 2, (sec.inner_diameter / 2 if sec.shape == "annulus" else 0.0)
    k = a + b + 2
    return ang * (ro**k - ri**k) / k


def monomial_errors(sec, degree, total):
    """Relative errors of the rule of ``degree`` on every monomial of total degree ``total``,
    each scaled by the section size so that all are O(1)."""
    y, z, w = sec.quadrature(degree)
    ey, ez = sec.extent_y, sec.extent_z
    out = []
    for a in range(total + 1):
        b = total - a
        num = w @ ((y / ey) ** a * (z / ez) ** b)
        ref = exact_monomial(sec, a, b) / (ey**a * ez**b)
        out.append(abs(num - ref) / sec.area)
    return np.array(out)


def test_second_moments_and_torsion_constants():
    """References: pi d^4/64, pi (d^4 - di^4)/64, w h^3/12; J = pi d^4/32 (circle, annulus);
    rectangle J from Roark's table (b/t = 1: 0.1406 b t^3, 2: 0.229, 10: 0.312, oo: 1/3)."""
    rect, circ, ann = SECTIONS
    assert rect.area == pytest.approx(WD * HT, rel=1e-15)
    assert rect.Iy == pytest.approx(WD * HT**3 / 12, rel=1e-15)
    assert rect.Iz == pytest.approx(HT * WD**3 / 12, rel=1e-15)
    assert circ.Iy == circ.Iz == pytest.approx(np.pi * D**4 / 64, rel=1e-15)
    assert ann.Iy == pytest.approx(np.pi * (D**4 - DI**4) / 64, rel=1e-15)
    assert circ.J == pytest.approx(np.pi * D**4 / 32, rel=1e-15)
    assert ann.J == pytest.approx(np.pi * (D**4 - DI**4) / 32, rel=1e-15)
    assert ann.area == pytest.approx(np.pi * (D**2 - DI**2) / 4, rel=1e-15)
    for ratio, beta in [(1, 0.1406), (2, 0.229), (10, 0.312), (1000, 1 / 3)]:
        s = Section("rectangle", width=ratio * 1e-3, height=1e-3)
        assert s.J / (ratio * 1e-12) == pytest.approx(beta, abs=6e-4)
        # the series is symmetric in the two sides
        assert Section("rectangle", width=1e-3, height=ratio * 1e-3).J == pytest.approx(s.J)
    assert (rect.extent_y, rect.extent_z) == (WD / 2, HT / 2)
    assert (circ.extent_y, circ.extent_z) == (D / 2, D / 2)


@pytest.mark.parametrize("sec", SECTIONS, ids=lambda s: s.shape)
def test_quadrature_moments_from_rule(sec):
    """Reference: the closed-form area and second moments, from the degree-2 rule."""
    y, z, w = sec.quadrature(2)
    assert w.sum() == pytest.approx(sec.area, rel=1e-14)
    assert w @ z**2 == pytest.approx(sec.Iy, rel=1e-14)
    assert w @ y**2 == pytest.approx(sec.Iz, rel=1e-14)
    assert np.all(sec.contains(y, z))


@pytest.mark.parametrize("sec", SECTIONS, ids=lambda s: s.shape)
@pytest.mark.parametrize("degree", range(0, 10))
def test_quadrature_exact_to_its_degree_and_tight(sec, degree):
    """Reference: closed-form monomial integrals.  Exact (1e-13) for every monomial and a
    random polynomial up to the rule's degree; some monomial one degree above it fails
    (so the degree is tight).  The rectangle's tensor Gauss rule for an even request is
    exact one degree higher (``exact_degree``), the polar rule exactly to the request
    (degree 1 for the centroid rule of requests 0 and 1)."""
    exact = sec.exact_degree(degree)
    expected = (2 * ((degree + 2) // 2) - 1 if sec.shape == "rectangle" else max(degree, 1))
    assert exact == expected >= degree
    for total in range(exact + 1):
        assert monomial_errors(sec, degree, total).max() < 1e-13
    assert monomial_errors(sec, degree, exact + 1).max() > 1e-6
    # a random polynomial of the full degree
    rng = np.random.default_rng(degree)
    y, z, w = sec.quadrature(degree)
    ey, ez = sec.extent_y, sec.extent_z
    num = ref = 0.0
    for a in range(exact + 1):
        for b in range(exact + 1 - a):
            c = rng.standard_normal()
            num += c * (w @ ((y / ey) ** a * (z / ez) ** b))
            ref += c * exact_monomial(sec, a, b) / (ey**a * ez**b)
    assert abs(num - ref) < 1e-13 * sec.area


def test_contains():
    rect, circ, ann = SECTIONS
    assert rect.contains(WD / 2, -HT / 2) and not rect.contains(WD / 2 * 1.01, 0.0)
    assert circ.contains(0.0, 0.0) and not circ.contains(D / 2 * 0.8, D / 2 * 0.8)
    assert not ann.contains(0.0, 0.0) and ann.contains(0.0, (D + DI) / 4)
    assert list(circ.contains(np.array([0.0, D]), np.array([0.0, 0.0]))) == [True, False]


@pytest.mark.parametrize("kwargs, match", [
    (dict(shape="square", width=1.0), "unknown section shape"),
    (dict(shape="rectangle", width=0.01, height=0.0), "height must be positive"),
    (dict(shape="rectangle", width=-1.0, height=1.0), "width must be positive"),
    (dict(shape="circle"), "diameter must be positive"),
    (dict(shape="circle", diameter=float("nan")), "diameter must be positive"),
    (dict(shape="annulus", diameter=0.01, inner_diameter=0.01), "must be smaller"),
    (dict(shape="annulus", diameter=0.01), "inner_diameter must be positive"),
])
def test_section_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Section(**kwargs)


def test_quadrature_degree_validation():
    with pytest.raises(ValueError, match="non-negative integer"):
        SECTIONS[1].quadrature(-1)
    with pytest.raises(ValueError, match="non-negative integer"):
        SECTIONS[1].quadrature(2.5)


def test_material():
    """Reference: nu = E/(2G) - 1; Lame lambda = E nu / ((1 + nu)(1 - 2 nu)), mu = G."""
    E, nu = 2.0e9, 0.3
    m = Material(youngs_modulus=E, shear_modulus=E / (2 * (1 + nu)), density=1200.0)
    assert m.poisson == pytest.approx(nu, rel=1e-14)
    lam, mu = m.lame()
    assert lam == pytest.approx(E * nu / ((1 + nu) * (1 - 2 * nu)), rel=1e-13)
    assert mu == m.shear_modulus
    assert Material(1.0, 0.5, 1.0).lame()[0] == 0.0       # nu = 0
    with pytest.raises(ValueError, match="Poisson"):
        Material(1.0, 0.3, 1.0)                           # nu = 0.667
    # nu > -1 holds for any positive E, G; the bound is checked all the same.
    with pytest.raises(ValueError, match="density"):
        Material(1.0, 0.4, 0.0)
    with pytest.raises(Exception):
        m.density = 3.0                                   # frozen
