"""Tests of the robot-controller model (models/controller)."""

from __future__ import annotations

import pytest

from analysis import dead_markings, standard_report, state_space, upper_integer_bound
from analysis.logic.ctl import check
from models.controller import EARLY, LOSSY, TIMED, VERIFY, net
from models.controller.context import RobotContext
from models.controller.properties import AF_NAMES, BUFFER, FINISHED, PENDING, UNSAFE, properties, request_ids

MODULES = ["HMI", "System", "Parameters", "Kinematics", "Teach", "Interpolation", "Safety", "Communication",
           "PMAC"]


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


@pytest.mark.parametrize("name", list(properties(VERIFY)))
def test_verification_properties(verified, name):
    n, ss = verified
    assert n.properties == properties(VERIFY)
    assert check(ss, n.properties[name]).holds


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
    r = check(ss, n.properties[prop])
    assert not r.holds and r.path
    end = _replay(n, r.path)
    assert end == ss.state(r.nodes[-1])
    if fault == "lost_ack":
        assert not n.enabled(end) and not n.tokens(end, FINISHED)
        assert n.tokens(end, "Communication'Pending 1")
    elif fault == "no_safety":
        assert n.tokens(end, UNSAFE)
        assert not any(t.name == "Safety'Reject 1" for t in n.transitions)
    else:
        assert len(n.tokens(end, BUFFER)) > VERIFY.buffer_size


# each system-management / parameter-setting property, its seeded fault, and what the end of the
# counterexample shows (the observer place or the state the property is about)
SYSTEM_FAULTS = [
    ("no_homing_check", "homed_motion", lambda n, s: n.tokens(s, "PMAC'Unhomed Motion 1")),
    ("no_mode_check", "mode_motion", lambda n, s: n.tokens(s, "Interpolation'Wrong Mode 1")),
    ("no_interlock", "fault_stop", lambda n, s: "estop" in n.tokens(s, "PMAC'Faulted 1")),
    ("no_fault_latch", "fault_latched", lambda n, s: not n.enabled(s)
     and "" in n.tokens(s, "System'Fault Latch 1") and "" not in n.tokens(s, "PMAC'Faulted 1")),
    ("no_param_check", "params_checked", lambda n, s: n.tokens(s, "PMAC'Bad Parameter 1")),
    ("no_kill", "shutdown", lambda n, s: n.tokens(s, FINISHED) and True in n.tokens(s, "PMAC'Amplifiers 1")),
]


_SLOW = ("no_mode_check", "no_fault_latch")   # the two largest runs: -m slow (time budget)


@pytest.mark.parametrize("fault, prop, shows", [
    pytest.param(*case, marks=pytest.mark.slow if case[0] in _SLOW else ()) for case in SYSTEM_FAULTS],
    ids=[f for f, _, _ in SYSTEM_FAULTS])
def test_system_fault_breaks_its_property(fault, prop, shows):
    from models.controller.properties import FAULT_BREAKS

    assert FAULT_BREAKS[prop] == fault
    n = net(fault=fault)
    ss = state_space(n)
    assert ss.status == "Full"
    r = check(ss, n.properties[prop])
    assert not r.holds and r.path
    end = _replay(n, r.path)
    assert end == ss.state(r.nodes[-1])
    assert shows(n, end)
    if fault == "no_interlock":        # the path ends with the segment the faulted card executes
        assert r.path[-1].transition.name == "PMAC'Execute 1"
    others = [p for p in SYSTEM_FAULTS if p[0] != fault]
    for _, other, _ in others:          # each fault breaks its own property, not the others
        assert check(ss, n.properties[other]).holds, other


