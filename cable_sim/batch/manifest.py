"""A batch manifest: loading and validating it (``load_manifest``) and the runs it asks for
(``expand``); its format, the order of overrides and a run's identity are in the package's
docstring (``cable_sim.batch``)."""

import itertools
from dataclasses import dataclass, field
from pathlib import Path

from cable_sim.scene import SECTIONS, SceneError, read_toml
from cable_sim.scene.schema import coerce, keys_of


class ManifestError(SceneError):
    """A manifest is invalid; the message names the file and the key."""


BATCH_KEYS = {"scene", "description", "trajectories", "topic", "set"}
RUN_KEYS = {"name", "set", "trajectory", "topic"}
DEFAULT_TOPIC = "joint_trajectory"


@dataclass(frozen=True)
class RunSpec:
    """One run of the batch, as the manifest asks for it (not yet resolved).

    ``overrides`` are ``(dotted key, value)`` pairs in application order; ``labels`` the
    ``(axis, label)`` pairs of grouped sweep axes; ``trajectory`` is as written in the
    manifest (None: the scene's own).
    """

    name: str
    overrides: tuple
    labels: tuple = ()
    trajectory: str = None
    topic: str = DEFAULT_TOPIC


@dataclass
class Axis:
    """A sweep axis: ``values[i]`` is a tuple of (key, value) pairs labelled ``labels[i]``."""

    name: str
    grouped: bool
    values: list
    labels: list


@dataclass
class Manifest:
    """A loaded, validated manifest; ``expand`` turns it into RunSpecs."""

    path: Path
    scene: Path
    description: str = ""
    fixed: tuple = ()
    axes: list = field(default_factory=list)
    trajectories: list = field(default_factory=list)
    topic: str = DEFAULT_TOPIC
    runs: list = field(default_factory=list)
    has_sweep: bool = False


def _flatten(table, prefix=""):
    """Nested TOML tables to ``{"a.b": value}`` (``a.b = 1`` and ``"a.b" = 1`` agree)."""
    out = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def scene_key(key, where, source):
    """The schema ``Key`` of a dotted scene key; ManifestError naming it if unknown."""
    parts = key.split(".")
    section = parts[0]
    if section not in SECTIONS:
        raise ManifestError(f"{source}: {where} {key}: unknown scene section [{section}] "
                            f"(known: {', '.join(SECTIONS)})")
    if SECTIONS[section][2]:
        raise ManifestError(f"{source}: {where} {key}: [[{section}]] entries cannot be "
                            "overridden; edit the scene")
    keys = keys_of(SECTIONS[section][1])
    if len(parts) != 2 or parts[1] not in keys:
        raise ManifestError(f"{source}: {where} {key}: unknown scene key (known in "
                            f"[{section}]: {', '.join(keys)})")
    return keys[parts[1]]


def _checked(key, value, where, source):
    """``value`` type-checked as scene key ``key`` (the scene's own per-key rules).

    A file name (``trajectory.csv``, ``robot.urdf``...) is made relative to the manifest.
    """
    k = scene_key(key, where, source)
    value = coerce(value, k, f"{where} {key}", source)
    if k.kind == "path" and value:
        value = str((Path(source).parent / value).absolute())
    return value


def _overrides(table, where, source):
    if not isinstance(table, dict):
        raise ManifestError(f"{source}: {where} must be a table of scene keys")
    return tuple((k, _checked(k, v, where, source)) for k, v in _flatten(table).items())


def _axis(key, values, source):
    where = f"[sweep] {key}"
    if not isinstance(values, list) or not values:
        raise ManifestError(f"{source}: {where} must be a non-empty list of values")
    if "." in key or not all(isinstance(v, dict) for v in values):
        return Axis(key, False, [((key, _checked(key, v, "[sweep]", source)),) for v in values],
                    [None] * len(values))
    if key in SECTIONS:
        raise ManifestError(f"{source}: {where}: sweep keys of [{key}] (e.g. {key}.x), not "
                            "the section")
    labels, groups = [], []
    for i, entry in enumerate(values):
        entry = dict(entry)
        label = entry.pop("name", str(i))
        if not isinstance(label, str):
            raise ManifestError(f"{source}: {where}[{i}].name must be a string")
        labels.append(label)
        groups.append(_overrides(entry, f"{where}[{i}]", source))
    if len(set(labels)) != len(labels):
        raise ManifestError(f"{source}: {where}: duplicate names {labels}")
    return Axis(key, True, groups, labels)


def _trajectory_path(text, where, manifest_dir, source):
    if not isinstance(text, str) or not text:
        raise ManifestError(f"{source}: {where} must be a file name (CSV, .mcap or a bag folder)")
    path = manifest_dir / text
    if not path.exists():
        raise ManifestError(f"{source}: {where} = {text!r}: no such file or folder")
    if path.is_file() and path.suffix.lower() not in (".csv", ".mcap"):
        raise ManifestError(f"{source}: {where} = {text!r}: expected a .csv or .mcap file "
                            "or a rosbag2 folder")
    return text


