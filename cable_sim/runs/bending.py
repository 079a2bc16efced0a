"""Curvature, bend radius and torsion along the cable, and how taut its spans are.

Observers (``observer(sim, state)``, at output steps):

* ``BendingRecorder``: at every section station of the points of interest (element, xi),
  the curvature ``kappa`` (1/m; the bend radius is ``1 / kappa``) and the torsion (twist
  rate, rad/m) of the section frame: its Darboux vector ``omega`` (``dF/ds = [omega]x F``
  for the frame F of tangent, width and height), from the element's section frames at
  ``xi +- DXI`` (central differences; one-sided at the element's ends, O(DXI^2) = 1e-6
  relative).  ``kappa = |omega - (omega . t) t|``, torsion ``omega . t``.  An element
  without a twist coordinate (``ancf_cable``) has no torsion: reported as 0.
* ``SpanRecorder``: the end-to-end distance of every span between consecutive holds along
  a chain over its length along the cable (a ratio of 1 is a cable pulled straight).
"""

import numpy as np

from cable_sim.mechanics.strain import station_name

DXI = 1e-3


class BendingRecorder:
    """Curvature and torsion at the points' section stations (module docstring)."""

    def __init__(self, cable, points):
        self.cable = cable
        seen, self.stations = set(), []
        for p in points:
            key = (p.element, round(p.xi, 12))
            if key not in seen:
                seen.add(key)
                self.stations.append(key)
        el = cable.element
        self.e = np.array([e for e, _ in self.stations], int)
        xi = np.array([x for _, x in self.stations], float)
        self.xi = xi
        self.lo = np.clip(xi - DXI, 0.0, 1.0)
        self.hi = np.clip(xi + DXI, 0.0, 1.0)
        self.ds = (self.hi - self.lo) * el.lengths[self.e]
        chain = cable.element_chain[self.e]
        s = cable.element_start[self.e] + xi * el.lengths[self.e]
        self.names = [station_name(int(c), float(x)) for c, x in zip(chain, s)]
        self.s, self.chain = s, chain
        self.torsion_known = bool(el.torsion)
        self.t, self.kappa, self.tau = [], [], []
        # the frames at xi - DXI, xi + DXI and xi in one evaluation (a third of the calls)
        self._e3 = np.concatenate([self.e] * 3)
        self._xi3 = np.concatenate([self.lo, self.hi, xi])

    def evaluate(self, q):
        """Curvature (S,) 1/m and torsion (S,) rad/m at coordinates q (n,); for a block of
        states q (T, n): (T, S) each."""
        S = len(self.e)
        F3 = self.cable.element.section_frames_at(self.cable.element_vectors(q), self._e3,
                                                  self._xi3)
        Fm, Fp, F = F3[..., :S, :, :], F3[..., S: 2 * S, :, :], F3[..., 2 * S:, :, :]
        dF = (Fp - Fm) / self.ds[:, None, None]
        W = dF @ np.swapaxes(F, -1, -2)
        W = 0.5 * (W - np.swapaxes(W, -1, -2))
        om = np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], axis=-1)
        t = F[..., 0]
        tw = np.einsum("...a,...a->...", om, t)
        kappa = np.linalg.norm(om - tw[..., None] * t, axis=-1)
        return kappa, (tw if self.torsion_known else np.zeros_like(tw))

    def __call__(self, sim, state):
        k, tw = self.evaluate(state.q)
        self.t.append(state.t)
        self.kappa.append(k)
        self.tau.append(tw)

    def observe(self, sim, block):
        """A block of states at once (the frames of every state in a few batched products)."""
        k, tw = self.evaluate(block.q)
        self.t.extend(np.asarray(block.t).tolist())
        self.kappa.extend(k)
        self.tau.extend(tw)

    def columns(self):
        """``curvature:<station>`` (1/m) and ``torsion:<station>`` (rad/m) columns."""
        K, T = np.array(self.kappa), np.array(self.tau)
        out = {f"curvature:{n}": K[:, j] for j, n in enumerate(self.names)}
        out.update({f"torsion:{n}": T[:, j] for j, n in enumerate(self.names)})
        return out

    def summary(self, min_bend_radius):
        """Largest curvature (smallest bend radius) and torsion over the run, where, when."""
        K, T = np.array(self.kappa), np.abs(np.array(self.tau))
        i, j = np.unravel_index(int(np.argmax(K)), K.shape)
        a, b = np.unravel_index(int(np.argmax(T)), T.shape)
        kmax = float(K[i, j])
        return {"max_curvature_per_m": kmax,
                "min_bend_radius_m": 1.0 / kmax if kmax > 0 else float("inf"),
                "at": self.names[j], "s_m": float(self.s[j]), "chain": int(self.chain[j]),
                "t": float(self.t[i]), "min_bend_radius_limit_m": min_bend_radius,
                "max_torsion_rad_per_m": float(T[a, b]), "torsion_at": self.names[b],
                "torsion_t": float(self.t[a]), "torsion_modelled": self.torsion_known}


class SpanRecorder:
    """End-to-end distance over length of the spans between consecutive holds."""

    def __init__(self, cable, maps, holds):
        """``holds``: chain -> spans ``[(name, s), (name, s)]``."""
        self.cable, self.maps = cable, maps
        self.spans = []
        for chain, spans in holds.items():
            for (na, sa), (nb, sb) in spans:
                if sb - sa > 0:
                    self.spans.append((f"{na}-{nb}", chain, sa, sb))
        self.peak = {name: (0.0, 0.0) for name, *_ in self.spans}

    def _point(self, q, chain, s):
        """The centre line's world position at arc length ``s`` of q (n,) or (T, n)."""
        e, xi = self.cable.locate(chain, s)
        w = self.maps.weights(e, xi, "r")
        X = np.asarray(q)[..., self.maps.cols(e)]
        return X.reshape(X.shape[:-1] + (-1, 3)).swapaxes(-1, -2) @ w

    def __call__(self, sim, state):
        self._peaks(state.q, np.array([state.t]))

    def observe(self, sim, block):
        """A block of states at once."""
        self._peaks(block.q, np.asarray(block.t))

    def _peaks(self, q, t):
        for name, chain, sa, sb in self.spans:
            d = np.linalg.norm(self._point(q, chain, sb) - self._point(q, chain, sa), axis=-1)
            ratio = np.atleast_1d(d) / max(sb - sa, 1e-12)
            k = int(np.argmax(ratio))
            if ratio[k] > self.peak[name][0]:
                self.peak[name] = (float(ratio[k]), float(t[k]))
