"""Jog, home, kill, following-error faults and determinism of the servo loop."""

from __future__ import annotations

import numpy as np
import pytest

from robot.pmac import Card, PComm32, Plant, open_pmac_device


def status_bits(pmac: PComm32, motor: int) -> tuple[int, int]:
    word = pmac.command(f"#{motor}?")[0]
    assert len(word) == 12
    return int(word[:6], 16), int(word[6:], 16)


IN_POSITION = 1
FATAL_FE = 1 << 2
HOME_COMPLETE = 1 << 10
OPEN_LOOP = 1 << 18
AMP_ENABLED = 1 << 19
MOVE_TIMER = 1 << 17
HOME_SEARCH = 1 << 10


@pytest.fixture
def pmac() -> PComm32:
    dev = open_pmac_device(0, latency=0.0)
    dev.send_command("I119=1 I120=100 I121=0 I122=20")  # 1 count/ms^2, 100 ms ramps, 20 counts/ms
    return dev


def numbers(pmac: PComm32, cmd: str) -> list[float]:
    return [float(v) for v in pmac.command(cmd)]


def test_jog_to_position_and_settle(pmac: PComm32) -> None:
    pmac.send_command("#1J=5000")
    pmac.advance(0.1)
    p, v, f = numbers(pmac, "#1P V F")
    assert 0 < p < 5000 and v > 0 and abs(f) < 5
    assert status_bits(pmac, 1)[0] & MOVE_TIMER
    pmac.advance(0.5)
    p, v, f = numbers(pmac, "#1P V F")
    assert p == pytest.approx(5000, abs=0.1) and v == 0 and abs(f) < 0.1
    w1, w2 = status_bits(pmac, 1)
    assert w2 & IN_POSITION and w1 & AMP_ENABLED and not w1 & MOVE_TIMER
    fe = pmac.trace(1).following_error
    assert np.max(np.abs(fe)) < 5.0  # PID with feed-forward tracks closely


def test_jog_speed_is_i122(pmac: PComm32) -> None:
    pmac.send_command("#1J+")
    pmac.advance(0.5)
    servo_ms = pmac.card.servo_period * 1000
    v = numbers(pmac, "#1V")[0]  # counts per servo cycle
    assert v / servo_ms == pytest.approx(20.0, abs=0.2)
    pmac.send_command("#1J-")
    pmac.advance(0.5)
    assert numbers(pmac, "#1V")[0] / servo_ms == pytest.approx(-20.0, abs=0.2)
    pmac.send_command("#1J/")
    pmac.advance(0.3)
    assert numbers(pmac, "#1V")[0] == 0
    assert status_bits(pmac, 1)[1] & IN_POSITION


def test_relative_and_prejog_moves(pmac: PComm32) -> None:
    pmac.send_command("#1J=1000")
    pmac.advance(0.5)
    pmac.send_command("#1J:500")  # relative to commanded
    pmac.advance(0.5)
    assert numbers(pmac, "#1P")[0] == pytest.approx(1500, abs=0.1)
    pmac.send_command("#1J^-300")  # relative to actual
    pmac.advance(0.5)
    assert numbers(pmac, "#1P")[0] == pytest.approx(1200, abs=0.1)
    pmac.send_command("#1J=")  # back to the pre-jog position
    pmac.advance(0.5)
    assert numbers(pmac, "#1P")[0] == pytest.approx(1500, abs=0.1)


def test_change_jog_on_the_fly_lands_on_target(pmac: PComm32) -> None:
    pmac.send_command("#1J+")
    pmac.advance(0.2)
    pmac.send_command("#1J=-2000")  # reverse while moving
    pmac.advance(1.0)
    assert numbers(pmac, "#1P")[0] == pytest.approx(-2000, abs=0.1)
    cmd = pmac.trace(1).commanded
    assert np.max(np.abs(np.diff(cmd, 2))) < 1.0  # no jumps in commanded velocity


def test_several_motors_jog_together(pmac: PComm32) -> None:
    pmac.send_command("I219=1 #1J=800 #2J=-600")
    pmac.advance(0.6)
    assert numbers(pmac, "#1P #2P #3P") == pytest.approx([800, -600, 0], abs=0.1)


