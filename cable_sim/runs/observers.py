"""Observers of a run: the tip history, quantities at points of interest, joint reactions.

Each is a callable ``observer(sim, state)`` (see ``simulate``).  Reactions follow this sign
convention: the force and torque a joint applies to its child (the cable node for clamps
and brackets, the child link for robot joints), world frame, torques about the child's
attachment point.  A driving constraint's reaction about its axis is the torque the
robot's motor must supply.
"""

from dataclasses import dataclass

import numpy as np

from cable_sim.mechanics.constraints.dot import Anchor
from cable_sim.mechanics.constraints.reactions import reaction_from_forces
from cable_sim.mechanics.frames import cross
from cable_sim.mechanics.strain import QUANTITIES, PointEvaluator


@dataclass
class StateBlock:
    """States of consecutive steps: ``t`` (B,), ``q`` and ``v`` (B, n), ``lam`` (B, m), and
    the constraints' generalized forces ``fc`` (B, model.n_forces) where known
    (``Model.constraint_forces``)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    lam: np.ndarray
    fc: np.ndarray = None

    def select(self, keep):
        """The states where the boolean mask ``keep`` (B,) is set."""
        return StateBlock(self.t[keep], self.q[keep], self.v[keep], self.lam[keep],
                          None if self.fc is None else self.fc[keep])

    def with_forces(self, model):
        """The block with its constraints' forces, computed state by state when it has none
        (``Model.constraint_forces``)."""
        if self.fc is not None:
            return self
        fc = np.array([model.constraint_forces(self.q[k], self.t[k], self.lam[k])
                       for k in range(len(self.t))]).reshape(len(self.t), -1)
        return StateBlock(self.t, self.q, self.v, self.lam, fc)

    def rows(self):
        """The block's states one by one (``cable_sim.solvers.generalized_alpha.State``-like)."""
        from cable_sim.solvers.generalized_alpha import State
        for k in range(len(self.t)):
            yield State(float(self.t[k]), self.q[k], self.v[k], None, None, self.lam[k])


def observe(observer, sim, block):
    """Hand a block of states to an observer: its ``observe(sim, block)`` when it has one
    (batched over the block), else its ``__call__`` state by state."""
    batch = getattr(observer, "observe", None)
    if batch is not None:
        batch(sim, block)
    else:
        for state in block.rows():
            observer(sim, state)


class History:
    """The time and the tip position (world, m) at every output step."""

    def __init__(self):
        self.t, self.tip = [], []

    def __call__(self, sim, state):
        self.t.append(state.t)
        self.tip.append(sim.tip(state.q))

    def observe(self, sim, block):
        """A block of states at once."""
        i = sim.tip_index
        self.t.extend(block.t.tolist())
        self.tip.extend(block.q[:, i: i + 3])

    def columns(self):
        """Column name -> 1-D array, in CSV order."""
        tip = np.array(self.tip).reshape(-1, 3)
        return {"t": np.array(self.t), "tip_x": tip[:, 0], "tip_y": tip[:, 1],
                "tip_z": tip[:, 2]}


