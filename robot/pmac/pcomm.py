"""A PComm32-like host link to a software card.

The Delta Tau PComm32 library talks to a card through a device number:
``OpenPmacDevice``, ``PmacGetResponse``, ``PmacSendCommand``, ``PmacFlush``,
``PmacDownload``, ``ClosePmacDevice``.  :class:`PComm32` is that handle in
Python.  Replies are the card's text, one ``\\r``-terminated line per value;
the status is a :class:`CommStatus`, an ``int`` whose top nibble is the
PComm ``COMM_*`` code and whose low 28 bits count the reply characters, or
hold the ``ERRnnn`` number when the card rejected the command.

Time is simulated: each transaction lets ``latency`` seconds of servo
cycles run first (so a host polling loop sees motion progress), and
:meth:`PComm32.advance` runs the clock explicitly.

>>> with open_pmac_device(0, latency=0.0) as pmac:
...     pmac.get_response("P1=5 P1")
...     reply, status = pmac.get_response("#1J?")
...     reply, status.error, status.err
('5\\r', CommStatus(COMM_EOT, chars=2))
('\\x07ERR003\\r', True, 3)
"""

from __future__ import annotations

import os
from pathlib import Path
from types import TracebackType

from robot.pmac.card import Card, Trace
from robot.pmac.commands import CommandPort
from robot.pmac.errors import PmacCommandError, PmacDeviceError, PmacDownloadError, PmacValueError

__all__ = [
    "COMM_EOT",
    "COMM_TIMEOUT",
    "COMM_BADCKSUM",
    "COMM_ERROR",
    "COMM_FAIL",
    "COMM_ANYERR",
    "CommStatus",
    "PComm32",
    "open_pmac_device",
]

COMM_EOT = 0x80000000  #: reply complete (the card's ACK)
COMM_TIMEOUT = 0xC0000000  #: no reply in time (not produced by the model)
COMM_BADCKSUM = 0xD0000000  #: checksum error (not produced by the model)
COMM_ERROR = 0xE0000000  #: the card answered <BELL>ERRnnn
COMM_FAIL = 0xF0000000  #: the link failed (closed handle)
COMM_ANYERR = 0x70000000  #: mask: any error code
_NAMES = {COMM_EOT: "COMM_EOT", COMM_TIMEOUT: "COMM_TIMEOUT", COMM_BADCKSUM: "COMM_BADCKSUM",
          COMM_ERROR: "COMM_ERROR", COMM_FAIL: "COMM_FAIL"}


class CommStatus(int):
    """A PComm status word: ``COMM_*`` code plus characters or error number.

    >>> s = CommStatus(COMM_ERROR | 1)
    >>> s.ok, s.error, s.err, s
    (False, True, 1, CommStatus(COMM_ERROR, err=1))
    """

    @property
    def code(self) -> int:
        """The ``COMM_*`` code (top four bits)."""
        return int(self) & 0xF0000000

    @property
    def ok(self) -> bool:
        return self.code == COMM_EOT

    @property
    def error(self) -> bool:
        """The card rejected the command with ``ERRnnn``."""
        return self.code == COMM_ERROR

    @property
    def err(self) -> int:
        """The ``ERRnnn`` number (0 unless :attr:`error`)."""
        return int(self) & 0x0FFFFFFF if self.error else 0

    @property
    def chars(self) -> int:
        """Reply characters (for ``COMM_EOT``)."""
        return int(self) & 0x0FFFFFFF if self.ok else 0

    def __repr__(self) -> str:
        name = _NAMES.get(self.code, hex(self.code))
        if self.error:
            return f"CommStatus({name}, err={self.err})"
        return f"CommStatus({name}, chars={int(self) & 0x0FFFFFFF})"


PathOrText = str | os.PathLike[str]


