"""Levenberg-Marquardt inverse kinematics for any arm, one pose or a stack.

The closed forms (:mod:`robot.ik.closed`), where the arm has one, seed the
restarts and decide when a pose is out of reach; other arms restart from
random configurations.  The search runs in :func:`robot._kernels.lm_solve`
(compiled when numba is there).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .. import _jit
from ..errors import ArgumentError, UnreachableError
from ..transforms import check_transform
from .base import LIMIT_TOL, Arm, FloatArray, Solver, check_pose, fmt_p
from .closed import closed_form_solver

__all__ = ["arm_scale", "ikine_LM"]


def arm_scale(arm: Arm) -> float:
    """The arm's length scale: the sum of its ``|a|``, ``|d|`` and finite prismatic strokes.

    ``ikine_LM`` measures position errors against ``tol * arm_scale(arm)``, so
    one ``tol`` means the same for an arm in millimetres and one in metres.

    >>> from robot.arms import puma560
    >>> round(arm_scale(puma560()), 4)
    1.7057
    """
    length = sum(abs(link.a) + abs(link.d) for link in arm.links) + sum(
        abs(link.qlim[1] - link.qlim[0]) for link in arm.links if not link.revolute and math.isfinite(link.qlim[1] - link.qlim[0])
    )
    return max(length, 1e-9)


class _LMSetup:
    """What the LM kernel needs for one arm, options and mask (built per call; cheap)."""

    def __init__(self, arm: Arm, tol: float, mask: ArrayLike | None) -> None:
        if not (tol > 0 and math.isfinite(tol)):
            raise ArgumentError(f"tol must be a finite number > 0, got {tol!r}")
        W = np.ones(6) if mask is None else np.asarray(mask, dtype=float)
        if W.shape != (6,) or not np.all(np.isfinite(W)) or np.any(W < 0) or not np.any(W > 0):
            raise ArgumentError(f"mask must be 6 non-negative weights, not all zero, got {np.asarray(mask).tolist()}")
        L = arm_scale(arm)
        self.full_mask = bool(np.all(W > 0))
        self.w = np.sqrt(W) * np.array([1.0 / L, 1.0 / L, 1.0 / L, 1.0, 1.0, 1.0])
        self.mask = (W > 0).astype(float)
        self.tol_p, self.tol_r = tol * L, tol
        qlim = arm.qlim
        self.lo = qlim[:, 0] - LIMIT_TOL
        self.hi = qlim[:, 1] + LIMIT_TOL
        self.rlo = np.where(np.isfinite(qlim[:, 0]), qlim[:, 0], -math.pi)
        self.rhi = np.where(np.isfinite(qlim[:, 1]), qlim[:, 1], math.pi)
        self.chain = arm._chain
        self.use_closed_form = True

    def closed_form(self, arm: Arm) -> Solver | None:
        """The closed-form solver whose solutions seed the restarts, if it applies."""
        return closed_form_solver(arm) if self.full_mask and self.use_closed_form else None

    def solve(self, T: FloatArray, q0: FloatArray, seeds: FloatArray, ilimit: int, slimit: int, seed: int,
              joint_limits: bool, start: int = 0) -> tuple[bool, FloatArray, int, int, float]:
        _kernels = _jit.kernels()

        out = np.empty(q0.shape[0])
        ok, it, searches, E = _kernels.lm_solve(
            T, q0, seeds, *self.chain, self.lo, self.hi, self.rlo, self.rhi, self.w, self.mask,
            self.tol_p, self.tol_r, int(ilimit), int(slimit), int(seed), bool(joint_limits), int(start), out,
        )
        return bool(ok), out, int(it), int(searches), float(math.sqrt(E))


def _lm_setup(arm: Arm, tol: float, mask: ArrayLike | None, closed_form: bool) -> _LMSetup:
    """The :class:`_LMSetup` of these options, kept in the arm's memo (arms are immutable)."""
    key = (float(tol), None if mask is None else tuple(np.asarray(mask, dtype=float).ravel().tolist()), bool(closed_form))
    cache = arm._memo.setdefault("lm_setups", {})
    setup = cache.get(key)
    if setup is None:
        if len(cache) > 16:
            cache.clear()
        setup = _LMSetup(arm, tol, mask)
        setup.use_closed_form = bool(closed_form)
        cache[key] = setup
    return setup


