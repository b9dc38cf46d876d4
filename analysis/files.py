"""Writing output files without ever destroying what was there.

The functions live in :mod:`cpn.files` (the engine's file formats use them
too); they are re-exported here for the reports and the command line.

>>> import os, tempfile
>>> d = tempfile.mkdtemp()
>>> path = os.path.join(d, "report.txt")
>>> write_atomic(path, "first")
>>> write_atomic(path, "second")
>>> open(path).read()
'second'
"""

from __future__ import annotations

from cpn.files import OutputPathError, check_output_path, write_atomic

__all__ = ["write_atomic", "check_output_path", "OutputPathError"]
