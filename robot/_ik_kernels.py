"""Compiled kernels of the closed-form inverse kinematics: the one solver of each structure.

These are *the* closed forms of :mod:`robot.ik` (its docstring gives the
mathematics): :func:`wrist_solve` for spherical-wrist 6R arms and
:func:`scara_solve` for RRPR SCARAs solve one pose, :func:`closed_batch` runs
either over a stack of poses.  One pose and a stack go through the same
code, and there is no other copy: compiled by numba when it is installed
(:mod:`robot._numba`), plain Python otherwise (the same results, slower).

Each solver returns the number ``k`` of solutions within the joint limits it
wrote to ``cand``/``dist`` (nearest ``q0`` first, duplicates merged), or a
negative code saying why there is none, with the figures the message needs
in ``why`` (4 floats):

* :data:`BAD_POSE` -- not a valid transform (the caller's validator says why);
* :data:`OUT_OF_REACH` -- 6R: ``why = (wrist centre, its distance from the
  shoulder)`` of the last shoulder branch tried; SCARA: ``why[0]`` = radius
  from axis 1;
* :data:`OUT_OF_LIMITS` -- reachable, but no solution within the limits:
  ``why[:2] = (j, v)``, a joint ``j`` (or -1) and its value ``v`` (joint
  offset removed, before wrapping) in a rejected solution: for the 6R a wrist
  joint if one was rejected, else the shoulder or elbow joint that pruned a
  branch; for the SCARA the first rejected joint of the first elbow;
* :data:`INSIDE_OFFSET` -- 6R: ``why = (wrist centre, its radius)``, closer
  to axis 1 than the shoulder offset;
* :data:`NOT_VERTICAL` -- SCARA: ``why = (tool z axis, expected z)``.

Nothing here validates its arguments: :mod:`robot.ik` does.  The parameter
vectors ``P`` are built by the solvers' ``kernel_params``
(:mod:`robot.ik.sixr`, :mod:`robot.ik.scara`), tolerances included
(:mod:`robot.ik.base`).
"""

from __future__ import annotations

import math

import numpy as np

from ._numba import jit

__all__ = [
    "BAD_POSE", "INSIDE_OFFSET", "NOT_VERTICAL", "OUT_OF_LIMITS", "OUT_OF_REACH",
    "closed_batch", "pose_status", "scara_solve", "wrist_solve",
]

PI = math.pi
TWO_PI = 2.0 * math.pi

# codes returned instead of a count when there is no solution
BAD_POSE = -1
OUT_OF_REACH = -2
OUT_OF_LIMITS = -3
INSIDE_OFFSET = -4
NOT_VERTICAL = -5


@jit
def pose_status(T, tol):  # type: ignore[no-untyped-def]
    """0 for a valid pose (finite, last row 0 0 0 1, ``|R R^T - I| <= tol``, ``det R > 0``), else 1."""
    for r in range(4):
        for c in range(4):
            if not math.isfinite(T[r, c]):
                return 1
    if abs(T[3, 0]) > tol or abs(T[3, 1]) > tol or abs(T[3, 2]) > tol or abs(T[3, 3] - 1.0) > tol:
        return 1
    for a in range(3):
        for b in range(a, 3):
            d = T[a, 0] * T[b, 0] + T[a, 1] * T[b, 1] + T[a, 2] * T[b, 2] - (1.0 if a == b else 0.0)
            if abs(d) > tol:
                return 1
    det = (T[0, 0] * (T[1, 1] * T[2, 2] - T[1, 2] * T[2, 1]) - T[0, 1] * (T[1, 0] * T[2, 2] - T[1, 2] * T[2, 0])
           + T[0, 2] * (T[1, 0] * T[2, 1] - T[1, 1] * T[2, 0]))
    if det < 0.0:
        return 1
    return 0


