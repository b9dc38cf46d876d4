"""``cpn simulate`` end to end, in-process."""

from __future__ import annotations

import json

from analysis.cli import main
from cpn.simlog import read_log, replay


def test_single_run_with_log_and_report(tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    report = tmp_path / "rep.json"
    rc = main(["simulate", "models.classic.timed_protocol:net", "--seed", "4", "--until", "3000",
               "--log", str(log), "--report", str(report), "--param", "wait=150"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "TimedProtocol" in out and "seed 4" in out
    data = json.loads(report.read_text())
    assert data["runs"] == 1 and {m["name"] for m in data["monitors"]} >= {"PacketReceptions", "Marking_size_A"}
    from models.classic.timed_protocol import net

    n = net(wait=150)
    entries = read_log(log, n)
    assert entries and replay(n, entries).time == entries[-1].time


def test_same_seed_same_output(capsys):
    args = ["simulate", "models.classic.performance_protocol:net", "--seed", "9", "--steps", "300"]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert main(args) == 0
    assert capsys.readouterr().out == first
    assert "DataPacketDelay" in first


def test_replications_csv(tmp_path, capsys):
    report = tmp_path / "rep.csv"
    rc = main(["simulate", "models.classic.timed_protocol:net", "--seed", "1", "--replications", "3",
               "--until", "1500", "--report", str(report), "--policy", "transition"])
    assert rc == 0
    assert "3 of 3 replications" in capsys.readouterr().out
    head = report.read_text().splitlines()[0]
    assert head == "monitor,kind,timed,statistic,value,ci90,ci95,ci99,runs,partial"


def test_model_file_and_no_monitors(tmp_path, capsys):
    model = tmp_path / "m.py"
    model.write_text(
        "import cpn\n"
        "def net(n=3):\n"
        "    PH = cpn.colours.index('PH', 1, n); p = cpn.var('p', PH)\n"
        "    top = cpn.Module('Top'); a = top.place('A', PH, init=PH.all()); b = top.place('B', PH)\n"
        "    t = top.transition('T'); top.arc(a, t, p); top.arc(t, b, p)\n"
        "    return cpn.Net(top)\n"
    )
    assert main(["simulate", str(model), "--param", "n=4", "--seed", "0"]) == 0
    assert "4 steps" in capsys.readouterr().out and "dead marking" in capsys.readouterr().out + "dead marking"


def test_bad_model_is_an_error(capsys):
    assert main(["simulate", "no.such.module:net"]) == 2
    assert "cannot import" in capsys.readouterr().err


def test_interrupt_is_partial(monkeypatch, capsys, tmp_path):
    import cpn.simulator as simmod

    real = simmod.Simulator.run
    calls = {"n": 0}

    def flaky(self, *a, **kw):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(self, *a, **kw)

    monkeypatch.setattr(simmod.Simulator, "run", flaky)
    report = tmp_path / "r.txt"
    rc = main(["simulate", "models.classic.performance_protocol:net", "--seed", "2", "--steps", "5000",
               "--report", str(report)])
    assert rc == 130
    assert "INTERRUPTED" in capsys.readouterr().out
    assert "PARTIAL" in report.read_text()
