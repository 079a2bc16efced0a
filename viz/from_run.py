"""An offline run's output folder, read and logged to Rerun.

The folder is the contract with the simulation side (``cable-sim life --out``):

``summary.json``
    A JSON object; may hold ``critical_point`` (str), ``points`` (list of
    ``{name, element, xi, y, z, max, min}``), ``life_repeats``
    (``{point: {method: value}}``) and ``scene`` (path).
``history.csv``
    Header ``t,tip_x,tip_y,tip_z`` then optional ``<quantity>:<point>`` columns
    (``abs_max_principal``, ``axial_strain``, ``damage``, ...), one row per output step.
``frames.npz``
    Versions 1 and 2 as ``cable_sim.runs.frames`` documents them (a file without ``version``
    is version 1; a newer version is an error naming it). Version 1 gives the centre
    line, the counted quantity per segment, the points and the links' segments; version 2
    adds the section, the other fields per segment, the link poses and visual geometry,
    the attachment reactions, the critical point and the scene's name.

What is drawn (all on ``sim_time``, a duration in seconds; each stream one
``_log_<stream>()``):

- ``/world/cable``: the cable as a tube of capsules, one per centre-line segment, at the
  radius of a circle of the section's area, ``sqrt(width height / pi)`` (a version-1 file
  states no section: 1.5 % of the scene's size, said in the summary), each coloured by
  the chosen field (``damage`` by default when the file has it, else ``stress``, the
  counted quantity) on the fixed scale of :mod:`viz.colormap`;
- ``/world/critical/{ring,pointer,label}``: a magenta ring round the tube and a pointer at
  the critical point, named; ``/world/labels``: the chosen points' names, each only if it
  keeps clear of the labels already placed (:data:`LABEL_GAP` of the scene's size, at
  every frame);
- ``/world/poi``: every point of interest on the tube's surface (names on hover);
- ``/world/robot/<link>``: link poses and shapes (:mod:`viz.robot`); a version-1 file's
  link segments as capsules in the world frame;
- ``/legend``: the colour scale (:mod:`viz.legend`);
- ``/plots/<quantity>/<point>``, ``/plots/damage/<point>``, ``/plots/tip/{x,y,z}``,
  ``/plots/reaction_force/<joint>``, ``/plots/reaction_torque/<joint>`` in display units
  (:mod:`viz.plots`);
- ``/log`` events, ``/summary`` the run's summary and the colour scale (static).
"""

from __future__ import annotations

import csv
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from viz.blueprint import PlotSpec
from viz.colormap import ColorScale
from viz.geometry import ring_points, tube_capsules, unit
from viz.legend import log_legend
from viz.plots import Series, log_group
from viz.robot import ROBOT_ALPHA, ROBOT_COLOR, RobotNotes, log_shape, skeleton_radius
from viz.timeline import entity_path, send_rows

__all__ = ["FIELDS", "RunFolder", "is_run_folder", "log_run", "read_run_folder", "scene_bounds"]

SUMMARY_FILE = "summary.json"
HISTORY_FILE = "history.csv"
FRAMES_FILE = "frames.npz"
#: The ``frames.npz`` versions read.
FRAMES_VERSIONS = (1, 2)
#: Fields the cable can be coloured by.
FIELDS = ("damage", "damage_rate", "stress", "strain")
#: Counted quantities: name -> (words, unit).
QUANTITY_LABELS = {
    "abs_max_principal": ("cable stress, signed abs-max principal", "Pa"),
    "max_principal": ("cable stress, max principal", "Pa"),
    "signed_von_mises": ("cable stress, signed von Mises", "Pa"),
    "axial_stress": ("cable stress, axial", "Pa"),
    "axial_strain": ("axial strain", "1"),
}
#: Points of interest: dark grey dots, visible on every colour of both maps and of no hue.
POI_COLOR = (50, 50, 56)
#: The critical point's ring (pure magenta: no other 3-D shape has it); its pointer and label a
#: lighter magenta, readable on the label box.
CRITICAL_COLOR = (255, 0, 255)
CRITICAL_LABEL_COLOR = (255, 150, 255)
LABEL_COLOR = (255, 255, 255)
NODE_COLOR = (110, 110, 120)
NODE_RADIUS = rr.Radius.ui_points(3.0)
POI_RADIUS = rr.Radius.ui_points(3.5)
RING_RADIUS = rr.Radius.ui_points(2.5)
#: Smallest distance between two labels' anchors, as a share of the scene's size.
LABEL_GAP = 0.06


