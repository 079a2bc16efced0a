"""What the 3-D view of a run and of a bag share: the world axes, the scene's size, and the
colours and sizes of the points of interest and of the critical point's marks.

:mod:`viz.run_cable` and :mod:`viz.bag_cable` draw with these, so a run and a bag of the
same cable look the same.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

__all__ = [
    "CRITICAL_COLOR", "CRITICAL_LABEL_COLOR", "LABEL_COLOR", "POI_COLOR", "POI_RADIUS", "RING_RADIUS",
    "log_static_scene", "scene_bounds", "scene_extent",
]

#: Points of interest: dark grey dots, visible on every colour of both maps and of no hue.
POI_COLOR = (50, 50, 56)
#: The critical point's ring (pure magenta: no other 3-D shape has it); its pointer and label a
#: lighter magenta, readable on the label box.
CRITICAL_COLOR = (255, 0, 255)
CRITICAL_LABEL_COLOR = (255, 150, 255)
LABEL_COLOR = (255, 255, 255)
POI_RADIUS = rr.Radius.ui_points(3.5)
RING_RADIUS = rr.Radius.ui_points(2.5)


def scene_bounds(*arrays: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Corners ``(lo, hi)`` of the finite points in ``arrays`` (each ``(..., 3)``), or None."""
    points = [np.asarray(a, dtype=float).reshape(-1, 3) for a in arrays]
    points = [p[np.all(np.isfinite(p), axis=1)] for p in points if p.size]
    points = [p for p in points if p.size]
    if not points:
        return None
    p = np.concatenate(points)
    return p.min(axis=0), p.max(axis=0)


def scene_extent(bounds: tuple[np.ndarray, np.ndarray] | None) -> float:
    """Size of the scene (bounding-box diagonal over the run), to scale markers; 0.3 m without bounds."""
    if bounds is None:
        return 0.3
    return float(max(np.linalg.norm(bounds[1] - bounds[0]), 1e-3))


def log_static_scene(rec: rr.RecordingStream, extent: float) -> None:
    """World axes convention (z up, as the scenes and ROS use) and the world axes at the origin."""
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, strict=True)
    length = 0.15 * extent
    rec.log(
        "/world/base",
        rr.Arrows3D(
            vectors=np.eye(3) * length,
            colors=[(230, 80, 80), (80, 200, 80), (80, 120, 230)],  # no saturated red: red is the scale's top
            labels=["x", "y", "z"],
            show_labels=False,
        ),
        static=True,
        strict=True,
    )
