"""cable-sim: fatigue life of robot cable harnesses from ANCF multibody simulation.

Numerics and fatigue only; this package never imports rclpy or rerun (``cable_sim.cli``
is the one place that wires in the ROS node's bag reader and the Rerun replay).
"""

import hashlib
import os
import time
from pathlib import Path

#: When the package was first imported: the commands' ``run_time_s`` counts from here.
STARTED = time.perf_counter()

__version__ = "0.2.0"

# The matrices here are small (tens to hundreds of unknowns) and factorized thousands of
# times; a threaded BLAS spends more on waking threads than on arithmetic, and batch runs
# parallelise over processes instead.  Only a default: a user's setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def _kernel_cache_dir():
    """numba's cache folder, keyed by the compiled sources: a cached kernel keeps the code of
    the kernels it calls, and numba invalidates it only when its own file changes, so a
    changed element kernel would otherwise run stale inside the cached Newton loop."""
    root = Path(__file__).parent
    h = hashlib.sha256()
    for p in sorted(root.glob("**/*.py")):
        if "numba" in p.name or "kernels" in p.name or p.name == "jit.py":
            h.update(p.name.encode() + p.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return str(base / "cable-sim" / f"numba-{__version__}-{h.hexdigest()[:16]}")


os.environ.setdefault("NUMBA_CACHE_DIR", _kernel_cache_dir())
