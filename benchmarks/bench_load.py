"""Benchmark: loading large P/T nets (issue 11, "loading linear in the net's size").

Run ``PYTHONPATH=. python benchmarks/bench_load.py [--sizes 1000 10000 92000] [--nodes 10000]
[--backends compiled python]`` from the repository's root.

For each size *N* it writes a generated P/T net of *N* transitions as PNML
to a temporary directory (:func:`ring_net`: a ring of ``max(16, N // 32)``
places, each transition taking one token from each of 1-3 places near its
position on the ring and putting one on each of as many places a little
further on, eight tokens in all), then times, in wall seconds:

- ``parse``: :func:`cpn.pnml.parse_document` of the file's bytes (XML and
  pages, arcs resolved);
- ``build``: :func:`cpn.pnml.reader_pt.build_pt_module` (the module);
- ``net``: ``cpn.Net(module)`` (flattening and compiling every transition
  instance);
- ``compiled`` / ``python``: :func:`analysis.state_space` of the first
  ``--nodes`` states with ``backend="compiled"`` (the unfolding and the
  kernel's arrays included) and ``backend="python"`` (the generated code of
  each transition made on first use included), each on a fresh ``Net``;

and checks that both backends found the same nodes and arcs.  The figures
vary with the machine's load; compare them within one run.
"""

from __future__ import annotations

import argparse
import gc
import random
import tempfile
import time
from pathlib import Path

from analysis import state_space
from cpn import Net
from cpn.pnml import parse_document
from cpn.pnml.reader_pt import build_pt_module

PT = "http://www.pnml.org/version-2009/grammar/ptnet"


def ring_net(transitions: int, tokens: int = 8, seed: int = 1) -> str:
    """PNML text of a P/T net of *transitions* transitions on a ring of places.

    Transition *i* sits at place ``i % P``; it takes one token from each of
    ``1 + i % 3`` distinct places among the next four and puts one token on
    as many distinct places among the four after those, so every transition
    keeps the number of tokens (the net is bounded).  *tokens* places, spread
    evenly, hold one token each at first.
    """
    rng = random.Random(seed)
    places = max(16, transitions // 32)
    out = [f'<?xml version="1.0" encoding="utf-8"?>\n<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml">'
           f'<net id="Ring{transitions}" type="{PT}"><name><text>Ring{transitions}</text></name><page id="g">']
    marked = {(j * places) // tokens for j in range(tokens)}
    for p in range(places):
        init = "<initialMarking><text>1</text></initialMarking>" if p in marked else ""
        out.append(f'<place id="p{p}"><name><text>p{p}</text></name>{init}</place>')
    arcs = 0
    for t in range(transitions):
        out.append(f'<transition id="t{t}"><name><text>t{t}</text></name></transition>')
        k = 1 + t % 3
        base = t % places
        ins = rng.sample(range(base, base + 4), k)
        outs = rng.sample(range(base + 4, base + 8), k)
        for p in ins:
            arcs += 1
            out.append(f'<arc id="a{arcs}" source="p{p % places}" target="t{t}"/>')
        for p in outs:
            arcs += 1
            out.append(f'<arc id="a{arcs}" source="t{t}" target="p{p % places}"/>')
    out.append("</page></net></pnml>\n")
    return "\n".join(out)


def timed(fn, *args, **kwargs):
    gc.collect()
    t0 = time.perf_counter()
    result = fn(*args, **kwargs)
    return result, time.perf_counter() - t0


def run(size: int, nodes: int, tmp: Path, backends: list[str]) -> dict:
    path = tmp / f"ring{size}.pnml"
    path.write_text(ring_net(size), encoding="utf-8")
    data = path.read_bytes()
    doc, parse_s = timed(parse_document, data)
    module, build_s = timed(build_pt_module, doc)
    net, net_s = timed(Net, module, name=doc.net_id)
    row = {"size": size, "places": len(net.places), "arcs": len(doc.arcs), "parse": parse_s, "build": build_s,
           "net": net_s}
    found = {}
    for backend in backends:
        fresh = Net(build_pt_module(doc), name=doc.net_id)
        ss, s = timed(state_space, fresh, max_nodes=nodes, backend=backend, progress=False)
        row[backend] = s
        found[backend] = (ss.num_nodes, ss.num_arcs)
    row["nodes"], row["explored arcs"] = next(iter(found.values()), (0, 0))
    row["same"] = len(set(found.values())) <= 1
    return row


def _s(row: dict, backend: str) -> str:
    return f"{row[backend]:.2f}" if backend in row else "-"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 92000])
    ap.add_argument("--nodes", type=int, default=10000, help="states explored by each backend")
    ap.add_argument("--backends", nargs="*", default=["compiled", "python"], choices=["compiled", "python"])
    args = ap.parse_args()
    head = ("transitions", "places", "arcs", "parse s", "build s", "net s", "total load s",
            f"compiled {args.nodes} st s", f"python {args.nodes} st s", "nodes / arcs", "same")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes:
            r = run(size, args.nodes, Path(tmp), args.backends)
            load = r["parse"] + r["build"] + r["net"]
            print(f"| {r['size']:,} | {r['places']:,} | {r['arcs']:,} | {r['parse']:.2f} | {r['build']:.2f} | "
                  f"{r['net']:.2f} | {load:.2f} | {_s(r, 'compiled')} | {_s(r, 'python')} | "
                  f"{r['nodes']:,} / {r['explored arcs']:,} | {'yes' if r['same'] else 'NO'} |", flush=True)


if __name__ == "__main__":
    main()
