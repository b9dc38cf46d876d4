"""Kinematics analysis: turn an operator move into a goal in joint space.

For ``line``/``arc``/``joint`` the target taught point(s) are solved by
inverse kinematics (``arm.ikine`` of :mod:`robot.kinematics`, the solution
nearest the current pose, in :meth:`RobotContext.ik_point`); a target out of
reach is rejected (``unreachable``).  ``jog (axis, deg)`` adds ``deg`` to one
joint (no IK; its limits are the safety check's business).

Ports
-----
=======  ======  =========  ===============================================
port     colour  direction  meaning
=======  ======  =========  ===============================================
Command  CMD     In         operator commands (takes ``line``, ``arc``, ``joint``, ``jog``)
Pose     POSE    I/O        the current commanded joint pose (read)
Params   INT     I/O        speed override % (read; part of the goal)
Goal     GOAL    Out        ``(cid, kind, q_from, arg, qlist, speed)`` for the planner
Result   RESULT  Out        ``(cid, "unreachable: ...")``
=======  ======  =========  ===============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]
['Solve', 'Unreachable', 'Jog']
"""

from __future__ import annotations

from typing import Optional

import cpn
from cpn import colours, var

from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module", "targets"]

_CARTESIAN = ("line", "arc", "joint")


def targets(ctx: RobotContext, kind: str, arg: tuple[int, ...], q: tuple[float, ...]) -> Optional[tuple]:
    """IK of every taught point a move names (``None`` if one is out of reach)."""
    sols = []
    near = q
    for i in arg:
        s = ctx.ik_point(i, near)
        if s is None:
            return None
        sols.append(s)
        near = s
    return tuple(sols)


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The kinematics-analysis module."""
    cs = colour_sets(config.timed)
    m = cpn.Module("Kinematics")
    command = m.place("Command", cs.CMD, port="in")
    pose = m.place("Pose", cs.POSE, port="io")
    params = m.place("Params", cs.INT, port="io")
    goal = m.place("Goal", cs.GOAL, port="out")
    result = m.place("Result", cs.RESULT, port="out")
    c, k, a = var("c", cs.CID), var("k", cs.KIND), var("a", cs.ARG)
    q, v = var("q", cs.POSE), var("v", colours.INT)

    solve = m.transition(
        "Solve", guard=lambda k, a, q: k in _CARTESIAN and targets(ctx, k, a, q) is not None)
    m.arc(command, solve, (c, k, a))
    m.arc(pose, solve, q, both=True)
    m.arc(params, solve, v, both=True)
    # line/arc keep the Cartesian targets (the planner interpolates in Cartesian space);
    # joint moves carry the IK solution as their joint target.
    m.arc(solve, goal, lambda c, k, a, q, v: (
        c, k, q, a, targets(ctx, k, a, q) if k == "joint" else (), v))

    unreachable = m.transition(
        "Unreachable", guard=lambda k, a, q: k in _CARTESIAN and targets(ctx, k, a, q) is None)
    m.arc(command, unreachable, (c, k, a))
    m.arc(pose, unreachable, q, both=True)
    m.arc(unreachable, result, lambda c, a: (
        c, "unreachable: point " + ",".join(map(str, a)) + " has no IK solution"))

    jog = m.transition("Jog", guard=lambda k: k == "jog")
    m.arc(command, jog, (c, k, a))
    m.arc(pose, jog, q, both=True)
    m.arc(params, jog, v, both=True)
    m.arc(jog, goal, lambda c, a, q, v: (
        c, "jog", q, a, (tuple(round(x + (a[1] if j == a[0] else 0), 2) + 0.0 for j, x in enumerate(q)),), v))
    return m
