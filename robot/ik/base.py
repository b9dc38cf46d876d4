"""What the closed-form solvers share: tolerances, the arm they read, one call of the kernel, messages.

The solving itself is :mod:`robot._ik_kernels` (one solver per structure, for
one pose and for a stack); a solver object here holds an arm's parameters in
the kernel's layout and turns the kernel's verdicts into results or errors
that name the pose, the joint and the range.

Tolerances (one of each, used by every entry point):

* :data:`LIMIT_TOL` -- slack on the joint limits;
* :data:`REACH_TOL` -- relative slack on the ``cos``/``sin`` arguments at the
  edge of the workspace;
* :data:`WRIST_SINGULAR_TOL` -- ``|sin theta5|`` below which a spherical
  wrist is singular (``theta4`` then keeps the value of ``q0``);
* :data:`SHOULDER_SINGULAR_TOL` -- wrist centre within this fraction of the
  arm's size from axis 1: a shoulder singularity (``theta1`` keeps ``q0``'s);
  also the absolute slack of the shoulder-offset test;
* :data:`VERTICAL_TOL` -- how far from vertical a SCARA's tool axis may be;
* :data:`DUP_TOL` -- solutions this close in joint space are the same one.

>>> from robot.arms import puma560
>>> from robot.ik import closed_form_solver
>>> solver = closed_form_solver(puma560())
>>> float(solver.kernel_params()[23]) == WRIST_SINGULAR_TOL
True
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, MutableMapping, Sequence
from functools import cached_property
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _jit
from ..errors import ArgumentError, UnreachableError
from ..transforms import ROTATION_TOL, trinv

__all__ = [
    "Arm", "ArmLink", "DUP_TOL", "LIMIT_TOL", "REACH_TOL", "SHOULDER_SINGULAR_TOL", "VERTICAL_TOL", "WRIST_SINGULAR_TOL",
    "check_pose",
]

FloatArray = NDArray[np.float64]
TWO_PI = 2.0 * math.pi

#: slack on the joint limits (rad or m)
LIMIT_TOL = 1e-9
#: relative slack on the cos/sin arguments at the edge of the workspace
REACH_TOL = 1e-9
#: ``|sin theta5|`` below which a spherical wrist is singular (``theta4`` keeps ``q0``'s value)
WRIST_SINGULAR_TOL = 1e-10
#: wrist centre within this fraction of the arm's size from axis 1: a shoulder singularity
SHOULDER_SINGULAR_TOL = 1e-12
#: how far from vertical a SCARA's tool axis may be
VERTICAL_TOL = 1e-6
#: solutions this close in joint space are the same one
DUP_TOL = 1e-9


class ArmLink(Protocol):
    """What the solvers read of a link (:class:`robot.kinematics.Link` has it)."""

    a: float
    alpha: float
    d: float
    theta: float
    offset: float
    beta: float
    kind: str
    qlim: tuple[float, float]

    @property
    def revolute(self) -> bool: ...

    def replace(self, **changes: Any) -> ArmLink: ...


class Arm(Protocol):
    """What inverse kinematics reads of an arm (:class:`robot.kinematics.SerialArm` has it).

    Naming it here, instead of importing the arm class, keeps the arm above
    its solvers: ``SerialArm.ikine`` calls :mod:`robot.ik`, which never
    imports :mod:`robot.kinematics`.  ``_memo`` is the arm's per-instance
    cache (arms are immutable) where the solvers keep what they build.
    """

    @property
    def name(self) -> str: ...
    @property
    def n(self) -> int: ...
    @property
    def links(self) -> Sequence[ArmLink]: ...
    @property
    def convention(self) -> str: ...
    @property
    def qlim(self) -> FloatArray: ...
    @property
    def base(self) -> FloatArray: ...
    @property
    def tool(self) -> FloatArray: ...

    _chain: tuple[FloatArray, ...]
    _memo: MutableMapping[Hashable, Any]

    def joint_name(self, i: int) -> str: ...
    def format_joint(self, j: int, value: float) -> str: ...
    def format_range(self, j: int) -> str: ...
    def replace(self, **changes: Any) -> Arm: ...
    def _blocks(self, N: int, work: Callable[[int, int], None], min_parallel: int = ..., chunk: int = ...) -> None: ...


def unit(x: float) -> float:
    """cos/sin of a table angle, snapped to exact 0 or +-1 (like kinematics._snap)."""
    for v in (0.0, 1.0, -1.0):
        if abs(x - v) < 1e-12:
            return v
    return x


def fmt_p(p: Sequence[float]) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in p) + ")"


def check_pose(v: Sequence[float], name: str = "T") -> None:
    """Validate one pose given as its 16 entries (row-major), as ``check_transform`` does.

    The same tests and tolerance (:data:`robot.transforms.ROTATION_TOL`) and
    the same messages as :func:`robot.transforms.check_transform`, in scalar
    arithmetic: finite entries, last row ``(0, 0, 0, 1)``, ``|R R^T - I| <=
    ROTATION_TOL`` and ``det R > 0``.

    >>> check_pose([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1])
    >>> check_pose([1, 0.05, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1])
    Traceback (most recent call last):
    ...
    robot.errors.ArgumentError: T[:3, :3] is not a rotation matrix: |R R^T - I| = 0.05 (tolerance 1e-06)
    """
    r00, r01, r02, _, r10, r11, r12, _, r20, r21, r22, _, b0, b1, b2, b3 = v
    tol = ROTATION_TOL
    if not math.isfinite(math.fsum(abs(x) for x in v)):
        k = next(i for i, x in enumerate(v) if not math.isfinite(x))
        raise ArgumentError(f"{name} contains non-finite values, e.g. {name}[{k // 4}, {k % 4}] = {v[k]}; "
                            "expected finite numbers")
    if abs(b0) > tol or abs(b1) > tol or abs(b2) > tol or abs(b3 - 1.0) > tol:
        raise ArgumentError(f"{name} has last row {[b0, b1, b2, b3]}, expected [0 0 0 1]")
    dev = max(abs(r00 * r00 + r01 * r01 + r02 * r02 - 1.0), abs(r10 * r10 + r11 * r11 + r12 * r12 - 1.0),
              abs(r20 * r20 + r21 * r21 + r22 * r22 - 1.0), abs(r00 * r10 + r01 * r11 + r02 * r12),
              abs(r00 * r20 + r01 * r21 + r02 * r22), abs(r10 * r20 + r11 * r21 + r12 * r22))
    if dev > tol:
        raise ArgumentError(f"{name}[:3, :3] is not a rotation matrix: |R R^T - I| = {dev:.3g} (tolerance {tol:g})")
    det = r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20) + r02 * (r10 * r21 - r11 * r20)
    if det < 0:
        raise ArgumentError(f"{name}[:3, :3] is a reflection (det = {det:.3g}), expected det = +1")


class Solver:
    """Common part of the closed-form solvers: frames, limits, the kernel call and its verdicts.

    A subclass names its kernel (``KIND``: 0 for :func:`robot._ik_kernels.wrist_solve`,
    1 for :func:`~robot._ik_kernels.scara_solve`), packs the arm's parameters
    (:meth:`kernel_params`) and words its structure's failures (:meth:`explain`).
    """

    KIND = -1

    def __init__(self, arm: Arm) -> None:
        self.arm = arm
        self.n = arm.n
        self.base_inv = None if np.array_equal(arm.base, np.eye(4)) else trinv(arm.base)
        self.tool_inv = None if np.array_equal(arm.tool, np.eye(4)) else trinv(arm.tool)
        self.offset = [link.offset for link in arm.links]
        self.rev = [link.revolute for link in arm.links]
        self.lo = [float(v) - LIMIT_TOL for v in arm.qlim[:, 0]]
        self.hi = [float(v) + LIMIT_TOL for v in arm.qlim[:, 1]]

    def kernel_params(self) -> FloatArray:  # pragma: no cover - overridden
        raise NotImplementedError

    @cached_property
    def kernel_args(self) -> tuple[FloatArray, ...]:
        """``(P, offset, lo, hi, base^-1, tool^-1)`` arrays for the kernels (built once)."""
        eye = np.eye(4)
        return (
            np.ascontiguousarray(self.kernel_params(), dtype=float),
            np.array(self.offset, dtype=float),
            np.array(self.lo, dtype=float),
            np.array(self.hi, dtype=float),
            np.ascontiguousarray(eye if self.base_inv is None else self.base_inv),
            np.ascontiguousarray(eye if self.tool_inv is None else self.tool_inv),
        )

    @cached_property
    def q0_default(self) -> FloatArray:
        """Zeros clipped to the joint ranges: the ``q0`` when none is given."""
        return np.array([min(max(0.0, lo), hi) for lo, hi in zip(self.lo, self.hi)])

    def q0_array(self, q0: ArrayLike | None) -> FloatArray:
        if q0 is None:
            return self.q0_default
        qa = np.asarray(q0, dtype=float)
        if qa.shape != (self.n,):
            raise ArgumentError(f"q0 must have shape ({self.n},) for arm {self.arm.name!r}, got {qa.shape}")
        return qa

    def run(self, T: ArrayLike, q0: ArrayLike | None, nearest: bool) -> FloatArray:
        """The kernel on one pose: solutions ``(k, n)`` nearest ``q0`` first (only the first with
        ``nearest``); raises what the kernel's verdict means when there is none."""
        Ta = np.ascontiguousarray(T, dtype=float)
        if Ta.shape != (4, 4):
            raise ArgumentError(f"T must be a single pose of shape (4, 4), got {Ta.shape}")
        qa = np.ascontiguousarray(self.q0_array(q0))
        cand = np.empty((8, self.n))
        dist = np.empty(8)
        why = np.empty(4)
        kernels = _jit.ik_kernels()
        fn = kernels.wrist_solve if self.KIND == 0 else kernels.scara_solve
        k = fn(Ta, qa, *self.kernel_args, ROTATION_TOL, cand, dist, nearest, why)
        if k > 0:
            return cand[:k]
        if k == kernels.BAD_POSE:
            check_pose(Ta.ravel().tolist())  # raises, saying what is wrong
        if k == kernels.OUT_OF_LIMITS:
            raise self.limits_error(Ta, int(why[0]), float(why[1]))
        raise self.explain(Ta, int(k), why)

    def solve(self, T: ArrayLike, q0: ArrayLike | None = None) -> FloatArray:
        """All solutions within the limits ``(k, n)``, nearest ``q0`` first (what :func:`ikine_all` returns)."""
        return self.run(T, q0, nearest=False)

    def solve_nearest(self, T: ArrayLike, q0: ArrayLike | None = None) -> FloatArray:
        """The solution nearest ``q0``, shape ``(n,)`` (what :func:`ikine` returns)."""
        return self.run(T, q0, nearest=True)[0].copy()

    def explain(self, T: FloatArray, code: int, why: FloatArray) -> UnreachableError:  # pragma: no cover
        """The error for a pose out of the workspace (``code`` and ``why`` from the kernel)."""
        raise NotImplementedError

    def limits_error(self, T: FloatArray, j: int, v: float) -> UnreachableError:
        """A reachable pose none of whose solutions is within the limits; joint ``j`` would be ``v``."""
        arm = self.arm
        detail = ""
        if j >= 0:
            if arm.links[j].revolute:  # show the angle nearest the middle of the range
                mid = 0.5 * (self.lo[j] + self.hi[j])
                v += TWO_PI * math.floor((mid - v) / TWO_PI + 0.5)
            detail = f"; e.g. {arm.joint_name(j)} would be {arm.format_joint(j, v)}, range {arm.format_range(j)}"
        return UnreachableError(
            f"{arm.name}: pose at {fmt_p(T[:3, 3])} is reachable, but none of its closed-form solutions "
            f"is within the joint limits{detail}"
        )

    def unreachable(self, T: FloatArray, why: str) -> UnreachableError:
        return UnreachableError(f"{self.arm.name}: pose at {fmt_p(T[:3, 3])} is out of reach: {why}")
