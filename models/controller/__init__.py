"""The open-architecture robot controller as a hierarchical timed CPN.

Upper computer (HMI, system management, parameter setting, kinematics
analysis, teach/replay, trajectory planning and interpolation, safety check)
and lower computer (the PMAC card: motion program buffer, servo loop, PLC
with the gripper and the E-stop interlock, homing), linked by
PComm32 (the communication module).  One module per file, each a
substitution transition of ``Top`` (:mod:`.top`); the real ``robot`` code
(IK, path interpolation, LSPB, joint-limit and workspace checks, the PMAC
program parser) runs in the guards and inscriptions through a cached
:class:`~.context.RobotContext`.  See ``docs/controller.md``.

:func:`net` with no arguments is the verification configuration
(:data:`~.config.VERIFY`); ``net(max_losses=None)`` lets the link lose any
number of messages (:data:`~.config.LOSSY`, a state space with cycles);
``net(preset="early")`` adds premature timeouts (:data:`~.config.EARLY`);
``net(timed=True)`` is the timed configuration (:data:`~.config.TIMED`);
``net(fault=...)`` a seeded-fault variant (:data:`~.config.FAULTS`; the
property each breaks: :data:`~.properties.FAULT_BREAKS`).  Every parameter is a keyword with a default, so the CLI can set
it::

    cpn report models.controller:net --format html --out report.html
    cpn report models.controller:net --param max_losses=None
    cpn report models.controller:net --param fault=lost_ack

The net declares the properties of :func:`.properties.properties` for its
configuration (``cpn.Net(properties=...)``), which ``cpn report`` checks.

>>> n = net()
>>> n.name, len(n.transitions), n.place("PMAC'Buffer 1").name
('RobotController', 59, "PMAC'Buffer 1")
"""

from __future__ import annotations

from typing import Mapping

import cpn

from .config import CARD, COSIM, EARLY, HP6, LOOKAHEAD, FAULTS, LOSSY, PRESETS, TIMED, VERIFY, Config, ConfigError
from .context import RobotContext
from .top import MODULES, build

__all__ = ["net", "timed_net", "make_config", "Config", "VERIFY", "LOSSY", "EARLY", "TIMED", "CARD", "COSIM", "HP6", "LOOKAHEAD", "FAULTS",
           "PRESETS", "MODULES", "RobotContext", "build", "ConfigError"]


class _Unset:
    """Marks a keyword that was not given (``max_losses=None`` means "no budget")."""

    def __repr__(self) -> str:
        return "<default>"


UNSET: object = _Unset()


def make_config(fault: str | None = None, timed: bool = False, buffer_size: int | None = None,
                max_losses: "int | None | object" = UNSET, latency_us: int | None = None,
                estop: bool | None = None, following_error: bool | None = None,
                step_mm: float | None = None, early_timeout: bool | None = None,
                retransmits: int | None = None, config: Config | None = None,
                preset: str | None = None) -> Config:
    """The preset (``config``, else :data:`VERIFY` / :data:`TIMED`) with the given overrides.

    ``max_losses=None`` (or the string ``"none"``) means any number of losses;
    leaving it out keeps the preset's budget.  ``preset`` names a preset of
    :data:`~.config.PRESETS` (``"verify"``, ``"lossy"``, ``"early"``).

    >>> make_config().max_losses, make_config(max_losses=None).max_losses, make_config(max_losses=2).max_losses
    (1, None, 2)
    >>> make_config(config=VERIFY.replace(fault="no_kill")).fault, make_config(preset="early").fault
    ('no_kill', None)
    """
    if isinstance(fault, str) and fault.lower() in ("none", ""):
        fault = None
    if isinstance(max_losses, str) and max_losses.lower() in ("none", "inf", "unbounded"):
        max_losses = None
    if preset is not None and config is None:
        if preset not in PRESETS:
            raise ConfigError(f"preset={preset!r}: expected one of {sorted(PRESETS)}")
        config = PRESETS[preset]
    base = config if config is not None else (TIMED if timed else VERIFY)
    changes = {k: v for k, v in dict(fault=fault, buffer_size=buffer_size,
                                     latency_us=latency_us, estop=estop,
                                     following_error=following_error, step_mm=step_mm,
                                     early_timeout=early_timeout, retransmits=retransmits).items()
               if v is not None}
    if max_losses is not UNSET:
        changes["max_losses"] = max_losses
    if fault is None and config is None:       # a Config given as is keeps its own fault
        changes["fault"] = None
    if timed and not base.timed:
        changes["timed"] = True
    return base.replace(**changes)


def net(fault: str | None = None, timed: bool = False, buffer_size: int | None = None,
        max_losses: "int | None | object" = UNSET, latency_us: int | None = None,
        estop: bool | None = None, following_error: bool | None = None,
        step_mm: float | None = None, early_timeout: bool | None = None,
        retransmits: int | None = None, config: Config | None = None,
        preset: str | None = None, modules: Mapping[str, object] | None = None) -> cpn.Net:
    """The controller net (defaults: the verification configuration).

    ``fault`` is ``None`` or one of ``"lost_ack"``, ``"no_safety"``,
    ``"buffer_overflow"``; ``timed=True`` starts from :data:`TIMED`;
    ``max_losses=None`` removes the loss budget; ``preset`` starts from a named
    preset (``"lossy"``, ``"early"``); the other keywords override
    fields of the preset; ``modules`` swaps modules (``{"Communication":
    my_builder}``, see :func:`.top.build`).
    """
    cfg = make_config(fault=fault, timed=timed, buffer_size=buffer_size, max_losses=max_losses,
                      latency_us=latency_us, estop=estop, following_error=following_error,
                      step_mm=step_mm, early_timeout=early_timeout, retransmits=retransmits,
                      config=config, preset=preset)
    ctx = RobotContext(cfg)
    top = build(cfg, ctx, modules)  # type: ignore[arg-type]
    from .properties import properties

    return cpn.Net(top, name="RobotController", properties=None if cfg.timed else properties(cfg, ctx))


def timed_net(latency_us: int | None = None, **kw: object) -> cpn.Net:
    """The timed configuration (:data:`TIMED`), times in microseconds."""
    return net(timed=True, latency_us=latency_us, **kw)  # type: ignore[arg-type]
