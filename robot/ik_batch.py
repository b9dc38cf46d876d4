"""Closed-form inverse kinematics of many poses at once: :func:`solve_batch`.

Kept as a module of its own name for the code that imports it from here; the
function lives in :mod:`robot.ik.closed`, and it runs the same solver as one
pose does (:mod:`robot._ik_kernels`), over the whole stack in one call.
:func:`robot.ik.ikine` calls it for a stack of poses ``T`` of shape
``(..., 4, 4)``.

>>> import numpy as np
>>> from robot.arms import hp6
>>> arm = hp6()
>>> q = np.radians([[10, -100, 20, 30, -50, 40], [0, -90, 0, 0, -90, 0]])
>>> bool(np.allclose(arm.ikine(arm.fkine(q), q0=q), q))
True
"""

from __future__ import annotations

from .ik.closed import solve_batch

__all__ = ["solve_batch"]
