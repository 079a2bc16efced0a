"""Compiled kernels of the rainflow counters (ASTM E1049-85, 5.4.4): the reversal
detector and the three-point stack, fed sample by sample for many channels at once.

The plain-Python reference they must equal is in ``rainflow.py``; ``HAVE_NUMBA`` tells
whether they can be compiled (without numba they run as Python, slowly but identically).
They are compiled (or loaded from numba's cache) at their first call, not at import, and a
count runs them only when it repays loading them (``compiled_for``): a short history is
counted in Python, to the same cycles.
"""

import functools
import importlib.util

import numpy as np

#: numba is installed (found without importing it; ``sys.modules["numba"] = None`` hides it)
HAVE_NUMBA = importlib.util.find_spec("numba") is not None

#: Samples from which a count runs the compiled kernels while they are not loaded yet.
#: Loading them (numba's import and start-up, three cached kernels) took 0.55 s of CPU in a
#: fresh process (warm cache; 1.7-4 s wall on a loaded 2-core VM), what the Python kernels
#: take for about 600 000 samples (1.15 million a second; the batch reference 4 million).
COMPILE_SAMPLES = 500_000


class _LazyKernel:
    """``func`` compiled by numba at its first call; ``py_func`` is the Python function.

    Without numba (or should it fail to import) the Python function runs: the same counts."""

    def __init__(self, func):
        functools.update_wrapper(self, func)
        self.py_func = func
        self._call = None

    @property
    def loaded(self):
        """True once the kernel has been called (compiled or loaded from the cache)."""
        return self._call is not None

    def __call__(self, *args):
        if self._call is None:
            try:
                import numba
            except ImportError:  # numba missing or broken
                self._call = self.py_func
            else:
                self._call = numba.njit(cache=True)(self.py_func)
        return self._call(*args)


def _njit(func):
    """``func`` as a kernel compiled with numba at its first call (``_LazyKernel``)."""
    return _LazyKernel(func)


def compiled_for(samples):
    """Whether a count of ``samples`` samples runs the compiled kernels: numba is installed
    and they are loaded already, or the count repays loading them (``COMPILE_SAMPLES``)."""
    return HAVE_NUMBA and (_push_kernel.loaded or samples >= COMPILE_SAMPLES)


# States of the reversal detector (kernel variable ``phase``).
_EMPTY, _UNKNOWN, _RISING, _FALLING = 0, 1, 2, 3
# Kernel return codes.
_DONE, _STACK_FULL, _OUT_FULL = 0, 1, 2


