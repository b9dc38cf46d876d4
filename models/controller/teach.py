"""Teach / replay: record poses into a teach file, replay them in joint space.

``teach`` appends the current pose to ``File`` (a list token: the teach
file's points in order); ``replay`` sends the whole file as one joint-space
goal (kind ``replay``: :func:`robot.trajectory.lspb` legs through the points).
:func:`teach_program` turns a file token into a :class:`robot.teach.TeachProgram`
so it can be saved with the ``robot`` tools.

Ports
-----
=======  ======  =========  ===============================================
port     colour  direction  meaning
=======  ======  =========  ===============================================
Command  CMD     In         operator commands (takes ``teach``, ``replay``)
Pose     POSE    I/O        the current commanded pose (read)
Params   SETUP   I/O        the host's settings (read: the planning settings of the replay)
Goal     GOAL    Out        the replay move for the planner
Result   RESULT  Out        ``(cid, "done")`` for teach, ``"empty teach file"``
=======  ======  =========  ===============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]
['Record', 'Replay', 'Replay Empty']
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import cpn
from cpn import var

from . import settings
from .colours import colour_sets
from .config import Config
from .context import RobotContext

if TYPE_CHECKING:
    from robot.teach import TeachProgram

__all__ = ["module", "teach_program"]


def teach_program(ctx: RobotContext, file: tuple[tuple[float, ...], ...]) -> "TeachProgram":
    """The teach file token as a :class:`robot.teach.TeachProgram` (arm units: radians / mm).

    >>> from models.controller.config import VERIFY
    >>> ctx = RobotContext(VERIFY)
    >>> len(teach_program(ctx, ((0.0, 10.0, 100.0, 0.0),)).positions)
    1
    """
    from robot.teach import TeachProgram

    prog = TeachProgram(joints=ctx.arm.n, name="controller teach file", arm=ctx.arm.name)
    for q in file:
        prog = prog.move(ctx.to_model(q))
    return prog


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The teach/replay module."""
    cs = colour_sets(config.timed)
    m = cpn.Module("Teach")
    command = m.place("Command", cs.CMD, port="in")
    pose = m.place("Pose", cs.POSE, port="io")
    params = m.place("Params", cs.SETUP, port="io")
    goal = m.place("Goal", cs.GOAL, port="out")
    result = m.place("Result", cs.RESULT, port="out")
    file = m.place("File", cs.QLIST, init=[()])
    c, a, q, f = var("c", cs.CID), var("a", cs.ARG), var("q", cs.POSE), var("f", cs.QLIST)
    kd, s = var("kd", cs.KIND), var("s", cs.SETUP)

    record = m.transition("Record", guard=lambda kd: kd == "teach")
    m.arc(command, record, (c, kd, a))
    m.arc(pose, record, q, both=True)
    m.arc(file, record, f)
    m.arc(record, file, lambda f, q: f + (q,))
    m.arc(record, result, lambda c: (c, "done"))

    replay = m.transition("Replay", guard=lambda kd, f: kd == "replay" and len(f) > 0)
    m.arc(command, replay, (c, kd, a))
    m.arc(pose, replay, q, both=True)
    m.arc(file, replay, f, both=True)
    m.arc(params, replay, s, both=True)
    m.arc(replay, goal, lambda c, q, a, f, s: (c, "replay", q, a, f, settings.planning(s)))

    empty = m.transition("Replay Empty", guard=lambda kd, f: kd == "replay" and len(f) == 0)
    m.arc(command, empty, (c, kd, a))
    m.arc(file, empty, f, both=True)
    m.arc(empty, result, lambda c: (c, "empty teach file"))
    return m
