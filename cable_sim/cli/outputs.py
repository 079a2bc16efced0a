"""Output folders and files of the scene commands, checked before the run and written so
that a failure cannot leave a mix.

``--out DIR`` holds ``summary.json``, ``history.csv``, ``history.json`` (the columns'
units and how the life is counted from them) and ``frames.npz``.  Before the simulation
starts, the folder is made (or found) and a probe file written in it, so a folder that
cannot be written is one line and exit 2, not a traceback after the run.  The results are
written under temporary names in the folder and renamed into place, ``summary.json``
last after the earlier one was removed: a folder with a ``summary.json`` holds one run's
complete, consistent set.  A run that fails removes an earlier run's results from the
folder (they do not describe this scene) and writes ``failed.json`` with the error.
"""

import json
import os
import tempfile
from pathlib import Path

from cable_sim.io.errors import InputError
from cable_sim.io.jsonio import dumps, write_atomic

#: The result files of a run folder, ``summary.json`` (the completeness marker) last.
RESULT_FILES = ("history.csv", "history.json", "frames.npz", "summary.json")
FAILED_FILE = "failed.json"


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _why(exc):
    return exc.strerror or type(exc).__name__


def check_writable_folder(path, option="--out", shown=None):
    """Make ``path`` (a folder) if needed and prove a file can be written in it."""
    path = Path(path)
    shown = path if shown is None else shown
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {shown}: {'is a file, not a folder' if shown == path else f'{path} is a file, not a folder'}")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".probe.", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{option} {shown}: cannot write in the folder {path} "
                         f"({_why(exc)})") from None
    return path


def check_writable_file(path, option):
    """Prove that ``path`` can be written (its folder exists or can be made; not a folder)."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{option} {path}: is a folder; give a file name (e.g. run.rrd)")
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(f"{option} {path}: the file is not writable")
    check_writable_folder(path.parent, option, shown=path)
    return path


class OutputFolder:
    """The ``--out`` folder of one run: checked at entry, filled by ``commit``; a failure
    inside the ``with`` block clears stale results and writes ``failed.json``."""

    def __init__(self, path):
        self.path = check_writable_folder(path) if path is not None else None

    def __enter__(self):
        return self

    def commit(self, files):
        """Write ``{name: bytes | str | callable(path)}`` under temporary names, then rename
        them into place with ``summary.json`` last (the old one removed first)."""
        if self.path is None:
            return
        staged = {}
        try:
            for name in RESULT_FILES:
                if name not in files:
                    continue
                fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=Path(name).suffix,
                                           dir=self.path)
                os.close(fd)
                staged[name] = tmp
                os.chmod(tmp, 0o666 & ~_umask())   # mkstemp makes 0600 files
                data = files[name]
                if callable(data):
                    data(tmp)
                else:
                    Path(tmp).write_bytes(data if isinstance(data, bytes) else data.encode())
            (self.path / "summary.json").unlink(missing_ok=True)
            (self.path / FAILED_FILE).unlink(missing_ok=True)
            for name in RESULT_FILES:
                if name in staged:
                    os.replace(staged.pop(name), self.path / name)
                elif name != "summary.json":
                    (self.path / name).unlink(missing_ok=True)  # not produced: not stale
        except OSError as exc:
            raise InputError(f"--out {self.path}: writing the results failed "
                             f"({_why(exc)})") from None
        finally:
            for tmp in staged.values():
                Path(tmp).unlink(missing_ok=True)

    def __exit__(self, kind, exc, tb):
        if exc is None or self.path is None:
            return False
        try:
            for name in RESULT_FILES:
                (self.path / name).unlink(missing_ok=True)
            write_atomic(self.path / FAILED_FILE, dumps(
                {"error": str(exc), "error_type": type(exc).__name__,
                 "note": "this run failed; the folder's earlier results were removed"},
                indent=2) + "\n")
        except OSError:
            pass
        return False


def result_files(summary, columns, units, frames=None):
    """The ``commit`` argument of a run's results."""
    from cable_sim.io.tables import write_history
    files = {"summary.json": dumps(summary, indent=2) + "\n",
             "history.csv": lambda p: write_history(p, columns),
             "history.json": json.dumps(units, indent=2) + "\n"}
    if frames is not None:
        files["frames.npz"] = lambda p: frames.save(p, critical_point=summary.get(
            "critical_point"))
    return files
