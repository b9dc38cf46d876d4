"""PMAC (lower computer): motion program buffer, servo loop, PLC, system state.

The card takes requests from the link one at a time and replies to each:

* a segment line (``k >= 0``) is parsed with the card's own parser
  (:func:`robot.pmac.program.parse_program_line`) and stored in the rotary
  ``Buffer`` -- only while a ``Free Slots`` token is left (flow control: the
  request waits on the link until the servo frees a slot) -- and answered
  ``ok``; while the card is faulted or its motors are killed it is refused
  (``fault: ...``);
* ``??`` (``k = -1``) is answered once the buffer has drained: ``done``, or
  ``fault: following error`` / ``fault: estop`` while the card is faulted
  (the fault stays until the host's reset);
* an online command (``k = -2``) sets ``Variables`` (``%80`` override,
  ``M1=1`` gripper output, ``P101=`` tool length; other I- and P-variable
  assignments are stored as on the card), or is a system command:
  ``#1$..`` closes the loops (``Amplifiers``), ``#1HM..`` homes
  (``Home Complete``), ``&1A#1$..`` resets (clears ``Faulted``, releases the
  E-stop input, closes the loops), ``#1K..`` kills the motors;
* the card checks every parameter assignment against its own bounds
  (:class:`CardParams`: :data:`CARD_LIMITS`, :data:`CARD_BOUNDS`, restated,
  not the host's :mod:`.settings`); one outside them is put on ``Bad
  Parameter`` -- a place that must never be marked;
* a segment stored while the axes are not homed is put on ``Unhomed
  Motion`` -- a place that must never be marked;
* a request equal to the last one (a retransmission) is answered again from
  ``Last`` without acting twice;
* with ``config.early_timeout`` a request *older* than the last one (a late
  duplicate overtaken by its successor on the link, in the order of
  :func:`.communication.seq`) is dropped (``Drop Stale``): it was answered
  already, and storing it again would run a segment twice.  Every segment
  stored is recorded on ``Stored`` (``(cid, k)``) so that "no segment is
  stored twice" can be checked.

``Execute`` is the servo loop running the buffered segments in order, while
the loops are closed.  In the
timed net a segment takes its ``TM`` move time stretched by the card's speed
override (``%v`` sets the time base: ``TM * 100 / v``); this is the only place
where the override acts.  ``Following Error`` (at most once,
``config.following_error``) kills the motion: the buffer is flushed (reset
arc), the motors are killed and the card is faulted.  The PLC scan:
``Gripper PLC`` copies ``M1`` to the gripper; ``E-Stop Interlock`` reacts to
the E-stop input wired from the operator's button: it flushes the buffer,
kills the motors, drops ``Home Complete`` and faults the card (seeded fault
``no_interlock``: it only sets the fault, the motion goes on).  With the
card's own cycle (``config.card_cycle``) both are part of its PLC scan
(:mod:`.cardcycle`: ``PLC Scan``, ``E-Stop Scan``) instead.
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
E-Stop     UNIT    In         the E-stop input (wired from the operator's button)
=========  ======  =========  =============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]  # doctest: +NORMALIZE_WHITESPACE
['Store Segment', 'Refuse Segment', 'Answer Duplicate', 'Execute', 'Following Error',
 'Report Status', 'Online Command', 'Enable', 'Home', 'Reset', 'Kill', 'Gripper PLC',
 'E-Stop Interlock']
>>> card = CardCheck(VERIFY)
>>> card.violation((64.63, 79.93, 137.0, 84.56))
'soft limit: joint 1 = 64.63 outside [-50, 50]'
>>> card.violation((4.63, 79.93, 200.0, 84.56))
'table: z = 187.0 mm < 200.0 mm'
>>> card.violation((44.23, 75.83, 87.0, 60.07)) is None
True
>>> card.violation((4.63, 79.93, 137.0, 84.56), 100.0)       # a 100 mm tool reaches below the table
'table: z = 150.0 mm < 200.0 mm'
>>> CardParams(4).violation("I116=60 I216=60"), CardParams(4).violation("I117=5")
(None, 'I117 = 5 outside [0, 1]')
"""