def test_refusals_and_rejections_in_the_logs(verified):
    n, ss = verified
    log = n.place_index("HMI'Log 1")
    logs = [dict(ss.state(d).marking[log].distinct()) for d in dead_markings(ss)]
    for lg in logs:
        assert len(lg) == len(VERIFY.script)
        assert lg[3] == "refused: not homed"                      # a line before homing
        assert lg[10].startswith("invalid parameter: amax = 5000")  # beyond the hardware
        assert lg[18].startswith("teach file error: broken.json: not valid JSON")   # the corrupt file
        assert lg[21] == "done"                                    # shutdown
    assert any(lg[14] == "refused: mode teach does not allow line" for lg in logs)
    assert any(lg[19] == "refused: fault latched" for lg in logs)  # an E-stop during the jog
    assert all(lg[14] in ("refused: mode teach does not allow line", "refused: fault latched") for lg in logs)


def test_validated_settings_reach_the_planner_and_the_card():
    from models.controller import settings
    from models.controller.config import LIMIT, TOOL, VMAX

    ctx = RobotContext(VERIFY)
    s0 = settings.default(ctx)
    s1 = settings.apply(s0, "set", (VMAX, 30))
    q0, qf = VERIFY.home_q, (4.63, 79.93, 137.0, 84.56)
    fast = ctx.plan("replay", q0, (), (qf,), settings.planning(s0))
    slow = ctx.plan("replay", q0, (), (qf,), settings.planning(s1))
    assert fast[-1][0] == slow[-1][0] == qf
    assert sum(dt for _, dt in slow) > 1.5 * sum(dt for _, dt in fast)      # the lower speed limit is used
    s2 = settings.apply(s0, "set", (LIMIT, 0, 10, 40))
    assert ctx.check_plan(fast, settings.soft_limits(s2)).startswith("joint limit")   # soft limit used
    assert settings.validate(ctx, s0, "set", (TOOL, 151)).startswith("invalid parameter")
    s3 = settings.apply(s0, "set", (TOOL, 50))
    q_tool = ctx.ik_point(1, q0, settings.planning(s3))
    assert q_tool[2] == pytest.approx(qf[2] - 50)                            # the tool shortens d3
    from models.controller.pmac import CardParams

    card = CardParams(ctx.arm.n)
    for kind, arg in (("set", (VMAX, 60)), ("set", (LIMIT, 0, -45, 45)), ("set", (TOOL, 50)), ("param", (80,))):
        assert settings.validate(ctx, s0, kind, arg) is None
        assert card.violation(settings.card_line(ctx, kind, arg)) is None
    for kind, arg in (("set", (VMAX, 500)), ("set", (LIMIT, 0, -60, 45)), ("set", (TOOL, 500))):
        assert settings.validate(ctx, s0, kind, arg) is not None
        assert card.violation(settings.card_line(ctx, kind, arg)) is not None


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
    assert 30_000 <= m.cycle_mean_cart <= 35_000           # path.segment_times: at most the period
    assert m.cycle_mean_joint == pytest.approx(8_000, rel=0.05)
    assert m.underruns == 0 and m.buffer_max <= 8
    runs = replicate(3, seed=5)
    from analysis.performance.replications import confidence_interval

    ci = confidence_interval([r.cycle_mean_cart for r in runs], 0.95)
    assert ci.mean == pytest.approx(m.cycle_mean_cart, rel=1e-9)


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


@pytest.fixture(scope="module")
def lossy():
    n = net(max_losses=None)
    return n, state_space(n)


def test_unbounded_losses_have_cycles_and_home_properties(lossy):
    n, ss = lossy
    assert ss.status == "Full" and 500 <= ss.num_nodes <= 5_000
    assert n.properties == properties(LOSSY) and not set(AF_NAMES) & set(n.properties)
    for name, formula in n.properties.items():
        assert check(ss, formula).holds, name
    # without fairness every AF property fails on a lasso that loses the message forever
    for name in AF_NAMES:
        r = check(ss, properties(VERIFY)[name])
        assert not r.holds and r.loop is not None, name
        cycle = {be.transition.name for be in r.path[r.loop:]}
        assert cycle & {"Communication'Lose Request 1", "Communication'Lose Response 1"}
        assert _replay(n, r.path) == ss.state(r.nodes[-1])
    fair = standard_report(ss).fairness.per_transition
    assert fair["Communication'Deliver Request 1"] != "Fair"     # not fair: it may be starved by losses


