"""State-space reductions that say what they preserve.

``analysis.state_space(net, reduce=...)`` explores a reduced state space:

* ``"stubborn"`` -- partial-order reduction with stubborn sets
  (:mod:`analysis.reduce.stubborn`).  Plain, it keeps the dead markings;
  ``Stubborn(properties=[...])`` keeps the verdicts of those formulas (LTL
  without next over their places: visible places and the cycle proviso).
* ``"symmetry"`` -- the quotient by colour permutations
  (:mod:`analysis.reduce.symmetry`): one canonical representative per orbit,
  with the orbit sizes summed into the full node and arc counts.
* ``"sweep"`` -- the sweep-line (:mod:`analysis.reduce.sweep`): exploration
  in order of a progress measure (model time by default) that forgets the
  states behind it, keeping the dead markings and the bounds.

Combinations are joined with ``+`` (``"stubborn+symmetry"``) or given as a
tuple of strings and specs.  The result records a :class:`Reduction`
(``ss.reduction``); what it does not preserve is refused
(:class:`ReductionRefused`).

>>> from analysis import state_space
>>> from models.classic.philosophers import coloured
>>> ss = state_space(coloured(5), reduce="stubborn")
>>> full = state_space(coloured(5))
>>> ss.num_nodes < full.num_nodes, len(ss.dead_markings()) == len(full.dead_markings())
(True, True)
>>> ss.reduction.preserves
('dead markings',)
"""

from __future__ import annotations

from .base import Reduction, ReductionError, ReductionRefused, require, require_formula
from .explore import Stubborn, Sweep, Symmetry, reduced_state_space, specs

__all__ = [
    "Reduction",
    "ReductionError",
    "ReductionRefused",
    "Stubborn",
    "Symmetry",
    "Sweep",
    "reduced_state_space",
    "require",
    "require_formula",
    "specs",
]