# ------------------------------------------------------------------------ numba kernels
@_njit
def _push_kernel(samples, h, closed, fstate, istate, stacks, out, out_ch, n_out, ch0, i0):
    """Feed samples to the reversal detector and the 5.4.4 stack of each channel.

    Resumable: it stops before a sample when a buffer could overflow and reports where,
    so the caller grows the buffer and calls again from there.

    Parameters
    ----------
    samples : ndarray, shape (n_samples, n_channels)
    h : float
        Hysteresis gate.
    closed : bool
        Count ranges containing the start as full cycles (closed histories).
    fstate : ndarray, shape (n_channels, 3)
        Per channel ``[candidate reversal, band high, band low]``; updated in place.
    istate : ndarray of int64, shape (n_channels, 2)
        Per channel ``[phase, stack length]``; updated in place.
    stacks : ndarray, shape (n_channels, capacity)
        Confirmed reversals not yet paired (the residue); updated in place.
    out : ndarray, shape (out_capacity, 3)
        Cycles ``[range, mean, count]`` are written from row ``n_out`` on.
    out_ch : ndarray of int64, shape (out_capacity,)
        Channel of each written cycle.
    n_out : int
        Rows of ``out`` already used.
    ch0, i0 : int
        Resume at channel ``ch0``, sample ``i0``.

    Returns
    -------
    status, channel, sample, n_out : int
        ``status`` 0 when done, 1 when ``stacks`` and 2 when ``out`` must grow.
    """
    n, n_ch = samples.shape
    capacity = stacks.shape[1]
    out_capacity = out.shape[0]
    for j in range(ch0, n_ch):
        phase = istate[j, 0]
        k = istate[j, 1]
        cand = fstate[j, 0]
        hi = fstate[j, 1]
        lo = fstate[j, 2]
        i = i0 if j == ch0 else 0
        col = samples[:, j]
        stack = stacks[j]
        status = _DONE
        while i < n:
            # One sample confirms at most one reversal, which can release at most k
            # cycles: check room for that before touching the state.
            if k + 2 > capacity:
                status = _STACK_FULL
                break
            if n_out + k + 2 > out_capacity:
                status = _OUT_FULL
                break
            v = col[i]
            i += 1
            r = 0.0
            confirmed = False
            if phase == _RISING:
                if v > cand:
                    cand = v
                elif cand - v > h:
                    r = cand
                    confirmed = True
                    phase = _FALLING
                    cand = v
            elif phase == _FALLING:
                if v < cand:
                    cand = v
                elif v - cand > h:
                    r = cand
                    confirmed = True
                    phase = _RISING
                    cand = v
            elif phase == _UNKNOWN:
                if v > hi:
                    hi = v
                if v < lo:
                    lo = v
                if hi - lo > h:
                    x0 = stack[0]
                    if v == hi:
                        if lo < x0:
                            r = lo
                            confirmed = True
                        phase = _RISING
                    else:
                        if hi > x0:
                            r = hi
                            confirmed = True
                        phase = _FALLING
                    cand = v
            else:
                stack[0] = v
                k = 1
                hi = v
                lo = v
                phase = _UNKNOWN
            if confirmed:
                stack[k] = r
                k += 1
                while k >= 3:
                    a = stack[k - 3]
                    b = stack[k - 2]
                    if abs(stack[k - 1] - b) < abs(b - a):
                        break
                    out[n_out, 0] = abs(a - b)
                    out[n_out, 1] = 0.5 * (a + b)
                    out_ch[n_out] = j
                    if k == 3 and not closed:
                        out[n_out, 2] = 0.5
                        stack[0] = b
                        stack[1] = stack[2]
                        k = 2
                    else:
                        out[n_out, 2] = 1.0
                        stack[k - 3] = stack[k - 1]
                        k -= 2
                    n_out += 1
        istate[j, 0] = phase
        istate[j, 1] = k
        fstate[j, 0] = cand
        fstate[j, 1] = hi
        fstate[j, 2] = lo
        if status != _DONE:
            return status, j, i, n_out
    return _DONE, n_ch, 0, n_out


@_njit
def _finish_kernel(closed, fstate, istate, stacks, out, out_ch, n_out):
    """Count what the end of the history would release, leaving the state untouched.

    The pending candidate becomes the last reversal (the standard's end point), the
    stack rule runs once more, and the residue is read off as half cycles (step 6).
    ``out`` must have room for ``sum(stack lengths) + 2 * n_channels`` more rows.

    Returns
    -------
    n_out : int
        Rows of ``out`` used.
    """
    n_ch = istate.shape[0]
    for j in range(n_ch):
        phase = istate[j, 0]
        k = istate[j, 1]
        if phase == _EMPTY:
            continue
        pts = np.empty(k + 1)
        pts[:k] = stacks[j, :k]
        if phase == _RISING or phase == _FALLING:
            pts[k] = fstate[j, 0]
            k += 1
            while k >= 3:
                a = pts[k - 3]
                b = pts[k - 2]
                if abs(pts[k - 1] - b) < abs(b - a):
                    break
                out[n_out, 0] = abs(a - b)
                out[n_out, 1] = 0.5 * (a + b)
                out_ch[n_out] = j
                if k == 3 and not closed:
                    out[n_out, 2] = 0.5
                    pts[0] = b
                    pts[1] = pts[2]
                    k = 2
                else:
                    out[n_out, 2] = 1.0
                    pts[k - 3] = pts[k - 1]
                    k -= 2
                n_out += 1
        for m in range(k - 1):
            a = pts[m]
            b = pts[m + 1]
            out[n_out, 0] = abs(a - b)
            out[n_out, 1] = 0.5 * (a + b)
            out[n_out, 2] = 0.5
            out_ch[n_out] = j
            n_out += 1
    return n_out


