"""The compiled time loop: a model's frames and constraint rows as arrays, and the driver.

A model qualifies when the stepper's fused Newton path does (a cable with a compiled force
kernel, dense or banded algebra, linear constraints, no bodies or force elements) and every
constraint's rows are known here: clamps (``NodeClamp``) and brackets on prescribed frames
(``FrameBracket``), and node ties.  Frames: fixed, rotating about a fixed axis with a swing or
spin profile, or robot links driven by a trajectory's piecewise polynomials (``Trajectory``,
the live one of ``cable_sim.runs.live``) through
the robot's forward kinematics.  ``advance`` then runs many steps in one compiled call
(``_stepping_kernels.run_steps``); the per-step Python stepper is the reference it equals
(tested).
"""

import numpy as np

from cable_sim.mechanics.constraints.bracket import FrameBracket, NodeTie
from cable_sim.mechanics.constraints.clamp import NodeClamp
from cable_sim.mechanics.frames import (FixedFrame, RotatingFrame, SpinProfile,
                                        SwingProfile)
from cable_sim.mechanics.robot import LinkFrame
from cable_sim.solvers.errors import SolverError
from cable_sim.solvers.linear import NO_FACTORS, Factorization

_EMPTY_ROBOT = (np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3)),
                np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(3), np.eye(3))
_EMPTY_TRAJ = (np.zeros(2), np.zeros((6, 1, 0)), 1.0, 1, np.zeros(0))


class Unsupported(Exception):
    """A model part the compiled loop does not know (the per-step stepper runs it)."""


