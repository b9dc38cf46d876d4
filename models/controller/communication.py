"""Communication: host <-> PMAC requests and responses through PComm32.

Stop-and-wait, as PComm32's ``PmacGetResponse``: ``Send`` records the id
``(cid, k)`` of the host's request in ``Pending`` until its response arrives,
and starts the retransmission **timer**: a copy of the request on ``Timer``
(in the timed net a token ``@+timeout_us``, i.e. due ``timeout_us`` after the
send).  The link **delays** messages (interleaving in the untimed net,
``latency_us`` each way in the timed one) and may **lose** a request or a
response: at most ``config.max_losses`` in a run (the ``Loss Budget``
tokens), or any number when ``max_losses`` is ``None`` (no budget; the state
space then has cycles).

``Timeout`` consumes the due timer of the pending request, puts the request
back on the link and restarts the timer.  By default it is the usual CPN
abstraction "the timer fires only when the message is really lost": it is
inhibited while anything of the request is on the link or at the card.  With
``config.early_timeout`` the module also has ``Premature Timeout``: the same
timer firing while the request or its response is merely late (at most
``config.retransmits`` times in a run, the ``Retransmit Budget``), so
duplicates reach the card and the host.  The card answers a duplicate from
its last reply; the host discards a response whose request it has already
answered (``Discard Duplicate``: the response is not newer than ``Last
Delivered``, in the order of :func:`seq`).

The untimed ``Deliver Response`` cancels the timer (consumes the ``Timer``
token).  A timed token cannot be consumed before its time, so in the timed net
the stale timer is removed when it falls due (``Expire Timer``).

With ``config.cosim`` (:mod:`.cosim`) ``Deliver Request`` also sends the
request through :class:`robot.pmac.PComm32` to a software card (its state is
the transaction log on ``Card Log``) and keeps its reply on ``Card Reply``;
``Deliver Response`` compares the net's card reply with it and puts a
disagreement on ``Disagree`` (a place that must never be marked).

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
>>> [t.name for t in module(VERIFY.replace(early_timeout=True, timed=True), RobotContext(VERIFY)).transitions][-3:]
['Timeout', 'Premature Timeout', 'Expire Timer']
"""

from __future__ import annotations

import cpn
from cpn import colours, ms, var

from .colours import colour_sets
from .config import Config
from .context import RobotContext

__all__ = ["module", "seq"]

#: Position of the ``??`` query (k = -1) and of an online command (k = -2) in :func:`seq`.
_LAST = 1 << 20


def seq(c: int, k: int) -> tuple[int, int]:
    """The order of request ``(c, k)`` in a run: by command, segments before ``??``.

    A command sends either one online command (``k = -2``) or its segments
    ``0..n-1`` and then ``??`` (``k = -1``), and the commands are sequential,
    so this is the order in which the host sends its requests.

    >>> sorted([(2, -1), (1, -2), (2, 1), (2, 0)], key=lambda r: seq(*r))
    [(1, -2), (2, 0), (2, 1), (2, -1)]
    """
    return (c, k if k >= 0 else _LAST)