class _CounterState:
    """Buffers of the kernels for ``n_channels`` channels, grown on demand.

    ``compiled``: run the compiled kernels (True), the Python ones (False), or choose by the
    samples pushed so far (None, ``compiled_for``); the state is the same for both.
    """

    def __init__(self, n_channels, hysteresis, closed, out_capacity=256, stack_capacity=64,
                 compiled=None):
        self.h = hysteresis
        self.closed = closed
        self.compiled = compiled
        self.n_samples = 0
        self.fstate = np.zeros((n_channels, 3))
        self.istate = np.zeros((n_channels, 2), dtype=np.int64)
        self.stacks = np.zeros((n_channels, stack_capacity))
        self.out = np.empty((out_capacity, 3))
        self.out_ch = np.empty(out_capacity, dtype=np.int64)
        self.n_out = 0

    def _kernel(self, kernel):
        on = self.compiled if self.compiled is not None else compiled_for(self.n_samples)
        return kernel if on else kernel.py_func

    def push(self, samples):
        """Run the push kernel over ``samples`` (n_samples, n_channels), growing buffers."""
        self.n_samples += samples.size
        push = self._kernel(_push_kernel)
        ch, i = 0, 0
        while True:
            status, ch, i, self.n_out = push(
                samples, self.h, self.closed, self.fstate, self.istate, self.stacks,
                self.out, self.out_ch, self.n_out, ch, i,
            )
            if status == _DONE:
                return
            if status == _STACK_FULL:
                grown = np.zeros((self.stacks.shape[0], 2 * self.stacks.shape[1]))
                grown[:, : self.stacks.shape[1]] = self.stacks
                self.stacks = grown
            else:
                self._grow_out(2 * self.out.shape[0])

    def _grow_out(self, capacity):
        out = np.empty((capacity, 3))
        out_ch = np.empty(capacity, dtype=np.int64)
        out[: self.n_out] = self.out[: self.n_out]
        out_ch[: self.n_out] = self.out_ch[: self.n_out]
        self.out, self.out_ch = out, out_ch

    def finish_into_self(self):
        """Append the end-of-history cycles to ``out`` (the state is then spent)."""
        need = self.n_out + int(self.istate[:, 1].sum()) + 2 * self.istate.shape[0]
        if need > self.out.shape[0]:
            self._grow_out(need)
        self.n_out = self._kernel(_finish_kernel)(
            self.closed, self.fstate, self.istate, self.stacks, self.out, self.out_ch,
            self.n_out,
        )

    def pending(self):
        """End-of-history cycles as ``(cycles, channels)`` without changing the state."""
        need = int(self.istate[:, 1].sum()) + 2 * self.istate.shape[0]
        out = np.empty((need, 3))
        out_ch = np.empty(need, dtype=np.int64)
        n = self._kernel(_finish_kernel)(
            self.closed, self.fstate, self.istate, self.stacks, out, out_ch, 0
        )
        return out[:n], out_ch[:n]

    def counted(self):
        """Cycles counted so far (final) as ``(cycles, channels)`` views."""
        return self.out[: self.n_out], self.out_ch[: self.n_out]


def load_compiled():
    """Compile (or load from the cache) the counting kernels now: for a counter that runs
    for as long as a robot does (the live node), whose pushes are each too short to choose
    them (``compiled_for``)."""
    if HAVE_NUMBA:
        state = _CounterState(1, 0.0, False, compiled=True)
        state.push(np.array([[0.0], [1.0], [0.0], [1.0]]))
        state.pending()


def _count_kernel(x, h, closed):
    """Count a finite 1-D array with the kernels; returns an (n_cycles, 3) array."""
    # Random loading gives about one cycle per three samples; grow if more.
    state = _CounterState(1, h, closed, out_capacity=x.size // 2 + 64, compiled=True)
    state.push(x.reshape(-1, 1))
    state.finish_into_self()
    cycles = state.out
    # Shrink in place (no copy): nothing else refers to this private buffer.
    cycles.resize((state.n_out, 3), refcheck=False)
    return cycles

