"""Convert a run's output folder or a ROS bag into a Rerun ``.rrd`` recording.

Conversion is headless: the recording goes to a file sink and no viewer is
started. Open the result with ``rerun run.rrd`` (see the README). The file is
written beside its final name and renamed when complete, so a failed
conversion never leaves a truncated ``.rrd`` behind.

Entity tree (on the ``sim_time`` timeline, a duration in seconds; a bag's also on
``log_time``); :mod:`viz.run_log` and :mod:`viz.from_bag` say what each holds:

- ``/world`` (z up), ``/world/base`` the world axes, ``/world/robot/<link>/...`` the
  robot, ``/world/cable`` the tube coloured by a field, ``/world/cable/nodes``,
  ``/world/poi``, ``/world/critical/{ring,pointer,label}``, ``/world/labels``;
- ``/legend/scale`` and ``/legend/critical``: the colour scale;
- ``/plots/<group>/<series>``;
- ``/log`` events, ``/summary`` (static);

and a blueprint (:mod:`viz.blueprint`) sent with the recording, which is named after the
scene (a run) or the bag.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import rerun as rr

from viz.bag_log import log_bag
from viz.blueprint import make_blueprint
from viz.from_bag import read_bag
from viz.from_run import read_run_folder
from viz.run_log import log_run

__all__ = ["Conversion", "convert", "convert_bag", "convert_outdir", "write_rrd_from_run"]

DEFAULT_APPLICATION_ID = "cable_sim"


@dataclass
class Conversion:
    """What a conversion wrote.

    Attributes
    ----------
    rrd_path : str
        The recording written.
    source : str
        The folder or bag it came from.
    kind : str
        ``"run"`` or ``"bag"``.
    frames : int
        Geometry frames (output steps, or MarkerArray messages).
    time_range : list of float or None
        First and last ``sim_time`` in seconds.
    plot_groups : list of str
        The ``/plots/<group>`` subtrees written.
    name : str
        The recording's name (the scene's or the bag's).
    color_by : str or None
        The field colouring the cable.
    notes : list of str
        What could not be drawn as described (also in ``/summary``).
    """

    rrd_path: str
    source: str
    kind: str
    frames: int
    time_range: list[float] | None
    plot_groups: list[str]
    name: str = ""
    color_by: str | None = None
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        """The fields as a JSON-ready dict."""
        return asdict(self)


@contextmanager
def _recording(rrd_path: str | os.PathLike, application_id: str, name: str) -> Iterator[rr.RecordingStream]:
    """A recording stream that writes ``rrd_path`` atomically and is closed on exit."""
    final = Path(rrd_path)
    final.parent.mkdir(parents=True, exist_ok=True)
    partial = final.with_name(f".{final.name}.{os.getpid()}.partial")
    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    # sim_time is the only clock that means anything here; wall-clock timelines
    # would only make the file differ from run to run
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    rec.save(partial)
    rec.send_recording_name(name)
    done = False
    try:
        yield rec
        done = True
    finally:
        rec.flush()
        rec.disconnect()  # writes the footer and closes the file
        if done:
            os.replace(partial, final)
        else:
            partial.unlink(missing_ok=True)


def convert_outdir(
    outdir: str | os.PathLike,
    rrd_path: str | os.PathLike,
    *,
    application_id: str = DEFAULT_APPLICATION_ID,
    color_by: str | None = None,
    labels: Sequence[str] = (),
) -> Conversion:
    """Convert an offline run's output folder into a Rerun recording.

    Parameters
    ----------
    outdir : str or os.PathLike
        Folder holding ``summary.json``, ``history.csv`` and ``frames.npz``
        (see :mod:`viz.from_run`; any of them may be missing, but not both of
        ``summary.json`` and ``frames.npz``).
    rrd_path : str or os.PathLike
        The ``.rrd`` file to write (replaced if it exists).
    application_id : str, optional
        Rerun application id; the viewer keeps one layout per id.
    color_by : str, optional
        The field colouring the cable (``damage``, ``damage_rate``, ``stress``,
        ``strain``); default ``damage`` when the frames hold it, else ``stress``.
    labels : sequence of str, optional
        Points of interest named in the 3-D view besides the critical point.

    Returns
    -------
    Conversion

    Raises
    ------
    FileNotFoundError
        If ``outdir`` is not a run folder.
    ValueError
        If a file in it is malformed (the message names file and field), or ``color_by``
        or ``labels`` name something the run does not hold.
    """
    run = read_run_folder(outdir)
    with _recording(rrd_path, application_id, run.name) as rec:
        info = log_run(rec, run, color_by, labels)
        rec.send_blueprint(make_blueprint(info["main"], info["more"], with_legend=info["scale"] is not None,
                                          bounds=info["bounds"], hidden_3d=["/world/cable/nodes"]))
    scale = info["scale"]
    return Conversion(str(rrd_path), str(outdir), "run", info["frames"], info["time_range"], info["plot_groups"],
                      run.name, scale.field if scale is not None else None, info["notes"])


def write_rrd_from_run(outdir: str | os.PathLike, rrd: str | os.PathLike) -> Conversion:
    """Write the recording of a finished run (``cable-sim life ... --rerun run.rrd``).

    The same as :func:`convert_outdir` with the default application id and colours.
    """
    return convert_outdir(outdir, rrd)


def convert_bag(
    bag_path: str | os.PathLike,
    rrd_path: str | os.PathLike,
    *,
    application_id: str = DEFAULT_APPLICATION_ID,
    color_by: str | None = None,
    labels: Sequence[str] = (),
) -> Conversion:
    """Convert a bag recorded by the cable-sim ROS node into a Rerun recording.

    Parameters
    ----------
    bag_path : str or os.PathLike
        rosbag2 directory (``metadata.yaml`` and ``*.mcap``) or ``.mcap`` file.
    rrd_path : str or os.PathLike
        The ``.rrd`` file to write (replaced if it exists).
    application_id : str, optional
        Rerun application id.
    color_by : str, optional
        The field colouring the cable (``damage``, ``damage_rate``, ``stress``,
        ``strain``, or ``markers`` for the node's own colours); default ``damage``
        when the bag has ``cable/damage``, else ``strain``.
    labels : sequence of str, optional
        Points of interest named in the 3-D view besides the critical point.

    Returns
    -------
    Conversion

    Raises
    ------
    FileNotFoundError
        If ``bag_path`` is not a bag.
    ValueError
        If the bag holds none of the node's topics, or ``color_by`` or ``labels`` name
        something it does not hold.
    """
    content = read_bag(bag_path)
    with _recording(rrd_path, application_id, content.name) as rec:
        info = log_bag(rec, content, color_by, labels)
        rec.send_blueprint(make_blueprint(info["main"], info["more"], with_legend=info["scale"] is not None,
                                          with_log=bool(content.diagnostics), bounds=info["bounds"]))
    scale = info["scale"]
    return Conversion(str(rrd_path), str(bag_path), "bag", info["frames"], info["time_range"], info["plot_groups"],
                      content.name, scale.field if scale is not None else info.get("color_by"), info["notes"])


def convert(source: str | os.PathLike, rrd_path: str | os.PathLike, kind: str, *,
            color_by: str | None = None, labels: Sequence[str] = ()) -> Conversion:
    """Dispatch to :func:`convert_outdir` (``kind="run"``) or :func:`convert_bag` (``"bag"``)."""
    if kind == "run":
        return convert_outdir(source, rrd_path, color_by=color_by, labels=labels)
    if kind == "bag":
        return convert_bag(source, rrd_path, color_by=color_by, labels=labels)
    raise ValueError(f"kind must be 'run' or 'bag', got {kind!r}")
