"""The properties the controller must have, as CTL formula texts.

Plain strings in the grammar of ``docs/ctl.md`` (checked by
:func:`analysis.logic.ctl.check` in the tests, or ``cpn report ... --prop``); the
model package does not import ``analysis``.  :func:`properties` gives the
ones a configuration declares (``cpn.Net(properties=...)``, what ``cpn
report`` checks).

==============  ===========================================================
name            meaning
==============  ===========================================================
terminal        every dead marking is the designated terminal one (the HMI
                has finished its script)
can_finish      from every reachable marking the HMI can still finish
                (``AG EF``: finishing is a home property)
finishes        on every path the HMI finishes (``AF``)
safe            no unsafe segment ever reaches the PMAC buffer
buffer          the PMAC buffer never holds more than its size
can_ack         for every request ``(c, k)``: whenever it is pending, its
                own response can still reach the host (``AG (p -> EF q)``)
acknowledged    ... and it reaches the host on every path (``AF``)
can_answer      for every operator command ``c``: while it is in progress
                (issued, no result yet), its own result can still reach the HMI
answered        ... and it reaches the HMI on every path (``AF``)
stored_once     (``early_timeout`` only) no segment ``(c, k)`` is stored
                twice on the card
homed_motion    no segment reaches the card while its axes are not homed
mode_motion     no move starts in an operating mode that does not allow it
fault_stop      no segment is executed while the card is faulted (E-stop,
                following error): every fault ends in a safe stop
fault_latched   every fault of the card ends latched on the host (``AF``),
                so no move is taken until the operator resets it
params_checked  no parameter outside the card's own bounds ever reaches the
                card (every parameter used was validated)
shutdown        a finished run leaves the motors killed
agrees          (co-simulation only) the software PMAC card (``robot.pmac``)
                answers every request as the net's card does
==============  ===========================================================

The per-request and per-command properties quantify over a finite set of
values (ASK-CTL style, ``docs/ctl.md``): ``forall (c, k) in {...}: ...`` over
the request ids ``(c, k)`` the script can send (:func:`request_ids`) and
``forall c in {1, ..., n}: ...`` over the script's command numbers, so each
property is written once and a failure names the request or command whose
instance fails.  "Pending" is ``count("Communication'Pending 1", (c, k))``;
"its response" is any token ``(c, k, _)`` on ``Top'Host Response``; command
``c`` is "in progress" when the HMI is not idle and has logged the results of
the ``c - 1`` commands before it (``tokens("HMI'Log 1") = c - 1``), and "its
result" is ``HMI'Complete`` able to occur with ``c`` (it consumes the result
``(c, why)``, and nothing else does).

With bounded losses every run ends, the state space is acyclic and ``AF p``
means "every dead marking reached satisfies ``p``"; then all of them are
declared.  With unbounded losses (``max_losses=None``) a run may lose the
same message forever, so no ``AF`` property can hold without a fairness
assumption on ``Lose Request`` / ``Lose Response``; only the ``AG EF`` ones
are declared.

>>> from models.controller.config import VERIFY, LOSSY
>>> p = properties(VERIFY)
>>> p["buffer"]
'AG tokens("PMAC\\'Buffer 1") <= 2'
>>> sorted(p) == sorted(BOUNDED_NAMES + SYSTEM_NAMES)
True
>>> print(p["fault_stop"])
AG (count("PMAC'Faulted 1", "") = 0 -> not occurs("PMAC'Execute"))

>>> "finishes" in properties(LOSSY), "can_finish" in properties(LOSSY)
(False, True)
>>> print(p["answered"])
forall c in {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21}: AG (not marked("HMI'Idle 1") and tokens("HMI'Log 1") = c - 1 -> AF occurs("HMI'Complete", c=c))
>>> print(acknowledged_one(1, -2, "EF"))
AG (count("Communication'Pending 1", (1, -2)) >= 1 -> EF count("Top'Host Response 1", (1, -2, _)) >= 1)
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .config import Config
    from .context import RobotContext

__all__ = ["properties", "request_ids", "acknowledged_one", "answered_one", "stored_once_one",
           "ACKNOWLEDGED", "ANSWERED", "STORED_ONCE",
           "FINISHED", "UNSAFE", "BUFFER", "PENDING", "HOST_RESPONSE", "BOUNDED_NAMES", "AF_NAMES",
           "SYSTEM_NAMES", "SYSTEM_PROPERTIES", "FAULT_BREAKS"]

FINISHED = "HMI'Finished 1"
UNSAFE = "PMAC'Unsafe 1"
BUFFER = "PMAC'Buffer 1"
PENDING = "Communication'Pending 1"
HOST_RESPONSE = "Top'Host Response 1"
STORED = "PMAC'Stored 1"
FAULTED = "PMAC'Faulted 1"
LATCH = "System'Fault Latch 1"

#: The properties that need every run to end (fail with unbounded losses).
AF_NAMES = ("finishes", "acknowledged", "answered", "fault_latched")

#: The system-management and parameter-setting properties (every configuration declares them).
SYSTEM_PROPERTIES: dict[str, str] = {
    "homed_motion": 'AG not marked("PMAC\'Unhomed Motion 1")',
    "mode_motion": 'AG not marked("Interpolation\'Wrong Mode 1")',
    "fault_stop": f'AG (count("{FAULTED}", "") = 0 -> not occurs("PMAC\'Execute"))',
    "fault_latched": f'AG (count("{FAULTED}", "") = 0 -> AF count("{LATCH}", "") = 0)',
    "params_checked": 'AG not marked("PMAC\'Bad Parameter 1")',
    "shutdown": f'AG (marked("{FINISHED}") -> count("PMAC\'Amplifiers 1", False) = 1)',
}
SYSTEM_NAMES = tuple(SYSTEM_PROPERTIES)

#: The seeded fault that breaks each property (``--param fault=...``; some need a preset).
FAULT_BREAKS: dict[str, str] = {
    "terminal": "lost_ack", "can_finish": "lost_ack", "finishes": "lost_ack", "can_ack": "lost_ack",
    "acknowledged": "lost_ack", "can_answer": "lost_ack", "answered": "lost_ack",
    "safe": "no_safety", "buffer": "buffer_overflow", "stored_once": "naive_dedup",
    "homed_motion": "no_homing_check", "mode_motion": "no_mode_check", "fault_stop": "no_interlock",
    "fault_latched": "no_fault_latch", "params_checked": "no_param_check", "shutdown": "no_kill",
    "agrees": "no_rotary",
}
#: What a bounded-loss configuration declares (``stored_once`` is added with ``early_timeout``).
BOUNDED_NAMES = ("terminal", "can_finish", "finishes", "safe", "buffer", "can_ack", "acknowledged",
                 "can_answer", "answered")


#: The body of ``can_ack`` / ``acknowledged`` for one request ``(c, k)`` (``{op}``: ``EF`` or ``AF``).
ACKNOWLEDGED = f'AG (count("{PENDING}", (c, k)) >= 1 -> {{op}} count("{HOST_RESPONSE}", (c, k, _)) >= 1)'
#: The body of ``can_answer`` / ``answered`` for one command ``c``.
ANSWERED = 'AG (not marked("HMI\'Idle 1") and tokens("HMI\'Log 1") = c - 1 -> {op} occurs("HMI\'Complete", c=c))'
#: The body of ``stored_once`` for one segment ``(c, k)``.
STORED_ONCE = f'AG count("{STORED}", (c, k)) <= 1'


def _values(values: Any) -> str:
    return "{" + ", ".join(repr(v) for v in values) + "}"


def acknowledged_one(c: int, k: int, op: str = "AF") -> str:
    """One instance of ``acknowledged`` (``op="AF"``) or ``can_ack`` (``"EF"``): request ``(c, k)``."""
    return ACKNOWLEDGED.format(op=op).replace("(c, k", f"({c}, {k}")


def answered_one(c: int, op: str = "AF") -> str:
    """One instance of ``answered`` / ``can_answer``: command ``c`` in progress -> ``op`` its result."""
    return ANSWERED.format(op=op).replace("= c - 1", f"= {c - 1}").replace("c=c", f"c={c}")


def stored_once_one(c: int, k: int) -> str:
    """Segment ``(c, k)`` is never stored twice."""
    return STORED_ONCE.replace("(c, k)", f"({c}, {k})")


def request_ids(config: "Config", ctx: "RobotContext" | None = None) -> tuple[tuple[int, int], ...]:
    """Every request id ``(c, k)`` the host may send in ``config`` (an over-approximation).

    Follows the script over every pose the arm may be in, every teach file and
    every host setting (a move or parameter that faults, is refused or
    rejected leaves them unchanged), with the real IK and planner: a system,
    parameter or gripper command is ``(c, -2)``; a planned move with ``n``
    segments is ``(c, 0) .. (c, n-1)`` and ``(c, -1)``.

    >>> from models.controller.config import VERIFY
    >>> [r for r in request_ids(VERIFY) if r[0] in (1, 3, 4, 20, 21)]   # command 3 is refused, but may be sent
    [(1, -2), (3, -1), (3, 0), (3, 1), (3, 2), (3, 3), (4, -2), (20, -2), (21, -2)]
    """
    from . import settings
    from .context import RobotContext
    from .kinematics import jog_target, targets

    ctx = ctx or RobotContext(config)
    ids: set[tuple[int, int]] = set()
    states = {(tuple(float(v) for v in config.home_q), (), settings.default(ctx))}   # (pose, file, setup)
    for c, (kind, arg) in enumerate(config.script, start=1):
        nxt: set = set()
        for q, f, s in states:
            nxt.add((q, f, s))
            if kind in ("power", "home", "reset", "shutdown", "grip"):
                ids.add((c, -2))
                continue
            if kind in ("param", "set"):
                ids.add((c, -2))
                nxt.add((q, f, settings.apply(s, kind, arg)))
                continue
            if kind == "teach":
                nxt.add((q, f + (q,), s))
                continue
            if kind == "load":
                files = ctx.teach_files()
                name = config.teach_files[arg[0]] if arg and 0 <= arg[0] < len(config.teach_files) else ""
                loaded = files.read(name) if name else None
                if loaded is not None:
                    nxt.add((q, loaded, s))
                continue
            ps = settings.planning(s)
            if kind in ("line", "arc", "joint", "polyline"):
                t = targets(ctx, kind, arg, q, ps)
                goal = None if t is None else (kind, q, arg, t if kind == "joint" else (), ps)
            elif kind == "jog":
                goal = ("jog", q, arg, (jog_target(q, arg),), ps)
            elif kind == "replay":
                goal = ("replay", q, arg, f, ps) if f else None
            else:   # mode
                goal = None
            segs = None if goal is None else ctx.plan(*goal)
            if segs is None:
                continue
            ids |= {(c, k) for k in range(len(segs))} | {(c, -1)}
            if segs:
                nxt.add((segs[-1][0], f, s))
        states = nxt
    return tuple(sorted(ids))


def properties(config: "Config | int | None" = None, ctx: "RobotContext" | None = None) -> dict[str, str]:
    """The named CTL properties ``config`` declares (default: :data:`~.config.VERIFY`).

    An int is taken as the buffer size of the verification configuration.
    """
    from .config import VERIFY

    if config is None:
        config = VERIFY
    elif isinstance(config, int):
        config = VERIFY.replace(buffer_size=config)
    ids = request_ids(config, ctx)
    cmds = tuple(range(1, len(config.script) + 1))
    reqs = _values(ids)

    props = {
        "terminal": f'AG (dead -> marked("{FINISHED}"))',
        "can_finish": f'AG EF marked("{FINISHED}")',
        "finishes": f'AF marked("{FINISHED}")',
        "safe": f'AG not marked("{UNSAFE}")',
        "buffer": f'AG tokens("{BUFFER}") <= {config.buffer_size}',
        "can_ack": f"forall (c, k) in {reqs}: " + ACKNOWLEDGED.format(op="EF"),
        "acknowledged": f"forall (c, k) in {reqs}: " + ACKNOWLEDGED.format(op="AF"),
        "can_answer": f"forall c in {_values(cmds)}: " + ANSWERED.format(op="EF"),
        "answered": f"forall c in {_values(cmds)}: " + ANSWERED.format(op="AF"),
    }
    props.update(SYSTEM_PROPERTIES)
    if not any(kind == "shutdown" for kind, _ in config.script):
        del props["shutdown"]
    if config.max_losses is None:
        for name in AF_NAMES:
            del props[name]
    if config.cosim:
        props["agrees"] = 'AG not marked("Communication\'Disagree 1")'
    if config.early_timeout:
        props["stored_once"] = f"forall (c, k) in {_values(k for k in ids if k[1] >= 0)}: " + STORED_ONCE
    return props
