"""Every message of a bag on the timelines: ``sim_time`` from the input clock, ``log_time``
from the recorder, as :mod:`viz.from_bag`'s docstring (Time) says.
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np
import rerun as rr

from viz.bag_messages import NS, Markers, When
from viz.from_bag import BagContent, topic_prefix
from viz.timeline import LOG_TIMELINE, TIMELINE

__all__ = ["Clock", "set_time", "tick_arrays", "tick_key"]


def tick_key(when: When) -> tuple[str, int]:
    """What pairs a tick's messages: the topics' namespace and the log time."""
    return topic_prefix(when.topic), when.log_ns


class Clock:
    """Every message's place on ``sim_time`` (:mod:`viz.from_bag`, Time), in ns of the input clock."""

    def __init__(self, content: BagContent) -> None:
        # joint samples: (log time, input stamp), by log time
        inputs = sorted((w.log_ns, w.stamp_ns or w.log_ns) for w, _, _ in content.joint_states)
        self.input_log = [a for a, _ in inputs]
        self.input_stamp = [b for _, b in inputs]
        # output ticks: markers, kept while their stamps advance
        self.kept: list[Markers] = []
        self.dropped = 0
        last = None
        for m in sorted(content.markers, key=lambda m: m.when.log_ns):
            stamp = m.when.stamp_ns or self.input_at(m.when.log_ns)
            if last is not None and stamp <= last:
                self.dropped += 1
                continue
            last = stamp
            self.kept.append(m)
        self.tick_stamp = {tick_key(m.when): m.when.stamp_ns or self.input_at(m.when.log_ns)
                           for m in self.kept}
        self.tick_log = [m.when.log_ns for m in self.kept]
        self.tick_stamps = [self.tick_stamp[tick_key(m.when)] for m in self.kept]
        marker_logs = {tick_key(m.when) for m in content.markers}
        self.marker_logs = marker_logs
        if self.input_stamp:
            self.origin = min(self.input_stamp)
        elif self.tick_stamps:
            self.origin = min(self.tick_stamps)
        else:
            whens = list(content.whens())
            self.origin = min((w.log_ns for w in whens), default=0)

    def input_at(self, log_ns: int) -> int:
        """The stamp of the newest joint sample logged at or before ``log_ns`` (the first one before any)."""
        if not self.input_stamp:
            return log_ns
        i = bisect_right(self.input_log, log_ns) - 1
        return self.input_stamp[max(i, 0)]

    def tick_at(self, log_ns: int) -> int:
        """The stamp of the kept output tick logged last at or before ``log_ns`` (the origin before any)."""
        i = bisect_right(self.tick_log, log_ns) - 1
        return self.tick_stamps[i] if i >= 0 else self.origin

    def output(self, when: When) -> int | None:
        """The stamp of an output array: its tick's; None if that tick was dropped as stale."""
        key = tick_key(when)
        if key in self.tick_stamp:
            return self.tick_stamp[key]
        if key in self.marker_logs:
            return None  # its tick was a stale repeat
        return self.input_at(when.log_ns)

    def seconds(self, stamp_ns: int) -> float:
        """A stamp on ``sim_time``: seconds from the origin."""
        return (stamp_ns - self.origin) / NS


def set_time(rec: rr.RecordingStream, seconds: float, log_ns: int) -> None:
    """Set both timelines for what is logged next."""
    rec.set_time(TIMELINE, duration=seconds)
    rec.set_time(LOG_TIMELINE, timestamp=np.datetime64(int(log_ns), "ns"))


def tick_arrays(content: BagContent, clock: Clock) -> dict[str, dict[int, dict[str, float]]]:
    """``stream -> tick stamp -> {point: value}`` for the arrays that pair with a kept tick."""
    out: dict[str, dict[int, dict[str, float]]] = {}
    for stream, samples in content.arrays.items():
        by_tick: dict[int, dict[str, float]] = {}
        for when, names, values in samples:
            if tick_key(when) in clock.tick_stamp:
                by_tick[clock.tick_stamp[tick_key(when)]] = dict(zip(names, values, strict=True))
        out[stream] = by_tick
    return out