def test_unbounded_losses_without_retransmission_fail_home_properties():
    n = net(max_losses=None, fault="lost_ack")
    ss = state_space(n)
    for name in ("can_finish", "can_ack", "terminal"):
        r = check(ss, n.properties[name])
        assert not r.holds and r.path, name
    end = _replay(n, check(ss, n.properties["can_ack"]).path)
    assert n.tokens(end, PENDING)


def test_request_ids_cover_every_pending_request(lossy):
    n, ss = lossy
    pend = n.place_index(PENDING)
    seen = set()
    for node in range(1, ss.num_nodes + 1):
        seen |= set(ss.state(node).marking[pend].distinct())
    assert seen and seen <= set(request_ids(LOSSY))


def test_premature_timeout_exercises_duplicates():
    n = net(preset="early")
    ss = state_space(n)
    assert ss.status == "Full" and ss.num_nodes <= 20_000
    assert "stored_once" in n.properties
    for name, formula in n.properties.items():
        assert check(ss, formula).holds, name
    dead = standard_report(ss).liveness.dead_transitions
    for t in ("Communication'Discard Duplicate 1", "Communication'Premature Timeout 1", "PMAC'Drop Stale 1",
              "PMAC'Answer Duplicate 1"):
        assert t not in dead, t


def test_naive_duplicate_detection_stores_a_segment_twice():
    n = net(preset="early", fault="naive_dedup")
    ss = state_space(n)
    r = check(ss, n.properties["stored_once"])
    assert not r.holds and r.path
    end = _replay(n, r.path)
    stored = n.tokens(end, "PMAC'Stored 1")
    assert any(stored.count(x) >= 2 for x in stored.distinct())


def test_card_check_is_independent_of_the_host_check():
    import cpn
    from models.controller.pmac import CardCheck
    from models.controller.top import build

    ctx = RobotContext(VERIFY)
    card = CardCheck(VERIFY)
    for q in [(64.63, 79.93, 137.0, 84.56), (4.63, 79.93, 200.0, 84.56), (44.23, 75.83, 87.0, 60.07),
              VERIFY.home_q]:
        assert (card.violation(q) is None) == (ctx.check(q) is None)
    # a host whose safety oracle approves everything: the card still flags the unsafe jog
    ctx.check = lambda q, *limits: None
    n = cpn.Net(build(VERIFY, ctx))
    ss = state_space(n)
    assert upper_integer_bound(ss, UNSAFE) >= 1


LINE_AB, JOG = 6, 16        # command numbers in VERIFY_SCRIPT


def test_jog_after_a_fault_and_recovery_starts_from_home(verified):
    n, ss = verified
    assert VERIFY.script[LINE_AB - 1] == ("line", (1,)) and VERIFY.script[JOG - 1][0] == "jog"
    log = n.place_index("HMI'Log 1")
    logs = [dict(ss.state(d).marking[log].distinct()) for d in dead_markings(ss)]
    after_fault = [lg for lg in logs if lg[LINE_AB].startswith("fault")]
    causes = {lg[LINE_AB] for lg in after_fault}
    assert causes == {"fault: following error", "fault: estop"}
    assert all(lg[LINE_AB + 1] == "done" and lg[JOG] == "done" for lg in after_fault)   # reset; 44.23 deg: safe
    assert any(lg[LINE_AB] == "done" and "joint limit" in lg[JOG] for lg in logs)  # from B: 64.63 deg


def test_pmac_lines_are_fixed_point_and_parse():
    from robot.pmac.program import parse_program_line

    ctx = RobotContext(VERIFY)
    line = ctx.pmac_line((0.00001, 1e-7, 120.5, 100000.0), 8)
    assert "e" not in line.lower() and line == "TM0.008X0Y0Z120.5A100000"
    parse_program_line(line, 0)
    assert ctx.move_time_us(line) == 8


