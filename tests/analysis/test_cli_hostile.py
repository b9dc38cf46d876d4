"""Issue 13: the command line on hostile and careless input.

Every bad input ends with a one-line ``cpn: error: ...`` and exit code 2 (never
a traceback); a partial result never exits like a full one (3, or 130 when
interrupted); output paths are checked before the work; the model file is
never overwritten; SIGTERM removes temporary files.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from analysis import cli
from analysis.cli import report as cli_report
from analysis.cli import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_PARTIAL, main

ROOT = Path(__file__).resolve().parents[2]
MODEL = "models.classic.resource_allocation:net"


def _bad_input(capsys, argv: list[str]) -> str:
    rc = main(argv)
    cap = capsys.readouterr()
    assert rc == EXIT_BAD_INPUT, (rc, cap.err)
    assert "Traceback" not in cap.err and cap.err.startswith("cpn: error: "), cap.err
    return cap.err


@pytest.mark.parametrize("spec", ["", " ", ":", ".models", "a..b", "models.classic.", "1abc", "models.classic:1x"])
def test_malformed_model_strings(capsys, spec):
    err = _bad_input(capsys, ["report", spec])
    assert "MODEL" in err


@pytest.mark.parametrize("spec", ["sys:exit", "builtins:input", "os:getcwd", "builtins:print"])
def test_builtins_are_not_models(capsys, spec):
    err = _bad_input(capsys, ["report", spec])
    assert spec in err and "expected a cpn.Net" in err


def test_model_code_that_exits_or_reads_stdin_or_raises(tmp_path, capsys):
    f = tmp_path / "m.py"
    f.write_text(textwrap.dedent("""
        import sys
        def quits():
            sys.exit(0)
        def asks():
            return input("n? ")
        def breaks():
            return 1 / 0
    """))
    assert "called sys.exit(0)" in _bad_input(capsys, ["report", f"{f}:quits"])
    assert "EOFError" in _bad_input(capsys, ["report", f"{f}:asks"])
    err = _bad_input(capsys, ["report", f"{f}:breaks"])
    assert "ZeroDivisionError" in err and f"{f}:8" in err  # the line of 1 / 0
    g = tmp_path / "exits_on_import.py"
    g.write_text("raise SystemExit(3)\n")
    assert "called sys.exit(3)" in _bad_input(capsys, ["report", str(g)])


@pytest.mark.parametrize("value", ["1e400", "-1e400", "(", "'x", "10**10", "[1, 2", "-" * 100_000 + "1",
                                   "[" * 100_000, "1" * 5000, "(1e999,)", "{'a': float('inf')}"],
                         ids=lambda v: v if len(v) < 20 else f"{v[:3]}x{len(v)}")
def test_bad_param_values(capsys, value):
    err = _bad_input(capsys, ["report", "models.classic.philosophers:pt", "--param", f"n={value}"])
    assert "--param n=" in err


def test_param_names_and_repeats(capsys):
    _bad_input(capsys, ["report", "models.classic.philosophers:pt", "--param", "=3"])
    _bad_input(capsys, ["report", "models.classic.philosophers:pt", "--param", "1n=3"])
    err = _bad_input(capsys, ["report", "models.classic.philosophers:pt", "--param", "n=3", "--param", "n=4"])
    assert "twice" in err
    err = _bad_input(capsys, ["report", "models.classic.philosophers:pt", "--param", "n=-1"])
    assert "at least 2 philosophers" in err  # the model's own ValueError, named


@pytest.mark.parametrize("argv", [
    ["--seed", "-1"], ["--seed", "x"], ["--replications", "0"], ["--replications", "-3"], ["--steps", "-1"],
    ["--until", "nan"], ["--until", "inf"],
])
def test_bad_simulate_options(capsys, argv):
    with pytest.raises(SystemExit) as e:
        main(["simulate", "models.classic.timed_protocol:net", *argv])
    assert e.value.code == EXIT_BAD_INPUT
    assert "Traceback" not in capsys.readouterr().err


def test_explicit_monitors_must_exist(capsys):
    err = _bad_input(capsys, ["simulate", "models.classic.timed_protocol:net", "--monitors", "nosuch", "--steps", "5"])
    assert "nosuch" in err
    # the default name may be absent, and '' asks for none
    assert main(["simulate", "models.classic.simple_protocol:net", "--steps", "5"]) == 0
    assert main(["simulate", "models.classic.timed_protocol:net", "--monitors", "", "--steps", "5"]) == 0


def test_until_on_an_untimed_net_is_refused_not_a_hang(capsys):
    t0 = time.perf_counter()
    err = _bad_input(capsys, ["simulate", "models.classic.simple_protocol:net", "--until", "5"])
    assert "untimed" in err and "--steps" in err and time.perf_counter() - t0 < 30
    assert main(["simulate", "models.classic.simple_protocol:net", "--until", "5", "--steps", "20"]) == 0


@pytest.mark.parametrize("option", ["--max-nodes", "--max-arcs"])
@pytest.mark.parametrize("value", ["-1", "99999999999999999999999", "1.5", "x"])
def test_bad_limits(capsys, option, value):
    with pytest.raises(SystemExit) as e:
        main(["report", MODEL, option, value])
    assert e.value.code == EXIT_BAD_INPUT


def test_partial_never_exits_like_full(capsys):
    assert main(["report", MODEL, "--max-nodes", "3"]) == EXIT_PARTIAL
    assert "Partial" in capsys.readouterr().err
    assert main(["report", MODEL, "--max-nodes", "3", "--allow-partial"]) == 0
    assert main(["report", MODEL, "--max-nodes", "0"]) == EXIT_PARTIAL
    assert main(["report", MODEL]) == 0


def test_interrupted_exploration_exits_130(monkeypatch, capsys):
    from analysis.explore import dispatch

    real = dispatch.state_space
    calls = []

    def stop(state):
        calls.append(state)
        if len(calls) > 3:
            raise KeyboardInterrupt
        return False

    monkeypatch.setattr(dispatch, "state_space", lambda net, **kw: real(net, stop=stop, **kw))
    rc = main(["report", MODEL, "--prop", "AG not dead"])
    cap = capsys.readouterr()
    assert rc == EXIT_INTERRUPTED and "interrupted" in cap.out and "interrupted" in cap.err


def test_help_documents_exit_codes(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for code in (0, 1, 2, 3, 130):
        assert f"\n  {code} " in out


def test_internal_errors_say_so(monkeypatch, capsys):
    def boom(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli_report, "run", boom)
    rc = main(["report", MODEL])
    err = capsys.readouterr().err
    assert rc == EXIT_INTERNAL and "Traceback" in err and "internal error" in err


# -- output paths: checked first, never the model ---------------------------------------------


@pytest.fixture
def no_exploration(monkeypatch):
    from analysis.explore import dispatch

    def refuse(*a, **k):
        raise AssertionError("the state space was explored before the output path was checked")

    monkeypatch.setattr(dispatch, "state_space", refuse)


@pytest.mark.parametrize("where", ["missing", "folder", "full"])
def test_output_path_checked_before_exploring(tmp_path, capsys, no_exploration, where):
    if where == "full" and not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    out = {"missing": str(tmp_path / "no" / "r.txt"), "folder": str(tmp_path), "full": "/dev/full"}[where]
    _bad_input(capsys, ["report", MODEL, "--out", out])


def test_simulate_paths_checked_before_running(tmp_path, capsys, monkeypatch):
    from analysis.cli import simulate as cli_simulate

    monkeypatch.setattr(cli_simulate, "load_model", lambda *a: pytest.fail("loaded before the paths were checked"))
    for argv in (["--report", str(tmp_path / "r.bogus")], ["--report", str(tmp_path / "no" / "r.json")],
                 ["--log", str(tmp_path)], ["--plot", str(tmp_path / "no" / "p.png")]):
        _bad_input(capsys, ["simulate", "models.classic.timed_protocol:net", "--steps", "5", *argv])


def test_out_never_overwrites_the_model(tmp_path, capsys):
    model = tmp_path / "m.py"
    text = "from models.classic.resource_allocation import net\n"
    model.write_text(text)
    link = tmp_path / "link.py"
    link.symlink_to(model)
    for out in (model, link, tmp_path / "." / "m.py"):
        err = _bad_input(capsys, ["report", str(model), "--out", str(out)])
        assert "model" in err
    assert model.read_text() == text
    _bad_input(capsys, ["simulate", str(model), "--steps", "3", "--log", str(model)])
    assert model.read_text() == text


# -- atomic writes --------------------------------------------------------------------------


def test_symlink_target_is_written_and_the_link_kept(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("old")
    os.chmod(real, 0o640)
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    cli_report.write_atomic(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    assert oct(real.stat().st_mode & 0o777) == "0o640"


def test_stale_temp_file_of_a_killed_writer_is_removed(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".r.txt.cpn-{dead.pid}-abc.tmp"
    stale.write_text("x" * 1000)
    cli_report.write_atomic(tmp_path / "r.txt", "report")
    assert not stale.exists() and (tmp_path / "r.txt").read_text() == "report"


_SLOW_WRITER = textwrap.dedent("""
    import os, sys, time
    sys.path.insert(0, {root!r})
    real_fsync = os.fsync
    def slow_fsync(fd):
        print("writing", flush=True)
        time.sleep(60)
    os.fsync = slow_fsync
    {body}
