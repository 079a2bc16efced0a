"""The timelines, entity paths, and whole columns sent in chunks.

``sim_time`` (a duration, s) is the one clock of everything: simulated time for a run; for
a bag, the header stamp of the joint sample each message comes from, counted from the
first joint sample (:mod:`viz.from_bag`). A bag's messages are also on ``log_time`` (a
timestamp: when the recorder wrote them), the second timeline.

Everything time-varying is sent with ``send_columns``, a chunk of rows per
call, rather than one ``log`` call per row: a long run then converts in a
fraction of a second. Chunks are kept to about :data:`CHUNK_BYTES`: Rerun's
readers slice chunks row by row, so a single huge chunk costs them time
growing with rows x rows-per-chunk (``rerun rrd verify`` of a 5000-frame cable
in one chunk took minutes; in 64-row chunks, under a second).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import rerun as rr

__all__ = ["CHUNK_BYTES", "LOG_TIMELINE", "TIMELINE", "entity_path", "send_rows", "time_column"]

#: The main timeline: simulated time (a run) or input stamps (a bag), a duration in seconds.
TIMELINE = "sim_time"
#: A bag's second timeline: the recorder's log time, a timestamp.
LOG_TIMELINE = "log_time"
#: Target payload of one chunk, of the order of Rerun's own compaction threshold.
CHUNK_BYTES = 128 * 1024
#: Rerun's default row limit of a chunk.
MAX_CHUNK_ROWS = 4096


def entity_path(*parts: str) -> str:
    """Entity path from raw parts; names may hold '/', ':' or spaces, so each part is escaped."""
    return "/" + "/".join(rr.escape_entity_path_part(str(p)) for p in parts)


def time_column(t: np.ndarray, log_ns: np.ndarray | None = None) -> list[rr.TimeColumn]:
    """The indexes of ``send_columns``: ``sim_time`` at ``t`` (s) and, given, ``log_time`` at ``log_ns``."""
    columns = [rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=float))]
    if log_ns is not None:
        columns.append(rr.TimeColumn(LOG_TIMELINE, timestamp=np.asarray(log_ns, dtype="datetime64[ns]")))
    return columns


def send_rows(
    rec: rr.RecordingStream,
    entity: str,
    t: np.ndarray,
    row_bytes: int,
    columns: Callable[[int, int], rr.ComponentColumnList],
    log_ns: np.ndarray | None = None,
) -> None:
    """Send rows ``0 .. len(t)`` of an entity, a chunk of rows per call.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording.
    entity : str
        Entity path.
    t : numpy.ndarray
        Row times in seconds, shape ``(n,)``.
    row_bytes : int
        Approximate payload of one row, which sets the rows per chunk.
    columns : callable
        ``columns(start, stop)`` returns the component columns of rows
        ``start .. stop`` (e.g. ``rr.Scalars.columns(scalars=v[start:stop])``).
    log_ns : numpy.ndarray, optional
        The rows' log times in ns since the epoch, shape ``(n,)``: also on ``log_time``.
    """
    t = np.asarray(t, dtype=float)
    rows = int(np.clip(CHUNK_BYTES // max(int(row_bytes), 1), 1, MAX_CHUNK_ROWS))
    for start in range(0, t.size, rows):
        stop = min(t.size, start + rows)
        logs = None if log_ns is None else log_ns[start:stop]
        rec.send_columns(entity, indexes=time_column(t[start:stop], logs), columns=columns(start, stop), strict=True)
