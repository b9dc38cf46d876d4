"""Parameter setting: speed override and gripper output, as PMAC online commands.

``param (v,)`` records the speed override on the host (the ``Params`` place,
what the HMI displays) and sends the PMAC online command ``%v``.  The override
is applied in one place only, **on the card**: PMAC's ``%`` is its time-base
override, so ``Execute`` stretches each segment's ``TM`` time by ``100 / v``
(the host plans at the nominal speed).  ``grip (g,)`` sends
``M1=g`` (the gripper PLC on the card acts on ``M1``).  Both wait for the
card's reply before reporting ``done``.

Ports
-----
========  ======  =========  ==============================================
port      colour  direction  meaning
========  ======  =========  ==============================================
Command   CMD     In         operator commands (this module takes ``param``, ``grip``)
Result    RESULT  Out        ``(cid, "done")`` once the card replied
Params    INT     I/O        the speed override, percent
Request   REQ     Out        ``(cid, -2, "%80")`` / ``(cid, -2, "M1=1")`` to the link
Response  RESP    In         the card's reply ``(cid, -2, "ok")``
========  ======  =========  ==============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]
['Set Parameter', 'Set Gripper', 'Confirm']
"""

from __future__ import annotations

import cpn
from cpn import colours, var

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
    params = m.place("Params", cs.INT, port="io")
    request = m.place("Request", cs.REQ, port="out")
    response = m.place("Response", cs.RESP, port="in")
    waiting = m.place("Waiting", cs.CID)
    c, a, v = var("c", cs.CID), var("a", cs.ARG), var("v", colours.INT)
    kd, k = var("kd", cs.KIND), var("k", colours.INT)
    st = var("st", colours.STRING)

    set_param = m.transition("Set Parameter", guard=lambda kd: kd == "param")
    m.arc(command, set_param, (c, kd, a))
    m.arc(params, set_param, v)
    m.arc(set_param, params, lambda a: a[0])
    m.arc(set_param, request, lambda c, a: (c, -2, f"%{a[0]}"))
    m.arc(set_param, waiting, c)

    grip = m.transition("Set Gripper", guard=lambda kd: kd == "grip")
    m.arc(command, grip, (c, kd, a))
    m.arc(grip, request, lambda c, a: (c, -2, f"M1={a[0]}"))
    m.arc(grip, waiting, c)

    confirm = m.transition("Confirm", guard=lambda k: k == -2)
    m.arc(response, confirm, (c, k, st))
    m.arc(waiting, confirm, c)
    m.arc(confirm, result, lambda c, st: (c, "done" if st == "ok" else st))
    return m
