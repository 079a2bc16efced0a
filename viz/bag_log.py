"""A bag's content (:mod:`viz.from_bag`) logged to Rerun.

:func:`log_bag` puts every message on the timelines (:mod:`viz.bag_clock`) and logs the
cable (:mod:`viz.bag_cable`), the robot's markers, the plots of the arrays and joints, the
diagnostics and the summary.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import rerun as rr

from viz.bag_cable import log_cable_view
from viz.bag_clock import Clock, set_time, tick_arrays, tick_key
from viz.bag_messages import CUBE, CYLINDER, LINE_LIST, MESH_RESOURCE, SPHERE
from viz.blueprint import PlotSpec
from viz.colormap import ColorScale
from viz.from_bag import ARRAY_STREAMS, ARRAY_WORDS, BagContent
from viz.geometry import tube_capsules
from viz.plots import Series, log_group
from viz.robot import RobotNotes, log_shape, skeleton_radius
from viz.timeline import entity_path, send_rows
from viz.world import log_static_scene, scene_bounds, scene_extent

__all__ = ["FIELDS", "log_bag"]

#: Fields the cable can be coloured by (``markers``: the node's own colours).
FIELDS = ("damage", "damage_rate", "stress", "strain", "markers")
_FATIGUE_STATUS = "cable_sim: fatigue"


def log_bag(
    rec: rr.RecordingStream,
    content: BagContent,
    color_by: str | None = None,
    labels: Sequence[str] = (),
) -> dict[str, Any]:
    """Log what :func:`viz.from_bag.read_bag` collected.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording to log to.
    content : BagContent
        The bag's messages.
    color_by : str, optional
        The field that colours the cable (:data:`FIELDS`); default ``damage`` when the bag
        has ``cable/damage``, else ``strain``.
    labels : sequence of str, optional
        Points of interest to name besides the critical point.

    Returns
    -------
    dict
        ``main``, ``more`` (lists of PlotSpec), ``plot_groups``, ``frames`` (output ticks
        kept), ``time_range`` (two floats or None), ``scale`` (ColorScale or None),
        ``bounds``, ``notes`` (list of str) and ``dropped`` (stale ticks).

    Raises
    ------
    ValueError
        If ``color_by`` is not one of :data:`FIELDS`.
    """
    if color_by is not None and color_by not in FIELDS:
        raise ValueError(f"the cable's colour must be one of {', '.join(FIELDS)}, got {color_by!r}")
    clock = Clock(content)
    notes: list[str] = []
    geometry = [m.cable[0] for m in clock.kept if m.cable] + [
        s.pose[:3, 3][None] for m in clock.kept for s in m.robot]
    bounds = scene_bounds(*geometry)
    extent = scene_extent(bounds)
    log_static_scene(rec, extent)
    arrays = tick_arrays(content, clock)
    critical = _critical_point(content, arrays)
    text = _critical_text(content, critical) if critical else ""
    scale = log_cable_view(rec, clock, arrays, color_by, critical, text, extent, labels, notes, _method(content))
    if not any(m.robot for m in clock.kept):
        notes.append("robot: the bag has no robot markers (namespace 'robot' on cable/markers); "
                     "drawn without the robot")
    else:
        _log_robot(rec, clock, extent, notes)
    main, more, groups, times = _log_plots(rec, content, clock, critical)
    if content.diagnostics:
        _log_diagnostics(rec, content.diagnostics, clock)
    if content.frames_seen:
        notes.append(f"markers: frame id(s) {', '.join(sorted(content.frames_seen))} drawn as 'world' "
                     "(viz has no transform tree; the node publishes in world)")
    if clock.dropped:
        notes.append(f"time: {clock.dropped} output tick(s) whose stamp did not advance (the node repeating "
                     "its last state) were dropped")
    unpaired = [s for s in ARRAY_STREAMS if any(
        clock.output(w) is not None and tick_key(w) not in clock.marker_logs
        for w, _, _ in content.arrays.get(s, []))]
    if unpaired:
        notes.append(f"time: {', '.join('cable/' + s for s in unpaired)} without markers of the same tick: "
                     "placed at the newest joint sample logged by then (the node's lag remains)")
    _log_summary(rec, content, clock, scale, critical, notes)
    seconds = [clock.seconds(clock.tick_stamps[i]) for i in range(len(clock.kept))] + times
    return {
        "main": main,
        "more": more,
        "plot_groups": groups,
        "frames": len(clock.kept),
        "time_range": [min(seconds), max(seconds)] if seconds else None,
        "scale": scale,
        "color_by": "markers" if scale is None and any(m.cable for m in clock.kept) else None,
        "bounds": scene_bounds(*[m.cable[0] for m in clock.kept if m.cable]),
        "notes": notes,
        "dropped": clock.dropped,
    }


def _critical_text(content: BagContent, critical: str) -> str:
    """The critical point's label, with the node's last predicted life when it gave one."""
    for _, _, _, name, values in reversed(content.diagnostics):
        if name == _FATIGUE_STATUS and values.get("critical_point") == critical:
            try:
                hours = float(values.get("predicted_life_h", "nan"))
            except ValueError:
                break
            if np.isfinite(hours):
                return f"{critical}: critical point, predicted life {hours:.3g} h ({values.get('method', '')})"
            break
    return f"{critical}: critical point"


def _method(content: BagContent) -> str:
    """The damage's mean-stress method: the last ``cable_sim: fatigue`` status's ``method``."""
    for _, _, _, name, values in reversed(content.diagnostics):
        if name == _FATIGUE_STATUS and values.get("method"):
            return values["method"]
    return "first method"


def _critical_point(content: BagContent, arrays: dict) -> str | None:
    """The last ``cable_sim: fatigue`` status's ``critical_point``, else the largest damage at the end."""
    for _, _, _, name, values in reversed(content.diagnostics):
        if name == _FATIGUE_STATUS and values.get("critical_point"):
            return values["critical_point"]
    damage = arrays.get("damage", {})
    if damage:
        last = damage[max(damage)]
        return max(last, key=last.get) if last else None
    return None


