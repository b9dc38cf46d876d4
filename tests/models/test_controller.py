"""Tests of the robot-controller model (models/controller)."""

from __future__ import annotations

import pytest

from analysis import dead_markings, standard_report, state_space, upper_integer_bound
from analysis.ctl import check
from models.controller import VERIFY, net
from models.controller.context import RobotContext
from models.controller.properties import BUFFER, FINISHED, UNSAFE, properties

MODULES = ["HMI", "Parameters", "Kinematics", "Teach", "Interpolation", "Safety", "Communication", "PMAC"]


@pytest.fixture(scope="module")
def verified():
    n = net()
    return n, state_space(n)


def test_builds_and_flattens_with_instance_names():
    n = net()
    labels = {t.name.split("'")[0] for t in n.transitions}
    assert labels == set(MODULES)
    names = {p.name for p in n.places}
    for name in ("Top'Operator Cmd 1", "Top'To PMAC 1", "PMAC'Buffer 1", "PMAC'Unsafe 1",
                 "HMI'Finished 1", "Communication'Pending 1"):
        assert name in names
    assert n.transition("PMAC'Execute").name == "PMAC'Execute 1"


def test_verification_state_space(verified):
    n, ss = verified
    assert ss.status == "Full"
    assert 1_000 <= ss.num_nodes <= 50_000
    fin = n.place_index(FINISHED)
    dead = dead_markings(ss)
    assert dead and all(ss.state(d).marking[fin] for d in dead)   # only designated terminal markings
    assert upper_integer_bound(ss, BUFFER) <= VERIFY.buffer_size
    assert upper_integer_bound(ss, UNSAFE) == 0
    report = standard_report(ss)
    assert report.boundedness.integer[BUFFER][0] <= VERIFY.buffer_size
    assert "PMAC'Execute 1" not in report.liveness.dead_transitions


@pytest.mark.parametrize("name", list(properties(VERIFY.buffer_size)))
def test_verification_properties(verified, name):
    _, ss = verified
    assert check(ss, properties(VERIFY.buffer_size)[name]).holds


def _replay(n, path):
    s = n.initial_state
    for be in path:
        s = n.fire(s, be)
    return s


@pytest.mark.parametrize("fault, prop", [("lost_ack", "terminal"), ("lost_ack", "acknowledged"),
                                         ("no_safety", "safe"), ("buffer_overflow", "buffer")])
def test_fault_variant_is_caught(fault, prop):
    n = net(fault=fault)
    ss = state_space(n)
    assert ss.status == "Full"
    r = check(ss, properties(VERIFY.buffer_size)[prop])
    assert not r.holds and r.path
    end = _replay(n, r.path)
    assert end == ss.state(r.nodes[-1])
    if fault == "lost_ack":
        assert not n.enabled(end) and not n.tokens(end, FINISHED)
        assert n.tokens(end, "Communication'Pending 1")
    elif fault == "no_safety":
        assert n.tokens(end, UNSAFE)
    else:
        assert len(n.tokens(end, BUFFER)) > VERIFY.buffer_size


def test_fault_param_from_cli_string():
    from analysis.loading import load_model, parse_params

    n = load_model("models.controller:net", parse_params(["fault=lost_ack"]))
    assert all(t.label != "Communication'Timeout" for t in n.transitions)


def test_real_robot_code_rejects_unreachable_and_unsafe(verified):
    n, ss = verified
    ctx = RobotContext(VERIFY)
    assert ctx.ik_point(3, VERIFY.home_q) is None                 # out of reach
    assert ctx.check((64.63, 79.93, 137.0, 84.56)).startswith("joint limit")
    log = n.place_index("HMI'Log 1")
    texts = set()
    for d in dead_markings(ss):
        texts |= {why for (_, why) in ss.state(d).marking[log].distinct()}
    assert any(t.startswith("unreachable") for t in texts)
    assert any("joint limit" in t for t in texts)                 # the jog beyond +-50 deg
    assert any(t.startswith("unsafe: workspace") for t in texts)  # below the table
    assert "done" in texts


def test_timed_simulation_cycle_times():
    from models.controller.monitors import measures, replicate, simulate

    m = measures(simulate(seed=3))
    assert m.cycle_mean_cart == pytest.approx(35_000, rel=0.02)
    assert m.cycle_mean_joint == pytest.approx(8_000, rel=0.05)
    assert m.underruns == 0 and m.buffer_max <= 8
    runs = replicate(3, seed=5)
    from analysis.performance import confidence_interval

    ci = confidence_interval([r.cycle_mean_cart for r in runs], 0.95)
    assert ci.mean == pytest.approx(35_000, rel=0.02)


def test_what_if_latency_underruns_grow():
    from models.controller.monitors import plot_what_if, what_if_latency

    w = what_if_latency([1_000, 8_000], replications=2)
    assert w.underruns[0][0] == 0 and w.underruns[1][0] > 0
    fig = plot_what_if(w)
    assert len(fig.axes) == 2


def test_swap_a_module():
    from models.controller import communication

    def no_loss(config, ctx):
        return communication.module(config.replace(max_losses=0), ctx)

    n = net(modules={"Communication": no_loss})
    ss = state_space(n)
    assert ss.status == "Full" and check(ss, properties()["acknowledged"]).holds
