"""System management: start-up, homing, operating modes, fault latch and recovery, shutdown.

Every operator command passes through ``Dispatch``: the system commands
(``power``, ``home``, ``mode``, ``reset``, ``shutdown``) are handled here, the
others go on to the modules (``Dispatched``) only when the controller is in a
state that allows them (:func:`admit`):

* **start-up** ``power``: the host closes the servo loops on the card
  (``#1$#2$#3$#4$``); until the card confirms, only system commands are taken;
* **homing** ``home``: every axis is homed (``#1HM..``); a move (line, arc,
  joint, jog, replay) or a teach is refused until ``Homed``;
* **modes** ``mode (m,)``: ``auto`` allows line, arc and joint moves,
  ``teach`` jog and teach, ``jog`` jog, ``replay`` replay
  (:data:`~.config.MODE_ALLOWS`); the mode is on the ``Mode`` port, where the
  interpolator's observer checks every move it starts;
* **fault latch**: an E-stop press (``Press E-Stop``, at most once,
  ``config.estop``) latches at once, drops ``Homed`` (the amplifiers lose
  power) and signals the card's PLC over the ``E-Stop`` wire; a fault the card
  reports for a move (``Fault``: following error, E-stop) is latched by
  ``Latch Fault`` and turned into the command's result.  While latched no move
  is taken (``refused: fault latched``);
* **recovery** ``reset``: with a latched fault the host sends the card's
  reset (``&1A#1$..``: abort, clear the fault, close the loops) and clears the
  latch once the card confirms; after an E-stop the axes must be homed again;
* **shutdown** ``shutdown``: the motors are killed (``#1K..``), the mode and
  ``Homed`` are cleared and the phase is ``off``.

Seeded faults: ``no_homing_check`` (moves admitted before homing),
``no_mode_check`` (moves admitted in any mode), ``no_fault_latch`` (a fault
the card reports is not latched), ``no_kill`` (``shutdown`` reports done
without killing the motors).

Ports
-----
==========  ======  =========  ============================================
port        colour  direction  meaning
==========  ======  =========  ============================================
Command     CMD     In         the operator's commands (from the HMI)
Dispatched  CMD     Out        the commands admitted for the other modules
Result      RESULT  Out        results of system commands and refusals
Request     REQ     Out        ``(cid, -2, "#1HM#2HM..")``: system online commands
Response    RESP    In         the card's replies
Fault       RESP    In         a fault the card reported for a move
Mode        MODE    I/O        the operating mode
E-Stop      UNIT    Out        the E-stop wire to the card's PLC input
==========  ======  =========  ============================================

Internal places: ``Phase`` (``"off"`` / ``"on"``), ``Homed`` (BOOL), ``Fault
Latch`` (``""`` or the latched cause), ``E-Stop Button``, ``Waiting`` (the
system command waiting for the card).

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]  # doctest: +NORMALIZE_WHITESPACE
['Dispatch', 'Refuse', 'Power On', 'Home', 'Set Mode', 'Reset', 'Nothing To Reset', 'Shut Down',
 'Refuse System', 'Confirm', 'Press E-Stop', 'Latch Fault']
>>> admit(VERIFY, "line", "on", False, "", "auto")
'not homed'
>>> admit(VERIFY, "jog", "on", True, "", "auto")
'mode auto does not allow jog'
>>> admit(VERIFY.replace(fault="no_mode_check"), "jog", "on", True, "", "auto") is None
True
>>> system_lines(4)["home"]
'#1HM#2HM#3HM#4HM'
"""

from __future__ import annotations


import cpn
from cpn import colours, var
from cpn.multiset import TimedMultiSet

from .colours import colour_sets
from .config import MODES, MOTION_KINDS, SYSTEM_KINDS, Config, allowed
from .context import RobotContext

__all__ = ["module", "admit", "system_refusal", "system_lines", "after_confirm"]


def system_lines(n: int) -> dict[str, str]:
    """The PMAC online commands of the system commands, for ``n`` motors."""
    motors = range(1, n + 1)
    return {
        "power": "".join(f"#{m}$" for m in motors),
        "home": "".join(f"#{m}HM" for m in motors),
        "reset": "&1A" + "".join(f"#{m}$" for m in motors),
        "shutdown": "".join(f"#{m}K" for m in motors),
    }