def ikine_LM(
    arm: Arm,
    T: ArrayLike,
    q0: ArrayLike | None = None,
    *,
    tol: float = 1e-10,
    ilimit: int = 100,
    slimit: int = 30,
    mask: ArrayLike | None = None,
    joint_limits: bool = True,
    seed: int = 0,
    errors: str = "raise",
    closed_form: bool = True,
) -> FloatArray:
    """Levenberg-Marquardt inverse kinematics for any arm; one pose or a stack.

    Minimises ``|w * e|^2`` with ``e = (p_target - p, angle_error(R_target,
    R))``; positions are divided by the arm's length scale
    (:func:`arm_scale`) so millimetre and metre arms converge alike, and
    ``w`` applies ``mask``.  The damping adapts by the gain ratio (Nielsen's
    rule: lowered after good steps, raised after failed ones), so the search
    recovers from near-singular stretches instead of stalling.  A search
    stops when converged, when no descent is left, or after ``ilimit``
    evaluations.  After convergence revolute joints are mapped to the
    representative nearest ``q0`` within limits.

    Restarts: from ``q0`` first; if that fails and the arm has a closed form
    (and ``mask`` keeps all six directions), from the closed-form solutions,
    whose verdict is final -- a pose the closed form cannot reach within the
    limits is declared unreachable at once, without random restarts; other
    arms restart from random configurations within the limits (``slimit``
    searches in all, reproducibly from ``seed``).  The whole solve runs in a
    compiled kernel (:mod:`robot._kernels`) when numba is installed.

    Parameters
    ----------
    T : array_like (4, 4) or (..., 4, 4)
        Target pose(s), validated like every IK entry point
        (:data:`robot.transforms.ROTATION_TOL`).
    q0 : array_like (n,) or (..., n), optional
        Start and reference configuration(s); default zeros.
    tol : float
        Converged when every masked position error is within ``tol *
        arm_scale(arm)`` and every masked rotation error within ``tol`` rad.
    ilimit, slimit : int
        Evaluations per search and number of searches.
    mask : array_like (6,), optional
        Weights of ``(x, y, z, rx, ry, rz)``; use zeros for directions an arm
        with fewer than six joints cannot control.
    joint_limits : bool
        Require the solution within the joint ranges.
    errors : {"raise", "nan"}
        For a stack: raise for the first pose without a solution, or give
        it a row of NaN.
    closed_form : bool
        Use the closed form (where the arm has one) for the restarts as
        described above; False restarts from random configurations only, as
        a plain numerical solver does.

    Returns
    -------
    ndarray (n,) or (..., n)

    Raises
    ------
    UnreachableError
        With the smallest residual found; its ``searches`` and
        ``iterations`` attributes say how much work was done.

    Examples
    --------
    >>> from robot.kinematics import SerialArm, Link
    >>> arm = SerialArm("planar3", [Link(1.0, 0.0), Link(1.0, 0.0), Link(0.5, 0.0)])
    >>> T = arm.fkine([0.2, 0.4, -0.3])
    >>> q = arm.ikine_LM(T, q0=[0, 0.1, 0], mask=[1, 1, 0, 0, 0, 1])
    >>> bool(np.allclose(arm.fkine(q), T))
    True
    >>> arm.ikine_LM(arm.fkine([[0.2, 0.4, -0.3], [1.0, -0.5, 0.2]]), mask=[1, 1, 0, 0, 0, 1]).shape
    (2, 3)
    """
    if errors not in ("raise", "nan"):
        raise ArgumentError(f"errors must be 'raise' or 'nan', got {errors!r}")
    Ta = np.asarray(T, dtype=float)
    n = arm.n
    setup = _lm_setup(arm, tol, mask, closed_form)
    if Ta.shape == (4, 4):
        check_pose(Ta.ravel().tolist())
        q_start = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)
        if q_start.shape != (n,):
            raise ArgumentError(f"q0 must have shape ({n},) for arm {arm.name!r}, got {q_start.shape}")
        return _lm_one(arm, setup, np.ascontiguousarray(Ta), np.ascontiguousarray(q_start), ilimit, slimit, seed,
                       joint_limits)
    return _lm_stack(arm, setup, Ta, q0, ilimit, slimit, seed, joint_limits, errors)


