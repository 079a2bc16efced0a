"""The colour legend: Rerun has no colour-bar archetype, so it is drawn as an image.

``/legend/scale`` is a static RGB image (drawn with Pillow, which comes with the Rerun
SDK): the field's name and unit, the colour strip from the scale's lower to its upper end,
and tick labels. ``/legend/critical`` is a magenta marker over the strip at the critical
point's current value, on the timeline, so the legend also says where the critical point's
colour sits at the instant shown. The blueprint shows both in a 2-D view under the 3-D one.
The strip's pixels are the scale's own colours (:meth:`ColorScale.colors_at`), unshaded.
"""

from __future__ import annotations

import numpy as np
import rerun as rr
from PIL import Image, ImageDraw, ImageFont

from viz.colormap import ColorScale
from viz.timeline import send_rows

__all__ = ["LEGEND_SIZE", "STRIP", "legend_image", "log_legend"]

#: Legend image size in pixels (width, height).
LEGEND_SIZE = (1000, 120)
#: The colour strip's box in the image: left, top, right, bottom (pixels).
STRIP = (30, 56, 970, 84)
MARKER_COLOR = (255, 0, 255)
_BACKGROUND = (24, 26, 30)
_TEXT = (235, 235, 235)


def _number(value: float, kind: str) -> str:
    if value == 0:
        return "0"
    if kind == "log":
        exponent = int(np.floor(np.log10(abs(value)) + 1e-9))
        mantissa = value / 10.0**exponent
        return f"1e{exponent}" if abs(mantissa - 1) < 1e-6 else f"{mantissa:.2g}e{exponent}"
    return f"{value:.3g}"


def legend_image(scale: ColorScale, title: str) -> np.ndarray:
    """The legend of ``scale`` as an RGB image, shape ``(LEGEND_SIZE[1], LEGEND_SIZE[0], 3)``."""
    width, height = LEGEND_SIZE
    left, top, right, bottom = STRIP
    image = Image.new("RGB", (width, height), _BACKGROUND)
    u = (np.arange(left, right) - left + 0.5) / (right - left)
    strip = scale.colors_at(u)
    pixels = np.asarray(image).copy()
    pixels[top:bottom, left:right] = strip[None, :, :]
    image = Image.fromarray(pixels)
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=20)
    small = ImageFont.load_default(size=17)
    draw.text((left, 8), title, fill=_TEXT, font=font)
    key = "critical point now"
    w = draw.textlength(key, font=small)
    draw.ellipse([right - w - 22, 12, right - w - 10, 24], fill=MARKER_COLOR)
    draw.text((right - w, 8), key, fill=_TEXT, font=small)
    for pos, value in scale.ticks():
        x = left + pos * (right - left)
        draw.line([(x, bottom), (x, bottom + 6)], fill=_TEXT, width=2)
        text = _number(value, scale.kind)
        w = draw.textlength(text, font=small)
        draw.text((min(max(x - w / 2, 0), width - w), bottom + 8), text, fill=_TEXT, font=small)
    return np.asarray(image)


def legend_title(scale: ColorScale) -> str:
    """The legend's heading: what the colour shows, its unit and the kind of scale."""
    unit = "" if scale.unit in ("", "1") else f", {scale.unit}"
    kind = "log scale" if scale.kind == "log" else "linear, symmetric about 0"
    return f"Cable colour: {scale.label}{unit} ({kind})"


def log_legend(rec: rr.RecordingStream, scale: ColorScale, t: np.ndarray | None = None,
               critical: np.ndarray | None = None) -> None:
    """Log ``/legend/scale`` (static) and, with ``t`` and ``critical``, ``/legend/critical``.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording.
    scale : ColorScale
        The cable's colour scale.
    t : numpy.ndarray, optional
        Times of ``critical``, shape ``(n,)``, s.
    critical : numpy.ndarray, optional
        The critical point's field value at those times, shape ``(n,)``.
    """
    rec.log("/legend/scale", rr.Image(legend_image(scale, legend_title(scale))), static=True, strict=True)
    rec.log(
        "/legend/scale",
        rr.AnyValues(colormap=scale.colormap, description=scale.description, field=scale.field,
                     unit=scale.unit, vmin=scale.vmin, vmax=scale.vmax),
        static=True,
        strict=True,
    )
    if t is None or critical is None or not len(t):
        return
    left, top, right, _ = STRIP
    x = left + np.nan_to_num(scale.position(critical)) * (right - left)
    xy = np.stack([x, np.full_like(x, top - 7.0)], axis=1)
    send_rows(rec, "/legend/critical", t, 8, lambda a, b: rr.Points2D.columns(positions=xy[a:b]))
    rec.log("/legend/critical", rr.Points2D.from_fields(colors=[MARKER_COLOR], radii=[6.0]), static=True, strict=True)
