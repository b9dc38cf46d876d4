"""The closed forms' entry points: which solver an arm has, all solutions of a pose, the nearest of a stack.

:func:`closed_form_solver` recognises the structure from the D-H table;
:func:`ikine_all` gives every solution of one pose; :func:`solve_batch` the
solution nearest ``q0`` of each pose of a stack ``T (..., 4, 4)``, in one
call of :func:`robot._ik_kernels.closed_batch` (on all cores for big stacks).
Poses that no branch reaches within the limits raise
:class:`~robot.errors.UnreachableError` naming the first such pose (solved
alone again for the message); pass ``errors="nan"`` to get rows of NaN
instead.

>>> import numpy as np
>>> from robot.arms import hp6
>>> arm = hp6()
>>> q = np.radians([[10, -100, 20, 30, -50, 40], [0, -90, 0, 0, -90, 0]])
>>> bool(np.allclose(solve_batch(closed_form_solver(arm), arm.fkine(q), q0=q), q))
True
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from .. import _jit
from ..errors import ArgumentError, UnreachableError
from ..transforms import ROTATION_TOL, check_transform
from .base import Arm, FloatArray, Solver
from .scara import ScaraSolver
from .sixr import SphericalWristSolver

__all__ = ["closed_form_solver", "ikine_all", "solve_batch"]

_SOLVERS: tuple[type[ScaraSolver] | type[SphericalWristSolver], ...] = (ScaraSolver, SphericalWristSolver)


def closed_form_solver(arm: Arm) -> Solver | None:
    """The analytic solver for ``arm``'s structure, or None (kept in the arm's memo).

    >>> from robot.arms import scara, hp6
    >>> type(closed_form_solver(scara())).__name__, type(closed_form_solver(hp6())).__name__
    ('ScaraSolver', 'SphericalWristSolver')
    """
    memo = arm._memo
    if "closed_form" not in memo:
        memo["closed_form"] = next((cls(arm) for cls in _SOLVERS if cls.matches(arm)), None)
    solver: Solver | None = memo["closed_form"]
    return solver


def ikine_all(arm: Arm, T: ArrayLike, q0: ArrayLike | None = None) -> FloatArray:
    """All closed-form solutions ``(k, n)`` within the limits, nearest ``q0`` first.

    Raises
    ------
    UnreachableError
        Pose out of the workspace, or every solution outside the joint limits.
    NotImplementedError
        The arm has no closed form; use :func:`ikine_LM`.

    Examples
    --------
    >>> from robot.arms import scara
    >>> arm = scara("datasheet")
    >>> T = arm.fkine([0.3, 0.6, 50.0, 0.2])
    >>> sols = arm.ikine_all(T, q0=[0.3, 0.6, 50.0, 0.2])
    >>> np.round(sols, 6)
    array([[ 0.3     ,  0.6     , 50.      ,  0.2     ],
           [ 0.848455, -0.6     , 50.      , -0.451545]])
    >>> np.round(sols[:, 0] + sols[:, 1] - sols[:, 3], 12)  # tool yaw phi
    array([0.7, 0.7])
    """
    solver = closed_form_solver(arm)
    if solver is None:
        raise NotImplementedError(
            f"{arm.name}: no closed-form inverse kinematics for this structure; use ikine_LM"
        )
    return solver.solve(T, q0)


def solve_batch(
    solver: Solver, T: ArrayLike, q0: ArrayLike | None = None, errors: Literal["raise", "nan"] = "raise"
) -> FloatArray:
    """The solution nearest ``q0`` for each pose of ``T (..., 4, 4)``, shape ``(..., n)``.

    ``q0`` is ``(n,)`` or broadcastable to ``(..., n)``; default zeros
    clipped to the ranges.
    """
    Ta = np.asarray(T, dtype=float)
    if Ta.ndim < 2 or Ta.shape[-2:] != (4, 4):
        raise ArgumentError(f"T must have shape (..., 4, 4), got {Ta.shape}")
    lead = Ta.shape[:-2]
    n = solver.n
    flat = np.ascontiguousarray(Ta.reshape(-1, 4, 4))
    m = flat.shape[0]
    if q0 is None:
        q0a = np.broadcast_to(solver.q0_default, (m, n))
    else:
        q0a = np.asarray(q0, dtype=float)
        if q0a.shape[-1:] != (n,):
            raise ArgumentError(f"q0 must have shape (..., {n}) for arm {solver.arm.name!r}, got {q0a.shape}")
        q0a = np.broadcast_to(q0a, lead + (n,)).reshape(m, n)
    q0a = np.ascontiguousarray(q0a)
    kernels = _jit.ik_kernels()
    out = np.empty((m, n))
    status = np.empty(m, dtype=np.int64)
    args = solver.kernel_args

    def work(lo: int, hi: int) -> None:  # the compiled kernel releases the GIL: big batches use every core
        kernels.closed_batch(solver.KIND, flat[lo:hi], q0a[lo:hi], *args, ROTATION_TOL, out[lo:hi], status[lo:hi])

    solver.arm._blocks(m, work, min_parallel=4096, chunk=1024)
    if np.any(status == kernels.BAD_POSE):
        check_transform(Ta, name="T")  # raises, naming the worst pose
    if errors == "raise":
        bad = np.flatnonzero(status <= 0)
        if bad.size:
            k = int(bad[0])
            idx = tuple(int(i) for i in np.unravel_index(k, lead)) if lead else ()
            try:
                solver.run(flat[k], q0a[k], nearest=True)  # alone, the pose's error says why
            except UnreachableError as exc:
                raise UnreachableError(f"pose {idx}: {exc}") from exc
            raise UnreachableError(f"pose {idx} of {solver.arm.name}: no solution")  # pragma: no cover
    return out.reshape(lead + (n,))
