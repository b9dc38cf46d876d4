"""The top-level module: one substitution transition per controller module.

Socket places of ``Top`` (and the ports assigned to them):

=============  ======  ====================================================
socket         colour  ports (module'port)
=============  ======  ====================================================
Operator Cmd   CMD     HMI'Command (out); System'Command (in)
Command        CMD     System'Dispatched (out); Parameters, Kinematics, Teach 'Command (in)
Cmd Result     RESULT  HMI'Result (in); the others' Result (out)
Params         SETUP   Parameters'Params (io); Safety, Kinematics, Teach 'Params (io, read)
Proposed       CMD     Parameters'Proposed (out); Safety'Proposed (in)
Validated      CMD     Safety'Validated (out); Parameters'Validated (in)
Mode           MODE    System'Mode (io); Interpolation'Mode (io, read)
E-Stop Wire    UNIT    System'E-Stop (out); PMAC'E-Stop (in)
Pose           POSE    Kinematics, Teach, Interpolation 'Pose (io)
Goal           GOAL    Kinematics, Teach 'Goal (out); Interpolation'Goal (in)
Planned        GOAL    Interpolation'Planned (out); Safety'Planned (in)
Approved       GOAL    Safety'Approved (out); Interpolation'Approved (in)
Fault          RESP    Interpolation'Fault (out); System'Fault (in)
Host Request   REQ     System, Parameters, Interpolation 'Request (out); Communication'Request (in)
Host Response  RESP    Communication'Response (out); System, Parameters, Interpolation 'Response (in)
To PMAC        REQ     Communication'To PMAC (out); PMAC'Request (in)
From PMAC      RESP    PMAC'Response (out); Communication'From PMAC (in)
=============  ======  ====================================================

:data:`MODULES` maps each substitution transition to the function building
its module, ``(config, ctx) -> cpn.Module``; :func:`build` takes a
replacement mapping, which is how a researcher swaps a module.

>>> from models.controller.config import VERIFY
>>> [s.name for s in build(VERIFY).substitutions]  # doctest: +NORMALIZE_WHITESPACE
['HMI', 'System', 'Parameters', 'Kinematics', 'Teach', 'Interpolation', 'Safety', 'Communication',
 'PMAC']
"""

from __future__ import annotations

from typing import Callable, Mapping

import cpn

from . import communication, hmi, interpolation, kinematics, parameters, pmac, safety, settings, system, teach
from .colours import colour_sets
from .config import Config, ConfigError
from .context import RobotContext

__all__ = ["MODULES", "build", "ModuleBuilder"]

#: The type of a module builder: ``(config, context) -> cpn.Module``, one per substitution transition.
ModuleBuilder = Callable[[Config, RobotContext], cpn.Module]

#: Substitution transition name -> module builder (the default modules).
MODULES: dict[str, ModuleBuilder] = {
    "HMI": hmi.module,
    "System": system.module,
    "Parameters": parameters.module,
    "Kinematics": kinematics.module,
    "Teach": teach.module,
    "Interpolation": interpolation.module,
    "Safety": safety.module,
    "Communication": communication.module,
    "PMAC": pmac.module,
}

#: Port -> socket assignment of each substitution transition.
ASSIGNMENT: dict[str, dict[str, str]] = {
    "HMI": {"Command": "Operator Cmd", "Result": "Cmd Result"},
    "System": {"Command": "Operator Cmd", "Dispatched": "Command", "Result": "Cmd Result",
               "Request": "Host Request", "Response": "Host Response", "Fault": "Fault", "Mode": "Mode",
               "E-Stop": "E-Stop Wire"},
    "Parameters": {"Command": "Command", "Result": "Cmd Result", "Params": "Params",
                   "Proposed": "Proposed", "Validated": "Validated",
                   "Request": "Host Request", "Response": "Host Response"},
    "Kinematics": {"Command": "Command", "Pose": "Pose", "Params": "Params", "Goal": "Goal",
                   "Result": "Cmd Result"},
    "Teach": {"Command": "Command", "Pose": "Pose", "Params": "Params", "Goal": "Goal", "Result": "Cmd Result"},
    "Interpolation": {"Goal": "Goal", "Planned": "Planned", "Approved": "Approved",
                      "Request": "Host Request", "Response": "Host Response", "Pose": "Pose",
                      "Result": "Cmd Result", "Fault": "Fault", "Mode": "Mode"},
    "Safety": {"Planned": "Planned", "Approved": "Approved", "Result": "Cmd Result", "Params": "Params",
               "Proposed": "Proposed", "Validated": "Validated"},
    "Communication": {"Request": "Host Request", "Response": "Host Response", "To PMAC": "To PMAC",
                      "From PMAC": "From PMAC"},
    "PMAC": {"Request": "To PMAC", "Response": "From PMAC", "E-Stop": "E-Stop Wire"},
}


def build(config: Config, ctx: RobotContext | None = None,
          modules: Mapping[str, ModuleBuilder] | None = None) -> cpn.Module:
    """The ``Top`` module for ``config``; ``modules`` replaces some of :data:`MODULES`."""
    ctx = ctx or RobotContext(config)
    builders = {**MODULES, **(modules or {})}
    unknown = set(builders) - set(MODULES)
    if unknown:
        raise ConfigError(f"build(modules=...): unknown substitution transition(s) {sorted(unknown)}; "
                         f"expected some of {list(MODULES)}")
    cs = colour_sets(config.timed)
    top = cpn.Module("Top")
    sockets = {
        "Operator Cmd": top.place("Operator Cmd", cs.CMD),
        "Command": top.place("Command", cs.CMD),
        "Cmd Result": top.place("Cmd Result", cs.RESULT),
        "Params": top.place("Params", cs.SETUP, init=[settings.default(ctx)]),
        "Proposed": top.place("Proposed", cs.CMD),
        "Validated": top.place("Validated", cs.CMD),
        "Mode": top.place("Mode", cs.MODE, init=["none"]),
        "E-Stop Wire": top.place("E-Stop Wire", cs.UNIT),
        "Pose": top.place("Pose", cs.POSE, init=[tuple(float(v) for v in config.home_q)]),
        "Goal": top.place("Goal", cs.GOAL),
        "Planned": top.place("Planned", cs.GOAL),
        "Approved": top.place("Approved", cs.GOAL),
        "Fault": top.place("Fault", cs.RESP),
        "Host Request": top.place("Host Request", cs.REQ),
        "Host Response": top.place("Host Response", cs.RESP),
        "To PMAC": top.place("To PMAC", cs.REQ),
        "From PMAC": top.place("From PMAC", cs.RESP),
    }
    for name in MODULES:
        sub = builders[name](config, ctx)
        top.substitute(name, sub, {port: sockets[sock] for port, sock in ASSIGNMENT[name].items()})
    return top
