"""Writing output files without ever destroying what was there.

:func:`write_atomic` writes through a temporary file in the target's folder
and ``os.replace``: an interrupted or failed write leaves the previous file
intact, the new file keeps the old one's permissions, a symbolic link stays a
link (its target is written), and the temporary file is removed on an error,
on Ctrl-C and on SIGTERM.  A temporary file left by a killed process
(SIGKILL) is removed by the next write to the same target.
:func:`check_output_path` checks a path *before* the work whose result goes
there, so that a missing folder or an unwritable device is reported at once
instead of after an hour of exploration.

>>> import os, tempfile
>>> d = tempfile.mkdtemp()
>>> path = os.path.join(d, "report.txt")
>>> write_atomic(path, "first")
>>> os.chmod(path, 0o640)
>>> write_atomic(path, "second")
>>> open(path).read(), oct(os.stat(path).st_mode & 0o777)
('second', '0o640')
>>> check_output_path(os.path.join(d, "no", "such", "folder.txt"))   # doctest: +ELLIPSIS
Traceback (most recent call last):
...
cpn.files.OutputPathError: output file '.../no/such/folder.txt': the folder '.../no/such' does not exist
"""

from __future__ import annotations

import errno
import os
import signal
import stat
import tempfile
import threading
from collections.abc import Iterable
from typing import Any

from .errors import CPNError

__all__ = ["write_atomic", "check_output_path", "OutputPathError"]


class OutputPathError(CPNError, OSError):
    """An output path that cannot be written (checked before the work)."""

    def __str__(self) -> str:  # OSError's str would add "[Errno ...]" in front
        return str(self.args[0]) if self.args else ""


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def check_output_path(path: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (),
                      what: str = "output file") -> str:
    """Check that *path* can be written, before any work is done; return it.

    Raises :class:`OutputPathError` (a :class:`cpn.CPNError` and an
    ``OSError``) when *path* is empty, is a folder, lies in a folder that does
    not exist or cannot be written, is a file that cannot be written, is a
    device that refuses writes (``/dev/full``), or is one of *inputs* (the
    model being read: a report must never overwrite it).
    """
    raw = os.fspath(path)
    if not raw:
        raise OutputPathError(f"{what} '': expected a file name")
    shown = f"{what} {raw!r}"
    for inp in inputs:
        if inp and os.path.exists(os.fspath(inp)) and os.path.exists(raw) and _same_file(raw, os.fspath(inp)):
            raise OutputPathError(f"{shown} is the model being read ({os.fspath(inp)!r}); choose another file")
    real = os.path.realpath(raw)
    if os.path.isdir(real):
        raise OutputPathError(f"{shown} is a folder, expected a file name")
    if os.path.exists(real) and not os.path.isfile(real):
        # a device or a pipe: it is written directly; a zero-length write shows whether it takes data
        try:
            fd = os.open(real, os.O_WRONLY | os.O_NONBLOCK)
        except OSError as e:
            raise OutputPathError(f"{shown} cannot be opened for writing: {e.strerror}") from None
        try:
            os.write(fd, b"")
        except BlockingIOError:
            pass
        except OSError as e:
            raise OutputPathError(f"{shown} refuses writes: {e.strerror}") from None
        finally:
            os.close(fd)
        return raw
    folder = os.path.dirname(real) or "."
    if not os.path.isdir(folder):
        missing = os.path.dirname(os.path.abspath(raw))
        raise OutputPathError(f"{shown}: the folder {missing!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputPathError(f"{shown}: the folder {folder!r} is not writable")
    if os.path.exists(real) and not os.access(real, os.W_OK):
        raise OutputPathError(f"{shown} is not writable")
    return raw


def _temp_prefix(target: str) -> str:
    return f".{os.path.basename(target)}.cpn-"


def _remove_stale(folder: str, target: str) -> None:
    """Remove temporary files for *target* left by processes that no longer run."""
    prefix = _temp_prefix(target)
    try:
        names = [n for n in os.listdir(folder) if n.startswith(prefix) and n.endswith(".tmp")]
    except OSError:
        return
    for name in names:
        pid_text = name[len(prefix):].split("-", 1)[0]
        if not pid_text.isdigit():
            continue
        pid = int(pid_text)
        if pid == os.getpid():
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            try:
                os.unlink(os.path.join(folder, name))
            except OSError:
                pass
        except (PermissionError, OverflowError, OSError):
            continue


class _Terminated(BaseException):
    """SIGTERM arrived during a write: the temporary file is removed, then the signal is re-raised."""


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write *data* (text, written as UTF-8, or bytes) to *path* atomically.

    The data go to a temporary file in the same folder, which is flushed,
    given the old file's permissions (or ``0666 & ~umask`` for a new file) and
    moved over *path* with ``os.replace``.  A symbolic link is followed: its
    target is replaced and the link stays.  A path that exists and is not a
    regular file (``/dev/null``, a pipe, a terminal) is written to directly:
    replacing it would destroy a device.
    """
    raw = os.fspath(path)
    blob = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    target = os.path.realpath(raw) if os.path.islink(raw) else raw
    if os.path.exists(target) and not os.path.isfile(target):
        with open(target, "wb") as f:
            f.write(blob)
        return
    if os.path.isfile(target):
        mode = stat.S_IMODE(os.stat(target).st_mode)
    else:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    folder = os.path.dirname(os.path.abspath(target))
    _remove_stale(folder, target)
    fd, tmp = tempfile.mkstemp(prefix=f"{_temp_prefix(target)}{os.getpid()}-", suffix=".tmp", dir=folder)
    previous = _catch_sigterm()
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(blob)
            f.flush()
            try:
                os.fsync(f.fileno())
            except OSError as e:  # pragma: no cover - file systems without fsync
                if e.errno not in (errno.EINVAL, errno.ENOTSUP):
                    raise
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, _Terminated):
            _release_sigterm(previous)
            previous = None
            os.kill(os.getpid(), signal.SIGTERM)  # now with the handler the caller had
        raise
    finally:
        _release_sigterm(previous)


_NOT_SET: Any = object()


def _catch_sigterm() -> Any:
    """While a temporary file exists, SIGTERM (when nobody else handles it) first removes it."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGTERM"):
        return _NOT_SET
    try:
        current = signal.getsignal(signal.SIGTERM)
        if current is not signal.SIG_DFL:
            return _NOT_SET  # the program handles SIGTERM itself (the cpn CLI raises KeyboardInterrupt)

        def handler(signum: int, frame: Any) -> None:
            raise _Terminated

        signal.signal(signal.SIGTERM, handler)
        return current
    except (ValueError, OSError):  # pragma: no cover - not the main interpreter
        return _NOT_SET


def _release_sigterm(previous: Any) -> None:
    if previous is not None and previous is not _NOT_SET:
        signal.signal(signal.SIGTERM, previous)
