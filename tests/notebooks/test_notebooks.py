"""Run every tutorial notebook top to bottom with nbclient and check key outputs.

The notebooks live in ``notebooks/`` (built by ``notebooks/_build.py``) and are
stored without outputs.  Each one is executed in a fresh kernel with the
working directory ``notebooks/``.  The kernel is a private kernelspec written
to a temporary directory that runs *this* interpreter (``sys.executable -m
ipykernel_launcher``) with the checkout on ``PYTHONPATH``, so the test works on
a fresh machine whatever kernels are (or are not) installed.

The tests skip, with the reason, only when nbclient, nbformat or ipykernel is
not installed.  A failing cell fails the test with its source and traceback.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
CELL_TIMEOUT = 120  # seconds per cell
KERNEL_NAME = "cpn-notebook-test"

_missing = [m for m in ("nbformat", "nbclient", "ipykernel") if not __import__("importlib.util").util.find_spec(m)]
pytestmark = pytest.mark.skipif(
    bool(_missing),
    reason=f"notebook tests need {', '.join(_missing)} (pip install -e '.[dev]')",
)

# notebook -> checks on its outputs: substrings of text outputs, MIME types that must appear
EXPECT: dict[str, dict[str, list[str]]] = {
    "01_quick_start.ipynb": {
        "text": ["State Space", "Nodes:  34", "Counterexample (path of 4 steps)", "is a dead marking",
                 "Fairness Properties", "11 nodes, 30 arcs"],
        "mime": ["image/svg+xml"],
    },
    "02_robot_controller.ipynb": {
        "text": ["State Space", "Liveness Properties", "safe          holds", "FAILS",
                 "Counterexample", "is a dead marking"],
        "mime": ["image/svg+xml"],
    },
    "03_extending_a_subnet.ipynb": {
        "text": ["reliable link", "lossy, no retransmission", "FAILS", "Counterexample"],
        "mime": ["image/svg+xml"],
    },
    "04_trajectory_accuracy.ipynb": {
        "text": ["mean_error_mm", "servo_max_error_mm", "line ramped"],
        "mime": ["image/png"],
    },
    "05_cycle_performance.ipynb": {
        "text": ["Cartesian cycle time", "underruns", "Performance report", "latency_ms"],
        "mime": ["image/png"],
    },
}

# Notebooks that depend on work not landed yet: name -> reason (xfail, strict=False).
PENDING: dict[str, str] = {}


@pytest.fixture(scope="session")
def kernel_name(tmp_path_factory: pytest.TempPathFactory):
    """A kernelspec for this interpreter, in a private JUPYTER_PATH."""
    base = tmp_path_factory.mktemp("jupyter")
    spec = base / "kernels" / KERNEL_NAME
    spec.mkdir(parents=True)
    pythonpath = os.pathsep.join([str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Python 3 (cpn notebook tests)",
        "language": "python",
        "env": {"PYTHONPATH": pythonpath, "MPLBACKEND": "module://matplotlib_inline.backend_inline"},
    }))
    old = os.environ.get("JUPYTER_PATH")
    os.environ["JUPYTER_PATH"] = os.pathsep.join([str(base)] + ([old] if old else []))
    try:
        yield KERNEL_NAME
    finally:
        if old is None:
            os.environ.pop("JUPYTER_PATH", None)
        else:
            os.environ["JUPYTER_PATH"] = old


def _text_of(output) -> str:
    if output.get("output_type") == "stream":
        return output.get("text", "")
    if output.get("output_type") == "error":
        return "\n".join(output.get("traceback", []))
    return output.get("data", {}).get("text/plain", "")


def _cell_text(cell) -> str:
    """A cell's outputs as one text: consecutive outputs of one stream are one text (the
    kernel may send a print in pieces), the others one per line."""
    parts: list[list] = []
    for o in cell.get("outputs", []):
        stream = o.get("name") if o.get("output_type") == "stream" else None
        if stream is not None and parts and parts[-1][0] == stream:
            parts[-1][1] += _text_of(o)
        else:
            parts.append([stream, _text_of(o)])
    return "\n".join(t for _, t in parts)


def _failing_cell(nb):
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                return i, cell, out
    return None


def run_notebook(path: Path, kernel: str):
    """Execute *path* in a fresh kernel (cwd = notebooks/); return (notebook, seconds)."""
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError

    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name=kernel,
                            resources={"metadata": {"path": str(NOTEBOOKS)}})
    t0 = time.perf_counter()
    try:
        client.execute()
    except (CellExecutionError, CellTimeoutError) as exc:
        found = _failing_cell(nb)
        if found is None:
            pytest.fail(f"{path.name}: {type(exc).__name__}: {exc}", pytrace=False)
        i, cell, out = found
        import re

        tb = re.sub(r"\x1b\[[0-9;]*m", "", "\n".join(out.get("traceback", [])))
        pytest.fail(
            f"{path.name}: cell {i} failed ({out.get('ename')}: {out.get('evalue')})\n"
            f"--- cell source ---\n{cell.source}\n--- traceback ---\n{tb}",
            pytrace=False,
        )
    return nb, time.perf_counter() - t0


def test_every_notebook_is_listed():
    found = sorted(p.name for p in NOTEBOOKS.glob("[0-9]*.ipynb"))
    assert found, f"no notebooks in {NOTEBOOKS}"
    assert set(found) <= set(EXPECT), f"add checks for {sorted(set(found) - set(EXPECT))}"


def test_notebooks_stored_without_outputs():
    import nbformat

    for path in sorted(NOTEBOOKS.glob("[0-9]*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        dirty = [i for i, c in enumerate(nb.cells) if c.cell_type == "code" and (c.outputs or c.execution_count)]
        assert not dirty, f"{path.name}: cells {dirty} have stored outputs; rebuild with python notebooks/_build.py"


def _params():
    out = []
    for name in EXPECT:
        marks = []
        if name in PENDING:
            marks.append(pytest.mark.xfail(reason=PENDING[name], strict=False))
        out.append(pytest.param(name, marks=marks, id=name.split("_")[0]))
    return out


@pytest.mark.parametrize("name", _params())
def test_notebook_runs(name: str, kernel_name: str):
    path = NOTEBOOKS / name
    if not path.exists():
        pytest.fail(f"{name} is missing; build it with python notebooks/_build.py", pytrace=False)
    nb, seconds = run_notebook(path, kernel_name)
    print(f"{name}: {seconds:.1f} s")
    texts = "\n".join(_cell_text(c) for c in nb.cells if c.cell_type == "code")
    mimes = {k for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) for k in o.get("data", {})}
    for needle in EXPECT[name]["text"]:
        assert needle in texts, f"{name}: no output contains {needle!r}"
    for mime in EXPECT[name]["mime"]:
        assert mime in mimes, f"{name}: no {mime} output (got {sorted(mimes)})"
