"""The answer to a CTL query: verdict, witness or counterexample path, deciding values."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cpn import BindingElement, State

from .formulas import (
    Formula,
    Quantified,
)

__all__ = ['CTLResult', 'Decision']


# --------------------------------------------------------------------------- results
@dataclass
class CTLResult:
    """The answer to one CTL query.

    Attributes
    ----------
    formula : Formula
    holds : bool
        Whether the formula holds in ``node`` (``bool(result)`` is the same).
    node : int
        The node checked (1, the initial marking, by default).
    kind : str or None
        ``"witness"`` (a path showing why it holds), ``"counterexample"``
        (a path showing why it fails) or ``None`` when no single path explains
        the answer (e.g. ``AG p`` holding).
    nodes : list[int]
        The nodes of the path, starting at ``node``.
    path : list[BindingElement]
        The binding elements of the path: firing them one by one with
        ``net.fire`` from ``ss.state(node)`` visits ``nodes`` (see :meth:`replay`).
    loop : int or None
        For a lasso (an infinite path): the index in ``nodes`` where the cycle
        starts; the last node equals ``nodes[loop]``.
    partial : bool
        The state space was Partial: the answer is about the explored part only.
    name : str or None
        The property's name, when it was checked under one (``check(...,
        name=...)``, the properties a net declares).
    decisions : list[Decision]
        For quantified formulas: the values whose instances decide the answer
        (the first failing value of a ``forall``, the first holding value of an
        ``exists``), outermost first; :attr:`instance` merges their values.
    """

    formula: Formula
    holds: bool
    node: int = 1
    kind: str | None = None
    nodes: list[int] = field(default_factory=list)
    path: list[BindingElement] = field(default_factory=list)
    loop: int | None = None
    partial: bool = False
    name: str | None = None
    decisions: list["Decision"] = field(default_factory=list)
    _sat: Any = field(default=None, repr=False, compare=False)
    _ss: Any = field(default=None, repr=False, compare=False)

    def __bool__(self) -> bool:
        return self.holds

    @property
    def instance(self) -> dict[str, Any] | None:
        """The quantified variables' values of the deciding instance (``None`` if no quantifier decided)."""
        if not self.decisions:
            return None
        out: dict[str, Any] = {}
        for d in self.decisions:
            for k, v in d.values.items():
                out.setdefault(k, v)
        return out

    @property
    def satisfying_nodes(self) -> list[int]:
        """All nodes in which the formula holds."""
        return [int(i) for i in np.flatnonzero(self._sat)] if self._sat is not None else []

    def holds_at(self, n: int) -> bool:
        """Whether the formula holds in node *n*."""
        return bool(self._sat[n])

    @property
    def prefix(self) -> list[BindingElement]:
        """For a lasso, the binding elements before the cycle (else the whole path)."""
        return self.path if self.loop is None else self.path[: self.loop]

    @property
    def cycle(self) -> list[BindingElement]:
        """For a lasso, the binding elements of the cycle (else empty)."""
        return [] if self.loop is None else self.path[self.loop:]

    def replay(self, net: Any = None) -> list[State]:
        """Fire :attr:`path` with ``net.fire`` from the state of :attr:`node`; the
        states visited (condensed like the space when it is condensed)."""
        ss = self._ss
        net = net if net is not None else ss.net
        s = ss.state(self.node)
        out = [s]
        cond = getattr(ss, "condensed", False)
        for be in self.path:
            s = net.fire(s, be)
            if cond:
                s = net.condense(s)
            out.append(s)
        return out

    def describe(self) -> str:
        """A text account: the answer and the path, one binding element a line."""
        head = f"{self.formula.pretty()}: {'true' if self.holds else 'false'}"
        if self.name:
            head = f"{self.name}: {head}"
        if self.node != 1:
            head += f" in node {self.node}"
        if self.partial:
            head += " (Partial state space: explored part only)"
        lines = [head]
        for d in self.decisions:
            lines.append("  " + d.describe())
        if self.kind:
            fmt = self._ss.net.format_binding if self._ss is not None else repr
            what = "Witness" if self.kind == "witness" else "Counterexample"
            shape = "lasso" if self.loop is not None else "path"
            lines.append(f"{what} ({shape} of {len(self.path)} steps):")
            lines.append(f"  node {self.nodes[0]}")
            for i, be in enumerate(self.path):
                mark = "   <- cycle starts" if self.loop is not None and i == self.loop else ""
                lines.append(f"  {fmt(be)} -> node {self.nodes[i + 1]}{mark}")
            if self.loop is not None:
                lines.append(f"  (back to node {self.nodes[self.loop]}, repeats forever)")
            elif self.nodes and self._ss is not None and self._ss.out_degree(self.nodes[-1]) == 0:
                last = self.nodes[-1]
                if self._ss.is_expanded(last):
                    lines.append(f"  (node {last} is a dead marking: the path ends)")
                else:
                    lines.append(f"  (node {last} was not explored: the state space is Partial)")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.describe()


@dataclass(frozen=True)
class Decision:
    """One quantifier's deciding instance: ``forall`` failing (``holds=False``)
    or ``exists`` holding for ``values`` in ``node``; ``instance`` is the body
    with the values put in."""

    formula: Quantified
    values: dict[str, Any]
    instance: Formula
    node: int
    holds: bool

    def value_text(self) -> str:
        f = self.formula
        if f.destructure:
            return f"{f.binder()} = ({', '.join(repr(self.values[n]) for n in f.names)})"
        return f"{f.names[0]} = {self.values[f.names[0]]!r}"

    def describe(self) -> str:
        verb = "holds" if self.holds else "fails"
        where = f" in node {self.node}" if self.node != 1 else ""
        return f"{verb} for {self.value_text()}{where}: {self.instance.pretty()}"


@dataclass
class _Evidence:
    arcs: list[int]  # 0-based arc positions
    loop: int | None = None  # index into the node sequence