def _log_robot(rec: rr.RecordingStream, clock: Clock, extent: float, notes: list[str]) -> None:
    """Each robot marker: its pose on the timeline, its shape whenever it changes."""
    last: dict[str, tuple] = {}
    robot_notes = RobotNotes()
    reported: set[str] = set()
    lengths = [np.linalg.norm(np.diff(s.points, axis=0), axis=-1).max(initial=0.0)
               for m in clock.kept for s in m.robot if s.points is not None and len(s.points) > 1]
    radius = skeleton_radius(np.array(lengths), 0.005 * extent)
    kinds = {MESH_RESOURCE: "mesh", CUBE: "box", CYLINDER: "cylinder", SPHERE: "sphere"}
    for m in clock.kept:
        if not m.robot:
            continue
        set_time(rec, clock.seconds(clock.tick_stamp[tick_key(m.when)]), m.when.log_ns)
        for shape in m.robot:
            entity = entity_path("world", "robot", *shape.key.split("/"))
            rec.log(entity, rr.Transform3D(translation=shape.pose[:3, 3], mat3x3=shape.pose[:3, :3]), strict=True)
            signature = (shape.type, tuple(shape.scale), tuple(shape.color), shape.mesh,
                         None if shape.points is None else shape.points.tobytes())
            if last.get(shape.key) == signature:
                continue
            last[shape.key] = signature
            geometry = entity_path("world", "robot", *shape.key.split("/"), "shape")
            if shape.type in kinds:
                size = {
                    MESH_RESOURCE: shape.scale,
                    CUBE: shape.scale,
                    CYLINDER: np.array([shape.scale[0] / 2, shape.scale[2], 0.0]),
                    SPHERE: np.array([shape.scale[0] / 2, 0.0, 0.0]),
                }[shape.type]
                notes_for = robot_notes if shape.key not in reported else None
                reported.add(shape.key)
                log_shape(rec, geometry, kinds[shape.type], size, mesh=shape.mesh, color=shape.color,
                          notes=notes_for, static=False)
            elif shape.points is not None and len(shape.points) >= 2:
                p = shape.points
                segments = p[: len(p) // 2 * 2].reshape(-1, 2, 3) if shape.type == LINE_LIST else np.stack(
                    [p[:-1], p[1:]], axis=1)
                start, quats, seg_len = tube_capsules(segments)  # each segment a 2-point polyline
                r = shape.scale[0] / 2 if shape.scale[0] > 0 else radius
                rgba = np.rint(np.clip(shape.color, 0, 1) * 255).astype(np.uint8)
                rgba[3] = min(rgba[3], 110)
                rec.log(geometry, rr.Capsules3D(translations=start[:, 0], quaternions=quats[:, 0],
                                                lengths=seg_len[:, 0], radii=[r], colors=[rgba], fill_mode="solid"),
                        strict=True)
    rec.reset_time()
    notes.extend(robot_notes.lines())


def _series_of(samples: list[tuple[int, int, dict[str, float]]], label: str, unit: str,
               group: str, clock: Clock) -> Series:
    """A plot group from ``(stamp, log_ns, {name: value})`` samples (a name may be missing in some)."""
    names = list(dict.fromkeys(n for _, _, v in samples for n in v))
    times, logs, values = {}, {}, {}
    for name in names:
        rows = [(clock.seconds(s), log, v[name]) for s, log, v in samples if name in v]
        times[name] = np.array([r[0] for r in rows])
        logs[name] = np.array([r[1] for r in rows], dtype=np.int64)
        values[name] = np.array([r[2] for r in rows])
    t = np.concatenate(list(times.values())) if times else np.zeros(0)
    return Series(group, label, unit, t, values, times=times, log_ns=logs)


