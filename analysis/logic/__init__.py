"""Questions asked of a state space: CTL and the query functions.

* :mod:`.formulas` -- CTL formulas as immutable values and their builders;
* :mod:`.parser` -- the text form of formulas (``AG(...)``, ``EF ...``);
* :mod:`.ctl` -- the model checker, with witnesses and counterexamples;
* :mod:`.queries` -- the standard query functions (dead markings, bounds,
  paths, searches); CPN Tools' names for them (``ListDeadMarkings``, ...)
  are in :mod:`analysis.cpntools`.
"""

from . import queries
from .ctl import CTLError, CTLResult, check, parse
from .queries import *  # noqa: F403  (the query functions, listed in queries.__all__)

__all__ = ["check", "parse", "CTLResult", "CTLError", "queries", *queries.__all__]
