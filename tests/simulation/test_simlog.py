"""Simulation log: write/read round trip and replay."""

from __future__ import annotations

import json

import pytest

import cpn
from cpn.monitors import CountTransitionOccurrences
from cpn.simlog import LogFormatError, read_log, replay, write_log
from cpn.simulator import Simulator


def test_round_trip_and_replay(tmp_path, nets):
    net = nets.philosophers(4)
    sim = Simulator(net, seed=5, log=True)
    sim.run(steps=12)
    path = tmp_path / "run.jsonl"
    write_log(sim.log, path, net=net, seed=5)
    lines = path.read_text().splitlines()
    assert json.loads(lines[0]) == {"format": "cpn-simulation-log", "version": 1, "net": net.name, "seed": 5}
    entries = read_log(path, net)
    assert [(e.step, e.time, e.binding_element) for e in entries] == [tuple(e) for e in sim.log]
    assert replay(net, entries) == sim.state


def test_timed_replay_and_structured_values(tmp_path):
    from models.classic import performance_protocol as pp

    net = pp.net()
    sim = Simulator(net, seed=1, log=True)
    sim.run(steps=60)
    path = tmp_path / "pp.jsonl"
    write_log(sim.log, path, net=net)
    entries = read_log(path, net)
    cnt = CountTransitionOccurrences("Receive Packet")
    again = Simulator(net, seed=999, monitors=[cnt])
    assert replay(net, entries, simulator=again) == sim.state
    assert cnt.count == sum(e.binding_element.transition.label == "Protocol'Receive Packet" for e in sim.log)


def test_replay_rejects_a_step_not_enabled(tmp_path, nets):
    net = nets.ring()
    sim = Simulator(net, seed=0, log=True)
    sim.run(steps=3)
    bad = sim.log[1:]  # skip the first step
    if bad[0].binding_element in net.enabled(net.initial_state):
        bad = sim.log[:1] * 2
    with pytest.raises(cpn.NotEnabledError, match="replay step"):
        replay(net, bad)


def test_bad_files(tmp_path, nets):
    net = nets.ring()
    p = tmp_path / "x.jsonl"
    p.write_text("")
    with pytest.raises(LogFormatError, match="empty"):
        read_log(p, net)
    p.write_text('{"format": "other"}\n')
    with pytest.raises(LogFormatError, match="header"):
        read_log(p, net)
    p.write_text('{"format": "cpn-simulation-log", "version": 1}\n{"step": 1, "time": 0, "transition": "Go", "binding": {"p": "ph(1)"}}\n')
    with pytest.raises(LogFormatError, match="line 2"):
        read_log(p, net)
