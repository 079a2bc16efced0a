"""Observers that record what a run shows (shape, points, robot) and the files they write.

``frames.npz`` (read by ``viz``): ``t`` (n,), ``cable`` (n, k, 3) centre-line points,
``nodes`` (n, nn, 3), ``counted`` (n, k - 1) the counted quantity per centre-line segment
(the larger-magnitude of the top and bottom surface at the segment's middle), ``poi_names``
(P,), ``poi_positions`` (n, P, 3), ``link_names`` (L,), ``links`` (n, L, 2, 3), ``events_t``
and ``events_text``, ``quantity``.  World frame, SI units.
"""

import numpy as np

from cable_sim.mechanics.strain import Point, PointEvaluator

PER_ELEMENT = 8


class FrameRecorder:
    """Observer: geometry for replay, every ``stride``-th call."""

    def __init__(self, sim, points, quantity, stride=1):
        self.sim, self.quantity, self.stride = sim, quantity, max(1, int(stride))
        cab = sim.cable
        ne, h = cab.n_elements, 2.0 * cab.element.section.extent_z
        mids = []
        for e in range(ne):
            for k in range(PER_ELEMENT):
                xi = (k + 0.5) / PER_ELEMENT
                mids += [Point(f"s{e}_{k}t", e, xi, 0.0, h / 2), Point(f"s{e}_{k}b", e, xi, 0.0, -h / 2)]
        self._seg = PointEvaluator(cab, mids)
        self.points = list(points)
        self._poi_e = np.array([p.element for p in self.points], int)
        self._poi_xi = np.array([p.xi for p in self.points], float)
        self._poi_y = np.array([p.y for p in self.points], float)
        self._poi_z = np.array([p.z for p in self.points], float)
        self.parts = sim.robot
        self.calls = 0
        self.t, self.cable, self.nodes, self.counted, self.poi, self.links = [], [], [], [], [], []
        self.events = []

    def __call__(self, sim, state):
        self.calls += 1
        if (self.calls - 1) % self.stride:
            return
        cab = sim.cable
        q = state.q[: cab.n]
        self.t.append(state.t)
        self.cable.append(cab.centerline(q, PER_ELEMENT))
        self.nodes.append(cab.node_positions(q).copy())
        _, _, qty = self._seg.evaluate(state.q)
        v = qty[self.quantity].reshape(-1, 2)
        self.counted.append(np.where(np.abs(v[:, 0]) >= np.abs(v[:, 1]), v[:, 0], v[:, 1]))
        X = cab.element.element_vectors(q)
        self.poi.append(cab.element.positions_at(X, self._poi_e, self._poi_xi, self._poi_y,
                                                 self._poi_z))
        if self.parts is not None:
            self.links.append(self.parts.link_segments(state.q, state.t))

    def event(self, t, text):
        """Record a warning or solver event for the replay's log."""
        self.events.append((float(t), str(text)))

    def save(self, path):
        """Write ``frames.npz``."""
        names = self.parts.robot.order if self.parts is not None else []
        links = (np.array(self.links) if self.links
                 else np.zeros((len(self.t), 0, 2, 3)))
        np.savez_compressed(
            path, t=np.array(self.t), cable=np.array(self.cable), nodes=np.array(self.nodes),
            counted=np.array(self.counted), poi_names=np.array([p.name for p in self.points]),
            poi_positions=np.array(self.poi), link_names=np.array(list(names), dtype=str),
            links=links, events_t=np.array([e[0] for e in self.events], float),
            events_text=np.array([e[1] for e in self.events], dtype=str),
            quantity=np.array(self.quantity))