@jit
def _flange(T, Binv, Tinv, F):  # type: ignore[no-untyped-def]
    """``F (3, 4) = (Binv @ T @ Tinv)[:3]``."""
    X = np.empty((3, 4))
    for r in range(3):
        for c in range(4):
            X[r, c] = Binv[r, 0] * T[0, c] + Binv[r, 1] * T[1, c] + Binv[r, 2] * T[2, c] + Binv[r, 3] * T[3, c]
    for r in range(3):
        for c in range(4):
            F[r, c] = X[r, 0] * Tinv[0, c] + X[r, 1] * Tinv[1, c] + X[r, 2] * Tinv[2, c] + (X[r, 3] if c == 3 else 0.0)


@jit
def _wrap(th, j, off, q0, lo, hi):  # type: ignore[no-untyped-def]
    """Joint ``j``'s representative nearest ``q0`` in range, else nearest mid-range, else NaN."""
    v = th - off[j]
    dv = q0[j] - v
    if dv > PI or dv < -PI:
        v += TWO_PI * math.floor(dv / TWO_PI + 0.5)
    if v < lo[j] or v > hi[j]:
        v += TWO_PI * math.floor((0.5 * (lo[j] + hi[j]) - v) / TWO_PI + 0.5)
        if v < lo[j] or v > hi[j]:
            return np.nan
    return v


@jit
def _keep(cand, dist, k, q, d, dup_tol):  # type: ignore[no-untyped-def]
    """Insert ``q`` with distance ``d`` into the sorted ``cand[:k]`` unless it duplicates one; new ``k``."""
    n = q.shape[0]
    for i in range(k):
        if abs(dist[i] - d) <= 1e-6 * (1.0 + d):
            same = True
            for j in range(n):
                if abs(cand[i, j] - q[j]) > dup_tol:
                    same = False
                    break
            if same:
                return k
    pos = k
    while pos > 0 and dist[pos - 1] > d:
        dist[pos] = dist[pos - 1]
        for j in range(n):
            cand[pos, j] = cand[pos - 1, j]
        pos -= 1
    dist[pos] = d
    for j in range(n):
        cand[pos, j] = q[j]
    return k + 1


