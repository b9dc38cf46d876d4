"""Renderings of a :class:`~analysis.performance.PerformanceReport`:
text, CSV, JSON and HTML, plus matplotlib plots of monitor data over model
time (Agg backend, imported only when plotting).

:func:`write_report` picks the format from the file extension (``.txt``,
``.csv``, ``.json``, ``.html``).  A partial result (Ctrl-C) is marked in
every format.  Columns for replications: the mean of the statistic over the
runs and the half width of its 90/95/99 % confidence interval.
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
import os
from typing import Any

from ..files import write_atomic
from .replications import PerformanceError, PerformanceReport

__all__ = ["render_text", "render_csv", "render_json", "render_html", "write_report", "plot_monitors", "FORMATS"]

FORMATS = {".txt": "text", ".csv": "csv", ".json": "json", ".html": "html", ".htm": "html"}


def _fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _rows(report: PerformanceReport) -> list[dict[str, Any]]:
    """One row per (monitor, statistic)."""
    rows = []
    for m in report.monitors:
        for stat, value in m.statistics.items():
            row: dict[str, Any] = {"monitor": m.name, "kind": m.kind, "timed": m.timed, "statistic": stat,
                                   "value": value}
            for lv in report.levels:
                ci = m.intervals.get(stat, {}).get(lv)
                row[f"ci{int(round(lv * 100))}"] = None if ci is None or math.isnan(ci.half_width) else ci.half_width
            rows.append(row)
    return rows


def _header(report: PerformanceReport) -> list[str]:
    lines = [f"Performance report: {report.net_name}"]
    if report.partial:
        lines.append("*** PARTIAL RESULT: the simulation was interrupted ***")
    lines.append(f"Runs: {report.runs}   Seed: {report.seed}")
    if report.results:
        r = report.results[0] if report.runs == 1 else None
        if r is not None:
            lines.append(f"Steps: {r.total_steps}   Model time: {r.time}   Stop: {r.reason}"
                         + (f" ({r.breakpoint})" if r.breakpoint else ""))
        else:
            steps = [x.total_steps for x in report.results]
            lines.append(f"Steps per run: {min(steps)}..{max(steps)}")
    return lines


def render_text(report: PerformanceReport) -> str:
    """A plain-text report: one table per monitor."""
    lines = _header(report)
    cis = [f"ci{int(round(lv * 100))}" for lv in report.levels]
    for m in report.monitors:
        lines.append("")
        lines.append(f"{m.name}  ({m.kind}{', timed' if m.timed else ''})")
        head = f"  {'statistic':14} {'value' if not report.replicated else 'mean':>14}"
        if report.replicated:
            head += "".join(f" {'±' + c[2:] + '%':>12}" for c in cis)
        lines.append(head)
        for row in (r for r in _rows(report) if r["monitor"] == m.name):
            line = f"  {row['statistic']:14} {_fmt(row['value']):>14}"
            if report.replicated:
                line += "".join(f" {_fmt(row[c]):>12}" for c in cis)
            lines.append(line)
    return "\n".join(lines) + "\n"


def render_csv(report: PerformanceReport) -> str:
    """CSV: ``monitor,kind,timed,statistic,value,ci90,ci95,ci99`` (a first
    comment-free ``partial`` column marks interrupted runs)."""
    buf = io.StringIO()
    cis = [f"ci{int(round(lv * 100))}" for lv in report.levels]
    w = csv.writer(buf)
    w.writerow(["monitor", "kind", "timed", "statistic", "value", *cis, "runs", "partial"])
    for row in _rows(report):
        w.writerow([row["monitor"], row["kind"], row["timed"], row["statistic"],
                    "" if row["value"] is None else row["value"],
                    *["" if row[c] is None else row[c] for c in cis], report.runs, report.partial])
    return buf.getvalue()


def _jsonable(v: Any) -> Any:
    if isinstance(v, float) and (math.isnan(v) or math.isinf(v)):
        return None
    if isinstance(v, (int, float, str, bool)) or v is None:
        return v
    return str(v)


def render_json(report: PerformanceReport) -> str:
    """JSON: ``{"net", "runs", "seed", "partial", "runs_detail", "monitors":
    [{"name", "kind", "timed", "statistics": {...}, "intervals": {stat:
    {"95": [low, high]}}}]}``."""
    out = {
        "net": report.net_name,
        "runs": report.runs,
        "seed": _jsonable(report.seed),
        "partial": report.partial,
        "runs_detail": [{"steps": r.total_steps, "time": _jsonable(r.time), "reason": r.reason,
                         "breakpoint": r.breakpoint} for r in report.results],
        "monitors": [
            {
                "name": m.name,
                "kind": m.kind,
                "timed": m.timed,
                "statistics": {k: _jsonable(v) for k, v in m.statistics.items()},
                "intervals": {
                    s: {str(int(round(lv * 100))): [_jsonable(ci.low), _jsonable(ci.high)] for lv, ci in d.items()}
                    for s, d in m.intervals.items()
                },
            }
            for m in report.monitors
        ],
    }
    return json.dumps(out, indent=2)


def render_html(report: PerformanceReport) -> str:
    """A self-contained HTML page with one table per monitor."""
    e = html.escape
    cis = [f"ci{int(round(lv * 100))}" for lv in report.levels]
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'>",
             f"<title>Performance report: {e(report.net_name)}</title>",
             "<style>body{font-family:sans-serif}table{border-collapse:collapse;margin-bottom:1em}"
             "td,th{border:1px solid #999;padding:2px 8px;text-align:right}th{background:#eee}"
             ".partial{color:#b00;font-weight:bold}</style></head><body>"]
    head = _header(report)
    parts.append(f"<h1>{e(head[0])}</h1>")
    for line in head[1:]:
        cls = " class='partial'" if "PARTIAL" in line else ""
        parts.append(f"<p{cls}>{e(line)}</p>")
    for m in report.monitors:
        parts.append(f"<h2>{e(m.name)} <small>({e(m.kind)}{', timed' if m.timed else ''})</small></h2><table>")
        cols = ["statistic", "mean" if report.replicated else "value"] + (
            [f"±{c[2:]}%" for c in cis] if report.replicated else [])
        parts.append("<tr>" + "".join(f"<th>{e(c)}</th>" for c in cols) + "</tr>")
        for row in (r for r in _rows(report) if r["monitor"] == m.name):
            cells = [row["statistic"], _fmt(row["value"])] + ([_fmt(row[c]) for c in cis] if report.replicated else [])
            parts.append("<tr>" + "".join(f"<td>{e(c)}</td>" for c in cells) + "</tr>")
        parts.append("</table>")
    parts.append("</body></html>")
    return "\n".join(parts)


_RENDER = {"text": render_text, "csv": render_csv, "json": render_json, "html": render_html}


def write_report(report: PerformanceReport, path: str | os.PathLike) -> str:
    """Write *report* to *path* in the format of its extension; returns the format."""
    ext = os.path.splitext(os.fspath(path))[1].lower()
    fmt = FORMATS.get(ext)
    if fmt is None:
        raise PerformanceError(f"report path {os.fspath(path)!r}: unknown extension {ext!r}; use one of {sorted(FORMATS)}")
    write_atomic(path, _RENDER[fmt](report))
    return fmt


def plot_monitors(report: PerformanceReport, path: str | os.PathLike | None = None,
                  monitors: list[str] | None = None, run: int = 0) -> Any:
    """Plot the observed values of each monitor over model time (one axis per
    monitor, run *run*; timed monitors as steps).  Saves to *path* if given;
    returns the matplotlib figure.  Uses the Agg backend when none is set."""
    from matplotlib.figure import Figure  # no pyplot: leaves the user's backend alone

    chosen = [m for m in report.monitors if (monitors is None or m.name in monitors) and m.series
              and run < len(m.series) and m.series[run][0]]
    fig = Figure(figsize=(8, 2.2 * max(len(chosen), 1)))
    axes = fig.subplots(max(len(chosen), 1), 1, squeeze=False)
    for ax, m in zip(axes[:, 0], chosen):
        times, values = m.series[run]
        if m.timed:
            ax.step(times, values, where="post")
        else:
            ax.plot(times, values, ".", markersize=3)
        ax.set_title(m.name, fontsize=9)
        ax.set_xlabel("model time")
    if not chosen:
        axes[0, 0].set_title("no monitor data")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
    return fig
