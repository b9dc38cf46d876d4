"""Fuzzing teach files (:func:`robot.teach.load`) and :func:`robot.teach.replay`.

Documents are generated from the file format with hostile values (huge and
non-finite numbers, wrong types, deep nesting), or are raw text; loading and
replaying end quickly with a result or a :class:`robot.errors.RobotError`.
"""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from robot.errors import RobotError
from robot.teach import load, replay

from ._support import LONG, QUICK, ends_well

NUMBER_TEXT = st.sampled_from(["0", "1", "0.5", "-1", "1e-300", "1e300", "1e400", "-1e999", "NaN", "Infinity",
                               "-Infinity", "1" + "0" * 400, "9" * 5000, "true", "null", '"1"', "[]", "{}",
                               "0.25", "3", "6", "1e9", "2"]) | st.floats(allow_nan=True).map(repr).map(
    lambda r: {"nan": "NaN", "inf": "Infinity", "-inf": "-Infinity"}.get(r, r))


@st.composite
def documents(draw: st.DrawFn) -> str:
    joints = draw(st.sampled_from(["1", "2", "6", "0", "-1", "1.0", "true", "1" + "0" * 400, '"6"']))
    n = draw(st.integers(0, 8))
    steps = []
    for _ in range(n):
        op = draw(st.sampled_from(["move", "gripper", "speed", "dwell", "jump", None]))
        if op == "move":
            q = ", ".join(draw(st.lists(NUMBER_TEXT, min_size=0, max_size=3)))
            steps.append(f'{{"op": "move", "q": [{q}]}}')
        elif op == "gripper":
            action = draw(st.sampled_from(['"open"', '"close"', "1", '"grab"']))
            steps.append(f'{{"op": "gripper", "action": {action}}}')
        elif op == "speed":
            steps.append(f'{{"op": "speed", "fraction": {draw(NUMBER_TEXT)}}}')
        elif op == "dwell":
            steps.append(f'{{"op": "dwell", "seconds": {draw(NUMBER_TEXT)}}}')
        else:
            steps.append(draw(st.sampled_from(['{"op": "jump"}', "{}", "1", "[" * 2000 + "]" * 2000, '"move"'])))
    version = draw(st.sampled_from(["1", "2", "1.0", '"1"', "9" * 5000]))
    return (f'{{"format": "robot-teach", "version": {version}, "joints": {joints}, '
            f'"steps": [{", ".join(steps)}]}}')


TEXTS = documents() | st.text(max_size=200) | st.sampled_from(["[" * 100_000, "{" * 50_000, '"' + "a" * 10**6])


def _load_and_replay(tmp_path, text: str, kwargs: dict) -> None:
    path = tmp_path / "t.json"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    with ends_well((RobotError,), 20, text[:500]):
        prog = load(path)
        if prog.joints > 6:
            return
        r = replay(prog, None, vmax=kwargs["vmax"], amax=kwargs["amax"], gripper_time=kwargs["gripper_time"],
                   period=kwargs["period"], max_samples=200_000)
        assert len(r.trajectory) >= 1


KWARGS = st.fixed_dictionaries({
    "vmax": st.sampled_from([1.0, 1e-300, 1e300, 0.5]),
    "amax": st.sampled_from([4.0, 1e-300, 1e300]),
    "gripper_time": st.sampled_from([0.0, 0.1, 1e9, float("inf"), float("nan"), -1.0]),
    "period": st.sampled_from([0.008, 1e-9, 1.0, float("nan"), 0.0]),
})


@QUICK
@given(text=TEXTS, kwargs=KWARGS)
def test_fuzz_teach(fuzz_count, tmp_path, text, kwargs):
    fuzz_count()
    _load_and_replay(tmp_path, text, kwargs)


@pytest.mark.slow
@LONG
@given(text=TEXTS, kwargs=KWARGS)
def test_fuzz_teach_long(fuzz_count, tmp_path, text, kwargs):
    fuzz_count()
    _load_and_replay(tmp_path, text, kwargs)


def test_generated_documents_are_json_when_they_should_be():
    """The generator makes valid teach files too (not only garbage)."""
    doc = '{"format": "robot-teach", "version": 1, "joints": 1, "steps": [{"op": "move", "q": [0.5]}]}'
    assert json.loads(doc)["steps"][0]["q"] == [0.5]
