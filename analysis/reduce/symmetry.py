"""Symmetry reduction: not built yet (issue 15, part 3).

The plan, for whoever builds it: candidate groups are the permutations of
colour sets declared symmetric (``colours.index(..., symmetric=True)``) and
of the MCC's enumeration sorts; a group is *checked* on the net's
unfolding (each generator must map the set of binding elements, with their
pre-sets and effects, onto itself: the full symmetric group by a
transposition and the n-cycle, else the rotations by the n-cycle alone),
so that a wrong declaration cannot change a verdict.  States are made
canonical by sorting each permuted value's profile (its tokens with the
value replaced by a placeholder) for the full group, or by the least of
the n rotations; the orbit size follows from the profile multiplicities
(or the distinct rotations), so the report gives the quotient and the
full counts.  Counterexamples are lifted by replaying the path and
permuting each binding element by the permutation that made its source
canonical.
"""

from __future__ import annotations

from typing import Any

from .base import ReductionError

__all__ = ["SymmetrySystem"]


class SymmetrySystem:
    def __init__(self, system: Any, colour_sets: Any = None) -> None:
        raise ReductionError(
            f"symmetry reduction is not available yet (net {getattr(system, 'name', system)!r}); "
            f"use reduce='stubborn' for dead markings, or explore the full state space")
