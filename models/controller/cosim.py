"""Co-simulation: the communication subnet drives the software PMAC card (``robot.pmac``).

With ``config.cosim`` (:data:`~.config.COSIM`) every request the link
delivers to the net's PMAC module is also sent, through
:class:`robot.pmac.PComm32` (``get_response``), to a software
:class:`robot.pmac.Card`, and every response the net's card gives is compared
with the software card's: the net and the software card are checked against
each other.  A disagreement is put on ``Communication'Disagree`` (property
``agrees``: it is never marked).

The software card's state is a function of what it was sent: the token on
``Communication'Card Log`` is the tuple of transactions so far, and
:class:`SoftCard` keeps the card reached after each log (a copy of the
parent's card, one more transaction: ``copy.deepcopy``), so code segments
stay pure functions of their bindings and state-space exploration may branch.

What the host driver sends the card for each request (:meth:`SoftCard.text`):

* an online command (``k = -2``: ``%80``, ``M1=1``, ``I116=60 ..``,
  ``#1$..``, ``#1HM..``, ``&1A#1$..``, ``#1K..``): as it is;
* segment ``k >= 0``: ``&1OPEN ROT``, the move line, ``CLOSE``, and ``&1B0R``
  to start the rotary program if it is not running;
* ``??`` (``k = -1``): the card is run (``PComm32.advance``) until its
  rotary program has no move left, then the motor positions (``#1P..#4P``)
  are read back and compared with the last segment's target (within
  :data:`TOLERANCE`).

The card is prepared as at power-up (:data:`SETUP`, before any request):
axis definitions ``#n->1000X+offset`` whose offsets put the home pose at its
joint values (homing is in place, ``Ixx23 = 0``, so after ``#nHM`` the motor
positions are zero at home), a rotary buffer (``DEFINE ROT``), program speed
and acceleration limits high enough that the segments keep their ``TM``
times, and no fatal following-error limit.  Seeded fault ``no_rotary``: the
start-up defines no rotary buffer; the net's card model does not know rotary
buffers, so only the software card refuses the segments.

>>> from models.controller.config import COSIM
>>> card = SoftCard(COSIM)
>>> card.text(2, 0, "TM35X4.63Y79.93Z137A84.56", ())
'&1OPENROT\\nTM35X4.63Y79.93Z137A84.56\\nCLOSE\\n&1B0R'
>>> log, reply = card.deliver((), 1, -2, "#1$#2$#3$#4$")
>>> log, reply
(('#1$#2$#3$#4$',), 'ok')
>>> agree("ok", reply), agree("done", "mismatch: X 1.0 != 2.0"), agree("fault: estop", "ok")
(True, False, True)
"""

from __future__ import annotations

import copy
import functools

from robot.pmac import Card, PComm32

from .config import Config

__all__ = ["SoftCard", "agree", "SETUP", "TOLERANCE", "AXES"]

#: Axis letters of the motors.
AXES = ("X", "Y", "Z", "A", "B", "C")
#: Counts per degree / mm.
COUNTS = 1000
#: Largest difference between a target and the card's position after the motion, deg / mm.
TOLERANCE = 0.01


def SETUP(config: Config, rotary: bool = True) -> list[str]:
    """The power-up preparation of the software card (not part of the protocol under test)."""
    n = len(config.home_q)
    motors = range(1, n + 1)
    defs = "".join(f"#{m}->{COUNTS}{AXES[m - 1]}{-round(q * COUNTS):+d}" for m, q in zip(motors, config.home_q))
    lines = ["&1" + defs,
             " ".join(f"I{m}23=0 I{m}11=0 I{m}16=100000 I{m}17=1000" for m in motors)]
    if rotary:
        lines.append("&1DEFINE ROT 20000")
    return lines


def agree(net_reply: str, card_reply: str) -> bool:
    """Whether the net's card reply and the software card's reply agree.

    The net's ``ok`` / ``done`` needs the software card's ``ok``; a fault of
    the net's card (E-stop, following error: abstractions the software card
    does not produce) is not compared.
    """
    if net_reply in ("ok", "done"):
        return card_reply == "ok"
    return True


