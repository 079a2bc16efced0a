"""The progress reporter: its line, its time left, terminals and logs."""

import io

from cable_sim.io.progress import Progress, clock


class Tty(io.StringIO):
    def isatty(self):
        return True


def test_line_counts_and_time_left_by_arithmetic():
    """Reference: arithmetic. 2 of 8 runs done at the first report, 5 done 30 s later:
    10 s a run, 3 left -> ~0:30; the bar is 5/8 full."""
    buf = Tty()
    p = Progress(8, "runs", "batch", stream=buf, width=8)
    p.update(2, note="1 failed")
    t_first = p._done0[1]
    assert "left" not in p.line(now=t_first)   # no rate measured yet
    p.done = 5
    line = p.line(now=t_first + 30.0)
    assert line.startswith("batch [#####---] 5/8 runs (62 %)")
    assert line.endswith("~0:30 left, 1 failed")
    assert buf.getvalue().startswith("\r")


def test_plain_lines_when_not_a_terminal():
    """A log gets newline-terminated lines, no carriage returns, at most every log_every s."""
    buf = io.StringIO()
    p = Progress(10.0, "s simulated", "run", stream=buf, log_every=3600.0)
    for k in range(1, 11):
        p.update(float(k))
    p.close()
    text = buf.getvalue()
    assert "\r" not in text
    assert text.count("\n") == 2        # the first report and the final line
    assert "10/10 s simulated (100 %)" in text.splitlines()[-1]


def test_disabled_says_nothing_and_clock_formats():
    buf = io.StringIO()
    p = Progress(5, "runs", enabled=False, stream=buf)
    p.update(3)
    p.close()
    assert buf.getvalue() == ""
    assert clock(59.6) == "1:00" and clock(3725) == "1:02:05"
