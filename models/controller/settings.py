"""The host's parameter settings: the ``SETUP`` token, validation and the card's lines.

The host keeps its validated settings on ``Top'Params`` as one token

``(override, vmax, amax, tool, (fx, fy, fz), ((lo1, hi1), ..., (lon, hin)))``

-- the speed override in percent, the joint-space planner's speed and
acceleration limits (deg/s, deg/s^2; mm for a prismatic joint), the tool
length along the tool z axis (mm), the user coordinate system's offset (mm)
and the soft limits of every joint (token units).  The planner sees the
*planning settings* :func:`planning` ``(vmax, amax, tool, fx, fy, fz)``,
carried by every goal (they are part of the plan's cache key); the safety
check sees :func:`soft_limits` and the tool.

An operator ``param (v,)`` or ``set (p, values...)`` is first checked by
:func:`validate` (in the Safety module), against the hardware: the arm's
joint ranges and the configuration's ``vmax_hw_deg``, ``amax_hw_deg``,
``tool_max_mm``, ``frame_max_mm``.  Only then does :func:`apply` change the
token and :func:`card_line` give the PMAC online command that takes it to
the card (PMAC I- and P-variables, 1000 counts per degree or mm, so deg/s
equals counts/ms: ``I116=60``).

>>> from models.controller.config import VERIFY, VMAX, AMAX, LIMIT
>>> from models.controller.context import RobotContext
>>> ctx = RobotContext(VERIFY)
>>> s = default(ctx)
>>> s[:4], planning(s)
((100, 90.0, 400.0, 0.0), (90.0, 400.0, 0.0, 0.0, 0.0, 0.0))
>>> validate(ctx, s, "set", (VMAX, 60)) is None, validate(ctx, s, "set", (AMAX, 5000))
(True, 'invalid parameter: amax = 5000 deg/s^2 is outside (0, 1000]')
>>> validate(ctx, s, "set", (LIMIT, 0, -60, 45))
'invalid parameter: soft limits of joint 1 [-60, 45] are outside its range [-50, 50]'
>>> apply(s, "set", (VMAX, 60))[1], card_line(ctx, "set", (VMAX, 60))
(60.0, 'I116=60 I216=60 I316=60 I416=60')
>>> card_line(ctx, "set", (LIMIT, 0, -45, 45)), card_line(ctx, "param", (80,))
('I113=45000 I114=-45000', '%80')
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .config import AMAX, FRAME, LIMIT, PARAMETERS, TOOL, VMAX, ConfigError

if TYPE_CHECKING:
    from .context import RobotContext

__all__ = ["default", "planning", "soft_limits", "tool", "validate", "apply", "card_line", "COUNTS"]

#: Encoder counts per degree (revolute) or mm (prismatic) on the card.
COUNTS = 1000

Setup = tuple


def default(ctx: "RobotContext") -> Setup:
    """The settings at power-up: 100 %, the configuration's limits, no tool, no frame, hardware ranges."""
    c = ctx.config
    return (100, float(c.vmax_deg), float(c.amax_deg), 0.0, (0.0, 0.0, 0.0), ctx.hardware_limits())


def planning(s: Setup) -> tuple[float, ...]:
    """The planning settings ``(vmax, amax, tool, fx, fy, fz)`` a goal carries."""
    return (float(s[1]), float(s[2]), float(s[3])) + tuple(float(v) for v in s[4])


def soft_limits(s: Setup) -> tuple[tuple[float, float], ...]:
    """The soft limits ``((lo, hi), ...)`` of the settings."""
    return s[5]


def tool(s: Setup) -> float:
    """The tool length of the settings, mm."""
    return float(s[3])


def _g(v: float) -> str:
    return f"{v:g}"


def validate(ctx: "RobotContext", s: Setup, kind: str, arg: tuple[int, ...]) -> str | None:
    """Why the parameter command ``(kind, arg)`` is invalid (``"invalid parameter: ..."``), or ``None``."""
    c = ctx.config
    why: str | None = None
    if kind == "param":
        if len(arg) != 1 or not 0 < arg[0] <= 100:
            why = f"speed override {arg} is outside (0, 100] %"
    elif kind != "set" or not arg or not 0 < arg[0] < len(PARAMETERS):
        why = f"unknown parameter {arg[:1]}"
    else:
        p, v = arg[0], arg[1:]
        if p in (VMAX, AMAX):
            hw, unit = (c.vmax_hw_deg, "deg/s") if p == VMAX else (c.amax_hw_deg, "deg/s^2")
            if len(v) != 1 or not 0 < v[0] <= hw:
                why = f"{PARAMETERS[p]} = {_g(v[0]) if v else '?'} {unit} is outside (0, {_g(hw)}]"
        elif p == LIMIT:
            hw = ctx.hardware_limits()
            if len(v) != 3 or not 0 <= v[0] < len(hw):
                why = f"soft limits {v}: expected (joint, lo, hi) with joint in 0..{len(hw) - 1}"
            else:
                j, lo, hi = v
                hlo, hhi = hw[j]
                if not (hlo <= lo < hi <= hhi):
                    why = (f"soft limits of joint {j + 1} [{_g(lo)}, {_g(hi)}] are outside its range "
                           f"[{_g(hlo)}, {_g(hhi)}]")
        elif p == TOOL:
            if len(v) != 1 or not 0 <= v[0] <= c.tool_max_mm:
                why = f"tool length {v} mm is outside [0, {_g(c.tool_max_mm)}]"
        elif p == FRAME:
            if len(v) != 3 or any(abs(x) > c.frame_max_mm for x in v):
                why = f"user frame offset {v} mm is beyond +-{_g(c.frame_max_mm)}"
    return None if why is None else "invalid parameter: " + why


def apply(s: Setup, kind: str, arg: tuple[int, ...]) -> Setup:
    """The settings after the (validated, or in the ``no_param_check`` fault unvalidated) command."""
    ov, vmax, amax, tl, frame, limits = s
    if kind == "param":
        return (int(arg[0]), vmax, amax, tl, frame, limits)
    p, v = arg[0], arg[1:]
    if p == VMAX:
        vmax = float(v[0])
    elif p == AMAX:
        amax = float(v[0])
    elif p == LIMIT:
        j, lo, hi = v
        limits = tuple((float(lo), float(hi)) if i == j else lim for i, lim in enumerate(limits))
    elif p == TOOL:
        tl = float(v[0])
    elif p == FRAME:
        frame = tuple(float(x) for x in v)
    return (ov, vmax, amax, tl, frame, limits)


def card_line(ctx: "RobotContext", kind: str, arg: tuple[int, ...]) -> str:
    """The PMAC online command that takes a parameter to the card (I/P-variables, ``%``)."""
    n = ctx.arm.n
    if kind == "param":
        return f"%{arg[0]}"
    p, v = arg[0], arg[1:]
    if p == VMAX:
        return " ".join(f"I{m}16={_g(v[0])}" for m in range(1, n + 1))
    if p == AMAX:
        return " ".join(f"I{m}17={_g(v[0] / COUNTS)}" for m in range(1, n + 1))
    if p == LIMIT:
        j, lo, hi = v
        return f"I{j + 1}13={_g(hi * COUNTS)} I{j + 1}14={_g(lo * COUNTS)}"
    if p == TOOL:
        return f"P101={_g(v[0])}"
    if p == FRAME:
        return " ".join(f"P{111 + i}={_g(x)}" for i, x in enumerate(v))
    raise ConfigError(f"card_line: no card line for {kind} {arg}")
