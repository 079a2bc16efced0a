"""Histories of a routed cable's springs and guides, and its installed (mounted) state."""

import numpy as np

from cable_sim.runs.mounting import mounting_report


class RouteRecorder:
    """Spring forces and lengths, guide arc lengths at every output step; the mounting's
    report from the first call (the installed state at t = 0)."""

    def __init__(self, sim):
        self.route = sim.route
        self.t, self.springs, self.guides = [], [], []
        self.mounting = None

    def __call__(self, sim, state):
        if self.mounting is None:
            self.mounting = mounting_report(sim, state.q, state.lam)
        self.t.append(state.t)
        self.springs.append([sp.state(state.q, state.v, state.t)[:2] for sp in self.route.springs])
        self.guides.append([g.position(state.q) for g in self.route.guides])

    def columns(self):
        """``spring:<name>:force`` (N), ``spring:<name>:length`` (m), ``guide:<name>:s`` (m)."""
        out = {}
        S = np.array(self.springs).reshape(len(self.t), -1, 2)
        for j, sp in enumerate(self.route.springs):
            out[f"spring:{sp.name}:length"] = S[:, j, 0]
            out[f"spring:{sp.name}:force"] = S[:, j, 1]
        G = np.array(self.guides).reshape(len(self.t), -1)
        for j, g in enumerate(self.route.guides):
            out[f"guide:{g.name}:s"] = G[:, j]
        return out

    def summary(self):
        """Peaks of the springs and the guides' travel."""
        S = np.array(self.springs).reshape(len(self.t), -1, 2)
        G = np.array(self.guides).reshape(len(self.t), -1)
        springs = {sp.name: {"peak_force_N": float(S[:, j, 1].max()),
                             "min_force_N": float(S[:, j, 1].min()),
                             "min_length_m": float(S[:, j, 0].min()),
                             "max_length_m": float(S[:, j, 0].max())}
                   for j, sp in enumerate(self.route.springs)}
        guides = {g.name: {"min_s_m": float(G[:, j].min()), "max_s_m": float(G[:, j].max()),
                           "travel_m": float(G[:, j].max() - G[:, j].min())}
                  for j, g in enumerate(self.route.guides)}
        return {"springs": springs, "guides": guides}


class ContactRecorder:
    """The deepest penetration and the contact force of every link's shapes (on the cable,
    world, N) at every output step."""

    def __init__(self, sim, tolerance):
        self.fe = sim.contact
        self.tolerance = tolerance
        self.links = sorted({s.link or "ground" for s in self.fe.shapes})
        self.t, self.gap, self.force = [], [], []
        self.where = []

    def __call__(self, sim, state):
        f, _, _, gap, sf = self.fe.evaluate(state.q, state.v, state.t)
        self.t.append(state.t)
        j = int(np.argmax(gap))
        self.gap.append(float(gap[j]))
        self.where.append(j)
        by = {k: np.zeros(3) for k in self.links}
        for s, fs in zip(self.fe.shapes, sf):
            by[s.link or "ground"] += fs
        self.force.append([np.linalg.norm(by[k]) for k in self.links])

    def columns(self):
        """``contact:penetration`` (m, the deepest point's; negative: the clearance) and
        ``contact:<link>`` (N, the force of its shapes on the cable)."""
        F = np.array(self.force).reshape(len(self.t), -1)
        out = {"contact:penetration": np.array(self.gap)}
        out.update({f"contact:{k}": F[:, j] for j, k in enumerate(self.links)})
        return out

    def summary(self):
        """Deepest penetration, when and where along the cable; peak force per link."""
        i = int(np.argmax(self.gap))
        F = np.array(self.force).reshape(len(self.t), -1)
        return {"max_penetration_m": self.gap[i], "t": float(self.t[i]),
                "element": int(self.fe.element[self.where[i]]) + 1,
                "tolerance_m": self.tolerance,
                "peak_force_N": {k: float(F[:, j].max()) for j, k in enumerate(self.links)}}
