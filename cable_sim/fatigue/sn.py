"""Fatigue life curves: Basquin S-N lines and the strain-life (Coffin-Manson) curve.

Symbols follow common use (fatpack, EN 1993-1-9, ASTM E739 / E606):

- :class:`BasquinCurve`: ``N = Nc (S / Sc)^-m`` (Basquin 1910), optionally with an
  endurance limit ``Sd`` at the knee ``Nd`` and Haibach's (1970) second slope ``m2``
  below it (Haibach suggests ``m2 = 2 m - 1``).
- :class:`StrainLifeCurve`: ``eps_a = sigma_f'/E (2N)^b + eps_f' (2N)^c`` (Basquin
  elastic term, Coffin 1954 / Manson 1953 plastic term), with Morrow's (1968) and
  Manson-Halford's (1981) mean-stress forms and Smith-Watson-Topper's (1970) parameter
  ``sigma_max eps_a = sigma_f'^2/E (2N)^2b + sigma_f' eps_f' (2N)^(b+c)``.

Stresses in Pa, strains dimensionless, lives in cycles (``2N`` reversals). Stress
curves always take the fully reversed equivalent stress *amplitude* (see
:mod:`cable_sim.fatigue.mean_stress`); a curve given on ranges converts internally.
"""

import numpy as np

__all__ = ["BasquinCurve", "StrainLifeCurve"]


def _non_negative(values, name):
    """Return ``values`` as a float array, or raise ValueError on NaN or negatives."""
    a = np.asarray(values, dtype=np.float64)
    if np.isnan(a).any() or (a < 0).any():
        raise ValueError(f"{name} must be >= 0 and not NaN")
    return a


def _scalar_or_array(a):
    """Return a 0-d result as a Python float, anything else unchanged."""
    return float(a) if np.ndim(a) == 0 else a


class BasquinCurve:
    """Basquin S-N curve ``N = Nc (S / Sc)^-m`` with an optional knee.

    Parameters
    ----------
    m : float
        Inverse slope of the log-log line (``m > 0``).
    Sc : float
        Reference stress in Pa, the stress at ``Nc`` cycles, on amplitudes or ranges
        per ``on``.
    Nc : float
        Reference life in cycles.
    on : {"amplitude", "range"}, optional
        Whether ``Sc`` and ``Sd`` are stress amplitudes or stress ranges. Only the
        parameters are affected: the methods always work with amplitudes.
    Sd : float, optional
        Endurance limit (knee stress) in Pa, on the same basis as ``Sc``. Below it a
        cycle does no damage, unless ``m2`` is given.
    Nd : float, optional
        Knee life in cycles; an alternative to ``Sd`` (give at most one).
    m2 : float, optional
        Haibach's inverse slope below the knee: ``N = Nd (S / Sd)^-m2`` for
        ``S < Sd`` instead of an infinite life. Needs a knee (``Sd`` or ``Nd``).

    Attributes
    ----------
    Sd, Nd : float or None
        The knee, both filled in when either was given.
    """

    def __init__(self, m, Sc, Nc, *, on="amplitude", Sd=None, Nd=None, m2=None):
        if on not in ("amplitude", "range"):
            raise ValueError(f"on must be 'amplitude' or 'range', got {on!r}")
        if not (m > 0 and Sc > 0 and Nc > 0):
            raise ValueError("m, Sc and Nc must be > 0")
        if Sd is not None and Nd is not None:
            raise ValueError("give the knee as Sd or as Nd, not both")
        if m2 is not None and Sd is None and Nd is None:
            raise ValueError("m2 (Haibach slope) needs a knee: give Sd or Nd")
        if m2 is not None and not m2 > 0:
            raise ValueError("m2 must be > 0")
        self.m, self.Sc, self.Nc, self.on, self.m2 = float(m), float(Sc), float(Nc), on, m2
        if Sd is not None:
            if not Sd > 0:
                raise ValueError("Sd must be > 0")
            self.Sd = float(Sd)
            self.Nd = self.Nc * (self.Sd / self.Sc) ** -self.m
        elif Nd is not None:
            if not Nd > 0:
                raise ValueError("Nd must be > 0")
            self.Nd = float(Nd)
            self.Sd = self.Sc * (self.Nd / self.Nc) ** (-1.0 / self.m)
        else:
            self.Sd = self.Nd = None

    def __repr__(self):
        return (
            f"BasquinCurve(m={self.m}, Sc={self.Sc}, Nc={self.Nc}, on={self.on!r}, "
            f"Sd={self.Sd}, m2={self.m2})"
        )

    @property
    def _scale(self):
        """Factor from the methods' amplitudes to the parameters' basis."""
        return 2.0 if self.on == "range" else 1.0

    def cycles_to_failure(self, amplitude):
        """Cycles to failure ``N`` at fully reversed stress amplitudes (Pa), vectorised.

        Parameters
        ----------
        amplitude : array_like, shape (...)
            Equivalent fully reversed stress *amplitude* in Pa (halved range), also for
            a curve defined on ranges. ``inf`` (static failure) gives 0.

        Returns
        -------
        N : float or ndarray, shape (...)
            ``inf`` at zero amplitude and below an endurance limit without ``m2``.
        """
        S = _non_negative(amplitude, "amplitude") * self._scale
        with np.errstate(divide="ignore", over="ignore"):
            N = self.Nc * (self.Sc / S) ** self.m
            if self.Sd is not None:
                below = S < self.Sd
                if self.m2 is None:
                    N = np.where(below, np.inf, N)
                else:
                    N = np.where(below, self.Nd * (self.Sd / S) ** self.m2, N)
        return _scalar_or_array(N)

    def get_stress(self, N):
        """Fully reversed stress amplitude (Pa) with a life of ``N`` cycles, vectorised.

        Beyond the knee without ``m2`` it returns the endurance limit (as an amplitude).
        """
        N = _non_negative(N, "N")
        with np.errstate(divide="ignore", over="ignore"):
            S = self.Sc * (N / self.Nc) ** (-1.0 / self.m)
            if self.Nd is not None:
                beyond = N > self.Nd
                if self.m2 is None:
                    S = np.where(beyond, self.Sd, S)
                else:
                    S = np.where(beyond, self.Sd * (N / self.Nd) ** (-1.0 / self.m2), S)
        return _scalar_or_array(S / self._scale)