class PComm32:
    """An open device handle (see :func:`open_pmac_device`).

    Parameters
    ----------
    device : int
        Device number (informative; each handle gets its own card unless
        ``card`` is given).
    card : Card, optional
        The card to talk to; a new default :class:`Card` if omitted.
    latency : float
        Seconds of card time each transaction takes (servo cycles run before
        the command is executed).  0 for a clock driven only by
        :meth:`advance`.
    """

    def __init__(self, device: int = 0, card: Card | None = None, latency: float = 0.001) -> None:
        if device < 0:
            raise PmacValueError(f"device number must be >= 0, got {device!r}")
        if latency < 0:
            raise PmacValueError(f"latency must be >= 0 s, got {latency!r}")
        self.device = device
        self.card = card if card is not None else Card()
        self.latency = float(latency)
        self._port = CommandPort(self.card)
        self._open = True

    def __repr__(self) -> str:
        state = "open" if self._open else "closed"
        return f"PComm32(device={self.device}, {state}, t={self.card.time:.6f} s)"

    def __enter__(self) -> "PComm32":
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def is_open(self) -> bool:
        return self._open

    def close(self) -> None:
        """``ClosePmacDevice``; later calls raise :class:`PmacDeviceError`."""
        self._open = False

    def _check(self) -> None:
        if not self._open:
            raise PmacDeviceError(f"device {self.device} is closed")

    # -- transactions ------------------------------------------------------------------
    def get_response(self, command: str) -> tuple[str, CommStatus]:
        """``PmacGetResponseEx``: send ``command``, return ``(reply, status)``.

        Several lines separated by ``\\n`` or ``\\r`` are sent one after the
        other; the first rejected line ends the transaction.
        """
        self._check()
        if self.latency:
            self.card.advance(self.latency)
        reply = []
        for line in command.replace("\r", "\n").split("\n"):
            if not line.strip(" \t"):
                continue
            try:
                out = self._port.execute(line)
            except PmacCommandError as exc:
                reply.extend(v + "\r" for v in getattr(exc, "partial", []))
                reply.append(exc.reply)
                return "".join(reply), CommStatus(COMM_ERROR | exc.code)
            reply.extend(v + "\r" for v in out)
        text = "".join(reply)
        return text, CommStatus(COMM_EOT | len(text))

    def send_command(self, command: str) -> CommStatus:
        """``PmacSendCommand``: send and discard the reply; return the status."""
        return self.get_response(command)[1]

    def command(self, command: str) -> list[str]:
        """Send ``command``; return the reply values, raise on ``ERRnnn``.

        >>> pmac = PComm32(latency=0.0)
        >>> pmac.command("I130..131")
        ['80', '860']
        """
        self._check()
        if self.latency:
            self.card.advance(self.latency)
        out: list[str] = []
        for line in command.replace("\r", "\n").split("\n"):
            if line.strip(" \t"):
                out.extend(self._port.execute(line))
        return out

    def get_variable(self, kind: str, n: int) -> float:
        """``PmacGetVariable``: the value of I/P/Q/M variable ``n``."""
        return float(self.command(f"{kind}{int(n)}")[0])

    def set_variable(self, kind: str, n: int, value: float) -> None:
        """``PmacSetVariable``."""
        self.command(f"{kind}{int(n)}={float(value)!r}")

    def flush(self) -> None:
        """``PmacFlush``: drop pending replies (there are none queued here)."""
        self._check()

    def download(self, source: PathOrText) -> int:
        """``PmacDownload``: send a program file line by line.

        ``source`` is a path (``os.PathLike``, or a ``str`` naming an existing
        file) or the text itself.  Comments after ``;`` and blank lines are
        skipped.  Returns the number of lines sent.

        Raises
        ------
        PmacDownloadError
            At the first line the card rejects, with its line number; an
            open buffer is closed first, so the card is left online.
        """
        self._check()
        if isinstance(source, os.PathLike) or (
            isinstance(source, str) and "\n" not in source and os.path.isfile(source)
        ):
            text = Path(source).read_text()
        else:
            text = str(source)
        sent = 0
        for number, line in enumerate(text.splitlines(), start=1):
            if not line.split(";", 1)[0].strip():
                continue
            try:
                self._port.execute(line)
            except PmacCommandError as exc:
                self._port.open_buffer = None
                raise PmacDownloadError(exc.code, line.strip(), number, exc.detail) from None
            sent += 1
        return sent

    # -- simulation ----------------------------------------------------------------------
    def advance(self, seconds: float) -> int:
        """Let ``seconds`` of card time pass; return the servo cycles run."""
        self._check()
        return self.card.advance(seconds)

    def tick(self, n: int = 1) -> None:
        """Run ``n`` servo cycles."""
        self._check()
        self.card.tick(n)

    def trace(self, motor: int) -> Trace:
        """Commanded and actual positions of ``motor``, every servo cycle."""
        return self.card.trace(motor)

    @property
    def time(self) -> float:
        """The card's clock, s."""
        return self.card.time


def open_pmac_device(device: int = 0, *, card: Card | None = None, latency: float = 0.001) -> PComm32:
    """``OpenPmacDevice``: a handle to a software card (see :class:`PComm32`).

    Each call makes a new card unless ``card`` is passed, so two handles on
    one card share its state (each handle has its own modal addressing,
    like two host ports).
    """
    return PComm32(device, card=card, latency=latency)
