"""The scene schema's building blocks: a key's type, default, bounds and help, and coercion.

Every scene section is a frozen dataclass (``cable_sim.scene.sections``) whose fields are
declared with :func:`key`: the dataclass *is* the schema of its TOML table, so the key list,
the defaults, the checks and the generated reference (``docs/scene_keys.md``) cannot drift
apart.  Values are coerced once, at load: vectors become tuples of floats, lists become
tuples, file names become absolute paths.
"""

import dataclasses
import math
from dataclasses import dataclass

from cable_sim.io.errors import InputError


class SceneError(InputError):
    """A scene file or override is invalid; the message names the file and key."""


#: Default of a key that must be given.
REQUIRED = object()


@dataclass(frozen=True)
class Key:
    """One scene key: its kind, default (``REQUIRED`` if none), help text and bounds.

    ``kind`` is one of ``float, int, str, bool, vec3, path, strs, floats, rows, end, any``
    (``path``: a file name relative to the scene's folder; ``strs``/``floats``: lists of
    strings/numbers; ``rows``: a list of lists of numbers; ``end``: ``[chain, "start"|"end"]``).
    ``low``/``high`` bound numbers (``low_open`` excludes the bound: ``positive`` is
    ``low = 0, low_open``).
    """

    kind: str
    default: object
    help: str
    choices: tuple = ()
    low: float = None
    high: float = None
    low_open: bool = False


def key(kind, default, help, choices=(), positive=False, low=None, high=None):
    """A dataclass field carrying its scene ``Key`` (see the module docstring)."""
    if positive:
        low, low_open = 0.0, True
    else:
        low_open = False
    k = Key(kind, default, help, tuple(choices), low, high, low_open)
    dflt = None if default is REQUIRED else _frozen(default)
    return dataclasses.field(default=dflt, metadata={"key": k})


def keys_of(cls):
    """Field name -> Key of a section dataclass, in declaration order."""
    return {f.name: f.metadata["key"] for f in dataclasses.fields(cls) if "key" in f.metadata}


def _frozen(value):
    if isinstance(value, list):
        return tuple(_frozen(v) for v in value)
    return value


def describe(k):
    """The type of a key as the reference table shows it."""
    bounds = ""
    if k.low is not None or k.high is not None:
        lo = "" if k.low is None else (f"> {k.low:g}" if k.low_open else f">= {k.low:g}")
        hi = "" if k.high is None else (f"<= {k.high:g}" if k.kind in ("float", "int")
                                        else f"magnitude <= {k.high:g}")
        bounds = " " + ", ".join(b for b in (lo, hi) if b)
    return k.kind + bounds


def coerce(value, k, full, source):
    """Type-check and normalise one value (ints are accepted where floats are expected)."""
    def bad(what):
        return SceneError(f"{source}: {full} must be {what}, got {value!r}")

    kind = k.kind
    if kind == "float":
        value = _number(value, bad)
        _bounds(value, k, bad)
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad("an integer")
        _bounds(value, k, bad)
    elif kind in ("str", "path"):
        if not isinstance(value, str):
            raise bad("a string")
        if k.choices and value not in k.choices:
            raise bad(f"one of {', '.join(k.choices)}")
    elif kind == "bool":
        if not isinstance(value, bool):
            raise bad("true or false")
    elif kind == "vec3":
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise bad("a list of 3 numbers")
        value = tuple(_number(x, lambda w: bad("a list of 3 finite numbers")) for x in value)
        _magnitudes(value, k, bad)
    elif kind == "floats":
        if not isinstance(value, (list, tuple)):
            raise bad("a list of numbers")
        value = tuple(_number(x, lambda w: bad("a list of finite numbers")) for x in value)
        _magnitudes(value, k, bad)
    elif kind == "strs":
        if not isinstance(value, (list, tuple)) or not all(isinstance(x, str) for x in value):
            raise bad("a list of strings")
        if k.choices:
            for x in value:
                if x not in k.choices:
                    raise SceneError(f"{source}: {full} has unknown entry {x!r} "
                                     f"(known: {', '.join(k.choices)})")
        value = tuple(value)
    elif kind == "rows":
        if not isinstance(value, (list, tuple)) or not all(isinstance(r, (list, tuple))
                                                           for r in value):
            raise bad("a list of lists of numbers (one list per waypoint)")
        value = tuple(tuple(_number(x, lambda w: bad("lists of finite numbers")) for x in r)
                      for r in value)
        for r in value:
            _magnitudes(r, k, bad)
    elif kind == "end":
        if (not isinstance(value, (list, tuple)) or len(value) != 2
                or isinstance(value[0], bool) or not isinstance(value[0], int)
                or value[1] not in ("start", "end")):
            raise bad("[cable index, \"start\" or \"end\"]")
        value = (int(value[0]), value[1])
    elif kind != "any":  # pragma: no cover - schema bug
        raise AssertionError(kind)
    return value


def _number(value, bad):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad("a number")
    value = float(value)
    if not math.isfinite(value):
        raise bad("a finite number")
    return value


def _magnitudes(values, k, bad):
    """Lists of numbers: ``high`` bounds each entry's magnitude."""
    if k.high is not None and any(abs(x) > k.high for x in values):
        raise bad(f"a list of numbers of magnitude <= {k.high:g}")


def _bounds(value, k, bad):
    if k.low is not None:
        if k.low_open and value <= k.low:
            raise bad(f"> {k.low:g}")
        if not k.low_open and value < k.low:
            raise bad(f">= {k.low:g}")
    if k.high is not None and value > k.high:
        raise bad(f"<= {k.high:g}")
