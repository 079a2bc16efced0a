"""A batch run's identity: what the simulation sees (resolved scene, file contents,
trajectory samples, the solver's source), hashed; runs with equal identity are one run."""

import functools
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import cable_sim
from cable_sim.batch.manifest import RunSpec
from cable_sim.batch.worker import RUN_ERRORS
from cable_sim.scene import SceneError, file_keys, load_scene, to_dict


@dataclass
class Job:
    """A resolved run: its scene, trajectory samples, identity, or why it cannot run."""

    spec: RunSpec
    scene: object = None
    samples: tuple = None
    run_hash: str = ""
    error: str = None

    @property
    def run_id(self):
        """Folder name under ``runs/``: the first 12 hex digits of the run's hash."""
        return self.run_hash[:12]


@functools.lru_cache(maxsize=1)
def code_digest():
    """SHA-256 of the cable_sim package's Python sources (computed once per process)."""
    root = Path(cable_sim.__file__).parent
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def file_digest(path):
    """SHA-256 of a file, or of every file of a folder (a bag) with their relative names."""
    path = Path(path)
    h = hashlib.sha256()
    if path.is_dir():
        for p in sorted(q for q in path.rglob("*") if q.is_file()):
            h.update(str(p.relative_to(path)).encode() + b"\0")
            h.update(hashlib.sha256(p.read_bytes()).digest())
    elif path.is_file():
        h.update(path.read_bytes())
    else:
        return "missing"
    return h.hexdigest()


def run_hash(scene, samples=None):
    """Identity of a run: what the simulation sees, not where its files are.

    The validated scene (every key, defaults filled in) without ``_path``; each file it
    names (trajectory CSV or bag, URDF) replaced by its contents' digest, so the same data
    under another path is the same run and an edited file is a new one; the trajectory
    samples passed in; the cable-sim version and a digest of its numerical source (a
    changed solver may compute differently, even between releases).
    """
    ident = to_dict(scene)
    del ident["path"]
    for dotted, path in file_keys(scene):
        section, key = dotted.split(".")
        ident[section][key] = "sha256:" + file_digest(path)
    if samples is not None:
        t, names, positions, velocities = samples[:4]
        h = hashlib.sha256(json.dumps(list(names)).encode())
        for arr in (t, positions, velocities):
            h.update(b"-" if arr is None else _float_bytes(arr))
        ident["_samples"] = h.hexdigest()
    ident["_cable_sim"] = [cable_sim.__version__, code_digest()]
    text = json.dumps(ident, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _float_bytes(arr):
    a = np.ascontiguousarray(arr, dtype="<f8")
    return str(a.shape).encode() + a.tobytes()


def resolve(m, spec, bags=None, read_samples=None):
    """The Job of a RunSpec: load and validate its scene, read its bag, hash it.

    ``read_samples(path, topic)`` reads a bag's joint samples (the command line passes the
    ROS node's bag reader); ``bags`` caches what it read.
    """
    overrides = list(spec.overrides)
    samples = None
    try:
        if spec.trajectory is not None:
            path = (m.path.parent / spec.trajectory).absolute()
            if path.suffix.lower() == ".csv":
                overrides.append(("trajectory.csv", str(path)))
            else:
                samples = _bag(bags, path, spec.topic, read_samples)
        scene = load_scene(m.scene, overrides)
        if samples is None and scene.trajectory.bag:
            samples = _bag(bags, scene.trajectory.bag, scene.trajectory.topic, read_samples)
    except RUN_ERRORS as exc:
        ident = json.dumps([str(m.scene), file_digest(m.scene), overrides, spec.trajectory,
                            spec.topic, cable_sim.__version__], sort_keys=True, default=str)
        return Job(spec, run_hash=hashlib.sha256(ident.encode()).hexdigest(), error=str(exc))
    return Job(spec, scene, samples, run_hash(scene, samples))


def _bag(cache, path, topic, read_samples):
    if read_samples is None:
        raise SceneError(f"{path}: reading a bag needs the bag reader of the command line")
    key = (str(path), topic)
    if cache is None:
        return read_samples(path, topic)
    if key not in cache:
        cache[key] = read_samples(path, topic)
    return cache[key]
