"""Kinematics analysis: turn an operator move into a goal in joint space.

For ``line``/``arc``/``joint`` the target taught point(s) are solved by
inverse kinematics (``arm.ikine`` of :mod:`robot.kinematics`, the solution
nearest the current pose, in :meth:`RobotContext.ik_point`); a target out of
reach is rejected (``unreachable``).  ``jog (axis, deg)`` adds ``deg`` to one
joint (no IK; its limits are the safety check's business).  The IK uses the
host's validated tool length and user frame (``Params``), and the goal carries
the planning settings (:func:`.settings.planning`: joint-space limits, tool,
frame), but no speed: the host plans at the nominal speed and the card
applies the operator's speed override (``%v``) to the move times.

Ports
-----
=======  ======  =========  ===============================================
port     colour  direction  meaning
=======  ======  =========  ===============================================
Command  CMD     In         operator commands (takes ``line``, ``arc``, ``joint``, ``jog``)
Pose     POSE    I/O        the current commanded joint pose (read)
Params   SETUP   I/O        the host's settings (read: tool, frame, limits)
Goal     GOAL    Out        ``(cid, kind, q_from, arg, qlist, settings)`` for the planner
Result   RESULT  Out        ``(cid, "unreachable: ...")``
=======  ======  =========  ===============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]
['Solve', 'Unreachable', 'Jog']
"""

from __future__ import annotations


import cpn
from cpn import var

from . import settings
from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module", "targets", "jog_target"]

_CARTESIAN = ("line", "arc", "joint", "polyline")


def targets(ctx: RobotContext, kind: str, arg: tuple[int, ...], q: tuple[float, ...],
            ps: tuple[float, ...] = ()) -> tuple | None:
    """IK of every taught point a move names (``None`` if one is out of reach); ``ps``: planning settings."""
    sols = []
    near = q
    for i in arg:
        s = ctx.ik_point(i, near, ps) if ps else ctx.ik_point(i, near)
        if s is None:
            return None
        sols.append(s)
        near = s
    return tuple(sols)


def jog_target(q: tuple[float, ...], a: tuple[int, ...]) -> tuple[float, ...]:
    """Pose ``q`` with joint ``a[0]`` moved by ``a[1]`` (deg / mm).

    >>> jog_target((-15.77, 75.83, 87.0, 60.07), (0, 60))
    (44.23, 75.83, 87.0, 60.07)
    """
    return tuple(round(x + (a[1] if j == a[0] else 0), 2) + 0.0 for j, x in enumerate(q))


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The kinematics-analysis module."""
    cs = colour_sets(config.timed)
    m = cpn.Module("Kinematics")
    command = m.place("Command", cs.CMD, port="in")
    pose = m.place("Pose", cs.POSE, port="io")
    params = m.place("Params", cs.SETUP, port="io")
    goal = m.place("Goal", cs.GOAL, port="out")
    result = m.place("Result", cs.RESULT, port="out")
    c, k, a = var("c", cs.CID), var("k", cs.KIND), var("a", cs.ARG)
    q, s = var("q", cs.POSE), var("s", cs.SETUP)
    ps = settings.planning

    solve = m.transition(
        "Solve", guard=lambda k, a, q, s: k in _CARTESIAN and targets(ctx, k, a, q, ps(s)) is not None)
    m.arc(command, solve, (c, k, a))
    m.arc(pose, solve, q, both=True)
    m.arc(params, solve, s, both=True)
    # line/arc keep the Cartesian targets (the planner interpolates in Cartesian space);
    # joint moves carry the IK solution as their joint target.
    m.arc(solve, goal, lambda c, k, a, q, s: (
        c, k, q, a, targets(ctx, k, a, q, ps(s)) if k == "joint" else (), ps(s)))

    unreachable = m.transition(
        "Unreachable", guard=lambda k, a, q, s: k in _CARTESIAN and targets(ctx, k, a, q, ps(s)) is None)
    m.arc(command, unreachable, (c, k, a))
    m.arc(pose, unreachable, q, both=True)
    m.arc(params, unreachable, s, both=True)
    m.arc(unreachable, result, lambda c, a: (
        c, "unreachable: point " + ",".join(map(str, a)) + " has no IK solution"))

    jog = m.transition("Jog", guard=lambda k: k == "jog")
    m.arc(command, jog, (c, k, a))
    m.arc(pose, jog, q, both=True)
    m.arc(params, jog, s, both=True)
    m.arc(jog, goal, lambda c, a, q, s: (
        c, "jog", q, a, (jog_target(q, a),), ps(s)))
    return m