@jit
def wrist_solve(T, q0, P, off, lo, hi, Binv, Tinv, rot_tol, cand, dist, nearest, why):  # type: ignore[no-untyped-def]
    """All solutions of a spherical-wrist 6R arm within limits, nearest ``q0`` first.

    (One straight-line kernel of ~150 lines: split, it would pass some twenty
    scalars between the pieces for every branch.)

    With ``nearest`` only the nearest one (``k`` is then 1): a branch whose
    first three joints are already farther from ``q0`` than the best solution
    so far skips its wrist.

    ``P`` = (sa1..sa6, ca1..ca6, a1, a2, L3, d1, d6, Dp, e, psi, s23, c23,
    reach_tol, sing_tol, dup_tol, shoulder_tol).  Returns the count ``k``
    (rows of ``cand``/``dist`` filled) or a negative code, with ``why``
    filled as the module docstring says.
    """
    # Long by design: one straight-line numba kernel; split, it would pass some twenty values between the pieces.
    if pose_status(T, rot_tol) != 0:
        return BAD_POSE
    F = np.empty((3, 4))
    _flange(T, Binv, Tinv, F)
    sa1, s4, s5, s6 = P[0], P[3], P[4], P[5]
    ca1, c6 = P[6], P[11]
    a1, a2, L3, d1, d6, Dp, e, psi, s23, c23 = P[12], P[13], P[14], P[15], P[16], P[17], P[18], P[19], P[20], P[21]
    reach_tol, sing_tol, dup_tol, shoulder_tol = P[22], P[23], P[24], P[25]
    wx = F[0, 3] - d6 * (F[0, 1] * s6 + F[0, 2] * c6)
    wy = F[1, 3] - d6 * (F[1, 1] * s6 + F[1, 2] * c6)
    wz = F[2, 3] - d6 * (F[2, 1] * s6 + F[2, 2] * c6)
    n0, n1, n2 = F[0, 0], F[1, 0], F[2, 0]
    b0 = -F[0, 1] * s6 + F[0, 2] * c6
    b1 = -F[1, 1] * s6 + F[1, 2] * c6
    b2 = -F[2, 1] * s6 + F[2, 2] * c6
    r = math.hypot(wx, wy)
    why[0], why[1], why[2], why[3] = wx, wy, wz, r
    if r < abs(Dp) * (1.0 - reach_tol) - shoulder_tol:
        return INSIDE_OFFSET
    # theta1 and its cos / sin (from those of phi and asin(Dp / r): no trig beyond the two angles)
    th1s = np.empty(2)
    c1s = np.empty(2)
    s1s = np.empty(2)
    if r < shoulder_tol * (abs(a2) + L3):  # shoulder singularity: keep q0's theta1
        th1s[0] = q0[0] + off[0]
        th1s[1] = th1s[0] + PI
        c1s[0] = math.cos(th1s[0])
        s1s[0] = math.sin(th1s[0])
        c1s[1] = -c1s[0]
        s1s[1] = -s1s[0]
    else:
        phi = math.atan2(wy, wx)
        x = max(-1.0, min(1.0, Dp / r))
        asn = math.asin(x)
        th1s[0] = phi + asn
        th1s[1] = phi + PI - asn
        cp, sp = wx / r, wy / r
        ca_ = math.sqrt(max(0.0, 1.0 - x * x))
        c1s[0] = cp * ca_ - sp * x
        s1s[0] = sp * ca_ + cp * x
        c1s[1] = -(cp * ca_ + sp * x)
        s1s[1] = -(sp * ca_ - cp * x)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    k = 0
    reached = False
    q = np.empty(6)
    pruned_j, pruned_v, bad_j, bad_v = -1, 0.0, -1, 0.0
    for b1_ in range(2):
        th1 = th1s[b1_]
        c1 = c1s[b1_]
        s1 = s1s[b1_]
        x1 = c1 * wx + s1 * wy - a1
        y1 = sa1 * (wz - d1)
        cg = (x1 * x1 + y1 * y1 - a2 * a2 - L3 * L3) / (2.0 * a2 * L3)
        if abs(cg) > 1.0 + reach_tol:
            why[3] = math.hypot(x1, y1)
            continue
        reached = True
        cg = max(-1.0, min(1.0, cg))
        q1 = _wrap(th1, 0, off, q0, lo, hi)
        if math.isnan(q1):
            if pruned_j < 0:
                pruned_j, pruned_v = 0, th1 - off[0]
            continue
        p01, p11, p02, p12 = -s1 * ca1, c1 * ca1, s1 * sa1, -c1 * sa1
        u0 = c1 * b0 + s1 * b1
        u1 = p01 * b0 + p11 * b1 + sa1 * b2
        u2 = p02 * b0 + p12 * b1 + ca1 * b2
        v0 = c1 * n0 + s1 * n1
        v1 = p01 * n0 + p11 * n1 + sa1 * n2
        v2 = p02 * n0 + p12 * n1 + ca1 * n2
        base_ang = math.atan2(y1, x1)
        rb = math.hypot(x1, y1)
        cb, sb = (x1 / rb, y1 / rb) if rb > 0.0 else (1.0, 0.0)
        acg = math.acos(cg)
        sgabs = math.sqrt(max(0.0, 1.0 - cg * cg))
        for sg in (1.0, -1.0):
            g = sg * acg
            sing_, cosg = sg * sgabs, cg
            # th2 = base_ang - fi, fi = atan2(L3 sin g, a2 + L3 cos g)
            fy, fx = L3 * sing_, a2 + L3 * cosg
            rf = math.hypot(fx, fy)
            cf, sf = (fx / rf, fy / rf) if rf > 0.0 else (1.0, 0.0)
            th2 = base_ang - math.atan2(fy, fx)
            th3 = e * (g - psi)
            q2 = _wrap(th2, 1, off, q0, lo, hi)
            q3 = _wrap(th3, 2, off, q0, lo, hi)
            if math.isnan(q2) or math.isnan(q3):
                if pruned_j < 0:
                    pruned_j, pruned_v = (1, th2 - off[1]) if math.isnan(q2) else (2, th3 - off[2])
                continue
            d123 = (q1 - q0[0]) * (q1 - q0[0]) + (q2 - q0[1]) * (q2 - q0[1]) + (q3 - q0[2]) * (q3 - q0[2])
            if nearest and k > 0 and d123 >= dist[0]:
                continue
            # t = th2 + e th3 = base_ang - fi + g - psi (e = +-1): cos / sin by angle sums
            c2 = cb * cf + sb * sf
            s2 = sb * cf - cb * sf
            c3 = cosg * cpsi + sing_ * spsi
            s3 = sing_ * cpsi - cosg * spsi
            ct = c2 * c3 - s2 * s3
            st = s2 * c3 + c2 * s3
            q01, q11, q02, q12 = -st * c23, ct * c23, st * s23, -ct * s23
            m02 = ct * u0 + st * u1
            m12 = q01 * u0 + q11 * u1 + s23 * u2
            m22 = q02 * u0 + q12 * u1 + c23 * u2
            m00 = ct * v0 + st * v1
            m10 = q01 * v0 + q11 * v1 + s23 * v2
            m20 = q02 * v0 + q12 * v1 + c23 * v2
            c5 = -s4 * s5 * m22
            sin5 = math.hypot(m02, m12)
            if sin5 < sing_tol:
                th4 = q0[3] + off[3]
                th5 = math.atan2(0.0, c5)
                c4 = math.cos(th4)
                sn4 = math.sin(th4)
                cc5 = math.cos(th5)
                ss5 = 0.0
            else:
                th4 = math.atan2(s5 * m12, s5 * m02)
                th5 = math.atan2(sin5, c5)
                c4 = s5 * m02 / sin5
                sn4 = s5 * m12 / sin5
                h5 = math.hypot(sin5, c5)
                cc5 = c5 / h5
                ss5 = sin5 / h5
            n00 = cc5 * (c4 * m00 + sn4 * m10) + s4 * ss5 * m20
            n10 = s4 * s5 * (sn4 * m00 - c4 * m10)
            th6 = math.atan2(n10, n00)
            for flip in range(2):
                if flip == 0:
                    t4, t5, t6 = th4, th5, th6
                else:
                    t4, t5, t6 = th4 + PI, -th5, th6 + PI
                q4 = _wrap(t4, 3, off, q0, lo, hi)
                q5 = _wrap(t5, 4, off, q0, lo, hi)
                q6 = _wrap(t6, 5, off, q0, lo, hi)
                if math.isnan(q4) or math.isnan(q5) or math.isnan(q6):
                    if bad_j < 0:
                        if math.isnan(q4):
                            bad_j, bad_v = 3, t4 - off[3]
                        elif math.isnan(q5):
                            bad_j, bad_v = 4, t5 - off[4]
                        else:
                            bad_j, bad_v = 5, t6 - off[5]
                    continue
                d = d123 + (q4 - q0[3]) * (q4 - q0[3]) + (q5 - q0[4]) * (q5 - q0[4]) + (q6 - q0[5]) * (q6 - q0[5])
                if nearest:
                    if k == 0 or d < dist[0]:
                        cand[0, 0], cand[0, 1], cand[0, 2], cand[0, 3], cand[0, 4], cand[0, 5] = q1, q2, q3, q4, q5, q6
                        dist[0] = d
                        k = 1
                    continue
                q[0], q[1], q[2], q[3], q[4], q[5] = q1, q2, q3, q4, q5, q6
                k = _keep(cand, dist, k, q, d, dup_tol)
    if k == 0:
        if not reached:
            return OUT_OF_REACH
        why[0], why[1] = (bad_j, bad_v) if bad_j >= 0 else (pruned_j, pruned_v)
        return OUT_OF_LIMITS
    return k