def _solve_reversals(target, A, p, B, q):
    """Solve ``A x^p + B x^q = target`` for ``x = 2N > 0``, vectorised and robust.

    ``A, B >= 0`` and ``p, q < 0``, so the left side falls monotonically in ``x``. In
    ``y = ln x`` the log of the left side is a log-sum-exp of two lines, hence convex
    and falling: Newton started left of the root (at the larger single-term root, where
    the sum still exceeds the target) climbs monotonically to it without overshoot.

    Returns
    -------
    x : ndarray
        ``inf`` where ``target == 0``; 0 where ``target == inf`` or ``A = B = 0``.
    """
    from scipy.special import expit   # only here: scipy.special costs 30-70 ms to import
    t, A, B = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (target, A, B)))
    x = np.zeros(t.shape)
    x[t == 0] = np.inf
    solve = (t > 0) & np.isfinite(t) & ((A > 0) | (B > 0))
    if not solve.any():
        return x
    t, A, B = t[solve], A[solve], B[solve]
    with np.errstate(divide="ignore"):
        ln_t, ln_a, ln_b = np.log(t), np.log(A), np.log(B)
    # A zero coefficient gives a -inf single-term root, which max() discards.
    y = np.maximum((ln_t - ln_a) / p, (ln_t - ln_b) / q)
    for _ in range(100):
        u, w = ln_a + p * y, ln_b + q * y
        f = np.logaddexp(u, w) - ln_t
        weight = expit(u - w)  # share of the first term, computed without overflow
        step = f / (p * weight + q * (1.0 - weight))
        y = y - step
        if np.all(np.abs(step) <= 1e-13 * np.maximum(1.0, np.abs(y))):
            break
    x[solve] = np.exp(y)
    return x


