"""The PMAC card's own cycle (models/controller/cardcycle.py): servo interrupts, PID, PLC scan."""

from __future__ import annotations

import pytest

from models.controller import CARD, net
from models.controller.context import RobotContext
from models.controller.cardcycle import COUNTS, GAINS, servo_period_us, tick_time
from models.controller.monitors import measures, simulate

SERVO = "Card Cycle'Servo Cycle 1"
HOLD = "Card Cycle'Servo Hold 1"


def _results(log):
    return {e.binding_element.binding["c"]: e.binding_element.binding["why"] for e in log
            if e.binding_element.transition.name == "HMI'Complete 1"}


@pytest.fixture(scope="module")
def card_run():
    n = net(preset="card")
    return n, simulate(n, seed=1)


def test_card_cycle_runs_the_line_with_the_servo_loop(card_run):
    n, log = card_run
    assert set(_results(log).values()) == {"done"} and len(_results(log)) == len(CARD.script)
    ticks = [e for e in log if e.binding_element.transition.name in (SERVO, HOLD)]
    n_of = [e.binding_element.binding["n"] for e in ticks]
    assert n_of == sorted(n_of)
    period = servo_period_us(CARD.i10)
    # consecutive interrupts are one I10 period apart (integer microseconds, no drift)
    gaps = {int(b.time) - int(a.time) for a, b in zip(ticks, ticks[1:])
            if b.binding_element.binding["n"] == a.binding_element.binding["n"] + 1}
    assert gaps <= {tick_time(k + 1, period) - tick_time(k, period) for k in range(1, 2000)} == {442, 443}
    # the PID keeps the following error small and the axes reach the segment targets
    moving = [e.binding_element.binding for e in ticks if e.binding_element.transition.name == SERVO]
    fe = [max(abs(x[3] - x[2]) for x in b["ax"]) for b in moving]
    assert 0 < max(fe) < GAINS["fatal"]
    last = moving[-1]["mv"]
    target = tuple(v * COUNTS for v in RobotContext(CARD).parse_line(last[2]))
    end_axes = [e.binding_element.binding for e in ticks if e.binding_element.binding["a"]][-1]["ax"]
    assert all(abs(x[2] - t) < 5.0 for x, t in zip(end_axes, target))       # within 5 counts (0.005 deg)
    m = measures(log)
    assert m.underruns == 0 and 30_000 <= m.cycle_mean_cart <= 35_500
    plc = [e for e in log if e.binding_element.transition.name == "Card Cycle'PLC Scan 1"]
    assert plc and any(e.binding_element.binding["gr"] != e.binding_element.binding["vv"][1] for e in plc)


def test_a_weak_motor_trips_the_card_with_a_following_error():
    weak = ((2.0e5, 0.05, 1 / 32, 0.0),) * 4          # 200 deg/s^2 at full output: cannot follow
    log = simulate(net(config=CARD.replace(plants=weak)), seed=1)
    res = _results(log)
    assert res[5] == "fault: following error"               # the line
    names = [e.binding_element.transition.name for e in log]
    assert "Card Cycle'Trip Card 1" in names and names.index("Card Cycle'Trip Card 1") > names.index(SERVO)


@pytest.mark.parametrize("fault", [None, "no_interlock"])
def test_the_plc_scan_stops_the_card_at_an_estop(fault):
    from models.controller.cardcycle import I8

    from cpn.simulator import Simulator

    cfg = CARD.replace(estop=True, estop_at_us=60_000, fault=fault)       # mid-line: 2nd segment runs
    n = net(config=cfg)
    sim = Simulator(n, seed=1, log=True)
    sim.run()
    log = list(sim.log)
    at = {name: [int(e.time) for e in log if e.binding_element.transition.name == name]
          for name in ("System'Press E-Stop 1", "Card Cycle'E-Stop Scan 1", "Card Cycle'Motion Program 1", SERVO)}
    (press,), (scan,) = at["System'Press E-Stop 1"], at["Card Cycle'E-Stop Scan 1"]
    assert press == 60_000 and at["Card Cycle'Motion Program 1"][0] < press     # pressed during the motion
    assert press < scan <= press + (I8 + 1) * servo_period_us(CARD.i10) + 1     # at the next PLC scan
    assert _results(log)[5] == "fault: estop"
    later = [t for t in at["Card Cycle'Motion Program 1"] + at[SERVO] if t > scan]
    if fault is None:       # motors killed, buffer flushed, the running segment stopped, homing lost
        assert not later
        assert n.tokens(sim.state, "PMAC'Faulted 1").count("estop") == 1         # (no reset followed)
    else:                   # the seeded fault: the scan only sets the fault, the motion goes on
        assert len([t for t in at["Card Cycle'Motion Program 1"] if t > scan]) >= 1


