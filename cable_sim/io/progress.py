"""One progress reporter for every long command (runs, companions, studies, batches, fits).

On a terminal it redraws one stderr line in place; when stderr is a file or a pipe it
prints a plain line at most every ``log_every`` seconds (no carriage returns in logs).
The time left is only shown once the rate is measurable (some progress and a second of
work), so the first estimate is not a guess from start-up costs.
"""

import sys
import time


def clock(seconds):
    """``m:ss`` or ``h:mm:ss``."""
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"
    return f"{s // 60}:{s % 60:02d}"


class Progress:
    """``label [#####-----] 3/8 runs, 0:42 elapsed, ~1:10 left`` on stderr.

    Parameters
    ----------
    total : float
        The amount of work (simulated seconds, runs, simulations).
    unit : str
        What ``total`` counts, for the line ("s simulated", "runs").
    label : str
        What is running.
    enabled : bool
        False: say nothing (``--quiet``, ``--json``).
    """

    def __init__(self, total, unit="", label="", enabled=True, stream=None, width=20,
                 redraw_every=0.5, log_every=10.0):
        self.total, self.unit, self.label = float(total), unit, label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled and self.total > 0
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.width = width
        self.every = redraw_every if self.tty else log_every
        self.t0 = time.perf_counter()
        self._last, self._len, self._done0 = -1e9, 0, None
        self.done, self.note = 0.0, ""

    def line(self, now=None):
        """The text of the report."""
        now = time.perf_counter() if now is None else now
        elapsed = now - self.t0
        frac = min(max(self.done / self.total, 0.0), 1.0)
        fill = int(round(self.width * frac))
        amount = (f"{self.done:g}/{self.total:g}" if self.done == int(self.done)
                  and self.total == int(self.total) else f"{self.done:.3g}/{self.total:.3g}")
        text = (f"{self.label + ' ' if self.label else ''}[{'#' * fill}{'-' * (self.width - fill)}]"
                f" {amount} {self.unit} ({100 * frac:.0f} %), {clock(elapsed)} elapsed")
        start, t_start = self._done0 if self._done0 is not None else (0.0, self.t0)
        if self.done > start and now - t_start >= 1.0 and frac < 1.0:
            rate = (self.done - start) / (now - t_start)
            text += f", ~{clock((self.total - self.done) / rate)} left"
        return text + (f", {self.note}" if self.note else "")

    def update(self, done, note=None):
        """Report ``done`` (in units of ``total``), redrawn at most every ``redraw_every`` s."""
        self.done = float(done)
        if note is not None:
            self.note = note
        if self._done0 is None:
            # the rate is measured from the first report on: start-up is not progress
            self._done0 = (self.done, time.perf_counter())
        now = time.perf_counter()
        if self.enabled and now - self._last >= self.every:
            self._last = now
            self._write(self.line(now))

    def _write(self, text):
        if self.tty:
            self.stream.write("\r" + text.ljust(self._len))
            self._len = len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self, note=None):
        """The final line (done), then a newline on a terminal."""
        if not self.enabled:
            return
        if note is not None:
            self.note = note
        self._write(self.line())
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
