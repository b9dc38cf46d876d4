"""numba's cache of this package, kept consistent across its files.

numba keys a function's cached machine code on its own file's timestamp
only, so a kernel that inlines a function of another file keeps its old
code when only that other file changes (numba issue #1833).  Here
:func:`analysis.explore.compiled.stubborn.expand_stubborn` inlines
``kernel._probe`` and ``kernel._entry``, and ``kernel.expand`` inlines
``symmetry._least_image``.  After a ``git pull`` that changed the table's
entry format in ``kernel.py`` alone, the stubborn kernel would write entries
in the old format: a wrong state space, and nothing to say so.

:func:`check` stamps the package's ``__pycache__`` with a digest of the
package's source files that compile kernels and removes numba's files there (``*.nbi``,
``*.nbc``) when the stamp no longer matches, so that every kernel is
compiled afresh.  The package's ``__init__`` calls it before any kernel
loads.  A cache that numba keeps elsewhere (``NUMBA_CACHE_DIR``, or a user
folder for a read-only install) is not touched; a read-only install cannot
change its sources in place.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = (d / "a.py").write_text("njit = 1")
>>> (d / "__pycache__").mkdir(); _ = (d / "__pycache__" / "a.f-1.py311.nbi").write_bytes(b"")
>>> check(d), check(d)          # the first call finds no stamp: it empties the cache
(True, False)
>>> _ = (d / "__pycache__" / "a.f-1.py311.nbi").write_bytes(b"")
>>> _ = (d / "a.py").write_text("njit = 2")
>>> check(d), sorted(p.name for p in (d / "__pycache__").iterdir())
(True, ['numba-sources.sha256'])
"""

from __future__ import annotations

import hashlib
from pathlib import Path

__all__ = ["check", "digest"]

HERE = Path(__file__).resolve().parent
STAMP = "numba-sources.sha256"


def digest(folder: Path = HERE) -> str:
    """A digest of the ``*.py`` files of *folder* that compile machine code
    (names and contents of those that mention ``njit`` or ``intrinsic``), so
    that editing a pure-Python driver does not recompile every kernel."""
    h = hashlib.sha256()
    for f in sorted(folder.glob("*.py")):
        text = f.read_bytes()
        if b"njit" in text or b"intrinsic" in text:
            h.update(f.name.encode() + b"\0")
            h.update(text)
    return h.hexdigest()


def check(folder: Path = HERE) -> bool:
    """Remove numba's cache files in *folder*'s ``__pycache__`` unless its stamp
    matches the sources; returns whether the stamp did not match."""
    cache = folder / "__pycache__"
    want = digest(folder)
    stamp = cache / STAMP
    try:
        if stamp.read_text() == want:
            return False
    except OSError:
        pass
    for f in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
        try:
            f.unlink()
        except OSError:  # another process removed it first, or the folder is read-only
            pass
    try:
        cache.mkdir(exist_ok=True)
        stamp.write_text(want)
    except OSError:  # a read-only folder: numba caches elsewhere, or not at all
        pass
    return True
