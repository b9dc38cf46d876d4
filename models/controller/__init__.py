"""The open-architecture robot controller as a hierarchical timed CPN.

Upper computer (HMI, parameter setting, kinematics analysis, teach/replay,
trajectory planning and interpolation, safety check) and lower computer (the
PMAC card: motion program buffer, servo loop, gripper PLC), linked by
PComm32 (the communication module).  One module per file, each a
substitution transition of ``Top`` (:mod:`.top`); the real ``robot`` code
(IK, path interpolation, LSPB, joint-limit and workspace checks, the PMAC
program parser) runs in the guards and inscriptions through a cached
:class:`~.context.RobotContext`.  See ``docs/controller.md``.

:func:`net` with no arguments is the verification configuration
(:data:`~.config.VERIFY`); ``net(timed=True)`` the timed one
(:data:`~.config.TIMED`); ``net(fault="lost_ack" | "no_safety" |
"buffer_overflow")`` a seeded-fault variant.  Every parameter is a keyword
with a default, so the CLI can set it::

    cpn report models.controller:net --format html --out report.html
    cpn report models.controller:net --param fault=lost_ack

>>> n = net()
>>> n.name, len(n.transitions), n.place("PMAC'Buffer 1").name
('RobotController', 40, "PMAC'Buffer 1")
"""

from __future__ import annotations

from typing import Mapping, Optional

import cpn

from .config import FAULTS, TIMED, VERIFY, Config
from .context import RobotContext
from .top import MODULES, build

__all__ = ["net", "timed_net", "make_config", "Config", "VERIFY", "TIMED", "FAULTS", "MODULES",
           "RobotContext", "build"]


def make_config(fault: Optional[str] = None, timed: bool = False, buffer_size: Optional[int] = None,
                max_losses: Optional[int] = None, latency_us: Optional[int] = None,
                estop: Optional[bool] = None, following_error: Optional[bool] = None,
                step_mm: Optional[float] = None, config: Optional[Config] = None) -> Config:
    """The preset (``config``, else :data:`VERIFY` / :data:`TIMED`) with the given overrides."""
    if isinstance(fault, str) and fault.lower() in ("none", ""):
        fault = None
    base = config if config is not None else (TIMED if timed else VERIFY)
    changes = {k: v for k, v in dict(fault=fault, buffer_size=buffer_size, max_losses=max_losses,
                                     latency_us=latency_us, estop=estop,
                                     following_error=following_error, step_mm=step_mm).items()
               if v is not None}
    if fault is None:
        changes["fault"] = None
    if timed != base.timed and config is not None:
        changes["timed"] = timed
    return base.replace(**changes)


def net(fault: Optional[str] = None, timed: bool = False, buffer_size: Optional[int] = None,
        max_losses: Optional[int] = None, latency_us: Optional[int] = None,
        estop: Optional[bool] = None, following_error: Optional[bool] = None,
        step_mm: Optional[float] = None, config: Optional[Config] = None,
        modules: Optional[Mapping[str, object]] = None) -> cpn.Net:
    """The controller net (defaults: the verification configuration).

    ``fault`` is ``None`` or one of ``"lost_ack"``, ``"no_safety"``,
    ``"buffer_overflow"``; ``timed=True`` starts from :data:`TIMED`; the other
    keywords override fields of the preset; ``modules`` swaps modules
    (``{"Communication": my_builder}``, see :func:`.top.build`).
    """
    cfg = make_config(fault=fault, timed=timed, buffer_size=buffer_size, max_losses=max_losses,
                      latency_us=latency_us, estop=estop, following_error=following_error,
                      step_mm=step_mm, config=config)
    top = build(cfg, RobotContext(cfg), modules)  # type: ignore[arg-type]
    from .properties import properties

    return cpn.Net(top, name="RobotController", properties=None if cfg.timed else properties(cfg.buffer_size))


def timed_net(latency_us: Optional[int] = None, **kw: object) -> cpn.Net:
    """The timed configuration (:data:`TIMED`), times in microseconds."""
    return net(timed=True, latency_us=latency_us, **kw)  # type: ignore[arg-type]
