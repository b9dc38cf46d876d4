"""Motion programs: download, run, circles, dwell, hold, abort, step, rotary buffer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot.pmac import Card, PComm32, Plant, open_pmac_device

PROGRAM = """
OPEN PROG 1
CLEAR
LINEAR ABS TA100 TS0 F10      ; 10 mm/s, 1000 counts/mm
X10 Y0
DWELL 200
CIRCLE2 X0 Y10 I-10 J0        ; quarter circle CCW about (0, 0)
INC LINEAR X5 Y-5
ABS RAPID X0 Y0
P10=P10+1
CLOSE
"""
RUNNING = 1


@pytest.fixture
def pmac() -> PComm32:
    dev = open_pmac_device(0, latency=0.0)
    dev.send_command("&1 #1->1000X #2->1000Y")
    dev.send_command("I119=1 I219=1 I120=50 I220=50 I121=0 I221=0")  # RAPID uses jog accel
    dev.download(PROGRAM)
    return dev


def running(pmac: PComm32, cs: int = 1) -> bool:
    return bool(int(pmac.command(f"&{cs}??")[0][:6], 16) & RUNNING)


def run_to_end(pmac: PComm32, limit: float = 20.0) -> None:
    t0 = pmac.time
    while running(pmac):
        pmac.advance(0.1)
        assert pmac.time - t0 < limit, "program did not finish"
    pmac.advance(0.1)  # let the servo settle on the last point


def positions(pmac: PComm32) -> list[float]:
    return [float(v) for v in pmac.command("#1P #2P")]


def test_program_runs_to_its_end(pmac: PComm32) -> None:
    assert pmac.get_response("&1 B1 R")[1].ok
    assert running(pmac)
    pmac.advance(1.2)  # first move: 1 s + TA
    assert positions(pmac) == pytest.approx([10000, 0], abs=0.5)
    run_to_end(pmac)
    assert positions(pmac) == pytest.approx([0, 0], abs=0.5)
    assert pmac.command("P10") == ["1"]
    fe1 = pmac.trace(1).following_error
    fe2 = pmac.trace(2).following_error
    assert max(np.abs(fe1).max(), np.abs(fe2).max()) < 2.0
    pmac.send_command("R")  # the pointer went back to the start: runs again
    run_to_end(pmac)
    assert pmac.command("P10") == ["2"]


def test_circle_passes_through_expected_points(pmac: PComm32) -> None:
    pmac.send_command("&1B1R")
    run_to_end(pmac)
    x = pmac.trace(1).commanded / 1000.0
    y = pmac.trace(2).commanded / 1000.0
    angle = np.degrees(np.arctan2(y, x))
    r = np.hypot(x, y)
    on_arc = (x > 0) & (y > 0) & (np.abs(r - 10) < 1e-6)
    # exact radius away from the blends at the ends, all the way round
    assert angle[on_arc].min() < 10 and angle[on_arc].max() > 80
    for target in (30.0, 45.0, 60.0):
        k = np.argmin(np.abs(np.where(on_arc, angle, 1e9) - target))
        assert abs(angle[k] - target) < 0.1
        assert x[k] == pytest.approx(10 * math.cos(math.radians(angle[k])), abs=1e-6)
    # the dwell: X held at 10 mm, Y at 0, for at least 200 ms
    held = (np.abs(x - 10) < 1e-9) & (np.abs(y) < 1e-9)
    assert held.sum() * pmac.card.servo_period >= 0.2


def test_radius_form_and_clockwise_circle() -> None:
    pmac = open_pmac_device(0, latency=0.0)
    pmac.send_command("&1 #1->1000X #2->1000Y")
    pmac.download(
        "OPEN PROG 3 CLEAR\nABS TA50 TS0 F20\n"
        "CIRCLE1 X10 Y10 R10\n"  # 90 deg clockwise about (10, 0)
        "CIRCLE1 X0 Y0 R-10\n"  # 270 deg clockwise about (10, 0)
        "CLOSE"
    )
    pmac.send_command("&1B3R")
    run_to_end(pmac)
    x = pmac.trace(1).commanded / 1000.0
    y = pmac.trace(2).commanded / 1000.0
    r = np.hypot(x - 10.0, y)
    assert np.abs(r[(x > 1) & (x < 19)] - 10.0).max() < 0.05  # one circle, blends aside
    k = np.argmin(np.abs(x - (10 - 10 / math.sqrt(2))) + np.abs(y - 10 / math.sqrt(2)))
    assert r[k] == pytest.approx(10.0, abs=1e-6)  # passes through the 135 deg point
    assert x.max() == pytest.approx(20.0, abs=1e-6)  # the major arc goes round the far side
    assert y.min() == pytest.approx(-10.0, abs=1e-6)
    assert positions(pmac) == pytest.approx([0, 0], abs=0.5)


def test_incremental_moves_and_expressions() -> None:
    pmac = open_pmac_device(0, latency=0.0)
    pmac.send_command("&1 #1->100X P1=3")
    pmac.download("OPEN PROG 4 CLEAR\nINC TM100 TA20\nX(P1)\nX(P1*2)\nX-1\nCLOSE")
    pmac.send_command("&1B4R")
    run_to_end(pmac)
    assert positions(pmac)[0] == pytest.approx(800, abs=0.5)  # (3 + 6 - 1) * 100


def test_feed_hold_and_resume(pmac: PComm32) -> None:
    pmac.send_command("&1B1R")
    pmac.advance(0.5)
    pmac.send_command("H")
    pmac.advance(1.5)  # the time base slews to zero (Isx95)
    p0 = positions(pmac)
    pmac.advance(0.5)
    assert positions(pmac) == p0 and running(pmac)
    assert int(pmac.command("&1??")[0][:6], 16) & (1 << 4)  # feed hold bit
    assert pmac.command("#1V") == ["0"]
    pmac.send_command("R")
    run_to_end(pmac)
    assert positions(pmac) == pytest.approx([0, 0], abs=0.5)


def test_override_slows_the_program(pmac: PComm32) -> None:
    pmac.send_command("&1 %50 B1R")
    assert pmac.command("%") == ["50"]
    pmac.advance(1.2)
    assert positions(pmac)[0] < 7000  # at half speed not yet at X10


def test_abort_stops_all_motors(pmac: PComm32) -> None:
    pmac.send_command("&1B1R")
    pmac.advance(0.5)
    pmac.send_command("A")
    assert not running(pmac)
    pmac.advance(0.3)
    p0 = positions(pmac)
    pmac.advance(0.3)
    assert positions(pmac) == p0 and 4000 < p0[0] < 7000
    assert pmac.command("#1V #2V") == ["0", "0"]


def test_single_step_and_quit(pmac: PComm32) -> None:
    pmac.send_command("&1B1S")
    run_to_end(pmac)
    assert positions(pmac) == pytest.approx([10000, 0], abs=0.5)
    pmac.send_command("S")  # DWELL then the circle
    run_to_end(pmac)
    assert positions(pmac) == pytest.approx([0, 10000], abs=0.5)
    pmac.send_command("R")
    pmac.advance(0.2)
    pmac.send_command("Q")  # stop at the end of the computed move
    run_to_end(pmac)
    assert positions(pmac) == pytest.approx([5000, 5000], abs=0.5)


def test_errors_while_running(pmac: PComm32) -> None:
    pmac.send_command("&1B1R")
    pmac.advance(0.2)
    assert pmac.get_response("#1J+")[1].err == 1
    assert pmac.get_response("#1->2000X")[1].err == 1
    assert pmac.get_response("B1")[1].err == 1
    assert pmac.get_response("OPEN PROG 1")[1].err == 1
    assert pmac.get_response("#3J=100")[1].ok  # a motor outside &1 may jog
    pmac.send_command("#1K")  # killing a motor ends the program
    assert not running(pmac)
    assert int(pmac.command("&1??")[0][6:12], 16) & 1  # run-time error bit
    assert pmac.get_response("&1B1R")[1].err == 12  # motor open loop


def test_following_error_fault_in_program_kills_the_system() -> None:
    plants = [Plant(max_accel=2.0e5)] + [Plant() for _ in range(7)]
    pmac = open_pmac_device(0, card=Card(plants=plants), latency=0.0)
    pmac.send_command("&1 #1->1000X #2->1000Y I111=1600 I116=1000 I117=100")
    pmac.download("OPEN PROG 1 CLEAR\nLINEAR TA10 TS0 F200\nX100 Y100\nCLOSE")
    pmac.send_command("&1B1R")
    pmac.advance(0.5)
    assert not running(pmac)
    for motor in (1, 2):
        word = int(pmac.command(f"#{motor}?")[0][:6], 16)
        assert word & (1 << 18)  # both motors of &1 killed
    assert int(pmac.command("#1?")[0][6:], 16) & (1 << 2)


def test_velocity_limit_ixx16_stretches_moves() -> None:
    pmac = open_pmac_device(0, latency=0.0)
    pmac.send_command("&1 #1->1X I116=5")  # 5 counts/ms max
    pmac.download("OPEN PROG 5 CLEAR\nLINEAR TA10 TS0 F1000000\nX1000\nCLOSE")
    pmac.send_command("&1B5R")
    pmac.advance(0.1)
    v = float(pmac.command("#1V")[0]) / (pmac.card.servo_period * 1000)
    assert v == pytest.approx(5.0, abs=0.1)


def test_rotary_buffer_streaming() -> None:
    pmac = open_pmac_device(0, latency=0.0)
    pmac.send_command("&1 #1->1X DEFINE ROT 6 B0 R")
    assert running(pmac)  # waits for lines
    reply, status = pmac.get_response("OPEN ROT\nINC F1000 TA10 TS0\nX100\nPR")
    assert status.ok and reply == "5\r"
    assert pmac.get_response("X100\nX100")[1].err == 6  # the second does not fit
    pmac.advance(0.02)  # executing lines frees room
    assert int(pmac.command("PR")[0]) < 6
    for _ in range(4):  # the host streams points as room appears
        while pmac.get_response("X100")[1].err == 6:
            pmac.advance(0.005)
    pmac.send_command("CLOSE")
    pmac.advance(1.0)
    assert float(pmac.command("#1P")[0]) == pytest.approx(600, abs=0.5)
    assert pmac.command("PR") == ["0"] and running(pmac)
    pmac.send_command("A")
    assert not running(pmac)