class PointRecorder:
    """Every counted quantity at the points of interest.

    Parameters
    ----------
    cable : cable_sim.mechanics.cable.Cable
    points : list of cable_sim.mechanics.strain.Point
    every_step : bool
        Record at every step (the fatigue count), not only at output steps.
    recovery : False, "midpoint" or "reaction"
        How the strain at the points is recovered (``PointEvaluator``).
    model : cable_sim.mechanics.model.Model
        Needed for ``"reaction"`` (the supports' multipliers).
    """

    def __init__(self, cable, points, every_step=False, recovery=False, model=None):
        self.cable, self.points = cable, list(points)
        self.every_step = every_step
        self.evaluator = PointEvaluator(cable, self.points, recovery, model)
        self.t, self.values = [], {k: [] for k in QUANTITIES}

    def evaluate(self, q):
        """Strain tensors (P, 3, 3), stresses (P, 3, 3) and quantities at coordinates q."""
        return self.evaluator.evaluate(q)

    def __call__(self, sim, state):
        _, _, qty = self.evaluator.evaluate(state.q, state.lam, state.v, state.t,
                                            tensors=False)
        self.t.append(state.t)
        for k, v in qty.items():
            self.values[k].append(v[None, :])

    def observe(self, sim, block):
        """A block of states at once (the strain of every point and step in a few products)."""
        _, _, qty = self.evaluator.evaluate(block.q, block.lam, block.v, block.t, block.fc,
                                            tensors=False)
        self.t.extend(block.t.tolist())
        for k, v in qty.items():
            self.values[k].append(v)

    def series(self, quantity):
        """History of one quantity, shape (n_steps, P)."""
        vals = self.values[quantity]
        if not vals:
            return np.zeros((0, len(self.points)))
        return np.concatenate(vals).reshape(len(self.t), len(self.points))

    def columns(self, quantities=None):
        """history.csv columns ``<quantity>:<point>``."""
        out = {}
        for k in quantities or QUANTITIES:
            s = self.series(k)
            for j, p in enumerate(self.points):
                out[f"{k}:{p.name}"] = s[:, j]
        return out


