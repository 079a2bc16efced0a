"""An offline run's output folder, read and checked.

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

:mod:`viz.run_log` says what is drawn from it. This module needs no Rerun.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["QUANTITY_LABELS", "RunFolder", "is_run_folder", "read_run_folder"]

SUMMARY_FILE = "summary.json"
HISTORY_FILE = "history.csv"
FRAMES_FILE = "frames.npz"
#: The ``frames.npz`` versions read.
FRAMES_VERSIONS = (1, 2)
#: Counted quantities: name -> (words, unit).
QUANTITY_LABELS = {
    "abs_max_principal": ("cable stress, signed abs-max principal", "Pa"),
    "max_principal": ("cable stress, max principal", "Pa"),
    "signed_von_mises": ("cable stress, signed von Mises", "Pa"),
    "axial_stress": ("cable stress, axial", "Pa"),
    "axial_strain": ("axial strain", "1"),
}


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
    def damage_method(self) -> str | None:
        """The mean-stress method of the damage fields (``frames.npz`` ``damage_method``), if known."""
        return self._text("damage_method")

    @property
    def scene_description(self) -> str | None:
        """The scene's description (``frames.npz`` ``scene_description``), if given."""
        return self._text("scene_description")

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
