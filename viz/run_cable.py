"""A run's cable in the 3-D view: the tube coloured by a field, the points of interest, the
critical point and the chosen labels, with the colour scale's legend.

What each entity holds is in :mod:`viz.run_log`'s docstring; the frames come from
:mod:`viz.from_run`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr

from viz.colormap import ColorScale
from viz.from_run import FRAMES_FILE, QUANTITY_LABELS, RunFolder
from viz.geometry import ring_points, tube_capsules, unit
from viz.legend import log_legend
from viz.timeline import send_rows
from viz.world import CRITICAL_COLOR, CRITICAL_LABEL_COLOR, LABEL_COLOR, POI_COLOR, POI_RADIUS, RING_RADIUS

__all__ = ["FIELDS", "LABEL_GAP", "log_cable_view"]

#: Fields the cable can be coloured by.
FIELDS = ("damage", "damage_rate", "stress", "strain")
NODE_COLOR = (110, 110, 120)
NODE_RADIUS = rr.Radius.ui_points(3.0)
#: Smallest distance between two labels' anchors, as a share of the scene's size.
LABEL_GAP = 0.06


@dataclass
class _Geometry:
    """What the cable's drawing needs besides the frames: sizes and the critical point."""

    radius: float
    extent: float
    keep: np.ndarray  # (k-1,) bool: segments drawn
    notes: list[str]


def log_cable_view(rec: rr.RecordingStream, run: RunFolder, extent: float, color_by: str | None,
                   labels: Sequence[str], notes: list[str]) -> tuple[ColorScale, float]:
    """Log the cable, its nodes and points, the critical point, the labels and the legend.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording to log to.
    run : RunFolder
        A folder with ``frames.npz``.
    extent : float
        The scene's size, m (:func:`viz.world.scene_extent`).
    color_by : str or None
        The field that colours the cable (:data:`FIELDS`); None: ``damage`` when the
        frames have it, else ``stress``.
    labels : sequence of str
        Points of interest to name besides the critical point.
    notes : list of str
        What could not be drawn as described is appended here.

    Returns
    -------
    tuple of (ColorScale, float)
        The cable's colour scale and the tube's radius, m.

    Raises
    ------
    ValueError
        If ``color_by`` names a field the frames do not hold, or a label an unknown point.
    """
    frames = run.frames
    t = frames["t"]
    critical = run.critical_point
    geo = _geometry(frames, extent, notes)
    field_name = _choose_field(frames, color_by, run.path / FRAMES_FILE)
    values = _field_values(frames, field_name)
    scale = ColorScale.for_values(field_name, *_field_words(run, field_name), values[:, geo.keep])
    _log_cable(rec, t, frames["cable"], values, scale, geo)
    if "nodes" in frames:
        _log_nodes(rec, t, frames["nodes"])
    names = [str(n) for n in frames.get("poi_names", [])]
    unknown = [name for name in labels if name not in names]
    if unknown:
        raise ValueError(f"--label names unknown point(s) {', '.join(unknown)} (points: {', '.join(names)})")
    if names:
        anchors = _poi_anchors(frames, geo)
        _log_poi(rec, t, names, anchors)
        crit_value = None
        if critical in names:
            j = names.index(critical)
            _log_critical(rec, t, frames, j, anchors, geo, _critical_text(run, critical))
            crit_value = _critical_value(frames, values, j)
        _log_labels(rec, t, names, anchors, critical, labels, geo, notes)
        log_legend(rec, scale, t, crit_value)
    else:
        log_legend(rec, scale)
    return scale, geo.radius

def _geometry(frames: Mapping[str, np.ndarray], extent: float, notes: list[str]) -> _Geometry:
    k = frames["cable"].shape[1]
    keep = ~frames["segment_gap"].astype(bool) if "segment_gap" in frames else np.ones(k - 1, bool)
    if "section_size" in frames:
        w, h = (float(v) for v in frames["section_size"])
        radius = float(np.sqrt(w * h / np.pi))
    else:
        radius = 0.015 * extent
        notes.append(f"cable: frames.npz states no section (version 1): drawn with radius {radius:.3g} m")
    return _Geometry(radius, extent, keep, notes)


def _choose_field(frames: Mapping[str, np.ndarray], color_by: str | None, file: Path) -> str:
    available = {"stress": "counted", "strain": "strain", "damage": "damage", "damage_rate": "damage_rate"}
    if color_by is None:
        return "damage" if "damage" in frames else "stress"
    if color_by not in available:
        raise ValueError(f"the cable's colour must be one of {', '.join(FIELDS)}, got {color_by!r}")
    if available[color_by] not in frames:
        have = [f for f, key in available.items() if key in frames] or ["none"]
        raise ValueError(f"{file} holds no {available[color_by]!r} per segment (fields: {', '.join(have)})")
    return color_by