@jit
def scara_solve(T, q0, P, off, lo, hi, Binv, Tinv, rot_tol, cand, dist, nearest, why):  # type: ignore[no-untyped-def]
    """The two elbow solutions of an RRPR SCARA within limits, nearest ``q0`` first (as :func:`wrist_solve`).

    ``P`` = (eps0..eps4, a1, a2, z0, theta3, reach_tol, dup_tol, rev0..rev3,
    vertical_tol).
    """
    if pose_status(T, rot_tol) != 0:
        return BAD_POSE
    F = np.empty((3, 4))
    _flange(T, Binv, Tinv, F)
    e0, e1, e2, e3, e4 = P[0], P[1], P[2], P[3], P[4]
    a1, a2, z0, theta3, reach_tol, dup_tol, vertical_tol = P[5], P[6], P[7], P[8], P[9], P[10], P[15]
    if abs(F[0, 2]) > vertical_tol or abs(F[1, 2]) > vertical_tol or abs(F[2, 2] - e4) > vertical_tol:
        why[0], why[1], why[2], why[3] = F[0, 2], F[1, 2], F[2, 2], e4
        return NOT_VERTICAL
    phi = math.atan2(F[1, 0], F[0, 0])
    x, y = F[0, 3], F[1, 3]
    d3 = e2 * (F[2, 3] - z0)
    cb = (x * x + y * y - a1 * a1 - a2 * a2) / (2.0 * a1 * a2)
    if abs(cb) > 1.0 + reach_tol:
        why[0] = math.sqrt(x * x + y * y)
        return OUT_OF_REACH
    cb = max(-1.0, min(1.0, cb))
    k = 0
    q = np.empty(4)
    why[0] = -1.0
    acb = math.acos(cb)
    for sign in (1.0, -1.0):
        beta = sign * acb
        phi1 = math.atan2(y, x) - math.atan2(a2 * math.sin(beta), a1 + a2 * math.cos(beta))
        th = (e0 * phi1, e1 * beta, d3, e3 * (phi - phi1 - beta - e2 * theta3))
        good = True
        for j in range(4):
            if P[11 + j] > 0.5:
                v = _wrap(th[j], j, off, q0, lo, hi)
                if math.isnan(v):
                    good = False
                    if why[0] < 0.0:
                        why[0], why[1] = j, th[j] - off[j]
                    break
                q[j] = v
            else:
                if th[j] < lo[j] or th[j] > hi[j]:
                    good = False
                    if why[0] < 0.0:
                        why[0], why[1] = j, th[j]
                    break
                q[j] = th[j]
        if not good:
            continue
        d = 0.0
        for j in range(4):
            d += (q[j] - q0[j]) * (q[j] - q0[j])
        k = _keep(cand, dist, k, q, d, dup_tol)
    if k == 0:
        return OUT_OF_LIMITS
    return k


@jit
def closed_batch(kind, T, Q0, P, off, lo, hi, Binv, Tinv, rot_tol, out, status):  # type: ignore[no-untyped-def]
    """The solution nearest ``Q0[k]`` of every pose ``T[k]`` (``kind`` 0: wrist 6R, 1: SCARA).

    ``status[k]`` is the count of solutions within limits, or a negative code
    (the row of ``out`` is then NaN; solve that pose alone for the figures
    of its ``why``).
    """
    n = Q0.shape[1]
    cand = np.empty((8, n))
    dist = np.empty(8)
    why = np.empty(4)
    for k in range(T.shape[0]):
        if kind == 0:
            c = wrist_solve(T[k], Q0[k], P, off, lo, hi, Binv, Tinv, rot_tol, cand, dist, True, why)
        else:
            c = scara_solve(T[k], Q0[k], P, off, lo, hi, Binv, Tinv, rot_tol, cand, dist, False, why)
        status[k] = c
        for j in range(n):
            out[k, j] = cand[0, j] if c > 0 else np.nan