def _lm_stack(arm: Arm, setup: _LMSetup, Ta: FloatArray, q0: ArrayLike | None, ilimit: int, slimit: int, seed: int,
              joint_limits: bool, errors: str) -> FloatArray:
    """``ikine_LM`` of a stack ``(..., 4, 4)``: the compiled batch, then each pose it left alone."""
    n = arm.n
    Tt = check_transform(Ta, name="T")
    lead = Tt.shape[:-2]
    flat = np.ascontiguousarray(Tt.reshape(-1, 4, 4))
    m = flat.shape[0]
    q0a = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)
    if q0a.shape[-1:] != (n,):
        raise ArgumentError(f"q0 must have shape (..., {n}) for arm {arm.name!r}, got {q0a.shape}")
    Q0 = np.ascontiguousarray(np.broadcast_to(q0a, lead + (n,)).reshape(m, n))
    out = np.empty((m, n))
    solver = setup.closed_form(arm)
    if _jit.compiled():
        _kernels = _jit.kernels()

        ok = np.zeros(m, dtype=np.bool_)
        iters = np.zeros(m, dtype=np.int64)
        resid = np.zeros(m)
        searches = 1 if solver is not None else int(slimit)

        def work(lo: int, hi: int) -> None:  # pose k restarts from seed + k, however the poses are split
            _kernels.lm_batch(flat[lo:hi], Q0[lo:hi], *setup.chain, setup.lo, setup.hi, setup.rlo, setup.rhi, setup.w,
                              setup.mask, setup.tol_p, setup.tol_r, int(ilimit), searches, int(seed) + lo,
                              bool(joint_limits), out[lo:hi], ok[lo:hi], iters[lo:hi], resid[lo:hi])

        arm._blocks(m, work, min_parallel=64, chunk=32)
        todo = np.flatnonzero(~ok)
    else:
        todo = np.arange(m)
    for k in todo:
        try:
            out[k] = _lm_one(arm, setup, flat[k], Q0[k], ilimit, slimit, seed + int(k), joint_limits,
                             skip_q0=_jit.compiled())
        except UnreachableError as exc:
            if errors == "raise":
                idx = tuple(int(i) for i in np.unravel_index(int(k), lead)) if lead else ()
                raise UnreachableError(f"pose {idx}: {exc}") from exc
            out[k] = np.nan
    return out.reshape(lead + (n,))


def _lm_one(arm: Arm, setup: _LMSetup, T: FloatArray, q0: FloatArray, ilimit: int, slimit: int, seed: int,
            joint_limits: bool, skip_q0: bool = False) -> FloatArray:
    """One pose: LM from ``q0``, then the closed-form seeds (decisive) or random restarts."""
    none = np.empty((0, arm.n))
    solver = setup.closed_form(arm)
    it = searches = 0
    residual = math.inf
    if not skip_q0:
        ok, q, it, searches, residual = setup.solve(T, q0, none, ilimit, 1 if solver is not None else slimit, seed,
                                                    joint_limits)
        if ok:
            return q
    if solver is not None:
        try:
            seeds = solver.solve(T, q0) if joint_limits else _unlimited_solutions(solver, T, q0)
        except UnreachableError as exc:
            err = UnreachableError(
                f"{arm.name}: ikine_LM found no solution within the joint limits for the pose at {fmt_p(T[:3, 3])} "
                f"(smallest weighted residual {residual:.3g} after {max(searches, 1)} search(es)); the closed form "
                f"decides: {exc}"
            )
            err.searches, err.iterations, err.residual = max(searches, 1), it, residual  # type: ignore[attr-defined]
            raise err from exc
        ok, q, it2, s2, r2 = setup.solve(T, q0, np.ascontiguousarray(seeds), ilimit, 1 + len(seeds), seed,
                                         joint_limits, start=1)
        it, searches, residual = it + it2, searches + s2 - 1, min(residual, r2)
        if ok:
            return q
    else:
        if skip_q0:
            ok, q, it, searches, residual = setup.solve(T, q0, none, ilimit, slimit, seed, joint_limits, start=1)
            if ok:
                return q
    err = UnreachableError(
        f"{arm.name}: ikine_LM found no solution within the joint limits for the pose at {fmt_p(T[:3, 3])} "
        f"after {searches} searches (smallest weighted residual {residual:.3g}, tolerance {setup.tol_r:g})"
    )
    err.searches, err.iterations, err.residual = searches, it, residual  # type: ignore[attr-defined]
    raise err


def _unlimited_solutions(solver: Solver, T: FloatArray, q0: FloatArray) -> FloatArray:
    """All closed-form solutions ignoring the joint limits (seeds when ``joint_limits=False``)."""
    arm = solver.arm
    free = arm.replace(links=[link.replace(qlim=(-math.inf, math.inf)) for link in arm.links])
    other = closed_form_solver(free)
    assert other is not None  # same structure
    return other.solve(T, q0)
