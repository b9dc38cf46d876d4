"""Benchmark: loading large P/T nets (issue 11, "loading linear in the net's size").

Run ``PYTHONPATH=. python benchmarks/bench_load.py [--sizes 1000 10000 92000] [--nodes 10000]
[--backends compiled python] [--repeat 3]`` from the repository's root.

For each size *N* it writes a generated P/T net of *N* transitions as PNML
to a temporary directory (:func:`ring_net`: a ring of ``max(16, N // 32)``
places, each transition taking one token from each of 1-3 places near its
position on the ring and putting one on each of as many places a little
further on, eight tokens in all), then times, in CPU seconds
(``time.process_time``) and wall seconds, the best of ``--repeat`` runs:

- ``parse``: :func:`cpn.pnml.parse_document` of the file's bytes (XML and
  pages, arcs resolved);
- ``build``: :func:`cpn.pnml.reader_pt.build_pt_module` (the module);
- ``net``: ``cpn.Net(module)`` (flattening and compiling every transition
  instance);
- ``unfold``: :func:`cpn.unfold.unfold` of that net (what the compiled
  backend runs);

and once each, ``compiled`` / ``python``: :func:`analysis.state_space` of the
first ``--nodes`` states with ``backend="compiled"`` (the unfolding and the
kernel's arrays included) and ``backend="python"`` (the generated code of
each transition made on first use included), each on a fresh ``Net``; it
checks that both backends found the same nodes and arcs.  Each cell is
``CPU / wall``; the load average of the machine is printed before and after.
The figures vary with the machine's load; compare them within one run.
"""

from __future__ import annotations

import argparse
import gc
import os
import random
import tempfile
import time
from pathlib import Path

from analysis import state_space
from cpn import Net
from cpn.pnml import parse_document
from cpn.pnml.reader_pt import build_pt_module
from cpn.unfold import unfold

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
    """``(result, CPU seconds, wall seconds)`` of one call, after a collection."""
    gc.collect()
    c0, w0 = time.process_time(), time.perf_counter()
    result = fn(*args, **kwargs)
    return result, time.process_time() - c0, time.perf_counter() - w0


def best(times: list[tuple[float, float]]) -> tuple[float, float]:
    """The least CPU and the least wall time of several runs."""
    return min(c for c, _ in times), min(w for _, w in times)


def run(size: int, nodes: int, tmp: Path, backends: list[str], repeat: int = 1) -> dict:
    path = tmp / f"ring{size}.pnml"
    path.write_text(ring_net(size), encoding="utf-8")
    data = path.read_bytes()
    phases: dict[str, list[tuple[float, float]]] = {"parse": [], "build": [], "net": [], "unfold": []}
    for _ in range(repeat):
        doc, *t = timed(parse_document, data)
        phases["parse"].append(tuple(t))
        module, *t = timed(build_pt_module, doc)
        phases["build"].append(tuple(t))
        net, *t = timed(Net, module, name=doc.net_id)
        phases["net"].append(tuple(t))
        _, *t = timed(unfold, net)
        phases["unfold"].append(tuple(t))
    row: dict = {"size": size, "places": len(net.places), "arcs": len(doc.arcs)}
    row.update({k: best(v) for k, v in phases.items()})
    per_run = zip(phases["parse"], phases["build"], phases["net"])  # the load of each run: its three phases
    row["load"] = best([(sum(c for c, _ in ph), sum(w for _, w in ph)) for ph in per_run])
    found = {}
    for backend in backends:
        fresh = Net(build_pt_module(doc), name=doc.net_id)
        ss, *t = timed(state_space, fresh, max_nodes=nodes, backend=backend, progress=False)
        row[backend] = tuple(t)
        found[backend] = (ss.num_nodes, ss.num_arcs)
    row["nodes"], row["explored arcs"] = next(iter(found.values()), (0, 0))
    row["same"] = len(set(found.values())) <= 1
    return row


def _s(row: dict, key: str) -> str:
    return f"{row[key][0]:.2f} / {row[key][1]:.2f}" if key in row else "-"


def _load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:  # pragma: no cover - not on this platform
        return "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 92000])
    ap.add_argument("--nodes", type=int, default=10000, help="states explored by each backend")
    ap.add_argument("--backends", nargs="*", default=["compiled", "python"], choices=["compiled", "python"])
    ap.add_argument("--repeat", type=int, default=3, help="runs of the load phases; the best is shown")
    args = ap.parse_args()
    print(f"load average (1, 5, 15 min) before: {_load_average()}; CPU / wall seconds, load phases best of "
          f"{args.repeat}")
    head = ("transitions", "places", "arcs", "parse", "build", "Net", "load total", "unfold",
            f"compiled {args.nodes} st", f"python {args.nodes} st", "nodes / arcs", "same")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes:
            r = run(size, args.nodes, Path(tmp), args.backends, args.repeat)
            cells = [f"{r['size']:,}", f"{r['places']:,}", f"{r['arcs']:,}"]
            cells += [_s(r, k) for k in ("parse", "build", "net", "load", "unfold", "compiled", "python")]
            cells += [f"{r['nodes']:,} / {r['explored arcs']:,}", "yes" if r["same"] else "NO"]
            print("| " + " | ".join(cells) + " |", flush=True)
    print(f"load average after: {_load_average()}")


if __name__ == "__main__":
    main()
