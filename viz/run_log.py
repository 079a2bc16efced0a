"""An offline run's output folder (:mod:`viz.from_run`) logged to Rerun.

What is drawn (all on ``sim_time``, a duration in seconds; each stream one
``_log_<stream>()``):

- ``/world/cable``: the cable as a tube of capsules, one per centre-line segment, at the
  radius of a circle of the section's area, ``sqrt(width height / pi)`` (a version-1 file
  states no section: 1.5 % of the scene's size, said in the summary), each coloured by
  the chosen field (``damage`` by default when the file has it, else ``stress``, the
  counted quantity) on the fixed scale of :mod:`viz.colormap`;
- ``/world/critical/{ring,pointer,label}``: a magenta ring round the tube and a pointer at
  the critical point, named; ``/world/labels``: the chosen points' names, each only if it
  keeps clear of the labels already placed (:data:`viz.run_cable.LABEL_GAP` of the scene's
  size, at every frame);
- ``/world/poi``: every point of interest on the tube's surface (names on hover);
- ``/world/robot/<link>``: link poses and shapes (:mod:`viz.robot`); a version-1 file's
  link segments as capsules in the world frame;
- ``/legend``: the colour scale (:mod:`viz.legend`);
- ``/plots/<quantity>/<point>``, ``/plots/damage/<point>``, ``/plots/tip/{x,y,z}``,
  ``/plots/reaction_force/<joint>``, ``/plots/reaction_torque/<joint>`` in display units
  (:mod:`viz.plots`);
- ``/log`` events, ``/summary`` the run's summary and the colour scale (static).

The cable, its points and the legend are :mod:`viz.run_cable`'s; the robot, the events, the
plots and the summary are here.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import rerun as rr

from viz.blueprint import PlotSpec
from viz.colormap import ColorScale
from viz.from_run import QUANTITY_LABELS, RunFolder
from viz.geometry import tube_capsules
from viz.plots import Series, log_group
from viz.robot import ROBOT_ALPHA, ROBOT_COLOR, RobotNotes, log_shape, skeleton_radius
from viz.run_cable import log_cable_view
from viz.timeline import entity_path, send_rows
from viz.world import log_static_scene, scene_bounds, scene_extent

__all__ = ["event_level", "log_run"]


def log_run(
    rec: rr.RecordingStream,
    run: RunFolder,
    color_by: str | None = None,
    labels: Sequence[str] = (),
) -> dict[str, Any]:
    """Log everything an output folder holds.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording to log to.
    run : RunFolder
        The folder's content (:func:`viz.from_run.read_run_folder`).
    color_by : str, optional
        The field that colours the cable (:data:`viz.run_cable.FIELDS`); by default ``damage``
        when the frames have it, else ``stress``.
    labels : sequence of str, optional
        Points of interest to name in the 3-D view besides the critical point.

    Returns
    -------
    dict
        ``main`` and ``more`` (lists of :class:`~viz.blueprint.PlotSpec`), ``plot_groups``
        (list of str), ``frames`` (int), ``time_range`` (two floats or None), ``quantity``
        (str or None), ``scale`` (:class:`~viz.colormap.ColorScale` or None), ``bounds``
        (the cable's corners over the run, which the camera frames, or None) and ``notes`` (list of str).

    Raises
    ------
    ValueError
        If ``color_by`` names a field the frames do not hold, or a label an unknown point.
    """
    frames = run.frames or {}
    critical = run.critical_point
    bounds = scene_bounds(*(frames[k] for k in ("cable", "links") if k in frames))
    extent = scene_extent(bounds)
    notes: list[str] = []
    log_static_scene(rec, extent)
    scale = None
    times: list[np.ndarray] = []
    if frames:
        t = frames["t"]
        times.append(t)
        scale, radius = log_cable_view(rec, run, extent, color_by, labels, notes)
        if "link_names" in frames and frames["link_names"].size:
            _log_robot(rec, t, frames, radius, notes)
        if "events_t" in frames:
            _log_events(rec, frames["events_t"], frames["events_text"])
    main, more, groups = _log_plots(rec, run, critical, times)
    _log_summary(rec, run, scale, notes)
    span = [float(min(a.min() for a in times)), float(max(a.max() for a in times))] if any(
        a.size for a in times
    ) else None
    return {
        "main": main,
        "more": more,
        "plot_groups": groups,
        "frames": int(frames["t"].size) if frames else 0,
        "time_range": span,
        "quantity": run.quantity,
        "scale": scale,
        "bounds": scene_bounds(frames["cable"]) if frames else None,
        "notes": notes,
    }


def _log_robot(rec: rr.RecordingStream, t: np.ndarray, frames: Mapping[str, np.ndarray], cable_radius: float,
               notes: list[str]) -> None:
    """The robot: link poses and shapes (version 2), or the links' segments as capsules (version 1)."""
    names = [str(n) for n in frames["link_names"]]
    links = np.asarray(frames["links"], dtype=float)
    radius = skeleton_radius(np.linalg.norm(links[0, :, 1] - links[0, :, 0], axis=-1), cable_radius)
    if "link_poses" not in frames or "visual_kind" not in frames:
        _log_robot_segments(rec, t, names, links, radius)
        return
    poses = np.asarray(frames["link_poses"], dtype=float)
    for i, name in enumerate(names):
        entity = entity_path("world", "robot", name)
        R, p = poses[:, i, :3, :3], poses[:, i, :3, 3]
        send_rows(rec, entity, t, 48, lambda a, b, R=R, p=p: rr.Transform3D.columns(translation=p[a:b], mat3x3=R[a:b]))
    # each link's skeleton end in its own frame, for meshes that cannot be drawn
    R0, p0 = poses[0, :, :3, :3], poses[0, :, :3, 3]
    ends = np.einsum("lji,lj->li", R0, links[0, :, 1] - p0)
    robot_notes = RobotNotes()
    count: dict[int, int] = {}
    for v, link in enumerate(np.asarray(frames["visual_link"], int)):
        shape = count.get(link, 0)
        count[link] = shape + 1
        entity = entity_path("world", "robot", names[link], f"shape_{shape}")
        log_shape(rec, entity, str(frames["visual_kind"][v]), frames["visual_size"][v],
                  origin=frames["visual_origin"][v], mesh=str(frames["visual_mesh"][v]),
                  color=frames["visual_color"][v], radius=radius, fallback_end=ends[link], notes=robot_notes)
    notes.extend(robot_notes.lines())


def _log_robot_segments(rec: rr.RecordingStream, t: np.ndarray, names: list[str], links: np.ndarray,
                        radius: float) -> None:
    for j, name in enumerate(names):
        entity = entity_path("world", "robot", name)
        start, quats, lengths = tube_capsules(links[:, j])
        send_rows(rec, entity, t, 36, lambda a, b, s=start, q=quats, n=lengths: rr.Capsules3D.columns(
            translations=s[a:b, 0], quaternions=q[a:b, 0], lengths=n[a:b, 0]))
        rec.log(entity, rr.Capsules3D.from_fields(radii=[radius], colors=[(*ROBOT_COLOR, ROBOT_ALPHA)],
                                                  fill_mode="solid"), static=True, strict=True)


_LEVEL_PREFIX = re.compile(r"^\s*\[?(critical|error|warn(?:ing)?|info|debug)\]?\s*[:\]-]", re.IGNORECASE)
_ERROR_WORDS = re.compile(r"\b(error|fail(?:ed|ure|s)?|diverg\w*)\b", re.IGNORECASE)


def event_level(text: str) -> str:
    """TextLog level of an event text.

    An explicit leading tag (``ERROR:``, ``warning:``, ``[info]`` ...) wins;
    otherwise words like "failed" or "diverged" make it ``ERROR``; anything else
    is ``WARN``, since the run writes events for warnings and solver incidents.
    """
    match = _LEVEL_PREFIX.match(text)
    if match:
        tag = match.group(1).upper()
        return "WARN" if tag.startswith("WARN") else tag
    return "ERROR" if _ERROR_WORDS.search(text) else "WARN"


def _log_events(rec: rr.RecordingStream, t: np.ndarray, texts: np.ndarray) -> None:
    """Warnings and solver events as a text log."""
    if t.size == 0:
        return
    texts = [str(s) for s in texts]
    levels = [event_level(s) for s in texts]
    send_rows(rec, "/log", t, 100, lambda a, b: rr.TextLog.columns(text=texts[a:b], level=levels[a:b]))


def _history_series(history: Mapping[str, np.ndarray], quantity: str | None, method: str) -> dict[str, Series]:
    """``history.csv`` columns as plot groups: by quantity, ``damage`` and ``tip``."""
    t = history["t"]
    by_quantity: dict[str, dict[str, np.ndarray]] = {}
    tip = {}
    for name, values in history.items():
        if name.startswith("tip_") and ":" not in name:
            tip[name[4:]] = values
        elif ":" in name:
            q, point = name.split(":", 1)
            by_quantity.setdefault(q, {})[point] = values
    out = {}
    for q, series in by_quantity.items():
        if q == "damage":
            out[q] = Series(q, f"Accumulated damage (Miner sum, {method})", "1", t, series)
        else:
            words, unit = QUANTITY_LABELS.get(q, (q, "Pa"))
            counted = " (counted)" if q == quantity else ""
            out[q] = Series(q, f"{words[0].upper()}{words[1:]}{counted}", unit, t, series)
    if tip:
        out["tip"] = Series("tip", "Cable tip position", "m", t, tip)
    return out


def _log_plots(rec: rr.RecordingStream, run: RunFolder, critical: str | None,
               times: list[np.ndarray]) -> tuple[list[PlotSpec], list[PlotSpec], list[str]]:
    """The history's and the reactions' plots: the two main ones, the rest, and the group names."""
    frames = run.frames or {}
    method = run.damage_method or "first method"
    series: dict[str, Series] = {}
    quantity = run.quantity
    if run.history is not None and run.history["t"].size:
        times.append(run.history["t"])
        series.update(_history_series(run.history, quantity, method))
        if quantity is None:
            quantity = next((q for q in series if q not in ("damage", "tip")), None)
    if "reaction_names" in frames and frames["reaction_names"].size:
        t = frames["t"]
        names = [str(n) for n in frames["reaction_names"]]
        force = np.linalg.norm(frames["reaction_force"], axis=-1)
        torque = np.linalg.norm(frames["reaction_torque"], axis=-1)
        series["reaction_force"] = Series("reaction_force", "Attachment reaction force |F|", "N", t,
                                          {n: force[:, j] for j, n in enumerate(names)})
        series["reaction_torque"] = Series("reaction_torque", "Attachment reaction torque |M|", "N m", t,
                                           {n: torque[:, j] for j, n in enumerate(names)})
    shown = {critical} if critical else None
    main, more = [], []
    for group in (quantity, "damage"):
        if group in series:
            points = series[group].values
            main.append(log_group(rec, series.pop(group), shown if critical in points else None, critical))
    for group in ("reaction_force", "reaction_torque", "tip", *sorted(series)):
        if group in series:
            more.append(log_group(rec, series.pop(group)))
    return main, more, [spec.origin.split("/")[-1] for spec in main + more]


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _log_summary(rec: rr.RecordingStream, run: RunFolder, scale: ColorScale | None, notes: list[str]) -> None:
    """``summary.json`` as a Markdown document, with the cable's colour scale and the notes."""
    summary = run.summary
    lines = [f"# Run `{run.name}`", "", f"Folder: `{run.path}`  "]
    if "scene" in summary:
        lines.append(f"Scene: `{summary['scene']}`  ")
    description = run.scene_description
    if description:
        lines.append(f"{description}  ")
    critical = run.critical_point
    if critical:
        lines.append(f"Critical point (shortest life): **{critical}**  ")
    if scale is not None:
        lines += ["", "## Cable colour", "", f"{scale.label} ({scale.unit}): {scale.description}."]
    if notes:
        lines += ["", "## Notes", ""] + [f"- {note}" for note in notes]
    points = summary.get("points")
    if isinstance(points, list) and points:
        cols = ["name", "element", "xi", "y", "z", "max", "min"]
        lines += ["", "## Points of interest", "", "| " + " | ".join(cols) + " |"]
        lines.append("|" + " --- |" * len(cols))
        for p in points:
            if isinstance(p, dict):
                lines.append("| " + " | ".join(_fmt(p.get(c, "")) for c in cols) + " |")
    life = summary.get("life_repeats")
    if isinstance(life, dict) and life:
        methods = list(dict.fromkeys(m for v in life.values() if isinstance(v, dict) for m in v))
        lines += ["", "## Life in repeats", "", "| point | " + " | ".join(methods) + " |"]
        lines.append("|" + " --- |" * (len(methods) + 1))
        for point, by_method in life.items():
            row = [_fmt(by_method.get(m, "")) for m in methods] if isinstance(by_method, dict) else []
            lines.append(f"| {point} | " + " | ".join(row) + " |")
    rest = {k: v for k, v in summary.items() if k not in ("scene", "critical_point", "points", "life_repeats")}
    if rest:
        lines += ["", "## Other fields", "", "```json", json.dumps(rest, indent=2, default=str), "```"]
    rec.log("/summary", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True, strict=True)

