"""The errors of reductions, and the names of the report sections a reduction may preserve."""

from __future__ import annotations

from cpn.errors import CPNError

__all__ = ["SECTIONS", "ReductionError", "ReductionRefused"]

#: the names of the report sections a reduction may preserve (``Reduction.preserves``)
SECTIONS = ("statistics", "boundedness", "home", "dead markings", "dead transitions", "live transitions",
            "fairness")


class ReductionError(CPNError, ValueError):
    """A reduction asked for a net or with options it cannot handle."""


class ReductionRefused(CPNError, ValueError):
    """A report section or formula that the reduction of a state space does not preserve."""
