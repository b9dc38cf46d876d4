"""The PComm32-like host link and the online command language, as a host uses them."""

from __future__ import annotations

import pytest

import robot.pmac as pmac_pkg
from robot.errors import PmacError
from robot.pmac import (
    COMM_EOT,
    COMM_ERROR,
    PComm32,
    PmacCommandError,
    PmacDeviceError,
    PmacDownloadError,
    open_pmac_device,
)


@pytest.fixture
def pmac() -> PComm32:
    return open_pmac_device(0, latency=0.0)


def test_public_names_are_exported() -> None:
    for name in pmac_pkg.__all__:
        assert hasattr(pmac_pkg, name), name
    assert "open_pmac_device" in pmac_pkg.__all__


def test_open_close_and_context_manager() -> None:
    with open_pmac_device(3) as dev:
        assert dev.is_open and dev.device == 3
        reply, status = dev.get_response("I10")
        assert reply == "3713707\r" and status.ok and status.chars == len(reply)
    assert not dev.is_open
    with pytest.raises(PmacDeviceError, match="device 3 is closed"):
        dev.get_response("P1")
    with pytest.raises(ConnectionError):
        dev.send_command("P1")


def test_latency_advances_the_clock() -> None:
    dev = open_pmac_device(0, latency=0.001)
    t0 = dev.time
    dev.send_command("P1")
    assert dev.time > t0


def test_status_flags_like_pcomm(pmac: PComm32) -> None:
    reply, status = pmac.get_response("P1=5")
    assert (reply, status.code, status.ok) == ("", COMM_EOT, True)
    reply, status = pmac.get_response("XYZZY")
    assert reply == "\x07ERR003\r"
    assert status.code == COMM_ERROR and status.error and status.err == 3
    assert int(status) == COMM_ERROR | 3


def test_variables_query_assign_ranges(pmac: PComm32) -> None:
    assert pmac.command("P1..3=0 P1..3") == ["0", "0", "0"]
    pmac.send_command("P1=5 P2=P1*2+1 Q7=-2.5 M4=$10")
    assert pmac.command("P1..2 Q7 M4") == ["5", "11", "-2.5", "16"]
    assert pmac.get_response("P2..3")[0] == "11\r0\r"
    pmac.set_variable("I", 122, 16)
    assert pmac.get_variable("I", 122) == 16.0
    assert pmac.command("P9=SQRT(16)+COS(60) P9") == ["4.5"]


def test_several_commands_per_line_and_modal_addressing(pmac: PComm32) -> None:
    assert pmac.command("#2 # &3 &") == ["2", "3"]
    assert pmac.command("#1P#2P") == ["0", "0"]
    # the addressed motor stays addressed across lines
    pmac.send_command("#2")
    assert pmac.command("#") == ["2"]


def test_error_stops_the_rest_of_the_line(pmac: PComm32) -> None:
    reply, status = pmac.get_response("P1=1 P1 BOGUS P1=2")
    assert reply == "1\r\x07ERR003\r" and status.err == 3
    assert pmac.command("P1") == ["1"]


def test_error_codes(pmac: PComm32) -> None:
    def err(cmd: str) -> int:
        return pmac.get_response(cmd)[1].err

    assert err("#99J+") == 3  # no such motor
    assert err("P9000=1") == 3  # variable out of range
    assert err("CLEAR") == 5  # no buffer open
    assert err("&1B5R") == 14  # no axis definitions in &1
    pmac.send_command("&1#1->1000X")
    assert err("&1B5R") == 15  # PROG 5 does not exist
    assert err("R") == 15  # still no valid program
    assert err("&2R") == 14
    pmac.send_command("#1K")
    assert err("#1J+") == 12  # jog a killed motor
    assert err("#1J=100") == 12
    assert err("#1HM") == 12
    assert err("J^") == 3  # missing distance
    assert err("M1->X:$1234") == 3  # M-variable definitions not modelled


def test_command_raises_with_the_code(pmac: PComm32) -> None:
    with pytest.raises(PmacCommandError) as info:
        pmac.command("#1J?")
    assert info.value.code == 3 and "ERR003" in str(info.value)
    assert isinstance(info.value, PmacError) and isinstance(info.value, RuntimeError)


def test_axis_definitions(pmac: PComm32) -> None:
    pmac.send_command("&1 #1->1000X #2->500X+500Y+100 #3->-2Z")
    assert pmac.command("#1-> #2-> #3-> #4->") == ["1000X", "500X+500Y+100", "-2Z", "0"]
    pmac.send_command("&2 #1->10Y")  # moves motor 1 to &2
    assert pmac.command("&1 #1-> &2 #1->") == ["0", "10Y"]
    pmac.send_command("#1->0")
    assert pmac.command("#1->") == ["0"]


def test_download_program_and_list(pmac: PComm32, tmp_path) -> None:
    text = """; a test program
OPEN PROG 2
CLEAR
LINEAR ABS TA50 F100
X10 Y(P1+1)   ; move
DWELL 20
CLOSE
"""
    path = tmp_path / "prog2.pmc"
    path.write_text(text)
    assert pmac.download(path) == 6
    assert pmac.command("LIST PROG 2") == [
        "LINEAR", "ABS", "TA50", "F100", "X10Y(P1+1)", "DWELL20",
    ]
    assert pmac.download(str(path)) == 6  # a str naming a file works too
    assert len(pmac.card.memory.program(2)) == 6  # CLEAR emptied it first


def test_download_error_names_the_line(pmac: PComm32) -> None:
    with pytest.raises(PmacDownloadError) as info:
        pmac.download("OPEN PROG 1 CLEAR\nLINEAR\nX10 BANANA\nCLOSE\n")
    assert info.value.code == 3 and info.value.line == 3
    assert "line 3" in str(info.value)
    assert pmac._port.open_buffer is None  # left online
    assert pmac.command("P1") == ["0"]


def test_bounded_program_memory() -> None:
    from robot.pmac import Card

    dev = open_pmac_device(0, card=Card(memory=10), latency=0.0)
    assert dev.command("SIZE") == ["10"]
    dev.send_command("OPEN PROG 1 CLEAR\nLINEAR X1\nX2\nX3\nCLOSE")
    mem = dev.card.memory
    assert (mem.capacity, mem.used, mem.free) == (10, 4, 6)
    reply, status = dev.get_response("OPEN PROG 1\nX4\nX5\nX6\nX7\nX8\nX9\nX10\nCLOSE")
    assert status.err == 6  # no room in buffer for the 7th move
    assert mem.used == 10
    assert dev.get_response("CLOSE")[1].ok
    assert dev.get_response("&1 DEFINE ROT 5")[1].err == 6
    dev.send_command("OPEN PROG 1 CLEAR CLOSE &1 DEFINE ROT 5")
    assert dev.command("SIZE") == ["5"]


def test_reset_restores_defaults(pmac: PComm32) -> None:
    pmac.send_command("I122=5 P1=3 OPEN PROG 1 X1 CLOSE")
    pmac.send_command("$$$")
    assert pmac.command("I122 P1 SIZE") == ["32", "0", "4096"]


def test_two_handles_share_one_card() -> None:
    a = open_pmac_device(0, latency=0.0)
    b = open_pmac_device(0, card=a.card, latency=0.0)
    a.send_command("P5=42 #3")
    assert b.command("P5 #") == ["42", "1"]  # shared variables, own addressing
