"""Hostile-input fuzzing (issue 13): the count of inputs tried.

Each fuzz target runs twice: a quick profile in the default suite and a long
one marked ``slow`` (``pytest -m slow tests/fuzz``).  Every input a target
tries is counted through the ``fuzz_count`` fixture; the counts are printed
at the end of the run and written to ``.pytest_cache/fuzz-counts.json``.
"""

from __future__ import annotations

import json
from collections import Counter

import pytest

COUNTS: Counter = Counter()


@pytest.fixture
def fuzz_count(request):
    """``fuzz_count()`` counts one input for the running test's target."""
    name = request.node.originalname.replace("_long", "")

    def count() -> None:
        COUNTS[name] += 1

    return count


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if not COUNTS:
        return
    terminalreporter.write_sep("-", "hostile-input fuzzing: inputs tried")
    for name, n in sorted(COUNTS.items()):
        terminalreporter.write_line(f"{name:40} {n}")
    terminalreporter.write_line(f"{'total':40} {sum(COUNTS.values())}")
    try:
        path = config.rootpath / ".pytest_cache" / "fuzz-counts.json"
        path.parent.mkdir(exist_ok=True)
        path.write_text(json.dumps(dict(COUNTS), indent=1))
    except OSError:
        pass
