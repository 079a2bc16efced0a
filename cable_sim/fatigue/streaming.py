"""Rainflow counting as samples arrive (the live node), equal to the batch count at any time."""

import numpy as np

from ._rainflow_kernels import _CounterState
from .rainflow import _check_finite, _check_hysteresis

__all__ = ["StreamingRainflow"]


class StreamingRainflow:
    """Rainflow counting as samples arrive, equal to :func:`count_cycles` at any time.

    The detector state, the unpaired reversals and the counted cycles are kept between
    calls, so after any sequence of :meth:`push` calls, :meth:`cycles` returns exactly
    ``count_cycles(all samples so far, hysteresis)`` (for each channel), whatever the
    chunking. Each sample costs a few comparisons in a compiled kernel plus, per
    :meth:`push` call, a fixed overhead of a few microseconds: push blocks of samples
    when they are at hand.

    Parameters
    ----------
    n_channels : int or None, optional
        None for one scalar stream. An int counts that many independent channels at
        once (e.g. the stress at each point of interest of the cable), each as if by
        its own counter; push rows of ``n_channels`` samples.
    hysteresis : float, optional
        Gate width, as in :func:`count_cycles`.

    Examples
    --------
    >>> counter = StreamingRainflow()
    >>> for chunk in ([-2, 1, -3], [5], [-1, 3, -4, 4, -2]):
    ...     counter.push(chunk)
    >>> counter.cycles()[:, 0].tolist()
    [3.0, 4.0, 4.0, 8.0, 9.0, 8.0, 6.0]

    Several points at once (one counter; channels never mix):

    >>> multi = StreamingRainflow(n_channels=2)
    >>> multi.push([[0.0, 1.0], [2.0, -1.0], [1.0, 0.5]])  # 3 samples x 2 channels
    >>> [c.shape for c in multi.cycles()]
    [(2, 3), (2, 3)]
    """

    def __init__(self, n_channels=None, hysteresis=0.0):
        if n_channels is not None and (int(n_channels) != n_channels or n_channels < 1):
            raise ValueError(f"n_channels must be a positive int or None, got {n_channels!r}")
        self.n_channels = None if n_channels is None else int(n_channels)
        self.hysteresis = _check_hysteresis(hysteresis)
        self._state = _CounterState(self.n_channels or 1, self.hysteresis, False)
        self.n_samples = 0

    def push(self, samples):
        """Add samples: a scalar or (n,) array, or (n_channels,) / (n, n_channels) rows.

        Raises
        ------
        ValueError
            On a shape that does not fit the channels, or a NaN or inf (the message
            names the sample's index in the whole stream); nothing is added then.
        """
        x = np.asarray(samples, dtype=np.float64)
        if self.n_channels is None:
            if x.ndim > 1:
                raise ValueError(
                    f"a single-channel counter takes scalars or 1-D arrays, got shape {x.shape}"
                )
            x = x.reshape(-1, 1)
        else:
            if x.ndim == 1:
                x = x.reshape(1, -1)
            if x.ndim != 2 or x.shape[1] != self.n_channels:
                raise ValueError(
                    f"expected (n_samples, {self.n_channels}) or ({self.n_channels},) samples, "
                    f"got shape {np.shape(samples)}"
                )
        if x.shape[0] == 0:
            return
        _check_finite(x if self.n_channels else x[:, 0], "samples", offset=self.n_samples)
        self._state.push(np.ascontiguousarray(x))
        self.n_samples += x.shape[0]

    def cycles(self, channel=None):
        """Cycles so far, counted then pending, as ``count_cycles`` would give them.

        Parameters
        ----------
        channel : int, optional
            With several channels, the one to return; omitted, a list of all.

        Returns
        -------
        cycles : ndarray, shape (n_cycles, 3), or a list of them (one per channel)
            Rows ``[range, mean, count]``: the cycles already counted (final) followed
            by those the end of the history would release now (the pending candidate
            reversal and the residue as half cycles), which later samples may change.
        """
        done, done_ch = self._state.counted()
        pend, pend_ch = self._state.pending()
        if self.n_channels is None:
            return np.concatenate((done, pend))
        if channel is not None:
            return np.concatenate((done[done_ch == channel], pend[pend_ch == channel]))
        return [
            np.concatenate((done[done_ch == j], pend[pend_ch == j]))
            for j in range(self.n_channels)
        ]

    def pop_counted(self):
        """Return the final cycles counted so far and forget them (bounds memory).

        After a pop, :meth:`cycles` covers only what was not popped, so the pops
        concatenated with :meth:`cycles` still equal ``count_cycles`` of the stream.

        Returns
        -------
        cycles : ndarray, shape (n_cycles, 3), or a list of them (one per channel)
        """
        done, done_ch = self._state.counted()
        if self.n_channels is None:
            result = done.copy()
        else:
            result = [done[done_ch == j] for j in range(self.n_channels)]
        self._state.n_out = 0
        return result

    def cycles_flat(self):
        """:meth:`cycles` of every channel as one array and the channel of each row:
        ``(cycles (n, 3), channel (n,))`` (no per-channel split for many channels)."""
        done, done_ch = self._state.counted()
        pend, pend_ch = self._state.pending()
        return np.concatenate((done, pend)), np.concatenate((done_ch, pend_ch))

    def pop_counted_flat(self):
        """:meth:`pop_counted` as ``(cycles (n, 3), channel (n,))``."""
        done, done_ch = self._state.counted()
        out = done.copy(), done_ch.copy()
        self._state.n_out = 0
        return out

    def get_state(self):
        """The counter's state as plain data (lists and numbers), for a state file.

        Holds the detector state and the unpaired reversals of every channel; cycles
        counted but not popped are included. :meth:`from_state` rebuilds a counter that
        goes on exactly as this one would.
        """
        st = self._state
        depth = int(st.istate[:, 1].max(initial=0))
        return {"n_channels": self.n_channels, "hysteresis": self.hysteresis,
                "n_samples": int(self.n_samples), "fstate": st.fstate.tolist(),
                "istate": st.istate.tolist(), "stacks": st.stacks[:, :depth].tolist(),
                "counted": st.out[: st.n_out].tolist(),
                "counted_channels": st.out_ch[: st.n_out].tolist()}

    @classmethod
    def from_state(cls, data):
        """A counter from :meth:`get_state` data (ValueError if it is inconsistent)."""
        counter = cls(data["n_channels"], data["hysteresis"])
        st = counter._state
        n = counter.n_channels or 1
        fstate = np.asarray(data["fstate"], float).reshape(n, 3)
        istate = np.asarray(data["istate"], np.int64).reshape(n, 2)
        stacks = np.asarray(data["stacks"], float).reshape(n, -1)
        if (not np.all(np.isfinite(fstate)) or not np.all(np.isfinite(stacks))
                or np.any(istate[:, 1] > stacks.shape[1]) or np.any(istate < 0)):
            raise ValueError("rainflow counter state is inconsistent or not finite")
        cap = max(64, stacks.shape[1] * 2)
        st.stacks = np.zeros((n, cap))
        st.stacks[:, : stacks.shape[1]] = stacks
        st.fstate[:], st.istate[:] = fstate, istate
        counted = np.asarray(data.get("counted", []), float).reshape(-1, 3)
        if len(counted):
            st._grow_out(max(256, 2 * len(counted)))
            st.out[: len(counted)] = counted
            st.out_ch[: len(counted)] = np.asarray(data["counted_channels"], np.int64)
            st.n_out = len(counted)
        counter.n_samples = int(data["n_samples"])
        return counter
