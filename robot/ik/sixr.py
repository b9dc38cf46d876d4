"""Closed-form IK of 6R arms with a spherical wrist (HP6, MH12, Puma 560): up to 8 solutions.

The structure (``|sin alpha_1| = |sin alpha_3| = |sin alpha_4| = |sin
alpha_5| = 1``, ``sin alpha_2 = 0``, ``a4 = a5 = a6 = d5 = 0``) and the
formulas are described in :mod:`robot.ik`; they run in
:func:`robot._ik_kernels.wrist_solve`, for one pose and for a stack.

>>> import numpy as np
>>> from robot.arms import mh12
>>> arm = mh12()
>>> q = np.radians([10, 20, -30, 40, 50, 60])
>>> sols = SphericalWristSolver(arm).solve(arm.fkine(q), q0=q)
>>> bool(np.allclose(sols[0], q)), bool(np.allclose(arm.fkine(sols), arm.fkine(q)))
(True, True)
"""

from __future__ import annotations

import math

import numpy as np

from .. import _jit
from ..errors import UnreachableError
from .base import (
    DUP_TOL, REACH_TOL, SHOULDER_SINGULAR_TOL, WRIST_SINGULAR_TOL, Arm, FloatArray, Solver, fmt_p, unit,
)

__all__ = ["SphericalWristSolver"]


class SphericalWristSolver(Solver):
    """Closed-form IK of 6R arms with a spherical wrist (up to 8 solutions)."""

    KIND = 0

    @staticmethod
    def matches(arm: Arm) -> bool:
        L = arm.links
        if arm.n != 6 or any(not link.revolute for link in L):
            return False
        if arm.convention not in ("standard", "mdh-beta") or any(link.beta != 0.0 for link in L):
            return False
        s = [abs(unit(math.sin(link.alpha))) for link in L]
        if not (s[0] == 1.0 and s[1] == 0.0 and s[2] == 1.0 and s[3] == 1.0 and s[4] == 1.0):
            return False
        if L[3].a != 0.0 or L[4].a != 0.0 or L[5].a != 0.0 or L[4].d != 0.0:
            return False
        return L[1].a != 0.0 and math.hypot(L[2].a, L[3].d) != 0.0

    def __init__(self, arm: Arm) -> None:
        super().__init__(arm)
        L = arm.links
        sa = [unit(math.sin(link.alpha)) for link in L]
        ca = [unit(math.cos(link.alpha)) for link in L]
        self.sa, self.ca = sa, ca
        self.a1, self.a2, self.a3 = L[0].a, L[1].a, L[2].a
        self.d1, self.d4, self.d6 = L[0].d, L[3].d, L[5].d
        e = ca[1]  # +-1: z2 = e z1
        self.e = e
        self.Dp = (L[1].d + e * L[2].d) / sa[0]  # shoulder offset, divided by sin(alpha1)
        w = (self.a3, -e * sa[2] * self.d4)
        self.L3 = math.hypot(*w)
        self.psi = math.atan2(w[1], w[0])
        a23 = L[1].alpha + L[2].alpha
        self.s23, self.c23 = unit(math.sin(a23)), unit(math.cos(a23))

    def kernel_params(self) -> FloatArray:
        return np.array(
            list(self.sa) + list(self.ca) + [self.a1, self.a2, self.L3, self.d1, self.d6, self.Dp, self.e, self.psi,
                                              self.s23, self.c23, REACH_TOL, WRIST_SINGULAR_TOL, DUP_TOL,
                                              SHOULDER_SINGULAR_TOL]
        )

    def explain(self, T: FloatArray, code: int, why: FloatArray) -> UnreachableError:
        w = fmt_p(why[:3])
        if code == _jit.ik_kernels().INSIDE_OFFSET:
            return self.unreachable(T, f"wrist centre {w} is within the shoulder offset {abs(self.Dp):.6g} of axis 1")
        return self.unreachable(T, f"wrist centre {w} is {why[3]:.6g} from the shoulder, "
                                   f"outside [{abs(abs(self.a2) - self.L3):.6g}, {abs(self.a2) + self.L3:.6g}]")
