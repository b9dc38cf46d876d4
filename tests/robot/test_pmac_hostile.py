"""Issue 13: the software PMAC on hostile commands.

Every bad command is refused with ERR003 (a :class:`PmacCommandError`, a
:class:`robot.errors.RobotError` and a ``RuntimeError``), the card never
stores infinity or NaN, cannot be poisoned into a state that ``$$$`` does not
recover, and bounds the work of one call.
"""

from __future__ import annotations

import math
import time

import pytest

from robot.pmac.card import MAX_CYCLES_PER_CALL, Card
from robot.pmac.commands import CommandPort
from robot.pmac.errors import PmacCommandError, PmacValueError
from robot.pmac.pcomm import PComm32


@pytest.fixture
def port():
    return CommandPort(Card(motors=2, coord_systems=1))


def _refused(port: CommandPort, command: str) -> PmacCommandError:
    with pytest.raises(PmacCommandError) as e:
        port.execute(command)
    assert e.value.code == 3 and len(str(e.value)) < 300  # the offending text is quoted, shortened
    return e.value


@pytest.mark.parametrize("command", [
    "P1=" + "9" * 400, "P1=" + "9" * 5000, "P1=$" + "F" * 300, "P1=" + "1" * 39 + "." + "1" * 400,
    "P1=" + "(" * 2000 + "1" + ")" * 2000, "P1=" + "-" * 5000 + "1", "P1=" + "SQRT(" * 500 + "4" + ")" * 500,
    "P1=" + "+".join(["1"] * 5000),
    "P" + "9" * 5000, "#" + "9" * 5000, "&" + "9" * 5000, "B" + "9" * 5000, "P1.." + "9" * 5000,
    "LISTPROG" + "9" * 5000, "%" + "9" * 400,
], ids=lambda c: f"{c[:6]}x{len(c)}")
def test_numbers_and_nesting_beyond_range_are_err003(port, command):
    _refused(port, command)
    assert port.execute("P1") == ["0"]  # nothing was stored


def test_overflowing_arithmetic_never_stores_infinity(port):
    port.execute("P2=" + "9" * 39 + "*" + "9" * 39)  # 1e78, then squared: 1e156; squared again: inf
    port.execute("P2=P2*P2")
    with pytest.raises(PmacCommandError, match="not a finite number"):
        port.execute("P1=P2*P2")
    assert port.execute("P1") == ["0"]
    assert all(math.isfinite(v) for table in port.card.vars._store.values() for v in table.values())


def test_programs_refuse_the_same(port):
    port.execute("OPEN PROG 1 CLEAR")
    for word in ("X" + "9" * 400, "X(" + "(" * 2000 + "1" + ")" * 2001, "P" + "9" * 5000 + "=1"):
        with pytest.raises(PmacCommandError):
            port.execute(word)
    port.execute("CLOSE")


@pytest.mark.parametrize("jog", ["J=" + "9" * 400, "J=" + "9" * 30, "J:" + "9" * 300, "J^-" + "9" * 300],
                         ids=lambda c: f"{c[:3]}x{len(c)}")
def test_a_huge_jog_target_is_refused_and_the_card_keeps_working(port, jog):
    port.execute("#1$")
    _refused(port, "#1" + jog)
    port.card.advance(0.01)
    port.execute("#1J=100")
    port.card.advance(1.0)
    assert abs(port.card.motors[1].position - 100) < 1


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
def test_a_poisoned_command_trips_the_motor_and_reset_recovers():
    card = Card(motors=1, coord_systems=1)
    mt = card.motors[1]
    mt.jog_to(card.time, math.inf, 1000.0)  # behind the command parser's back
    card.advance(0.01)  # a NaN command trips a fatal following error, not "cannot convert NaN"
    assert not mt.closed_loop and mt.fatal_fe
    mt.plant.position = math.nan  # even a plant driven to an impossible state
    port = CommandPort(card)
    port.execute("$$$")
    card.advance(0.01)
    port.execute("#1$#1J=50")
    card.advance(1.0)
    assert abs(card.motors[1].position - 50) < 1


@pytest.mark.parametrize("i10", ["1", "0", "-5", "419430"])
def test_small_servo_periods_are_refused(port, i10):
    with pytest.raises(PmacCommandError, match="servo interrupt time"):
        port.execute(f"I10={i10}")
    t0 = time.perf_counter()
    port.card.advance(0.01)
    assert time.perf_counter() - t0 < 5


@pytest.mark.parametrize("period", [1e-9, 0.0, -1.0, math.nan, math.inf])
def test_card_servo_period_argument(period):
    with pytest.raises(PmacValueError, match="servo_period"):
        Card(servo_period=period)


def test_work_per_call_is_bounded():
    card = Card(motors=1, coord_systems=1)
    for seconds in (1e9, math.inf, math.nan, -1.0):
        with pytest.raises(PmacValueError):
            card.advance(seconds)
    with pytest.raises(PmacValueError):
        card.tick(MAX_CYCLES_PER_CALL + 1)
    assert card.cycles == 0


def test_host_link_reports_err003_for_hostile_lines():
    pmac = PComm32(latency=0.0)
    reply, status = pmac.get_response("P1=" + "(" * 2000 + "1")
    assert status.error and reply == "\x07ERR003\r"
    assert pmac.command("P1") == ["0"]
