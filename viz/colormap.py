"""Colour scales of the cable: a field's values to colours, on a fixed, stated scale.

Two maps, each fixed for a whole recording (the limits come from the whole run or bag,
so colours compare across time), both stated in the recording (``/world/cable``'s
properties, ``/summary``, and the legend drawn beside the 3-D view, :mod:`viz.legend`):

**Signed fields** (strain, stress): diverging blue-white-red, linear in 8-bit sRGB and
symmetric around zero, ``vmax = max |value|``:

- ``-vmax`` and below: pure blue ``(0, 0, 255)``;
- ``0``: white ``(255, 255, 255)``;
- ``+vmax`` and above: pure red ``(255, 0, 0)`` (tension red).

**Damage and damage rate** (non-negative, spanning decades): the finite-element contour
rainbow on a log10 scale over :data:`LOG_DECADES` decades below the largest value,
``u = (log10 v - log10 vmin) / (log10 vmax - log10 vmin)`` clipped to [0, 1] (zero and
values below ``vmin`` are ``u = 0``), through pure blue ``(0, 0, 255)`` (u = 0), cyan
(1/4), green (1/2), yellow (3/4) to pure red ``(255, 0, 0)`` (u = 1), linear in 8-bit
sRGB between the stops. Its hue is ``240 (1 - u)`` degrees exactly, so a shaded surface
(lighting scales the channels, keeping the hue) still gives its value back.

NaN (no data, e.g. a segment between two cable chains) is grey :data:`NO_DATA`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "COLORMAP_DESCRIPTION",
    "COLORMAP_NAME",
    "LOG_DECADES",
    "RAINBOW_DESCRIPTION",
    "ColorScale",
    "diverging_colors",
    "rainbow_colors",
    "rainbow_hue_to_u",
    "symmetric_limit",
]

COLORMAP_NAME = "blue-white-red"
COLORMAP_DESCRIPTION = (
    "diverging blue-white-red, linear in 8-bit sRGB: -vmax = (0, 0, 255), "
    "0 = (255, 255, 255), +vmax = (255, 0, 0); values beyond +-vmax are clipped"
)
RAINBOW_NAME = "rainbow-log10"
RAINBOW_DESCRIPTION = (
    "rainbow on log10(value): vmin = blue (0, 0, 255), then cyan, green, yellow, "
    "vmax = red (255, 0, 0), linear in 8-bit sRGB between the stops; zero and values "
    "below vmin are blue"
)
#: Decades the log scales span below the largest value.
LOG_DECADES = 6
NO_DATA = (128, 128, 128)
_RAINBOW_STOPS = np.array([(0, 0, 255), (0, 255, 255), (0, 255, 0), (255, 255, 0), (255, 0, 0)], dtype=float)


def symmetric_limit(values: np.ndarray) -> float:
    """The colour scale of a run: the largest finite ``|value|``.

    Parameters
    ----------
    values : numpy.ndarray
        The field over the run, any shape.

    Returns
    -------
    float
        ``max |value|`` over the finite entries; 0.0 if there are none.
    """
    finite = np.abs(np.asarray(values, dtype=float))
    finite = finite[np.isfinite(finite)]
    return float(finite.max()) if finite.size else 0.0


def diverging_colors(values: np.ndarray, vmax: float) -> np.ndarray:
    """Map signed values to blue-white-red RGB colours.

    Parameters
    ----------
    values : numpy.ndarray
        Values of any shape ``S``.
    vmax : float
        The magnitude mapped to the saturated end colours; 0 maps every value
        to white. NaN values are white too (no information, neutral colour).

    Returns
    -------
    numpy.ndarray
        ``uint8`` colours of shape ``S + (3,)``.
    """
    v = np.asarray(values, dtype=float)
    s = np.zeros_like(v) if vmax <= 0 else np.clip(np.nan_to_num(v / vmax), -1.0, 1.0)
    # the channel that fades: green always, red for negatives, blue for positives
    fade = 255.0 * (1.0 - np.abs(s))
    rgb = np.empty(v.shape + (3,))
    rgb[..., 0] = np.where(s >= 0, 255.0, fade)
    rgb[..., 1] = fade
    rgb[..., 2] = np.where(s <= 0, 255.0, fade)
    return np.rint(rgb).astype(np.uint8)


def rainbow_colors(u: np.ndarray) -> np.ndarray:
    """The rainbow at positions ``u`` in [0, 1] (clipped), ``uint8`` of shape ``u.shape + (3,)``."""
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    x = u * (len(_RAINBOW_STOPS) - 1)
    i = np.minimum(x.astype(int), len(_RAINBOW_STOPS) - 2)
    f = (x - i)[..., None]
    return np.rint(_RAINBOW_STOPS[i] * (1 - f) + _RAINBOW_STOPS[i + 1] * f).astype(np.uint8)


def rainbow_hue_to_u(rgb: np.ndarray) -> np.ndarray:
    """The scale position ``u`` of rainbow colours from their hue (``1 - hue / 240``).

    Parameters
    ----------
    rgb : numpy.ndarray
        Colours, shape ``(..., 3)``, any positive brightness (shading keeps the hue).

    Returns
    -------
    numpy.ndarray
        ``u`` of shape ``(...)``; NaN for grey (no hue), outside [0, 1] for hues the
        rainbow does not hold (magenta).
    """
    c = np.asarray(rgb, dtype=float)
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    hi, lo = c.max(axis=-1), c.min(axis=-1)
    span = np.where(hi - lo > 0, hi - lo, np.nan)
    hue = np.where(hi == r, ((g - b) / span) % 6, np.where(hi == g, (b - r) / span + 2, (r - g) / span + 4)) * 60
    hue = np.where(hue > 300, hue - 360, hue)  # magenta-red wraps to just below 0
    return 1.0 - hue / 240.0


@dataclass(frozen=True)
class ColorScale:
    """A field's colour scale, fixed for one recording.

    Attributes
    ----------
    field : str
        ``stress``, ``strain``, ``damage_rate`` or ``damage``.
    label : str
        What the colour shows, in words (e.g. "accumulated damage (Miner sum, goodman)").
    unit : str
        Unit of the values ("Pa", "1", "1/s").
    kind : str
        ``"diverging"`` (symmetric, linear) or ``"log"`` (rainbow on log10).
    vmin, vmax : float
        The values at the ends of the scale (``-vmax, vmax`` for diverging ones).
    """

    field: str
    label: str
    unit: str
    kind: str
    vmin: float
    vmax: float

    @classmethod
    def for_values(cls, field: str, label: str, unit: str, values: np.ndarray) -> ColorScale:
        """The scale of a field from all its values over the recording.

        Signed fields (``stress``, ``strain``) get the diverging map with ``vmax = max
        |value|``; the others the log rainbow from ``vmax / 10**LOG_DECADES`` to the
        largest value.
        """
        if field in ("stress", "strain"):
            vmax = symmetric_limit(values)
            return cls(field, label, unit, "diverging", -vmax, vmax)
        v = np.asarray(values, dtype=float)
        v = v[np.isfinite(v) & (v > 0)]
        vmax = float(v.max()) if v.size else 1.0
        return cls(field, label, unit, "log", vmax / 10.0**LOG_DECADES, vmax)

    def position(self, values: np.ndarray) -> np.ndarray:
        """Position ``u`` in [0, 1] along the scale (NaN stays NaN)."""
        v = np.asarray(values, dtype=float)
        if self.kind == "diverging":
            if self.vmax <= 0:
                return np.where(np.isnan(v), np.nan, 0.5)
            return np.clip(0.5 + 0.5 * v / self.vmax, 0.0, 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            logv = np.log10(np.where(v > 0, v, self.vmin))
        u = (logv - np.log10(self.vmin)) / (np.log10(self.vmax) - np.log10(self.vmin))
        return np.where(np.isnan(v), np.nan, np.clip(u, 0.0, 1.0))

    def value_at(self, u: np.ndarray) -> np.ndarray:
        """The value at scale positions ``u`` (the inverse of :meth:`position` inside the scale)."""
        u = np.asarray(u, dtype=float)
        if self.kind == "diverging":
            return (2 * u - 1) * self.vmax
        return 10.0 ** (np.log10(self.vmin) + u * (np.log10(self.vmax) - np.log10(self.vmin)))

    def colors(self, values: np.ndarray) -> np.ndarray:
        """``uint8`` RGB of shape ``values.shape + (3,)``; NaN is :data:`NO_DATA` grey."""
        v = np.asarray(values, dtype=float)
        if self.kind == "diverging":
            rgb = diverging_colors(v, self.vmax)
        else:
            rgb = rainbow_colors(np.nan_to_num(self.position(v)))
        rgb[np.isnan(v)] = NO_DATA
        return rgb

    def colors_at(self, u: np.ndarray) -> np.ndarray:
        """Colours at scale positions ``u`` (for drawing the legend)."""
        return self.colors(self.value_at(u))

    @property
    def colormap(self) -> str:
        """The map's name."""
        return COLORMAP_NAME if self.kind == "diverging" else RAINBOW_NAME

    @property
    def description(self) -> str:
        """The map and its limits in one sentence."""
        if self.kind == "diverging":
            return f"{COLORMAP_DESCRIPTION}; vmax = {self.vmax:.4g} {self.unit} (the largest |value| of the recording)"
        return (f"{RAINBOW_DESCRIPTION}; vmin = {self.vmin:.3g}, vmax = {self.vmax:.4g} {self.unit} "
                f"({LOG_DECADES} decades below the largest value of the recording)")

    def ticks(self) -> list[tuple[float, float]]:
        """``(u, value)`` of the legend's tick marks: every decade (log), or 5 even steps."""
        if self.kind == "diverging":
            return [(u, float(self.value_at(u))) for u in (0.0, 0.25, 0.5, 0.75, 1.0)]
        lo, hi = np.log10(self.vmin), np.log10(self.vmax)
        decades = np.arange(np.ceil(lo - 1e-9), np.floor(hi + 1e-9) + 1)
        out = [(float((d - lo) / (hi - lo)), float(10.0**d)) for d in decades]
        out = [(u, v) for u, v in out if u < 0.9]  # keep clear of the end's label
        return out + [(1.0, self.vmax)]
