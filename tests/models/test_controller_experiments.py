"""The paper's experiments (models/controller/experiments.py)."""

from __future__ import annotations

import pytest

from models.controller import experiments as ex


def test_acceleration_follows_the_set_value_then_saturates_below_the_plant_maximum():
    r = ex.accelerations(set_values=(100.0, 600.0), axes=("L",))
    low, high = r.actual["L"]
    assert low == pytest.approx(100.0, rel=0.05)                     # headroom: actual = set
    assert 0.95 * ex.PAPER_MAX_ACCEL["L"] < high <= 1.01 * ex.PAPER_MAX_ACCEL["L"]   # saturated
    assert "max reached" in r.text()


def test_calibration_reduces_the_positioning_error():
    r = ex.calibration(pairs=40)
    assert r.after.mean() < r.before.mean() / 20
    for name, err in r.true_errors.items():
        assert r.identified[name] == pytest.approx(err, abs=0.01)
    assert "positioning error before" in r.text()


def test_usage():
    assert ex.main([]) == 2 and ex.main(["nope"]) == 2


@pytest.mark.slow
def test_line_arc_node_and_executed_errors(tmp_path):
    r = ex.line_arc()
    for k in ("line", "arc"):
        assert r.node[k].max() < 1e-6                                   # IK then FK: exact
        assert 0 < r.executed[k].max() < 0.5                            # the card follows within 0.5 mm
    assert ex.main(["line_arc", str(tmp_path)]) == 0 and (tmp_path / "line_arc.png").exists()


@pytest.mark.slow
def test_cycle_runs_cpn_simulate_with_replications(tmp_path):
    r = ex.cycle(replications=3, outdir=str(tmp_path))
    assert (tmp_path / "cycle.json").exists()
    mean, hw = r.measures["round trip (us) [average]"]
    assert 4_000 < mean < 40_000 and hw > 0                            # stochastic: a real interval
    assert r.measures["underrun [sum]"][0] == 0
    # a marginal link: the buffer starves now and then, the joint cycle stretches
    m = ex.cycle(replications=3, latency_us=ex.MARGINAL_LATENCY_US, outdir=str(tmp_path)).measures
    assert (tmp_path / "cycle_3ms.json").exists()
    assert m["underrun [sum]"][0] > 0 and m["joint cycle (us) [average]"][0] > 8_000
    assert m["Cartesian cycle (us) [average]"][0] == pytest.approx(r.measures["Cartesian cycle (us) [average]"][0])
