"""Loading a scene: TOML, ``--set`` overrides, per-key coercion, then every cross-key check.

The result is a frozen :class:`~cable_sim.scene.sections.Scene`; everything that can be
known to be wrong from the file alone is a ``SceneError`` here, before any simulation.
File keys are resolved to absolute paths: relative to the scene file's folder when written
in the file, relative to the current folder when given with ``--set`` (as a shell user
expects).
"""

import dataclasses
import os
import tomllib
from pathlib import Path

from cable_sim.scene.checks import check_scene
from cable_sim.scene.schema import REQUIRED, SceneError, coerce, keys_of
from cable_sim.scene.sections import SECTIONS, Scene

#: Deepest table nesting accepted (tomllib recurses per level; a hostile file must not
#: become a RecursionError).
MAX_DEPTH = 50


def parse_override(text):
    """``key=value`` with ``value`` parsed as TOML (bare words become strings)."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected dotted.key=value")
    name, raw = text.split("=", 1)
    name = name.strip()
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except (tomllib.TOMLDecodeError, RecursionError):
        value = raw.strip()
    return name, value


def read_toml(path, what="scene"):
    """A TOML file as a dict; SceneError naming the file for every way reading can fail."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(f"{path}: no such {what} file") from None
    except IsADirectoryError:
        raise SceneError(f"{path}: is a folder, not a {what} file") from None
    except UnicodeDecodeError as exc:
        raise SceneError(f"{path}: not UTF-8 text (byte {exc.start}); a {what} file is "
                         "TOML") from None
    except OSError as exc:
        raise SceneError(f"{path}: cannot read the {what} file ({exc.strerror})") from None
    if _nesting(text) > MAX_DEPTH:
        raise SceneError(f"{path}: tables or arrays nested more than {MAX_DEPTH} deep")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise SceneError(f"{path}: nested too deeply to read") from None


def _nesting(text):
    """Upper bound of bracket nesting (strings ignored roughly: a bound, not a parser)."""
    depth = best = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            best = max(best, depth)
        elif ch in "]}":
            depth = max(0, depth - 1)
    return best


def load_scene(path, overrides=()):
    """Read, override and validate a scene file; returns a frozen ``Scene``.

    ``overrides`` are ``"dotted.key=value"`` strings (``--set``) or ``(key, value)`` pairs.
    """
    path = Path(path)
    raw = read_toml(path)
    base = path.parent
    _resolve_paths(raw, base)
    for item in overrides:
        name, value = parse_override(item) if isinstance(item, str) else item
        _set(raw, name, _cli_path(name, value))
    return build_scene(raw, str(path))


def _resolve_paths(raw, base):
    """File keys written in the scene file are relative to its folder."""
    for section, attr_cls in SECTIONS.items():
        _, cls, many = attr_cls
        tables = raw.get(section)
        if many or not isinstance(tables, dict):
            continue
        for name, k in keys_of(cls).items():
            v = tables.get(name)
            if k.kind == "path" and isinstance(v, str) and v:
                tables[name] = str((base / v).absolute())


def _cli_path(name, value):
    section, _, k = name.partition(".")
    entry = SECTIONS.get(section)
    if entry and not entry[2] and isinstance(value, str) and value:
        key_ = keys_of(entry[1]).get(k)
        if key_ is not None and key_.kind == "path":
            return str(Path(value).absolute())
    return value


def _set(raw, dotted, value):
    parts = dotted.split(".")
    section = parts[0]
    if section not in SECTIONS:
        raise SceneError(f"--set {dotted}: unknown section [{section}] (known: "
                         f"{', '.join(SECTIONS)})")
    if SECTIONS[section][2]:
        # an array of tables is replaced whole: --set 'points=[{name="a", element=1}]'
        if len(parts) != 1 or not isinstance(value, list):
            raise SceneError(f"--set {dotted}: [[{section}]] is replaced whole, as "
                             f"{section}=[{{...}}, ...]")
        raw[section] = value
        return
    if len(parts) != 2:
        raise SceneError(f"--set {dotted}: expected section.key")
    table = raw.setdefault(section, {})
    if not isinstance(table, dict):
        raise SceneError(f"--set {dotted}: [{section}] is not a table in the scene")
    table[parts[1]] = value


