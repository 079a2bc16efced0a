"""Model times for joint samples: a smoothing, monotone filter on their stamps.

Robot controllers stamp joint states with jitter (a stamp taken at send time can come
0.2 ms after one 22 ms late), middlewares drop samples, clocks jump. The model does not
step on the stamps: it advances on its own fixed step through the samples as a time
series, and this filter gives each sample the time it is placed at.

The rule for a sample's raw time ``s`` (one rule for stamped and unstamped streams):
its header stamp; a sample without one (stamp 0) takes the previous sample's raw time plus
the interval between their receive times (the node's clock; at most one period after a
stamped sample), and the first sample of a stream without stamps its receive time. So an unstamped stream runs on the receive clock
and one unstamped sample among stamped ones falls in line with them.

The filter is an alpha-beta tracker of a sample clock with period ``P`` (Brookner,
*Tracking and Kalman Filtering Made Easy*, 1998, ch. 1): with ``tau`` the last filtered
time, the sample is predicted ``k`` periods on, ``tau_hat = tau + k P``; the innovation
``e = s - tau_hat`` corrects the time by ``alpha e``; the period is the running mean (then an exponential one,
``beta``) of the raw intervals of about one period.
``k`` is 1 unless the raw interval spans clearly more (``> 2.5`` periods plus the jitter):
an interval of 1.5 to 2.5 periods is more often a late sample followed by an early one than
a lost sample, and taking it as one period puts a late sample within ``alpha`` of its
delay; when the next sample comes a full period after it, it was not late but followed a
lost sample, and its time is revised (``Proposal.prev_tau``: the live simulation steps one
sample behind, so the revised knot has not been simulated yet). Filtered times are spaced at least ``P / 4`` apart (monotone), so a burst of late
samples cannot squeeze the motion into microseconds. A raw time more than ``jump_back``
before the previous one, or more than ``max_gap`` after it, is a clock jump, which the
caller decides about (see ``LiveSimulation``).

Transport losses of a stamped stream are the slots of the sample grid its stamps have
passed minus the samples that arrived: ``round((s - s_ref) / P_grid) - arrived``, with
``P_grid`` the interval from the reference sample divided by the slots since (its error
falls as one over their number), re-based every 1000 samples. A late sample counts as a loss only
until the next one shows it was late.
"""

import math

__all__ = ["SampleClock", "Proposal"]

#: Correction of the time by the innovation (a time constant of about 10 samples).
ALPHA = 0.1
#: Correction of the period (the long-run rate: about 100 samples).
BETA = 0.01
#: Filtered times are at least this many periods apart.
MIN_SPACING = 0.25
#: A raw time this far before the previous sample's is a backward clock jump, s.
JUMP_BACK_S = 0.05
#: An interval of more periods than this (plus the jitter) is taken as lost samples.
LOSS_SPAN = 2.5
#: Samples between re-basings of the loss count.
LOSS_WINDOW = 1000


class Proposal:
    """The filter's verdict on one raw time, committed with :meth:`SampleClock.commit`.

    Attributes
    ----------
    kind : str
        ``"ok"``, ``"time_backwards"`` (not after the previous sample, within the jitter
        tolerance: drop it), ``"clock_jump"`` (backwards by more) or ``"gap"`` (forwards
        by more than ``max_gap``).
    s, tau : float
        Raw and filtered time, s (``tau`` only for ``"ok"``).
    prev_tau : float or None
        A revised time of the previous sample: it came two periods after its predecessor,
        was taken as late, and this sample shows a sample was lost before it instead.
    """

    __slots__ = ("kind", "s", "tau", "prev_tau", "ambiguous", "_e", "_k")

    def __init__(self, kind, s, tau=math.nan, lost=0, e=0.0, k=1):
        self.kind, self.s, self.tau, self._e, self._k = kind, s, tau, e, k
        self.prev_tau, self.ambiguous = None, False


