"""One streaming damage accumulator, shared by the live node and the offline history.

Samples of many channels (points of interest) arrive in blocks; rainflow cycles that close
are turned into Miner damage once and banked; the open residue counts as half cycles
whenever the damage is asked for (ASTM E1049-85's end-of-record rule), so the damage at any
time equals the batch count of the history so far.
"""

import numpy as np

from .damage import cycle_damage
from .sn import StrainLifeCurve
from .streaming import StreamingRainflow

__all__ = ["DamageAccumulator"]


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

    def push(self, samples):
        """Add samples, shape (n, n_channels) or (n_channels,); closed cycles are banked."""
        self._counter.push(samples)
        self._bank(self._counter.pop_counted_flat())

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

    def close_residue(self):
        """Bank the open residue as half cycles and start counting afresh (the history
        was cut: a restart of the model, a clock jump)."""
        self._bank(self._counter.cycles_flat())
        self._counter = StreamingRainflow(self.n_channels, self.hysteresis)
