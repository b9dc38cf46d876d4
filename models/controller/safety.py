"""Safety check: joint limits, soft limits, workspace; parameter validation.

Every planned move is checked *before* any of it is sent: each segment's
joint pose must be within the joint limits (``arm.within_limits`` /
``arm.check_limits`` of :mod:`robot.kinematics`) and the operator's soft
limits (the host's settings, :mod:`.settings`), and its tool tip above the
table (``fkine`` with the tool, ``z >= config.z_min``); a plan with a node
that has no IK solution is a workspace violation.  Every parameter command
(``param``, ``set``) is validated against the hardware
(:func:`.settings.validate`) before the parameter module may apply it and
send it to the card.  (The E-stop latch and the card's faults are the
System module's business, :mod:`.system`.)

Seeded fault ``no_safety``: ``Check`` approves every plan (no guard) and
``Reject`` is left out.

Ports
-----
=========  ======  =========  ==============================================
port       colour  direction  meaning
=========  ======  =========  ==============================================
Planned    GOAL    In         a planned move
Approved   GOAL    Out        the move, if safe
Result     RESULT  Out        ``(cid, "unsafe: ...")``, ``"invalid parameter: ..."``
Params     SETUP   I/O        the host's settings (read: soft limits, tool)
Proposed   CMD     In         a parameter command to validate
Validated  CMD     Out        ... if valid
=========  ======  =========  ==============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]
['Check', 'Reject', 'Validate Parameter', 'Reject Parameter']
"""

from __future__ import annotations


import cpn
from cpn import var

from . import settings
from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module", "why_unsafe"]


def why_unsafe(ctx: RobotContext, g: tuple, setup: tuple | None = None) -> str | None:
    """Why the plan of goal ``g`` is unsafe under the settings ``setup`` (default: none set), or ``None``."""
    if setup is None:
        return ctx.check_plan(ctx.goal_plan(g))
    return ctx.check_plan(ctx.goal_plan(g), settings.soft_limits(setup), settings.tool(setup))


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The safety-check module (no plan check when ``config.fault == "no_safety"``)."""
    cs = colour_sets(config.timed)
    m = cpn.Module("Safety")
    planned = m.place("Planned", cs.GOAL, port="in")
    approved = m.place("Approved", cs.GOAL, port="out")
    result = m.place("Result", cs.RESULT, port="out")
    params = m.place("Params", cs.SETUP, port="io")
    proposed = m.place("Proposed", cs.CMD, port="in")
    validated = m.place("Validated", cs.CMD, port="out")
    g, s = var("g", cs.GOAL), var("s", cs.SETUP)
    c, kd, a = var("c", cs.CID), var("kd", cs.KIND), var("a", cs.ARG)
    bypass = config.fault == "no_safety"

    check = m.transition("Check", guard=None if bypass else (lambda g, s: why_unsafe(ctx, g, s) is None))
    m.arc(planned, check, g)
    m.arc(params, check, s, both=True)
    m.arc(check, approved, g)
    if not bypass:
        reject = m.transition("Reject", guard=lambda g, s: why_unsafe(ctx, g, s) is not None)
        m.arc(planned, reject, g)
        m.arc(params, reject, s, both=True)
        m.arc(reject, result, lambda g, s: (g[0], "unsafe: " + why_unsafe(ctx, g, s)))

    ok = m.transition("Validate Parameter", guard=lambda s, kd, a: settings.validate(ctx, s, kd, a) is None)
    m.arc(proposed, ok, (c, kd, a))
    m.arc(params, ok, s, both=True)
    m.arc(ok, validated, (c, kd, a))

    bad = m.transition("Reject Parameter", guard=lambda s, kd, a: settings.validate(ctx, s, kd, a) is not None)
    m.arc(proposed, bad, (c, kd, a))
    m.arc(params, bad, s, both=True)
    m.arc(bad, result, lambda c, s, kd, a: (c, settings.validate(ctx, s, kd, a)))
    return m
