"""Compiled time stepping of cable models whose constraints are linear in q and held by
prescribed frames (``cable_sim.solvers.fused`` builds their program; the Python stepper of
``generalized_alpha`` is the reference the tests compare with).

One call advances up to ``n`` steps: the generalized-alpha predictor, the frames' poses at
the new time (fixed, rotating with a swing or spin profile, or links of a robot driven by a
piecewise-polynomial trajectory through its forward kinematics), the constraint rows
``B(t) q - g(t)`` from them, and the modified-Newton iterations of ``cable_newton`` with the
factorization it is given.  It returns to Python when it needs a new factorization (mid-step,
with the iterate kept) or when a step fails (the Python stepper then halves it).
"""

import math

import numpy as np

from cable_sim.mechanics.jit import njit
from cable_sim.solvers._newton_kernels import cable_newton, predict

#: Return codes of ``run_steps``.
DONE, NEED_FACTOR, FAILED = 0, 1, 2


@njit
def axis_angle(x, y, z, angle, R):
    """Rotation about the unit axis (x, y, z) by ``angle`` (Rodrigues), into R (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    R[0, 0] = c + x * x * C
    R[0, 1] = x * y * C - z * s
    R[0, 2] = x * z * C + y * s
    R[1, 0] = y * x * C + z * s
    R[1, 1] = c + y * y * C
    R[1, 2] = y * z * C - x * s
    R[2, 0] = z * x * C - y * s
    R[2, 1] = z * y * C + x * s
    R[2, 2] = c + z * z * C


@njit
def profile_angle(kind, a, b, c, t):
    """Angle of a rotating frame's profile: 0 swing ``A 64 s^3 (1 - s)^3`` (a = A, b = T,
    c = t0), 1 spin-up to ``rate`` over ``ramp`` (a = rate, b = ramp); as ``frames.py``."""
    if kind == 0:
        s = (t - c) / b
        if s <= 0.0 or s >= 1.0:
            return 0.0
        u = 1.0 - s
        return 64.0 * a * s * s * s * u * u * u
    if t <= 0.0:
        return 0.0
    if b <= 0.0 or t >= b:
        return a * (t - 0.5 * b)
    s = t / b
    return a * b * (s ** 6 - 3.0 * s ** 5 + 2.5 * s ** 4)


@njit
def joint_positions(t, breaks, coef, cycle, repeat, last, out):
    """Joint positions at ``t`` of a repeating piecewise-polynomial trajectory, into out (J,)."""
    J = out.shape[0]
    if t >= cycle * repeat:
        for j in range(J):
            out[j] = last[j]
        return
    if t < 0.0:
        t = 0.0
    if repeat > 1:
        t = np.fmod(t, cycle)
    K = breaks.shape[0] - 1
    k = np.searchsorted(breaks, t, side="right") - 1
    if k < 0:
        k = 0
    if k > K - 1:
        k = K - 1
    s = t - breaks[k]
    for j in range(J):
        v = coef[5, k, j]
        for i in range(4, -1, -1):
            v = coef[i, k, j] + s * v
        out[j] = v


@njit
def link_poses(x, parent, origin, Ro, axis, jtype, col, base_p, base_R, P, R):
    """World poses of every link (topological order) at joint positions x: P (L, 3), R (L, 3, 3)."""
    L = parent.shape[0]
    Rj = np.empty((3, 3))
    Rq = np.empty((3, 3))
    for i in range(L):
        par = parent[i]
        if par < 0:
            for a in range(3):
                P[i, a] = base_p[a]
                for b in range(3):
                    s = 0.0
                    for k in range(3):
                        s += base_R[a, k] * Ro[i, k, b]
                    R[i, a, b] = s
            continue
        for a in range(3):                       # Rj = R_parent @ R_origin
            for b in range(3):
                s = 0.0
                for k in range(3):
                    s += R[par, a, k] * Ro[i, k, b]
                Rj[a, b] = s
        for a in range(3):                       # P = P_parent + R_parent @ origin
            s = P[par, a]
            for k in range(3):
                s += R[par, a, k] * origin[i, k]
            P[i, a] = s
        q = x[col[i]] if col[i] >= 0 else 0.0
        if jtype[i] == 1:                        # revolute: R = Rj @ rot(axis, q)
            axis_angle(axis[i, 0], axis[i, 1], axis[i, 2], q, Rq)
            for a in range(3):
                for b in range(3):
                    s = 0.0
                    for k in range(3):
                        s += Rj[a, k] * Rq[k, b]
                    R[i, a, b] = s
        else:
            for a in range(3):
                for b in range(3):
                    R[i, a, b] = Rj[a, b]
            if jtype[i] == 2:                    # prismatic: along Rj @ axis
                for a in range(3):
                    s = 0.0
                    for k in range(3):
                        s += Rj[a, k] * axis[i, k]
                    P[i, a] += s * q


@njit
def frame_poses(t, fkind, fp, fR, faxis, fp0, fprof, flink, foff, fRoff, robot, traj,
                P, R):
    """Poses of every frame at ``t``: P (F, 3), R (F, 3, 3) (kinds: 0 fixed, 1 rotating,
    2 a robot link with an offset)."""
    parent, origin, Ro, axis, jtype, col, base_p, base_R = robot
    breaks, coef, cycle, repeat, last = traj
    F = fkind.shape[0]
    L = parent.shape[0]
    have_links = False
    for f in range(F):
        if fkind[f] == 2:
            have_links = True
    LP = np.empty((max(L, 1), 3))
    LR = np.empty((max(L, 1), 3, 3))
    if have_links:
        x = np.empty(last.shape[0])
        joint_positions(t, breaks, coef, cycle, repeat, last, x)
        link_poses(x, parent, origin, Ro, axis, jtype, col, base_p, base_R, LP, LR)
    Rz = np.empty((3, 3))
    for f in range(F):
        k = fkind[f]
        if k == 0:
            for a in range(3):
                P[f, a] = fp[f, a]
                for b in range(3):
                    R[f, a, b] = fR[f, a, b]
        elif k == 1:
            th = profile_angle(int(fprof[f, 0]), fprof[f, 1], fprof[f, 2], fprof[f, 3], t)
            axis_angle(faxis[f, 0], faxis[f, 1], faxis[f, 2], th, Rz)
            for a in range(3):
                s = fp[f, a]
                for b in range(3):
                    s += Rz[a, b] * (fp0[f, b] - fp[f, b])
                    r = 0.0
                    for c in range(3):
                        r += Rz[a, c] * fR[f, c, b]
                    R[f, a, b] = r
                P[f, a] = s
        else:
            i = flink[f]
            for a in range(3):
                s = LP[i, a]
                for b in range(3):
                    s += LR[i, a, b] * foff[f, b]
                    r = 0.0
                    for c in range(3):
                        r += LR[i, a, c] * fRoff[f, c, b]
                    R[f, a, b] = r
                P[f, a] = s


@njit
def constraint_rows(P, R, B0, g0, bptr, bcols, trow, tcol, tframe, tkind, tcomp, tx, drow,
                    dframe, dcols, du, B, g):
    """``B q - g`` of every row at the frames' poses: constant rows from (B0, g0); target
    rows ``q[col] = (p + R x)[comp]`` (kind 0) or ``(R x)[comp]`` (kind 1); dot rows
    ``(R u) . q[cols] = 0``.  Only each row's columns ``bcols[bptr[i]:bptr[i + 1]]`` are
    written (B's other entries stay zero)."""
    m = B0.shape[0]
    for i in range(m):
        g[i] = g0[i]
        for p in range(bptr[i], bptr[i + 1]):
            B[i, bcols[p]] = B0[i, bcols[p]]
    for r in range(trow.shape[0]):
        f, a = tframe[r], tcomp[r]
        s = P[f, a] if tkind[r] == 0 else 0.0
        for b in range(3):
            s += R[f, a, b] * tx[r, b]
        g[trow[r]] = s
        B[trow[r], tcol[r]] = 1.0
    for r in range(drow.shape[0]):
        f = dframe[r]
        for a in range(3):
            s = 0.0
            for b in range(3):
                s += R[f, a, b] * du[r, b]
            B[drow[r], dcols[r, a]] = s


@njit
def run_steps(n, h, t, q, v, a, abar, lam, q1, v1, a1, b1, l1, out_t, out_q, out_v, out_lam,
              out_fc, fc_rows, fc_cols, resume, it0, prev0, refreshed0, factors, have_lu, Mb,
              loads, kind, floats, ints, tau, coeffs, tols, max_iter, refresh_theta, frames,
              robot, traj, rows, B, g, stats):
    """Advance up to ``n`` steps of size ``h`` from the state (t, q, v, a, abar, lam), in
    place, writing each accepted step into ``out_*`` (rows 0 ..).  ``out_fc`` gets each
    constraint's generalized forces ``-B^T lam`` on its own coordinates: entry ``e`` is the
    column ``fc_cols[e]`` summed over the rows ``fc_rows[e, 0] .. fc_rows[e, 1]``.

    (q1, v1, a1, b1, l1) is the iterate of the step being solved.  ``resume`` continues the
    step whose iterate they hold, after a new factorization (``it0``, ``prev0``,
    ``refreshed0`` from the interrupted attempt).  Returns ``(code, steps done, t, it,
    prev)``: DONE; NEED_FACTOR (factorize at the iterate, then resume); FAILED (the state
    arrays hold the last accepted step; the step from it failed, ``it`` its Newton code).
    ``factors`` are ``(lu, piv, pos, kl, ku)`` (``linear.Factorization.kernel_args``), ``Mb``
    the mass matrix's scalar band (``Model.M_band``).  ``stats`` (2,) accumulates Newton
    iterations and the largest accepted |phi|.
    """
    am, beta, gamma, ck, bp, cv, ca = coeffs
    tol, phi_tol = tols
    fkind, fp, fR, faxis, fp0, fprof, flink, foff, fRoff = frames
    B0, g0, bptr, bcols, trow, tcol, tframe, tkind, tcomp, tx, drow, dframe, dcols, du = rows
    lu, piv, pos, kl, ku = factors
    F = fkind.shape[0]
    P = np.empty((max(F, 1), 3))
    R = np.empty((max(F, 1), 3, 3))
    nq, nl = q.shape[0], lam.shape[0]
    done = 0
    while done < n:
        t1 = t + h
        if resume:
            it, prev, refreshed = it0, prev0, refreshed0
            resume = False
        else:
            pq, pv, pa, pb = predict(q, v, a, abar, h, am, beta, gamma)
            for i in range(nq):
                q1[i], v1[i], a1[i], b1[i] = pq[i], pv[i], pa[i], pb[i]
            for i in range(nl):
                l1[i] = lam[i]
            it, prev, refreshed = 0, 0.0, False
        frame_poses(t1, fkind, fp, fR, faxis, fp0, fprof, flink, foff, fRoff, robot, traj,
                    P, R)
        constraint_rows(P, R, B0, g0, bptr, bcols, trow, tcol, tframe, tkind, tcomp, tx, drow,
                        dframe, dcols, du, B, g)
        if not have_lu:
            return NEED_FACTOR, done, t, it, prev
        code, it_new, err, phimax = cable_newton(
            q1, v1, a1, b1, l1, Mb, loads, B, bptr, bcols, g, kind, floats, ints, tau, lu,
            piv, pos, kl, ku, ck, bp, cv, ca, tol, phi_tol, max_iter, refreshed, it, prev,
            refresh_theta)
        stats[0] += it_new - it
        if code == 1:
            return NEED_FACTOR, done, t, it_new, err
        if code != 0:
            return FAILED, done, t, code, err
        t = t1
        for i in range(nq):
            q[i], v[i], a[i], abar[i] = q1[i], v1[i], a1[i], b1[i]
            out_q[done, i] = q1[i]
            out_v[done, i] = v1[i]
        for i in range(nl):
            lam[i] = l1[i]
            out_lam[done, i] = l1[i]
        for e in range(fc_cols.shape[0]):
            s = 0.0
            for i in range(fc_rows[e, 0], fc_rows[e, 1]):
                s += l1[i] * B[i, fc_cols[e]]
            out_fc[done, e] = -s
        out_t[done] = t1
        if phimax > stats[1]:
            stats[1] = phimax
        done += 1
    return DONE, done, t, 0, 0.0
