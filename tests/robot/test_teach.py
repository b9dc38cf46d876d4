"""Tests of robot.teach: the teach file format, save/load and replay."""

from __future__ import annotations

import importlib.util
import json
import os

import numpy as np
import pytest

from robot import teach
from robot.errors import TeachFileError
from robot.teach import Dwell, Gripper, Move, Speed, TeachProgram, load, replay, save, validate

HAVE_ARMS = all(importlib.util.find_spec(m) is not None for m in ("robot.arms", "robot.ik"))


class _Arm:
    n = 3
    qlim = np.array([[-2.0, 2.0], [-1.0, 1.5], [0.0, 200.0]])


def _program() -> TeachProgram:
    return (
        TeachProgram(joints=3, name="pick", arm="test")
        .move([0.0, 0.0, 10.0])
        .gripper("open")
        .move([1.0, 0.5, 100.0])
        .gripper("close")
        .speed(0.5)
        .dwell(0.2)
        .move([-1.0, -0.5, 50.0])
    )


def _write(path, data) -> str:
    path.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return str(path)


def _good_dict() -> dict:
    return _program().to_dict()


def test_round_trip(tmp_path):
    prog = _program()
    p = save(prog, tmp_path / "prog.json", arm=_Arm())
    back = load(p, arm=_Arm())
    assert back == prog
    data = json.loads(p.read_text())
    assert data["format"] == "robot-teach" and data["version"] == 1 and data["joints"] == 3
    assert [s["op"] for s in data["steps"]] == ["move", "gripper", "move", "gripper", "speed", "dwell", "move"]
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_program_is_immutable_and_functional():
    p0 = TeachProgram(joints=2)
    p1 = p0.move([0.0, 1.0])
    assert p0.steps == () and len(p1.steps) == 1
    with pytest.raises(AttributeError):
        p1.joints = 3  # type: ignore[misc]
    assert p1.replace(name="x").name == "x" and p1.name == ""
    assert isinstance(p1.steps[0], Move) and p1.steps[0].q == (0.0, 1.0)


@pytest.mark.parametrize(
    "step, message",
    [
        (lambda: Gripper("half"), "gripper action = 'half'"),
        (lambda: Speed(1.5), "speed fraction = 1.5"),
        (lambda: Speed(0.0), "speed fraction = 0.0"),
        (lambda: Dwell(-1.0), "dwell seconds = -1.0"),
        (lambda: Move((float("nan"),)), "finite"),
        (lambda: TeachProgram(joints=0), "joints = 0"),
        (lambda: TeachProgram(joints=2, steps=("move",)), r"steps\[0\] = 'move'"),
    ],
)
def test_bad_values_are_refused(step, message):
    with pytest.raises(TeachFileError, match=message):
        step()


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.update(format="other"), "format = 'other', expected 'robot-teach'"),
        (lambda d: d.update(version=2), "version = 2 is not supported, expected 1"),
        (lambda d: d.update(version="1"), "version = '1' is not supported"),
        (lambda d: d.pop("version"), "missing field 'version'"),
        (lambda d: d.pop("joints"), "missing field 'joints'"),
        (lambda d: d.pop("steps"), "missing field 'steps'"),
        (lambda d: d.update(joints=-1), "joints = -1"),
        (lambda d: d.update(steps={}), "steps is dict, expected a list"),
        (lambda d: d["steps"][2].pop("q"), r"steps\[2\] \(move\): missing field 'q'"),
        (lambda d: d["steps"][2].update(q=[1.0, 2.0]), r"steps\[2\] \(move\): 2 joint values, expected 3"),
        (lambda d: d["steps"][2].update(q=[1.0, "a", 2.0]), r"steps\[2\] \(move\): q\[1\] = 'a' \(str\), expected a number"),
        (lambda d: d["steps"][1].update(action="wide"), r"steps\[1\]: gripper action = 'wide'"),
        (lambda d: d["steps"][4].update(fraction=3), r"steps\[4\]: speed fraction = 3.0"),
        (lambda d: d["steps"][5].pop("seconds"), r"steps\[5\] \(dwell\): missing field 'seconds'"),
        (lambda d: d["steps"][0].update(op="jump"), r"steps\[0\]: op = 'jump', expected 'move'"),
        (lambda d: d["steps"].append(7), r"steps\[7\]: 7 \(int\), expected a JSON object"),
        (lambda d: d.update(name=5), "name = 5, expected a string"),
    ],
)
def test_bad_files_name_the_problem(tmp_path, mutate, message):
    data = _good_dict()
    mutate(data)
    path = _write(tmp_path / "bad.json", data)
    with pytest.raises(TeachFileError, match=message) as info:
        load(path)
    assert "bad.json" in str(info.value)


