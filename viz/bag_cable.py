"""A bag's cable in the 3-D view, tick by tick: the tube coloured by a field, the points of
interest, the critical point and the chosen labels, with the colour scale's legend.

How the colour is chosen is in :mod:`viz.from_bag`'s docstring (its last paragraph).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

from viz.bag_clock import Clock, set_time, tick_key
from viz.colormap import ColorScale
from viz.from_bag import ARRAY_STREAMS, ARRAY_WORDS
from viz.geometry import ring_points, tube_capsules, unit
from viz.legend import log_legend
from viz.world import CRITICAL_COLOR, CRITICAL_LABEL_COLOR, POI_COLOR, POI_RADIUS, RING_RADIUS

__all__ = ["log_cable_view"]


def _station_values(names: list[str], values: dict[str, float], stations: np.ndarray, field_name: str) -> np.ndarray:
    """Per station vertex: the combined value of the points there (NaN where none is known)."""
    out = {}
    for name, s in zip(names, stations, strict=True):
        v = values.get(name)
        if v is None or not np.isfinite(v):
            continue
        if s not in out:
            out[s] = v
        elif field_name in ("damage", "damage_rate"):
            out[s] = max(out[s], v)
        elif abs(v) > abs(out[s]):
            out[s] = v
    return out


def log_cable_view(rec: rr.RecordingStream, clock: Clock, arrays: dict, color_by: str | None,
                   critical: str | None, critical_text: str, extent: float, labels: Sequence[str],
                   notes: list[str], method: str) -> ColorScale | None:
    """The cable tube, its colours and scale, the points, the critical point and labels, tick by tick."""
    ticks = [m for m in clock.kept if m.cable is not None]
    if not ticks:
        return None
    field_name = color_by or ("damage" if arrays.get("damage") else "strain")
    names_from_arrays = next((list(v) for s in ARRAY_STREAMS for v in arrays.get(s, {}).values()), [])
    # stations: per tick, the points' nearest centre-line vertex
    per_tick = []
    for m in ticks:
        points = m.cable[0]
        names, stations, poi = [], np.zeros(0, int), None
        if m.poi is not None:
            poi = m.poi[0]
            names = m.poi[1] or (names_from_arrays if len(names_from_arrays) == len(poi) else [])
            stations = np.argmin(np.linalg.norm(points[None] - poi[:, None], axis=-1), axis=1)
        per_tick.append((names, stations, poi))
    segment_values = None
    if field_name != "markers":
        if not arrays.get(field_name):
            notes.append(f"cable: the bag has no cable/{field_name}; coloured by the markers' own colours")
            field_name = "markers"
        else:
            segment_values = []
            for m, (names, stations, _) in zip(ticks, per_tick, strict=True):
                k = len(m.cable[0])
                values = arrays[field_name].get(clock.tick_stamp[tick_key(m.when)], {})
                seg = np.full(k - 1, np.nan)
                by_station = _station_values(names, values, stations, field_name) if len(names) else {}
                if by_station:
                    s = np.array(sorted(by_station))
                    mids = np.arange(k - 1) + 0.5
                    nearest = s[np.argmin(np.abs(mids[:, None] - s[None]), axis=1)]
                    seg = np.array([by_station[i] for i in nearest])
                segment_values.append(seg)
            if all(np.all(np.isnan(v)) for v in segment_values):
                notes.append("cable: the points of interest could not be matched to the poi markers; "
                             "coloured by the markers' own colours")
                field_name, segment_values = "markers", None
    scale = None
    if segment_values is not None:
        words, unit_name = ARRAY_WORDS[field_name]
        words = words.format(method=method)
        scale = ColorScale.for_values(field_name, words[0].lower() + words[1:], unit_name,
                                      np.concatenate(segment_values))
    radius_fallback = 0.01 * extent
    crit_t, crit_v = [], []
    for i, m in enumerate(ticks):
        points, colors, diameter = m.cable
        radius = diameter / 2 if diameter > 0 else radius_fallback
        set_time(rec, clock.seconds(clock.tick_stamp[tick_key(m.when)]), m.when.log_ns)
        start, quats, lengths = tube_capsules(points[None])
        if segment_values is not None:
            seg_colors = scale.colors(segment_values[i])
        else:  # a segment shows the mean of its two end colours, as RViz does at its middle
            seg_colors = np.rint((colors[:-1, :3].astype(float) + colors[1:, :3]) / 2).astype(np.uint8)
        rec.log("/world/cable", rr.Capsules3D(translations=start[0], quaternions=quats[0], lengths=lengths[0],
                                              radii=[radius], colors=seg_colors, fill_mode="solid"), strict=True)
        names, stations, poi = per_tick[i]
        if poi is None:
            continue
        tangent = _tangents(points, stations)
        axis = points[stations]
        radial = poi - axis
        radial -= np.sum(radial * tangent, axis=-1, keepdims=True) * tangent
        up = np.array([0.0, 0.0, 1.0])
        fallback = unit(up - np.sum(up * tangent, axis=-1, keepdims=True) * tangent, fallback=(0.0, 1.0, 0.0))
        out = np.where(np.linalg.norm(radial, axis=-1, keepdims=True) < 1e-9, fallback, unit(radial))
        surface = axis + radius * out
        rec.log("/world/poi", rr.Points3D(surface, colors=[POI_COLOR], radii=POI_RADIUS,
                                          labels=names or None, show_labels=False), strict=True)
        if critical in names:
            j = names.index(critical)
            ring = ring_points(axis[j][None], tangent[j][None], 1.6 * radius)[0]
            rec.log("/world/critical/ring", rr.LineStrips3D([ring], colors=[CRITICAL_COLOR], radii=RING_RADIUS),
                    strict=True)
            length = max(5 * radius, 0.06 * extent)
            tip = surface[j] + 0.6 * radius * out[j]
            tail = tip + length * out[j]
            rec.log("/world/critical/pointer", rr.Arrows3D(origins=[tail], vectors=[tip - tail],
                                                           colors=[CRITICAL_LABEL_COLOR], radii=rr.Radius.ui_points(2.0)),
                    strict=True)
            rec.log("/world/critical/label", rr.Points3D([tail], labels=[critical_text],
                                                         colors=[CRITICAL_LABEL_COLOR], radii=rr.Radius.ui_points(4.0),
                                                         show_labels=True), strict=True)
            if segment_values is not None:
                seg = int(min(stations[j], len(points) - 2))
                crit_t.append(clock.seconds(clock.tick_stamp[tick_key(m.when)]))
                crit_v.append(segment_values[i][seg])
        chosen = [n for n in dict.fromkeys(labels) if n in names and n != critical]
        if chosen:
            idx = [names.index(n) for n in chosen]
            rec.log("/world/labels", rr.Points3D(surface[idx] + 3 * radius * out[idx], labels=chosen,
                                                 colors=[(255, 255, 255)], radii=POI_RADIUS, show_labels=True),
                    strict=True)
    rec.reset_time()
    missing = [n for n in labels if not any(n in names for names, _, _ in per_tick)]
    if missing:
        notes.append(f"labels: no point named {', '.join(missing)} in the bag")
    if scale is not None:
        log_legend(rec, scale, np.array(crit_t) if crit_t else None, np.array(crit_v) if crit_v else None)
    return scale


def _tangents(points: np.ndarray, stations: np.ndarray) -> np.ndarray:
    seg = np.minimum(stations, len(points) - 2)
    return unit(points[seg + 1] - points[seg], fallback=(1.0, 0.0, 0.0))

