"""The PMAC card's own cycle as a timed subnet: motion program, servo/PID loop, PLC scan.

Used inside the PMAC module when ``config.card_cycle`` is set (timed nets
only, :data:`~.config.CARD`): instead of ``Execute`` taking a segment's
``TM`` time in one step, the card runs its interrupts.

* **Servo interrupt** every servo period, taken from **I10** (``I10 =
  3713707`` is 442.71 us; :func:`servo_period_us`).  ``Servo Clock`` holds the
  tick number ``n``; the tick is due at ``round(n * I10 period)`` us, so the
  period is kept exactly in the long run on the integer-microsecond clock.
  Each tick the motion program's commanded position of every axis is
  interpolated along the running segment (``Moving``) and every axis runs
  its closed loop with the code of :mod:`robot.pmac.servo`: the plant
  (:class:`~robot.pmac.servo.Plant`: amplifier, motor, encoder) advances one
  period under the previous output, then :class:`~robot.pmac.servo.PID`
  computes the new DAC output from the following error, as
  ``robot.pmac.motor.Motor.update`` does (gains Ixx30..Ixx35, Ixx69 of the
  card's defaults, :mod:`robot.pmac.variables`; 1000 counts per degree or
  mm).  A following error beyond Ixx11 trips the card (``Trip``).
* **Motion program**: when no segment runs, the next buffered segment
  (``k == n``, as ``Execute``) starts; it takes ``TM * 100 / %`` of program
  time from the end of the previous one (``Program Time``), so segments
  follow each other without gaps while the buffer has them; an empty buffer
  holds the axes (an underrun).
* **PLC scan** every ``I8 + 1`` servo periods (the card's real-time
  interrupt, I8 = 2): copies ``M1`` to the gripper output and checks the limit
  switches (an axis beyond the hardware ranges, :data:`.pmac.CARD_LIMITS`,
  trips the card).  The E-stop interlock is part of the scan too: a scan
  that finds the E-stop input set (``E-Stop Scan``, which takes the scan's
  place, with priority) kills the motors, flushes the buffer, stops the
  running segment, drops ``Home Complete`` and faults the card (``estop``),
  so the card reacts within ``I8 + 1`` servo periods of the press (seeded
  fault ``no_interlock``: the scan only sets the fault).
* ``Trip`` (following error, limit switch) kills the motors, flushes the
  buffer and faults the card, as the untimed ``Following Error`` does.

A servo tick is one step of the simulation, so a run is long (a 35 ms
segment is 79 ticks): the configuration is for simulation and the
experiments (:mod:`.experiments`), not for state spaces.

Ports (sockets in the PMAC module)
----------------------------------
============  ======  =========  =========================================
port          colour  direction  meaning
============  ======  =========  =========================================
Buffer        REQ     I/O        the rotary buffer
Free Slots    UNIT    I/O        its free slots (flow control)
Servo         INT     I/O        the number of the next segment of the move
Amplifiers    BOOL    I/O        loops closed
Faulted       STRING  I/O        ``""`` or the fault
Variables     VARS    I/O        ``(override %, M1, tool)``
Gripper       INT     I/O        the gripper output
In Motion     MOVING  I/O        the running segment (``??`` waits for it)
In Position   BOOL    I/O        every axis within the in-position band
                                 (Ixx28) and at rest: ``??`` waits for it
E-Stop        UNIT    I/O        the E-stop input (read by the PLC scan)
Home Complete BOOL    I/O        the axes are homed (an E-stop drops it)
============  ======  =========  =========================================

>>> round(servo_period_us(3713707.0), 2)
442.71
>>> [tick_time(n, 442.71) for n in (1, 2, 3)]
[443, 885, 1328]
>>> ax = axis_state(10.0)
>>> ax2, trip = servo_axis(ax, 10_000.0, 442.71e-6, True, PLANT, GAINS)
>>> round(ax2[3]), trip                      # commanded position, counts; no trip
(10000, False)
"""

from __future__ import annotations


import cpn
from cpn import colours, ms, var
from robot.pmac.servo import PID, Plant
from robot.pmac.variables import MOTOR_ITEMS

