"""What a reduction keeps, and the refusal of everything else.

A reduced exploration (:func:`analysis.state_space` with ``reduce=``)
records a :class:`Reduction` on its result (``ss.reduction``): the methods
that ran, the report sections and the kinds of CTL formula whose answers
it preserves, and figures of the run.  Everything else is **refused**:
the report functions (:func:`analysis.boundedness`, ...) and
:func:`analysis.logic.ctl.check` raise :class:`ReductionRefused`, whose message
names the reduction, what was asked and what it does preserve, rather
than answer from the reduced graph.

Sections are named ``"statistics"``, ``"boundedness"``, ``"home"``,
``"dead markings"``, ``"dead transitions"``, ``"live transitions"`` and
``"fairness"``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .errors import SECTIONS, ReductionError, ReductionRefused

__all__ = ["Reduction", "ReductionError", "ReductionRefused", "SECTIONS", "require", "require_formula"]

@dataclass
class Reduction:
    """How a state space was reduced and what its answers are good for.

    Attributes
    ----------
    methods : tuple of str
        ``"stubborn"``, ``"symmetry"``, ``"sweep"``, in the order applied.
    preserves : tuple of str
        The report sections preserved (see :data:`SECTIONS`); answers of
        preserved sections are those of the full state space.
    formulas : str
        The CTL formulas whose verdicts are preserved, in words.
    visible : frozenset of int
        Stubborn sets: the place instances whose markings are kept (the
        atoms of the formulas asked for); ``None`` means all of them.
    info : dict
        Figures of the run (states fully expanded, orbit sizes, ...).
    """

    methods: tuple[str, ...]
    preserves: tuple[str, ...]
    formulas: str
    visible: frozenset[int] | None = None
    proviso: bool = False
    symmetric: bool = False
    info: dict[str, Any] = field(default_factory=dict)
    note: str | None = None

    @property
    def name(self) -> str:
        """The methods, joined as ``reduce=`` takes them (``"stubborn+symmetry"``)."""
        return "+".join(self.methods)

    def describe(self) -> str:
        """One line: the reduction and what it preserves."""
        return (f"{self.title()}; preserves: {', '.join(self.preserves) or 'nothing of the report'}; "
                f"CTL: {self.formulas}")

    def title(self) -> str:
        words = {"stubborn": "stubborn sets", "symmetry": "symmetry", "sweep": "the sweep-line"}
        return "reduced by " + " and ".join(words.get(m, m) for m in self.methods)

    def refuse(self, what: str) -> ReductionRefused:
        return ReductionRefused(
            f"{what} is not preserved by this state space's reduction ({self.title()}); it preserves "
            f"{', '.join(self.preserves) or 'no report section'} and, of CTL, {self.formulas}. Explore "
            f"without reduce= (or with a reduction that keeps it) to get this answer")

    def short(self, what: str) -> str:
        """The refusal of *what* in one sentence, for reports."""
        return (f"by {self.title().removeprefix('reduced by ')}, which keep "
                f"{', '.join(self.preserves) or 'no report section'}; explore without reduce= for {what}")

    def section(self, ss: Any, name: str) -> Any:
        """Report section *name* of the reduced *ss* (:func:`analysis.reduce.report.section`):
        refused unless this reduction preserves it."""
        from .report import section

        return section(ss, name)

    def report(self, ss: Any, properties: Any = ()) -> Any:
        """The report of the reduced *ss*: the sections it preserves, the others refused."""
        from .report import reduced_report

        return reduced_report(ss, properties)

    def require_formula(self, ss: Any, formula: Any, predicates: Any = None, node: int = 1) -> None:
        """Raise :class:`ReductionRefused` if the verdict of CTL *formula* in *node*
        of the reduced *ss* might differ from that in the full state space."""
        from .formulas import refusal

        why = refusal(self, formula, predicates or {}, ss.net, node)
        if why is not None:
            text = formula.pretty() if callable(getattr(formula, "pretty", None)) else str(formula)
            e = self.refuse(f"CTL formula {text} ({why})")
            e.reason = f"{why} ({self.title()})"  # type: ignore[attr-defined]
            raise e

    def require(self, section: str) -> None:
        if section not in SECTIONS:  # pragma: no cover - a programming error
            raise ValueError(f"unknown report section {section!r}; sections are {SECTIONS}")
        if section not in self.preserves:
            raise self.refuse(f"the report section {section!r}")


def require(ss: Any, section: str) -> None:
    """Raise :class:`ReductionRefused` if *ss* is reduced by a reduction that
    does not preserve report section *section*."""
    r = getattr(ss, "reduction", None)
    if r is not None:
        r.require(section)


def require_formula(ss: Any, formula: Any, predicates: Any = None, node: int = 1) -> None:
    """Raise :class:`ReductionRefused` if the verdict of CTL *formula* in *node*
    of the reduced *ss* might differ from that in the full state space."""
    r = getattr(ss, "reduction", None)
    if r is not None:
        r.require_formula(ss, formula, predicates, node)