from __future__ import annotations

import functools
import math
import re

import numpy as np

import cpn
from cpn import colours, ms, var
from robot.arms import scara
from robot.errors import RobotError
from robot.kinematics import SerialArm

from .colours import colour_sets
from .communication import seq
from .config import Config
from .card_data import CARD_ARMS, CARD_BOUNDS, CARD_LIMITS
from .context import RobotContext

__all__ = ["module", "online", "CARD_LIMITS", "CARD_ARMS", "CARD_BOUNDS", "CardCheck", "CardParams"]


_ASSIGN = re.compile(r"([IPM])(\d+)\s*=\s*(-?\d+(?:\.\d*)?)")


class CardCheck:
    """The card's own check of a stored segment (independent of the host's).

    ``arm.check_limits`` of an arm with the geometry of ``robot.arms.scara()``
    and the limits :data:`CARD_LIMITS`; the table check is the tool height
    from ``fkine``.  Cached per card.
    """

    def __init__(self, config: Config) -> None:
        from robot.arms import hp6

        ref = hp6() if config.arm == "hp6" else scara()
        self.limits, self.revolute = CARD_ARMS[config.arm]
        links = [link.replace(qlim=tuple(math.radians(v) for v in lim) if rev else lim)
                 for link, lim, rev in zip(ref.links, self.limits, self.revolute)]
        self.arm = SerialArm("pmac-card", links, "standard", base=ref.base, tool=ref.tool)
        self.z_min = config.z_min
        self.violation = functools.lru_cache(maxsize=None)(self._violation)

        self._arms = {0.0: self.arm}

    def _arm(self, tool: float) -> SerialArm:
        if tool not in self._arms:
            from robot.transforms import transl

            self._arms[tool] = self.arm.replace(tool=transl(0.0, 0.0, float(tool)))
        return self._arms[tool]

    def _violation(self, q: tuple[float, ...], tool: float = 0.0) -> str | None:
        qm = np.array([math.radians(v) if rev else v for v, rev in zip(q, self.revolute)])
        try:
            self.arm.check_limits(qm)
        except RobotError:
            for j, (v, (lo, hi)) in enumerate(zip(q, self.limits)):
                if not lo - 1e-6 <= v <= hi + 1e-6:
                    return f"soft limit: joint {j + 1} = {v:g} outside [{lo:g}, {hi:g}]"
            return "soft limit"
        z = float(self._arm(tool).fkine(qm)[2, 3])
        if z < self.z_min - 1e-6:
            return f"table: z = {z:.1f} mm < {self.z_min:.1f} mm"
        return None


class CardParams:
    """The card's own check of the variables an online command assigns.

    Motor soft limits ``Ixx13`` / ``Ixx14`` (counts, 1000 per deg / mm) must
    lie within :data:`CARD_LIMITS`; the other items within :data:`CARD_BOUNDS`.
    """

    def __init__(self, motors: int, arm: str = "scara") -> None:
        self.motors = motors
        self.limits = CARD_ARMS[arm][0]
        self.violation = functools.lru_cache(maxsize=None)(self._violation)

    def _violation(self, line: str) -> str | None:
        text = line.strip().upper()
        if text.startswith("%"):
            lo, hi = CARD_BOUNDS["%"]
            v = float(text[1:])
            return None if lo <= v <= hi else f"% = {v:g} outside [{lo:g}, {hi:g}]"
        for kind, num, val in _ASSIGN.findall(text):
            n, v = int(num), float(val)
            name = f"{kind}{n}"
            if kind == "I" and 1 <= n // 100 <= self.motors:
                motor, item = n // 100, n % 100
                if item in (13, 14):
                    lo, hi = self.limits[motor - 1] if motor <= len(self.limits) else (-math.inf, math.inf)
                    if not lo * 1000 - 1e-6 <= v <= hi * 1000 + 1e-6:
                        return f"{name} = {v:g} outside [{lo * 1000:g}, {hi * 1000:g}]"
                    continue
                name = f"I{item}"
            bounds = CARD_BOUNDS.get(name)
            if bounds and not bounds[0] <= v <= bounds[1]:
                return f"{kind}{num} = {v:g} outside [{bounds[0]:g}, {bounds[1]:g}]"
        return None


