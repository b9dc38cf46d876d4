"""Teach and replay: taught joint positions and operations, saved as JSON.

A *teach program* is what an operator records with the teach pendant: a
sequence of joint positions to move through, with gripper operations, speed
changes and dwells in between.  :class:`TeachProgram` is an immutable value;
every recording method returns a new program.  :func:`save` and
:func:`load` store it in a versioned JSON file, and :func:`replay` turns it
into a joint trajectory through the LSPB planner of
:mod:`robot.trajectory`.

File format (version 1)
-----------------------
A UTF-8 JSON object::

    {
      "format": "robot-teach",          # required, exactly this string
      "version": 1,                     # required, integer; only 1 is known
      "joints": 6,                      # required, number of joints n >= 1
      "name": "pick and place",         # optional string
      "arm": "hp6",                     # optional string, for the reader only
      "steps": [                        # required list, run in order
        {"op": "move", "q": [0.0, -1.57, 0.0, 0.0, -1.57, 0.0]},
        {"op": "gripper", "action": "close"},
        {"op": "speed", "fraction": 0.5},
        {"op": "dwell", "seconds": 0.25}
      ]
    }

Steps:

``move``
    ``q``: list of ``joints`` finite numbers, the joint position in the arm's
    units (radians for revolute joints, mm for prismatic ones).  Replay goes
    there point to point (LSPB) and stops.
``gripper``
    ``action``: ``"open"`` or ``"close"``.
``speed``
    ``fraction``: number in (0, 1], the share of the planner's speed limits
    used by the following moves (1 at the start).
``dwell``
    ``seconds``: number >= 0, stand still that long.

Unknown keys are ignored, so later versions can add optional fields; a file
with another ``version`` is refused.  Errors name the file, the step (as
``steps[i]``), the field, the value found and what was expected.

Examples
--------
>>> prog = (TeachProgram(joints=2, name="demo")
...         .move([0.0, 0.0]).gripper("close").speed(0.5).move([0.5, -0.25]).dwell(0.1))
>>> len(prog.steps), prog.positions.tolist()
(5, [[0.0, 0.0], [0.5, -0.25]])
>>> TeachProgram.from_dict(prog.to_dict()) == prog
True
"""

# Long by design: the teach/replay file format (reading, writing, validating, replaying) in one place, as its users read it.

from __future__ import annotations

import json
import math
import os
import stat
from dataclasses import dataclass, field, replace as _dc_replace
from pathlib import Path
from collections.abc import Mapping
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robot.errors import TeachFileError
from robot._files import write_atomic
from robot.trajectory import JOINT_PERIOD, JointTrajectory, concatenate, hold, lspb, move_time

__all__ = [
    "TEACH_FORMAT",
    "TEACH_VERSION",
    "Move",
    "Gripper",
    "Speed",
    "Dwell",
    "Step",
    "TeachProgram",
    "TeachEvent",
    "Replay",
    "save",
    "load",
    "validate",
    "replay",
]

#: the ``format`` field every teach file carries
TEACH_FORMAT = "robot-teach"
#: the version of the teach file format: the one version written and read
TEACH_VERSION = 1


class _Arm(Protocol):
    n: int
    qlim: Any


