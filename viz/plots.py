"""Time series for the plots: readable units, one series an entity, the critical one first.

Rerun's time-series views have no axis labels, and their tick labels show a handful of
digits: a stress in Pa or a damage of 1e-7 reads as "0". So every group is drawn in a
display unit chosen from its values (:func:`display_unit`: MPa for a stress of 1e7 Pa,
"x 1e-7" for a damage of 2.5e-7), stated in the view's title with the quantity's name.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import rerun as rr

from viz.blueprint import PlotSpec, free_corner
from viz.timeline import entity_path, send_rows

__all__ = ["SERIES_PALETTE", "CRITICAL_SERIES_COLOR", "Series", "display_unit", "log_group"]

#: Series colours: a categorical palette with no saturated red or magenta in it, so red in
#: the viewer always means the top of the colour scale, magenta the critical point.
SERIES_PALETTE = np.array(
    [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (148, 103, 189),
        (23, 190, 207),
        (140, 86, 75),
        (188, 189, 34),
        (127, 127, 127),
    ],
    dtype=np.uint8,
)
#: The critical point's series: magenta, its colour everywhere in the recording.
CRITICAL_SERIES_COLOR = np.array((255, 0, 255), dtype=np.uint8)

_PREFIXES = {"Pa": ((1e9, "GPa"), (1e6, "MPa"), (1e3, "kPa"), (1.0, "Pa"))}


def display_unit(values: np.ndarray, unit: str) -> tuple[float, str]:
    """``(factor, label)``: plot ``values * factor``, labelled ``label``.

    Pa goes to kPa, MPa or GPa; other units keep their name and, when the largest
    ``|value|`` is below 1e-2 or from 1e4 on, get a power of ten (``"x 1e-7"``,
    ``"x 1e-3 1/s"``) that brings it between 1 and 10.
    """
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v)]
    peak = float(v.max()) if v.size else 0.0
    if unit in _PREFIXES:
        for size, name in _PREFIXES[unit]:
            if peak >= size:
                return 1.0 / size, name
        return 1.0, unit
    if peak == 0 or 1e-2 <= peak < 1e4:
        return 1.0, unit
    exponent = int(np.floor(np.log10(peak)))
    suffix = "" if unit in ("", "1") else f" {unit}"
    return 10.0**-exponent, f"x 1e{exponent}{suffix}"


@dataclass
class Series:
    """The series of one plot group before it is logged.

    Attributes
    ----------
    group : str
        ``/plots/<group>``.
    label : str
        The quantity in words, for the view title.
    unit : str
        Its SI unit ("Pa", "1", "1/s", "N", "m").
    t : numpy.ndarray
        Sample times, s, shape ``(n,)`` (or one array per series in ``times``).
    values : dict of str to numpy.ndarray
        Series name -> values, shape ``(n,)``.
    """

    group: str
    label: str
    unit: str
    t: np.ndarray
    values: Mapping[str, np.ndarray]
    times: Mapping[str, np.ndarray] | None = None
    log_ns: Mapping[str, np.ndarray] | None = None

    def time_of(self, name: str) -> np.ndarray:
        return self.t if self.times is None else self.times[name]


def log_group(rec: rr.RecordingStream, series: Series, shown: set[str] | None = None,
              critical: str | None = None) -> PlotSpec:
    """Log a group's series in its display unit and describe its view.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording.
    series : Series
        The group.
    shown : set of str, optional
        The series shown by default; the others are logged but hidden in the view.
        All are shown if None.
    critical : str, optional
        The critical point's name: its series is drawn in :data:`CRITICAL_SERIES_COLOR`.

    Returns
    -------
    PlotSpec
        Its view: title with the unit, hidden series, legend in the freest corner.
    """
    everything = np.concatenate([np.ravel(v) for v in series.values.values()]) if series.values else np.zeros(0)
    factor, unit = display_unit(everything, series.unit)
    hidden, visible = [], []
    i = 0
    for name, values in series.values.items():
        entity = entity_path("plots", series.group, name)
        v = np.asarray(values, dtype=float) * factor
        logs = None if series.log_ns is None else series.log_ns[name]
        send_rows(rec, entity, series.time_of(name), 8, lambda a, b, v=v: rr.Scalars.columns(scalars=v[a:b]),
                  log_ns=logs)
        if name == critical:
            color = CRITICAL_SERIES_COLOR
        else:
            color = SERIES_PALETTE[i % len(SERIES_PALETTE)]
            i += 1
        rec.log(entity, rr.SeriesLines(names=name, colors=color, widths=2.0 if name == critical else 1.5),
                static=True, strict=True)
        if shown is not None and name not in shown:
            hidden.append(entity)
        else:
            visible.append(name)
    unit_text = "" if unit in ("", "1") else f", {unit}"
    title = f"{series.label}{unit_text}"
    corner = free_corner([(series.time_of(n), np.asarray(series.values[n], dtype=float)) for n in visible])
    return PlotSpec(f"/plots/{series.group}", title, hidden, corner)