def test_home_search_moves_to_flag_plus_offset() -> None:
    plants = [Plant(home_flag=3000.0)] + [Plant() for _ in range(7)]
    pmac = open_pmac_device(0, card=Card(plants=plants), latency=0.0)
    pmac.send_command("I119=1 I123=10 I126=1600")  # home offset 100 counts
    pmac.send_command("#1HM")
    pmac.advance(0.1)
    w1, w2 = status_bits(pmac, 1)
    assert w1 & HOME_SEARCH and not w2 & HOME_COMPLETE
    pmac.advance(1.0)
    w1, w2 = status_bits(pmac, 1)
    assert w2 & HOME_COMPLETE and not w1 & HOME_SEARCH
    assert numbers(pmac, "#1P")[0] == pytest.approx(0, abs=0.1)
    assert pmac.card.motors[1].plant.position == pytest.approx(3100, abs=0.1)
    pmac.send_command("#1J=-100")  # motor coordinates now from home
    pmac.advance(0.5)
    assert pmac.card.motors[1].plant.position == pytest.approx(3000, abs=0.1)


def test_home_zero(pmac: PComm32) -> None:
    pmac.send_command("#1J=700")
    pmac.advance(0.5)
    pmac.send_command("#1HMZ")
    assert numbers(pmac, "#1P")[0] == pytest.approx(0, abs=0.1)
    assert status_bits(pmac, 1)[1] & HOME_COMPLETE


def test_kill_and_reenable(pmac: PComm32) -> None:
    pmac.send_command("#1J+")
    pmac.advance(0.3)
    pmac.send_command("#1K")
    w1, _ = status_bits(pmac, 1)
    assert w1 & OPEN_LOOP and not w1 & AMP_ENABLED
    p0 = numbers(pmac, "#1P")[0]
    pmac.advance(0.5)  # coasts to a stop on damping, no output
    p1, v, f = numbers(pmac, "#1P V F")
    assert p1 > p0 and v == 0 and f == 0
    assert pmac.get_response("#1J+")[1].err == 12
    pmac.send_command("#1J/")  # closes the loop where it is
    w1, _ = status_bits(pmac, 1)
    assert w1 & AMP_ENABLED
    pmac.send_command("#1J=0")
    pmac.advance(1.0)
    assert numbers(pmac, "#1P")[0] == pytest.approx(0, abs=0.1)


def test_following_error_fault_trips() -> None:
    # a weak amplifier cannot follow a fast jog: fatal following error
    plants = [Plant(max_accel=2.0e5)] + [Plant() for _ in range(7)]
    pmac = open_pmac_device(0, card=Card(plants=plants), latency=0.0)
    pmac.send_command("I111=1600 I119=10 I120=10 I121=0 I122=100")  # limit 100 counts
    pmac.send_command("#1J+")
    pmac.advance(0.5)
    w1, w2 = status_bits(pmac, 1)
    assert w2 & FATAL_FE and w1 & OPEN_LOOP
    fe = np.abs(pmac.trace(1).following_error)
    assert fe.max() > 100.0
    assert pmac.get_response("#1J+")[1].err == 12
    pmac.send_command("#1J/")
    assert not status_bits(pmac, 1)[1] & FATAL_FE


def test_integral_gain_removes_load_offset() -> None:
    plants = [Plant(bias=500.0)] + [Plant() for _ in range(7)]
    pmac = open_pmac_device(0, card=Card(plants=plants), latency=0.0)
    pmac.advance(0.5)
    f_pd = float(pmac.command("#1F")[0])
    assert f_pd == pytest.approx(-500.0 / 80.0, rel=0.05)  # -bias / Kp
    pmac.send_command("I133=0.5")
    pmac.advance(1.0)
    assert abs(float(pmac.command("#1F")[0])) < 0.1


def test_servo_period_is_i10() -> None:
    card = Card(servo_period=0.001)
    assert card.servo_period == pytest.approx(0.001)
    assert card.advance(0.05) == 50


def run_session() -> tuple[np.ndarray, np.ndarray, list[str]]:
    pmac = open_pmac_device(0, latency=0.0005)
    pmac.send_command("I119=1 I120=50 #1J=3000 #2J-")
    pmac.advance(0.2)
    pmac.send_command("#2J/ #1J^-100")
    pmac.advance(0.4)
    replies = pmac.command("#1P #2P #1F #2V")
    tr = pmac.trace(1)
    return tr.commanded, tr.actual, replies


def test_deterministic() -> None:
    a = run_session()
    b = run_session()
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]


def test_control_characters_kill_and_abort_all(pmac: PComm32) -> None:
    pmac.send_command("I219=1 #1J+ #2J-")
    pmac.advance(0.2)
    pmac.send_command("\x01")  # ^A: every motor decelerates at Ixx15
    pmac.advance(0.3)
    assert numbers(pmac, "#1V #2V") == pytest.approx([0, 0], abs=0.1)  # encoder LSB jitter
    pmac.send_command("\x0b")  # ^K: every motor killed
    assert all(status_bits(pmac, m)[0] & OPEN_LOOP for m in range(1, 9))