class StrainLifeCurve:
    """Strain-life curve ``eps_a = sigma_f'/E (2N)^b + eps_f' (2N)^c``.

    Parameters
    ----------
    E : float
        Young's modulus in Pa.
    sigma_f : float
        Fatigue strength coefficient ``sigma_f'`` in Pa.
    b : float
        Fatigue strength exponent (< 0).
    eps_f : float
        Fatigue ductility coefficient ``eps_f'`` (dimensionless).
    c : float
        Fatigue ductility exponent (< 0).
    K : float, optional
        Cyclic strength coefficient ``K'`` in Pa of the Ramberg-Osgood cyclic curve
        ``eps_a = sigma_a/E + (sigma_a/K')^(1/n')``; with ``n`` it turns strain into
        stress amplitudes for Smith-Watson-Topper.
    n : float, optional
        Cyclic strain hardening exponent ``n'``.
    """

    methods = ("none", "morrow", "manson_halford", "swt")

    def __init__(self, E, sigma_f, b, eps_f, c, *, K=None, n=None):
        if not (E > 0 and sigma_f > 0 and eps_f > 0):
            raise ValueError("E, sigma_f and eps_f must be > 0")
        if not (b < 0 and c < 0):
            raise ValueError("the exponents b and c must be < 0")
        if (K is None) != (n is None):
            raise ValueError("give both K and n (Ramberg-Osgood) or neither")
        self.E, self.sigma_f, self.b, self.eps_f, self.c = map(float, (E, sigma_f, b, eps_f, c))
        self.K = None if K is None else float(K)
        self.n = None if n is None else float(n)

    def __repr__(self):
        return (
            f"StrainLifeCurve(E={self.E}, sigma_f={self.sigma_f}, b={self.b}, "
            f"eps_f={self.eps_f}, c={self.c}, K={self.K}, n={self.n})"
        )

    def get_strain(self, N):
        """Total strain amplitude that gives a life of ``N`` cycles, vectorised."""
        two_n = 2.0 * _non_negative(N, "N")
        with np.errstate(divide="ignore"):
            eps = self.sigma_f / self.E * two_n**self.b + self.eps_f * two_n**self.c
        return _scalar_or_array(eps)

    def stress_amplitude(self, eps_a):
        """Stress amplitude (Pa) at a strain amplitude: Ramberg-Osgood, else ``E eps_a``."""
        eps = _non_negative(eps_a, "eps_a")
        if self.K is None:
            return _scalar_or_array(self.E * eps)
        # eps = s/E + (s/K)^(1/n) has the same two-term form in s as the life equation
        # in 2N, with exponents 1 and 1/n > 0: solve it for 1/s with negative exponents.
        inv_s = _solve_reversals(eps, 1.0 / self.E, -1.0, self.K ** (-1.0 / self.n), -1.0 / self.n)
        with np.errstate(divide="ignore"):
            return _scalar_or_array(1.0 / inv_s)

    def cycles_to_failure(self, eps_a):
        """Cycles to failure at total strain amplitudes (zero mean stress), vectorised.

        ``inf`` at zero amplitude; lives below 1/2 cycle are returned as computed.
        """
        return self.cycles_to_failure_strain(eps_a)

    def cycles_to_failure_strain(self, eps_a, sigma_mean=0.0, method="none", *, sigma_a=None):
        """Cycles to failure at strain amplitudes with a mean-stress correction.

        Parameters
        ----------
        eps_a : array_like, shape (...)
            Total strain amplitude (dimensionless).
        sigma_mean : array_like, optional
            Mean stress in Pa, broadcast against ``eps_a``.
        method : {"none", "morrow", "manson_halford", "swt"}, optional
            - ``"none"``: the curve as is (mean stress ignored).
            - ``"morrow"``: elastic term ``(sigma_f' - sigma_m)/E (2N)^b``; applied to
              both signs (a compressive mean lengthens the life).
            - ``"manson_halford"``: Morrow's factor on both terms, the plastic one as
              ``eps_f' ((sigma_f' - sigma_m)/sigma_f')^(c/b)``; both signs.
              For both, ``sigma_m >= sigma_f'`` leaves no strength: N = 0.
            - ``"swt"``: Smith-Watson-Topper, ``sigma_max eps_a = sigma_f'^2/E (2N)^2b
              + sigma_f' eps_f' (2N)^(b+c)`` with ``sigma_max = sigma_m + sigma_a``;
              ``sigma_max <= 0`` does no damage (N = inf).
        sigma_a : array_like, optional
            Stress amplitude in Pa for SWT; default :meth:`stress_amplitude`.

        Returns
        -------
        N : float or ndarray, shape (...)
        """
        if method not in self.methods:
            raise ValueError(f"unknown strain-life method {method!r}; choose from {self.methods}")
        eps = _non_negative(eps_a, "eps_a")
        sm = np.asarray(sigma_mean, dtype=np.float64)
        if np.isnan(sm).any():
            raise ValueError("sigma_mean must not be NaN")
        sf, E, b, c, ef = self.sigma_f, self.E, self.b, self.c, self.eps_f
        if method == "swt":
            if sigma_a is None:
                sa = self.stress_amplitude(eps)
            else:
                sa = _non_negative(sigma_a, "sigma_a")
            s_max = sm + sa
            target = np.where(s_max > 0, s_max * eps, 0.0)
            two_n = _solve_reversals(target, sf * sf / E, 2.0 * b, sf * ef, b + c)
        else:
            if method == "none":
                sm = np.zeros_like(sm)
            margin = np.maximum(sf - sm, 0.0)
            A = margin / E
            if method == "manson_halford":
                B = ef * (margin / sf) ** (c / b)
            else:
                B = np.where(margin > 0, ef, 0.0)
            eps, A, B = np.broadcast_arrays(eps, A, B)
            two_n = _solve_reversals(eps, A, b, B, c)
        return _scalar_or_array(0.5 * two_n)