def _field_values(frames: Mapping[str, np.ndarray], field_name: str) -> np.ndarray:
    if field_name == "stress":
        if "counted" in frames:
            return np.asarray(frames["counted"], dtype=float)
        n, k = frames["cable"].shape[:2]
        return np.full((n, k - 1), np.nan)
    return np.asarray(frames[field_name], dtype=float)


def _field_words(run: RunFolder, field_name: str) -> tuple[str, str]:
    method = run.damage_method or "first method"
    if field_name == "damage":
        return f"accumulated damage (Miner sum, {method})", "1"
    if field_name == "damage_rate":
        return f"mean damage rate since the start ({method})", "1/s"
    if field_name == "strain":
        return "axial strain at the surface", "1"
    q = run.quantity or "counted quantity"
    return QUANTITY_LABELS.get(q, (q, "Pa"))


def _log_cable(
    rec: rr.RecordingStream,
    t: np.ndarray,
    cable: np.ndarray,
    values: np.ndarray,
    scale: ColorScale,
    geo: _Geometry,
) -> None:
    """The cable as a tube: one capsule a centre-line segment, coloured by its field value."""
    start, quats, lengths = tube_capsules(cable, geo.keep)
    colors = scale.colors(values[:, geo.keep])  # (n, m, 3)
    m = start.shape[1]
    send_rows(
        rec,
        "/world/cable",
        t,
        m * 36,  # translation, quaternion, length and colour a capsule
        lambda a, b: rr.Capsules3D.columns(
            translations=start[a:b].reshape(-1, 3), quaternions=quats[a:b].reshape(-1, 4),
            lengths=lengths[a:b].reshape(-1), colors=colors[a:b].reshape(-1, 3),
        ).partition([m] * (b - a)),
    )
    rec.log("/world/cable", rr.Capsules3D.from_fields(radii=[geo.radius], fill_mode="solid"), static=True, strict=True)
    # the colour scale, as properties of the entity itself (shown when it is selected)
    rec.log(
        "/world/cable",
        rr.AnyValues(colormap=scale.colormap, colormap_description=scale.description, field=scale.field,
                     quantity=scale.label, unit=scale.unit, vmin=scale.vmin, vmax=scale.vmax,
                     radius_m=geo.radius),
        static=True,
        strict=True,
    )


def _log_nodes(rec: rr.RecordingStream, t: np.ndarray, nodes: np.ndarray) -> None:
    """The element nodes as points (inside the tube: hidden by default in the layout)."""
    n, nn, _ = nodes.shape
    if nn == 0:
        return
    send_rows(
        rec,
        "/world/cable/nodes",
        t,
        nn * 12,
        lambda a, b: rr.Points3D.columns(positions=nodes[a:b].reshape(-1, 3)).partition([nn] * (b - a)),
    )
    rec.log(
        "/world/cable/nodes",
        rr.Points3D.from_fields(radii=NODE_RADIUS, colors=[NODE_COLOR]),
        static=True,
        strict=True,
    )


@dataclass
class _Anchors:
    """Where each point of interest is drawn, per frame: on the tube and outward from it."""

    axis: np.ndarray  # (n, P, 3) centre-line point
    out: np.ndarray  # (n, P, 3) unit outward direction
    tangent: np.ndarray  # (n, P, 3)
    surface: np.ndarray  # (n, P, 3) on the tube's surface


def _poi_anchors(frames: Mapping[str, np.ndarray], geo: _Geometry) -> _Anchors:
    positions = np.asarray(frames["poi_positions"], dtype=float)
    cable = np.asarray(frames["cable"], dtype=float)
    if "poi_segment" in frames:
        seg = np.asarray(frames["poi_segment"], int)
    else:  # version 1: the segment whose start is nearest at the first frame
        d = np.linalg.norm(cable[0, :-1, None] - positions[0, None], axis=-1)
        seg = np.argmin(d, axis=0)
    tangent = unit(cable[:, seg + 1] - cable[:, seg], fallback=(1.0, 0.0, 0.0))
    axis = np.asarray(frames["poi_axis"], dtype=float) if "poi_axis" in frames else positions
    radial = positions - axis
    radial -= np.sum(radial * tangent, axis=-1, keepdims=True) * tangent
    up = np.array([0.0, 0.0, 1.0])
    default = unit(up - np.sum(up * tangent, axis=-1, keepdims=True) * tangent, fallback=(0.0, 1.0, 0.0))
    small = np.linalg.norm(radial, axis=-1, keepdims=True) < 1e-9
    out = np.where(small, default, unit(radial))
    return _Anchors(axis, out, tangent, axis + geo.radius * out)


