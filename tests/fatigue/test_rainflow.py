"""Rainflow counting: ASTM E1049-85 example, the ``rainflow`` package, streaming,
closed histories, the hysteresis gate, edge cases and the numba/reference kernels."""

import subprocess
import sys
from collections import Counter

import numpy as np
import pytest
import rainflow

from cable_sim.fatigue import _rainflow_kernels as rk
from cable_sim.fatigue import rainflow as rf
from cable_sim.fatigue import (
    StreamingRainflow,
    aggregate_cycles,
    count_cycles,
    count_cycles_closed,
    find_reversals,
)

ASTM_SERIES = [-2, 1, -3, 5, -1, 3, -4, 4, -2]


def _package_cycles(series):
    """Cycles [range, mean, count] from the ``rainflow`` 3.2.0 package, in its order."""
    rows = [c[:3] for c in rainflow.extract_cycles(list(series))]
    return np.array(rows, dtype=float).reshape(-1, 3)


def _sorted_rows(cycles):
    """Cycles sorted by range, mean, count (a multiset in canonical order)."""
    return cycles[np.lexsort((cycles[:, 2], cycles[:, 1], cycles[:, 0]))]


def _series(kind, n, seed):
    """Random test histories: white noise, random walk, or a walk on integers (ties)."""
    rng = np.random.default_rng(seed)
    if kind == "noise":
        return rng.standard_normal(n)
    if kind == "walk":
        return np.cumsum(rng.standard_normal(n))
    return np.cumsum(rng.integers(-3, 4, n)).astype(float)


# --------------------------------------------------------------------------- ASTM example
def test_astm_e1049_85_example():
    """ASTM E1049-85 (2017) section 5.4.4 worked example, cycle by cycle.

    Reference: the standard's rainflow example (load -2, 1, -3, 5, -1, 3, -4, 4, -2),
    whose summary table gives range 3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0, 9: 0.5 cycles; the
    extraction order is the one the 5.4.4 steps produce (and ``rainflow`` 3.2.0 gives).
    """
    expected = np.array(
        [
            [3, -0.5, 0.5],
            [4, -1.0, 0.5],
            [4, 1.0, 1.0],
            [8, 1.0, 0.5],
            [9, 0.5, 0.5],
            [8, 0.0, 0.5],
            [6, 1.0, 0.5],
        ]
    )
    cycles = count_cycles(ASTM_SERIES)
    np.testing.assert_array_equal(cycles, expected)
    np.testing.assert_array_equal(cycles, _package_cycles(ASTM_SERIES))
    table = aggregate_cycles(cycles, by_mean=False)
    np.testing.assert_array_equal(table, [[3, 0.5], [4, 1.5], [6, 0.5], [8, 1.0], [9, 0.5]])
    assert rainflow.count_cycles(ASTM_SERIES) == [tuple(r) for r in table.tolist()]


def test_astm_example_closed_by_hand():
    """The ASTM history taken as one period, counted by hand from its highest peak.

    Reference: 5.4.4 steps on the reversals 5, -1, 3, -4, 4, -2, 1, -3, 5 with the
    range containing the start counted as a full cycle: ranges 4 (-1..3), 3 (-2..1),
    7 (4..-3), 9 (5..-4).
    """
    expected = np.array([[4, 1.0, 1.0], [3, -0.5, 1.0], [7, 0.5, 1.0], [9, 0.5, 1.0]])
    np.testing.assert_array_equal(count_cycles_closed(ASTM_SERIES), expected)


# --------------------------------------------------------------- against rainflow 3.2.0
@pytest.mark.parametrize("kind", ["noise", "walk", "integers"])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_matches_rainflow_package(kind, seed):
    """Identical cycles (range, mean, count, order) to ``rainflow.extract_cycles`` 3.2.0.

    Reference: the ``rainflow`` package (ASTM E1049-85 5.4.4) on 20 000-sample random
    series, including integer random walks with plateaus and repeated values.
    """
    x = _series(kind, 20_000, seed)
    np.testing.assert_array_equal(count_cycles(x), _package_cycles(x))


