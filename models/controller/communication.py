"""Communication: host <-> PMAC requests and responses through PComm32.

Stop-and-wait, as PComm32's ``PmacGetResponse``: the host's request is kept
in ``Pending`` until its response arrives.  The link may **lose** a request
or a response (at most ``config.max_losses`` messages in a run: the
``Loss Budget`` tokens) and **delays** them (interleaving in the untimed net,
``latency_us`` each way in the timed one).  ``Timeout`` retransmits the
pending request when nothing of it is left on the link or at the card (the
usual CPN "the timer fires only when the message is really lost" abstraction;
in the timed net it waits ``timeout_us``); the card answers duplicates from
its last reply.  Responses to an older request (late duplicates) are
discarded.

Seeded fault ``lost_ack``: no ``Timeout`` -- the host waits forever for a
response the link lost.

Ports
-----
==========  ======  =========  ============================================
port        colour  direction  meaning
==========  ======  =========  ============================================
Request     REQ     In         host requests (interpolation, parameters)
Response    RESP    Out        the responses, to the host modules
To PMAC     REQ     Out        requests delivered to the card
From PMAC   RESP    In         the card's responses
==========  ======  =========  ============================================

>>> from models.controller.config import VERIFY
>>> from models.controller.context import RobotContext
>>> [t.name for t in module(VERIFY, RobotContext(VERIFY)).transitions]  # doctest: +NORMALIZE_WHITESPACE
['Send', 'Deliver Request', 'Lose Request', 'Deliver Response', 'Lose Response',
 'Discard Duplicate', 'Timeout']
>>> [t.name for t in module(VERIFY.replace(fault="lost_ack"), RobotContext(VERIFY)).transitions][-1]
'Discard Duplicate'
"""

from __future__ import annotations

import cpn
from cpn import colours, var

from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module"]


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The communication module (PComm32 link)."""
    cs = colour_sets(config.timed)
    lat = config.latency_us if config.timed else None
    m = cpn.Module("Communication")
    request = m.place("Request", cs.REQ, port="in")
    response = m.place("Response", cs.RESP, port="out")
    to_pmac = m.place("To PMAC", cs.REQ, port="out")
    from_pmac = m.place("From PMAC", cs.RESP, port="in")
    pending = m.place("Pending", cs.REQ)
    link = m.place("Link", cs.REQ)
    budget = m.place("Loss Budget", cs.UNIT, init=[()] * config.max_losses)
    last = m.place("Last Delivered", cs.LAST, init=[(0, -9, "")])
    c, k, c0, k0 = var("c", cs.CID), var("k", colours.INT), var("c0", cs.CID), var("k0", colours.INT)
    line, st, s0 = var("line", colours.STRING), var("st", colours.STRING), var("s0", colours.STRING)

    send = m.transition("Send")
    m.arc(request, send, (c, k, line))
    m.arc(send, pending, (c, k, line))
    m.arc(send, link, (c, k, line))

    deliver = m.transition("Deliver Request")
    m.arc(link, deliver, (c, k, line))
    m.arc(deliver, to_pmac, (c, k, line), delay=lat)

    lose = m.transition("Lose Request")
    m.arc(link, lose, (c, k, line))
    m.arc(budget, lose, None)

    back = m.transition("Deliver Response")
    m.arc(from_pmac, back, (c, k, st))
    m.arc(pending, back, (c, k, line))
    m.arc(last, back, (c0, k0, s0))
    m.arc(back, last, (c, k, st))
    m.arc(back, response, (c, k, st), delay=lat)

    lose_r = m.transition("Lose Response")
    m.arc(from_pmac, lose_r, (c, k, st))
    m.arc(budget, lose_r, None)

    stale = m.transition("Discard Duplicate", guard=lambda c, k, c0, k0: (c, k) == (c0, k0))
    m.arc(from_pmac, stale, (c, k, st))
    m.arc(last, stale, (c0, k0, s0), both=True)

    if config.fault != "lost_ack":
        timeout = m.transition("Timeout")
        m.arc(pending, timeout, (c, k, line), both=True)
        m.arc(timeout, link, (c, k, line), delay=config.timeout_us if config.timed else None)
        for p in (link, to_pmac, from_pmac):
            m.inhibitor(p, timeout)
    return m
