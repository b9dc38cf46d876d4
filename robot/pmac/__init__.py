"""A software Turbo PMAC motion card with a PComm32-like host API.

Host programs drive :class:`PComm32` (from :func:`open_pmac_device`) with
the card's online command language, exactly as they would drive the card;
time is simulated in whole servo cycles and advances only when asked (or by
the per-transaction ``latency``), so runs are deterministic.

>>> pmac = open_pmac_device(0, latency=0.0)
>>> pmac.command("I119=1 #1J=1000")
[]
>>> pmac.advance(0.5) > 0
True
>>> pmac.command("#1P")
['1000']

Layers, one module each: :mod:`~robot.pmac.pcomm` (host link),
:mod:`~robot.pmac.commands` (online commands of a port),
:mod:`~robot.pmac.card` (clock, motors, coordinate systems, trace),
:mod:`~robot.pmac.motion` (coordinate systems and program interpreter),
:mod:`~robot.pmac.program` (statements and bounded buffers),
:mod:`~robot.pmac.profile` (TA/TS blended trajectories),
:mod:`~robot.pmac.motor` (jog, home, kill, abort),
:mod:`~robot.pmac.servo` (PID and plant), :mod:`~robot.pmac.status`
(``?``/``??`` words), :mod:`~robot.pmac.variables` (I/P/Q/M and the
I-variables that matter), :mod:`~robot.pmac.errors` (ERR numbers).
"""

from robot.pmac.card import Card, Trace
from robot.pmac.commands import CommandPort, format_value
from robot.pmac.errors import (
    ERROR_MESSAGES,
    PmacCommandError,
    PmacDeviceError,
    PmacDownloadError,
    PmacValueError,
)
from robot.pmac.pcomm import (
    COMM_ANYERR,
    COMM_BADCKSUM,
    COMM_EOT,
    COMM_ERROR,
    COMM_FAIL,
    COMM_TIMEOUT,
    CommStatus,
    PComm32,
    open_pmac_device,
)
from robot.pmac.program import ProgramMemory, RotaryBuffer, Statement
from robot.pmac.servo import PID, Plant
from robot.pmac.status import cs_status, motor_status, motor_status_bits

__all__ = [
    "open_pmac_device",
    "PComm32",
    "CommStatus",
    "COMM_EOT",
    "COMM_TIMEOUT",
    "COMM_BADCKSUM",
    "COMM_ERROR",
    "COMM_FAIL",
    "COMM_ANYERR",
    "Card",
    "Trace",
    "Plant",
    "PID",
    "CommandPort",
    "format_value",
    "ProgramMemory",
    "RotaryBuffer",
    "Statement",
    "motor_status",
    "motor_status_bits",
    "cs_status",
    "ERROR_MESSAGES",
    "PmacCommandError",
    "PmacDownloadError",
    "PmacDeviceError",
    "PmacValueError",
]