def _log_poi(rec: rr.RecordingStream, t: np.ndarray, names: list[str], anchors: _Anchors) -> None:
    """Every point of interest, on the tube's surface; its name shows on hover."""
    p = anchors.surface
    count = p.shape[1]
    send_rows(rec, "/world/poi", t, count * 12,
              lambda a, b: rr.Points3D.columns(positions=p[a:b].reshape(-1, 3)).partition([count] * (b - a)))
    rec.log("/world/poi", rr.Points3D.from_fields(labels=names, colors=[POI_COLOR], radii=POI_RADIUS,
                                                  show_labels=False), static=True, strict=True)


def _critical_text(run: RunFolder, critical: str) -> str:
    life = run.summary.get("life_repeats", {}).get(critical)
    if isinstance(life, dict) and life:
        method, value = next(iter(life.items()))
        if isinstance(value, (int, float)):
            return f"{critical}: critical point, life {value:.3g} repeats ({method})"
    return f"{critical}: critical point"


def _critical_value(frames: Mapping[str, np.ndarray], values: np.ndarray, j: int) -> np.ndarray:
    """The field value the tube shows at the critical point: its segment's."""
    if "poi_segment" in frames:
        return values[:, int(frames["poi_segment"][j])]
    cable, p = frames["cable"], frames["poi_positions"]
    seg = int(np.argmin(np.linalg.norm(cable[0, :-1] - p[0, j], axis=-1)))
    return values[:, seg]


def _log_critical(rec: rr.RecordingStream, t: np.ndarray, frames: Mapping[str, np.ndarray], j: int,
                  anchors: _Anchors, geo: _Geometry, text: str) -> None:
    """The critical point: a magenta ring round the tube, a pointer at it, and its name."""
    ring = ring_points(anchors.axis[:, j], anchors.tangent[:, j], 1.6 * geo.radius)
    count = ring.shape[1]
    send_rows(rec, "/world/critical/ring", t, count * 12,
              lambda a, b: rr.LineStrips3D.columns(strips=ring[a:b]))
    rec.log("/world/critical/ring", rr.LineStrips3D.from_fields(colors=[CRITICAL_COLOR], radii=RING_RADIUS),
            static=True, strict=True)
    length = max(5 * geo.radius, 0.06 * geo.extent)
    tip = anchors.surface[:, j] + 0.6 * geo.radius * anchors.out[:, j]
    tail = tip + length * anchors.out[:, j]
    vec = tip - tail
    send_rows(rec, "/world/critical/pointer", t, 24,
              lambda a, b: rr.Arrows3D.columns(origins=tail[a:b], vectors=vec[a:b]))
    rec.log("/world/critical/pointer", rr.Arrows3D.from_fields(colors=[CRITICAL_LABEL_COLOR],
                                                               radii=rr.Radius.ui_points(2.0)),
            static=True, strict=True)
    send_rows(rec, "/world/critical/label", t, 12, lambda a, b: rr.Points3D.columns(positions=tail[a:b]))
    rec.log("/world/critical/label", rr.Points3D.from_fields(labels=[text], colors=[CRITICAL_LABEL_COLOR],
                                                             radii=rr.Radius.ui_points(4.0), show_labels=True),
            static=True, strict=True)


def _log_labels(rec: rr.RecordingStream, t: np.ndarray, names: list[str], anchors: _Anchors,
                critical: str | None, chosen: Sequence[str], geo: _Geometry, notes: list[str]) -> None:
    """Names of the chosen points, each only where it keeps clear of those already placed."""
    placed: list[np.ndarray] = []
    if critical in names:
        j = names.index(critical)
        placed.append(anchors.surface[:, j] + max(5 * geo.radius, 0.06 * geo.extent) * anchors.out[:, j])
    shown, positions = [], []
    gap = LABEL_GAP * geo.extent
    for name in dict.fromkeys(chosen):
        if name == critical:
            continue
        j = names.index(name)
        anchor = anchors.surface[:, j] + 3 * geo.radius * anchors.out[:, j]
        if any(np.min(np.linalg.norm(anchor - other, axis=-1)) < gap for other in placed):
            notes.append(f"label {name}: not drawn, it would overlap another label (closer than {gap:.3g} m)")
            continue
        placed.append(anchor)
        shown.append(name)
        positions.append(anchor)
    if not shown:
        return
    p = np.stack(positions, axis=1)  # (n, s, 3)
    count = len(shown)
    send_rows(rec, "/world/labels", t, count * 12,
              lambda a, b: rr.Points3D.columns(positions=p[a:b].reshape(-1, 3)).partition([count] * (b - a)))
    rec.log("/world/labels", rr.Points3D.from_fields(labels=shown, colors=[LABEL_COLOR], radii=POI_RADIUS,
                                                     show_labels=True), static=True, strict=True)
