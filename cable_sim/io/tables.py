"""Every CSV the product reads or writes: trajectories, measured histories, calibration data
and ``history.csv``.

Reading is strict and says where: a file that is missing, a folder, not UTF-8, without the
expected header, with a short or non-numeric row or a non-finite or non-increasing time is
a ``TableError`` naming the file and the line (and the column).  ``#`` lines are comments;
blank lines are skipped (line numbers stay the file's).
"""

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cable_sim.io.errors import InputError


class TableError(InputError):
    """A CSV file that cannot be used; the message names the file and the line."""


def read_rows(path, what="CSV"):
    """The header fields and ``(line number, fields)`` of every data row of a CSV file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TableError(f"{path}: no such {what} file") from None
    except IsADirectoryError:
        raise TableError(f"{path}: is a folder, not a {what} file") from None
    except UnicodeDecodeError as exc:
        raise TableError(f"{path}: not UTF-8 text (byte {exc.start}); expected a {what} "
                         "file") from None
    except OSError as exc:
        raise TableError(f"{path}: cannot read it ({exc.strerror})") from None
    lines = ["" if ln.lstrip().startswith("#") else ln for ln in text.splitlines()]
    rows = [(i, r) for i, r in enumerate(csv.reader(lines), start=1)
            if r and any(f.strip() for f in r)]
    if not rows:
        raise TableError(f"{path}: no header line (expected a CSV {what} file)")
    (_, header), data = rows[0], rows[1:]
    return [h.strip() for h in header], data


def _numbers(path, line, row, header):
    vals = []
    for j, x in enumerate(row):
        try:
            v = float(x)
        except ValueError:
            raise TableError(f"{path}: line {line}, column {header[j]!r}: {x.strip()!r} is "
                             "not a number") from None
        if not math.isfinite(v):
            raise TableError(f"{path}: line {line}, column {header[j]!r}: {x.strip()} is not "
                             "finite")
        vals.append(v)
    return vals


def _matrix(path, header, data, min_rows):
    out, lines = [], []
    for line, row in data:
        if len(row) != len(header):
            raise TableError(f"{path}: line {line} has {len(row)} fields, expected "
                             f"{len(header)} ({', '.join(header)})")
        out.append(_numbers(path, line, row, header))
        lines.append(line)
    if len(out) < min_rows:
        raise TableError(f"{path}: {len(out)} samples are too few (at least {min_rows} "
                         "needed)")
    arr = np.array(out, float)
    bad = np.where(np.diff(arr[:, 0]) <= 0)[0]
    if bad.size:
        i = int(bad[0]) + 1
        raise TableError(f"{path}: line {lines[i]}: time is not increasing ({arr[i, 0]:g} s "
                         f"after {arr[i - 1, 0]:g} s)")
    return arr


def read_trajectory_csv(path):
    """``t,<joint names...>`` to (t (n,), names, positions (n, J)); s and rad or m."""
    header, data = read_rows(path, "trajectory CSV")
    if header[0] != "t":
        raise TableError(f"{path}: the first column must be 't' (header t,<joint names...>), "
                         f"got {header[0]!r}")
    names = header[1:]
    if not names or not all(names):
        raise TableError(f"{path}: the header names no joints (header t,<joint names...>)")
    if len(set(names)) != len(names):
        raise TableError(f"{path}: the header names a joint twice")
    arr = _matrix(path, header, data, 2)
    return arr[:, 0], names, arr[:, 1:]


def read_column(path, column):
    """The ``t`` column and one data column of a measured history: (t (n,), values (n,))."""
    header, data = read_rows(path, "history CSV")
    if "t" not in header:
        raise TableError(f"{path}: needs a 't' column (columns: {', '.join(header)})")
    if column not in header:
        raise TableError(f"{path}: no column {column!r} (columns: {', '.join(header)})")
    it, ic = header.index("t"), header.index(column)
    picked = []
    for line, row in data:
        if len(row) != len(header):
            raise TableError(f"{path}: line {line} has {len(row)} fields, expected "
                             f"{len(header)}")
        picked.append((line, [row[it], row[ic]]))
    arr = _matrix(path, ["t", column], picked, 2)
    return arr[:, 0], arr[:, 1]


#: ``<name>@<arc length, m>:<x|y|z>`` columns of a measured calibration CSV.
MEASURED_COLUMN = re.compile(r"^(?P<name>[^@]+)@(?P<s>[-+0-9.eE]+):(?P<axis>[xyz])$")


@dataclass
class Measured:
    """Measured displacements: t (n,), values (n, c), and per column (name, s, axis)."""

    t: np.ndarray
    values: np.ndarray
    columns: list


def read_measured(path, length=None, min_samples=3):
    """A calibration CSV: ``t`` then ``<name>@<s>:<axis>`` displacement columns (m, world)."""
    header, data = read_rows(path, "measured CSV")
    if header[0] != "t":
        raise TableError(f"{path}: the first column must be 't'")
    cols = []
    for h in header[1:]:
        m = MEASURED_COLUMN.match(h)
        if not m:
            raise TableError(f"{path}: column {h!r} must be named <name>@<arc length>:<x|y|z>")
        s = float(m["s"])
        if length is not None and not 0.0 <= s <= length:
            raise TableError(f"{path}: point {h!r} at s = {s} m is off the cable "
                             f"(length {length} m)")
        cols.append((m["name"], s, "xyz".index(m["axis"])))
    if not cols:
        raise TableError(f"{path}: no measured columns after 't'")
    arr = _matrix(path, header, data, min_samples)
    return Measured(arr[:, 0], arr[:, 1:], cols)


def write_history(path, columns):
    """``history.csv``: a header line, then one row per output step (10 significant digits)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], float) for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
