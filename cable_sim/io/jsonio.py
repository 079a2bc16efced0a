"""JSON with numpy values converted, infinite lives written as "inf", and atomic writes."""

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np


def jsonable(obj):
    """``obj`` with numpy arrays and scalars as plain lists and numbers; NaN becomes None and
    infinities the strings "inf" / "-inf" (JSON has no infinity)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else (None if math.isnan(f) else ("inf" if f > 0 else "-inf"))
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def dumps(obj, **kw):
    """JSON text of ``obj`` (see ``jsonable``)."""
    return json.dumps(jsonable(obj), **kw)


def write_atomic(path, data):
    """Write text or bytes to ``path`` so that a reader sees the old file or the new one,
    never a mix: a temporary file in the same folder, flushed, then renamed over it."""
    path = Path(path)
    mode = "wb" if isinstance(data, bytes) else "w"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, mode) as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