class SampleClock:
    """Filtered, monotone sample times from raw stamps (see the module docstring).

    Parameters
    ----------
    max_gap : float
        A raw interval longer than this, s, is a ``"gap"`` (the motion is not bridged).
    jump_back : float
        A raw time this much earlier than the previous one, s, is a ``"clock_jump"``.
    """

    def __init__(self, max_gap=0.5, jump_back=JUMP_BACK_S):
        self.max_gap, self.jump_back = float(max_gap), float(jump_back)
        self.s = self.tau = None       # raw and filtered time of the last sample
        self.period = None             # sample period estimate, s
        self.jitter = 0.0              # mean |innovation|, s
        self.n = 0                     # samples since the last reset
        self._recv = None              # receive time of the last sample (unstamped rule)
        self._stamped = False          # whether the last sample had a stamp
        self._lost_banked = 0
        self._n_period = 1
        self._p_fit = None             # grid period fitted over the loss count's window
        self._ambiguous = None         # (tau before, raw time) of a two-period sample
        self._ref = None               # (raw time, arrivals since) of the loss count

    def raw_time(self, stamp, receive_time):
        """The raw time of a sample (see :meth:`peek_raw_time`); the next one is timed
        from this sample's receive time."""
        s = self.peek_raw_time(stamp, receive_time)
        self._recv, self._stamped = receive_time, stamp is not None
        return s

    def peek_raw_time(self, stamp, receive_time):
        """The raw time a sample would have: its stamp, or (stamp None) the previous raw
        time plus the receive-time interval (at least 1 us; at most one period when the
        previous sample was stamped), or the receive time for the first sample; nothing
        changes."""
        if stamp is not None:
            return float(stamp)
        if receive_time is None:
            raise ValueError("a sample without a stamp needs its receive time")
        if self.s is None or self._recv is None:
            return float(receive_time)
        d = max(receive_time - self._recv, 1e-6)
        if self._stamped and self.period:  # among stamped samples: in line with them
            d = min(d, self.period)
        return self.s + d

    def propose(self, s):
        """Where a sample with raw time ``s`` would go; nothing changes until commit."""
        if self.s is None:
            return Proposal("ok", s, s)
        d = s - self.s
        if d > self.max_gap:
            return Proposal("gap", s)
        if d < -self.jump_back:
            return Proposal("clock_jump", s)
        if d <= 0.0:
            return Proposal("time_backwards", s)
        P = self.period
        if P is None:  # the second sample: the first period
            return Proposal("ok", s, s, 0, 0.0, 1)
        base, prev_tau = self.tau, None
        if self._ambiguous is not None and d > 0.5 * P:
            # the previous sample came about two periods after its predecessor and this
            # one a full period after it: it was not late, a sample was lost before it
            before, s_prev = self._ambiguous
            pred = before + 2 * P
            base = prev_tau = max(pred + ALPHA * (s_prev - pred), before + MIN_SPACING * P)
        span = (s - base) / P
        k = 1
        if span > LOSS_SPAN + 2.0 * self.jitter / P:
            k = max(1, int(round(span)))
        pred = base + k * P
        e = s - pred
        tau = max(pred + ALPHA * e, base + MIN_SPACING * P)
        p = Proposal("ok", s, tau, 0, e, k)
        p.prev_tau = prev_tau
        p.ambiguous = k == 1 and 1.5 < (s - self.s) / P
        return p

    def arrived(self):
        """Count a sample for the loss count (every sample with a time, used or not)."""
        if self._ref is not None:
            self._ref[1] += 1

    def commit(self, p):
        """Take an ``"ok"`` proposal: the sample's time is now ``p.tau`` (and the previous
        sample's ``p.prev_tau`` when that is not None)."""
        if p.prev_tau is not None:
            self.tau = p.prev_tau
        self._ambiguous = (self.tau, p.s) if p.ambiguous else None
        if self.s is not None and self.period is None:
            self.period = p.s - self.s
        elif self.period is not None:
            # the period from single-period raw intervals only (a lost sample's double
            # interval would bias it, and with it the loss count)
            d = p.s - self.s
            if 0.5 * self.period <= d <= 1.5 * self.period:
                self._n_period += 1
                beta = max(BETA, 1.0 / self._n_period)
                self.period = max(self.period + beta * (d - self.period), 1e-9)
            self.jitter += 0.05 * (abs(p._e) - self.jitter)
        self.s, self.tau = p.s, p.tau
        self.n += 1
        if self._ref is None:
            self._ref = [p.s, 0]
        elif self.period is not None:
            # the grid period from the slots passed since the reference: its error falls
            # as 1 / slots, where a running mean of jittered intervals stays noisy
            grid = self._grid_period()
            slots = int(round((p.s - self._ref[0]) / grid))
            if slots >= 50:
                self._p_fit = (p.s - self._ref[0]) / slots
        elif self._ref is not None and self._ref[1] >= LOSS_WINDOW and p._k == 1 \
                and abs(p._e) < 0.25 * self.period:
            self._lost_banked += self._lost_now()
            self._ref = [p.s, 0]

    def _grid_period(self):
        return self._p_fit if self._p_fit is not None else self.period

    def _lost_now(self):
        if self._ref is None or self.period is None:
            return 0
        return max(0, int(round((self.s - self._ref[0]) / self._grid_period())) - self._ref[1])

    @property
    def lost(self):
        """Samples the transport lost so far (stamped streams; see the module docstring)."""
        return self._lost_banked + self._lost_now()

    def reset(self, s):
        """Restart the time base at raw time ``s`` (a clock jump); the period is kept."""
        self._lost_banked += self._lost_now()
        self.s = self.tau = float(s)
        self._ambiguous = None
        self._ref = [self.s, 0]
        self.jitter = 0.0
        self.n = 1
