"""CTL model checking over a state space, with ASK-CTL's semantics.

Formulas (see :mod:`analysis.logic.formulas` and ``docs/ctl.md``) are evaluated
over the nodes and arcs of a :class:`~analysis.explore.statespace.StateSpace`.  Every
operator is one linear pass over the compact arc arrays (backward breadth-first
search for ``EU``/``EF``, counting for ``AU``/``AF``, pruning for ``EG``): no
recursion over the graph, ``O(nodes + arcs)`` per subformula.

**Paths are maximal** (as in ASK-CTL, Christensen & Mortensen, *Design/CPN
ASK-CTL Manual*): a path either goes on forever or ends in a dead marking.
So in a dead marking ``EX f`` is false, ``AX f`` is true (``FORALL_NEXT`` is
``NOT EXIST_NEXT NOT``), ``AF f`` and ``A[g U f]`` hold only if ``f`` holds
there, and ``EG f`` holds exactly when ``f`` holds there (the one-node path is
maximal).  In a Partial space the nodes that were not expanded have no arcs
and are treated like dead ends for the temporal operators (``dead`` itself is
true only of expanded nodes without arcs); the result says ``partial=True``.

>>> import cpn
>>> from analysis.explore import state_space
>>> top = cpn.Module("M")
>>> a = top.place("A", cpn.UNIT, init=[()]); b = top.place("B", cpn.UNIT)
>>> t = top.transition("T")
>>> _ = top.arc(a, t, None); _ = top.arc(t, b, None)
>>> ss = state_space(cpn.Net(top))
>>> r = check(ss, "AG not dead")
>>> r.holds, r.kind, r.nodes, r.path
(False, 'counterexample', [1, 2], [(M'T 1, <>)])
>>> check(ss, 'EF marked("B") and AF dead').holds
True
>>> check(ss, AX(FALSE), node=2).holds   # a dead marking: AX is vacuously true
True
>>> r = check(ss, 'forall v in {0, 1}: AG tokens("B") <= v', name="at most v")
>>> r.holds, r.instance, r.nodes
(False, {'v': 0}, [1, 2])
>>> print(r.describe().splitlines()[1])
  fails for v = 0: AG (tokens("B") <= 0)
>>> check(ss, 'EF marked("C")')
Traceback (most recent call last):
...
analysis.logic.errors.CTLNameError: CTL formula EF marked("C"): net M has no place 'C' (place instances: M'A 1, M'B 1)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .checker import ModelChecker
from .results import CTLResult, Decision
from . import formulas
from .formulas import *  # noqa: F403  (the formula language, re-exported: ctl.AG, ctl.marked, ...)
from .formulas import as_formula, parse

__all__ = ["check", "satisfying", "CTLResult", "Decision", "ModelChecker", *formulas.__all__]





























# --------------------------------------------------------------------------- entry points
def check(ss: Any, formula: Any, predicates: Mapping[str, Any] | None = None, node: int = 1,
          name: str | None = None, domains: Mapping[str, Any] | None = None) -> CTLResult:
    """Check a CTL formula in a node (the initial marking by default).

    Parameters
    ----------
    ss : StateSpace
    formula : Formula, str or callable
        A formula object, a formula text (``docs/ctl.md``) or a node predicate.
    predicates : mapping, optional
        Meanings of identifiers used in the text (formula, text or callable).
    node : int
        The node to check in.
    name : str, optional
        The property's name, carried by the result into every report.
    domains : mapping, optional
        Values of the domains that ``forall``/``exists`` name (a finite colour
        set or an iterable of values), looked up before the net's colour sets.

    Returns
    -------
    CTLResult
        ``holds`` and, where one path explains the answer, a witness or
        counterexample path replayable with ``net.fire``.
    """
    if isinstance(formula, str):
        formula = parse(formula)
    if getattr(ss, "reduction", None) is not None:  # refuse what the reduction does not preserve
        ss.reduction.require_formula(ss, as_formula(formula), predicates, node)
    return ModelChecker(ss, predicates, domains).check(formula, node, name=name)


def satisfying(ss: Any, formula: Any, predicates: Mapping[str, Any] | None = None,
               domains: Mapping[str, Any] | None = None) -> list[int]:
    """The nodes in which *formula* holds (ASK-CTL's ``eval_node`` over every node)."""
    if isinstance(formula, str):
        formula = parse(formula)
    if getattr(ss, "reduction", None) is not None:
        raise ss.reduction.refuse("the set of nodes satisfying a formula (satisfying())")
    sat = ModelChecker(ss, predicates, domains).sat(as_formula(formula))
    return [int(i) for i in np.flatnonzero(sat)]