def build_scene(raw, source):
    """A ``Scene`` from a parsed TOML dict (file keys already absolute); runs every check."""
    if not isinstance(raw, dict):
        raise SceneError(f"{source}: a scene is a TOML table")
    for section in raw:
        if section not in SECTIONS:
            raise SceneError(f"{source}: unknown section [{section}] (known: "
                             f"{', '.join(SECTIONS)})")
    parts = {"path": source}
    for section, (attr, cls, many) in SECTIONS.items():
        given = raw.get(section, [] if many else {})
        if many:
            if not isinstance(given, list):
                raise SceneError(f"{source}: {section} must be an array of tables "
                                 f"([[{section}]])")
            parts[attr] = tuple(make_table(cls, it, f"{section}[{i}]", source)
                                for i, it in enumerate(given))
        else:
            parts[attr] = make_table(cls, given, section, source)
    fat = parts["fatigue"]
    if not fat.methods:
        auto = ("goodman", "gerber", "none") if fat.Su > 0 else ("none",)
        parts["fatigue"] = dataclasses.replace(fat, methods=auto)
    scene = Scene(**parts, fatigue_given="fatigue" in raw, given=frozenset(raw))
    check_scene(scene)
    return scene


def make_table(cls, given, where, source):
    """One section dataclass from its TOML table: unknown, missing and ill-typed keys are
    errors naming ``where.key``."""
    if not isinstance(given, dict):
        raise SceneError(f"{source}: [{where}] must be a table")
    keys = keys_of(cls)
    for name in given:
        if name not in keys:
            raise SceneError(f"{source}: unknown key {where}.{name} (known: "
                             f"{', '.join(keys)})")
    values = {}
    for name, k in keys.items():
        if name not in given:
            if k.default is REQUIRED:
                raise SceneError(f"{source}: missing key {where}.{name} ({k.help})")
            continue
        values[name] = coerce(given[name], k, f"{where}.{name}", source)
    return cls(**values)


def variant(scene, changes):
    """A new ``Scene`` with ``changes`` (``{"section.key": value}`` or pairs) applied to
    ``scene`` by ``dataclasses.replace``, every value coerced and every check re-run.

    File values are taken as given (absolute, or relative to the current folder).
    """
    items = changes.items() if isinstance(changes, dict) else changes
    sections = {}
    for dotted, value in items:
        section, _, name = dotted.partition(".")
        entry = SECTIONS.get(section)
        if entry is None or entry[2]:
            raise SceneError(f"{scene.path}: {dotted}: not a key of a single-table section")
        k = keys_of(entry[1]).get(name)
        if k is None:
            raise SceneError(f"{scene.path}: unknown key {dotted}")
        value = coerce(_cli_path(dotted, value), k, dotted, scene.path)
        sections.setdefault(entry[0], {})[name] = value
    new = dataclasses.replace(scene, **{attr: dataclasses.replace(getattr(scene, attr), **kv)
                                        for attr, kv in sections.items()})
    check_scene(new)
    return new


def to_dict(scene):
    """The scene as plain data (lists, dicts, numbers, strings) for JSON and run identity."""
    out = {"path": scene.path}
    for section, (attr, _, many) in SECTIONS.items():
        val = getattr(scene, attr)
        out[section] = ([_plain(dataclasses.asdict(v)) for v in val] if many
                        else _plain(dataclasses.asdict(val)))
    return out


def _plain(v):
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def file_keys(scene):
    """``(dotted key, absolute path)`` of every file the scene names (non-empty)."""
    out = []
    for section, (attr, cls, many) in SECTIONS.items():
        if many:
            continue
        spec = getattr(scene, attr)
        for name, k in keys_of(cls).items():
            v = getattr(spec, name)
            if k.kind == "path" and v:
                out.append((f"{section}.{name}", v))
    return out


def relative_to_cwd(path):
    """A path for messages: relative to the current folder when it is inside it."""
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)
