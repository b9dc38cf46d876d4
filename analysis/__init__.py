"""Analysis over compiled nets: state spaces, SCC graphs, the standard report, queries.

Everything here is a free function over a :class:`cpn.Net` or a
:class:`StateSpace` (networkx style); the names below are re-exported from
:mod:`analysis.statespace`, :mod:`analysis.scc`, :mod:`analysis.report`,
:mod:`analysis.queries`, :mod:`analysis.render_text` and
:mod:`analysis.render_json`.
"""

from .queries import (
    NoPathError,
    dead_markings,
    home_markings,
    is_home_marking,
    lower_integer_bound,
    lower_multiset_bound,
    nodes_in_path,
    reachable,
    replay,
    search_arcs,
    search_nodes,
    shortest_path,
    upper_integer_bound,
    upper_multiset_bound,
)
from .render_json import render_json, report_dict
from .render_text import render_text
from .report import (
    Boundedness,
    FairnessProperties,
    HomeProperties,
    LivenessProperties,
    StandardReport,
    Statistics,
    boundedness,
    fairness,
    home_properties,
    liveness,
    standard_report,
    statistics,
)
from .scc import SCCGraph, scc_graph
from .statespace import StateSpace, state_space

__all__ = [
    # exploration
    "state_space",
    "StateSpace",
    "scc_graph",
    "SCCGraph",
    # the standard report
    "standard_report",
    "StandardReport",
    "statistics",
    "boundedness",
    "home_properties",
    "liveness",
    "fairness",
    "Statistics",
    "Boundedness",
    "HomeProperties",
    "LivenessProperties",
    "FairnessProperties",
    "render_text",
    "render_json",
    "report_dict",
    # queries
    "reachable",
    "search_nodes",
    "search_arcs",
    "upper_integer_bound",
    "lower_integer_bound",
    "upper_multiset_bound",
    "lower_multiset_bound",
    "home_markings",
    "is_home_marking",
    "dead_markings",
    "shortest_path",
    "nodes_in_path",
    "replay",
    "NoPathError",
]