class ReactionRecorder:
    """Peak reaction force and torque of every joint over the run (its ``role`` says what
    the reaction is: a cable end's holder, a clip or guide, a robot joint with or without a
    drive), and their histories with components in the joint's frame (``columns``): the
    child link's frame for robot joints, the holding link's for clamps and brackets, the
    hold frame (tangent, width, height) for clips and guides."""

    def __init__(self, sim):
        md = sim.model
        self.rows = {}
        r = 0
        for c in md.constraints:
            self.rows[id(c)] = slice(r, r + c.m)
            r += c.m
        self.parts = sim.robot
        self.springs = list(sim.route.springs) if sim.route is not None else []
        self.peaks = {}
        self.t, self.local = [], {}

    def _peak(self, name, F, tau, drive=None, R=None):
        """Raise a joint's peaks by the largest of one state's (F (3,)) or a block's
        (F (T, 3)) loads, and record its components in the frame ``R`` ((3, 3) or
        (T, 3, 3); None: world)."""
        p = self.peaks.setdefault(name, {"peak_force_N": 0.0, "peak_torque_Nm": 0.0})
        p["peak_force_N"] = max(p["peak_force_N"], float(np.max(np.linalg.norm(F, axis=-1))))
        p["peak_torque_Nm"] = max(p["peak_torque_Nm"],
                                  float(np.max(np.linalg.norm(tau, axis=-1))))
        if drive is not None:
            p["peak_drive_torque"] = max(p.get("peak_drive_torque", 0.0),
                                         float(np.max(np.abs(drive))))
        if R is not None:
            F = np.einsum("...ji,...j->...i", R, F)
            tau = np.einsum("...ji,...j->...i", R, tau)
        loc = np.concatenate([F, tau], axis=-1).reshape(-1, 6)
        for k, v in zip(COMPONENTS, loc.T):
            key = f"peak_{k}"
            p[key] = max(p.get(key, 0.0), float(np.max(np.abs(v))))
        self.local.setdefault(name, []).append(loc)

    def _frame(self, link, q, t):
        """The holding link's rotation at one state ((3, 3)) or a block's ((T, 3, 3))."""
        pr = self.parts
        if pr is None or not link or link == "ground":
            return None
        a = pr.anchor(link)
        if np.ndim(t) == 0:
            return a.rotation(q, t)
        if a.kind == "body":
            return np.swapaxes(q[:, a.offset + 3: a.offset + 12].reshape(-1, 3, 3), 1, 2)
        if hasattr(a.frame, "angular_many"):  # a driven link: one batched kinematics
            return a.frame.angular_many(np.asarray(t, float))[0]
        return np.array([a.rotation(q[k], t[k]) for k in range(len(t))])

    def __call__(self, sim, state):
        q, t, lam = state.q, state.t, state.lam
        self._record(sim, q, t, sim.model.constraint_forces(q, t, lam), lam, state.v)

    def observe(self, sim, block):
        """A block of states at once (the constraints' forces of the compiled loop, or of
        each state; the robot's kinematics and inverse dynamics at all its times in a few
        batched products; a routed scene's clips, guides and springs state by state)."""
        block = block.with_forces(sim.model)
        if self.parts is None or self.parts.kin.fixed:
            self._record(sim, block.q, block.t, block.fc, block.lam, block.v)
            return
        for k, st in enumerate(block.rows()):  # a live trajectory: one time at a time
            self._record(sim, st.q, st.t, block.fc[k], st.lam, st.v)

    def _record(self, sim, q, t, fc, lam, v):
        """Peaks and components of one state (q (n,), t float) or a block (q (T, n), t
        (T,)); ``fc`` the constraints' forces (``Model.constraint_forces``), ``lam`` their
        multipliers."""
        md = sim.model
        self.t.extend(np.atleast_1d(t).tolist())
        link_loads = {}

        def load_link(link, F, tau, here):
            # the link feels the opposite of the cable's load, at the cable point; loads of
            # several attachments are summed about the first one's point
            if not link or link == "ground":
                return
            fe, pe, te = link_loads.get(link, (np.zeros_like(F), here.copy(), np.zeros_like(F)))
            link_loads[link] = (fe - F, pe, te - tau + cross(here - pe, -F))

        for c in md.constraints:
            role = c.role
            rows, sl = md.force_slices[id(c)]
            if role.kind in ("clamp", "bracket"):
                node = role.node
                here = q[..., node: node + 3]
                F, tau = reaction_from_forces(c, q, fc[..., sl], Anchor.of_node(sim.cable, node),
                                              here)
                self._peak(c.name, F, tau, R=self._frame(role.link, q, t))
                load_link(role.link, F, tau, here)
            elif role.kind in ("clip", "guide"):
                F, tau = _each(c.reaction, q, t, lam[..., rows])
                self._peak(c.name, F, tau, R=_each(c.hold_rotation, q, t))
                load_link(role.link, F, tau, _each(c.anchor_point, q, t))
            elif role.kind == "joint":
                child = role.child
                T = np.broadcast_to(t, q.shape[:-1])
                one = q.ndim == 1
                point = (child.position(q, t) if one else
                         np.array([child.position(q[k], T[k]) for k in range(len(q))]))
                R = (child.rotation(q, t) if one else
                     np.array([child.rotation(q[k], T[k]) for k in range(len(q))]))
                F, tau = reaction_from_forces(c, q, fc[..., sl], child, point)
                self._peak(c.name, F, tau, -lam[..., rows][..., -1] if role.drive else None,
                           R=R)
        for sp in self.springs:
            if sp.link:
                F, here = _each(lambda q1, t1, v1, sp=sp: sp.link_load(q1, v1, t1), q, t, v)
                load_link(sp.link, F, np.zeros_like(F), here)
        pr = self.parts
        if pr is not None:
            if any(pr.prescribed[n] for n in pr.robot.order if pr.robot.links[n].parent):
                states = pr.kin(t) if np.ndim(t) == 0 else pr.kin_many(t)
                out = pr.robot.joint_torques(states, pr.gravity, link_loads)
                for jn, (F, M, drive) in out.items():
                    link = pr.robot.joints.get(jn)
                    if link is not None and pr.prescribed.get(link, False):
                        self._peak(jn, F, M, drive, R=states[link].R)

    def summary(self):
        """Joint name -> peak force (N) and torque (N m), the peak magnitude of each
        component in the joint's frame, and the drive torque where driven."""
        return self.peaks

    def columns(self):
        """``reaction:<joint>:<fx|fy|fz|tx|ty|tz>`` histories, N and N m, joint frame."""
        out = {}
        for name, rows in self.local.items():
            A = np.concatenate(rows)
            if len(A) != len(self.t):
                continue
            for k, col in zip(COMPONENTS, A.T):
                out[f"reaction:{name}:{k.split('_')[0]}"] = col
        return out


def _each(fn, q, t, *more):
    """``fn(q, t, *more)`` of one state, or of each state of a block (q (T, n), t (T,),
    ``more`` (T, ...)) stacked: the holds whose reactions take one state at a time."""
    if np.ndim(q) == 1:
        return fn(q, t, *more)
    out = [fn(q[k], t[k], *(m[k] for m in more)) for k in range(len(q))]
    if isinstance(out[0], tuple):
        return tuple(np.array(x) for x in zip(*out))
    return np.array(out)


