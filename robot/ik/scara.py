"""Closed-form IK of RRPR SCARA arms: two solutions (elbow left / right).

The structure (every twist a multiple of 180 deg, ``a3 = a4 = 0``) and the
formulas are described in :mod:`robot.ik`; they run in
:func:`robot._ik_kernels.scara_solve`, for one pose and for a stack.

>>> import numpy as np
>>> from robot.arms import scara
>>> arm = scara()
>>> ScaraSolver(arm).solve(arm.fkine([0.3, 0.6, 50.0, 0.2]), q0=[0.3, 0.6, 50.0, 0.2]).shape
(2, 4)
"""

from __future__ import annotations

import math

import numpy as np

from .. import _jit
from ..errors import UnreachableError
from .base import DUP_TOL, REACH_TOL, VERTICAL_TOL, Arm, FloatArray, Solver, fmt_p, unit

__all__ = ["ScaraSolver"]


class ScaraSolver(Solver):
    """Closed-form IK of RRPR SCARA arms (two solutions: elbow left / right)."""

    KIND = 1

    @staticmethod
    def matches(arm: Arm) -> bool:
        L = arm.links
        if arm.n != 4 or "".join(link.kind for link in L) != "RRPR":
            return False
        if arm.convention not in ("standard", "mdh-beta") or any(link.beta != 0.0 for link in L):
            return False
        if any(unit(math.sin(link.alpha)) != 0.0 for link in L):
            return False
        return L[2].a == 0.0 and L[3].a == 0.0 and L[0].a != 0.0 and L[1].a != 0.0

    def __init__(self, arm: Arm) -> None:
        super().__init__(arm)
        L = arm.links
        eps = [1.0]
        for link in L:
            eps.append(eps[-1] * unit(math.cos(link.alpha)))
        self.eps = eps  # eps[i] is the sign of z_i; eps[4] that of the tool axis
        self.a1, self.a2 = L[0].a, L[1].a
        self.theta3 = L[2].theta
        # height of the flange with d3 = 0
        self.z0 = eps[0] * L[0].d + eps[1] * L[1].d + eps[2] * L[2].offset + eps[3] * L[3].d

    def kernel_params(self) -> FloatArray:
        return np.array(list(self.eps) + [self.a1, self.a2, self.z0, self.theta3, REACH_TOL, DUP_TOL]
                        + [1.0 if r else 0.0 for r in self.rev] + [VERTICAL_TOL])

    def explain(self, T: FloatArray, code: int, why: FloatArray) -> UnreachableError:
        if code == _jit.ik_kernels().NOT_VERTICAL:
            return self.unreachable(
                T, f"a 4-axis SCARA keeps its tool axis vertical (z_tool = {fmt_p(why[:3])}, "
                f"expected (0, 0, {why[3]:g}))"
            )
        a1, a2 = self.a1, self.a2
        return self.unreachable(
            T, f"radius {why[0]:.6g} from axis 1 outside [{abs(abs(a1) - abs(a2)):.6g}, {abs(a1) + abs(a2):.6g}]"
        )
