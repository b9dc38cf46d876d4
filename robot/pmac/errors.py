"""Errors of the software PMAC, with the card's ``ERRnnn`` numbers.

The card answers a rejected command with ``<BELL>ERRnnn<CR>`` (when I6 is 1
or 3).  Inside the package a rejected command raises
:class:`PmacCommandError`, which carries that number; the host link
(:mod:`robot.pmac.pcomm`) turns it back into the reply text and a
``COMM_ERROR`` status.  The numbers and meanings are those of the Turbo PMAC
Software Reference; :data:`ERROR_MESSAGES` lists the ones this model raises.

>>> e = PmacCommandError(3, "#1J?")
>>> e.code, str(e)
(3, "ERR003 data error or unrecognized command: '#1J?'")
>>> isinstance(e, RuntimeError)
True
"""

from __future__ import annotations

from robot.errors import PmacError

__all__ = [
    "ERROR_MESSAGES",
    "PmacCommandError",
    "PmacDownloadError",
    "PmacDeviceError",
    "PmacValueError",
]

#: Turbo PMAC error numbers used by this model and what each means.
ERROR_MESSAGES: dict[int, str] = {
    1: "command not allowed during program execution",
    3: "data error or unrecognized command",
    5: "command not allowed unless buffer is open",
    6: "no room in buffer for command",
    7: "buffer already in use",
    11: "previous move not completed",
    12: "a motor in the coordinate system is open-loop",
    14: "no motors in the coordinate system",
    15: "not pointing to valid program buffer",
}


class PmacCommandError(PmacError):
    """A command the card rejects with ``ERRnnn``.

    Parameters
    ----------
    code : int
        The Turbo PMAC error number (a key of :data:`ERROR_MESSAGES`).
    command : str
        The offending command text, quoted in the message.
    detail : str, optional
        What exactly was wrong, appended to the message.
    """

    def __init__(self, code: int, command: str = "", detail: str = "") -> None:
        self.code = int(code)
        self.command = command
        self.detail = detail
        text = f"ERR{self.code:03d} {ERROR_MESSAGES.get(self.code, 'error')}"
        if command:
            shown = command if len(command) <= 60 else f"{command[:50]}...({len(command)} characters)"
            text += f": {shown!r}"
        if detail:
            text += f" ({detail})"
        super().__init__(text)

    @property
    def reply(self) -> str:
        """The card's reply text, ``'\\x07ERRnnn\\r'``."""
        return f"\x07ERR{self.code:03d}\r"


class PmacDownloadError(PmacCommandError):
    """A line of a downloaded file that the card rejected.

    ``line`` is the 1-based line number in the file.
    """

    def __init__(self, code: int, command: str, line: int, detail: str = "") -> None:
        self.line = int(line)
        extra = f"line {line}" + (f", {detail}" if detail else "")
        super().__init__(code, command, extra)


class PmacDeviceError(PmacError, ConnectionError):
    """Use of a closed or unknown PComm32 device handle."""


class PmacValueError(PmacError, ValueError):
    """A Python-level argument out of range (not a card reply)."""
