"""Safety check: joint limits, workspace, emergency stop, PMAC faults.

Every planned move is checked *before* any of it is sent: each segment's
joint pose must be within the joint limits (``arm.within_limits`` /
``arm.check_limits`` of :mod:`robot.kinematics`) and its tool centre above
the table (``fkine``, ``z >= config.z_min``); a plan with a node that has no
IK solution is a workspace violation.  Once the operator has pressed the
emergency stop (at most once, ``config.estop``) it stays latched and every
later move is refused.  A following-error fault reported by the card is
turned into the command's result.

Seeded fault ``no_safety``: ``Check`` approves every plan (no guard) and
``Reject`` is left out.  The E-stop is kept: ``Check`` is still inhibited by
the latch and ``Refuse E-Stop`` refuses every move once it is latched.

Ports
-----
========  ======  =========  ==============================================
port      colour  direction  meaning
========  ======  =========  ==============================================
Planned   GOAL    In         a planned move
Approved  GOAL    Out        the move, if safe
Result    RESULT  Out        ``(cid, "unsafe: ...")``, ``"estop"``, ``"fault: ..."``
Fault     RESP    In         the card reported a fault for a move
========  ======  =========  ==============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]
['Check', 'Reject', 'Press E-Stop', 'Refuse E-Stop', 'Handle Fault']
"""

from __future__ import annotations

from typing import Optional

import cpn
from cpn import colours, var

from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module", "why_unsafe"]


def why_unsafe(ctx: RobotContext, g: tuple) -> Optional[str]:
    """Why the plan of goal ``g`` is unsafe, or ``None``."""
    return ctx.check_plan(ctx.plan(*g[1:]))


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The safety-check module (no plan check when ``config.fault == "no_safety"``)."""
    cs = colour_sets(config.timed)
    m = cpn.Module("Safety")
    planned = m.place("Planned", cs.GOAL, port="in")
    approved = m.place("Approved", cs.GOAL, port="out")
    result = m.place("Result", cs.RESULT, port="out")
    fault = m.place("Fault", cs.RESP, port="in")
    button = m.place("E-Stop Button", cs.UNIT, init=[()] if config.estop else [])
    latched = m.place("E-Stop Latched", cs.UNIT)
    g, c, k, st = var("g", cs.GOAL), var("c", cs.CID), var("k", colours.INT), var("st", colours.STRING)
    bypass = config.fault == "no_safety"

    check = m.transition("Check", guard=None if bypass else (lambda g: why_unsafe(ctx, g) is None))
    m.arc(planned, check, g)
    m.arc(check, approved, g)
    m.inhibitor(latched, check)
    if not bypass:
        reject = m.transition("Reject", guard=lambda g: why_unsafe(ctx, g) is not None)
        m.arc(planned, reject, g)
        m.arc(reject, result, lambda g: (g[0], "unsafe: " + why_unsafe(ctx, g)))

    press = m.transition("Press E-Stop")
    m.arc(button, press, None)
    m.arc(press, latched, None)

    # a move the check would approve is refused while the E-stop is latched
    # (an unsafe one is rejected as unsafe); without the check, every move
    refuse = m.transition("Refuse E-Stop", guard=None if bypass else (lambda g: why_unsafe(ctx, g) is None))
    m.arc(planned, refuse, g)
    m.arc(latched, refuse, None, both=True)
    m.arc(refuse, result, lambda g: (g[0], "estop"))

    handle = m.transition("Handle Fault")
    m.arc(fault, handle, (c, k, st))
    m.arc(handle, result, lambda c: (c, "fault: following error"))
    return m
