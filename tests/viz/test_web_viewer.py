"""The recording as a person sees it: Rerun's web viewer in headless Chromium.

Reference: the pixels of a screenshot (kept in ``.artifacts/viz/`` of the repository, or
``$VIZ_ARTIFACTS``), of the URDF robot's life run (tests/viz/conftest.py), coloured by
accumulated damage on the log rainbow:

- the critical point: its ring is the only pure magenta shape in the 3-D view; the cable
  inside the ring has the hue of its place on the colour scale (the rainbow's hue is
  ``240 (1 - u)``, which the viewer's shading keeps), and the legend's magenta marker sits
  at that place on the legend's strip, which is where the run's data put it;
- the cable elsewhere: colours from lower down the scale (the far elements take less damage);
- the robot: a blob of the robot's see-through grey in the 3-D view, not thin lines (the
  grid);
- the layout: the 3-D view and its legend on the left, the plots on the right.

The recording is served by the documented command (``rerun --serve-web --bind 127.0.0.1``,
``tests/viz/browser.py``); Chromium resolves no host names and everything listens on the
loopback address only. Every wait is bounded, and both processes are ended at the end.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.viz.browser import CHROMIUM, open_viewer
from tests.viz.helpers import REPO
from viz.colormap import ColorScale, rainbow_hue_to_u
from viz.convert import convert_outdir

WIDTH, HEIGHT = 1280, 800
RENDER_WAIT_S = 60.0  # wasm compile and software rendering on 2 busy cores
MIN_RING_PIXELS = 30
MIN_ROBOT_PIXELS = 1500

pytestmark = pytest.mark.skipif(
    not CHROMIUM.is_file(),
    reason="Debian's chromium is not installed at /usr/bin/chromium (run `make chromium` as root)",
)


def artifacts() -> Path:
    folder = Path(os.environ.get("VIZ_ARTIFACTS", REPO / ".artifacts" / "viz"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def ring_mask(rgb: np.ndarray) -> np.ndarray:
    """Magenta (the ring), also seen through the robot's see-through grey, which raises all channels
    alike: red and blue equal and far above green (the label's lighter magenta is not as far)."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r - g > 130) & (b - g > 130) & (np.abs(r - b) < 40)


def saturation(rgb: np.ndarray) -> np.ndarray:
    hi, lo = rgb.max(axis=-1), rgb.min(axis=-1)
    return np.where(hi > 0, (hi - lo) / np.maximum(hi, 1), 0.0)


def legend_strip(rgb: np.ndarray) -> tuple[int, int, int]:
    """Row, left and right column of the legend's colour strip: the longest run of rainbow pixels in the lower left."""
    h, w, _ = rgb.shape
    best = (0, 0, 0)
    for y in range(h // 2, h):
        row = rgb[y, : int(0.66 * w)]
        ok = (saturation(row) > 0.8) & (row.max(axis=-1) > 200) & ~ring_mask(row)
        xs = np.nonzero(ok)[0]
        if xs.size and xs.max() - xs.min() > best[2] - best[1] and xs.size > 0.9 * (xs.max() - xs.min()):
            best = (y, int(xs.min()), int(xs.max()))
    return best


def eroded(mask: np.ndarray, r: int = 3) -> np.ndarray:
    """Pixels whose whole (2r+1)^2 neighbourhood is in ``mask``: thin lines vanish."""
    out = mask.copy()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out &= np.roll(np.roll(mask, dy, axis=0), dx, axis=1)
    return out


def test_web_viewer_shows_robot_cable_colour_scale_and_critical_point(urdf_run, tmp_path):
    """Reference: the screenshot's pixels against the scale (see the module docstring)."""
    _, _, out = urdf_run
    rrd = tmp_path / "run.rrd"
    convert_outdir(out, rrd)
    shot = artifacts() / "web_viewer_run.png"
    with open_viewer(rrd, tmp_path, WIDTH, HEIGHT) as viewer:
        def ready(rgb):
            left = rgb[:, : int(0.6 * WIDTH)]
            return ring_mask(left).sum() >= MIN_RING_PIXELS and legend_strip(rgb)[2] - legend_strip(rgb)[1] > 300

        rgb = viewer.wait_for(ready, RENDER_WAIT_S, shot)
    for log in ("rerun.log", "chromium.log"):
        if (tmp_path / log).exists():
            shutil.copy(tmp_path / log, artifacts() / f"web_viewer_{log}")
    y_strip, x0, x1 = legend_strip(rgb)
    assert x1 - x0 > 300, f"no colour legend in the screenshot {shot}"
    # the 3-D view: the left part above the legend view
    top3d, bottom3d, right3d = 40, y_strip - 60, int(0.6 * WIDTH)
    view = rgb[top3d:bottom3d, :right3d]
    ring = np.argwhere(ring_mask(view))
    assert len(ring) >= MIN_RING_PIXELS, f"no critical-point ring in the 3-D view ({shot})"
    (ya, xa), (yb, xb) = ring.min(axis=0), ring.max(axis=0)
    inside = view[ya: yb + 1, xa: xb + 1].reshape(-1, 3)
    u = rainbow_hue_to_u(inside)
    # the cable's own hues: saturated, and on the rainbow (not the ring's magenta, nor its blend with red)
    cable = (saturation(inside) > 0.4) & (inside.max(axis=-1) > 60) & (u > -0.02) & (u < 1.02)
    assert cable.sum() >= 10, f"no cable inside the ring ({shot})"
    u_cable = float(np.median(u[cable]))
    # the legend's marker: magenta just above the strip's top edge
    top = y_strip
    while saturation(rgb[top - 1, (x0 + x1) // 2]) > 0.8:
        top -= 1
    band = rgb[top - 14: top, x0 - 10: x1 + 10]
    marker = np.argwhere(ring_mask(band))
    assert len(marker), f"no critical-point marker on the legend ({shot})"
    u_marker = float((marker[:, 1].mean() - 10) / (x1 - x0))
    with np.load(out / "frames.npz") as f:
        j = list(f["poi_names"]).index(str(f["critical_point"]))
        damage = f["damage"]
        scale = ColorScale.for_values("damage", "", "1", damage)
        u_data = float(scale.position(damage[-1, f["poi_segment"][j]]))
    strip_u = float(np.median(rainbow_hue_to_u(rgb[y_strip, x0 + int(u_cable * (x1 - x0)) - 2: x0 + int(u_cable * (x1 - x0)) + 3])))
    assert abs(u_cable - u_marker) < 0.05, (u_cable, u_marker, shot)
    assert abs(strip_u - u_cable) < 0.05, (strip_u, u_cable, shot)
    assert abs(u_marker - u_data) < 0.05, (u_marker, u_data, shot)
    # the rest of the cable is not all one colour: the elements further out took less damage
    hues = rainbow_hue_to_u(view)
    on_cable = (saturation(view) > 0.6) & (view.max(axis=-1) > 100) & (hues > -0.02) & (hues < 1.02)
    assert (on_cable & (hues < 0.6)).sum() > 200, f"the cable shows no low damage anywhere ({shot})"
    # the robot: see-through grey, in blobs (the grid's thin lines do not survive the erosion)
    grey = (saturation(view) < 0.2) & (view.max(axis=-1) > 70) & (view.max(axis=-1) < 235)
    robot = int(eroded(grey).sum())
    assert robot >= MIN_ROBOT_PIXELS, f"{robot} robot pixels in the 3-D view ({shot})"
    (artifacts() / "web_viewer_run.txt").write_text(
        f"u_cable {u_cable:.3f} u_marker {u_marker:.3f} u_strip {strip_u:.3f} u_data {u_data:.3f} "
        f"robot_pixels {robot} ring_pixels {len(ring)}\n")
