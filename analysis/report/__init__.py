"""The standard report and everything that renders a state space.

* :mod:`.sections` -- CPN Tools' standard report as data, one function per
  section (statistics, boundedness, home, liveness, fairness);
* :mod:`.render_text`, :mod:`.render_json`, :mod:`.html` -- its renderings;
* :mod:`.draw` -- SVG drawings of nets, modules, state spaces and SCC graphs;
* :mod:`.export` -- networkx graphs and Graphviz dot text.
"""

from .sections import *  # noqa: F403
from .sections import __all__ as _sections

__all__ = list(_sections)
