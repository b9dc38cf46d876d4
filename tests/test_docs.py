"""Every code block of the README and of ``docs/`` runs (issue 12: the README tour had rotted).

How a Markdown file's fenced blocks are run:

* ```` ```python ```` blocks are executed in order, in one namespace per file (a later block
  may use what an earlier one defined), in a temporary working directory;
* ```` ```bash ```` / ```` ```sh ```` / ```` ```console ```` blocks: every ``cpn ...`` command
  (also after ``&&``) is run through :func:`analysis.cli.main` and must exit with the code its
  line's comment names (``# exit 1``), else 0; set-up commands that install or run the test
  suite itself (:data:`NOT_RUN`) are recognised and not run; any other command fails the test,
  so a new kind of command in the docs needs a decision here;
* the working directory holds the reference CPN Tools files of ``tests/data/cpn`` unpacked
  (``7-2LimitProtocol.cpn``, ...), so a doc may run ``cpn report FILE.cpn`` on them;
* other blocks (```` ```text ````, ```` ```ebnf ````, a bare ```` ``` ````) are output samples,
  grammars and signature summaries, not programs.

:data:`NOT_RUN_PYTHON` lists the Python blocks that are not run, each with its reason.
"""

from __future__ import annotations

import re
import shlex
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md"), ROOT / "notebooks" / "README.md"])

#: set-up and maintenance commands that the docs show but this test does not run, and why
NOT_RUN = {
    ("pip", "install"): "installs the project (the test runs inside that installation)",
    ("python", "-m", "pip"): "installs packages",
    ("python", "-m", "pytest"): "runs the test suite this test is part of",
    ("pytest",): "runs the test suite this test is part of",
    ("apt-get",): "installs system packages (needs root)",
    ("python", "notebooks/_build.py"): "rewrites the notebooks in the checkout; tests/notebooks runs them",
}

#: (file name, first line of the block) -> why that Python block is not run
NOT_RUN_PYTHON = {
    ("distributed.md", 'import ray\nfrom analysis.explore.partitioned import RayBackend, distributed_state_space'):
        "connects to a running Ray cluster (ray.init(address='auto')); tests/analysis/test_distributed.py "
        "runs the same calls on a local Ray",
    ("distributed.md", 'ray.init(address="ray://head-host:10001",'):
        "connects to a remote Ray cluster by address",
}

FENCE = re.compile(r"^```([\w-]*)\s*$")


def blocks(path: Path) -> list[tuple[str, int, str]]:
    """``(language, line number of the first code line, code)`` of each fenced block."""
    out = []
    lang, start, body = None, 0, []
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        m = FENCE.match(line.strip()) if line.startswith("```") else None
        if lang is None:
            if m:
                lang, start, body = m.group(1), i + 1, []
        elif line.strip() == "```":
            out.append((lang, start, "\n".join(body) + "\n"))
            lang = None
        else:
            body.append(line)
    assert lang is None, f"{path.name}: a code block opened at line {start - 1} is never closed"
    return out


def _not_run(argv: list[str]) -> str | None:
    for prefix, why in NOT_RUN.items():
        if tuple(argv[: len(prefix)]) == prefix:
            return why
    return None


def run_shell(path: Path, line_no: int, code: str, capsys: pytest.CaptureFixture) -> int:
    """Run the block's ``cpn`` commands; the number of commands run or recognised as set-up."""
    from analysis.cli import main

    ran = 0
    for k, raw in enumerate(code.splitlines()):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        want = re.search(r"#.*\bexit (\d+)", line)
        expected = int(want.group(1)) if want else 0
        words = shlex.split(line, comments=True)
        segments: list[list[str]] = [[]]
        for w in words:
            if w == "&&":
                segments.append([])
            else:
                segments[-1].append(w)
        for argv in segments:
            where = f"{path.name}:{line_no + k}: {' '.join(argv)}"
            if _not_run(argv):
                ran += 1  # recognised, deliberately not run
                continue
            assert argv and argv[0] == "cpn", (f"{where}: a command this test does not know how to run; "
                                               f"run it here or add it to NOT_RUN with the reason")
            rc = main(argv[1:])
            out = capsys.readouterr()
            assert rc == expected, f"{where}: exit code {rc}, the doc says {expected}\n{out.out[-2000:]}{out.err[-2000:]}"
            ran += 1
    return ran


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(ROOT)) for p in FILES])
def test_code_blocks_run(path, tmp_path, monkeypatch, capsys):
    import gzip

    for gz in (ROOT / "tests" / "data" / "cpn").glob("*.cpn.gz"):
        (tmp_path / gz.name[:-3]).write_bytes(gzip.decompress(gz.read_bytes()))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["doc"])
    ns: dict = {"__name__": "__main__"}
    counted = 0
    for lang, line_no, code in blocks(path):
        if lang == "python":
            if (path.name, "\n".join(code.splitlines()[:2])) in NOT_RUN_PYTHON \
                    or (path.name, code.splitlines()[0]) in NOT_RUN_PYTHON:
                continue
            try:
                exec(compile(code, f"{path.relative_to(ROOT)}:{line_no}", "exec"), ns)
            except Exception as e:
                pytest.fail(f"{path.relative_to(ROOT)}, the Python block at line {line_no} fails: "
                            f"{type(e).__name__}: {e}")
            capsys.readouterr()
            counted += 1
        elif lang in ("bash", "sh", "console", "shell"):
            counted += run_shell(path, line_no, code, capsys)
    assert counted or not any(lang in ("python", "bash", "sh") for lang, _, _ in blocks(path))


def test_the_not_run_lists_name_existing_blocks():
    firsts = {(p.name, "\n".join(c.splitlines()[:n])) for p in FILES for lang, _, c in blocks(p)
              if lang == "python" for n in (1, 2)}
    for key in NOT_RUN_PYTHON:
        assert key in firsts, f"NOT_RUN_PYTHON names a block that is gone: {key}"


def test_readme_first_screen_has_exactly_two_setup_commands():
    lang, _, code = blocks(ROOT / "README.md")[0]
    commands = [ln for ln in code.splitlines() if ln.strip() and not ln.strip().startswith("#")]
    assert lang == "bash" and len(commands) == 2
    assert commands[0].startswith("pip install -e '.[dev]' && cpn report models.controller:net")
    assert commands[1].strip() == "python -m pytest -q"
