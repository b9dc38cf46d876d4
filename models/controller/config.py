"""Configuration of the controller model: one frozen :class:`Config`.

Two presets:

* :data:`VERIFY` -- the *verification configuration*: untimed, a SCARA arm
  (``robot.arms.scara()``, the cheapest IK), a script of twenty operator
  commands (:data:`VERIFY_SCRIPT`: start-up, homing, modes, recovery,
  parameters, moves, shutdown), coarse interpolation (``step_mm=60``: a
  taught move is a few segments), a PMAC rotary buffer of 2 segments, at most
  one lost message and one fault: an emergency-stop press during command 6 or
  16 (``estop_window``) *or* a following error (``shared_faults``: one
  ``Fault Budget`` token).  Its state space is small enough for the default
  test suite.  It is **acyclic**: every run
  ends, so ``AF p`` only says "every dead marking satisfies ``p``".
* :data:`LOSSY` -- the verification configuration with ``max_losses=None``:
  the link may lose any number of messages (no budget) and the host
  retransmits on timeout.  Its state space has **cycles** (lose,
  retransmit, lose, ...), so the meaningful liveness properties are the
  home-style ``AG EF`` ones; ``AF`` fails without a fairness assumption.
* :data:`EARLY` -- ``early_timeout=True`` on a shorter script
  (:data:`EARLY_SCRIPT`): the host's timer may fire while the request or its
  response is merely late (at most ``retransmits`` times), so late duplicates
  reach the card and the host; no real loss, no E-stop, no following error.
* :data:`TIMED` -- the *timed configuration*: the paper's interpolation
  (8 mm / 35 ms Cartesian, 8 ms joint space), link latency and PMAC servo
  period, a longer buffer; no faults.  For simulation, not for full
  exploration.

Time unit of the timed net: **integer microseconds** (35 ms = 35_000).

Operator commands are ``(kind, arg)`` with ``arg`` a tuple of ints:

=========  ==================  ===========================================
kind       arg                 meaning
=========  ==================  ===========================================
power      ``()``              start-up: close the servo loops (``#1$..``)
home       ``()``              home every axis (``#1HM..``)
mode       ``(m,)``            operating mode ``MODES[m]`` (auto, teach, ...)
reset      ``()``              fault recovery: clear the latch and the card
shutdown   ``()``              kill the motors (``#1K..``), power off
param      ``(speed %,)``      speed override (PMAC ``%`` online command)
set        ``(p, values..)``   parameter ``PARAMETERS[p]`` (validated first)
line       ``(point,)``        straight line to taught point ``point``
arc        ``(via, end)``      arc from the current pose through ``via``
polyline   ``(p1, p2, ...)``   straight lines through the points (look-ahead)
joint      ``(point,)``        joint-space move to taught point
jog        ``(axis, deg)``     jog joint ``axis`` (0-based) by ``deg``
teach      ``()``              record the current pose in the teach file
replay     ``()``              replay the teach file (joint space)
load       ``(i,)``            load the teach file ``teach_files[i]``
grip       ``(0|1,)``          open / close the gripper (PMAC PLC, ``M1``)
=========  ==================  ===========================================

Which kinds each mode allows is :data:`MODE_ALLOWS` (system commands,
``param``, ``set`` and ``grip`` are allowed in every mode once powered).

>>> VERIFY.buffer_size, TIMED.step_mm, TIMED.cart_period_us
(2, 8.0, 35000)
>>> VERIFY.replace(buffer_size=3).buffer_size
3
>>> LOSSY.max_losses is None, EARLY.early_timeout
(True, True)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from cpn.errors import CPNError

__all__ = [
    "ConfigError","Config", "POINTS", "HOME_Q", "VERIFY_SCRIPT", "EARLY_SCRIPT", "TIMED_SCRIPT", "VERIFY", "LOSSY", "EARLY", "TIMED", "FAULTS",
           "KINDS", "PRESETS", "CARD", "COSIM", "HP6", "LOOKAHEAD", "SYSTEM_KINDS", "MOTION_KINDS", "MODES", "MODE_ALLOWS", "PARAMETERS", "allowed"]


class ConfigError(CPNError, ValueError):
    """A controller configuration (:class:`Config`, a preset, a module list) that is not one the model has."""


#: Command kinds understood by the HMI.
KINDS = ("param", "line", "arc", "joint", "jog", "teach", "replay", "grip",
         "power", "home", "mode", "reset", "shutdown", "set", "polyline", "load")

#: System-management commands (handled by the System module itself).
SYSTEM_KINDS = ("power", "home", "mode", "reset", "shutdown")

#: Commands that move the arm (need power, homing, no latched fault and the right mode).
MOTION_KINDS = ("line", "arc", "joint", "jog", "replay", "polyline")

#: Operating modes; ``mode (m,)`` selects ``MODES[m]``.  ``none`` after power-up.
MODES = ("none", "auto", "teach", "jog", "replay")
AUTO, TEACH, JOG, REPLAY = 1, 2, 3, 4

#: The command kinds each mode allows besides the ones every mode allows
#: (:data:`SYSTEM_KINDS`, ``param``, ``set``, ``grip``).
MODE_ALLOWS: dict[str, tuple[str, ...]] = {
    "none": (),
    "auto": ("line", "arc", "joint", "polyline"),
    "teach": ("jog", "teach"),
    "jog": ("jog",),
    "replay": ("replay",),
}

#: Parameters of ``set (p, values...)``: ``PARAMETERS[p]``.
#: ``vmax`` / ``amax`` (deg/s, deg/s^2; mm for prismatic joints): the joint-space
#: planner's limits (card: Ixx16 / Ixx17); ``limit (j, lo, hi)``: soft limits of
#: joint ``j`` (Ixx13 / Ixx14); ``tool (z,)``: tool length along the tool z axis,
#: mm (P101); ``frame (x, y, z)``: user coordinate system offset, mm (P111..113).
PARAMETERS = ("override", "vmax", "amax", "limit", "tool", "frame")
VMAX, AMAX, LIMIT, TOOL, FRAME = 1, 2, 3, 4, 5

#: Seeded faults (``None`` is the correct design).
FAULTS = (None, "lost_ack", "no_safety", "buffer_overflow", "naive_dedup",
          "no_homing_check", "no_mode_check", "no_interlock", "no_fault_latch", "no_param_check",
          "no_kill", "no_rotary")

#: Taught Cartesian points for the SCARA, ``(x, y, z)`` in mm, tool pointing
#: down (roll = pi).  Index 3 is out of reach (r = 700 > 600), index 4 is
#: reachable but below the table (``z < z_min``): a workspace violation.
POINTS: tuple[tuple[float, float, float], ...] = (
    (450.0, 150.0, 300.0),   # 0: A
    (350.0, 300.0, 250.0),   # 1: B
    (250.0, 400.0, 300.0),   # 2: C
    (700.0, 0.0, 300.0),     # 3: out of reach
    (450.0, 150.0, 190.0),   # 4: below the table
)

#: Home pose of the SCARA (deg, deg, mm, deg): the start of every run.
HOME_Q: tuple[float, ...] = (-15.77, 75.83, 87.0, 60.07)

#: The operator's commands of the verification configuration.
VERIFY_SCRIPT: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("power", ()),           # 1  start-up: close the servo loops
    ("mode", (AUTO,)),       # 2  automatic mode
    ("line", (1,)),          # 3  refused: not homed
    ("home", ()),            # 4  home every axis
    ("param", (80,)),        # 5  speed override 80 %
    ("line", (1,)),          # 6  A -> B, straight line (may end in a following error or an E-stop)
    ("reset", ()),           # 7  fault recovery (nothing to do without a fault)
    ("home", ()),            # 8  home again (needed after an E-stop)
    ("set", (VMAX, 60)),     # 9  joint speed limit 60 deg/s: valid, used by the replay
    ("set", (AMAX, 5000)),   # 10 5000 deg/s^2: beyond the hardware, rejected by Safety
    ("line", (3,)),          # 11 out of reach -> kinematics rejects
    ("line", (4,)),          # 12 below the table -> workspace violation
    ("mode", (TEACH,)),      # 13 teach mode
    ("line", (0,)),          # 14 refused: teach mode does not allow a line
    ("teach", ()),           # 15 record B
    ("jog", (0, 60)),        # 16 joint 1 by +60 deg: from B (4.63) beyond +-50 -> unsafe;
                             #    from HOME (-15.77, after a fault on command 6) 44.23: safe
    ("mode", (REPLAY,)),     # 17 replay mode
    ("load", (1,)),          # 18 a corrupt teach file: "teach file error", the taught one is kept
    ("replay", ()),          # 19 back to B (joint space, the file read back with robot.teach.load)
    ("grip", (1,)),          # 20 close the gripper
    ("shutdown", ()),        # 21 kill the motors, power off
)

#: The operator's commands of the premature-timeout configuration (:data:`EARLY`):
#: the verification script without the refusals, resets and parameter limits.
EARLY_SCRIPT: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("power", ()), ("home", ()), ("mode", (AUTO,)), ("param", (80,)), ("line", (1,)),
    ("mode", (TEACH,)), ("teach", ()), ("jog", (0, 60)), ("mode", (REPLAY,)), ("replay", ()),
    ("shutdown", ()),
)

#: The operator's commands of the timed configuration: a working cycle.
TIMED_SCRIPT: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("power", ()),
    ("home", ()),
    ("mode", (AUTO,)),
    ("param", (100,)),
    ("arc", (1, 2)),         # A -> B -> C along the arc through the three points
    ("teach", ()),           # record C
    ("line", (0,)),          # C -> A, straight line
    ("joint", (1,)),         # A -> B in joint space
    ("grip", (1,)),
    ("mode", (REPLAY,)),
    ("replay", ()),          # back to C
    ("shutdown", ()),
)


def allowed(mode: str, kind: str) -> bool:
    """Whether operating mode ``mode`` allows a command of ``kind`` (powered and homed).

    >>> allowed("auto", "line"), allowed("auto", "jog"), allowed("teach", "grip")
    (True, False, True)
    """
    if kind in MOTION_KINDS or kind == "teach":
        return kind in MODE_ALLOWS.get(mode, ())
    return True


@dataclass(frozen=True)
class Config:
    """All settings of the controller model (frozen; use :meth:`replace`).

    Lengths in mm, angles in degrees, times in microseconds.
    """

    script: tuple[tuple[str, tuple[int, ...]], ...] = VERIFY_SCRIPT
    arm: str = "scara"               #: "scara" (robot.arms.scara) or "hp6" (robot.arms.hp6)
    points: tuple[tuple[float, float, float], ...] = POINTS
    attitudes: tuple[tuple[float, float, float], ...] = ()   #: RPY of each point (default: tool down)
    teach_files: tuple[str, ...] = ("cycle.json", "broken.json", "other_arm.json", "beyond_limits.json")
    home_q: tuple[float, ...] = HOME_Q
    step_mm: float = 60.0            #: Cartesian segment length (paper: 8 mm)
    joint_segments: int = 2          #: segments of a joint-space move (0: every 8 ms sample)
    buffer_size: int = 2             #: PMAC rotary buffer, segments
    max_losses: int | None = 1       #: messages the link may lose (None: any number, no budget)
    early_timeout: bool = False      #: the host's timer may fire while a reply is merely late
    retransmits: int = 1             #: premature timeouts allowed in a run (early_timeout)
    estop: bool = True               #: the operator may press the emergency stop once
    estop_window: tuple[int, ...] | None = None  #: commands during which it may be pressed (None: any time)
    estop_at_us: int | None = None   #: timed: the button can be pressed from this model time on
                                     #: (its token's timestamp), so the press comes mid-run
    shared_faults: bool = False      #: one fault per run: the E-stop press and the following error
                                     #: share one budget token (fusion set ``Fault Budget``)
    following_error: bool = True     #: the PMAC may raise one following-error fault
    z_min: float = 200.0             #: workspace: table height
    fault: str | None = None         #: seeded design fault, one of FAULTS
    cosim: bool = False              #: the link also drives a software PMAC card (robot.pmac) and compares
    card_cycle: bool = False         #: timed: the card's servo / motion-program / PLC interrupts
    i10: float = 3713707.0           #: PMAC I10, servo interrupt time (1/8388608 ms): 442.71 us
    plants: tuple[tuple[float, ...], ...] = ()   #: per axis (max_accel, time_constant, resolution, bias)
    gains: tuple[tuple[str, float], ...] = ()    #: overrides of cardcycle.GAINS, e.g. (("kp", 40.0),)
    timed: bool = False
    cart_period_us: int = 35_000     #: Cartesian interpolation period
    joint_period_us: int = 8_000     #: joint-space interpolation period
    latency_us: int = 2_000          #: one-way host <-> PMAC link latency
    jitter_us: int = 0               #: mean of the exponential extra link delay (timing.py)
    host_us: int = 0                 #: host processing delay before a send, uniform on [0, host_us]
    servo_phase: bool = False        #: the card replies at its next servo interrupt (uniform phase)
    servo_period_us: int = 442       #: PMAC servo period (reply to a request)
    timeout_us: int = 20_000         #: host retransmission timeout (timed net)
    vmax_deg: float = 90.0           #: joint speed limit for joint-space moves (deg/s, mm/s)
    amax_deg: float = 400.0          #: joint acceleration limit
    lookahead: bool = False          #: Cartesian moves timed by robot.lookahead (ramps, corner speeds)
    cart_amax_mm: float = 2000.0     #: Cartesian acceleration limit of the look-ahead, mm/s^2
    corner_mm: float = 0.5           #: allowed corner deviation of the look-ahead, mm
    blend: bool = False              #: joint moves through several points blended (no stops)
    blend_deg: float = 2.0           #: allowed corner deviation of a joint-space blend, deg / mm
    vmax_hw_deg: float = 180.0       #: hardware joint speed limit (what ``set vmax`` may not exceed)
    amax_hw_deg: float = 1000.0      #: hardware joint acceleration limit (``set amax``)
    tool_max_mm: float = 150.0       #: longest tool ``set tool`` accepts
    frame_max_mm: float = 100.0      #: largest user-frame offset ``set frame`` accepts

    def __post_init__(self) -> None:
        if self.fault not in FAULTS:
            raise ConfigError(f"Config(fault={self.fault!r}): expected one of {FAULTS}")
        if not isinstance(self.buffer_size, int) or self.buffer_size < 1:
            raise ConfigError(f"Config(buffer_size={self.buffer_size!r}): expected an int >= 1")
        if self.max_losses is not None and (not isinstance(self.max_losses, int) or self.max_losses < 0):
            raise ConfigError(f"Config(max_losses={self.max_losses!r}): expected None or an int >= 0")
        if not isinstance(self.retransmits, int) or self.retransmits < 0:
            raise ConfigError(f"Config(retransmits={self.retransmits!r}): expected an int >= 0")
        for kind, arg in self.script:
            if kind not in KINDS:
                raise ConfigError(f"Config(script): unknown command kind {kind!r}; expected one of {KINDS}")
            if not isinstance(arg, tuple):
                raise ConfigError(f"Config(script): argument of {kind!r} must be a tuple, got {arg!r}")
        if self.arm not in ("scara", "hp6"):
            raise ConfigError(f"Config(arm={self.arm!r}): expected 'scara' or 'hp6'")
        if self.estop_at_us is not None and (not self.timed or self.shared_faults or self.estop_at_us < 0):
            raise ConfigError(f"Config(estop_at_us={self.estop_at_us!r}): expected a time >= 0 in a timed net "
                             "without shared_faults")
        if self.card_cycle and not self.timed:
            raise ConfigError("Config(card_cycle=True) needs timed=True: the card's interrupts are timed")
        if self.step_mm <= 0:
            raise ConfigError(f"Config(step_mm={self.step_mm!r}): expected > 0")

    def replace(self, **changes: object) -> "Config":
        """A copy with ``changes`` (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)