def _number(value: Any, where: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TeachFileError(f"{where}: {what} = {_short(value)} ({type(value).__name__}), expected a number")
    try:
        x = float(value)
    except OverflowError:  # an integer beyond a double's range
        x = math.inf
    if not math.isfinite(x):
        raise TeachFileError(f"{where}: {what} = {_short(value)}, expected a finite number")
    return x


def _short(value: Any) -> str:
    """``repr(value)`` cut to 60 characters (a 400-digit number is named, not printed whole)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**50:
        return f"an integer of {len(str(abs(value))) if abs(value) < 10**4000 else 'over 4000'} digits"
    r = repr(value)
    return r if len(r) <= 60 else r[:50] + f"...({len(r)} characters)"


@dataclass(frozen=True)
class Move:
    """Go to joint position ``q`` (a tuple of floats)."""

    q: tuple[float, ...]

    def __post_init__(self) -> None:
        try:
            q = tuple(np.asarray(self.q, dtype=float).reshape(-1).tolist())
        except (TypeError, ValueError) as e:
            raise TeachFileError(f"move q = {self.q!r}, expected a sequence of numbers") from e
        if not q or not all(math.isfinite(x) for x in q):
            raise TeachFileError(f"move q = {list(q)}, expected a non-empty list of finite numbers")
        object.__setattr__(self, "q", q)


@dataclass(frozen=True)
class Gripper:
    """Open or close the gripper."""

    action: Literal["open", "close"]

    def __post_init__(self) -> None:
        if self.action not in ("open", "close"):
            raise TeachFileError(f"gripper action = {self.action!r}, expected 'open' or 'close'")


@dataclass(frozen=True)
class Speed:
    """Run the following moves at ``fraction`` (0 < f <= 1) of the speed limits."""

    fraction: float

    def __post_init__(self) -> None:
        f = _number(self.fraction, "speed", "fraction")
        if not 0.0 < f <= 1.0:
            raise TeachFileError(f"speed fraction = {f}, expected 0 < fraction <= 1")
        object.__setattr__(self, "fraction", f)


@dataclass(frozen=True)
class Dwell:
    """Stand still for ``seconds`` (>= 0)."""

    seconds: float

    def __post_init__(self) -> None:
        s = _number(self.seconds, "dwell", "seconds")
        if s < 0:
            raise TeachFileError(f"dwell seconds = {s}, expected >= 0")
        object.__setattr__(self, "seconds", s)


#: one step of a teach program: a move, a gripper action, a speed change or a dwell
Step = Move | Gripper | Speed | Dwell
_STEP_TYPES = (Move, Gripper, Speed, Dwell)


@dataclass(frozen=True)
class TeachProgram:
    """An immutable taught program: ``joints`` and a tuple of steps.

    Parameters
    ----------
    joints : int
        Number of joints of every ``Move``.
    steps : tuple of Move, Gripper, Speed, Dwell
        The program, in order.
    name, arm : str
        Free text: a title and the arm it was taught on.

    Examples
    --------
    >>> p = TeachProgram(joints=1).move([0.0])
    >>> p.move([1.0, 2.0])
    Traceback (most recent call last):
    ...
    robot.errors.TeachFileError: steps[1] (move): 2 joint values, expected 1
    """

    joints: int
    steps: tuple[Step, ...] = ()
    name: str = ""
    arm: str = ""

    def __post_init__(self) -> None:
        if isinstance(self.joints, bool) or not isinstance(self.joints, (int, np.integer)) or self.joints < 1:
            raise TeachFileError(f"joints = {self.joints!r}, expected an integer >= 1")
        object.__setattr__(self, "joints", int(self.joints))
        steps = tuple(self.steps)
        for i, step in enumerate(steps):
            if not isinstance(step, _STEP_TYPES):
                raise TeachFileError(
                    f"steps[{i}] = {step!r} ({type(step).__name__}), expected Move, Gripper, Speed or Dwell"
                )
            if isinstance(step, Move) and len(step.q) != self.joints:
                raise TeachFileError(
                    f"steps[{i}] (move): {len(step.q)} joint values, expected {self.joints}"
                )
        object.__setattr__(self, "steps", steps)
        for attr in ("name", "arm"):
            if not isinstance(getattr(self, attr), str):
                raise TeachFileError(f"{attr} = {getattr(self, attr)!r}, expected a string")

    # -- recording (functional updates) -------------------------------------
    def append(self, step: Step) -> "TeachProgram":
        """Return a new program with ``step`` added at the end."""
        return _dc_replace(self, steps=self.steps + (step,))

    def move(self, q: ArrayLike) -> "TeachProgram":
        """Record a move to joint position ``q``."""
        return self.append(Move(tuple(np.asarray(q, dtype=float).reshape(-1).tolist())))

    def gripper(self, action: Literal["open", "close"]) -> "TeachProgram":
        """Record a gripper ``"open"`` or ``"close"``."""
        return self.append(Gripper(action))

    def speed(self, fraction: float) -> "TeachProgram":
        """Record a speed change (fraction of the limits, 0 < f <= 1)."""
        return self.append(Speed(fraction))

    def dwell(self, seconds: float) -> "TeachProgram":
        """Record a dwell of ``seconds``."""
        return self.append(Dwell(seconds))

    def replace(self, **changes: Any) -> "TeachProgram":
        """Return a copy with some fields changed (like ``attrs.evolve``)."""
        return _dc_replace(self, **changes)

    @property
    def positions(self) -> NDArray[np.float64]:
        """The taught joint positions, shape (m, joints)."""
        qs = [s.q for s in self.steps if isinstance(s, Move)]
        return np.array(qs, dtype=float).reshape(len(qs), self.joints)

    # -- serialisation ------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The JSON object of the file format (see the module docstring)."""
        steps: list[dict[str, Any]] = []
        for s in self.steps:
            if isinstance(s, Move):
                steps.append({"op": "move", "q": list(s.q)})
            elif isinstance(s, Gripper):
                steps.append({"op": "gripper", "action": s.action})
            elif isinstance(s, Speed):
                steps.append({"op": "speed", "fraction": s.fraction})
            else:
                steps.append({"op": "dwell", "seconds": s.seconds})
        out: dict[str, Any] = {"format": TEACH_FORMAT, "version": TEACH_VERSION, "joints": self.joints}
        if self.name:
            out["name"] = self.name
        if self.arm:
            out["arm"] = self.arm
        out["steps"] = steps
        return out

    @classmethod
    def from_dict(cls, data: Any, source: str = "teach data") -> "TeachProgram":
        """Build a program from the JSON object, checking every field."""
        if not isinstance(data, Mapping):
            raise TeachFileError(f"{source}: top level is {type(data).__name__}, expected a JSON object")
        fmt = data.get("format")
        if fmt != TEACH_FORMAT:
            raise TeachFileError(f"{source}: format = {fmt!r}, expected {TEACH_FORMAT!r}")
        if "version" not in data:
            raise TeachFileError(f"{source}: missing field 'version' (expected {TEACH_VERSION})")
        version = data["version"]
        if isinstance(version, bool) or not isinstance(version, int) or version != TEACH_VERSION:
            raise TeachFileError(
                f"{source}: version = {version!r} is not supported, expected {TEACH_VERSION}"
            )
        for key in ("joints", "steps"):
            if key not in data:
                raise TeachFileError(f"{source}: missing field {key!r}")
        joints = data["joints"]
        if isinstance(joints, bool) or not isinstance(joints, int) or joints < 1:
            raise TeachFileError(f"{source}: joints = {joints!r}, expected an integer >= 1")
        raw_steps = data["steps"]
        if not isinstance(raw_steps, list):
            raise TeachFileError(f"{source}: steps is {type(raw_steps).__name__}, expected a list")
        steps = [_step_from_dict(raw, f"{source}: steps[{i}]", joints) for i, raw in enumerate(raw_steps)]
        name, arm = data.get("name", ""), data.get("arm", "")
        for key, value in (("name", name), ("arm", arm)):
            if not isinstance(value, str):
                raise TeachFileError(f"{source}: {key} = {value!r}, expected a string")
        return cls(joints=joints, steps=tuple(steps), name=name, arm=arm)


def _field(raw: Mapping[str, Any], key: str, where: str) -> Any:
    if key not in raw:
        raise TeachFileError(f"{where} ({raw.get('op')}): missing field {key!r}")
    return raw[key]


def _step_from_dict(raw: Any, where: str, joints: int) -> Step:
    if not isinstance(raw, Mapping):
        raise TeachFileError(f"{where}: {raw!r} ({type(raw).__name__}), expected a JSON object")
    op = raw.get("op")
    try:
        if op == "move":
            q = _field(raw, "q", where)
            if not isinstance(q, list):
                raise TeachFileError(f"{where} (move): q = {q!r}, expected a list of {joints} numbers")
            values = tuple(_number(x, f"{where} (move)", f"q[{j}]") for j, x in enumerate(q))
            if len(values) != joints:
                raise TeachFileError(f"{where} (move): {len(values)} joint values, expected {joints}")
            return Move(values)
        if op == "gripper":
            return Gripper(_field(raw, "action", where))
        if op == "speed":
            return Speed(_field(raw, "fraction", where))
        if op == "dwell":
            return Dwell(_field(raw, "seconds", where))
    except TeachFileError as e:
        msg = str(e)
        raise TeachFileError(msg if msg.startswith(where) else f"{where}: {msg}") from None
    raise TeachFileError(f"{where}: op = {op!r}, expected 'move', 'gripper', 'speed' or 'dwell'")


def validate(program: TeachProgram, arm: _Arm | None = None, source: str = "program") -> TeachProgram:
    """Check ``program`` against ``arm`` (joint count and joint ranges).

    Returns the program unchanged; raises :class:`TeachFileError` naming the
    step, the joint and the value of the first problem.

    Examples
    --------
    >>> class Arm:
    ...     n = 2
    ...     qlim = [[-1.0, 1.0], [-1.0, 1.0]]
    >>> validate(TeachProgram(joints=2).move([0.0, 1.5]), Arm())
    Traceback (most recent call last):
    ...
    robot.errors.TeachFileError: program: steps[0] (move): joint q[1] = 1.5 is outside the arm's range [-1, 1]
    """
    if not isinstance(program, TeachProgram):
        raise TeachFileError(f"{source}: {type(program).__name__} given, expected a TeachProgram")
    if arm is None:
        return program
    n = int(arm.n)
    if program.joints != n:
        raise TeachFileError(f"{source}: {program.joints} joints, but the arm has {n}")
    qlim = np.asarray(arm.qlim, dtype=float)
    if qlim.shape != (n, 2):
        raise TeachFileError(f"{source}: the arm's qlim has shape {qlim.shape}, expected ({n}, 2)")
    for i, step in enumerate(program.steps):
        if isinstance(step, Move):
            for j, x in enumerate(step.q):
                lo, hi = qlim[j]
                if not lo - 1e-9 <= x <= hi + 1e-9:
                    raise TeachFileError(
                        f"{source}: steps[{i}] (move): joint q[{j}] = {x:.6g} is outside "
                        f"the arm's range [{lo:.6g}, {hi:.6g}]"
                    )
    return program


def save(program: TeachProgram, path: str | os.PathLike[str], arm: _Arm | None = None) -> Path:
    """Write ``program`` to ``path`` atomically; returns the path.

    The program is validated first (against ``arm`` when given), then
    written to a temporary file in the same directory, flushed to disk and
    moved over ``path`` with :func:`os.replace`.  A good file at ``path`` is
    therefore never replaced by a bad or half-written one.

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> p = save(TeachProgram(joints=1).move([0.25]), os.path.join(d, "t.json"))
    >>> load(p).positions.tolist()
    [[0.25]]
    """
    target = Path(path)
    validate(program, arm, source=str(target))
    text = json.dumps(program.to_dict(), indent=2, allow_nan=False) + "\n"
    write_atomic(target, text)  # keeps the file's mode and a symlink; no temp file left on SIGTERM
    return target


def load(path: str | os.PathLike[str], arm: _Arm | None = None) -> TeachProgram:
    """Read and validate a teach file (and check it against ``arm``).

    Raises :class:`TeachFileError` for an unreadable file, corrupt JSON, a
    wrong format or version, a missing field, a joint-count mismatch or a
    joint value outside the arm's range.

    Examples
    --------
    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "bad.json")
    >>> _ = open(p, "w").write('{"format": "robot-teach", "version": 2}')
    >>> load(p)                                      # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    robot.errors.TeachFileError: ...bad.json: version = 2 is not supported, expected 1
    """
    source = str(path)
    text = _read_text(path, source)
    try:
        data = json.loads(text, parse_int=_json_int, parse_constant=_json_constant)
    except json.JSONDecodeError as e:
        raise TeachFileError(
            f"{source}: not valid JSON at line {e.lineno} column {e.colno}: {e.msg}"
        ) from e
    except RecursionError:
        raise TeachFileError(f"{source}: the JSON is nested too deeply for a teach file") from None
    program = TeachProgram.from_dict(data, source=source)
    return validate(program, arm, source=source)


#: the largest teach file read (a program of 100 000 six-joint moves is about 10 MB)
MAX_TEACH_BYTES = 64 * 1024 * 1024


def _read_text(path: str | os.PathLike[str], source: str) -> str:
    """The text of a regular file of at most :data:`MAX_TEACH_BYTES`; a device
    (``/dev/zero``), a pipe or a folder -- also behind a symlink -- is refused, not read."""
    try:
        with open(path, "rb", buffering=0) as fh:
            st = os.fstat(fh.fileno())
            if not stat.S_ISREG(st.st_mode):
                raise TeachFileError(f"{source}: not a regular file (a device, pipe or folder); expected a teach file")
            data = fh.read(MAX_TEACH_BYTES + 1)
    except TeachFileError:
        raise
    except OSError as e:
        raise TeachFileError(f"{source}: cannot read teach file ({e.strerror or e})") from e
    if len(data) > MAX_TEACH_BYTES:
        raise TeachFileError(f"{source}: larger than {MAX_TEACH_BYTES} bytes; expected a teach file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise TeachFileError(f"{source}: cannot read teach file ({e})") from e


def _json_int(digits: str) -> Any:
    """JSON integers: exact when they fit a teach file's needs, else a float (inf beyond range),
    which the field checks name -- never Python's int-digit limit or an ``OverflowError``."""
    return int(digits) if len(digits) <= 30 else float(digits)


def _json_constant(name: str) -> float:
    return float(name)  # NaN, Infinity: refused by the field checks with the field's name


@dataclass(frozen=True)
class TeachEvent:
    """A step of the program placed in time during :func:`replay`.

    ``time`` is when the step starts (for a move: when the arm arrives),
    ``step`` its index in the program, ``op`` its kind and ``value`` its
    argument (the target ``q`` for a move).
    """

    time: float
    step: int
    op: str
    value: Any


@dataclass(frozen=True)
class Replay:
    """The result of :func:`replay`: the trajectory and the timed events."""

    trajectory: JointTrajectory
    events: tuple[TeachEvent, ...] = field(default_factory=tuple)

    def gripper_events(self) -> tuple[TeachEvent, ...]:
        """Only the gripper operations."""
        return tuple(e for e in self.events if e.op == "gripper")


def replay(
    program: TeachProgram,
    arm: _Arm | None,
    *,
    vmax: ArrayLike,
    amax: ArrayLike,
    period: float = JOINT_PERIOD,
    method: Literal["paper", "sync"] = "paper",
    q_start: ArrayLike | None = None,
    gripper_time: float = 0.0,
    max_samples: int = 1_000_000,
) -> Replay:
    """Plan the joint trajectory of a taught program.

    Every ``move`` is a point-to-point :func:`robot.trajectory.lspb` move
    (stop at each taught point) with the current speed fraction applied to
    ``vmax``; ``dwell`` holds the position; ``gripper`` becomes an event at
    the current time followed by a hold of ``gripper_time`` seconds.

    Parameters
    ----------
    program : TeachProgram
        The program; it is validated against ``arm`` when an arm is given.
    arm : SerialArm or None
        Anything with ``n`` and ``qlim``.
    vmax, amax : float or array_like, shape (n,)
        Joint speed and acceleration limits of the planner.
    period : float
        Joint interpolation period (8 ms).
    method : {"paper", "sync"}
        How :func:`~robot.trajectory.lspb` combines the axis limits.
    q_start : array_like, optional
        Where the arm stands; by default at the first taught position.
    gripper_time : float
        Seconds to wait after each gripper operation (finite, >= 0).
    max_samples : int
        The most samples of the whole trajectory (2.2 hours at 8 ms).  A
        program that would need more -- a dwell of 10**9 s, a speed fraction
        of 1e-300 -- raises :class:`TeachFileError` naming the step, before
        anything is allocated.

    Examples
    --------
    >>> prog = TeachProgram(joints=1).move([0.0]).gripper("close").move([1.0]).gripper("open")
    >>> r = replay(prog, None, vmax=1.0, amax=4.0)
    >>> [(e.op, round(e.time, 3)) for e in r.gripper_events()]
    [('gripper', 0.0), ('gripper', 1.256)]
    >>> r.trajectory.q[-1].tolist()
    [1.0]
    """
    validate(program, arm)
    n = program.joints
    positions = program.positions
    if q_start is not None:
        q = np.asarray(q_start, dtype=float).reshape(-1)
        if q.shape != (n,):
            raise TeachFileError(f"q_start has {q.shape[0]} values, expected {n}")
    elif len(positions):
        q = positions[0]
    else:
        raise TeachFileError("program has no move step and no q_start was given")
    if isinstance(gripper_time, bool) or not isinstance(gripper_time, (int, float)) or not 0 <= gripper_time < math.inf:
        raise TeachFileError(f"gripper_time = {gripper_time!r}, expected a finite number >= 0")
    if isinstance(period, bool) or not isinstance(period, (int, float)) or not 0 < period < math.inf:
        raise TeachFileError(f"period = {period!r}, expected a finite number > 0 s")
    if isinstance(max_samples, bool) or not isinstance(max_samples, int) or max_samples < 1:
        raise TeachFileError(f"max_samples = {max_samples!r}, expected an integer >= 1")
    vmax_arr = np.broadcast_to(np.asarray(vmax, dtype=float), (n,))
    parts: list[JointTrajectory] = [hold(q, 0.0, period)]
    events: list[TeachEvent] = []
    fraction = 1.0
    now = 0.0

    samples = 1

    def budget(i: int, seconds: float, what: str) -> int:
        """The samples a part of *seconds* needs, refused before it is allocated if the
        whole replay would then exceed *max_samples*."""
        need = math.ceil(seconds / period - 1e-9) if 0 < seconds < math.inf else (0 if seconds == 0 else math.inf)
        if samples + need > max_samples:
            raise TeachFileError(
                f"steps[{i}] ({what}): the replay would last {now + seconds:.6g} s, "
                f"{samples + need} samples at period {period:g} s, more than max_samples={max_samples}"
            )
        return need

    def add(part: JointTrajectory) -> None:
        nonlocal now, q, samples
        parts.append(part)
        now += part.duration
        samples += len(part) - 1
        q = part.q[-1]

    for i, step in enumerate(program.steps):
        if isinstance(step, Move):
            v = vmax_arr * fraction
            budget(i, move_time(q, step.q, v, amax, method=method), "move")
            add(lspb(q, step.q, v, amax, period=period, method=method))
            events.append(TeachEvent(now, i, "move", step.q))
        elif isinstance(step, Gripper):
            events.append(TeachEvent(now, i, "gripper", step.action))
            if gripper_time > 0:
                budget(i, gripper_time, "gripper")
                add(hold(q, gripper_time, period))
        elif isinstance(step, Speed):
            fraction = step.fraction
            events.append(TeachEvent(now, i, "speed", step.fraction))
        else:
            events.append(TeachEvent(now, i, "dwell", step.seconds))
            budget(i, step.seconds, "dwell")
            add(hold(q, step.seconds, period))
    return Replay(concatenate(parts), tuple(events))
