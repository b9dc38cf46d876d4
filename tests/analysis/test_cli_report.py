"""``cpn report`` (analysis.cli.report)."""

from __future__ import annotations

import json
import os

import pytest

from analysis.cli import report as cli_report
from analysis.cli import main

pytest.importorskip("models.classic.resource_allocation")
MODEL = "models.classic.resource_allocation:net"


def test_text_to_stdout(capsys):
    assert main(["report", MODEL]) == 0
    out = capsys.readouterr().out
    assert "CPN Tools state space report for:" in out and "     Nodes:  13" in out


def test_json_to_file_with_summary(tmp_path, capsys):
    path = tmp_path / "r.json"
    assert main(["report", MODEL, "--format", "json", "--out", str(path)]) == 0
    out = capsys.readouterr().out
    assert "13 nodes, 20 arcs, Full" in out and str(path) in out
    d = json.loads(path.read_text())
    assert d["statistics"]["nodes"] == 13 and d["liveness"]["dead_markings"] == []
    assert [p for p in os.listdir(tmp_path) if p.startswith(".cpn-report-")] == []


def test_params_and_limits(capsys):
    pytest.importorskip("models.classic.limit_protocol")
    assert main(["report", "models.classic.limit_protocol:net", "--param", "limit=2", "--param", "packets=1",
                 "--format", "json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert (d["statistics"]["nodes"], d["statistics"]["arcs"]) == (26, 53)
    assert main(["report", "models.classic.limit_protocol:net", "--max-nodes", "5", "--format", "json"]) == 3
    d = json.loads(capsys.readouterr().out)
    assert d["statistics"]["status"] == "Partial" and d["statistics"]["nodes"] <= 5


def test_prop_failure_exit_code_and_counterexample(tmp_path, capsys):
    pytest.importorskip("analysis.logic.ctl")
    pytest.importorskip("models.classic.simple_protocol")
    rc = main(["report", "models.classic.simple_protocol:net", "--prop", "EF dead", "--prop", "AG not dead",
               "--format", "json", "--out", str(tmp_path / "r.json")])
    out = capsys.readouterr().out
    assert rc == 1
    assert "EF" in out and "true" in out
    assert "Counterexample" in out


def test_prop_holds(capsys):
    pytest.importorskip("analysis.logic.ctl")
    assert main(["report", MODEL, "--prop", "AG not dead"]) == 0
    assert "Properties" in capsys.readouterr().out


def test_bad_model_is_a_clear_error(capsys):
    assert main(["report", "no.such.module:net"]) == 2
    assert "cannot import" in capsys.readouterr().err


def test_devices_are_written_not_replaced(tmp_path):
    if not os.path.exists(os.devnull) or os.path.isfile(os.devnull):
        pytest.skip("no null device")
    before = os.stat(os.devnull)
    cli_report.write_atomic(os.devnull, "x")
    assert not os.path.isfile(os.devnull) and os.stat(os.devnull).st_rdev == before.st_rdev


def test_atomic_write_keeps_old_report(tmp_path, monkeypatch):
    path = tmp_path / "r.txt"
    path.write_text("old report")

    def boom(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_report.os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        cli_report.write_atomic(str(path), "new")
    assert path.read_text() == "old report"
    assert os.listdir(tmp_path) == ["r.txt"]


def test_model_declared_properties_are_checked(tmp_path, capsys):
    """Properties a model declares with cpn.Net(properties=...) are checked by
    `cpn report`; a failing one gives exit code 1 and its counterexample."""
    from analysis import cli

    model = tmp_path / "claims.py"
    model.write_text(
        "import cpn\n"
        "def net(claim='AG not dead'):\n"
        "    top = cpn.Module('Top')\n"
        "    a = top.place('A', cpn.UNIT, init=[()])\n"
        "    b = top.place('B', cpn.UNIT)\n"
        "    t = top.transition('T')\n"
        "    top.arc(a, t); top.arc(t, b)\n"
        "    return cpn.Net(top, properties={'claim': claim})\n"
    )
    out = tmp_path / "r.json"
    code = cli.main(["report", str(model), "--format", "json", "--out", str(out), "--no-progress"])
    captured = capsys.readouterr().out
    assert code == 1
    assert "claim:" in captured and "Counterexample" in captured
    code = cli.main(["report", str(model), "--param", "claim='EF marked(\"Top\\'B 1\")'", "--format", "json",
                     "--out", str(out), "--no-progress"])
    assert code == 0
    assert "claim: EF" in capsys.readouterr().out
    code = cli.main(["report", str(model), "--no-model-properties", "--format", "json", "--out", str(out),
                     "--no-progress"])
    assert code == 0


def test_properties_on_a_partial_space_are_not_conclusive(tmp_path, capsys):
    """A property that 'holds' on a Partial space gives exit code 3 (not 0),
    and the text report warns that the results are not conclusive."""
    from analysis import cli

    model = tmp_path / "chain.py"
    model.write_text(
        "import cpn\n"
        "N = cpn.colours.integer('N', 0, 20)\n"
        "def net():\n"
        "    top = cpn.Module('Top')\n"
        "    c = top.place('C', N, init=[0])\n"
        "    bad = top.place('Unsafe', cpn.UNIT)\n"
        "    x = cpn.var('x', N)\n"
        "    t = top.transition('Step', guard=lambda x: x < 20)\n"
        "    top.arc(c, t, x); top.arc(t, c, lambda x: x + 1)\n"
        "    u = top.transition('Fail', guard=lambda x: x == 11)\n"
        "    top.arc(c, u, x); top.arc(u, bad)\n"
        "    return cpn.Net(top)\n"
    )
    prop = "AG not marked(\"Top'Unsafe 1\")"
    assert cli.main(["report", str(model), "--max-nodes", "5", "--prop", prop, "--no-progress"]) == 3
    text = capsys.readouterr().out
    assert "Warning: the state space is Partial (max_nodes)" in text
    assert cli.main(["report", str(model), "--max-nodes", "5", "--prop", prop, "--allow-partial",
                     "--no-progress"]) == 0
    capsys.readouterr()
    assert cli.main(["report", str(model), "--prop", prop, "--no-progress"]) == 1


def test_a_closed_pipe_ends_quietly(tmp_path):
    # `cpn report ... | head -1`: the reader goes away
    import subprocess
    import sys

    code = "from analysis.cli import main; import sys; sys.exit(main(sys.argv[1:]))"
    p = subprocess.Popen([sys.executable, "-c", code, "report", "models.classic.simple_protocol:net",
                          "--format", "html", "--out", str(tmp_path / "r.html"), "--prop", "EF dead",
                          "--prop", "AG not dead"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # before the model is even loaded: the first line written hits a closed pipe
    err = p.stderr.read().decode()
    rc = p.wait()
    assert "Traceback" not in err and rc == 141, (rc, err)


# --------------------------------------------------------------------------- user's first hour (issue 12)
def test_show_dead_prints_each_dead_marking_and_a_path_that_replays(capsys):
    from analysis import state_space
    from models.classic import simple_protocol

    assert main(["report", "models.classic.simple_protocol:net", "--show", "dead", "--show-limit", "2"]) == 0
    out = capsys.readouterr().out
    ss = state_space(simple_protocol.net())
    dead = ss.dead_markings()
    assert f"Dead markings: {len(dead)} (nodes {', '.join(map(str, dead[:10]))}" in out
    shown = out.split(f"Dead markings: {len(dead)} (")[1]            # after the report: the --show dead part
    block = shown.split(f"Dead marking {dead[0]}:\n")[1]
    marking = ss.net.format_state(ss.state(dead[0])).splitlines()
    assert block.splitlines()[: len(marking)] == ["  " + ln for ln in marking]
    if len(dead) > 2:
        assert f"... {len(dead) - 2} more dead markings" in out
    path = shown.split(f"Path to node {dead[0]} (")[1].splitlines()[2:]
    assert [ln.strip() for ln in path[: len(ss.path_to(dead[0]))]] == [
        f"{ss.net.format_binding(be)} -> node {n}"
        for be, n in zip(ss.path_to(dead[0]), ss.nodes_in_path(dead[0])[1:])]


def test_path_to_a_node_and_a_clear_error_for_a_missing_one(capsys):
    assert main(["report", MODEL, "--path", "5", "--format", "json"]) == 0
    err = capsys.readouterr().err
    assert "Path to node 5 (" in err and "  node 1" in err          # json on stdout, notes on stderr
    assert main(["report", MODEL, "--path", "99"]) == 2
    assert "--path 99: no node 99 in the state space of" in capsys.readouterr().err


def test_timed_net_without_condense_says_so_before_exploring(capsys):
    model = "models.classic.timed_protocol:net"
    assert main(["report", model, "--max-nodes", "30", "--format", "json", "--allow-partial"]) == 0
    err = capsys.readouterr().err
    assert "TimedProtocol is a timed net, explored without --condense" in err and "Use --condense" in err
    assert main(["report", model, "--condense", "--max-nodes", "30", "--format", "json", "--allow-partial"]) == 0
    assert "explored without --condense" not in capsys.readouterr().err
    assert main(["report", MODEL, "--format", "json"]) == 0                           # untimed: no note
    assert "--condense" not in capsys.readouterr().err


def test_property_names_reach_json_and_html_once(tmp_path, capsys):
    rc = main(["report", "models.controller:net", "--param", "fault=lost_ack", "--format", "json",
               "--out", str(tmp_path / "r.json")])
    assert rc == 1
    out = capsys.readouterr().out
    assert "fails for (c, k) = (1, -2): AG" in out
    d = json.loads((tmp_path / "r.json").read_text())
    names = [p["name"] for p in d["properties"]]
    assert names[:9] == ["terminal", "can_finish", "finishes", "safe", "buffer", "can_ack", "acknowledged",
                         "can_answer", "answered"]
    from models.controller import net

    assert names == list(net().properties)
    ack = d["properties"][names.index("acknowledged")]
    assert ack["holds"] is False and ack["instance"] == {"c": 1, "k": -2}
    assert main(["report", "models.controller:net", "--param", "fault=lost_ack", "--format", "html",
                 "--out", str(tmp_path / "r.html")]) == 1
    page = (tmp_path / "r.html").read_text()
    assert page.count("class='prop'") == len(names)
    for name in names:
        assert page.count(f"<b>{name}</b>") == 1
