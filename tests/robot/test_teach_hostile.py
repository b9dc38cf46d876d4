"""Issue 13: teach files and replay on hostile input.

Loading never reads without bound, never hits Python's int-digit limit, an
``OverflowError`` or a ``RecursionError``; replay refuses what would need
hundreds of GiB before allocating it; saving keeps the file's mode and a
symlink.
"""

from __future__ import annotations

import json
import math
import os
import stat

import pytest

from robot.errors import RobotError, TeachFileError
from robot.teach import TeachProgram, load, replay, save


def _file(tmp_path, data) -> str:
    p = tmp_path / "t.json"
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return str(p)


def _doc(steps, joints=1):
    return {"format": "robot-teach", "version": 1, "joints": joints, "steps": steps}


@pytest.mark.parametrize("number", ["1" + "0" * 400, "-" + "9" * 400, "1" * 5000, "1e400", "-1e999", "NaN",
                                    "Infinity"], ids=lambda n: f"{n[:4]}x{len(n)}")
@pytest.mark.parametrize("where", ["q", "seconds", "fraction"])
def test_numbers_beyond_range_name_the_field(tmp_path, number, where):
    step = {"q": '{"op": "move", "q": [%s]}', "seconds": '{"op": "dwell", "seconds": %s}',
            "fraction": '{"op": "speed", "fraction": %s}'}[where] % number
    path = _file(tmp_path, '{"format": "robot-teach", "version": 1, "joints": 1, "steps": [%s]}' % step)
    with pytest.raises(TeachFileError) as e:
        load(path)
    assert "steps[0]" in str(e.value) and len(str(e.value)) < 400


@pytest.mark.parametrize("field,value", [("joints", "1" + "0" * 400), ("version", "9" * 5000)], ids=["joints", "version"])
def test_huge_header_numbers(tmp_path, field, value):
    text = json.dumps(_doc([])).replace(f'"{field}": 1', f'"{field}": {value}')
    with pytest.raises(TeachFileError, match=field):
        load(_file(tmp_path, text))


@pytest.mark.parametrize("depth", [1_000, 100_000])
def test_deeply_nested_json(tmp_path, depth):
    with pytest.raises(TeachFileError):
        load(_file(tmp_path, "[" * depth + "]" * depth))


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_a_link_to_dev_zero_is_not_read(tmp_path):
    link = tmp_path / "t.json"
    link.symlink_to("/dev/zero")
    with pytest.raises(TeachFileError, match="not a regular file"):
        load(link)


def test_a_folder_or_a_fifo_is_not_read(tmp_path):
    with pytest.raises(TeachFileError, match="not a regular file|cannot read"):
        load(tmp_path)
    if hasattr(os, "mkfifo"):
        fifo = tmp_path / "fifo.json"
        os.mkfifo(fifo)
        # opening a FIFO for reading blocks until a writer comes: open it with a writer present
        fd = os.open(fifo, os.O_RDWR | os.O_NONBLOCK)
        try:
            with pytest.raises(TeachFileError, match="not a regular file"):
                load(fifo)
        finally:
            os.close(fd)


def test_an_oversized_file_is_refused_before_parsing(tmp_path, monkeypatch):
    from robot import teach

    monkeypatch.setattr(teach, "MAX_TEACH_BYTES", 1000)
    path = _file(tmp_path, json.dumps(_doc([{"op": "move", "q": [0.0]}] * 200)))
    with pytest.raises(TeachFileError, match="larger than 1000 bytes"):
        load(path)


@pytest.mark.parametrize("program,kwargs", [
    (TeachProgram(joints=1).move([0.0]).dwell(1e9), {}),
    (TeachProgram(joints=1).move([0.0]).speed(1e-300).move([1.0]), {}),
    (TeachProgram(joints=1).move([0.0]).gripper("close"), {"gripper_time": math.inf}),
    (TeachProgram(joints=1).move([0.0]).gripper("close"), {"gripper_time": math.nan}),
    (TeachProgram(joints=1).move([0.0]).gripper("close"), {"gripper_time": 1e12}),
    (TeachProgram(joints=1).move([0.0]).move([1e300]), {}),
    (TeachProgram(joints=1).move([0.0]).dwell(10.0), {"period": 1e-300}),
    (TeachProgram(joints=1).move([0.0]).dwell(10.0), {"period": math.nan}),
], ids=["dwell", "speed", "grip-inf", "grip-nan", "grip-big", "far", "period", "period-nan"])
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_replay_refuses_before_allocating(program, kwargs):
    with pytest.raises(RobotError) as e:
        replay(program, None, vmax=1.0, amax=4.0, **kwargs)
    assert isinstance(e.value, ValueError)


def test_many_dwells_are_bounded_in_total():
    prog = TeachProgram(joints=1).move([0.0])
    for _ in range(20):
        prog = prog.dwell(4000.0)  # each fits, together they do not
    with pytest.raises(TeachFileError, match=r"steps\[\d+\] \(dwell\).*max_samples"):
        replay(prog, None, vmax=1.0, amax=4.0)
    assert len(replay(prog, None, vmax=1.0, amax=4.0, period=1.0).trajectory) == 80_001


def test_save_keeps_the_mode_and_the_symlink(tmp_path):
    real = tmp_path / "real.json"
    save(TeachProgram(joints=1).move([0.0]), real)
    os.chmod(real, 0o644)
    save(TeachProgram(joints=1).move([0.5]), real)
    assert stat.S_IMODE(real.stat().st_mode) == 0o644
    link = tmp_path / "link.json"
    link.symlink_to(real)
    save(TeachProgram(joints=1).move([0.25]), link)
    assert link.is_symlink() and load(real).positions.tolist() == [[0.25]]
    assert sorted(os.listdir(tmp_path)) == ["link.json", "real.json"]
