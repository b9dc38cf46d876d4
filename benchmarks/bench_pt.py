"""Benchmark: the compiled backend on the Model Checking Contest's P/T nets of the scale issue.

Run ``python benchmarks/bench_pt.py [INSTANCE ...] [--python-nodes N] [--no-report] [--repeat K]``.

Per instance (default: Philosophers-PT-000010, TokenRing-PT-010,
SharedMemory-PT-000010, Kanban-PT-00005, FMS-PT-00005 from
``../shared/reference/mcc``) it prints:

- ``load s``: wall seconds of :func:`cpn.pnml.load`;
- ``unfold s``: CPU seconds of :func:`cpn.unfold.unfold` and of the place invariants of the
  compact layout (:func:`analysis.explore.compiled.exclusive.exclusive_groups`): load-time work,
  made once per net;
- the compiled backend's full exploration: states, arcs, CPU seconds
  (``time.process_time`` around the exploration of the unfolding, the best of
  ``--repeat`` runs after a short warm-up run so that loading numba's cached
  kernels is not counted), states
  per CPU second, and the bytes it holds per state and per arc (its arrays
  trimmed to what was found, from ``ss.backend_info``: packed rows, the hash
  table, the first arc and parent arc of each node; target and binding
  element of each arc), and its peak (with the buffers' room to grow);
- whether states and arcs match ``expected.json``;
- the Python backend on the first ``--python-nodes`` states (default 20,000):
  states per CPU second and traced peak bytes per state (``tracemalloc``;
  arcs included);
- the wall seconds of ``cpn report MODEL --format json`` in a fresh process
  (loading, exploration, SCC graph and every report section), unless
  ``--no-report``.

Timings vary with the machine's load; compare the rates within one run.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

from analysis import state_space
from analysis.explore.compiled import compiled_state_space
from analysis.explore.compiled.exclusive import exclusive_groups
from cpn import pnml
from cpn.unfold import unfold

MCC = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "mcc"
DEFAULT = ["Philosophers-PT-000010", "TokenRing-PT-010", "SharedMemory-PT-000010", "Kanban-PT-00005",
           "FMS-PT-00005"]


def compiled_run(net, repeat: int = 1) -> dict:
    c0 = time.process_time()
    u = unfold(net)
    exclusive_groups(u)  # the place invariants of the compact layout: load-time work, kept with the unfolding
    unfolding = time.process_time() - c0
    compiled_state_space(net, u, max_nodes=2000, progress=False)  # warm-up: kernels loaded
    cpu = float("inf")
    for _ in range(repeat):
        gc.collect()
        c0 = time.process_time()
        ss = compiled_state_space(net, u, progress=False)
        cpu = min(cpu, time.process_time() - c0)
    info = ss.backend_info
    return {"states": ss.num_nodes, "arcs": ss.num_arcs, "status": ss.status, "cpu": cpu, "unfold": unfolding,
            "rate": ss.num_nodes / cpu, "words": info["words per state"],
            "b_state": info["bytes for nodes"] / max(1, ss.num_nodes),
            "b_arc": info["bytes for arcs"] / max(1, ss.num_arcs), "peak_mb": info["peak bytes"] / 2**20}


def python_run(net, nodes: int) -> dict:
    gc.collect()
    c0 = time.process_time()
    ss = state_space(net, backend="python", max_nodes=nodes, progress=False)
    cpu = time.process_time() - c0
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    ss2 = state_space(net, backend="python", max_nodes=nodes, progress=False)
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    return {"states": ss.num_nodes, "cpu": cpu, "rate": ss.num_nodes / cpu, "b_state": peak / ss2.num_nodes}


def report_wall(path: Path) -> float:
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "report.json")
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "analysis.cli", "report", str(path), "--format", "json",
                            "--out", out, "--no-progress"], capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if r.returncode not in (0, 1):
            raise RuntimeError(f"cpn report {path} exited {r.returncode}: {r.stderr.strip()[-400:]}")
        return wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("instances", nargs="*", default=DEFAULT)
    ap.add_argument("--mcc", type=Path, default=MCC)
    ap.add_argument("--python-nodes", type=int, default=20000, help="states the Python backend explores (0: skip)")
    ap.add_argument("--no-report", action="store_true", help="skip the cpn report wall time")
    ap.add_argument("--repeat", type=int, default=1, help="compiled explorations timed; the best counts")
    args = ap.parse_args(argv)
    if not args.mcc.is_dir():
        print(f"MCC folder {args.mcc} is missing", file=sys.stderr)
        return 2
    expected = json.loads((args.mcc / "expected.json").read_text())
    print(f"{'instance':24s} {'load s':>6s} {'unfold':>6s} {'states':>9s} {'arcs':>10s} {'CPU s':>6s} {'states/s':>9s} "
          f"{'B/state':>7s} {'B/arc':>5s} {'peak MB':>7s} {'check':>5s} | {'py states/s':>11s} {'py B/state':>10s} "
          f"{'ratio':>6s} | {'report s':>8s}")
    for name in args.instances:
        path = args.mcc / name / "model.pnml"
        t0 = time.perf_counter()
        net = pnml.load(path)
        load = time.perf_counter() - t0
        c = compiled_run(net, args.repeat)
        e = expected.get(name, {})
        check = "-" if "states" not in e else (
            "OK" if (c["states"], c["arcs"]) == (e["states"], e.get("edges", c["arcs"])) else "WRONG")
        py = python_run(net, args.python_nodes) if args.python_nodes else None
        rep = None if args.no_report else report_wall(path)
        line = (f"{name:24s} {load:6.2f} {c['unfold']:6.2f} {c['states']:9d} {c['arcs']:10d} {c['cpu']:6.2f} {c['rate']:9.0f} "
                f"{c['b_state']:7.1f} {c['b_arc']:5.1f} {c['peak_mb']:7.0f} {check:>5s} | ")
        line += (f"{py['rate']:11.0f} {py['b_state']:10.0f} {c['rate'] / py['rate']:5.0f}x | " if py else
                 f"{'-':>11s} {'-':>10s} {'-':>6s} | ")
        line += f"{rep:8.1f}" if rep is not None else f"{'-':>8s}"
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