""")


def _terminate_while_writing(tmp_path: Path, body: str) -> int:
    code = _SLOW_WRITER.format(root=str(ROOT), body=body)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         cwd=tmp_path, env=env, text=True)
    try:
        line = p.stdout.readline()
        assert line.strip() == "writing", (line, p.stderr.read())
        assert [n for n in os.listdir(tmp_path) if n.endswith(".tmp")], "no temporary file while writing"
        p.send_signal(signal.SIGTERM)
        return p.wait(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()


def test_sigterm_removes_the_temp_file_of_a_library_write(tmp_path):
    rc = _terminate_while_writing(tmp_path, "from cpn.files import write_atomic\n"
                                            "write_atomic('out.txt', 'x' * 10_000_000)")
    assert rc == -signal.SIGTERM
    assert os.listdir(tmp_path) == []


def test_sigterm_on_cpn_report_exits_130_and_leaves_no_temp_file(tmp_path):
    rc = _terminate_while_writing(tmp_path, "from analysis.cli import main\n"
                                            f"sys.exit(main(['report', {MODEL!r}, '--out', 'r.txt']))")
    assert rc == EXIT_INTERRUPTED
    assert os.listdir(tmp_path) == []


def test_exit_codes_are_documented_in_the_readme():
    text = (ROOT / "README.md").read_text()
    for code, meaning in cli.EXIT_CODES.items():
        assert f"`{code}`" in text, f"README does not document exit code {code} ({meaning})"