def online(line: str, vars: tuple[int, int, float]) -> tuple[int, int, float]:
    """The card's variables ``(override %, M1, P101 tool)`` after online command ``line``.

    >>> online("%80", (100, 0, 0.0)), online("M1=1", (100, 0, 0.0)), online("P101=50", (100, 0, 0.0))
    ((80, 0, 0.0), (100, 1, 0.0), (100, 0, 50.0))
    """
    ov, m1, tool = vars
    text = line.strip().upper()
    if text.startswith("%"):
        ov = int(float(text[1:]))
    for kind, num, val in _ASSIGN.findall(text):
        if (kind, num) == ("M", "1"):
            m1 = int(float(val))
        elif (kind, num) == ("P", "101"):
            tool = float(val)
    return (ov, m1, tool)


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The PMAC module (``buffer_overflow``: no flow control; ``no_interlock``: E-stop only flags)."""
    # Long by design: a net's description: one place, transition or arc per line.
    from .system import system_lines

    cs = colour_sets(config.timed)
    timed = config.timed
    if timed:
        from .timing import reply_delay

        srv = lambda: reply_delay(config.servo_period_us, config.servo_phase)  # noqa: E731
    else:
        srv = None
    m = cpn.Module("PMAC")
    request = m.place("Request", cs.REQ, port="in")
    response = m.place("Response", cs.RESP, port="out")
    estop = m.place("E-Stop", cs.UNIT, port="in")
    buffer = m.place("Buffer", cs.REQ)
    free = m.place("Free Slots", cs.UNIT, init=[()] * config.buffer_size)
    last = m.place("Last", cs.LAST, init=[(0, -9, "")])
    servo = m.place("Servo", cs.INT, init=[0])
    faulted = m.place("Faulted", cs.STRING, init=[""])
    amps = m.place("Amplifiers", cs.BOOL, init=[False])
    homed = m.place("Home Complete", cs.BOOL, init=[False])
    if config.shared_faults:   # one fault in a run: shared with the E-stop button (System)
        fe_budget = m.place("Fault Budget", cs.UNIT, init=[()] if (config.estop or config.following_error) else [],
                            fusion="Fault Budget")
    else:
        fe_budget = m.place("FE Budget", cs.UNIT, init=[()] if config.following_error else [])
    variables = m.place("Variables", cs.VARS, init=[(100, 0, 0.0)])
    gripper = m.place("Gripper", cs.INT, init=[0])
    unsafe = m.place("Unsafe", cs.REQ)
    unhomed = m.place("Unhomed Motion", cs.REQ)
    bad = m.place("Bad Parameter", cs.REQ)
    c, k, line = var("c", cs.CID), var("k", colours.INT), var("line", colours.STRING)
    c0, k0, s0 = var("c0", cs.CID), var("k0", colours.INT), var("s0", colours.STRING)
    n, f = var("n", colours.INT), var("f", colours.STRING)
    vv, gr = var("vv", cs.VARS), var("gr", colours.INT)
    a, h = var("a", colours.BOOL), var("h", colours.BOOL)

    card = CardCheck(config)
    params = CardParams(ctx.arm.n, config.arm)
    lines = system_lines(ctx.arm.n)
    system = set(lines.values())

    naive = config.fault == "naive_dedup"

    def fresh(c, k, c0, k0):
        if naive:                   # only the last request is recognised as old
            return (c, k) != (c0, k0)
        return seq(c, k) > seq(c0, k0)

    def why_not_ready(f: str, a: bool) -> str:
        return "fault: " + (f or "motors killed")

    store = m.transition("Store Segment", guard=lambda c, k, c0, k0: k >= 0 and fresh(c, k, c0, k0))
    m.arc(request, store, (c, k, line))
    m.arc(last, store, (c0, k0, s0))
    m.arc(faulted, store, "", both=True)
    m.arc(amps, store, True, both=True)
    m.arc(homed, store, h, both=True)
    m.arc(variables, store, vv, both=True)
    if config.fault != "buffer_overflow":
        m.arc(free, store, None)
    m.arc(store, buffer, (c, k, line))
    m.arc(store, last, (c, k, "ok"))
    m.arc(store, response, (c, k, "ok"), delay=srv)
    m.arc(store, unsafe, lambda c, k, line, vv: ms() if card.violation(ctx.parse_line(line), vv[2]) is None
          else ms((c, k, line)))
    m.arc(store, unhomed, lambda c, k, line, h: ms() if h else ms((c, k, line)))
    if config.early_timeout:
        stored = m.place("Stored", cs.RID)
        m.arc(store, stored, (c, k))

    refuse = m.transition("Refuse Segment", guard=lambda c, k, c0, k0, f, a: k >= 0 and fresh(c, k, c0, k0)
                          and (f != "" or not a))
    m.arc(request, refuse, (c, k, line))
    m.arc(last, refuse, (c0, k0, s0))
    m.arc(faulted, refuse, f, both=True)
    m.arc(amps, refuse, a, both=True)
    m.arc(refuse, last, lambda c, k, f, a: (c, k, why_not_ready(f, a)))
    m.arc(refuse, response, lambda c, k, f, a: (c, k, why_not_ready(f, a)), delay=srv)

    dup = m.transition("Answer Duplicate", guard=lambda c, k, c0, k0: (c, k) == (c0, k0))
    m.arc(request, dup, (c, k, line))
    m.arc(last, dup, (c0, k0, s0), both=True)
    m.arc(dup, response, lambda c, k, s0: (c, k, s0), delay=srv)

    if config.early_timeout and not naive:
        drop = m.transition("Drop Stale", guard=lambda c, k, c0, k0: seq(c, k) < seq(c0, k0))
        m.arc(request, drop, (c, k, line))
        m.arc(last, drop, (c0, k0, s0), both=True)

    def flush(t: cpn.Transition) -> None:
        m.reset(buffer, t)
        m.reset(free, t)
        m.arc(t, free, ms(*[()] * config.buffer_size))
        if in_motion is not None:
            m.reset(in_motion, t)

    in_motion = None
    if config.card_cycle:       # the card's own interrupts (timed subnet, cardcycle.py)
        from . import cardcycle

        in_motion = m.place("In Motion", cs.MOVING)
        in_position = m.place("In Position", cs.BOOL, init=[True])
        m.substitute("Card Cycle", cardcycle.module(config, ctx), {
            "Buffer": buffer, "Free Slots": free, "Servo": servo, "Amplifiers": amps, "Faulted": faulted,
            "Variables": variables, "Gripper": gripper, "In Motion": in_motion, "In Position": in_position,
            "E-Stop": estop, "Home Complete": homed})
    else:
        execute = m.transition("Execute", guard=lambda k, n: k == n)
        m.arc(buffer, execute, (c, k, line))
        m.arc(servo, execute, n)
        m.arc(amps, execute, True, both=True)
        if timed:   # the card's time base: TM stretched by the speed override
            m.arc(variables, execute, vv, both=True)
            m.arc(execute, servo, lambda n: n + 1,
                  delay=lambda line, vv: int(round(ctx.move_time_us(line) * 100 / vv[0])))
        else:
            m.arc(execute, servo, lambda n: n + 1)
        m.arc(execute, free, None)

        fe_on = config.following_error
        ferr = m.transition("Following Error", guard=lambda k, n: fe_on and k == n)
        m.arc(buffer, ferr, (c, k, line))
        m.arc(servo, ferr, n, both=True)
        m.arc(fe_budget, ferr, None)
        m.arc(faulted, ferr, "")
        m.arc(amps, ferr, a)
        m.arc(ferr, faulted, "following error")
        m.arc(ferr, amps, False)
        flush(ferr)

    status = m.transition("Report Status", guard=lambda c, k, c0, k0: k == -1 and fresh(c, k, c0, k0))
    m.arc(request, status, (c, k, line))
    m.arc(last, status, (c0, k0, s0))
    m.arc(faulted, status, f, both=True)
    m.arc(servo, status, n)
    m.inhibitor(buffer, status)
    if in_motion is not None:      # motion done: the last segment over and every axis in position
        m.inhibitor(in_motion, status)
        m.arc(in_position, status, lambda f: True if not f else ms(), both=True)
    m.arc(status, servo, 0)
    m.arc(status, last, lambda c, f: (c, -1, "fault: " + f if f else "done"))
    m.arc(status, response, lambda c, f: (c, -1, "fault: " + f if f else "done"), delay=srv)

    def answers(name: str, guard, reply=None) -> cpn.Transition:
        t = m.transition(name, guard=lambda c, k, c0, k0, line: k == -2 and fresh(c, k, c0, k0) and guard(line))
        m.arc(request, t, (c, k, line))
        m.arc(last, t, (c0, k0, s0))
        if reply is None:
            m.arc(t, last, (c, k, "ok"))
            m.arc(t, response, (c, k, "ok"), delay=srv)
        else:
            m.arc(t, last, lambda c, k, f, a: (c, k, reply(f, a)))
            m.arc(t, response, lambda c, k, f, a: (c, k, reply(f, a)), delay=srv)
        return t

    cmd = answers("Online Command", lambda line: line not in system)
    m.arc(variables, cmd, vv)
    m.arc(cmd, variables, lambda line, vv: online(line, vv))
    m.arc(cmd, bad, lambda c, k, line: ms() if params.violation(line) is None else ms((c, k, line)))

    # #1$..: close the loops (not while faulted: the reset does that)
    enable = answers("Enable", lambda line: line == lines["power"], lambda f, a: "ok" if not f else "fault: " + f)
    m.arc(faulted, enable, f, both=True)
    m.arc(amps, enable, a)
    m.arc(enable, amps, lambda f, a: a or not f)

    # #1HM..: home every axis (needs closed loops and no fault)
    home = answers("Home", lambda line: line == lines["home"],
                   lambda f, a: "ok" if (a and not f) else why_not_ready(f, a))
    m.arc(faulted, home, f, both=True)
    m.arc(amps, home, a, both=True)
    m.arc(homed, home, h)
    m.arc(home, homed, lambda f, a, h: h or (a and not f))

    # &1A#1$..: abort, clear the fault, release the E-stop input, close the loops
    reset = answers("Reset", lambda line: line == lines["reset"])
    m.arc(faulted, reset, f)
    m.arc(amps, reset, a)
    m.arc(reset, faulted, "")
    m.arc(reset, amps, True)
    m.reset(estop, reset)

    # #1K..: kill every motor
    kill = answers("Kill", lambda line: line == lines["shutdown"])
    m.arc(amps, kill, a)
    m.arc(homed, kill, h)
    m.arc(kill, amps, False)
    m.arc(kill, homed, False)

    if not config.card_cycle:   # (with the card cycle: its PLC scan)
        plc = m.transition("Gripper PLC", guard=lambda vv, gr: vv[1] != gr)
        m.arc(variables, plc, vv, both=True)
        m.arc(gripper, plc, gr)
        m.arc(plc, gripper, lambda vv: vv[1])

        interlock = m.transition("E-Stop Interlock", guard=lambda f: f != "estop")
        m.arc(estop, interlock, None, both=True)
        m.arc(faulted, interlock, f)
        m.arc(interlock, faulted, "estop")
        if config.fault != "no_interlock":
            m.arc(amps, interlock, a)
            m.arc(homed, interlock, h)
            m.arc(interlock, amps, False)
            m.arc(interlock, homed, False)
            flush(interlock)
    return m