def test_segment_times_come_from_the_planner():
    import math

    from robot.path import line_path

    ctx = RobotContext(VERIFY)
    q0 = VERIFY.home_q
    segs = ctx.plan("line", q0, (1,), ())
    path = line_path(ctx.arm.fkine(ctx.to_model(q0)), ctx.point_pose(1), step=VERIFY.step_mm,
                     period=VERIFY.cart_period_us / 1e6)
    assert [dt for _, dt in segs] == [int(round(t * 1e6)) for t in path.segment_times]
    assert all(dt <= VERIFY.cart_period_us for _, dt in segs) and not math.isclose(segs[0][1], 35_000)


def test_speed_override_is_applied_by_the_card():
    from models.controller.monitors import measures, simulate

    def cycle(v):
        cfg = TIMED.replace(script=(("power", ()), ("home", ()), ("mode", (1,)), ("param", (v,)), ("line", (1,))))
        return measures(simulate(net(config=cfg), seed=1)).cycle_mean_cart

    assert cycle(50) == pytest.approx(2 * cycle(100), rel=0.01)


def test_timer_starts_at_send():
    from models.controller.monitors import simulate

    log = simulate(net(timed=True, early_timeout=True, retransmits=3), seed=2)
    sent = {}
    fired = []
    for e in log:
        name, b = e.binding_element.transition.name, e.binding_element.binding
        if name == "Communication'Send 1":
            sent[(b["c"], b["k"])] = int(e.time)
        elif name == "Communication'Premature Timeout 1":
            fired.append(int(e.time) - sent[(b["c"], b["k"])])
    assert fired and all(d == TIMED.timeout_us for d in fired)


def test_mean_ci_drops_missing_values():
    import math

    from models.controller.monitors import mean_ci

    r = mean_ci([2.0, math.nan, 4.0, float("inf")])
    assert r.mean == 3.0 and r.n == 2 and r.missing == 2
    assert math.isnan(mean_ci([math.nan]).mean) and mean_ci([math.nan]).missing == 1


def test_teach_files_are_real_robot_teach_files(verified):
    import os

    from robot.teach import load

    n, ss = verified
    f_place = n.place_index("Teach'File 1")
    names = {name for d in dead_markings(ss) for name, _ in ss.state(d).marking[f_place].distinct()}
    assert names and all(name.startswith("taught-") for name in names)   # the corrupt load kept the file
    # the replay's goal is what the file on disk holds (robot.teach.load)
    from models.controller.context import RobotContext
    from models.controller.teach import TeachFiles

    files = TeachFiles(RobotContext(VERIFY))
    name = files.record(((4.63, 79.93, 137.0, 84.56),))
    prog = load(os.path.join(files.directory, name))
    assert prog.joints == 4 and files.read(name) == ((4.63, 79.93, 137.0, 84.56),)
    errors = {f: files.error(f) for f in VERIFY.teach_files}
    assert errors["cycle.json"] is None and len(files.read("cycle.json")) == 2
    assert "not valid JSON" in errors["broken.json"]
    assert "6 joints, but the arm has 4" in errors["other_arm.json"]
    assert errors["beyond_limits.json"].startswith("teach file error: beyond_limits.json")


def test_loading_teach_files_in_a_run():
    from models.controller.config import REPLAY
    from models.controller.monitors import simulate

    script = (("power", ()), ("home", ()), ("mode", (REPLAY,)), ("load", (0,)), ("load", (2,)),
              ("load", (3,)), ("replay", ()), ("shutdown", ()))
    log = simulate(net(config=VERIFY.replace(script=script, estop=False, following_error=False)), seed=1)
    res = {e.binding_element.binding["c"]: e.binding_element.binding["why"] for e in log
           if e.binding_element.transition.name == "HMI'Complete 1"}
    assert res[4] == "done" and res[5].startswith("teach file error") and res[6].startswith("teach file error")
    assert res[7] == "done"                      # replays cycle.json: the bad loads kept it