class SoftCard:
    """The software cards reached by each transaction log (memoised)."""

    def __init__(self, config: Config) -> None:
        self.config = config
        card = Card(motors=len(config.home_q), coord_systems=1, memory=40000, trace=False)
        pmac = PComm32(0, card=card, latency=0.0)
        for line in SETUP(config, rotary=config.fault != "no_rotary"):
            pmac.command(line)
        self._cards: dict[tuple[str, ...], PComm32] = {(): pmac}
        self.deliver = functools.lru_cache(maxsize=None)(self._deliver)

    def card(self, log: tuple[str, ...]) -> PComm32:
        """The card after the transactions of ``log``."""
        if log not in self._cards:
            pmac = copy.deepcopy(self.card(log[:-1]))
            self._transact(pmac, log[-1])
            self._cards[log] = pmac
        return self._cards[log]

    def text(self, c: int, k: int, line: str, log: tuple[str, ...]) -> str:
        """The transaction the host driver sends for request ``(c, k, line)``."""
        if k >= 0:
            return f"&1OPENROT\n{line}\nCLOSE\n&1B0R"
        if k == -1:
            return "??"
        return line

    @staticmethod
    def _transact(pmac: PComm32, text: str) -> str:
        if text == "??":
            # run the card until its rotary program has no move left (at most 100 s of card
            # time), then quit the program so that online motor commands are accepted again
            cs = pmac.card.coord_systems[1]
            for _ in range(2000):
                if not cs.running:
                    break
                pmac.advance(0.05)
                rot = pmac.card.memory.rotary(1)
                idle = cs.path is None or (not cs.path.moving and cs.tau >= cs.path.finish_time)
                if (rot is None or len(rot) == 0) and idle:
                    break
            if cs.running:
                pmac.get_response("&1Q")
                pmac.advance(0.01)
            return "ok"
        if text.endswith("&1B0R"):
            head = text[: -len("\n&1B0R")]
            reply, status = pmac.get_response(head)
            if not status.ok:
                return _err(reply, status)
            if not pmac.card.coord_systems[1].running:
                reply, status = pmac.get_response("&1B0R")
                if not status.ok:
                    return _err(reply, status)
            return "ok"
        reply, status = pmac.get_response(text)
        return "ok" if status.ok else _err(reply, status)

    def _deliver(self, log: tuple[str, ...], c: int, k: int, line: str) -> tuple[tuple[str, ...], str]:
        """``(new log, the software card's reply)`` for request ``(c, k, line)`` after ``log``."""
        text = self.text(c, k, line, log)
        parent = self.card(log)
        pmac = copy.deepcopy(parent)
        reply = self._transact(pmac, text)
        if reply == "ok" and k == -1:
            reply = self._compare(pmac, log)
        new = log + (text,)
        self._cards[new] = pmac
        return new, reply

    def _compare(self, pmac: PComm32, log: tuple[str, ...]) -> str:
        """``ok`` if the motors are at the last segment's target, else what differs."""
        from robot.pmac.program import parse_program_line

        last = next((t for t in reversed(log) if t.startswith("&1OPENROT")), None)
        if last is None:
            return "ok"
        statements, _ = parse_program_line(last.split("\n")[1], 0)
        words = dict((a, float(v[1])) for s in statements if s.op == "MOVE" for a, v in s.args[0])
        cs = pmac.card.coord_systems[1]
        for m, q0 in enumerate(self.config.home_q, start=1):
            axis = AXES[m - 1]
            if axis not in words:
                continue
            d = cs.definitions[m]
            motor = pmac.card.motors[m]
            value = (motor.commanded_position - d.offset) / COUNTS
            if abs(value - words[axis]) > TOLERANCE:
                return f"mismatch: {axis} {value:.3f} != {words[axis]:g}"
        return "ok"


def _err(reply: str, status: object) -> str:
    return "ERR" + f"{getattr(status, 'err', 0):03d}"