from .card_data import CARD_ARMS
from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module", "servo_period_us", "tick_time", "axis_state", "servo_axis", "PLANT", "GAINS",
           "COUNTS", "I8"]

#: Encoder counts per degree (revolute) or mm (prismatic).
COUNTS = 1000.0
#: The real-time interrupt: the PLC scans every I8 + 1 servo periods.
I8 = 2
#: The default plant of every axis (:class:`robot.pmac.servo.Plant` parameters).
PLANT: dict[str, float] = {"max_accel": 1.0e7, "time_constant": 0.05, "resolution": 1.0 / 32.0}
#: The card's default gains: Ixx30 Kp, Ixx31 Kd, Ixx32 Kvff, Ixx33 Ki, Ixx35 Kaff, Ixx69 limit,
#: Ixx34 integration mode, Ixx11 fatal following error (counts).
GAINS: dict[str, float] = {
    "kp": MOTOR_ITEMS[30][0], "kd": MOTOR_ITEMS[31][0], "kvff": MOTOR_ITEMS[32][0],
    "ki": MOTOR_ITEMS[33][0], "kaff": MOTOR_ITEMS[35][0], "limit": MOTOR_ITEMS[69][0],
    "imode": MOTOR_ITEMS[34][0], "fatal": MOTOR_ITEMS[11][0] / 16.0,
}

_I10_UNITS_PER_MS = 8388608.0


def servo_period_us(i10: float) -> float:
    """The servo period in microseconds for the card's I10."""
    return i10 / _I10_UNITS_PER_MS * 1000.0


def tick_time(n: int, period_us: float) -> int:
    """When servo tick ``n`` is due, integer microseconds."""
    return int(round(n * period_us))


def axis_state(q: float) -> tuple[float, ...]:
    """An axis at rest at joint value ``q`` (deg / mm): ``(position, velocity, encoder, cmd, v_cmd,
    integral, output)``, counts, counts/s."""
    c = float(q) * COUNTS
    return (c, 0.0, c, c, 0.0, 0.0, 0.0)


