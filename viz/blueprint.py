"""The viewer layout sent with every recording, built in code.

It opens on the 3-D view (``/world``) with the colour legend (``/legend``) under it, beside
the two main plots: the critical point's counted quantity (a run) or strain (a bag), and
its accumulated damage. Every other plot (the other points' series are in the same views,
hidden, one click away in the blueprint panel), the summary and the event log are tabs
under them. Plot legends list only the series shown and sit in the corner the data leave
free (:func:`free_corner`); units are in the view titles, since Rerun's plots have no axis
labels. Sending the layout with the recording means ``rerun run.rrd`` opens on it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import rerun.blueprint as rrb

__all__ = ["PlotSpec", "free_corner", "make_blueprint"]


@dataclass
class PlotSpec:
    """One time-series view.

    Attributes
    ----------
    origin : str
        Its subtree, ``/plots/<group>``.
    title : str
        The view's name, with the unit.
    hidden : list of str
        Entity paths under ``origin`` hidden by default (selectable in the blueprint panel).
    corner : str
        Legend corner: ``LeftTop``, ``RightTop``, ``LeftBottom`` or ``RightBottom``.
    legend : bool
        Whether to show the legend.
    """

    origin: str
    title: str
    hidden: list[str] = field(default_factory=list)
    corner: str = "RightTop"
    legend: bool = True

    def view(self) -> rrb.TimeSeriesView:
        """The Rerun view."""
        return rrb.TimeSeriesView(
            origin=self.origin,
            name=self.title,
            overrides={path: rrb.EntityBehavior(visible=False) for path in self.hidden},
            plot_legend=rrb.PlotLegend(corner=getattr(rrb.Corner2D, self.corner), visible=self.legend),
        )


def free_corner(samples: Sequence[tuple[np.ndarray, np.ndarray]], share: tuple[float, float] = (0.2, 0.15)) -> str:
    """The plot corner with the fewest samples in it, for the legend.

    Parameters
    ----------
    samples : sequence of (t, values)
        The series shown, each times and values of shape ``(n,)``.
    share : tuple of float, optional
        Each corner's box is this share of the time span and of the value span (the
        plot's axes span the data): about a legend of one to three names.

    Returns
    -------
    str
        ``RightTop``, ``LeftTop``, ``RightBottom`` or ``LeftBottom`` (ties in this order).
    """
    pairs = [(np.asarray(t, dtype=float), np.asarray(v, dtype=float)) for t, v in samples if np.size(v)]
    if not pairs:
        return "RightTop"
    t = np.concatenate([p[0] for p in pairs])
    v = np.concatenate([p[1] for p in pairs])
    ok = np.isfinite(v) & np.isfinite(t)
    t, v = t[ok], v[ok]
    if t.size < 2:
        return "RightTop"
    x = (t - t.min()) / max(t.max() - t.min(), 1e-12)
    y = (v - v.min()) / max(v.max() - v.min(), 1e-300)
    sx, sy = share
    boxes = {
        "RightTop": (x > 1 - sx) & (y > 1 - sy),
        "LeftTop": (x < sx) & (y > 1 - sy),
        "RightBottom": (x > 1 - sx) & (y < sy),
        "LeftBottom": (x < sx) & (y < sy),
    }
    return min(boxes, key=lambda k: int(boxes[k].sum()))


#: The 3-D view's background: a solid dark grey, so the diverging map's white (zero) and the
#: robot's light grey both stand out, and a screenshot's background is one known colour.
BACKGROUND = (34, 36, 42)


def _eye(bounds: tuple[np.ndarray, np.ndarray]) -> rrb.EyeControls3D:
    """A camera that frames ``bounds`` (the cable's, over the run) from the side (-y), a little above.

    The scenes put the cable along +x with z up, so this shows its bending;
    Rerun's automatic camera tends to look down the cable's axis instead.
    """
    lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    centre = (lo + hi) / 2
    size = max(float(np.linalg.norm(hi - lo)), 1e-3)
    direction = np.array([0.35, -1.0, 0.45])
    position = centre + 1.6 * size * direction / np.linalg.norm(direction)
    return rrb.EyeControls3D(kind="Orbital", position=position, look_target=centre, eye_up=[0.0, 0.0, 1.0])


def make_blueprint(
    main: Sequence[PlotSpec],
    more: Sequence[PlotSpec] = (),
    *,
    with_legend: bool = True,
    with_summary: bool = True,
    with_log: bool = True,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
    hidden_3d: Sequence[str] = (),
) -> rrb.Blueprint:
    """Build the layout for a recording.

    Parameters
    ----------
    main : sequence of PlotSpec
        The plots beside the 3-D view (the two main ones), top to bottom.
    more : sequence of PlotSpec, optional
        Plots in the tabs under them.
    with_legend : bool, optional
        Show the colour legend (``/legend``) under the 3-D view.
    with_summary, with_log : bool, optional
        Tabs for ``/summary`` (a text document) and ``/log`` (a text log).
    bounds : tuple of numpy.ndarray, optional
        ``(lo, hi)`` corners, shape ``(3,)`` each, of the cable over the run;
        the 3-D view's camera frames them. Without, Rerun places the camera.
    hidden_3d : sequence of str, optional
        Entities under ``/world`` hidden by default in the 3-D view.

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    scene = rrb.Spatial3DView(
        origin="/world",
        name="Robot and cable",
        background=rrb.Background(kind=rrb.BackgroundKind.SolidColor, color=BACKGROUND),
        eye_controls=_eye(bounds) if bounds is not None else None,
        overrides={path: rrb.EntityBehavior(visible=False) for path in hidden_3d},
    )
    left = scene
    if with_legend:
        legend = rrb.Spatial2DView(origin="/legend", name="Colour scale")
        left = rrb.Vertical(scene, legend, row_shares=[6, 1])
    tabs = [spec.view() for spec in more]
    if with_summary:
        tabs.append(rrb.TextDocumentView(origin="/summary", name="Summary"))
    if with_log:
        tabs.append(rrb.TextLogView(origin="/log", name="Events"))
    right = [spec.view() for spec in main]
    if tabs:
        right.append(rrb.Tabs(*tabs))
    panels = (rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
              rrb.TimePanel(state="collapsed", timeline="sim_time"))
    if not right:
        return rrb.Blueprint(left, *panels)
    shares = [3] * len(main) + ([2] if tabs else [])
    return rrb.Blueprint(rrb.Horizontal(left, rrb.Vertical(*right, row_shares=shares), column_shares=[3, 2]), *panels)
