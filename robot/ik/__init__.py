"""Inverse kinematics: closed forms for the SCARA and spherical-wrist 6R arms, and LM.

:func:`closed_form_solver` recognises two structures from an arm's D-H table
(standard convention, or ``"mdh-beta"`` with every ``beta = 0``):

* **SCARA** (RRPR): every twist a multiple of 180 deg, ``a3 = a4 = 0``.  All
  joint axes are vertical, so the pose must have a vertical tool axis.  With
  ``eps_i = +-1`` the sign of ``z_{i-1}`` the planar heading after link *i* is
  ``Phi_i = sum_{j<=i} eps_j theta_j`` and the height is ``sum eps_i d_i``; for
  the reference SCARA (twist 180 deg on link 2) that is
  ``phi = theta1 + theta2 - theta4`` and ``z = d1 - d3``.  Two solutions
  (elbow left / right).
* **Spherical-wrist 6R**: ``|sin alpha_1| = |sin alpha_3| = |sin alpha_4| =
  |sin alpha_5| = 1``, ``sin alpha_2 = 0``, ``a4 = a5 = a6 = d5 = 0`` (HP6, MH12,
  Puma 560).  The wrist centre is ``p - d6 R (0, sin alpha_6, cos alpha_6)``;
  ``theta1`` puts it in the arm plane (shoulder left / right, with the shoulder
  offset ``d2 + cos(alpha_2) d3``), ``theta2, theta3`` solve the planar two-link
  arm of lengths ``a2`` and ``hypot(a3, d4)`` (elbow up / down), and
  ``theta4..6`` are Euler angles of ``R_03^T R Rx(alpha_6)^T`` (wrist flip).  Up
  to 8 solutions.  At a wrist singularity (``sin theta5 = 0``) ``theta4`` keeps
  the value of ``q0`` and ``theta6`` takes the rest; at a shoulder singularity
  (wrist centre on axis 1) ``theta1`` keeps ``q0``'s.

Every solution is mapped, joint by joint, to its representative modulo 360
deg nearest to ``q0`` or, when that one is outside the joint range, to the one
nearest the middle of the range; solutions with a joint outside its range are
dropped, duplicates (singular poses) merged, and the rest ordered by distance
to ``q0``.  The tolerances (one of each: the wrist singularity is
``|sin theta5| < WRIST_SINGULAR_TOL = 1e-10``) are named in
:mod:`robot.ik.base`.

Each structure has **one** solver, :mod:`robot._ik_kernels` (compiled by
numba when it is there, plain Python otherwise): one pose and a stack of poses
run the same code, the stack in one call over all poses.

The package, by job:

* :mod:`robot.ik.base` -- tolerances, the :class:`~robot.ik.base.Arm` the
  solvers read, pose validation, the kernel call and its error messages;
* :mod:`robot.ik.scara`, :mod:`robot.ik.sixr` -- the two structures;
* :mod:`robot.ik.closed` -- :func:`closed_form_solver`, :func:`ikine_all`,
  :func:`~robot.ik.closed.solve_batch` (a stack of poses);
* :mod:`robot.ik.numeric` -- :func:`ikine_LM` and :func:`arm_scale`;
* here -- :func:`ikine`, the closed form where there is one, else LM.

Every entry point (``ikine``, ``ikine_all``, the batch solver and
``ikine_LM``) validates the target pose the same way before solving: finite,
last row ``(0, 0, 0, 1)``, ``|R R^T - I| <= ROTATION_TOL`` (1e-6, from
:mod:`robot.transforms`) and ``det R > 0``; otherwise it raises
:class:`~robot.errors.ArgumentError` (a ``ValueError``) naming ``T[:3, :3]``,
the deviation and the tolerance.  (A sheared or zero "rotation" would
otherwise give joint values that miss the pose.)

Any other arm uses :func:`ikine_LM`, Levenberg-Marquardt on the pose error
(position, and the rotation vector of ``R_target R^T``) with random restarts
within the joint limits.

>>> import numpy as np
>>> from robot.arms import hp6
>>> arm = hp6()
>>> q = np.radians([10, -100, 20, 30, -50, 40])
>>> sols = arm.ikine_all(arm.fkine(q), q0=q)  # 8 exist, 4 within the HP6's ranges
>>> len(sols), bool(np.allclose(arm.fkine(sols), arm.fkine(q))), bool(np.allclose(sols[0], q))
(4, True, True)
"""


from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .base import Arm, FloatArray, check_pose
from .closed import closed_form_solver, ikine_all, solve_batch
from .numeric import arm_scale, ikine_LM
from .scara import ScaraSolver
from .sixr import SphericalWristSolver

__all__ = [
    "closed_form_solver", "ikine", "ikine_all", "ikine_LM", "arm_scale", "check_pose", "ScaraSolver",
    "SphericalWristSolver",
]


def ikine(arm: Arm, T: ArrayLike, q0: ArrayLike | None = None) -> FloatArray:
    """One solution ``(n,)`` within limits: the closed form nearest ``q0``, else LM.

    A stack of poses ``T (..., 4, 4)`` gives ``(..., n)``, solved in one call
    (:func:`robot.ik.closed.solve_batch`); ``q0`` is then ``(n,)`` or ``(..., n)``.

    >>> from robot.arms import scara
    >>> arm = scara()
    >>> arm.ikine(arm.fkine([0.1, 0.2, 30.0, 0.4]), q0=[0.1, 0.2, 0, 0]).round(9).tolist()
    [0.1, 0.2, 30.0, 0.4]
    >>> from robot.transforms import transl, trotx
    >>> arm.ikine(transl(1500, 0, 300) @ trotx(np.pi))
    Traceback (most recent call last):
    ...
    robot.errors.UnreachableError: scara: pose at (1500, 0, 300) is out of reach: radius 1500 from axis 1 outside [50, 600]
    """
    solver = closed_form_solver(arm)
    Ta = np.asarray(T, dtype=float)
    if solver is None:
        return ikine_LM(arm, Ta, q0)
    if Ta.ndim > 2:
        return solve_batch(solver, Ta, q0)
    return solver.solve_nearest(Ta, q0)