def servo_axis(ax: tuple[float, ...], cmd: float | None, dt: float, closed: bool,
               plant: dict, gains: dict) -> tuple[tuple[float, ...], bool]:
    """One servo interrupt of one axis (``robot.pmac.motor.Motor.update``); ``(new state, fatal FE)``.

    ``cmd`` is the commanded position in counts (``None``: hold the last one).
    """
    pos, vel, enc0, cmd0, vcmd0, integ, out = ax
    p = Plant(max_accel=plant["max_accel"], time_constant=plant["time_constant"],
              resolution=plant["resolution"], bias=plant.get("bias", 0.0), position=pos, velocity=vel)
    p.step(out, dt)
    enc = p.encoder
    v_act = (enc - enc0) / dt
    if not closed:
        return (p.position, p.velocity, enc, enc, 0.0, 0.0, 0.0), False
    c = cmd0 if cmd is None else cmd
    v = (c - cmd0) / dt
    a = (v - vcmd0) / dt
    pid = PID()
    pid.integral = integ
    ferr = c - enc
    u = pid.output(ferr, v_act / 1000.0, v / 1000.0, a / 1.0e6, kp=gains["kp"], kd=gains["kd"],
                   kvff=gains["kvff"], ki=gains["ki"], kaff=gains["kaff"], limit=gains["limit"],
                   integrate=gains["imode"] == 0.0 or abs(v) <= 1e-9)
    fatal = gains["fatal"] > 0 and abs(ferr) > gains["fatal"]
    return (p.position, p.velocity, enc, c, v, pid.integral, u), fatal


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The card-cycle subnet (timed)."""
    # Long by design: a net's description: one place, transition or arc per line.
    CARD_LIMITS = CARD_ARMS[config.arm][0]

    cs = colour_sets(True)
    m = cpn.Module("Card Cycle")
    buffer = m.place("Buffer", cs.REQ, port="io")
    free = m.place("Free Slots", cs.UNIT, port="io")
    servo = m.place("Servo", cs.INT, port="io")
    amps = m.place("Amplifiers", cs.BOOL, port="io")
    faulted = m.place("Faulted", cs.STRING, port="io")
    variables = m.place("Variables", cs.VARS, port="io")
    gripper = m.place("Gripper", cs.INT, port="io")
    moving = m.place("In Motion", cs.MOVING, port="io")
    inpos = m.place("In Position", cs.BOOL, port="io")
    estop = m.place("E-Stop", cs.UNIT, port="io")
    homed = m.place("Home Complete", cs.BOOL, port="io")
    clock = m.place("Servo Clock", cs.INT, init=[1])
    plc_clock = m.place("PLC Clock", cs.INT, init=[1])
    axes = m.place("Axes", cs.QLIST, init=[tuple(axis_state(q) for q in config.home_q)])
    program = m.place("Program Time", cs.INT, init=[0])
    trip = m.place("Trip", cs.STRING)
    n, k, c, line = var("n", cs.INT), var("k", colours.INT), var("c", cs.CID), var("line", colours.STRING)
    ax, a, mv = var("ax", cs.QLIST), var("a", cs.BOOL), var("mv", cs.MOVING)
    vv, gr, tp, f = var("vv", cs.VARS), var("gr", colours.INT), var("tp", colours.INT), var("f", colours.STRING)
    ax2, why, ip = var("ax2", cs.QLIST), var("why", colours.STRING), var("ip", cs.BOOL)
    m.declare(ax2, why)

    period = servo_period_us(config.i10)
    dt = period / 1e6
    plants = tuple(dict(zip(("max_accel", "time_constant", "resolution", "bias"), p)) for p in config.plants) \
        or (PLANT,) * len(config.home_q)
    gains = {**GAINS, **dict(config.gains)}

    def step(ax: tuple, targets: tuple | None, closed: bool) -> tuple[tuple, str]:
        out, cause = [], ""
        for j, x in enumerate(ax):
            new, fatal = servo_axis(x, None if targets is None else targets[j], dt, closed, plants[j], gains)
            out.append(new)
            if fatal and not cause:
                cause = "following error"
        return tuple(out), cause

    def interpolate(mv: tuple, now: int) -> tuple[tuple[float, ...], bool]:
        """Commanded positions (counts) of the running segment at ``now``; whether it is over."""
        _c, _k, line, q0, t0, T = mv
        q1 = ctx.parse_line(line)
        s = 1.0 if T <= 0 else min(1.0, max(0.0, (now - t0) / T))
        return tuple((a0 + s * (b * COUNTS - a0)) for a0, b in zip(q0, q1)), s >= 1.0

    next_tick = lambda n: tick_time(n + 1, period) - tick_time(n, period)  # noqa: E731
    band = MOTOR_ITEMS[28][0] / 16.0          # Ixx28, counts

    def in_position(ax: tuple) -> bool:
        return all(abs(x[3] - x[2]) <= band and abs(x[1]) < 100 * band for x in ax)

    def cycle(mv, ax, a, now):
        targets, over = interpolate(mv, now)
        new, cause = step(ax, targets, a)
        return {"ax2": new, "why": cause}

    run = m.transition("Servo Cycle", code=cycle, outputs=("ax2", "why"))
    m.arc(clock, run, n)
    m.arc(moving, run, mv)
    m.arc(axes, run, ax)
    m.arc(amps, run, a, both=True)
    m.arc(run, clock, lambda n: n + 1, delay=lambda n: next_tick(n))
    m.arc(run, axes, ax2)
    m.arc(run, moving, lambda mv, now: ms() if interpolate(mv, now)[1] else ms(mv))
    m.arc(run, program, lambda mv, tp, now: mv[4] + mv[5] if interpolate(mv, now)[1] else tp)
    m.arc(program, run, tp)
    m.arc(run, trip, lambda why: ms(why) if why else ms())
    m.arc(inpos, run, ip)
    m.arc(run, inpos, lambda ax2: in_position(ax2))

    # with the loops open and every axis at rest nothing changes: the interrupts are not
    # simulated (the clock token waits; it fires at once when the loops close again)
    hold = m.transition("Servo Hold", guard=lambda ax, a: a or any(abs(x[1]) > 1e-6 for x in ax),
                        code=lambda ax, a: dict(zip(("ax2", "why"), step(ax, None, a))),
                        outputs=("ax2", "why"))
    m.arc(clock, hold, n)
    m.arc(axes, hold, ax)
    m.arc(amps, hold, a, both=True)
    m.inhibitor(moving, hold)
    m.arc(hold, clock, lambda n: n + 1, delay=lambda n: next_tick(n))
    m.arc(hold, axes, ax2)
    m.arc(hold, trip, lambda why: ms(why) if why else ms())
    m.arc(inpos, hold, ip)
    m.arc(hold, inpos, lambda ax2: in_position(ax2))

    start = m.transition("Motion Program", guard=lambda k, n: k == n)
    m.arc(buffer, start, (c, k, line))
    m.arc(servo, start, n)
    m.arc(amps, start, True, both=True)
    m.arc(variables, start, vv, both=True)
    m.arc(axes, start, ax, both=True)
    m.arc(program, start, tp)
    m.inhibitor(moving, start)
    m.arc(start, servo, lambda n: n + 1)
    m.arc(start, free, None)
    # program time: a segment starts where the previous one ended (no drift), unless the
    # buffer ran dry (an underrun): then now
    t_start = lambda tp, now: tp if 0 <= now - tp <= period + 1 else now  # noqa: E731
    m.arc(start, moving, lambda c, k, line, ax, vv, tp, now: (
        c, k, line, tuple(x[3] for x in ax), t_start(tp, now),
        int(round(ctx.move_time_us(line) * 100 / vv[0]))))
    m.arc(start, program, lambda tp, now: t_start(tp, now))

    def limit_switch(ax: tuple) -> str:
        for j, x in enumerate(ax[: len(CARD_LIMITS)]):
            lo, hi = CARD_LIMITS[j]
            if not lo * COUNTS - 1.0 <= x[2] <= hi * COUNTS + 1.0:
                return "limit switch"
        return ""

    plc = m.transition("PLC Scan", guard=lambda a, vv, gr: a or vv[1] != gr)   # idle with the loops open
    m.arc(amps, plc, a, both=True)
    m.arc(plc_clock, plc, n)
    m.arc(variables, plc, vv, both=True)
    m.arc(gripper, plc, gr)
    m.arc(axes, plc, ax, both=True)
    m.arc(plc, gripper, lambda vv: vv[1])
    m.arc(plc, plc_clock, lambda n: n + I8 + 1,
          delay=lambda n: tick_time(n + I8 + 1, period) - tick_time(n, period))
    m.arc(plc, trip, lambda ax: ms(limit_switch(ax)) if limit_switch(ax) else ms())

    # the E-stop input, read by the same scan: at a scan that finds it set (and the card not yet
    # faulted by it) this transition takes the scan's place
    scan_clock = lambda n: n + I8 + 1  # noqa: E731
    estop_scan = m.transition("E-Stop Scan", guard=lambda f: f != "estop", priority=cpn.P_HIGH)
    m.arc(estop, estop_scan, None, both=True)
    m.arc(plc_clock, estop_scan, n)
    m.arc(estop_scan, plc_clock, scan_clock, delay=lambda n: tick_time(n + I8 + 1, period) - tick_time(n, period))
    m.arc(faulted, estop_scan, f)
    m.arc(estop_scan, faulted, "estop")
    if config.fault != "no_interlock":
        h = var("h", cs.BOOL)
        m.arc(amps, estop_scan, a)
        m.arc(homed, estop_scan, h)
        m.arc(estop_scan, amps, False)
        m.arc(estop_scan, homed, False)
        m.reset(buffer, estop_scan)
        m.reset(free, estop_scan)
        m.reset(moving, estop_scan)
        m.arc(estop_scan, free, ms(*[()] * config.buffer_size))

    tripped = m.transition("Trip Card", priority=cpn.P_HIGH)
    m.arc(trip, tripped, why)
    m.arc(faulted, tripped, f)
    m.arc(amps, tripped, a)
    m.arc(tripped, faulted, lambda f, why: f or why)
    m.arc(tripped, amps, False)
    m.reset(buffer, tripped)
    m.reset(free, tripped)
    m.reset(moving, tripped)
    m.arc(tripped, free, ms(*[()] * config.buffer_size))
    return m