class Program:
    """The frames and constraint rows of a model as the compiled loop's arrays."""

    def __init__(self, model):
        self.frames_list, self._robot, self._traj = [], None, None
        m, n = model.m, model.n
        B0, g0 = np.zeros((m, n)), np.zeros(m)
        targets, dots = [], []
        r0 = 0
        for c in model.constraints:
            if isinstance(c, NodeClamp):
                f = self._frame(c.frame)
                if c.mode == "position_axis":
                    for a in range(3):
                        targets.append((r0 + a, c.cols[a], f, 0, a, c.c))
                    for k in range(2):
                        dots.append((r0 + 3 + k, f, c.cols[3:6], c.perp[k]))
                else:
                    for r in range(c.m):
                        vec, a = divmod(r, 3)
                        targets.append((r0 + r, c.cols[r], f, 0 if vec == 0 else 1, a,
                                        c._local[vec]))
            elif isinstance(c, FrameBracket):
                f = self._frame(c.anchor.frame)
                for a in range(3):
                    targets.append((r0 + a, c.cols[c._ir[a]], f, 0, a, c.point_local))
                for r, ((u, _), iv) in enumerate(zip(c.pairs, c._iv)):
                    dots.append((r0 + 3 + r, f, c.cols[iv], u))
            elif isinstance(c, NodeTie):
                B0[r0: r0 + c.m, c.cols] = c._B
                g0[r0: r0 + c.m] = c._g
            else:
                raise Unsupported(type(c).__name__)
            r0 += c.m
        self.rows = (B0, g0, model.B_ptr, model.B_cols,
                     np.array([t[0] for t in targets], np.int64),
                     np.array([t[1] for t in targets], np.int64),
                     np.array([t[2] for t in targets], np.int64),
                     np.array([t[3] for t in targets], np.int64),
                     np.array([t[4] for t in targets], np.int64),
                     np.array([t[5] for t in targets], float).reshape(-1, 3),
                     np.array([d[0] for d in dots], np.int64),
                     np.array([d[1] for d in dots], np.int64),
                     np.array([d[2] for d in dots], np.int64).reshape(-1, 3),
                     np.array([d[3] for d in dots], float).reshape(-1, 3))
        fr, fc = [], []
        for c in model.constraints:
            rows, _ = model.force_slices[id(c)]
            fr += [(rows.start, rows.stop)] * len(c.cols)
            fc += list(c.cols)
        self.fc_rows = np.array(fr, np.int64).reshape(-1, 2)
        self.fc_cols = np.array(fc, np.int64)
        self.frames = self._frame_arrays()
        self.robot = self._robot_arrays() if self._robot is not None else _EMPTY_ROBOT
        self.traj = self._traj_arrays() if self._traj is not None else _EMPTY_TRAJ

    def _frame(self, frame):
        for i, f in enumerate(self.frames_list):
            if f is frame:
                return i
        if isinstance(frame, LinkFrame):
            if not hasattr(frame.trajectory, "polynomial"):
                raise Unsupported(f"a trajectory without polynomials "
                                  f"({type(frame.trajectory).__name__})")
            if self._robot is None:
                self._robot, self._traj = frame.robot, frame.trajectory
            elif frame.robot is not self._robot or frame.trajectory is not self._traj:
                raise Unsupported("two robots")
        elif not isinstance(frame, (FixedFrame, RotatingFrame)):
            raise Unsupported(type(frame).__name__)
        if isinstance(frame, RotatingFrame) and not isinstance(frame.profile,
                                                               (SwingProfile, SpinProfile)):
            raise Unsupported(type(frame.profile).__name__)
        self.frames_list.append(frame)
        return len(self.frames_list) - 1

    def _frame_arrays(self):
        F = len(self.frames_list)
        kind = np.zeros(F, np.int64)
        p, R = np.zeros((F, 3)), np.tile(np.eye(3), (F, 1, 1))
        axis, p0, prof = np.zeros((F, 3)), np.zeros((F, 3)), np.zeros((F, 4))
        link, off, Roff = np.zeros(F, np.int64), np.zeros((F, 3)), np.tile(np.eye(3), (F, 1, 1))
        for i, fr in enumerate(self.frames_list):
            if isinstance(fr, FixedFrame):
                st = fr.state(0.0)
                p[i], R[i] = st.p, st.R
            elif isinstance(fr, RotatingFrame):
                kind[i] = 1
                p[i], R[i], axis[i], p0[i] = fr.pivot, fr.R0, fr.axis, fr.p0
                pr = fr.profile
                prof[i] = ((0, pr.A, pr.T, pr.t0) if isinstance(pr, SwingProfile)
                           else (1, pr.rate, pr.ramp, 0.0))
            else:
                kind[i] = 2
                link[i] = self._robot.order.index(fr.link)
                off[i], Roff[i] = fr.offset, fr.R_offset
        return kind, p, R, axis, p0, prof, link, off, Roff

    def _robot_arrays(self):
        rb, traj = self._robot, self._traj
        order = rb.order
        L = len(order)
        parent = np.full(L, -1, np.int64)
        origin, Ro = np.zeros((L, 3)), np.zeros((L, 3, 3))
        axis, jtype, col = np.zeros((L, 3)), np.zeros(L, np.int64), np.full(L, -1, np.int64)
        for i, name in enumerate(order):
            ln = rb.links[name]
            Ro[i] = ln.R_origin
            if ln.parent is None:
                continue
            parent[i] = order.index(ln.parent)
            origin[i], axis[i] = ln.origin, ln.axis
            if ln.joint_type != "fixed":
                if ln.joint not in traj.names:
                    raise Unsupported(f"undriven joint {ln.joint}")
                jtype[i] = 2 if ln.joint_type == "prismatic" else 1
                col[i] = traj.names.index(ln.joint)
        return parent, origin, Ro, axis, jtype, col, rb.base_origin.astype(float), np.eye(3)

    def refresh_trajectory(self):
        """Re-read the trajectory's polynomials (a live one grows as samples arrive)."""
        if self._traj is not None:
            self.traj = self._traj_arrays()

    def _traj_arrays(self):
        breaks, coef = self._traj.polynomial()
        return (np.ascontiguousarray(breaks), np.ascontiguousarray(coef),
                float(self._traj.cycle_time), int(self._traj.repeat),
                np.ascontiguousarray(self._traj.positions[-1], float))


def program_for(stepper):
    """The compiled loop's program of a stepper's model, or None (it steps in Python)."""
    if not stepper._fused:
        return None
    try:
        return Program(stepper.model)
    except Unsupported:
        return None