@pytest.mark.parametrize("hysteresis", [0.3, 1.0, 2.5])
@pytest.mark.parametrize("seed", [0, 1])
def test_matches_rainflow_package_after_gate(hysteresis, seed):
    """With a gate: identical to ``rainflow`` counting our gated reversals.

    Reference: ``rainflow`` 3.2.0 has no gate, so it counts the output of
    :func:`find_reversals` (which it passes through unchanged); this checks that the
    fused gate-and-count kernel applies the gate exactly as ``find_reversals`` does.
    """
    x = _series("walk", 20_000, seed)
    gated, _ = find_reversals(x, hysteresis)
    np.testing.assert_array_equal(count_cycles(x, hysteresis), _package_cycles(gated))


# ---------------------------------------------------------------------- hysteresis gate
def test_gate_hand_example():
    """A wiggle smaller than the gate is removed; reference: the gate rule by hand."""
    x = [0.0, 5.0, 4.5, 5.2, -5.0, -4.5, -4.8, 0.0]
    values, indices = find_reversals(x, hysteresis=1.0)
    np.testing.assert_array_equal(values, [0.0, 5.2, -5.0, 0.0])
    np.testing.assert_array_equal(indices, [0, 3, 4, 7])
    values0, _ = find_reversals(x)
    np.testing.assert_array_equal(values0, x)
    expected = [[5.2, 2.6, 0.5], [10.2, 0.1, 0.5], [5.0, -2.5, 0.5]]
    np.testing.assert_allclose(count_cycles(x, 1.0), expected, rtol=1e-14)


def test_gate_keeps_large_range_near_start():
    """Before the direction is known, the extreme left from becomes a reversal.

    Reference: the module's rule by hand: 0, 0.5, -0.4, 1.2 with h = 1 spans more than
    h only at 1.2, rising from -0.4, so the reversals are 0, -0.4, 1.2.
    """
    values, indices = find_reversals([0.0, 0.5, -0.4, 1.2], hysteresis=1.0)
    np.testing.assert_array_equal(values, [0.0, -0.4, 1.2])
    np.testing.assert_array_equal(indices, [0, 2, 3])


@pytest.mark.parametrize("seed", range(5))
def test_gate_removes_exactly_the_small_full_cycles(seed):
    """Full cycles through a gate h are exactly the ungated full cycles of range > h.

    Reference: the ungated counter; this is the defining property of a hysteresis
    (rainflow) filter, checked as multisets on random walks.
    """
    x = _series("walk", 5_000, seed)
    h = 2.0
    gated = count_cycles(x, h)
    plain = count_cycles(x)
    full_gated = gated[gated[:, 2] == 1.0]
    full_plain = plain[(plain[:, 2] == 1.0) & (plain[:, 0] > h)]
    np.testing.assert_array_equal(_sorted_rows(full_gated), _sorted_rows(full_plain))
    # Every range between kept reversals exceeds h, except possibly the first.
    values, _ = find_reversals(x, h)
    assert np.all(np.abs(np.diff(values))[1:] > h)


# -------------------------------------------------------------------------- streaming
@pytest.mark.parametrize("hysteresis", [0.0, 0.8])
@pytest.mark.parametrize("seed", range(4))
def test_streaming_equals_batch_random_splits(hysteresis, seed):
    """Streaming after any chunking equals batch counting of the data so far.

    Reference: :func:`count_cycles` on the concatenated samples, compared after every
    push (exact equality, random split points).
    """
    rng = np.random.default_rng(100 + seed)
    x = _series("walk", 3_000, seed)
    cuts = np.sort(rng.choice(np.arange(1, x.size), size=40, replace=False))
    counter = StreamingRainflow(hysteresis=hysteresis)
    start = 0
    for stop in [*cuts, x.size]:
        counter.push(x[start:stop])
        np.testing.assert_array_equal(counter.cycles(), count_cycles(x[:stop], hysteresis))
        start = stop
    assert counter.n_samples == x.size


def test_streaming_single_samples():
    """Length-1 pushes (scalars) equal batch counting at every step; reference: count_cycles."""
    x = _series("integers", 400, 7)
    counter = StreamingRainflow(hysteresis=1.0)
    for i, v in enumerate(x):
        counter.push(v)
        np.testing.assert_array_equal(counter.cycles(), count_cycles(x[: i + 1], 1.0))