def admit(config: Config, kind: str, phase: str, homed: bool, latch: str, mode: str) -> str | None:
    """Why a (non-system) command of ``kind`` is refused now, or ``None`` if it is admitted."""
    if phase != "on":
        return "power off"
    moves = kind in MOTION_KINDS or kind == "teach"
    if not moves:
        return None
    if latch:
        return "fault latched"
    if not homed and config.fault != "no_homing_check":
        return "not homed"
    if not allowed(mode, kind) and config.fault != "no_mode_check":
        return f"mode {mode} does not allow {kind}"
    return None


def system_refusal(kind: str, phase: str, latch: str) -> str | None:
    """Why a system command is refused now (``None``: handled by its own transition)."""
    if kind == "power" and phase == "on":
        return "already powered"
    if kind in ("home", "mode", "reset") and phase != "on":
        return "power off"
    if kind == "home" and latch:
        return "fault latched: reset first"
    return None


def after_confirm(config: Config, kd: str, st: str, phase: str, homed: bool, latch: str,
                  mode: str) -> tuple[str, bool, str, str]:
    """``(phase, homed, latch, mode)`` after the card answered system command ``kd`` with ``st``."""
    if st != "ok":
        return phase, homed, latch, mode
    if kd == "power":
        return "on", homed, latch, mode
    if kd == "home":
        return phase, homed or not latch, latch, mode     # a homing across an E-stop does not count
    if kd == "reset":
        return phase, homed, "", mode
    if kd == "shutdown":
        return "off", False, latch, "none"
    return phase, homed, latch, mode


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The system-management module."""
    # Long by design: a net's description: one place, transition or arc per line.
    cs = colour_sets(config.timed)
    m = cpn.Module("System")
    command = m.place("Command", cs.CMD, port="in")
    dispatched = m.place("Dispatched", cs.CMD, port="out")
    result = m.place("Result", cs.RESULT, port="out")
    request = m.place("Request", cs.REQ, port="out")
    response = m.place("Response", cs.RESP, port="in")
    fault = m.place("Fault", cs.RESP, port="in")
    mode = m.place("Mode", cs.MODE, port="io")
    wire = m.place("E-Stop", cs.UNIT, port="out")
    phase = m.place("Phase", cs.STRING, init=["off"])
    homed = m.place("Homed", cs.BOOL, init=[False])
    latch = m.place("Fault Latch", cs.STRING, init=[""])
    if config.shared_faults:   # one fault in a run: shared with PMAC'FE Budget
        button = m.place("Fault Budget", cs.UNIT, init=[()] if (config.estop or config.following_error) else [],
                         fusion="Fault Budget")
    else:
        at = config.estop_at_us          # timed: the token's timestamp, when the press may come
        button = m.place("E-Stop Button", cs.UNIT, init=(TimedMultiSet([((), at)]) if at is not None else [()])
                         if config.estop else [])
    waiting = m.place("Waiting", colours.product("WAIT", cs.CID, cs.KIND, timed=config.timed))
    current = m.place("Current", cs.CID, init=[0])
    c, kd, a, c1 = var("c", cs.CID), var("kd", cs.KIND), var("a", cs.ARG), var("c1", cs.CID)
    ph, h, lt, md = var("ph", cs.STRING), var("h", cs.BOOL), var("lt", cs.STRING), var("md", cs.MODE)
    k, st = var("k", colours.INT), var("st", colours.STRING)
    lines = system_lines(ctx.arm.n)

    def take(t: cpn.Transition) -> None:
        """``t`` takes the operator's command ``c``: it becomes the ``Current`` one."""
        m.arc(command, t, (c, kd, a))
        m.arc(current, t, c1)
        m.arc(t, current, c)

    def read(t: cpn.Transition, *places_vars: tuple) -> None:
        for p, v in places_vars:
            m.arc(p, t, v, both=True)

    state = ((phase, ph), (homed, h), (latch, lt), (mode, md))

    dispatch = m.transition("Dispatch", guard=lambda kd, ph, h, lt, md: kd not in SYSTEM_KINDS
                            and admit(config, kd, ph, h, lt, md) is None)
    take(dispatch)
    read(dispatch, *state)
    m.arc(dispatch, dispatched, (c, kd, a))

    refuse = m.transition("Refuse", guard=lambda kd, ph, h, lt, md: kd not in SYSTEM_KINDS
                          and admit(config, kd, ph, h, lt, md) is not None)
    take(refuse)
    read(refuse, *state)
    m.arc(refuse, result, lambda c, kd, ph, h, lt, md: (c, "refused: " + admit(config, kd, ph, h, lt, md)))

    def sends(name: str, kind: str, guard) -> cpn.Transition:
        t = m.transition(name, guard=guard)
        take(t)
        read(t, (phase, ph), (latch, lt))
        m.arc(t, request, (c, -2, lines[kind]))
        m.arc(t, waiting, (c, kd))
        return t

    sends("Power On", "power", lambda kd, ph: kd == "power" and ph == "off")
    sends("Home", "home", lambda kd, ph, lt: kd == "home" and ph == "on" and not lt)

    set_mode = m.transition("Set Mode", guard=lambda kd, ph, a: kd == "mode" and ph == "on"
                            and 0 <= a[0] < len(MODES))
    take(set_mode)
    m.arc(phase, set_mode, ph, both=True)
    m.arc(mode, set_mode, md)
    m.arc(set_mode, mode, lambda a: MODES[a[0]])
    m.arc(set_mode, result, lambda c: (c, "done"))

    sends("Reset", "reset", lambda kd, ph, lt: kd == "reset" and ph == "on" and lt != "")
    nothing = m.transition("Nothing To Reset", guard=lambda kd, ph, lt: kd == "reset" and ph == "on" and lt == "")
    take(nothing)
    read(nothing, (phase, ph), (latch, lt))
    m.arc(nothing, result, lambda c: (c, "done: no fault"))

    if config.fault == "no_kill":      # reports done, leaves the motors powered
        down = m.transition("Shut Down", guard=lambda kd: kd == "shutdown")
        take(down)
        m.arc(phase, down, ph)
        m.arc(homed, down, h)
        m.arc(mode, down, md)
        m.arc(down, phase, "off")
        m.arc(down, homed, False)
        m.arc(down, mode, "none")
        m.arc(down, result, lambda c: (c, "done"))
    else:
        sends("Shut Down", "shutdown", lambda kd: kd == "shutdown")

    srefuse = m.transition("Refuse System", guard=lambda kd, ph, lt: kd in SYSTEM_KINDS
                           and system_refusal(kd, ph, lt) is not None)
    take(srefuse)
    read(srefuse, (phase, ph), (latch, lt))
    m.arc(srefuse, result, lambda c, kd, ph, lt: (c, "refused: " + system_refusal(kd, ph, lt)))

    confirm = m.transition("Confirm", guard=lambda k: k == -2)
    m.arc(response, confirm, (c, k, st))
    m.arc(waiting, confirm, (c, kd))
    for p, v in state:
        m.arc(p, confirm, v)
    after = lambda kd, st, ph, h, lt, md: after_confirm(config, kd, st, ph, h, lt, md)  # noqa: E731
    m.arc(confirm, phase, lambda kd, st, ph, h, lt, md: after(kd, st, ph, h, lt, md)[0])
    m.arc(confirm, homed, lambda kd, st, ph, h, lt, md: after(kd, st, ph, h, lt, md)[1])
    m.arc(confirm, latch, lambda kd, st, ph, h, lt, md: after(kd, st, ph, h, lt, md)[2])
    m.arc(confirm, mode, lambda kd, st, ph, h, lt, md: after(kd, st, ph, h, lt, md)[3])
    m.arc(confirm, result, lambda c, st: (c, "done" if st == "ok" else st))

    window = config.estop_window
    armed = config.estop
    press = m.transition("Press E-Stop", guard=lambda c1: armed and (window is None or c1 in window))
    m.arc(button, press, None)
    m.arc(current, press, c1, both=True)
    m.arc(latch, press, lt)
    m.arc(homed, press, h)
    m.arc(press, latch, lambda lt: lt or "estop")
    m.arc(press, homed, False)
    m.arc(press, wire, None)

    if window is not None and not config.shared_faults:   # the chance has passed: the unused press is dropped at once
        disarm = m.transition("Disarm E-Stop", guard=lambda c1: c1 > max(window), priority=cpn.P_HIGH)
        m.arc(button, disarm, None)
        m.arc(current, disarm, c1, both=True)

    keep = config.fault == "no_fault_latch"
    latch_fault = m.transition("Latch Fault")
    m.arc(fault, latch_fault, (c, k, st))
    m.arc(latch, latch_fault, lt)
    m.arc(latch_fault, latch, lambda lt, st: lt if (lt or keep) else st.replace("fault: ", "") or "fault")
    m.arc(latch_fault, result, lambda c, st: (c, st))
    return m
