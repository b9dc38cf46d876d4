"""Compiled kernels: forward kinematics, the Jacobian and Levenberg-Marquardt.

Plain scalar loops over numpy arrays, compiled by numba when it is installed
(:mod:`robot._jit`); without numba the same functions run as Python.  They
work on the arm's *chain plan* (:meth:`robot.kinematics.SerialArm._chain`):

* ``M0`` (3, 4) and ``M`` (n, 3, 4): the constant parts of
  ``T = M0 J_1 M_1 ... J_n M_n``, ``J_i = Rz(theta_i) Tz(d_i)`` (base, link
  fixed parts and tool merged; the last row of each is 0 0 0 1);
* ``rev`` (n,) 1.0 for revolute, 0.0 for prismatic joints; ``off`` the joint
  offsets; ``dc`` the constant ``d`` of revolute and ``tc`` the constant
  ``theta`` of prismatic joints.

The frame just before ``J_i`` has joint *i*'s axis as its z-axis in both D-H
conventions (``M_{i-1}`` holds the next link's left part in the modified one),
which is all the geometric Jacobian needs.

Nothing here validates its arguments: the public functions in
:mod:`robot.kinematics` and :mod:`robot.ik` do.  The closed-form IK kernels
are in :mod:`robot._ik_kernels`.
"""

from __future__ import annotations

import math

import numpy as np

from ._numba import jit

PI = math.pi
TWO_PI = 2.0 * math.pi


# ------------------------------------------------------------------ forward kinematics
@jit
def fk_into(q, M0, M, rev, off, dc, tc, W):  # type: ignore[no-untyped-def]
    """Pose ``(3, 4)`` of ``T(q)`` written into ``W``."""
    for r in range(3):
        for c in range(4):
            W[r, c] = M0[r, c]
    for i in range(q.shape[0]):
        v = q[i] + off[i]
        if rev[i] > 0.5:
            th = v
            d = dc[i]
        else:
            th = tc[i]
            d = v
        c = math.cos(th)
        s = math.sin(th)
        for r in range(3):
            w0 = W[r, 0]
            w1 = W[r, 1]
            w2 = W[r, 2]
            x0 = c * w0 + s * w1
            x1 = c * w1 - s * w0
            w3 = W[r, 3] + d * w2
            W[r, 0] = x0 * M[i, 0, 0] + x1 * M[i, 1, 0] + w2 * M[i, 2, 0]
            W[r, 1] = x0 * M[i, 0, 1] + x1 * M[i, 1, 1] + w2 * M[i, 2, 1]
            W[r, 2] = x0 * M[i, 0, 2] + x1 * M[i, 1, 2] + w2 * M[i, 2, 2]
            W[r, 3] = w3 + x0 * M[i, 0, 3] + x1 * M[i, 1, 3] + w2 * M[i, 2, 3]


@jit
def fk_batch(Q, M0, M, rev, off, dc, tc, out):  # type: ignore[no-untyped-def]
    """``out[k] = T(Q[k])`` for ``Q (N, n)``, ``out (N, 4, 4)``."""
    W = np.empty((3, 4))
    for k in range(Q.shape[0]):
        fk_into(Q[k], M0, M, rev, off, dc, tc, W)
        for r in range(3):
            for c in range(4):
                out[k, r, c] = W[r, c]
        out[k, 3, 0] = 0.0
        out[k, 3, 1] = 0.0
        out[k, 3, 2] = 0.0
        out[k, 3, 3] = 1.0


