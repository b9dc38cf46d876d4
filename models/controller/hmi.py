"""HMI / upper computer: the operator's command script.

The operator issues the commands of ``config.script`` one at a time and waits
for each result before the next (the HMI is modal).  When the script is done,
``Halt`` marks ``Finished``: the designated terminal marking.

Ports
-----
=======  ======  =========  ===============================================
port     colour  direction  meaning
=======  ======  =========  ===============================================
Command  CMD     Out        the operator command just issued ``(cid, kind, arg)``
Result   RESULT  In         its outcome ``(cid, text)`` from whichever module handled it
=======  ======  =========  ===============================================

Internal places: ``Script`` (the commands still to issue, one list token),
``Idle`` (no command in progress), ``Log`` (every result), ``Finished``.

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> m = module(VERIFY, RobotContext(VERIFY))
>>> [p.name for p in m.ports], [t.name for t in m.transitions]
(['Command', 'Result'], ['Issue', 'Complete', 'Halt'])
"""

from __future__ import annotations

import cpn
from cpn import colours, var

from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module"]


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The HMI module for ``config`` (``ctx`` unused: the HMI runs no robot code)."""
    cs = colour_sets(config.timed)
    m = cpn.Module("HMI")
    command = m.place("Command", cs.CMD, port="out")
    result = m.place("Result", cs.RESULT, port="in")
    script = m.place("Script", cs.SCRIPT,
                     init=[tuple((i + 1, kind, arg) for i, (kind, arg) in enumerate(config.script))])
    idle = m.place("Idle", cs.UNIT, init=[()])
    log = m.place("Log", cs.RESULT)
    finished = m.place("Finished", cs.UNIT)
    s = var("s", cs.SCRIPT)
    c, why = var("c", cs.CID), var("why", colours.STRING)

    issue = m.transition("Issue", guard=lambda s: len(s) > 0)
    m.arc(script, issue, s)
    m.arc(idle, issue, None)
    m.arc(issue, script, lambda s: s[1:])
    m.arc(issue, command, lambda s: s[0])

    complete = m.transition("Complete")
    m.arc(result, complete, (c, why))
    m.arc(complete, log, (c, why))
    m.arc(complete, idle, None)

    halt = m.transition("Halt", guard=lambda s: len(s) == 0)
    m.arc(script, halt, s)
    m.arc(idle, halt, None)
    m.arc(halt, finished, None)
    return m
