"""Atomic file writes for :mod:`robot` (which may not import :mod:`cpn`).

The same rules as :func:`cpn.files.write_atomic`: a temporary file in the
target's folder, flushed, given the old file's permissions (or ``0666 &
~umask``) and moved over the target; a symbolic link stays a link; the
temporary file goes on an error, on Ctrl-C and on SIGTERM.

>>> import os, tempfile
>>> p = os.path.join(tempfile.mkdtemp(), "t.json")
>>> write_atomic(p, "{}")
>>> os.chmod(p, 0o644); write_atomic(p, "[]")
>>> open(p).read(), oct(os.stat(p).st_mode & 0o777)
('[]', '0o644')
"""

from __future__ import annotations

import os
import signal
import stat
import tempfile
import threading
from typing import Any

__all__ = ["write_atomic"]


class _Terminated(BaseException):
    """SIGTERM during a write."""


def write_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write *text* (UTF-8) to *path* through a temporary file and ``os.replace``."""
    raw = os.fspath(path)
    target = os.path.realpath(raw) if os.path.islink(raw) else raw
    if os.path.isfile(target):
        mode = stat.S_IMODE(os.stat(target).st_mode)
    else:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    folder = os.path.dirname(os.path.abspath(target))
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(target)}.", suffix=".tmp", dir=folder)
    previous = _catch_sigterm()
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, _Terminated):
            _release(previous)
            previous = None
            os.kill(os.getpid(), signal.SIGTERM)
        raise
    finally:
        _release(previous)


def _catch_sigterm() -> Any:
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGTERM"):
        return None
    try:
        if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
            return None

        def handler(signum: int, frame: Any) -> None:
            raise _Terminated

        signal.signal(signal.SIGTERM, handler)
        return signal.SIG_DFL
    except (ValueError, OSError):  # pragma: no cover
        return None


def _release(previous: Any) -> None:
    if previous is not None:
        signal.signal(signal.SIGTERM, previous)