# ------------------------------------------------------------------ pose error and Jacobian
@jit
def rot_error(Tt, W, e):  # type: ignore[no-untyped-def]
    """``e[3:6]`` = rotation vector of ``Rt R^T`` (as :func:`robot.transforms.angle_error`)."""
    e00 = Tt[0, 0] * W[0, 0] + Tt[0, 1] * W[0, 1] + Tt[0, 2] * W[0, 2]
    e01 = Tt[0, 0] * W[1, 0] + Tt[0, 1] * W[1, 1] + Tt[0, 2] * W[1, 2]
    e02 = Tt[0, 0] * W[2, 0] + Tt[0, 1] * W[2, 1] + Tt[0, 2] * W[2, 2]
    e10 = Tt[1, 0] * W[0, 0] + Tt[1, 1] * W[0, 1] + Tt[1, 2] * W[0, 2]
    e11 = Tt[1, 0] * W[1, 0] + Tt[1, 1] * W[1, 1] + Tt[1, 2] * W[1, 2]
    e12 = Tt[1, 0] * W[2, 0] + Tt[1, 1] * W[2, 1] + Tt[1, 2] * W[2, 2]
    e20 = Tt[2, 0] * W[0, 0] + Tt[2, 1] * W[0, 1] + Tt[2, 2] * W[0, 2]
    e21 = Tt[2, 0] * W[1, 0] + Tt[2, 1] * W[1, 1] + Tt[2, 2] * W[1, 2]
    e22 = Tt[2, 0] * W[2, 0] + Tt[2, 1] * W[2, 1] + Tt[2, 2] * W[2, 2]
    v0 = 0.5 * (e21 - e12)
    v1 = 0.5 * (e02 - e20)
    v2 = 0.5 * (e10 - e01)
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    c = 0.5 * (e00 + e11 + e22 - 1.0)
    ang = math.atan2(s, c)
    if c < -0.99 and ang > PI - 1e-3:  # near pi: the axis from the symmetric part S = (E + E^T) / 2 - c I
        s00, s11, s22 = e00 - c, e11 - c, e22 - c
        s01, s02, s12 = 0.5 * (e01 + e10), 0.5 * (e02 + e20), 0.5 * (e12 + e21)
        n0 = s00 * s00 + s01 * s01 + s02 * s02
        n1 = s01 * s01 + s11 * s11 + s12 * s12
        n2 = s02 * s02 + s12 * s12 + s22 * s22
        if n0 >= n1 and n0 >= n2:
            a0, a1, a2 = s00, s01, s02
        elif n1 >= n2:
            a0, a1, a2 = s01, s11, s12
        else:
            a0, a1, a2 = s02, s12, s22
        nrm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        sign = -1.0 if a0 * v0 + a1 * v1 + a2 * v2 < 0.0 else 1.0
        f = sign * ang / nrm
        e[3] = a0 * f
        e[4] = a1 * f
        e[5] = a2 * f
    elif s > 1e-12:
        f = ang / s
        e[3] = v0 * f
        e[4] = v1 * f
        e[5] = v2 * f
    else:
        e[3] = v0
        e[4] = v1
        e[5] = v2


@jit
def error_jacobian(q, Tt, M0, M, rev, off, dc, tc, W, e, J, O, Z):  # type: ignore[no-untyped-def]
    """Pose error ``e (6,)`` and geometric Jacobian ``J (6, n)`` (base frame) at ``q``; ``O, Z (n, 3)`` work space."""
    n = q.shape[0]
    for r in range(3):
        for c in range(4):
            W[r, c] = M0[r, c]
    for i in range(n):
        for r in range(3):
            O[i, r] = W[r, 3]
            Z[i, r] = W[r, 2]
        v = q[i] + off[i]
        if rev[i] > 0.5:
            th = v
            d = dc[i]
        else:
            th = tc[i]
            d = v
        c = math.cos(th)
        s = math.sin(th)
        for r in range(3):
            w0 = W[r, 0]
            w1 = W[r, 1]
            w2 = W[r, 2]
            x0 = c * w0 + s * w1
            x1 = c * w1 - s * w0
            w3 = W[r, 3] + d * w2
            W[r, 0] = x0 * M[i, 0, 0] + x1 * M[i, 1, 0] + w2 * M[i, 2, 0]
            W[r, 1] = x0 * M[i, 0, 1] + x1 * M[i, 1, 1] + w2 * M[i, 2, 1]
            W[r, 2] = x0 * M[i, 0, 2] + x1 * M[i, 1, 2] + w2 * M[i, 2, 2]
            W[r, 3] = w3 + x0 * M[i, 0, 3] + x1 * M[i, 1, 3] + w2 * M[i, 2, 3]
    px, py, pz = W[0, 3], W[1, 3], W[2, 3]
    e[0] = Tt[0, 3] - px
    e[1] = Tt[1, 3] - py
    e[2] = Tt[2, 3] - pz
    rot_error(Tt, W, e)
    for i in range(n):
        zx, zy, zz = Z[i, 0], Z[i, 1], Z[i, 2]
        if rev[i] > 0.5:
            rx, ry, rz = px - O[i, 0], py - O[i, 1], pz - O[i, 2]
            J[0, i] = zy * rz - zz * ry
            J[1, i] = zz * rx - zx * rz
            J[2, i] = zx * ry - zy * rx
            J[3, i] = zx
            J[4, i] = zy
            J[5, i] = zz
        else:
            J[0, i] = zx
            J[1, i] = zy
            J[2, i] = zz
            J[3, i] = 0.0
            J[4, i] = 0.0
            J[5, i] = 0.0