#: Reaction components in the joint frame, with units (summary keys ``peak_<component>``).
COMPONENTS = ("fx_N", "fy_N", "fz_N", "tx_Nm", "ty_Nm", "tz_Nm")


#: Principal strain beyond which the St. Venant-Kirchhoff material's answers are no longer
#: small-strain ones: the summary and the batch table flag the run.
SMALL_STRAIN = 0.1


class StrainGuard:
    """The largest principal Green-Lagrange strain in the cable (top and bottom surface of
    every element at both ends and the middle), checked against ``solver.max_strain``.

    The St. Venant-Kirchhoff material is a small-strain model (large rotations, small
    strains): above ``SMALL_STRAIN`` the summary warns; past the limit its answers are
    meaningless (it turns unstable in compression at -1/3: a compressed cable can even turn
    inside out), so the run stops with a ``SolverError`` naming the time, the point and the
    strain.  ``peak`` keeps the largest value seen (the summary's ``peak_strain``).
    """

    every_step = False

    def __init__(self, cable, limit, check_every=10):
        from cable_sim.mechanics.strain import Point
        h = 2.0 * cable.element.section.extent_z
        self.points = [Point(f"elem{e + 1}_{side}@xi={xi:g}", e, xi, 0.0, z)
                       for e in range(cable.n_elements) for xi in (0.0, 0.5, 1.0)
                       for side, z in (("top", 0.5 * h), ("bottom", -0.5 * h))]
        self.evaluator = PointEvaluator(cable, self.points)
        self.limit, self.check_every = limit, check_every
        self.peak = {"value": 0.0, "point": self.points[0].name, "t": 0.0, "limit": limit,
                     "small_strain_limit": SMALL_STRAIN}
        self._calls = 0

    def __call__(self, sim, state, force=False):
        self._calls += 1
        if not force and (self._calls - 1) % self.check_every:
            return
        self._check(state.q[None], np.array([state.t]))

    def observe(self, sim, block, force=False):
        """Every ``check_every``-th state of a block (and its last with ``force``)."""
        k = np.arange(self._calls, self._calls + len(block.t))
        self._calls += len(block.t)
        sel = k % self.check_every == 0
        if force:
            sel[-1] = True
        if sel.any():
            self._check(block.q[sel], block.t[sel])

    def _principal(self, Q):
        """Largest |principal strain| (T, P) at the states Q (T, n)."""
        ev = self.evaluator
        if ev.fibre:
            # a beam element's strain tensor is diag(e, -nu e, -nu e): its principal strains
            # are the diagonal (eigvalsh returns exactly these for a diagonal matrix)
            _, _, qty = ev.evaluate(Q, tensors=False)
            e = qty["axial_strain"]
            return np.maximum(np.abs(e), np.abs(-ev.cable.element.material.poisson * e))
        eps, _, _ = ev.evaluate(Q)
        return np.abs(np.linalg.eigvalsh(eps)).max(axis=-1)

    def _check(self, Q, T):
        p_all = self._principal(Q)                                  # (T, P)
        first_bad = np.argwhere(~(p_all <= self.limit))
        if len(first_bad):
            k, j = first_bad[0]
        else:
            k, j = np.unravel_index(int(np.argmax(p_all)), p_all.shape)
        p, t = p_all[k], float(T[k])
        if not p[j] <= self.peak["value"]:
            self.peak.update(value=float(p[j]), point=self.points[j].name, t=t)
        if not p[j] <= self.limit:
            from cable_sim.solvers.errors import SolverError
            raise SolverError(
                f"t={t:.6g} s: strain {p[j]:.3g} at {self.points[j].name} is beyond "
                f"solver.max_strain = {self.limit:g}: the St. Venant-Kirchhoff cable is a "
                "small-strain model, so this run's results would be meaningless (a load or "
                "motion the cable cannot take; raise solver.max_strain only knowingly)")