#: The verification configuration (untimed, finite, faults off): one fault in a
#: run (an E-stop press during command 6 or 16, or a following error).
VERIFY = Config(shared_faults=True, estop_window=(6, 16))

#: Unbounded losses with retransmission: a state space with cycles.
LOSSY = VERIFY.replace(max_losses=None)

#: Premature timeouts: one retransmission while the reply is merely late (no
#: real loss, no E-stop or following error, a shorter script: to keep it small).
EARLY = VERIFY.replace(early_timeout=True, estop=False, following_error=False, max_losses=0,
                       script=EARLY_SCRIPT)

#: The presets by name (``net(preset=...)``, ``--param preset=lossy``).
PRESETS = {"verify": VERIFY, "lossy": LOSSY, "early": EARLY}

#: The timed configuration (the paper's periods; no seeded faults, no E-stop).
TIMED = Config(
    script=TIMED_SCRIPT, step_mm=8.0, joint_segments=0, buffer_size=8, max_losses=0,
    estop=False, following_error=False, timed=True, jitter_us=500, host_us=1000, servo_phase=True,
)

#: The card's own cycle (timed): servo interrupts every I10, motion program, PLC scan, with
#: the PID and plant of ``robot.pmac.servo`` (:mod:`.cardcycle`).  A short script: one line.
CARD = TIMED.replace(card_cycle=True, script=(
    ("power", ()), ("home", ()), ("mode", (AUTO,)), ("param", (100,)), ("line", (1,)), ("grip", (1,)),
    ("shutdown", ())))

