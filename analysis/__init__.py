"""Analysis over compiled nets: state spaces, SCC graphs, the standard report,
queries, CTL, reports, drawings, performance statistics, partitioned exploration.

Everything here is a free function over a :class:`cpn.Net` or a
:class:`StateSpace` (networkx style); the names below are re-exported from
:mod:`analysis.explore.statespace`, :mod:`analysis.explore.scc`, :mod:`analysis.report`,
:mod:`analysis.logic.queries`, :mod:`analysis.report.render_text`,
:mod:`analysis.report.render_json`, :mod:`analysis.logic.ctl`, :mod:`analysis.report.html`,
:mod:`analysis.report.draw`, :mod:`analysis.report.export`, :mod:`analysis.performance`,
:mod:`analysis.explore.partitioned` and :mod:`analysis.explore.partitioned.ray_backend`.  CPN Tools' query
functions under their own names (``ListDeadMarkings``, ``PredAllNodes``, ...)
are in :mod:`analysis.cpntools` (``docs/queries.md``).  Heavy libraries
(matplotlib, ray) are imported only when used.
"""

from .logic.ctl import CTLError, CTLResult, check, parse
from .explore.partitioned import distributed_state_space
from .report.draw import net_svg, show_net, show_state_space, state_space_svg
from .report.export import scc_to_networkx, to_dot, to_networkx
from .report.html import render_html, write_html
from .explore.partitioned import ModelSpec, PartitionedResult, partitioned_state_space
from .performance.replications import (
    ConfidenceInterval,
    PerformanceReport,
    Replications,
    confidence_interval,
    performance_report,
    replicate,
)

from .logic.queries import (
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
from . import cpntools
from .logic import ctl, queries
from .report.render_json import render_json, report_dict
from .report.render_text import render_text
from .report.sections import (
    Boundedness,
    FairnessProperties,
    HomeProperties,
    LivenessProperties,
    Statistics,
    boundedness,
    fairness,
    home_properties,
    liveness,
    statistics,
)
from .explore.scc import SCCGraph, scc_graph
from .report.standard import StandardReport, standard_report
from .explore import StateSpace, state_space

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
    *queries.__all__,
    # CTL
    "check",
    "parse",
    "CTLResult",
    "CTLError",
    # reports, drawings, exports
    "render_html",
    "write_html",
    "net_svg",
    "state_space_svg",
    "show_net",
    "show_state_space",
    "to_networkx",
    "scc_to_networkx",
    "to_dot",
    # performance
    "replicate",
    "Replications",
    "performance_report",
    "PerformanceReport",
    "confidence_interval",
    "ConfidenceInterval",
    # partitioned and distributed exploration
    "partitioned_state_space",
    "distributed_state_space",
    "ModelSpec",
    "PartitionedResult",
]
