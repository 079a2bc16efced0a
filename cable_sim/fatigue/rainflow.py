"""Rainflow cycle counting, ASTM E1049-85 (reapproved 2017), section 5.4.4.

A load history is reduced to its reversals (peaks and valleys), optionally through a
hysteresis gate, and the reversals are paired into cycles with the three-point rule of
section 5.4.4:

1. read the next reversal; with none left, go to 6;
2. with fewer than three points, go to 1; else form the ranges X (most recent) and Y
   (the one before it) from the three most recent points not discarded;
3. if X < Y go to 1;
4. if Y contains the starting point S go to 5; else count Y as one cycle, discard both
   points of Y, go to 2;
5. count Y as one-half cycle, discard the first point of Y (the start moves on), go to 2;
6. count each range not yet counted as one-half cycle.

Three counters share that rule and give identical results:

- :func:`count_cycles`, the whole history at once;
- :class:`StreamingRainflow`, samples as they arrive, for the live node;
- :func:`count_cycles_closed`, a history that repeats (the robot's motion sequence):
  started at its highest sample and closed on itself, so every cycle is whole.

A cycle is a row ``[range, mean, count]`` with ``count`` 1.0 (full) or 0.5 (half), in
the order the rule extracts them; rows are never merged (see :func:`aggregate_cycles`).

Reversals and the hysteresis gate
---------------------------------
The first and last samples are reversals (as in the standard); runs of equal samples
count once, at their first sample. A gate ``h >= 0`` keeps a peak only once the signal
has fallen more than ``h`` below it (a valley likewise), so every range between kept
reversals exceeds ``h`` except, possibly, the first one: before the signal first spans
more than ``h`` the direction is unknown, and the extreme it left from (if it is not the
first sample) becomes a reversal, so no range larger than ``h`` is lost at the start.
``h = 0`` gives the plain reversals. The full cycles counted through a gate are exactly
the full cycles of range ``> h`` counted without it (tested).

Speed
-----
Counting is a sequential stack algorithm; it runs as a numba kernel (35-50 million
samples a second on one core, ``benchmarks/bench_rainflow.py``) when numba is
importable and the history is long enough to repay loading it (``COMPILE_SAMPLES`` in
``_rainflow_kernels``), and otherwise runs the pure numpy/Python reference implementation
in this module (``HAVE_NUMBA`` tells whether numba is there): the same cycles at about 2
million samples a second.

Differences from the ``rainflow`` package (3.2.0), which follows the same section:
a constant series of three or more samples gives no cycle here (``rainflow`` reports a
zero-range half cycle) and a two-sample series gives one half cycle (``rainflow`` drops
its last sample and gives none).
"""

import numpy as np

from ._rainflow_kernels import (_FALLING, _RISING, _UNKNOWN, HAVE_NUMBA, _count_kernel, _njit,
                                compiled_for)

__all__ = [
    "HAVE_NUMBA",
    "find_reversals",
    "count_cycles",
    "count_cycles_closed",
    "aggregate_cycles",
]


# --------------------------------------------------------------------------- validation
def _as_series(series, name="series"):
    """Return ``series`` as a finite 1-D float64 array, or raise ValueError."""
    x = np.asarray(series, dtype=np.float64)
    if x.ndim == 0:
        x = x.reshape(1)
    if x.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {x.shape}")
    _check_finite(x, name)
    return x


def _check_finite(x, name, offset=0):
    """Raise ValueError naming the first non-finite entry of ``x`` (flat index + offset)."""
    if not np.isfinite(x).all():
        bad = np.argwhere(~np.isfinite(x))[0]
        if x.ndim == 2:
            where = f"sample {int(bad[0]) + offset}, channel {int(bad[1])}"
        else:
            where = f"index {int(bad[0]) + offset}"
        raise ValueError(f"{name} has a non-finite value ({x[tuple(bad)]}) at {where}")


def _check_hysteresis(hysteresis):
    """Return ``hysteresis`` as a float >= 0, or raise ValueError."""
    h = float(hysteresis)
    if not (h >= 0.0 and np.isfinite(h)):
        raise ValueError(f"hysteresis must be finite and >= 0, got {hysteresis!r}")
    return h