def test_streaming_multichannel_equals_per_channel_batch():
    """A 12-channel counter equals 12 independent batch counts; reference: count_cycles."""
    rng = np.random.default_rng(5)
    data = np.cumsum(rng.standard_normal((2_000, 12)), axis=0)
    counter = StreamingRainflow(n_channels=12, hysteresis=0.5)
    for block in np.array_split(data, 37):
        counter.push(block)
    counter.push(data[-1] + 1.0)  # one row of one sample per channel
    full = np.vstack([data, data[-1] + 1.0])
    cycles = counter.cycles()
    for j in range(12):
        np.testing.assert_array_equal(cycles[j], count_cycles(full[:, j], 0.5))
        np.testing.assert_array_equal(counter.cycles(channel=j), cycles[j])


def test_streaming_buffers_grow():
    """Tiny initial buffers grow without changing results; reference: count_cycles."""
    x = _series("noise", 5_000, 3)
    counter = StreamingRainflow()
    counter._state = rk._CounterState(1, 0.0, False, out_capacity=1, stack_capacity=2)
    counter.push(x)
    np.testing.assert_array_equal(counter.cycles(), count_cycles(x))


def test_streaming_pop_counted_keeps_the_total():
    """Popped cycles plus the remaining ones equal batch counting; reference: count_cycles."""
    x = _series("walk", 4_000, 11)
    counter = StreamingRainflow()
    popped = []
    for block in np.array_split(x, 9):
        counter.push(block)
        popped.append(counter.pop_counted())
    np.testing.assert_array_equal(np.vstack([*popped, counter.cycles()]), count_cycles(x))


def test_streaming_rejects_bad_input_without_changing_state():
    """NaN is reported with its index in the whole stream, and nothing is added."""
    counter = StreamingRainflow()
    counter.push([0.0, 1.0, 0.5])
    before = counter.cycles()
    with pytest.raises(ValueError, match="index 4"):
        counter.push([2.0, np.nan])
    assert counter.n_samples == 3
    np.testing.assert_array_equal(counter.cycles(), before)
    with pytest.raises(ValueError, match="1-D"):
        counter.push([[1.0, 2.0]])
    multi = StreamingRainflow(n_channels=3)
    with pytest.raises(ValueError, match=r"\(n_samples, 3\)"):
        multi.push([1.0, 2.0])
    with pytest.raises(ValueError, match="sample 1, channel 2"):
        multi.push([[0.0, 0.0, 0.0], [1.0, 1.0, np.inf]])
    with pytest.raises(ValueError, match="n_channels"):
        StreamingRainflow(n_channels=0)


# --------------------------------------------------------------------- closed histories
@pytest.mark.parametrize("hysteresis", [0.0, 1.5])
@pytest.mark.parametrize("kind", ["noise", "integers"])
def test_closed_counting_is_rotation_invariant(kind, hysteresis):
    """Starting the period at any sample gives the same cycles and the same damage.

    Reference: the count of the unrotated period (multiset equality, Miner sums with
    a Basquin exponent 5); integer walks have ties at the maximum, so the rotated
    period can start at another occurrence of it.
    """
    x = _series(kind, 500, 21)
    reference = _sorted_rows(count_cycles_closed(x, hysteresis))
    assert np.all(reference[:, 2] == 1.0)
    damage = np.sum((reference[:, 0] / 2) ** 5)
    for shift in np.random.default_rng(0).integers(1, x.size, 25):
        rotated = _sorted_rows(count_cycles_closed(np.roll(x, shift), hysteresis))
        np.testing.assert_array_equal(rotated, reference)
        assert np.sum((rotated[:, 0] / 2) ** 5) == pytest.approx(damage, rel=1e-12)


