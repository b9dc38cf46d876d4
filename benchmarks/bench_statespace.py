"""State-space generation, side by side with SNAKES, in one run.

    python benchmarks/bench_statespace.py                 # N = 10, 12, 14 + LimitProtocol(3, 6), each vs SNAKES
    python benchmarks/bench_statespace.py --n 10 12 --snakes-seconds 60 --profile

For each model and each of our backends (``--backends``, default both: the
Python backend and the compiled one, which the philosophers unfold for and
LimitProtocol does not): CPU states/s (``time.process_time``, the best of
``--repeat`` runs, 3 by default, each on a net made afresh; the compiled
backend after a short warm-up run, so that loading numba's cached kernels is
not counted), and peak memory per stored state including arcs
(``tracemalloc`` peak of a separate run, numpy's arrays included, divided by
the node count); for the compiled backend also the bytes its arrays hold per
state and per arc.  Then SNAKES' states/s (``snakes.nets`` + ``StateGraph``,
same coloured net) and the ratio of each backend to it.  A SNAKES run that would exceed
``--snakes-seconds`` is stopped there (its graph is built incrementally) and
its rate is measured on the states it did reach -- said so in the output.
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import io
import pstats
import sys
import time
import tracemalloc

import cpn
from analysis import state_space


def coloured_philosophers(n: int) -> cpn.Net:
    """The coloured dining philosophers of the issue (the shared model)."""
    from models.classic.philosophers import coloured

    return coloured(n)


def snakes_philosophers(n: int):
    import snakes.plugins  # noqa: F401
    from snakes.nets import Expression, MultiArc, PetriNet, Place, Transition, Variable

    net = PetriNet(f"phil{n}")
    for name, init in (("Think", range(1, n + 1)), ("HasLeft", ()), ("Eat", ()), ("Fork", range(1, n + 1))):
        net.add_place(Place(name, list(init)))
    net.add_transition(Transition("TakeLeft"))
    net.add_input("Think", "TakeLeft", Variable("p"))
    net.add_input("Fork", "TakeLeft", Variable("p"))
    net.add_output("HasLeft", "TakeLeft", Variable("p"))
    net.add_transition(Transition("TakeRight", Expression(f"q == p % {n} + 1")))
    net.add_input("HasLeft", "TakeRight", Variable("p"))
    net.add_input("Fork", "TakeRight", Variable("q"))
    net.add_output("Eat", "TakeRight", Variable("p"))
    net.add_transition(Transition("Release"))
    net.add_input("Eat", "Release", Variable("p"))
    net.add_output("Think", "Release", Variable("p"))
    net.add_output("Fork", "Release", MultiArc([Variable("p"), Expression(f"p % {n} + 1")]))
    return net


def snakes_limit_protocol(limit: int = 3, packets: int = 6):
    """``models.classic.limit_protocol.net(limit, packets)`` in SNAKES.

    Double arcs become test arcs; the free variable ``success`` of the two
    transmit transitions is read (test arc) from a place holding ``True`` and
    ``False``, so each value is a binding of its own as in CPN Tools; the
    conditional outputs are ``Flush`` arcs of a list expression.  Same state
    space: (2, 1) 26 / 53, (1, 10) 81 / 110, (3, 6) 13,215 / 52,784.
    """
    import snakes.plugins  # noqa: F401
    from snakes.nets import Expression, Flush, PetriNet, Place, Test, Transition, Tuple, Value, Variable, dot

    from models.classic.limit_protocol import all_packets

    net = PetriNet(f"limit{limit}_{packets}")
    net.globals["dot"] = dot
    for name, init in (("PacketsToSend", all_packets(packets)), ("A", ()), ("B", ()), ("C", ()), ("D", ()),
                       ("DataReceived", [""]), ("NextSend", [1]), ("NextRec", [1]), ("Limit", [dot] * limit),
                       ("Success", [True, False])):
        net.add_place(Place(name, list(init)))
    n, d, k, data, ok = (Variable(x) for x in ("n", "d", "k", "data", "success"))
    net.add_transition(Transition("SendPacket"))
    net.add_input("PacketsToSend", "SendPacket", Test(Tuple([n, d])))
    net.add_input("NextSend", "SendPacket", Test(n))
    net.add_input("Limit", "SendPacket", Value(dot))
    net.add_output("A", "SendPacket", Tuple([n, d]))
    net.add_transition(Transition("TransmitPacket"))
    net.add_input("A", "TransmitPacket", Tuple([n, d]))
    net.add_input("Success", "TransmitPacket", Test(ok))
    net.add_output("B", "TransmitPacket", Flush("[(n, d)] if success else []"))
    net.add_output("Limit", "TransmitPacket", Flush("[] if success else [dot]"))
    net.add_transition(Transition("ReceivePacket"))
    net.add_input("B", "ReceivePacket", Tuple([n, d]))
    net.add_input("DataReceived", "ReceivePacket", data)
    net.add_input("NextRec", "ReceivePacket", k)
    net.add_output("DataReceived", "ReceivePacket", Expression("data + d if n == k else data"))
    net.add_output("NextRec", "ReceivePacket", Expression("k + 1 if n == k else k"))
    net.add_output("C", "ReceivePacket", Expression("k + 1 if n == k else k"))
    net.add_transition(Transition("TransmitAck"))
    net.add_input("C", "TransmitAck", n)
    net.add_input("Success", "TransmitAck", Test(ok))
    net.add_output("D", "TransmitAck", Flush("[n] if success else []"))
    net.add_output("Limit", "TransmitAck", Flush("[] if success else [dot]"))
    net.add_transition(Transition("ReceiveAck"))
    net.add_input("D", "ReceiveAck", n)
    net.add_input("NextSend", "ReceiveAck", k)
    net.add_output("NextSend", "ReceiveAck", n)
    net.add_output("Limit", "ReceiveAck", Value(dot))
    return net


def run_ours(make, backend: str = "python", repeat: int = 1) -> dict:
    """Explore ``make()`` with *backend*: the best CPU time of *repeat* runs, each on a net
    made afresh (this VM's speed varies by up to 1.5x from run to run), then a traced run."""
    net = make()
    if backend == "compiled":
        state_space(net, backend="compiled", max_nodes=100, progress=False)  # warm-up: kernels loaded
    cpu = float("inf")
    for i in range(repeat):
        net = net if i == 0 else make()
        gc.collect()
        c0 = time.process_time()
        ss = state_space(net, progress=False, backend=backend)
        cpu = min(cpu, time.process_time() - c0)
        if i + 1 < repeat:
            del ss
    out = {"nodes": ss.num_nodes, "arcs": ss.num_arcs, "s": cpu, "rate": ss.num_nodes / cpu}
    if backend == "compiled":
        info = ss.backend_info
        out["arrays_b_state"] = info["bytes for nodes"] / ss.num_nodes
        out["arrays_b_arc"] = info["bytes for arcs"] / max(1, ss.num_arcs)
    del ss
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    ss = state_space(net, progress=False, backend=backend)
    out["b_state"] = (tracemalloc.get_traced_memory()[1] - base) / ss.num_nodes
    tracemalloc.stop()
    return out


def run_snakes(net, limit: float) -> tuple[int, float, bool]:
    """(states, cpu seconds, complete?) of a SNAKES net -- stops after *limit* CPU seconds."""
    import warnings

    warnings.filterwarnings("ignore")
    from snakes.nets import StateGraph

    g = StateGraph(net)
    c0 = time.process_time()
    count = 0
    complete = True
    for _ in g:  # iterating explores the graph state by state
        count += 1
        if time.process_time() - c0 > limit:
            complete = False
            break
    return len(g), time.process_time() - c0, complete


def profile(net: cpn.Net, top: int = 18) -> str:
    pr = cProfile.Profile()
    pr.enable()
    state_space(net, progress=False)
    pr.disable()
    s = io.StringIO()
    pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(top)
    return s.getvalue()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="*", default=[10, 12, 14])
    ap.add_argument("--snakes-seconds", type=float, default=120.0)
    ap.add_argument("--no-snakes", action="store_true")
    ap.add_argument("--repeat", type=int, default=3, help="our runs per backend, the best CPU time kept")
    ap.add_argument("--no-limit-protocol", action="store_true")
    ap.add_argument("--profile", action="store_true", help="cProfile our run on the largest N")
    ap.add_argument("--backends", nargs="+", choices=("python", "compiled"), default=["python", "compiled"])
    args = ap.parse_args(argv)

    models = [(f"philosophers N={n}", (lambda n=n: coloured_philosophers(n)), (lambda n=n: snakes_philosophers(n)))
              for n in args.n]
    if not args.no_limit_protocol:
        from models.classic import limit_protocol

        models.append(("LimitProtocol (3, 6)", limit_protocol.net, lambda: snakes_limit_protocol(3, 6)))
    for name, make, make_snakes in models:
        row: dict = {"model": name}
        for backend in args.backends:
            try:
                row[backend] = run_ours(make, backend, args.repeat)
            except cpn.CPNError as e:  # the compiled backend does not apply: it says why
                row[backend] = {"skipped": str(e)}
                continue
            row["nodes"], row["arcs"] = row[backend]["nodes"], row[backend]["arcs"]
        if not args.no_snakes:
            sn, scpu, complete = run_snakes(make_snakes(), args.snakes_seconds)
            row.update(snakes_states=sn, snakes_s=scpu, snakes_rate=sn / scpu, snakes_complete=complete)
        _print_row(row, args.backends)
    if args.profile and args.n:
        print(profile(coloured_philosophers(max(args.n))))
    return 0


def _print_row(r: dict, backends: list[str]) -> None:
    print(f"{r['model']}: {r.get('nodes', '?')} nodes, {r.get('arcs', '?')} arcs", flush=True)
    for b in backends:
        o = r.get(b, {})
        if "skipped" in o:
            print(f"  {b:9s} not used: {o['skipped']}")
            continue
        line = f"  {b:9s} {o['s']:8.2f} s CPU {o['rate']:10.0f} states/s  {o['b_state']:6.0f} B/state traced"
        if "arrays_b_state" in o:
            line += f" (arrays: {o['arrays_b_state']:.0f} B/state + {o['arrays_b_arc']:.1f} B/arc)"
        if "snakes_rate" in r:
            line += f"  {o['rate'] / r['snakes_rate']:7.1f}x SNAKES"
        print(line)
    if "snakes_rate" in r:
        note = "" if r["snakes_complete"] else f", stopped after {r['snakes_s']:.0f} s at {r['snakes_states']} states"
        print(f"  SNAKES    {r['snakes_s']:8.2f} s CPU {r['snakes_rate']:10.0f} states/s{note}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