# ------------------------------------------------------------------ reference: reversals
def _turning_points(x):
    """Indices of the plain reversals (``h = 0``) of a finite 1-D array, vectorised.

    Returns
    -------
    indices : ndarray of int64, shape (n_reversals,)
        Start, every sign change of the slope (first sample of a plateau), and the
        first sample of the final level; ``[0]`` for a constant series.
    """
    if x.size == 0:
        return np.zeros(0, dtype=np.int64)
    changes = np.flatnonzero(np.diff(x))  # x[i + 1] != x[i]
    if changes.size == 0:
        return np.zeros(1, dtype=np.int64)
    rising = x[changes + 1] > x[changes]
    # The extreme starts one sample after the last change before the slope flips.
    turn = changes[:-1][rising[1:] != rising[:-1]] + 1
    return np.concatenate(([0], turn, [changes[-1] + 1])).astype(np.int64)


@_njit
def _gate_positions(values, h):
    """Positions in ``values`` (plain reversals) that survive a hysteresis gate ``h``.

    Implements the detector described in the module docstring; on plain reversals it
    gives the same points as on the samples, since between reversals a series is
    monotone.
    """
    n = values.shape[0]
    keep = np.empty(n, dtype=np.int64)
    if n == 0:
        return keep[:0]
    keep[0] = 0
    n_keep = 1
    x0 = values[0]
    phase = _UNKNOWN
    hi, lo, i_hi, i_lo = x0, x0, 0, 0
    cand, i_cand = x0, 0
    for i in range(1, n):
        v = values[i]
        if phase == _RISING:
            if v > cand:
                cand, i_cand = v, i
            elif cand - v > h:
                keep[n_keep] = i_cand
                n_keep += 1
                phase, cand, i_cand = _FALLING, v, i
        elif phase == _FALLING:
            if v < cand:
                cand, i_cand = v, i
            elif v - cand > h:
                keep[n_keep] = i_cand
                n_keep += 1
                phase, cand, i_cand = _RISING, v, i
        else:
            if v > hi:
                hi, i_hi = v, i
            if v < lo:
                lo, i_lo = v, i
            if hi - lo > h:
                # The sample that widened the band decides the direction; the extreme
                # on the other side is a reversal unless it is the start itself.
                if v == hi:
                    if lo < x0:
                        keep[n_keep] = i_lo
                        n_keep += 1
                    phase = _RISING
                else:
                    if hi > x0:
                        keep[n_keep] = i_hi
                        n_keep += 1
                    phase = _FALLING
                cand, i_cand = v, i
    if phase != _UNKNOWN:
        keep[n_keep] = i_cand
        n_keep += 1
    return keep[:n_keep]


def find_reversals(series, hysteresis=0.0):
    """Find the reversals (peaks and valleys) of a series, through a hysteresis gate.

    Parameters
    ----------
    series : array_like, shape (n,)
        Load history (e.g. principal stress in Pa); must be finite.
    hysteresis : float, optional
        Gate width ``h >= 0`` in the units of ``series``: ranges ``<= h`` between
        reversals are removed (see the module docstring for the rule at the start).
        0 keeps every reversal.

    Returns
    -------
    values : ndarray, shape (n_reversals,)
        The reversal values, alternately peaks and valleys, starting with the first
        sample.
    indices : ndarray of int64, shape (n_reversals,)
        Their indices in ``series`` (first sample of a plateau).

    Raises
    ------
    ValueError
        If ``series`` is not 1-D or holds NaN or inf (the message names the index).
    """
    x = _as_series(series)
    h = _check_hysteresis(hysteresis)
    idx = _turning_points(x)
    if h > 0.0 and idx.size > 1:
        gate = _gate_positions if compiled_for(x.size) else _gate_positions.py_func
        idx = idx[gate(x[idx], h)]
    return x[idx], idx