def test_corrupt_json_and_missing_file(tmp_path):
    path = _write(tmp_path / "corrupt.json", '{"format": "robot-teach", "version": 1,\n "steps": [')
    with pytest.raises(TeachFileError, match=r"corrupt.json: not valid JSON at line 2 column"):
        load(path)
    with pytest.raises(TeachFileError, match="top level is list"):
        load(_write(tmp_path / "list.json", "[1, 2]"))
    with pytest.raises(TeachFileError, match="cannot read teach file"):
        load(tmp_path / "missing.json")
    (tmp_path / "binary.json").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(TeachFileError, match="cannot read"):
        load(tmp_path / "binary.json")


def test_load_checks_against_the_arm(tmp_path):
    path = save(_program(), tmp_path / "p.json")

    class TwoJoints:
        n = 2
        qlim = np.zeros((2, 2))

    with pytest.raises(TeachFileError, match="3 joints, but the arm has 2"):
        load(path, arm=TwoJoints())
    data = _good_dict()
    data["steps"][2]["q"][1] = 1.75
    bad = _write(tmp_path / "range.json", data)
    with pytest.raises(TeachFileError, match=r"steps\[2\] \(move\): joint q\[1\] = 1.75 is outside the arm's range \[-1, 1.5\]"):
        load(bad, arm=_Arm())
    assert load(bad).steps[2].q[1] == 1.75  # without an arm only the format is checked


def test_atomic_save_keeps_the_old_file_on_validation_error(tmp_path):
    path = tmp_path / "prog.json"
    save(_program(), path)
    before = path.read_bytes()
    out_of_range = _program().move([5.0, 0.0, 0.0])
    with pytest.raises(TeachFileError, match=r"steps\[7\] \(move\): joint q\[0\] = 5"):
        save(out_of_range, path, arm=_Arm())
    with pytest.raises(TeachFileError, match="expected a TeachProgram"):
        save({"steps": []}, path)  # type: ignore[arg-type]
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["prog.json"]


def test_atomic_save_keeps_the_old_file_when_the_write_fails(tmp_path, monkeypatch):
    path = tmp_path / "prog.json"
    save(_program(), path)
    before = path.read_bytes()

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(teach.os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        save(_program().dwell(1.0), path)
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["prog.json"]


def test_replay_moves_events_and_limits():
    prog = _program()
    vmax, amax = np.array([1.0, 1.0, 100.0]), np.array([4.0, 4.0, 400.0])
    r = replay(prog, _Arm(), vmax=vmax, amax=amax, method="sync", gripper_time=0.1)
    tr = r.trajectory
    np.testing.assert_allclose(tr.q[0], prog.positions[0])
    np.testing.assert_allclose(tr.q[-1], prog.positions[-1])
    assert np.all(np.abs(tr.qd) <= vmax + 1e-9) and np.all(np.abs(tr.qdd) <= amax + 1e-9)
    np.testing.assert_allclose(np.diff(tr.t), 0.008, rtol=1e-6)
    ops = [(e.step, e.op) for e in r.events]
    assert ops == [(0, "move"), (1, "gripper"), (2, "move"), (3, "gripper"), (4, "speed"), (5, "dwell"), (6, "move")]
    grip = r.gripper_events()
    assert [e.value for e in grip] == ["open", "close"]
    # each taught position is reached at its move event time
    for e in r.events:
        if e.op == "move":
            k = int(np.argmin(np.abs(tr.t - e.time)))
            np.testing.assert_allclose(tr.q[k], e.value, atol=1e-9)
    # the slowed-down last move runs at half speed at most
    last_move_start = r.events[5].time + 0.2
    late = tr.t > last_move_start + 1e-9
    assert np.all(np.abs(tr.qd[late]) <= 0.5 * vmax + 1e-9)


def test_replay_validates_and_needs_a_start():
    with pytest.raises(TeachFileError, match="outside the arm's range"):
        replay(_program().move([9.0, 0.0, 0.0]), _Arm(), vmax=1.0, amax=1.0)
    with pytest.raises(TeachFileError, match="no move step"):
        replay(TeachProgram(joints=1).dwell(1.0), None, vmax=1.0, amax=1.0)
    r = replay(TeachProgram(joints=1).dwell(0.04), None, vmax=1.0, amax=1.0, q_start=[0.5])
    assert r.trajectory.duration == pytest.approx(0.04)


@pytest.mark.skipif(not HAVE_ARMS, reason="robot.arms (kinematics helper) not written yet")
def test_round_trip_and_replay_on_hp6(tmp_path):
    from robot.arms import hp6

    arm = hp6()
    q_home = np.clip(np.radians([0, -90, 0, 0, -90, 0]), arm.qlim[:, 0], arm.qlim[:, 1])
    q_work = q_home + np.radians([20, 10, -10, 5, 15, 30])
    prog = TeachProgram(joints=arm.n, arm="hp6").move(q_home).gripper("open").move(q_work).gripper("close")
    path = save(prog, tmp_path / "hp6.json", arm=arm)
    assert load(path, arm=arm) == prog
    r = replay(load(path, arm=arm), arm, vmax=np.radians(150), amax=np.radians(450))
    np.testing.assert_allclose(r.trajectory.q[-1], q_work)
    assert all(arm.within_limits(q) for q in r.trajectory.q)
    assert validate(prog, arm) is prog
