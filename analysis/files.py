"""Writing output files without ever destroying what was there.

>>> import os, tempfile
>>> d = tempfile.mkdtemp()
>>> path = os.path.join(d, "report.txt")
>>> write_atomic(path, "first")
>>> write_atomic(path, "second")
>>> open(path).read()
'second'
"""

from __future__ import annotations

import os
import tempfile

__all__ = ["write_atomic"]


def write_atomic(path: str | os.PathLike, text: str) -> None:
    """Write *text* to *path* via a temporary file in the same folder and ``os.replace``.

    An interrupted or failed write leaves the previous file intact.  The new
    file gets the old file's permissions, or the usual ``0666 & ~umask`` for a
    new file.  A path that exists and is not a regular file (``/dev/null``, a
    pipe, a terminal) is written to directly: replacing it would destroy a
    device.
    """
    path = os.fspath(path)
    if os.path.exists(path) and not os.path.isfile(path):
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        return
    if os.path.isfile(path):
        mode = os.stat(path).st_mode & 0o7777
    else:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".cpn-", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