def module(config: Config, ctx: RobotContext) -> cpn.Module:
    """The communication module (PComm32 link)."""
    # Long by design: a net's description: one place, transition or arc per line.
    cs = colour_sets(config.timed)
    timed = config.timed
    if timed:
        from .timing import link_delay

        lat = lambda: link_delay(config.latency_us, config.jitter_us)  # noqa: E731
    else:
        lat = None
    tmo = config.timeout_us if timed else None
    bounded = config.max_losses is not None
    m = cpn.Module("Communication")
    request = m.place("Request", cs.REQ, port="in")
    response = m.place("Response", cs.RESP, port="out")
    to_pmac = m.place("To PMAC", cs.REQ, port="out")
    from_pmac = m.place("From PMAC", cs.RESP, port="in")
    pending = m.place("Pending", cs.RID)
    timer = m.place("Timer", cs.REQ)
    link = m.place("Link", cs.REQ)
    budget = m.place("Loss Budget", cs.UNIT, init=[()] * config.max_losses) if bounded else None
    last = m.place("Last Delivered", cs.LAST, init=[(0, -9, "")])
    c, k, c0, k0 = var("c", cs.CID), var("k", colours.INT), var("c0", cs.CID), var("k0", colours.INT)
    line, st, s0 = var("line", colours.STRING), var("st", colours.STRING), var("s0", colours.STRING)

    send = m.transition("Send")
    m.arc(request, send, (c, k, line))
    m.arc(send, pending, (c, k))
    m.arc(send, timer, (c, k, line), delay=tmo)
    m.arc(send, link, (c, k, line))

    if config.cosim:
        from .cosim import SoftCard, agree

        soft = ctx.soft_card()
        log, log2, cr = var("log", cs.LOG), var("log2", cs.LOG), var("cr", colours.STRING)
        card_log = m.place("Card Log", cs.LOG, init=[()])
        card_reply = m.place("Card Reply", cs.RESP)
        disagree = m.place("Disagree", cs.RESP)
        deliver = m.transition("Deliver Request", code=lambda log, c, k, line: dict(
            zip(("log2", "cr"), soft.deliver(log, c, k, line))), outputs=("log2", "cr"))
        m.arc(card_log, deliver, log)
        m.arc(deliver, card_log, log2)
        m.arc(deliver, card_reply, (c, k, cr))
    else:
        deliver = m.transition("Deliver Request")
    m.arc(link, deliver, (c, k, line))
    m.arc(deliver, to_pmac, (c, k, line), delay=lat)

    lose = m.transition("Lose Request")
    m.arc(link, lose, (c, k, line))
    if bounded:
        m.arc(budget, lose, None)

    back = m.transition("Deliver Response")
    m.arc(from_pmac, back, (c, k, st))
    m.arc(pending, back, (c, k))
    if not timed:
        m.arc(timer, back, (c, k, line))      # cancel the timer
    m.arc(last, back, (c0, k0, s0))
    m.arc(back, last, (c, k, st))
    m.arc(back, response, (c, k, st), delay=lat)
    if config.cosim:
        m.arc(card_reply, back, (c, k, cr))
        m.arc(back, disagree, lambda c, k, st, cr: ms() if agree(st, cr) else ms((c, k, f"net {st}, card {cr}")))

    lose_r = m.transition("Lose Response")
    m.arc(from_pmac, lose_r, (c, k, st))
    if bounded:
        m.arc(budget, lose_r, None)

    stale = m.transition("Discard Duplicate", guard=lambda c, k, c0, k0: seq(c, k) <= seq(c0, k0))
    m.arc(from_pmac, stale, (c, k, st))
    m.arc(last, stale, (c0, k0, s0), both=True)

    if config.fault != "lost_ack":
        timeout = m.transition("Timeout")
        m.arc(timer, timeout, (c, k, line))
        m.arc(pending, timeout, (c, k), both=True)
        m.arc(timeout, link, (c, k, line))
        m.arc(timeout, timer, (c, k, line), delay=tmo)
        for p in (link, to_pmac, from_pmac):
            m.inhibitor(p, timeout)

    if config.early_timeout:
        rbudget = m.place("Retransmit Budget", cs.UNIT, init=[()] * config.retransmits)
        early = m.transition("Premature Timeout")
        m.arc(timer, early, (c, k, line))
        m.arc(pending, early, (c, k), both=True)
        m.arc(rbudget, early, None)
        m.arc(early, link, (c, k, line))
        m.arc(early, timer, (c, k, line), delay=tmo)

    if timed:
        expire = m.transition("Expire Timer", guard=lambda c, k, c0, k0: seq(c, k) <= seq(c0, k0))
        m.arc(timer, expire, (c, k, line))
        m.arc(last, expire, (c0, k0, s0), both=True)
    return m