@dataclass
class RunFolder:
    """What an output folder holds (each part None when its file is absent).

    Attributes
    ----------
    path : pathlib.Path
        The folder.
    summary : dict
        ``summary.json`` (empty if absent).
    history : dict of str to numpy.ndarray or None
        ``history.csv`` columns by header name, each of shape ``(n_rows,)``.
    frames : dict of str to numpy.ndarray or None
        ``frames.npz`` arrays, shapes checked against the contract.
    """

    path: Path
    summary: dict = field(default_factory=dict)
    history: dict[str, np.ndarray] | None = None
    frames: dict[str, np.ndarray] | None = None

    def _text(self, key: str) -> str | None:
        if self.frames is not None and key in self.frames and str(self.frames[key][()]):
            return str(self.frames[key][()])
        return None

    @property
    def version(self) -> int:
        """The ``frames.npz`` version (1 without the key)."""
        return int(self.frames["version"][()]) if self.frames is not None and "version" in self.frames else 1

    @property
    def quantity(self) -> str | None:
        """Name of the counted quantity (``frames.npz`` ``quantity``), if known."""
        return self._text("quantity")

    @property
    def critical_point(self) -> str | None:
        """The shortest-life point: ``summary.json``'s, else ``frames.npz``'s."""
        return self.summary.get("critical_point") or self._text("critical_point")

    @property
    def name(self) -> str:
        """The recording's name: the scene's (frames.npz, or summary.json's scene path), else the folder's."""
        scene = self._text("scene_name")
        if scene is None and isinstance(self.summary.get("scene"), str):
            scene = Path(self.summary["scene"]).stem
        return scene or self.path.name


def is_run_folder(path: str | Path) -> bool:
    """Whether ``path`` is a directory holding ``summary.json`` or ``frames.npz``."""
    path = Path(path)
    return path.is_dir() and any((path / f).is_file() for f in (SUMMARY_FILE, FRAMES_FILE))


# --------------------------------------------------------------------------
# Reading and checking the folder
# --------------------------------------------------------------------------


def read_run_folder(path: str | Path) -> RunFolder:
    """Read and check an output folder.

    Parameters
    ----------
    path : str or pathlib.Path
        Folder holding at least one of ``summary.json`` and ``frames.npz``.

    Returns
    -------
    RunFolder

    Raises
    ------
    FileNotFoundError
        If the folder holds neither file.
    ValueError
        If a file is malformed or of a newer version; the message names the file and the
        field.
    """
    path = Path(path)
    if not is_run_folder(path):
        raise FileNotFoundError(f"{path} is not a run folder (no {SUMMARY_FILE} or {FRAMES_FILE})")
    run = RunFolder(path)
    if (path / SUMMARY_FILE).is_file():
        run.summary = _read_summary(path / SUMMARY_FILE)
    if (path / HISTORY_FILE).is_file():
        run.history = _read_history(path / HISTORY_FILE)
    if (path / FRAMES_FILE).is_file():
        run.frames = _read_frames(path / FRAMES_FILE)
    return run


