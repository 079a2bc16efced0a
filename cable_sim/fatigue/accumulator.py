"""One streaming damage accumulator, shared by the live node and the offline history.

Samples of many channels (points of interest) arrive in blocks; rainflow cycles that close
are turned into Miner damage once and banked; the open residue counts as half cycles
whenever the damage is asked for (ASTM E1049-85's end-of-record rule), so the damage at any
time equals the batch count of the history so far.
"""

import copy

import numpy as np

from .damage import cycle_damage
from .sn import StrainLifeCurve
from .streaming import StreamingRainflow

__all__ = ["DamageAccumulator"]


def _finite(by_method):
    return all(np.all(np.isfinite(v)) for v in by_method.values())


class DamageAccumulator:
    """Miner damage per channel and method of a stream of samples.

    Parameters
    ----------
    n_channels : int
    curve : BasquinCurve or StrainLifeCurve
    methods : sequence of str
        Mean-stress corrections (the first is the one a single figure reports).
    material : dict, optional
        ``Su``, ``Sy``, ``sigma_f``, ``gamma`` as the methods need (ignored for a
        strain-life curve, which carries its own constants).
    hysteresis : float
        Rainflow gate, in the units of the samples.
    """

    def __init__(self, n_channels, curve, methods, material=None, hysteresis=0.0):
        self.n_channels = int(n_channels)
        self.curve, self.methods = curve, tuple(methods)
        self._mat = {} if isinstance(curve, StrainLifeCurve) else dict(material or {})
        self.hysteresis = float(hysteresis)
        self._counter = StreamingRainflow(self.n_channels, self.hysteresis)
        self._banked = {m: np.zeros(self.n_channels) for m in self.methods}
        self._peak = self._bounded_peak = 0.0  # largest |sample| so far; checked bound

    def push(self, samples):
        """Add samples, shape (n, n_channels) or (n_channels,); closed cycles are banked.

        A push is all or nothing: samples that could make a cycle of non-finite damage (a
        stress beyond the curve's or a mean-stress correction's range, checked on the
        worst cycle their magnitude allows) are refused like non-finite ones, and the
        accumulator is left as it was.

        Raises
        ------
        ValueError
            For a non-finite sample, or a non-finite damage of the cycles closed or left
            open by the samples.
        """
        x = np.asarray(samples, dtype=np.float64)
        peak = max(self._peak, float(np.max(np.abs(x), initial=0.0)))
        if not self._bounded(peak):
            raise ValueError(f"a sample of magnitude {peak:.3g} makes cycles of non-finite "
                             "damage (stress beyond the life curve's range); samples refused")
        before = copy.deepcopy(self._counter)
        try:
            self._counter.push(x)
            add = self._per_channel(self._counter.pop_counted_flat())
            if not _finite(add):
                raise ValueError("damage of the closed cycles is not finite; samples refused")
        except ValueError:
            self._counter = before
            raise
        self._peak = peak
        for m in self.methods:
            self._banked[m] += add[m]

    def _bounded(self, peak):
        """Whether every cycle of values within [-peak, peak] has finite damage: a cycle's
        amplitude and |mean| are at most ``peak``, and damage grows with both, so the
        worst cases are amplitude ``peak`` at mean ``+peak`` and ``-peak``."""
        if not np.isfinite(peak):
            return False
        if peak <= self._bounded_peak:
            return True
        worst = np.array([[2.0 * peak, peak, 0.5], [2.0 * peak, -peak, 0.5]])
        ok = all(np.all(np.isfinite(cycle_damage(worst, self.curve, m, **self._mat)))
                 for m in self.methods)
        if ok:
            self._bounded_peak = peak
        return ok

    def _per_channel(self, flat):
        """Damage per method and channel of ``(cycles (n, 3), channel (n,))``: all channels'
        cycles in one batched evaluation per method."""
        cyc, ch = flat
        if not len(cyc):
            return {m: np.zeros(self.n_channels) for m in self.methods}
        return {m: np.bincount(ch, cycle_damage(cyc, self.curve, m, **self._mat),
                               minlength=self.n_channels) for m in self.methods}

    def _bank(self, flat):
        for m, d in self._per_channel(flat).items():
            self._banked[m] += d

    def damage(self):
        """Damage so far per method, shape (n_channels,): banked cycles plus the open
        residue as half cycles (later samples may still close it)."""
        open_ = self._per_channel(self._counter.cycles_flat())
        return {m: v + open_[m] for m, v in self._banked.items()}

    def get_state(self):
        """Banked damage per method and the counter's state, as plain data."""
        return {"methods": list(self.methods),
                "banked": {m: v.tolist() for m, v in self._banked.items()},
                "counter": self._counter.get_state()}

    def set_state(self, data):
        """Go on from :meth:`get_state` data (ValueError if it does not fit)."""
        if list(data["methods"]) != list(self.methods):
            raise ValueError(f"state has methods {data['methods']}, this accumulator "
                             f"{list(self.methods)}")
        banked = {m: np.asarray(data["banked"][m], float) for m in self.methods}
        if any(v.shape != (self.n_channels,) or not np.all(np.isfinite(v)) or np.any(v < 0)
               for v in banked.values()):
            raise ValueError(f"state's banked damage is not {self.n_channels} finite "
                             "non-negative values per method")
        counter = StreamingRainflow.from_state(data["counter"])
        if counter.n_channels != self.n_channels or counter.hysteresis != self.hysteresis:
            raise ValueError("state's counter has other channels or hysteresis")
        self._banked, self._counter = banked, counter
        residue = np.concatenate([np.ravel(data["counter"]["stacks"]),
                                  np.ravel(data["counter"]["fstate"])]).astype(float)
        self._peak = float(np.max(np.abs(residue), initial=0.0))

    def reset(self):
        """Forget all damage and the residue."""
        self._counter = StreamingRainflow(self.n_channels, self.hysteresis)
        self._banked = {m: np.zeros(self.n_channels) for m in self.methods}

    def close_residue(self):
        """Bank the open residue as half cycles and start counting afresh (the history
        was cut: a restart of the model, a clock jump)."""
        self._bank(self._counter.cycles_flat())
        self._counter = StreamingRainflow(self.n_channels, self.hysteresis)
