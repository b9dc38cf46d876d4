"""The ``cpn`` command line: :mod:`.main` builds the parser and runs a
subcommand, one module each (:mod:`.report`, :mod:`.simulate`,
:mod:`.export`).  ``python -m analysis.cli`` is the same as ``cpn``.
"""

from .main import *  # noqa: F403
from .main import __all__ as _main

__all__ = list(_main)