def advance(stepper, program, state, dt, n):
    """``n`` steps of ``dt`` from ``state``: the final state and the block of steps
    ``(t (n,), q (n, nq), v (n, nq), lam (n, m), fc (n, model.n_forces))`` (``fc``: the
    constraints' forces of every step).  A step the compiled Newton loop cannot
    converge is taken by the Python stepper (which halves it if it must); when that fails
    too, the ``SolverError`` carries the steps done (``partial``)."""
    from cable_sim.solvers import _stepping_kernels as _k   # numba: only a compiled run loads it
    from cable_sim.solvers.generalized_alpha import REFRESH_THETA, State
    st, md = stepper, stepper.model
    h = float(dt)
    beta, gamma, am, af = st.beta, st.gamma, st.am, st.af
    bp = (1.0 - am) / (beta * h * h * (1.0 - af))
    ck, cc = 1.0 / bp, gamma * h * (1.0 - af) / (1.0 - am)
    coeffs = (am, beta, gamma, ck, bp, gamma / (beta * h), 1.0 / (beta * h * h))
    tols = (st.tol, st.constraint_tol)
    kern = st._kernel
    nq, m = md.n, md.m
    out = (np.empty(n), np.empty((n, nq)), np.empty((n, nq)), np.empty((n, m)),
           np.empty((n, len(program.fc_cols))))
    q, v, a, abar, lam = (state.q.copy(), state.v.copy(), state.a.copy(), state.abar.copy(),
                          state.lam.copy())
    it_arrays = [np.empty(nq), np.empty(nq), np.empty(nq), np.empty(nq), np.empty(m)]
    B, g = np.zeros((m, nq)), np.empty(m)   # written on the rows' columns only
    stats = np.zeros(2)
    t, done, resume, it0, prev0, refreshed = state.t, 0, False, 0, 0.0, False
    while done < n:
        fact = st._fact
        have = (fact is not None and fact.kind != "sparse"
                and abs(h / st._fact_h - 1.0) <= 0.05)
        views = tuple(x[done:] for x in out)
        code, k, t, it, prev = _k.run_steps(
            n - done, h, t, q, v, a, abar, lam, *it_arrays, *views, program.fc_rows,
            program.fc_cols, resume, it0, prev0,
            refreshed, fact.kernel_args if have else NO_FACTORS, have, md.M_band, md.loads,
            kern.kind, kern.floats, kern.ints,
            md.cable.element.damping, coeffs, tols, st.max_iter, REFRESH_THETA,
            program.frames, program.robot, program.traj, program.rows, B, g, stats)
        done += k
        st.stats["steps"] += k
        if code == _k.DONE:
            break
        if code == _k.NEED_FACTOR:
            q1, v1, _, _, l1 = it_arrays
            A, _ = md.iteration_matrix(q1, v1, t + h, cm=1.0, ck=ck, cc=cc, lam=l1)
            st._fact, st._fact_h = Factorization(A), h
            st.stats["factorizations"] += 1
            resume, it0, prev0, refreshed = True, it, prev, True
            continue
        # the step from the last accepted state failed: the Python stepper halves it
        last = State(t, q, v, a, abar, lam)
        try:
            new = st.step(last, h)
            if not np.all(np.isfinite(new.q)):
                raise SolverError(f"non-finite coordinates at t={new.t:.6g} s")
        except SolverError as exc:  # the steps before it stand (a live run counts them)
            exc.partial = (last, tuple(x[:done] for x in out))
            raise
        t = new.t
        q, v, a, abar, lam = (new.q.copy(), new.v.copy(), new.a.copy(), new.abar.copy(),
                              new.lam.copy())
        for arr, val in zip(out, (t, q, v, lam, md.constraint_forces(q, t, lam))):
            arr[done] = val
        done += 1
        stats[1] = max(stats[1], st.last_phi)
        resume, refreshed = False, False
    st.stats["newton_iterations"] += int(stats[0])
    st.last_phi = float(stats[1])
    return State(t, q, v, a, abar, lam), out
