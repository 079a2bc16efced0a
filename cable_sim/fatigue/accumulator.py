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
        self._bank(self._counter.pop_counted())

    def _bank(self, cycles):
        for j, cyc in enumerate(cycles):
            if len(cyc):
                for m in self.methods:
                    self._banked[m][j] += cycle_damage(cyc, self.curve, m, **self._mat).sum()

    def damage(self):
        """Damage so far per method, shape (n_channels,): banked cycles plus the open
        residue as half cycles (later samples may still close it)."""
        out = {m: v.copy() for m, v in self._banked.items()}
        for j, cyc in enumerate(self._counter.cycles()):
            if len(cyc):
                for m in self.methods:
                    out[m][j] += cycle_damage(cyc, self.curve, m, **self._mat).sum()
        return out

    def close_residue(self):
        """Bank the open residue as half cycles and start counting afresh (the history
        was cut: a restart of the model, a clock jump)."""
        self._bank(self._counter.cycles())
        self._counter = StreamingRainflow(self.n_channels, self.hysteresis)
