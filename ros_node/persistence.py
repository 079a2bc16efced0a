"""The node's state file: damage per point, the rainflow residue, operating and idle time.

A JSON document (``LiveSimulation.get_state()`` plus when and from which scene it was
saved), written atomically (a temporary file in the same folder, flushed and renamed over
the old one), so a node killed at any moment leaves the previous save or the new one,
never a mix. Loaded at start-up into a simulation of the same cable, points and life curve
(the state's fingerprint; anything else is an error naming what differs).
"""

import json
import os
import time
from pathlib import Path

from cable_sim.io.jsonio import write_atomic

__all__ = ["load_state", "save_state", "state_text"]


def state_text(live, scene_path):
    """The state document of ``live`` as JSON text."""
    data = live.get_state()
    data["saved_at_unix_s"] = time.time()
    data["scene"] = str(scene_path)
    return json.dumps(data, allow_nan=False, separators=(",", ":"))


def save_state(path, text):
    """Write the state text to ``path`` atomically (folders created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, text)


def load_state(path, live):
    """Load ``path`` into ``live`` if it exists; returns the data or None.

    Raises
    ------
    ValueError
        If the file is not a state of this scene's cable and points (the message says
        what differs) or is not valid JSON.
    """
    path = Path(path)
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable state file ({exc})") from None
    try:
        live.set_state(data)
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: {exc}; move it away or set state_file to another "
                         "path to start from zero") from None
    return data


def remove_stale_temporaries(path):
    """Delete temporaries a killed save left beside ``path`` (``.<name>.*``)."""
    path = Path(path)
    if not path.parent.is_dir():
        return
    for tmp in path.parent.glob(f".{path.name}.*"):
        try:
            os.unlink(tmp)
        except OSError:
            pass
