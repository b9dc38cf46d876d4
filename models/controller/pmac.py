"""PMAC (lower computer): motion program buffer, servo loop, gripper PLC.

The card takes requests from the link one at a time and replies to each:

* a segment line (``k >= 0``) is parsed with the card's own parser
  (:func:`robot.pmac.program.parse_program_line`) and stored in the rotary
  ``Buffer`` -- only while a ``Free Slots`` token is left (flow control: the
  request waits on the link until the servo frees a slot) -- and answered
  ``ok``; while the card is faulted it is refused (``fault``);
* ``??`` (``k = -1``) is answered once the buffer has drained: ``done``, or
  ``fault`` after a following error (which clears the fault);
* an online command (``k = -2``: ``%80`` override, ``M1=1`` gripper output)
  sets ``Variables``;
* a request equal to the last one (a retransmission) is answered again from
  ``Last`` without acting twice.

``Execute`` is the servo loop running the buffered segments in order (one
``TM`` move time each in the timed net).  ``Following Error`` (at most once,
``config.following_error``) kills the motion: the buffer is flushed (reset
arc) and the card is faulted.  ``Gripper PLC`` copies ``M1`` to the gripper.
Independently of the host's safety check, the card checks every stored
segment with the robot code (:meth:`RobotContext.check` of the parsed joint
values): an unsafe one is also put on ``Unsafe`` -- the place that must never
be marked.

Seeded fault ``buffer_overflow``: ``Store Segment`` ignores ``Free Slots``
(no flow control), so the buffer can exceed its size.

Ports
-----
=========  ======  =========  =============================================
port       colour  direction  meaning
=========  ======  =========  =============================================
Request    REQ     In         requests delivered by the link
Response   RESP    Out        the card's replies
=========  ======  =========  =============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]  # doctest: +NORMALIZE_WHITESPACE
['Store Segment', 'Refuse Segment', 'Answer Duplicate', 'Execute', 'Following Error',
 'Report Status', 'Online Command', 'Gripper PLC']
"""

from __future__ import annotations

import cpn
from cpn import colours, ms, var

from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module", "online"]


def online(line: str, vars: tuple[int, int]) -> tuple[int, int]:
    """The card's variables ``(override %, M1)`` after online command ``line``.

    >>> online("%80", (100, 0)), online("M1=1", (100, 0))
    ((80, 0), (100, 1))
    """
    ov, m1 = vars
    text = line.strip().upper()
    if text.startswith("%"):
        ov = int(float(text[1:]))
    elif text.startswith("M1="):
        m1 = int(float(text[3:]))
    return (ov, m1)


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The PMAC module (``buffer_overflow``: no flow control)."""
    cs = colour_sets(config.timed)
    timed = config.timed
    srv = config.servo_period_us if timed else None
    m = cpn.Module("PMAC")
    request = m.place("Request", cs.REQ, port="in")
    response = m.place("Response", cs.RESP, port="out")
    buffer = m.place("Buffer", cs.REQ)
    free = m.place("Free Slots", cs.UNIT, init=[()] * config.buffer_size)
    last = m.place("Last", cs.LAST, init=[(0, -9, "")])
    servo = m.place("Servo", cs.INT, init=[0])
    faulted = m.place("Faulted", cs.BOOL, init=[False])
    fe_budget = m.place("FE Budget", cs.UNIT, init=[()] if config.following_error else [])
    variables = m.place("Variables", cs.VARS, init=[(100, 0)])
    gripper = m.place("Gripper", cs.INT, init=[0])
    unsafe = m.place("Unsafe", cs.REQ)
    c, k, line = var("c", cs.CID), var("k", colours.INT), var("line", colours.STRING)
    c0, k0, s0 = var("c0", cs.CID), var("k0", colours.INT), var("s0", colours.STRING)
    n, f = var("n", colours.INT), var("f", colours.BOOL)
    vv, gr = var("vv", cs.VARS), var("gr", colours.INT)

    def fresh(c, k, c0, k0):
        return (c, k) != (c0, k0)

    store = m.transition("Store Segment", guard=lambda c, k, c0, k0: k >= 0 and fresh(c, k, c0, k0))
    m.arc(request, store, (c, k, line))
    m.arc(last, store, (c0, k0, s0))
    m.arc(faulted, store, False, both=True)
    if config.fault != "buffer_overflow":
        m.arc(free, store, None)
    m.arc(store, buffer, (c, k, line))
    m.arc(store, last, (c, k, "ok"))
    m.arc(store, response, (c, k, "ok"), delay=srv)
    m.arc(store, unsafe, lambda c, k, line: ms() if ctx.check(ctx.parse_line(line)) is None
          else ms((c, k, line)))

    refuse = m.transition("Refuse Segment", guard=lambda c, k, c0, k0: k >= 0 and fresh(c, k, c0, k0))
    m.arc(request, refuse, (c, k, line))
    m.arc(last, refuse, (c0, k0, s0))
    m.arc(faulted, refuse, True, both=True)
    m.arc(refuse, last, (c, k, "fault"))
    m.arc(refuse, response, (c, k, "fault"), delay=srv)

    dup = m.transition("Answer Duplicate", guard=lambda c, k, c0, k0: not fresh(c, k, c0, k0))
    m.arc(request, dup, (c, k, line))
    m.arc(last, dup, (c0, k0, s0), both=True)
    m.arc(dup, response, lambda c, k, s0: (c, k, s0), delay=srv)

    execute = m.transition("Execute", guard=lambda k, n: k == n)
    m.arc(buffer, execute, (c, k, line))
    m.arc(servo, execute, n)
    m.arc(execute, servo, lambda n: n + 1,
          delay=(lambda line: ctx.move_time_us(line)) if timed else None)
    m.arc(execute, free, None)

    ferr = m.transition("Following Error", guard=lambda k, n: k == n)
    m.arc(buffer, ferr, (c, k, line))
    m.arc(servo, ferr, n, both=True)
    m.arc(fe_budget, ferr, None)
    m.arc(faulted, ferr, False)
    m.arc(ferr, faulted, True)
    m.reset(buffer, ferr)
    m.reset(free, ferr)
    m.arc(ferr, free, ms(*[()] * config.buffer_size))

    status = m.transition("Report Status", guard=lambda c, k, c0, k0: k == -1 and fresh(c, k, c0, k0))
    m.arc(request, status, (c, k, line))
    m.arc(last, status, (c0, k0, s0))
    m.arc(faulted, status, f)
    m.arc(servo, status, n)
    m.inhibitor(buffer, status)
    m.arc(status, faulted, False)
    m.arc(status, servo, 0)
    m.arc(status, last, lambda c, f: (c, -1, "fault" if f else "done"))
    m.arc(status, response, lambda c, f: (c, -1, "fault" if f else "done"), delay=srv)

    cmd = m.transition("Online Command", guard=lambda c, k, c0, k0: k == -2 and fresh(c, k, c0, k0))
    m.arc(request, cmd, (c, k, line))
    m.arc(last, cmd, (c0, k0, s0))
    m.arc(variables, cmd, vv)
    m.arc(cmd, variables, lambda line, vv: online(line, vv))
    m.arc(cmd, last, (c, k, "ok"))
    m.arc(cmd, response, (c, k, "ok"), delay=srv)

    plc = m.transition("Gripper PLC", guard=lambda vv, gr: vv[1] != gr)
    m.arc(variables, plc, vv, both=True)
    m.arc(gripper, plc, gr)
    m.arc(plc, gripper, lambda vv: vv[1])
    return m
