"""Questions asked of a state space: CTL and the query functions.

* :mod:`.formulas` -- CTL formulas as immutable values, their builders and
  :func:`parse`;
* :mod:`.parser` -- the tokenizer and recursive-descent parser of their text;
* :mod:`.errors` -- CTL's errors;
* :mod:`.ctl` -- the model checker, with witnesses and counterexamples;
* :mod:`.queries` -- the standard query functions (dead markings, bounds,
  paths, searches); CPN Tools' names for them (``ListDeadMarkings``, ...)
  are in :mod:`analysis.cpntools`.
"""

from . import queries
from .ctl import CTLError, CTLResult, check, parse
from .queries import *  # noqa: F403  (the query functions, listed in queries.__all__)

__all__ = ["check", "parse", "CTLResult", "CTLError", "queries", *queries.__all__]