@jit
def jacob0_batch(Q, M0, M, rev, off, dc, tc, out):  # type: ignore[no-untyped-def]
    """Geometric Jacobians ``out (N, 6, n)`` of ``Q (N, n)``."""
    n = Q.shape[1]
    W = np.empty((3, 4))
    e = np.empty(6)
    O = np.empty((n, 3))
    Z = np.empty((n, 3))
    Tt = np.eye(4)
    for k in range(Q.shape[0]):
        error_jacobian(Q[k], Tt, M0, M, rev, off, dc, tc, W, e, out[k], O, Z)


# ------------------------------------------------------------------ Levenberg-Marquardt
@jit
def _solve_spd(A, b, x):  # type: ignore[no-untyped-def]
    """``x = A^-1 b`` for symmetric positive definite ``A`` (Cholesky, in place). False if not SPD."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= A[i, k] * A[j, k]
            A[i, j] = t / d
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= A[i, k] * x[k]
        x[i] = t / A[i, i]
    for i in range(n - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, n):
            t -= A[k, i] * x[k]
        x[i] = t / A[i, i]
    return True


@jit
def _converged(e, mask, tol_p, tol_r):  # type: ignore[no-untyped-def]
    for k in range(6):
        if mask[k] > 0.0 and abs(e[k]) > (tol_p if k < 3 else tol_r):
            return False
    return True


@jit
def _weighted_sq(e, w):  # type: ignore[no-untyped-def]
    E = 0.0
    for k in range(6):
        r = w[k] * e[k]
        E += r * r
    return E


@jit
def lm_search(Tt, q, M0, M, rev, off, dc, tc, w, mask, tol_p, tol_r, ilimit):  # type: ignore[no-untyped-def]
    """One LM search from ``q`` (updated in place): ``(converged, iterations, weighted residual^2)``.

    Minimises ``|w * e(q)|^2`` with ``(H + lam I) dq = g``, ``H = Jw^T Jw``,
    ``g = Jw^T (w e)``; ``lam`` adapts by the gain ratio of actual to
    predicted decrease (Nielsen: ``lam *= max(1/3, 1 - (2 rho - 1)^3)`` on a
    success, ``lam *= nu, nu *= 2`` on a failure).  Stops when every masked
    error component is within ``tol_p`` (position) or ``tol_r`` (rotation),
    when ``lam`` blows up (a stall: no descent left) or after ``ilimit``
    evaluations.
    """
    n = q.shape[0]
    W = np.empty((3, 4))
    e = np.empty(6)
    J = np.empty((6, n))
    e2 = np.empty(6)
    J2 = np.empty((6, n))
    H = np.empty((n, n))
    A = np.empty((n, n))
    g = np.empty(n)
    dq = np.empty(n)
    qn = np.empty(n)
    O = np.empty((n, 3))
    Z = np.empty((n, 3))
    error_jacobian(q, Tt, M0, M, rev, off, dc, tc, W, e, J, O, Z)
    E = _weighted_sq(e, w)
    lam = -1.0
    nu = 2.0
    it = 0
    while it < ilimit:
        if _converged(e, mask, tol_p, tol_r):
            return True, it, E
        hmax = 0.0
        for i in range(n):
            gi = 0.0
            for k in range(6):
                gi += w[k] * w[k] * J[k, i] * e[k]
            g[i] = gi
            for j in range(i, n):
                h = 0.0
                for k in range(6):
                    h += w[k] * w[k] * J[k, i] * J[k, j]
                H[i, j] = h
                H[j, i] = h
            if H[i, i] > hmax:
                hmax = H[i, i]
        if lam < 0.0:
            lam = 1e-3 * hmax if hmax > 0.0 else 1e-3
        accepted = False
        while it < ilimit:
            it += 1
            for i in range(n):
                for j in range(n):
                    A[i, j] = H[i, j]
                A[i, i] += lam
            if not _solve_spd(A, g, dq):
                lam *= nu
                nu *= 2.0
                continue
            pred = 0.0
            for i in range(n):
                qn[i] = q[i] + dq[i]
                pred += dq[i] * (lam * dq[i] + g[i])
            error_jacobian(qn, Tt, M0, M, rev, off, dc, tc, W, e2, J2, O, Z)
            En = _weighted_sq(e2, w)
            if En < E and pred > 0.0:
                rho = (E - En) / pred
                f = 2.0 * rho - 1.0
                lam *= max(1.0 / 3.0, 1.0 - f * f * f)
                if lam < 1e-300:
                    lam = 1e-300
                nu = 2.0
                for i in range(n):
                    q[i] = qn[i]
                for k in range(6):
                    e[k] = e2[k]
                    for i in range(n):
                        J[k, i] = J2[k, i]
                E = En
                accepted = True
                break
            lam *= nu
            nu *= 2.0
            if lam > 1e16 * (1.0 + hmax):
                return _converged(e, mask, tol_p, tol_r), it, E
        if not accepted:
            break
    return _converged(e, mask, tol_p, tol_r), it, E


@jit
def _fit_limits(q, ref, rev, lo, hi, out):  # type: ignore[no-untyped-def]
    """Revolute joints to the representative nearest ``ref``, moved into ``[lo, hi]`` if one is; False if not."""
    for i in range(q.shape[0]):
        v = q[i]
        if rev[i] > 0.5:
            v += TWO_PI * math.floor((ref[i] - v) / TWO_PI + 0.5)
            if v > hi[i]:
                v -= TWO_PI
            elif v < lo[i]:
                v += TWO_PI
        if v < lo[i] or v > hi[i]:
            return False
        out[i] = v
    return True


@jit
def _next_uniform(state):  # type: ignore[no-untyped-def]
    """Park-Miller minimal standard generator on floats (exact in float64): ``(new state, u in (0, 1))``.

    The same numbers compiled or not, and no global random state touched.
    """
    state = (16807.0 * state) % 2147483647.0
    return state, state / 2147483647.0


@jit
def lm_solve(Tt, q0, seeds, M0, M, rev, off, dc, tc, lo, hi, rlo, rhi, w, mask,  # type: ignore[no-untyped-def]
             tol_p, tol_r, ilimit, slimit, seed, joint_limits, start, out):
    """LM from ``q0``, then from each row of ``seeds``, then from random points in ``[rlo, rhi]``.

    Searches number ``start`` (0: from ``q0``; 1: skip it) to
    ``max(slimit, 1 + len(seeds)) - 1``; solutions are mapped to the
    representatives nearest ``q0``.  ``lo``/``hi`` are the
    joint limits with their slack.  Returns ``(ok, iterations, searches,
    smallest weighted residual^2)``; ``out`` holds the solution (or the best
    point found).
    """
    n = q0.shape[0]
    state = float(1 + (seed % 2147483646))
    q = np.empty(n)
    fit = np.empty(n)
    best = np.inf
    total = 0
    searches = max(slimit, 1 + seeds.shape[0])
    for a in range(start, searches):
        if a == 0:
            for i in range(n):
                q[i] = q0[i]
        elif a <= seeds.shape[0]:
            for i in range(n):
                q[i] = seeds[a - 1, i]
        else:
            for i in range(n):
                state, u = _next_uniform(state)
                q[i] = rlo[i] + (rhi[i] - rlo[i]) * u
        ok, it, E = lm_search(Tt, q, M0, M, rev, off, dc, tc, w, mask, tol_p, tol_r, ilimit)
        total += it
        if E < best:
            best = E
            for i in range(n):
                out[i] = q[i]
        if not ok:
            continue
        if not joint_limits:
            for i in range(n):
                out[i] = q[i]
            return True, total, a + 1, E
        if _fit_limits(q, q0, rev, lo, hi, fit):
            for i in range(n):
                out[i] = fit[i]
            return True, total, a + 1, E
    return False, total, searches, best


@jit
def lm_batch(T, Q0, M0, M, rev, off, dc, tc, lo, hi, rlo, rhi, w, mask,  # type: ignore[no-untyped-def]
             tol_p, tol_r, ilimit, slimit, seed, joint_limits, out, ok, iters, resid):
    """:func:`lm_solve` for every pose of ``T (m, 4, 4)`` from ``Q0 (m, n)``."""
    seeds = np.empty((0, Q0.shape[1]))
    for k in range(T.shape[0]):
        good, it, s, E = lm_solve(T[k], Q0[k], seeds, M0, M, rev, off, dc, tc, lo, hi, rlo, rhi, w, mask,
                                  tol_p, tol_r, ilimit, slimit, seed + k, joint_limits, 0, out[k])
        ok[k] = good
        iters[k] = it
        resid[k] = E