def _log_plots(rec: rr.RecordingStream, content: BagContent, clock: Clock,
               critical: str | None) -> tuple[list[PlotSpec], list[PlotSpec], list[str], list[float]]:
    series: dict[str, Series] = {}
    times: list[float] = []
    for stream in ARRAY_STREAMS:
        samples = []
        last = None
        for when, names, values in sorted(content.arrays.get(stream, []), key=lambda s: s[0].log_ns):
            stamp = clock.output(when)
            if stamp is None or (last is not None and stamp <= last):
                continue  # a stale repeat
            last = stamp
            samples.append((stamp, when.log_ns, dict(zip(names, values, strict=True))))
        if samples:
            words, unit_name = ARRAY_WORDS[stream]
            series[stream] = _series_of(samples, words.format(method=_method(content)), unit_name, stream, clock)
    if content.joint_states:
        samples = [(w.stamp_ns or w.log_ns, w.log_ns, dict(zip(n, p, strict=False)))
                   for w, n, p in sorted(content.joint_states, key=lambda s: s[0].log_ns)]
        series["joints"] = _series_of(samples, "Joint positions (measured)", "rad or m", "joints", clock)
    if content.trajectory:
        samples = []
        for w, names, points in content.trajectory:
            start = w.stamp_ns or clock.input_at(w.log_ns)
            for tfs, positions in points:
                samples.append((start + tfs, w.log_ns, dict(zip(names, positions, strict=False))))
        series["trajectory"] = _series_of(samples, "Commanded trajectory", "rad or m", "trajectory", clock)
    for s in series.values():
        times += [float(v.min()) for v in s.times.values() if v.size] + [float(v.max()) for v in s.times.values()
                                                                         if v.size]
    shown = {critical} if critical else None
    main, more = [], []
    for group in ("strain", "damage"):
        if group in series:
            has = critical in series[group].values
            main.append(log_group(rec, series.pop(group), shown if has else None, critical))
    for group in ("stress", "damage_rate", "joints", "trajectory"):
        if group in series:
            per_point = group in ARRAY_STREAMS and critical in series[group].values
            more.append(log_group(rec, series.pop(group), shown if per_point else None, critical))
    return main, more, [spec.origin.split("/")[-1] for spec in main + more], times


def _log_summary(rec: rr.RecordingStream, content: BagContent, clock: Clock, scale: ColorScale | None,
                 critical: str | None, notes: list[str]) -> None:
    """What was read, the clock, the colour scale and the notes, as a Markdown document."""
    lines = [f"# Bag `{content.name}`", "", f"Path: `{content.path}`", ""]
    if critical:
        lines += [f"Critical point (node's last fatigue status): **{critical}**", ""]
    lines += ["| topic | stream | messages |", "| --- | --- | --- |"]
    for topic, stream in sorted(content.topics.items()):
        lines.append(f"| `{topic}` | {stream} | {content.counts.get(topic, 0)} |")
    if content.skipped:
        lines += ["", "Not shown:", ""]
        lines += [f"- `{topic}`: {reason}" for topic, reason in sorted(content.skipped.items())]
    lines += ["", "`sim_time`: header stamps of the joint samples the outputs come from, seconds from the first "
              "joint sample; `log_time`: when the recorder logged each message. `/diagnostics` statuses sit at "
              "the output tick logged last before them."]
    if scale is not None:
        lines += ["", "## Cable colour", "", f"{scale.label} ({scale.unit}), each segment holding its nearest "
                  f"point's station: {scale.description}."]
    if notes:
        lines += ["", "## Notes", ""] + [f"- {note}" for note in notes]
    if content.scene:
        lines += ["", "## Scene the node ran", "", "```toml", content.scene, "```"]
    rec.log("/summary", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True, strict=True)


def _log_diagnostics(rec: rr.RecordingStream, entries: list[tuple], clock: Clock) -> None:
    """Each diagnostic status as a text-log entry, at the output tick it reports on."""
    texts = [e[2] for e in entries]
    levels = [e[1] for e in entries]
    t = np.array([clock.seconds(clock.tick_at(e[0].log_ns)) for e in entries])
    logs = np.array([e[0].log_ns for e in entries], dtype=np.int64)
    order = np.argsort(logs, kind="stable")
    texts, levels, t, logs = [texts[i] for i in order], [levels[i] for i in order], t[order], logs[order]
    send_rows(rec, "/log", t, 100, lambda a, b: rr.TextLog.columns(text=texts[a:b], level=levels[a:b]), log_ns=logs)
