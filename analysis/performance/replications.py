"""Performance analysis: replications, confidence intervals, report data.

:func:`replicate` runs *N* independent simulations with seeds derived by
:meth:`numpy.random.SeedSequence.spawn` from one seed, each with fresh
monitors, and collects every statistic of every data-collection monitor.
:func:`confidence_interval` gives Student-t intervals (90, 95, 99 % by
default); :func:`t_quantile` is numpy/stdlib-only (inverse of the regularized
incomplete beta function by bisection).  :func:`performance_report` turns a
single run or replications into a :class:`PerformanceReport`, which
:mod:`analysis.performance.render` renders as text, CSV, JSON and HTML.

>>> round(t_quantile(0.975, 10), 4)
2.2281
>>> ci = confidence_interval([1.0, 2.0, 3.0, 4.0], 0.95)
>>> round(ci.mean, 3), round(ci.half_width, 3)
(2.5, 2.054)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import cpn
from cpn.monitors import STATISTICS, TIMED_STATISTICS
from cpn.errors import CPNError
from cpn.simulator import RunResult, Simulator

__all__ = [
    "PerformanceError",
    "t_quantile",
    "t_cdf",
    "confidence_interval",
    "ConfidenceInterval",
    "Replications",
    "replicate",
    "PerformanceReport",
    "MonitorSummary",
    "performance_report",
    "LEVELS",
]


class PerformanceError(CPNError, ValueError):
    """Bad arguments to a performance analysis (replications, quantiles, report paths)."""


#: The confidence levels of the performance report.
LEVELS = (0.90, 0.95, 0.99)


# ----------------------------------------------------------------------
# Student t


def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the incomplete beta function (Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 400):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        de = d * c
        h *= de
        if abs(de - 1.0) < 1e-15:
            break
    return h


def _betainc(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    lbt = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(lbt) * _betacf(a, b, x) / a
    return 1.0 - math.exp(lbt) * _betacf(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """The Student t distribution function with *df* degrees of freedom."""
    x = df / (df + t * t)
    tail = 0.5 * _betainc(df / 2.0, 0.5, x)
    return 1.0 - tail if t > 0 else tail


def t_quantile(p: float, df: float) -> float:
    """The *p* quantile of Student's t with *df* degrees of freedom.

    >>> round(t_quantile(0.95, 1), 4), round(t_quantile(0.995, 5), 4)
    (6.3138, 4.0321)
    """
    if not 0.0 < p < 1.0:
        raise PerformanceError(f"t_quantile: p must be in (0, 1), got {p!r}")
    if not df > 0:
        raise PerformanceError(f"t_quantile: degrees of freedom must be positive, got {df!r}")
    if p == 0.5:
        return 0.0
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    lo, hi = 0.0, 1.0
    while t_cdf(hi, df) < p:
        lo, hi = hi, hi * 2.0
        if hi > 1e12:
            return math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * max(1.0, hi):
            break
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class ConfidenceInterval:
    """``mean ± half_width`` at ``level`` from ``n`` values."""

    mean: float
    half_width: float
    level: float
    n: int

    @property
    def low(self) -> float:
        return self.mean - self.half_width

    @property
    def high(self) -> float:
        return self.mean + self.half_width

    def __str__(self) -> str:
        return f"{self.mean:.6g} ± {self.half_width:.6g} ({self.level:.0%}, n={self.n})"


def confidence_interval(values: Sequence[float], level: float = 0.95) -> ConfidenceInterval:
    """The Student-t confidence interval of the mean of *values* (half width
    ``t_{(1+level)/2, n-1} * s / sqrt(n)``; NaN below two values).

    Runs without a value (``None`` or NaN, e.g. a monitor that observed
    nothing) are left out; ``n`` says how many values were used.

    >>> confidence_interval([1.0, 2.0, float("nan"), None]).n
    2
    """
    x = np.asarray([v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))],
                   dtype=float)
    n = int(x.size)
    if n == 0:
        return ConfidenceInterval(math.nan, math.nan, level, 0)
    mean = float(x.mean())
    if n < 2:
        return ConfidenceInterval(mean, math.nan, level, n)
    s = float(x.std(ddof=1))
    return ConfidenceInterval(mean, t_quantile((1.0 + level) / 2.0, n - 1) * s / math.sqrt(n), level, n)


# ----------------------------------------------------------------------
# replications


@dataclass
class Replications:
    """The outcome of :func:`replicate`.

    ``values[monitor][statistic]`` is the list of that statistic over the
    runs (``None`` where a run had no value); ``results`` the
    :class:`~cpn.simulator.RunResult` of each run; ``series[monitor]`` the
    (times, values) of each run; ``partial`` is true when Ctrl-C cut the
    replications short.
    """

    net_name: str
    seed: Any
    requested: int
    results: list[RunResult] = field(default_factory=list)
    values: dict[str, dict[str, list]] = field(default_factory=dict)
    timed: dict[str, bool] = field(default_factory=dict)
    kinds: dict[str, str] = field(default_factory=dict)
    series: dict[str, list[tuple[tuple, tuple]]] = field(default_factory=dict)
    partial: bool = False

    @property
    def n(self) -> int:
        return len(self.results)

    def confidence_intervals(self, monitor: str, statistic: str = "average",
                             levels: Iterable[float] = LEVELS) -> dict[float, ConfidenceInterval]:
        vals = self.values[monitor][statistic]
        return {lv: confidence_interval(vals, lv) for lv in levels}


def _collect(reps: Replications, sim: Simulator) -> None:
    for m in sim.monitors:
        st = m.statistics
        if st is None:
            continue
        names = TIMED_STATISTICS if st.timed else STATISTICS
        d = reps.values.setdefault(m.name, {s: [] for s in names})
        for s in names:
            d.setdefault(s, []).append(getattr(st, s))
        reps.timed[m.name] = st.timed
        reps.kinds[m.name] = m.kind
        reps.series.setdefault(m.name, []).append((st.times, st.values))


def replicate(
    model: cpn.Net | Callable[[], cpn.Net],
    n: int,
    monitors: Callable[[cpn.Net], Iterable[Any]] | None = None,
    seed: int | None = None,
    steps: int | None = None,
    until: Any = None,
    policy: str = "binding",
    progress: bool = False,
) -> Replications:
    """Run *n* independent simulations.

    *model* is a net or a function returning one; *monitors* a function
    ``net -> monitors`` called for every run (monitors keep state, so each run
    needs fresh ones).  Run *i* uses the *i*-th child of
    ``SeedSequence(seed).spawn(n)``: the same seed gives the same
    replications.  Each run stops at *steps*, *until*, a breakpoint or a dead
    marking.  ``progress=True`` shows a tqdm bar.  Ctrl-C stops after the
    current run and marks the result ``partial``.
    """
    if not isinstance(n, int) or n < 1:
        raise PerformanceError(f"replicate: n must be a positive int, got {n!r}")
    if steps is None and until is None and monitors is None:
        raise PerformanceError("replicate: give steps, until or monitors with a breakpoint, or the runs may not end")
    ss = np.random.SeedSequence(seed)
    children = ss.spawn(n)
    net = model if isinstance(model, cpn.Net) else None
    reps = Replications((net or model()).name if net is not None else "", ss.entropy, n)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, unit="run", desc="replications")
    try:
        for child in children:
            the_net = net if net is not None else model()  # type: ignore[operator]
            reps.net_name = the_net.name
            sim = Simulator(the_net, seed=child, monitors=monitors(the_net) if monitors else (), policy=policy)
            r = sim.run(steps=steps, until=until)
            reps.results.append(r)
            _collect(reps, sim)
            if bar is not None:
                bar.update(1)
            if r.interrupted:
                reps.partial = True
                break
    except KeyboardInterrupt:
        reps.partial = True
    finally:
        if bar is not None:
            bar.close()
    return reps


# ----------------------------------------------------------------------
# report data


@dataclass
class MonitorSummary:
    """One monitor in a performance report.

    ``statistics`` maps a statistic name to its value (single run) or to the
    mean over the replications; ``intervals[statistic][level]`` holds the
    confidence intervals (replications only).
    """

    name: str
    kind: str
    timed: bool
    statistics: dict[str, Any]
    intervals: dict[str, dict[float, ConfidenceInterval]] = field(default_factory=dict)
    series: list[tuple[tuple, tuple]] = field(default_factory=list)


@dataclass
class PerformanceReport:
    """Data of a performance report (see :mod:`analysis.performance.render`)."""

    net_name: str
    runs: int
    seed: Any
    monitors: list[MonitorSummary]
    results: list[RunResult]
    partial: bool = False
    levels: tuple[float, ...] = LEVELS

    @property
    def replicated(self) -> bool:
        return self.runs > 1

    def monitor(self, name: str) -> MonitorSummary:
        for m in self.monitors:
            if m.name == name:
                return m
        raise KeyError(f"no monitor {name!r} in the report; monitors: {[m.name for m in self.monitors]}")


def performance_report(source: Simulator | Replications, levels: Sequence[float] = LEVELS,
                       partial: bool | None = None) -> PerformanceReport:
    """Report data from a finished :class:`~cpn.simulator.Simulator` (one run)
    or from :class:`Replications` (means and confidence intervals of every
    statistic over the runs)."""
    if isinstance(source, Simulator):
        reps = Replications(source.net.name, source.seed, 1)
        reps.results.append(RunResult(source.steps, source.steps, source.state.time, source.state,
                                      "interrupted" if partial else "steps"))
        _collect(reps, source)
        single = True
        part = bool(partial)
    else:
        reps = source
        single = reps.n <= 1
        part = reps.partial if partial is None else partial or reps.partial
    mons = []
    for name, stats in reps.values.items():
        if single:
            values = {s: v[0] if v else None for s, v in stats.items()}
            mons.append(MonitorSummary(name, reps.kinds[name], reps.timed[name], values, {}, reps.series[name]))
            continue
        means: dict[str, Any] = {}
        intervals: dict[str, dict[float, ConfidenceInterval]] = {}
        for s, vals in stats.items():
            clean = [v for v in vals if v is not None]
            means[s] = float(np.mean(clean)) if clean else None
            if s in ("first", "start_time"):
                continue
            intervals[s] = {lv: confidence_interval(clean, lv) for lv in levels}
        mons.append(MonitorSummary(name, reps.kinds[name], reps.timed[name], means, intervals, reps.series[name]))
    return PerformanceReport(reps.net_name, reps.n, reps.seed, mons, reps.results, part, tuple(levels))