# ------------------------------------------------------------------- reference: counting
def _count_reversals_reference(reversals, closed=False):
    """Rainflow-count a reversal sequence with the literal rule of ASTM E1049-85 5.4.4.

    The plain-Python reference for the numba kernel, and the fallback without numba.

    Parameters
    ----------
    reversals : array_like, shape (n_reversals,)
        Alternating peaks and valleys (as from :func:`find_reversals`).
    closed : bool, optional
        Count a range containing the starting point as a full cycle (step 4 only),
        for a sequence that starts and ends at its highest value.

    Returns
    -------
    cycles : ndarray, shape (n_cycles, 3)
        Rows ``[range, mean, count]`` in extraction order.
    """
    out = []
    points = []
    for r in np.asarray(reversals, dtype=np.float64).tolist():
        points.append(r)
        while len(points) >= 3:
            x_range = abs(points[-1] - points[-2])
            y_range = abs(points[-2] - points[-3])
            if x_range < y_range:
                break
            a, b = points[-3], points[-2]
            if len(points) == 3 and not closed:
                out.append((abs(a - b), 0.5 * (a + b), 0.5))
                del points[0]
            else:
                out.append((abs(a - b), 0.5 * (a + b), 1.0))
                del points[-3:-1]
    for a, b in zip(points[:-1], points[1:]):
        out.append((abs(a - b), 0.5 * (a + b), 0.5))
    return np.array(out, dtype=np.float64).reshape(-1, 3)


# ------------------------------------------------------------------------- public API
def count_cycles(series, hysteresis=0.0):
    """Rainflow-count a load history (ASTM E1049-85, 5.4.4).

    Parameters
    ----------
    series : array_like, shape (n,)
        Load history, e.g. principal stress in Pa; must be finite.
    hysteresis : float, optional
        Gate width in the units of ``series``; ranges ``<= hysteresis`` between
        reversals are removed before counting (see :func:`find_reversals`).

    Returns
    -------
    cycles : ndarray, shape (n_cycles, 3)
        Rows ``[range, mean, count]``, ``count`` 1.0 for a full cycle and 0.5 for a
        half cycle, in extraction order; no rows are merged. Empty (0, 3) for a
        series with fewer than two distinct values.

    Raises
    ------
    ValueError
        If ``series`` is not 1-D or holds NaN or inf (the message names the index).
    """
    x = _as_series(series)
    h = _check_hysteresis(hysteresis)
    if compiled_for(x.size):
        return _count_kernel(x, h, False)
    return _count_reversals_reference(find_reversals(x, h)[0])


def count_cycles_closed(series, hysteresis=0.0):
    """Rainflow-count one period of a repeating history, every cycle a full cycle.

    The samples are rotated to start at the (first) highest sample and that sample is
    appended, closing the period; counted this way a range containing the start is a
    full cycle and nothing is left over, so the result is independent of where the
    recording of the period began. This is the damage per repeat of a periodic motion.

    Parameters
    ----------
    series : array_like, shape (n,)
        One period of the history; must be finite.
    hysteresis : float, optional
        Gate width, as in :func:`count_cycles`.

    Returns
    -------
    cycles : ndarray, shape (n_cycles, 3)
        Rows ``[range, mean, 1.0]`` in extraction order.

    Raises
    ------
    ValueError
        If ``series`` is not 1-D or holds NaN or inf (the message names the index).
    """
    x = _as_series(series)
    h = _check_hysteresis(hysteresis)
    if x.size < 2:
        return np.zeros((0, 3))
    top = int(np.argmax(x))
    closed = np.concatenate((x[top:], x[:top], x[top : top + 1]))
    if compiled_for(closed.size):
        return _count_kernel(closed, h, True)
    return _count_reversals_reference(find_reversals(closed, h)[0], closed=True)


def aggregate_cycles(cycles, by_mean=True):
    """Merge cycles of equal range (and mean) by summing their counts.

    Parameters
    ----------
    cycles : array_like, shape (n_cycles, 3)
        Rows ``[range, mean, count]``.
    by_mean : bool, optional
        If True, merge rows with equal range and mean; if False, equal range only (the
        ``rainflow`` package's ``count_cycles`` table).

    Returns
    -------
    table : ndarray, shape (n_unique, 3) or (n_unique, 2)
        ``[range, mean, count]`` (or ``[range, count]``), sorted by range then mean.
    """
    c = np.asarray(cycles, dtype=np.float64).reshape(-1, 3)
    keys = c[:, :2] if by_mean else c[:, :1]
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    counts = np.bincount(inverse.ravel(), weights=c[:, 2], minlength=len(unique))
    return np.column_stack((unique, counts))