@pytest.mark.parametrize("hysteresis", [0.0, 0.6])
@pytest.mark.parametrize("seed", range(6))
def test_closed_equals_one_more_repeat(seed, hysteresis):
    """The closed cycles of a period are what one more repeat adds to an open count.

    Reference: batch (open, ASTM 5.4.4) counting of the period repeated 3 and 4 times;
    their difference, as (range, mean) -> summed count, is the closed result.
    """
    x = _series("noise", int(np.random.default_rng(seed).integers(3, 300)), seed)

    def table(cycles):
        return Counter({(r[0], r[1]): r[2] for r in aggregate_cycles(cycles).tolist()})

    added = table(count_cycles(np.tile(x, 4), hysteresis))
    added.subtract(table(count_cycles(np.tile(x, 3), hysteresis)))
    added = {k: v for k, v in added.items() if v != 0}
    assert added == dict(table(count_cycles_closed(x, hysteresis)))


# --------------------------------------------------------------------------- edge cases
@pytest.mark.parametrize("series", [[], [1.0], [2.0, 2.0, 2.0, 2.0]])
def test_no_cycles_for_empty_or_constant(series):
    """Empty, single-sample and constant series have no cycles (not even of range 0)."""
    assert count_cycles(series).shape == (0, 3)
    assert count_cycles_closed(series).shape == (0, 3)
    counter = StreamingRainflow()
    counter.push(series)
    assert counter.cycles().shape == (0, 3)


def test_monotone_series_is_one_half_cycle():
    """A ramp is one half cycle between its ends (ASTM 5.4.4 step 6), plateaus and all."""
    np.testing.assert_array_equal(count_cycles([0, 1, 1, 2, 5, 5]), [[5, 2.5, 0.5]])
    np.testing.assert_array_equal(count_cycles([3, 1]), [[2, 2, 0.5]])
    np.testing.assert_array_equal(count_cycles_closed([0, 1, 2, 5]), [[5, 2.5, 1.0]])


def test_plateaus_do_not_change_cycles():
    """Repeating every sample leaves the cycles unchanged; reference: the ASTM example."""
    doubled = np.repeat(ASTM_SERIES, 3)
    np.testing.assert_array_equal(count_cycles(doubled), count_cycles(ASTM_SERIES))
    values, indices = find_reversals(doubled)
    np.testing.assert_array_equal(values, ASTM_SERIES)
    np.testing.assert_array_equal(indices, 3 * np.arange(len(ASTM_SERIES)))


@pytest.mark.parametrize("func", [count_cycles, count_cycles_closed, find_reversals])
def test_non_finite_input_names_the_index(func):
    """NaN or inf raises ValueError naming the first bad index."""
    with pytest.raises(ValueError, match="index 3"):
        func([0.0, 1.0, 2.0, np.nan, np.inf])
    with pytest.raises(ValueError, match="index 1"):
        func([0.0, -np.inf])


def test_bad_arguments():
    """Non-1-D series and negative or NaN gates are rejected."""
    with pytest.raises(ValueError, match="one-dimensional"):
        count_cycles(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="hysteresis"):
        count_cycles([0, 1], hysteresis=-1.0)
    with pytest.raises(ValueError, match="hysteresis"):
        find_reversals([0, 1], hysteresis=np.nan)


def test_aggregate_cycles_sums_counts():
    """Equal (range, mean) rows merge with summed counts; reference: by hand."""
    cycles = np.array([[2, 0, 0.5], [1, 0, 1.0], [2, 0, 0.5], [2, 1, 1.0]])
    np.testing.assert_array_equal(aggregate_cycles(cycles), [[1, 0, 1.0], [2, 0, 1.0], [2, 1, 1.0]])
    np.testing.assert_array_equal(aggregate_cycles(cycles, by_mean=False), [[1, 1.0], [2, 2.0]])
    assert aggregate_cycles(np.zeros((0, 3))).shape == (0, 3)