#: Co-simulation: the verification script against the software PMAC card (:mod:`.cosim`);
#: no losses (the software card has no duplicate detection), no E-stop or following error
#: (abstractions the software card does not produce).
COSIM = VERIFY.replace(cosim=True, max_losses=0, estop=False, following_error=False)

#: The HP6 configuration's points: the paper's A, B, C, a point out of reach and one below the table.
HP6_POINTS: tuple[tuple[float, float, float], ...] = (
    (788.59, 0.152, 788.25), (853.25, 105.25, 860.25), (766.58, 188.58, 788.58),
    (2000.0, 0.0, 500.0), (788.59, 0.152, 100.0))
#: The tool attitudes (roll, pitch, yaw) at :data:`HP6_POINTS`, those of ``robot.experiment``.
HP6_ATTITUDES: tuple[tuple[float, float, float], ...] = (
    (math.pi, 0.0, 0.0), (math.pi, 0.0, 0.15), (math.pi, 0.0, 0.30), (math.pi, 0.0, 0.0), (math.pi, 0.0, 0.0))
#: The six-axis Motoman HP6 (``robot.arms.hp6``): :data:`HP6_POINTS` with the attitudes of
#: ``robot.experiment``, the mastering pose as home; the verification script with the jog on
#: the B axis (beyond its 45 deg limit from every pose the arm can be in).
HP6 = VERIFY.replace(
    arm="hp6", points=HP6_POINTS, attitudes=HP6_ATTITUDES, home_q=(0.0, -90.0, 0.0, 0.0, -90.0, 0.0),
    script=tuple(("jog", (4, 150)) if kind == "jog" else (kind, arg) for kind, arg in VERIFY_SCRIPT))

#: Look-ahead and blends (timed): the polyline A -> B -> C and back to A with the velocity
#: look-ahead over its 8 mm segments, and a blended joint-space replay through two points.
LOOKAHEAD = TIMED.replace(lookahead=True, blend=True, script=(
    ("power", ()), ("home", ()), ("mode", (AUTO,)), ("param", (100,)), ("line", (0,)), ("mode", (TEACH,)),
    ("teach", ()), ("mode", (AUTO,)), ("polyline", (1, 2)), ("mode", (TEACH,)), ("teach", ()),
    ("mode", (AUTO,)), ("line", (1,)), ("mode", (REPLAY,)), ("replay", ()), ("shutdown", ())))

PRESETS["timed"] = TIMED
PRESETS["lookahead"] = LOOKAHEAD
PRESETS["hp6"] = HP6
PRESETS["cosim"] = COSIM
PRESETS["card"] = CARD