def _read_summary(file: Path) -> dict:
    try:
        summary = json.loads(file.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{file}: not valid JSON ({exc})") from exc
    if not isinstance(summary, dict):
        raise ValueError(f"{file}: expected a JSON object, got {type(summary).__name__}")
    return summary


def _read_history(file: Path) -> dict[str, np.ndarray]:
    with open(file, newline="", encoding="utf-8") as stream:
        header = next(csv.reader(stream), None)
    if not header or header[0].strip() != "t":
        raise ValueError(f"{file}: the header must start with 't', got {header!r}")
    names = [h.strip() for h in header]
    if len(set(names)) != len(names):
        raise ValueError(f"{file}: duplicate column names in the header")
    try:
        data = np.loadtxt(file, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise ValueError(f"{file}: a row is not numeric ({exc})") from exc
    if data.size == 0:
        data = np.zeros((0, len(names)))
    if data.shape[1] != len(names):
        raise ValueError(f"{file}: rows have {data.shape[1]} values for {len(names)} columns")
    return {name: data[:, i] for i, name in enumerate(names)}


# name -> dims, where a dim is a number, a letter bound on first use, or None
_FRAME_SHAPES: dict[str, tuple] = {
    "version": (),
    "t": ("n",),
    "cable": ("n", "k", 3),
    "nodes": ("n", None, 3),
    "counted": ("n", "k-1"),
    "strain": ("n", "k-1"),
    "damage": ("n", "k-1"),
    "damage_rate": ("n", "k-1"),
    "segment_gap": ("k-1",),
    "poi_names": ("P",),
    "poi_positions": ("n", "P", 3),
    "poi_axis": ("n", "P", 3),
    "poi_segment": ("P",),
    "poi_counted": ("n", "P"),
    "poi_damage": ("n", "P"),
    "link_names": ("L",),
    "links": ("n", "L", 2, 3),
    "link_poses": ("n", "L", 4, 4),
    "visual_link": ("V",),
    "visual_kind": ("V",),
    "visual_origin": ("V", 4, 4),
    "visual_size": ("V", 3),
    "visual_mesh": ("V",),
    "visual_color": ("V", 4),
    "reaction_names": ("J",),
    "reaction_force": ("n", "J", 3),
    "reaction_torque": ("n", "J", 3),
    "section_size": (2,),
    "events_t": ("E",),
    "events_text": ("E",),
    "quantity": (),
    "damage_method": (),
    "critical_point": (),
    "scene_name": (),
    "scene_description": (),
    "section_shape": (),
}
_STRINGS = ("poi_names", "link_names", "events_text", "quantity", "damage_method", "critical_point",
            "scene_name", "scene_description", "section_shape", "visual_kind", "visual_mesh",
            "reaction_names")
_PAIRED = (("poi_names", "poi_positions"), ("link_names", "links"), ("events_t", "events_text"))


def _read_frames(file: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(file, allow_pickle=False) as npz:
            frames = {name: npz[name] for name in npz.files}
    except ValueError as exc:
        # object arrays need pickle, which is never loaded from a file we did not write
        raise ValueError(f"{file}: cannot read ({exc}); store strings as numpy str arrays") from exc
    except (OSError, EOFError) as exc:
        raise ValueError(f"{file}: cannot read ({exc})") from exc
    version = int(frames["version"][()]) if "version" in frames else 1
    if version not in FRAMES_VERSIONS:
        raise ValueError(
            f"{file}: frames.npz version {version} is not one this viz reads "
            f"({', '.join(map(str, FRAMES_VERSIONS))}); update cable-sim's viz"
        )
    for name in ("t", "cable"):
        if name not in frames:
            raise ValueError(f"{file}: missing array {name!r}")
    for a, b in _PAIRED:
        if (a in frames) != (b in frames):
            raise ValueError(f"{file}: {a!r} and {b!r} must be given together")
    dims: dict[str, int] = {}
    for name, shape in _FRAME_SHAPES.items():
        if name in frames:
            _check_shape(file, name, frames[name], shape, dims)
    if not np.all(np.isfinite(frames["t"])):
        raise ValueError(f"{file}: 't' has non-finite values")
    if "visual_link" in frames and frames["visual_link"].size and "link_names" in frames:
        if frames["visual_link"].min() < 0 or frames["visual_link"].max() >= frames["link_names"].size:
            raise ValueError(f"{file}: 'visual_link' indexes beyond 'link_names'")
    return frames


def _check_shape(file: Path, name: str, array: np.ndarray, shape: tuple, dims: dict) -> None:
    expected = ", ".join(str(d) for d in shape)
    if array.ndim != len(shape):
        raise ValueError(f"{file}: {name!r} has shape {array.shape}, expected ({expected})")
    if "k" in dims:
        dims["k-1"] = dims["k"] - 1
    for axis, (dim, size) in enumerate(zip(shape, array.shape, strict=True)):
        if dim is None:
            continue
        if isinstance(dim, str) and dim not in dims:
            dims[dim] = size
        want = dim if isinstance(dim, int) else dims[dim]
        if size != want:
            raise ValueError(
                f"{file}: {name!r} has shape {array.shape}, expected ({expected}) "
                f"with {dim} = {want} (axis {axis})"
            )
    if name in _STRINGS and array.dtype.kind != "U":
        raise ValueError(f"{file}: {name!r} must hold strings, got dtype {array.dtype}")
    if name == "cable" and array.shape[1] < 2:
        raise ValueError(f"{file}: 'cable' needs at least 2 points a frame")


# --------------------------------------------------------------------------
# Logging
# --------------------------------------------------------------------------


@dataclass
class _Geometry:
    """What the cable's drawing needs besides the frames: sizes and the critical point."""

    radius: float
    extent: float
    keep: np.ndarray  # (k-1,) bool: segments drawn
    notes: list[str]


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
        The folder's content (:func:`read_run_folder`).
    color_by : str, optional
        The field that colours the cable (:data:`FIELDS`); by default ``damage`` when the
        frames have it, else ``stress``.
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
    extent = _extent(bounds)
    notes: list[str] = []
    _log_static_scene(rec, extent)
    scale = None
    times: list[np.ndarray] = []
    if frames:
        t = frames["t"]
        times.append(t)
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
        if "link_names" in frames and frames["link_names"].size:
            _log_robot(rec, t, frames, geo, notes)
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


def scene_bounds(*arrays: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Corners ``(lo, hi)`` of the finite points in ``arrays`` (each ``(..., 3)``), or None."""
    points = [np.asarray(a, dtype=float).reshape(-1, 3) for a in arrays]
    points = [p[np.all(np.isfinite(p), axis=1)] for p in points if p.size]
    points = [p for p in points if p.size]
    if not points:
        return None
    p = np.concatenate(points)
    return p.min(axis=0), p.max(axis=0)


def _extent(bounds: tuple[np.ndarray, np.ndarray] | None) -> float:
    """Size of the scene (bounding-box diagonal over the run), to scale markers."""
    if bounds is None:
        return 0.3
    return float(max(np.linalg.norm(bounds[1] - bounds[0]), 1e-3))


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
    method = run._text("damage_method") or "first method"
    if field_name == "damage":
        return f"accumulated damage (Miner sum, {method})", "1"
    if field_name == "damage_rate":
        return f"mean damage rate since the start ({method})", "1/s"
    if field_name == "strain":
        return "axial strain at the surface", "1"
    q = run.quantity or "counted quantity"
    return QUANTITY_LABELS.get(q, (q, "Pa"))


def _log_static_scene(rec: rr.RecordingStream, extent: float) -> None:
    """World axes convention (z up, as the scenes and ROS use) and the world axes at the origin."""
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, strict=True)
    length = 0.15 * extent
    rec.log(
        "/world/base",
        rr.Arrows3D(
            vectors=np.eye(3) * length,
            colors=[(230, 80, 80), (80, 200, 80), (80, 120, 230)],  # no saturated red: red is the scale's top
            labels=["x", "y", "z"],
            show_labels=False,
        ),
        static=True,
        strict=True,
    )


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
    description = run._text("scene_description")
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


def _log_robot(rec: rr.RecordingStream, t: np.ndarray, frames: Mapping[str, np.ndarray], geo: _Geometry,
               notes: list[str]) -> None:
    """The robot: link poses and shapes (version 2), or the links' segments as capsules (version 1)."""
    names = [str(n) for n in frames["link_names"]]
    links = np.asarray(frames["links"], dtype=float)
    radius = skeleton_radius(np.linalg.norm(links[0, :, 1] - links[0, :, 0], axis=-1), geo.radius)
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
    method = run._text("damage_method") or "first method"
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