# ---------------------------------------------------------------- numba vs reference
@pytest.mark.parametrize("hysteresis", [0.0, 0.7])
@pytest.mark.parametrize("kind", ["noise", "walk", "integers"])
def test_numba_kernel_equals_reference(kind, hysteresis, monkeypatch):
    """The fused numba kernel equals the numpy reversals + plain-Python 5.4.4 counter.

    Reference: ``_count_reversals_reference`` (a literal transcription of the standard's
    steps on Python lists) on :func:`find_reversals`, open and closed.  The kernels are
    made to run on this short series (``COMPILE_SAMPLES``).
    """
    monkeypatch.setattr(rk, "COMPILE_SAMPLES", 0)
    assert rk.compiled_for(1) == rf.HAVE_NUMBA
    x = _series(kind, 30_000, 9)
    reference = rf._count_reversals_reference(find_reversals(x, hysteresis)[0])
    np.testing.assert_array_equal(count_cycles(x, hysteresis), reference)
    top = int(np.argmax(x))
    period = np.concatenate((x[top:], x[:top], x[top : top + 1]))
    gated_period = find_reversals(period, hysteresis)[0]
    reference_closed = rf._count_reversals_reference(gated_period, closed=True)
    np.testing.assert_array_equal(count_cycles_closed(x, hysteresis), reference_closed)


@pytest.mark.skipif(not rf.HAVE_NUMBA, reason="needs numba to compare against")
def test_python_kernel_equals_compiled_kernel():
    """The kernels' uncompiled Python (the no-numba streaming path) equal the compiled ones.

    Reference: the numba-compiled kernels on the same input and state.
    """
    x = _series("walk", 600, 4).reshape(-1, 2)
    results = []
    for push, finish in ((rk._push_kernel, rk._finish_kernel),
                         (rk._push_kernel.py_func, rk._finish_kernel.py_func)):
        state = rk._CounterState(2, 0.4, False)
        status, _, _, n = push(x, 0.4, False, state.fstate, state.istate, state.stacks,
                               state.out, state.out_ch, 0, 0, 0)
        assert status == 0
        n = finish(False, state.fstate, state.istate, state.stacks, state.out, state.out_ch, n)
        results.append((state.out[:n].copy(), state.out_ch[:n].copy()))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][1], results[1][1])
    py_gate = rf._gate_positions.py_func(x[:, 0], 0.4)
    np.testing.assert_array_equal(rf._gate_positions(x[:, 0], 0.4), py_gate)


def test_short_counts_run_in_python_to_the_same_cycles(monkeypatch):
    """Below ``COMPILE_SAMPLES`` the counters run the Python kernels (loading numba's costs
    more than counting a short history); from it on the compiled ones.  Reference: the same
    counts with the kernels forced either way, and ``count_cycles`` against streaming."""
    x = _series("walk", 2_000, 3)
    monkeypatch.setattr(rk._push_kernel, "_call", None)       # as in a fresh process
    assert not rk.compiled_for(x.size) and not rk.compiled_for(rk.COMPILE_SAMPLES - 1)
    assert rk.compiled_for(rk.COMPILE_SAMPLES) == rf.HAVE_NUMBA
    short = count_cycles(x, 0.3)
    s = StreamingRainflow(hysteresis=0.3)
    s.push(x[:700])
    s.push(x[700:])
    assert not rk._push_kernel.loaded                          # nothing compiled or loaded
    np.testing.assert_array_equal(s.cycles(), short)
    np.testing.assert_array_equal(rk._count_kernel(x, 0.3, False), short)   # compiled


def test_fallback_without_numba():
    """With numba unimportable the module falls back and counts the same cycles.

    Reference: the ASTM example and streaming == batch, in a subprocess where
    ``import numba`` fails.
    """
    code = (
        "import sys; sys.modules['numba'] = None\n"
        "import numpy as np\n"
        "from cable_sim.fatigue import rainflow as rf\n"
        "from cable_sim.fatigue.streaming import StreamingRainflow\n"
        "assert not rf.HAVE_NUMBA\n"
        "x = [-2, 1, -3, 5, -1, 3, -4, 4, -2]\n"
        "print(rf.count_cycles(x)[:, 0].tolist())\n"
        "s = StreamingRainflow(hysteresis=0.5)\n"
        "y = np.cumsum(np.random.default_rng(0).standard_normal(300))\n"
        "s.push(y[:100]); s.push(y[100:])\n"
        "assert np.array_equal(s.cycles(), rf.count_cycles(y, 0.5))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[3.0, 4.0, 4.0, 8.0, 9.0, 8.0, 6.0]"
