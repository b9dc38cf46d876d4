"""Replications, Student t, confidence intervals and the report renderings."""

from __future__ import annotations

import csv
import io
import json

import pytest

from analysis.performance.render import plot_monitors, render_csv, render_html, render_json, render_text, write_report
from analysis.performance.replications import confidence_interval, performance_report, replicate, t_cdf, t_quantile
from cpn.monitors import CountTransitionOccurrences, DataCollection, MarkingSize
from cpn.simulator import Simulator

# (p, df, t) from standard tables (R: qt(p, df))
T_TABLE = [
    (0.95, 1, 6.313751515), (0.975, 1, 12.70620474), (0.995, 1, 63.65674116),
    (0.95, 2, 2.919985580), (0.975, 5, 2.570581836), (0.995, 5, 4.032142984),
    (0.975, 10, 2.228138852), (0.95, 30, 1.697260887), (0.995, 29, 2.756385904),
    (0.975, 100, 1.983971519), (0.975, 1e7, 1.959964222), (0.9, 4, 1.533206274),
]


@pytest.mark.parametrize("p,df,t", T_TABLE)
def test_t_quantile_table(p, df, t):
    assert t_quantile(p, df) == pytest.approx(t, rel=1e-8)
    assert t_quantile(1 - p, df) == pytest.approx(-t, rel=1e-8)
    assert t_cdf(t, df) == pytest.approx(p, abs=1e-10)


def test_t_quantile_errors():
    assert t_quantile(0.5, 3) == 0.0
    with pytest.raises(ValueError):
        t_quantile(1.0, 3)
    with pytest.raises(ValueError):
        t_quantile(0.9, 0)


def test_confidence_interval_by_hand():
    ci = confidence_interval([2.0, 4.0, 4.0, 6.0], 0.95)
    # mean 4, s = sqrt(8/3), half width t(0.975, 3) * s / 2
    assert ci.mean == 4.0
    assert ci.half_width == pytest.approx(3.182446305 * (8 / 3) ** 0.5 / 2)
    assert (ci.low, ci.high) == (ci.mean - ci.half_width, ci.mean + ci.half_width)
    assert confidence_interval([1.0], 0.9).n == 1


def _mons(net):
    return [CountTransitionOccurrences("Tick"), DataCollection("n", lambda be, s: be["n"], transitions="Tick",
                                                                timed=True)]


def test_replications_reproducible_and_independent():
    from models.classic import timed_protocol as tp

    a = replicate(tp.net, 4, tp.monitors, seed=3, until=2000)
    b = replicate(tp.net, 4, tp.monitors, seed=3, until=2000)
    assert a.values == b.values and a.n == 4 and not a.partial
    times = a.values["SuccessfulReceptionTime"]["last"]
    assert len(set(times)) > 1  # the runs differ
    rep = performance_report(a)
    m = rep.monitor("DuplicateReceptions")
    assert set(m.intervals["average"]) == {0.90, 0.95, 0.99}
    w90, w95, w99 = (m.intervals["average"][lv].half_width for lv in (0.90, 0.95, 0.99))
    assert w90 <= w95 <= w99


def test_deterministic_replications_have_zero_width(nets):
    reps = replicate(nets.ticker, 3, _mons, seed=1)
    rep = performance_report(reps)
    m = rep.monitor("n")
    assert m.statistics["average"] == pytest.approx(8 / 6)
    assert m.intervals["average"][0.95].half_width == 0.0


def test_renderings(tmp_path, nets):
    net = nets.ticker()
    sim = Simulator(net, seed=0, monitors=_mons(net))
    sim.run()
    single = performance_report(sim)
    text = render_text(single)
    assert "Count_trans_occur_Tick" in text and "PARTIAL" not in text
    reps = performance_report(replicate(nets.ticker, 3, _mons, seed=2))
    rows = list(csv.DictReader(io.StringIO(render_csv(reps))))
    row = next(r for r in rows if r["monitor"] == "n" and r["statistic"] == "average")
    assert float(row["value"]) == pytest.approx(8 / 6) and row["ci95"] == "0.0" and row["runs"] == "3"
    data = json.loads(render_json(reps))
    assert data["runs"] == 3 and data["monitors"][1]["name"] == "n"
    assert "95" in data["monitors"][1]["intervals"]["average"]
    html = render_html(reps)
    assert html.startswith("<!DOCTYPE html>") and "±95%" in html
    for ext in ("txt", "csv", "json", "html"):
        write_report(reps, tmp_path / f"r.{ext}")
        assert (tmp_path / f"r.{ext}").stat().st_size > 100
    with pytest.raises(ValueError, match="extension"):
        write_report(reps, tmp_path / "r.doc")
    plot_monitors(single, tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_partial_is_marked(nets):
    net = nets.ticker()
    sim = Simulator(net, seed=0, monitors=[MarkingSize("C")])
    sim.run()
    rep = performance_report(sim, partial=True)
    assert "PARTIAL" in render_text(rep) and json.loads(render_json(rep))["partial"] is True
    assert "PARTIAL" in render_html(rep)
