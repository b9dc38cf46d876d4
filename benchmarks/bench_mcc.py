"""Benchmark: import and explore the MCC reference instances.

Run ``python benchmarks/bench_mcc.py [--max-seconds S] [--max-nodes N] [INSTANCE ...]``.
Prints, per instance, the load time, states, edges, exploration status and
seconds, and whether the figures match ``expected.json`` where it has them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from analysis import state_space
from cpn import pnml

MCC = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "mcc"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("instances", nargs="*")
    ap.add_argument("--max-seconds", type=float, default=120.0)
    ap.add_argument("--max-nodes", type=int, default=None)
    ap.add_argument("--mcc", type=Path, default=MCC)
    args = ap.parse_args(argv)
    if not args.mcc.is_dir():
        print(f"MCC folder {args.mcc} is missing", file=sys.stderr)
        return 2
    expected = json.loads((args.mcc / "expected.json").read_text())
    names = args.instances or sorted(p.name for p in args.mcc.iterdir() if (p / "model.pnml").exists())
    print(f"{'instance':40s} {'load s':>7s} {'states':>9s} {'edges':>10s} {'status':>8s} {'explore s':>9s}  check")
    for name in names:
        t0 = time.perf_counter()
        net = pnml.load(args.mcc / name / "model.pnml")
        t1 = time.perf_counter()
        ss = state_space(net, max_nodes=args.max_nodes, max_seconds=args.max_seconds)
        t2 = time.perf_counter()
        e = expected.get(name)
        check = ""
        if e and ss.status == "Full":
            check = "OK" if (ss.num_nodes, ss.num_arcs) == (e["states"], e["edges"]) else (
                f"MISMATCH (expected {e['states']} states, {e['edges']} edges)")
        print(f"{name:40s} {t1 - t0:7.2f} {ss.num_nodes:9d} {ss.num_arcs:10d} {ss.status:>8s} {t2 - t1:9.2f}  {check}",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
