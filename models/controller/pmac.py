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
  ``Last`` without acting twice;
* with ``config.early_timeout`` a request *older* than the last one (a late
  duplicate overtaken by its successor on the link, in the order of
  :func:`.communication.seq`) is dropped (``Drop Stale``): it was answered
  already, and storing it again would run a segment twice.  Every segment
  stored is recorded on ``Stored`` (``(cid, k)``) so that "no segment is
  stored twice" can be checked.

``Execute`` is the servo loop running the buffered segments in order.  In the
timed net a segment takes its ``TM`` move time stretched by the card's speed
override (``%v`` sets the time base: ``TM * 100 / v``); this is the only place
where the override acts.  ``Following Error`` (at most once,
``config.following_error``) kills the motion: the buffer is flushed (reset
arc) and the card is faulted.  ``Gripper PLC`` copies ``M1`` to the gripper.
Independently of the host's safety check, the card checks every stored
segment (:class:`CardCheck` of the joint values parsed by the card's own
parser): its soft limits (:data:`CARD_LIMITS`, restated here from the
reference's joint ranges, checked with ``arm.check_limits`` of an arm built
with them) and its own table-height check on the tool position (``fkine``,
``z >= config.z_min``).  It shares no code and no cache with
:meth:`RobotContext.check`, the host's safety check.  An unsafe segment is
also put on ``Unsafe`` -- the place that must never be marked.

Seeded fault ``buffer_overflow``: ``Store Segment`` ignores ``Free Slots``
(no flow control), so the buffer can exceed its size.  Seeded fault
``naive_dedup``: the card recognises only a copy of its *last* request as a
duplicate and has no ``Drop Stale`` (it shows with ``early_timeout``: an older
duplicate is acted on again, a segment stored twice).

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
>>> card = CardCheck(VERIFY)
>>> card.violation((64.63, 79.93, 137.0, 84.56))
'soft limit: joint 1 = 64.63 outside [-50, 50]'
>>> card.violation((4.63, 79.93, 200.0, 84.56))
'table: z = 187.0 mm < 200.0 mm'
>>> card.violation((44.23, 75.83, 87.0, 60.07)) is None
True
"""

from __future__ import annotations

import functools
import math
from typing import Optional

import numpy as np

import cpn
from cpn import colours, ms, var
from robot.arms import scara
from robot.errors import RobotError
from robot.kinematics import SerialArm

from .colours import colour_sets
from .communication import seq
from .config import Config
from .context import RobotContext

__all__ = ["module", "online", "CARD_LIMITS", "CardCheck"]

#: The card's soft limits (PMAC Ixx13 / Ixx14), restated from the reference's
#: joint ranges of the SCARA, in token units (deg, deg, mm, deg).
CARD_LIMITS: tuple[tuple[float, float], ...] = ((-50.0, 50.0), (-88.0, 88.0), (0.0, 210.0), (-360.0, 360.0))

#: Which joints are revolute (their values are degrees on the card).
_REVOLUTE = (True, True, False, True)


class CardCheck:
    """The card's own check of a stored segment (independent of the host's).

    ``arm.check_limits`` of an arm with the geometry of ``robot.arms.scara()``
    and the limits :data:`CARD_LIMITS`; the table check is the tool height
    from ``fkine``.  Cached per card.
    """

    def __init__(self, config: Config) -> None:
        ref = scara()
        links = [link.replace(qlim=tuple(math.radians(v) for v in lim) if rev else lim)
                 for link, lim, rev in zip(ref.links, CARD_LIMITS, _REVOLUTE)]
        self.arm = SerialArm("pmac-card", links, "standard", base=ref.base, tool=ref.tool)
        self.z_min = config.z_min
        self.violation = functools.lru_cache(maxsize=None)(self._violation)

    def _violation(self, q: tuple[float, ...]) -> Optional[str]:
        qm = np.array([math.radians(v) if rev else v for v, rev in zip(q, _REVOLUTE)])
        try:
            self.arm.check_limits(qm)
        except RobotError:
            for j, (v, (lo, hi)) in enumerate(zip(q, CARD_LIMITS)):
                if not lo - 1e-6 <= v <= hi + 1e-6:
                    return f"soft limit: joint {j + 1} = {v:g} outside [{lo:g}, {hi:g}]"
            return "soft limit"
        z = float(self.arm.fkine(qm)[2, 3])
        if z < self.z_min - 1e-6:
            return f"table: z = {z:.1f} mm < {self.z_min:.1f} mm"
        return None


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

    card = CardCheck(config)

    naive = config.fault == "naive_dedup"

    def fresh(c, k, c0, k0):
        if naive:                   # only the last request is recognised as old
            return (c, k) != (c0, k0)
        return seq(c, k) > seq(c0, k0)

    store = m.transition("Store Segment", guard=lambda c, k, c0, k0: k >= 0 and fresh(c, k, c0, k0))
    m.arc(request, store, (c, k, line))
    m.arc(last, store, (c0, k0, s0))
    m.arc(faulted, store, False, both=True)
    if config.fault != "buffer_overflow":
        m.arc(free, store, None)
    m.arc(store, buffer, (c, k, line))
    m.arc(store, last, (c, k, "ok"))
    m.arc(store, response, (c, k, "ok"), delay=srv)
    m.arc(store, unsafe, lambda c, k, line: ms() if card.violation(ctx.parse_line(line)) is None
          else ms((c, k, line)))
    if config.early_timeout:
        stored = m.place("Stored", cs.RID)
        m.arc(store, stored, (c, k))

    refuse = m.transition("Refuse Segment", guard=lambda c, k, c0, k0: k >= 0 and fresh(c, k, c0, k0))
    m.arc(request, refuse, (c, k, line))
    m.arc(last, refuse, (c0, k0, s0))
    m.arc(faulted, refuse, True, both=True)
    m.arc(refuse, last, (c, k, "fault"))
    m.arc(refuse, response, (c, k, "fault"), delay=srv)

    dup = m.transition("Answer Duplicate", guard=lambda c, k, c0, k0: (c, k) == (c0, k0))
    m.arc(request, dup, (c, k, line))
    m.arc(last, dup, (c0, k0, s0), both=True)
    m.arc(dup, response, lambda c, k, s0: (c, k, s0), delay=srv)

    if config.early_timeout and not naive:
        drop = m.transition("Drop Stale", guard=lambda c, k, c0, k0: seq(c, k) < seq(c0, k0))
        m.arc(request, drop, (c, k, line))
        m.arc(last, drop, (c0, k0, s0), both=True)

    execute = m.transition("Execute", guard=lambda k, n: k == n)
    m.arc(buffer, execute, (c, k, line))
    m.arc(servo, execute, n)
    if timed:   # the card's time base: TM stretched by the speed override
        m.arc(variables, execute, vv, both=True)
        m.arc(execute, servo, lambda n: n + 1,
              delay=lambda line, vv: int(round(ctx.move_time_us(line) * 100 / vv[0])))
    else:
        m.arc(execute, servo, lambda n: n + 1)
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
