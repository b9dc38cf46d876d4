"""CPN Tools' standard report: its five sections and checked properties in one value.

:func:`standard_report` computes every section (:mod:`.sections`) of a state space;
the :class:`StandardReport` renders itself as text, JSON or HTML (:mod:`.render_text`,
:mod:`.render_json`, :mod:`.html`).  A reduced state space's report comes from its
reduction (:meth:`analysis.reduce.Reduction.report`): the sections it preserves, the
others refused."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..explore.statespace import StateSpace
from . import html, render_json, render_text
from .properties import checked
from .sections import (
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

__all__ = ['StandardReport', 'standard_report']


@dataclass(frozen=True)
class StandardReport:
    """The five sections of CPN Tools' standard report (and checked properties, if any)."""

    net_name: str
    statistics: Statistics
    boundedness: Boundedness
    home: HomeProperties
    liveness: LivenessProperties
    fairness: FairnessProperties
    properties: tuple[Any, ...] = field(default=())

    def text(self, **kwargs: Any) -> str:
        """The report as CPN Tools' text (:func:`analysis.report.render_text.render_text`); ``print(report)`` too."""
        return render_text.render_text(self, **kwargs)

    def json(self, indent: int | None = 2) -> str:
        """The report as a JSON document (:func:`analysis.report.render_json.render_json`)."""
        return render_json.render_json(self, indent=indent)

    def to_dict(self) -> dict[str, Any]:
        """The report as plain JSON-ready data (:func:`analysis.report.render_json.report_dict`)."""
        return render_json.report_dict(self)

    def html(self, ss: StateSpace, **kwargs: Any) -> str:
        """The report as one self-contained HTML page (:func:`analysis.report.html.render_html`)."""
        return html.render_html(self, ss, **kwargs)

    def __str__(self) -> str:
        return self.text()


def standard_report(ss: StateSpace, properties: Any = ()) -> StandardReport:
    """All five sections of the standard report for *ss*.

    *properties* (optional) are shown in every rendering of the report: checked
    results (:func:`analysis.logic.ctl.check`), formulas or formula texts (checked
    here), or a mapping ``{name: result, formula or text}`` that names them.
    """
    if getattr(ss, "reduction", None) is not None:  # the reduced report: preserved sections only
        return ss.reduction.report(ss, properties)  # type: ignore[no-any-return]
    properties = checked(properties, ss)
    return StandardReport(
        ss.net.name,
        statistics(ss),
        boundedness(ss),
        home_properties(ss),
        liveness(ss),
        fairness(ss),
        tuple(properties),
    )

