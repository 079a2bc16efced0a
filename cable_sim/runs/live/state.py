"""The live simulation's persistent state: what identifies the damage it belongs to.

Damage per point is only meaningful for the same points on the same cable under the same
life curve: the state carries a fingerprint (SHA-256) of the scene's ``[cable]``,
``[[cables]]``, ``[fatigue]`` and ``[[points]]`` sections and the resolved points, and a
state is loaded only into a simulation with the same fingerprint, points and methods.
Other settings (solver step, trajectory, robot) may change between runs.
"""

import dataclasses
import hashlib
import json

__all__ = ["STATE_VERSION", "check_state", "fingerprint"]

STATE_VERSION = 1


def fingerprint(scene, points):
    """SHA-256 (hex) of what the damage at ``points`` depends on in ``scene``."""
    parts = {"cable": dataclasses.asdict(scene.cable),
             "cables": [dataclasses.asdict(c) for c in scene.cables],
             "fatigue": {k: v for k, v in dataclasses.asdict(scene.fatigue).items()
                         if k != "source"},
             "points": [dataclasses.asdict(p) for p in points]}
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def check_state(data, fp, point_names, methods):
    """Raise ValueError naming the first thing in ``data`` that does not match."""
    if not isinstance(data, dict) or data.get("version") != STATE_VERSION:
        raise ValueError(f"not a cable-sim live state of version {STATE_VERSION}")
    if list(data.get("points", [])) != list(point_names):
        raise ValueError(f"its points {data.get('points')} are not this scene's "
                         f"{list(point_names)}")
    if list(data.get("methods", [])) != list(methods):
        raise ValueError(f"its methods {data.get('methods')} are not this scene's "
                         f"{list(methods)}")
    if data.get("fingerprint") != fp:
        raise ValueError("it was saved for another cable, life curve or points (the scene's "
                         "[cable], [[cables]], [fatigue] or [[points]] changed)")
    for key in ("operating_time_s", "idle_time_s"):
        v = data.get(key)
        if not isinstance(v, (int, float)) or not v >= 0 or v == float("inf"):
            raise ValueError(f"its {key} is {v!r}, not a finite time >= 0")