@pytest.mark.slow
def test_i10_sets_the_servo_period():
    cfg = CARD.replace(i10=3713707.0 * 2)                # 885.42 us
    log = simulate(net(config=cfg), seed=1)
    ticks = [int(e.time) for e in log if e.binding_element.transition.name == SERVO]
    assert set(b - a for a, b in zip(ticks, ticks[1:])) <= {885, 886}
    assert set(_results(log).values()) == {"done"}


# -- co-simulation with the software card (models/controller/cosim.py) ------------------------------

def test_cosimulation_agrees_with_the_software_card():
    from analysis import state_space
    from analysis.logic.ctl import check

    n = net(preset="cosim")
    ss = state_space(n)
    assert ss.status == "Full" and "agrees" in n.properties
    for name, f in n.properties.items():
        assert check(ss, f).holds, name
    log = n.place_index("Communication'Card Log 1")
    ends = {v for d in ss.dead_markings() for v in ss.state(d).marking[log].distinct()}
    sent = max(ends, key=len)
    assert any(t.startswith("&1OPENROT\nTM") for t in sent) and "??" in sent and "#1K#2K#3K#4K" in sent


def test_a_start_up_without_rotary_buffer_is_caught_only_by_the_software_card():
    from analysis import state_space
    from analysis.logic.ctl import check

    n = net(preset="cosim", fault="no_rotary")
    ss = state_space(n)
    r = check(ss, n.properties["agrees"])
    assert not r.holds and r.path
    s = n.initial_state
    for be in r.path:
        s = n.fire(s, be)
    (c, k, why), = list(n.tokens(s, "Communication'Disagree 1").distinct())
    assert k >= 0 and why == "net ok, card ERR003"          # OPEN ROT refused: no rotary buffer
    others = {name: f for name, f in n.properties.items() if name != "agrees"}
    assert all(check(ss, f).holds for f in others.values())  # the net's own card model sees nothing


# -- look-ahead, blends and the HP6 --------------------------------------------------------------

def test_lookahead_ramps_and_slows_at_corners_blends_pass_via_points():
    import numpy as np

    from models.controller import LOOKAHEAD, TIMED, settings
    from robot.lookahead import plan_polyline

    ctx, flat = RobotContext(LOOKAHEAD), RobotContext(TIMED)
    ps = settings.planning(settings.default(ctx))
    A = ctx.ik_point(0, LOOKAHEAD.home_q)
    ahead = [dt for _, dt in ctx.plan("polyline", A, (1, 2), (), ps)]
    const = [dt for _, dt in flat.plan("polyline", A, (1, 2), (), ps)]
    assert len(ahead) == len(const)
    assert ahead[0] > 2 * const[0] and ahead[-1] > 2 * const[-1]          # from rest, to rest
    corner = int(np.argmax(ahead[2:-2])) + 2                               # the slowest inner segment
    assert ahead[corner] > const[corner] and min(ahead) >= min(const)     # B: a corner, slowed
    # a blended replay through A and back does not stop at A: one plan is faster than two from rest
    C = ctx.plan("polyline", A, (1, 2), (), ps)[-1][0]
    blended = sum(dt for _, dt in ctx.plan("replay", C, (), (A, C), ps))
    legs = sum(plan_polyline(np.array(pts), vmax=ps[0], amax=ps[1]).duration for pts in ((C, A), (A, C)))
    assert blended < legs * 1e6


@pytest.mark.slow
def test_lookahead_configuration_runs():
    log = simulate(net(preset="lookahead"), seed=1)
    assert set(_results(log).values()) == {"done"}
    m = measures(log)
    assert m.underruns == 0 and m.cycle_mean_cart > 34_000


def test_hp6_builds_with_six_axes():
    from models.controller import HP6

    n = net(preset="hp6")
    ctx = RobotContext(HP6)
    assert ctx.arm.n == 6 and ctx.pmac_line(HP6.home_q).count("C") == 1
    assert ctx.ik_point(3, HP6.home_q) is None                      # out of reach
    q_b = ctx.ik_point(1, HP6.home_q)
    assert q_b is not None and ctx.check(q_b) is None
    assert n.place("PMAC'Unhomed Motion 1") is not None


@pytest.mark.slow
def test_hp6_configuration_verified():
    from analysis import dead_markings, state_space
    from analysis.logic.ctl import check

    n = net(preset="hp6")
    ss = state_space(n)
    assert ss.status == "Full"
    for name, f in n.properties.items():
        assert check(ss, f).holds, name
    log = n.place_index("HMI'Log 1")
    texts = {why for d in dead_markings(ss) for _, why in ss.state(d).marking[log].distinct()}
    assert any("hp6 joint 5" in t for t in texts)                   # the jog of the B axis
    assert any(t.startswith("unreachable") for t in texts)
