"""The simulation thread's work: feed samples, publish outputs, save the state.

``OutputTick`` runs in the node's simulation thread (under the node's live lock): it reads
each queued JointState off the wire (``ros_node.inputs``), feeds it to the
``LiveSimulation``, logs the first event of each kind, publishes the outputs of the newest
state at most ``publish_rate`` times a second with the stamp of the sample that state
belongs to, and saves the state file every ``save_period``. It keeps a copy of what
/diagnostics reports (``view``), so the executor never waits for the model.
"""

import collections
import time

import numpy as np

from ros_node import messages as rm
from ros_node.inputs import parse_joint_state, stamp_of
from ros_node.outputs import cloud, header, scene_markers
from ros_node.persistence import save_state, state_text

__all__ = ["OutputTick"]

_ACTIONS = {"clock_jump": "cable restarted from its installed state, damage kept",
            "gap": "cable restarted from its installed state, damage kept",
            "position_jump": "cable restarted from its installed state, damage kept",
            "solver_failure": "cable restarted from its installed state, damage kept",
            "model_guard": "state not counted, cable restarted, damage kept"}
#: Latencies kept for the percentiles in /diagnostics.
LATENCY_WINDOW = 2000


class OutputTick:
    """Feeding, publishing and saving for one node (see the module docstring)."""

    def __init__(self, node):
        self.node, self.live, self.cfg = node, node.live, node.cfg
        self.busy = False
        self.period = 0.01                       # sample period estimate, s
        self._next_publish = 0.0
        self._next_save = time.monotonic() + self.cfg.save_period
        self._published_t = None
        self._scale_peak = 0.0
        self._seen = set()
        self._latency = collections.deque(maxlen=LATENCY_WINDOW)
        self._pending_latency = collections.deque()
        self.view = self._view()

    # --- input ------------------------------------------------------------------------------
    def feed(self, data, recv_ns, mono_ns):
        """Read and feed one serialized JointState; log the first event of each kind."""
        live = self.live
        h = live.health
        before_rej, before_res = dict(h.rejected), dict(h.restarts)
        js = parse_joint_state(data)
        recv = recv_ns * 1e-9
        if js.stamped:  # the outputs carry this stamp, copied
            stamp, tag = js.sec + js.nanosec * 1e-9, (js.sec, js.nanosec, mono_ns)
        else:  # no stamp to copy: the time the stamp rule gives it
            stamp = None
            tag = (*stamp_of(round(live.clock.peek_raw_time(None, recv) * 1e9)), mono_ns)
        live.feed(stamp, js.names, js.positions, recv, tag)
        self._pending_latency.append(mono_ns)
        if live.clock.period:
            self.period = live.clock.period
        new = h.ignored_joints - self._seen
        if new:
            self._seen |= new
            self.node.get_logger().warning(
                f"joint_states: ignoring joint(s) the scene does not model: "
                f"{', '.join(sorted(new))} (map names with the joint_names parameter)")
        for counters, before, prefix in ((h.rejected, before_rej, "rejected"),
                                         (h.restarts, before_res, "restart")):
            for kind, n in counters.items():
                key = (prefix, kind)
                if n > before[kind] and key not in self._seen:
                    self._seen.add(key)
                    action = _ACTIONS.get(kind, "sample ignored") if prefix == "restart" \
                        else "sample ignored"
                    self.node.get_logger().warning(
                        f"joint_states: {kind}: {h.last_error} ({action}; further "
                        f"'{kind}' events are counted in /diagnostics)")

    # --- outputs ----------------------------------------------------------------------------
    def publish_if_due(self):
        """Publish the newest state if it is new and the publish period has passed."""
        now = time.monotonic()
        if now < self._next_publish or self.live.latest is None:
            self.view = self._view(self.view["report"])
            return None
        self._next_publish = now + 1.0 / self.cfg.publish_rate
        return self.publish()

    def messages(self):
        """The messages of one tick from the newest state: ``{key: message}``."""
        live, cfg = self.live, self.cfg
        latest = live.latest
        snap = live.snapshot()
        rep = live.report()
        sec, nanosec, _ = latest["tag"]
        hdr = header(sec, nanosec, cfg.frame_id)
        names, m = live.point_names, rep["method"]
        strain = latest["strain"]
        peak = max(float(np.max(np.abs(strain), initial=0.0)),
                   float(np.max(np.abs(snap["shape_strain"]), initial=0.0)))
        self._scale_peak = max(self._scale_peak, peak)
        scale = cfg.strain_scale or self._scale_peak or 1e-6
        crit = names.index(rep["critical_point"])
        f32, f64 = np.float32, np.float64
        self.view = self._view(rep)
        return {
            "strain": rm.point_array(strain, names),
            "stress": rm.point_array(latest["stress"], names),
            "damage_rate": rm.point_array(rep["damage_rate"][m], names),
            "damage": rm.point_array(rep["damage"][m], names),
            "markers": scene_markers(hdr, snap, strain, scale, snap["thickness"], crit),
            "cloud": cloud(hdr, snap["shape"], [("strain", snap["shape_strain"], f32),
                                                ("stress", snap["shape_stress"], f32)]),
            "points": cloud(hdr, snap["poi_xyz"], [
                ("strain", strain, f32), ("stress", latest["stress"], f32),
                ("damage", rep["damage"][m], f64), ("damage_rate", rep["damage_rate"][m], f64)]),
        }

    def publish(self):
        """Publish (and record, under one log time) the messages of the newest state."""
        msgs = self.messages()
        now = self.node._now_ns()
        for key, msg in msgs.items():
            self.node.publish(key, msg, now)
        done = time.monotonic_ns()
        tag_mono = self.live.latest["tag"][2]
        while self._pending_latency and self._pending_latency[0] <= tag_mono:
            self._latency.append((done - self._pending_latency.popleft()) * 1e-9)
        return msgs

    # --- state ------------------------------------------------------------------------------
    def save_if_due(self):
        """Save the state file every ``save_period``."""
        if self.cfg.state_file and time.monotonic() >= self._next_save:
            self.save()

    def save(self):
        """Save the state file now (and record the state); returns its path."""
        text = state_text(self.live, self.live.scene.path)
        save_state(self.cfg.state_file, text)
        self.node.publish("state", rm_string(text))
        self._next_save = time.monotonic() + self.cfg.save_period
        return self.cfg.state_file

    # --- diagnostics ------------------------------------------------------------------------
    def _view(self, report=None):
        live = self.live
        h = live.health
        return {"report": report,
                "rejected": dict(h.rejected), "restarts": dict(h.restarts),
                "last_error": h.last_error, "accepted": h.accepted, "decimated": h.decimated,
                "lost": h.lost, "steps": h.steps, "rtf": live.realtime_factor(),
                "lag_s": live.lag(),
                "latency": sorted(self._latency) if hasattr(self, "_latency") else []}

    def counters(self, view, transport, backlog):
        """``(counters, extra)`` for the solver status: counts, then speed and latency."""
        counters = {f"restarts_{k}": n for k, n in view["restarts"].items()}
        counters.update({f"rejected_{k}": n for k, n in view["rejected"].items()})
        counters["lost_samples"] = view["lost"]
        counters["dropped_samples"] = transport["dropped_samples"]
        counters["callback_errors"] = transport["callback_errors"]
        lat = view["latency"]

        def pct(p):
            return float(lat[min(len(lat) - 1, int(p * len(lat)))]) if lat else float("nan")
        extra = {"realtime_factor": float(view["rtf"]), "steps": view["steps"],
                 "received_samples": transport["received_samples"],
                 "accepted_samples": view["accepted"],
                 "decimated_samples": view["decimated"],
                 "middleware_lost_samples": transport["middleware_lost_samples"],
                 "backlog_samples": backlog, "lag_s": float(view["lag_s"]),
                 "latency_p50_s": pct(0.5), "latency_p95_s": pct(0.95)}
        return counters, extra


def rm_string(text):
    """A ``std_msgs/String``."""
    from std_msgs.msg import String

    return String(data=text)