def _string(table, key, where, source, default=""):
    v = table.get(key, default)
    if not isinstance(v, str):
        raise ManifestError(f"{source}: {where}.{key} must be a string, got {v!r}")
    return v


def load_manifest(path):
    """Read and validate a manifest; ManifestError names the key and the file."""
    path = Path(path).absolute()
    source = str(path)
    try:
        raw = read_toml(path, "manifest")
    except SceneError as exc:
        raise ManifestError(str(exc)) from None
    for section in raw:
        if section not in ("batch", "sweep", "runs"):
            raise ManifestError(f"{source}: unknown section [{section}] "
                                "(known: [batch], [sweep], [[runs]])")
    batch = raw.get("batch")
    if not isinstance(batch, dict):
        raise ManifestError(f"{source}: missing section [batch] (with scene = \"...\")")
    for key in batch:
        if key not in BATCH_KEYS:
            raise ManifestError(f"{source}: unknown key batch.{key} "
                                f"(known: {', '.join(sorted(BATCH_KEYS))})")
    if "scene" not in batch:
        raise ManifestError(f"{source}: missing key batch.scene (the base scene file)")
    here = path.parent
    m = Manifest(path=path, scene=here / _string(batch, "scene", "batch", source),
                 description=_string(batch, "description", "batch", source),
                 topic=_string(batch, "topic", "batch", source, DEFAULT_TOPIC))
    m.fixed = _overrides(batch.get("set", {}), "[batch.set]", source)
    trajs = batch.get("trajectories", [])
    if not isinstance(trajs, list):
        raise ManifestError(f"{source}: batch.trajectories must be a list of file names")
    m.trajectories = [_trajectory_path(t, f"batch.trajectories[{i}]", here, source)
                      for i, t in enumerate(trajs)]
    sweep = raw.get("sweep")
    if sweep is not None:
        if not isinstance(sweep, dict):
            raise ManifestError(f"{source}: [sweep] must be a table of key = [values]")
        m.has_sweep = True
        m.axes = [_axis(k, v, source) for k, v in _sweep_items(sweep)]
        seen = {}
        for ax in m.axes:
            for key in {k for group in ax.values for k, _ in group}:
                if key in seen:
                    raise ManifestError(f"{source}: [sweep] {key} is swept by both "
                                        f"{seen[key]} and {ax.name}")
                seen[key] = ax.name
    runs = raw.get("runs", [])
    if not isinstance(runs, list) or not all(isinstance(r, dict) for r in runs):
        raise ManifestError(f"{source}: runs must be an array of tables ([[runs]])")
    m.runs = [_explicit_run(r, i, m, source) for i, r in enumerate(runs)]
    names = [r.name for r in expand(m)]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ManifestError(f"{source}: run names must be unique (sweep runs are named "
                            f"sweep-NNN): {', '.join(dup)} given twice")
    return m


def _sweep_items(sweep):
    """``[sweep]`` entries: dotted keys (nested tables flattened) and grouped axes."""
    for key, value in sweep.items():
        if isinstance(value, dict):
            yield from _flatten(value, key + ".").items()
        else:
            yield key, value


def _explicit_run(run, i, m, source):
    where = f"runs[{i}]"
    for key in run:
        if key not in RUN_KEYS:
            raise ManifestError(f"{source}: unknown key {where}.{key} "
                                f"(known: {', '.join(sorted(RUN_KEYS))})")
    name = _string(run, "name", where, source, f"run-{i:03d}")
    traj = run.get("trajectory")
    if traj is not None:
        traj = _trajectory_path(traj, f"{where}.trajectory", m.path.parent, source)
    return RunSpec(name, m.fixed + _overrides(run.get("set", {}), f"[{where}.set]", source),
                   (), traj, _string(run, "topic", where, source, m.topic))


def expand(m):
    """The manifest's runs in order: sweep product (last axis fastest), then ``[[runs]]``."""
    specs = []
    if m.has_sweep or not m.runs:
        trajs = m.trajectories or [None]
        points = list(itertools.product(trajs, *[range(len(a.values)) for a in m.axes]))
        for n, (traj, *idx) in enumerate(points):
            over = m.fixed + tuple(kv for a, i in zip(m.axes, idx) for kv in a.values[i])
            labels = tuple((a.name, a.labels[i]) for a, i in zip(m.axes, idx) if a.grouped)
            specs.append(RunSpec(f"sweep-{n:03d}", over, labels, traj, m.topic))
    return specs + list(m.runs)
