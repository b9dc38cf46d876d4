"""The standard report and everything that renders a state space.

* :mod:`.sections` -- CPN Tools' standard report sections as data, one
  function each (statistics, boundedness, home, liveness, fairness);
* :mod:`.properties` -- checked CTL properties as a report shows them;
* :mod:`.standard` -- :class:`StandardReport`, all sections in one value,
  and :func:`standard_report`;
* :mod:`.render_text`, :mod:`.render_json`, :mod:`.html` -- its renderings;
* :mod:`.draw` -- SVG drawings of nets, modules, state spaces and SCC graphs;
* :mod:`.export` -- networkx graphs and Graphviz dot text.
"""

from .properties import checked, property_decisions, property_evidence, property_name
from .sections import *  # noqa: F403
from .sections import __all__ as _sections
from .standard import StandardReport, standard_report

__all__ = [*_sections, "StandardReport", "standard_report", "property_evidence", "property_name",
           "property_decisions", "checked"]
