"""Parameter setting: speed override, limits, tool, user frame and gripper, as PMAC online commands.

``param (v,)`` (speed override) and ``set (p, values...)`` (joint speed and
acceleration limits, soft joint limits, tool length, user frame:
:data:`~.config.PARAMETERS`) are **proposed** to the safety check first
(``Proposed``); only a command the Safety module has validated against the
hardware (:func:`.settings.validate`) comes back (``Validated``) and is
applied: ``Apply`` updates the host's settings on ``Params`` (what the
planner and the safety check use, :mod:`.settings`) and sends the card its
online command (:func:`.settings.card_line`: ``%80``, ``I116=60 ..``,
``I113=45000 I114=-45000``, ``P101=50``).  The override is applied in one
place only, **on the card**: PMAC's ``%`` is its time-base override, so
``Execute`` stretches each segment's ``TM`` time by ``100 / v`` (the host
plans at the nominal speed).  ``grip (g,)`` sends ``M1=g`` (the gripper PLC
on the card acts on ``M1``).  Both wait for the card's reply before
reporting ``done``.

Seeded fault ``no_param_check``: proposals skip the safety check (``Propose``
puts them straight on ``Validated``), so an out-of-range value reaches the
card (whose own check marks ``PMAC'Bad Parameter``).

Ports
-----
=========  ======  =========  ==============================================
port       colour  direction  meaning
=========  ======  =========  ==============================================
Command    CMD     In         operator commands (this module takes ``param``, ``set``, ``grip``)
Result     RESULT  Out        ``(cid, "done")`` once the card replied
Params     SETUP   I/O        the host's validated settings (:mod:`.settings`)
Proposed   CMD     Out        a parameter command for the safety check
Validated  CMD     In         ... once the safety check accepted it
Request    REQ     Out        ``(cid, -2, "%80")`` / ``(cid, -2, "M1=1")`` to the link
Response   RESP    In         the card's reply ``(cid, -2, "ok")``
=========  ======  =========  ==============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]
['Propose', 'Apply', 'Set Gripper', 'Confirm']
"""

from __future__ import annotations

import cpn
from cpn import colours, var

from . import settings
from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module"]


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The parameter-setting module."""
    cs = colour_sets(config.timed)
    m = cpn.Module("Parameters")
    command = m.place("Command", cs.CMD, port="in")
    result = m.place("Result", cs.RESULT, port="out")
    params = m.place("Params", cs.SETUP, port="io")
    proposed = m.place("Proposed", cs.CMD, port="out")
    validated = m.place("Validated", cs.CMD, port="in")
    request = m.place("Request", cs.REQ, port="out")
    response = m.place("Response", cs.RESP, port="in")
    waiting = m.place("Waiting", cs.CID)
    c, a, s = var("c", cs.CID), var("a", cs.ARG), var("s", cs.SETUP)
    kd, k = var("kd", cs.KIND), var("k", colours.INT)
    st = var("st", colours.STRING)
    bypass = config.fault == "no_param_check"

    propose = m.transition("Propose", guard=lambda kd: kd in ("param", "set"))
    m.arc(command, propose, (c, kd, a))
    m.arc(propose, validated if bypass else proposed, (c, kd, a))

    apply = m.transition("Apply")
    m.arc(validated, apply, (c, kd, a))
    m.arc(params, apply, s)
    m.arc(apply, params, lambda s, kd, a: settings.apply(s, kd, a))
    m.arc(apply, request, lambda c, kd, a: (c, -2, settings.card_line(ctx, kd, a)))
    m.arc(apply, waiting, c)

    grip = m.transition("Set Gripper", guard=lambda kd: kd == "grip")
    m.arc(command, grip, (c, kd, a))
    m.arc(grip, request, lambda c, a: (c, -2, f"M1={a[0]}"))
    m.arc(grip, waiting, c)

    confirm = m.transition("Confirm", guard=lambda k: k == -2)
    m.arc(response, confirm, (c, k, st))
    m.arc(waiting, confirm, c)
    m.arc(confirm, result, lambda c, st: (c, "done" if st == "ok" else st))
    return m
