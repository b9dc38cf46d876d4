"""State-space reductions: stubborn sets and the sweep-line against full exploration.

    python benchmarks/bench_reduce.py                      # everything below
    python benchmarks/bench_reduce.py --only philosophers  # or controller, mcc-stubborn, symmetry, sweep, sweep-dead
    python benchmarks/bench_reduce.py --full-seconds 120   # cap each unreduced search for the deadlock

* **Stubborn sets, dining philosophers** (``models.classic.philosophers.coloured``,
  N = 8, 12, 16, 24, 32): nodes and arcs of the full state space (compiled
  backend, N <= 14, ``--full-max``) and of the stubborn-set graph, the CPU
  time to explore the full graph (compiled) and the reduced graph (compiled
  and Python backends: the same graph), and the time to *find the deadlock*
  (breadth-first search stopped at the first dead marking, a Python
  predicate, so the Python backend) with and without stubborn sets.
* **Stubborn sets, MCC instances** (``--only mcc-stubborn``, from ``--mcc``):
  full graph (compiled), stubborn-set graph on both backends, CPU seconds.
* **Stubborn sets, the robot controller**: the verification configuration
  (``models.controller.net()``) and a larger one (shorter Cartesian segments
  and a bigger PMAC buffer): nodes and time, full and reduced, and the
  dead markings compared.
* **Symmetry** (``reduce="symmetry"``): the quotient of Philosophers-COL-000010
  (rotations) and SharedMemory-COL-000010 (all permutations of the
  processors) from ``../shared/reference/mcc`` (``--mcc DIR``): quotient nodes
  and arcs and time, against the full state space (compiled backend) and the
  orbit sizes summed.
* **The sweep-line, timed protocol** (``models.classic.timed_protocol``, no
  losses, network delay 25..27, 3-5 packets; ``--full-packets K``: the full
  graph only up to K packets): peak traced memory (``tracemalloc``) and peak
  stored states against full exploration.
* **The sweep-line, many dead markings** (``--only sweep-dead``, :func:`many_dead`:
  a narrow sweep with ten dead markings per layer; ``--steps``, ``--full-steps``):
  the same figures, where the dead markings dominate the sweep's memory.
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
import tracemalloc
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analysis import boundedness, state_space  # noqa: E402
from models.classic import philosophers, timed_protocol  # noqa: E402


def _dead(ss) -> set:
    return {ss.state(n) for n in ss.dead_markings()}


def _cpu(fn):
    """``(result, CPU seconds of this process)``: the machine is shared, so CPU time, not wall-clock."""
    t = time.process_time()
    out = fn()
    return out, time.process_time() - t


def _warm() -> None:
    """Load the compiled kernels (numba's cache) before anything is timed."""
    net = philosophers.coloured(3)
    state_space(net), state_space(net, reduce="stubborn", backend="compiled")


def bench_philosophers(ns, full_seconds: float, full_max: int = 14) -> None:
    _warm()
    print("| N | full nodes / arcs | full, compiled | stubborn nodes / arcs | stubborn, compiled | "
          "stubborn, python | deadlock found, stubborn (python) | deadlock found, full |")
    print("|---|---|---|---|---|---|---|---|")
    for n in ns:
        net = philosophers.coloured(n)
        full, t_full = "not explored", "-"
        if n <= full_max:
            ss, t = _cpu(lambda: state_space(net, backend="compiled"))
            full, t_full = f"{ss.num_nodes:,} / {ss.num_arcs:,}", f"{t:.2f} s"
        comp, t_comp = _cpu(lambda: state_space(net, reduce="stubborn", backend="compiled"))
        red, t_red = _cpu(lambda: state_space(net, reduce="stubborn", backend="python"))
        assert len(red.dead_markings()) == 1 and (comp.num_nodes, comp.num_arcs) == (red.num_nodes, red.num_arcs)

        def is_dead(s):
            return not net.enabled(s)

        found, t_found = _cpu(lambda: state_space(net, reduce="stubborn", stop=is_dead))
        assert found.stop_reason == "predicate"
        plain, t_plain = _cpu(lambda: state_space(net, stop=is_dead, max_seconds=full_seconds))
        plain_txt = (f"{t_plain:.2f} s ({plain.num_nodes:,} nodes)" if plain.stop_reason == "predicate"
                     else f"not found in {full_seconds:.0f} s ({plain.num_nodes:,} nodes)")
        print(f"| {n} | {full} | {t_full} | {red.num_nodes:,} / {red.num_arcs:,} | {t_comp:.3f} s | {t_red:.2f} s | "
              f"{t_found:.2f} s ({found.num_nodes:,} nodes) | {plain_txt} |", flush=True)


def bench_controller() -> None:
    import models.controller as C

    print("| configuration | full nodes / arcs | time | stubborn nodes / arcs | time | same dead markings | "
          "compiled stubborn sets |")
    print("|---|---|---|---|---|---|---|")
    for label, kw in (("verification (net())", {}), ("max_losses=4, step_mm=10, buffer_size=4", dict(max_losses=4, step_mm=10.0, buffer_size=4))):
        net = C.net(**kw)
        full, tf = _cpu(lambda: state_space(net))
        red, tr = _cpu(lambda: state_space(net, reduce="stubborn"))
        comp = "yes" if red.backend == "compiled" else f"no: {red.backend_note}"
        print(f"| {label} | {full.num_nodes:,} / {full.num_arcs:,} | {tf:.1f} s | {red.num_nodes:,} / "
              f"{red.num_arcs:,} | {tr:.1f} s | {_dead(full) == _dead(red)} ({len(full.dead_markings())}) | {comp} |",
              flush=True)


def bench_mcc_stubborn(mcc: Path, instances) -> None:
    from cpn import pnml

    _warm()
    print("| instance | full nodes | full, compiled | stubborn nodes | stubborn, compiled | stubborn, python | "
          "same dead markings |")
    print("|---|---|---|---|---|---|---|")
    for inst in instances:
        net = pnml.load(mcc / inst / "model.pnml")
        full, tf = _cpu(lambda: state_space(net, backend="compiled"))
        comp, tc = _cpu(lambda: state_space(net, reduce="stubborn", backend="compiled"))
        red, tp = _cpu(lambda: state_space(net, reduce="stubborn", backend="python"))
        assert (comp.num_nodes, comp.num_arcs) == (red.num_nodes, red.num_arcs)
        print(f"| {inst} | {full.num_nodes:,} | {tf:.2f} s | {comp.num_nodes:,} | {tc:.2f} s | {tp:.2f} s | "
              f"{_dead(full) == _dead(comp)} |", flush=True)


def bench_symmetry(mcc: Path, instances) -> None:
    from cpn import pnml

    print("| instance | symmetry group | full nodes / arcs | full time | quotient nodes / arcs | quotient time | "
          "orbit sizes summed: nodes / arcs | same |")
    print("|---|---|---|---|---|---|---|---|")
    for inst in instances:
        net = pnml.load(mcc / inst / "model.pnml")
        t = time.perf_counter()
        full = state_space(net)
        tf = time.perf_counter() - t
        t = time.perf_counter()
        q = state_space(net, reduce="symmetry")
        tq = time.perf_counter() - t
        i = q.reduction.info
        same = (i["full nodes"], i["full arcs"], i["full dead markings"]) == (
            full.num_nodes, full.num_arcs, len(full.dead_markings()))
        print(f"| {inst} | {i['symmetry group']} | {full.num_nodes:,} / {full.num_arcs:,} | {tf:.1f} s "
              f"({full.backend}) | {q.num_nodes:,} / {q.num_arcs:,} | {tq:.1f} s | {i['full nodes']:,} / "
              f"{i['full arcs']:,} | {same} |", flush=True)


def _peak(fn):
    gc.collect()
    tracemalloc.start()
    tracemalloc.reset_peak()
    t = time.perf_counter()
    out = fn()
    secs = time.perf_counter() - t
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return out, peak, secs


def _sweep_rows(cases, full_up_to: int) -> None:
    print("| net | nodes / arcs | dead markings | full: peak memory, time | sweep-line: peak memory, time | "
          "peak states stored (widest layer) | same dead markings, bounds |")
    print("|---|---|---|---|---|---|---|")
    for label, size, net in cases:
        full_txt, same = "not explored", "not compared"
        full = None
        if size <= full_up_to:
            full, pf, tf = _peak(lambda: state_space(net))
            full_txt = f"{pf / 1e6:.1f} MB, {tf:.1f} s"
        sw, ps, ts = _peak(lambda: state_space(net, reduce="sweep"))
        if full is not None:
            same = set(sw.dead_states()) == _dead(full) and boundedness(sw) == boundedness(full)
        print(f"| {label} | {sw.num_nodes:,} / {sw.num_arcs:,} | {len(sw.dead_markings()):,} | {full_txt} | "
              f"{ps / 1e6:.1f} MB, {ts:.1f} s | {sw.peak_stored:,} ({sw.widest_layer:,}) | {same} |", flush=True)


def bench_sweep(packets_counts, full_up_to: int) -> None:
    warm = timed_protocol.net(packets=("a",), net_delay=(25, 27), success=10)  # one-off allocations, not measured
    state_space(warm), state_space(warm, reduce="sweep")
    _sweep_rows([(f"timed protocol, {k} packets", k,
                  timed_protocol.net(packets=tuple("abcdefgh"[:k]), net_delay=(25, 27), success=10))
                 for k in packets_counts], full_up_to)


def bench_sweep_rss(packets: int) -> None:
    """The sweep of the timed protocol in this (fresh) process, without tracemalloc: the growth of
    the maximum resident set (for sizes where tracemalloc is too slow)."""
    import resource

    net = timed_protocol.net(packets=tuple("abcdefgh"[:packets]), net_delay=(25, 27), success=10)
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = time.perf_counter()
    sw = state_space(net, reduce="sweep")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"timed protocol, {packets} packets: {sw.num_nodes:,} nodes / {sw.num_arcs:,} arcs, "
          f"{len(sw.dead_markings()):,} dead markings, widest layer {sw.widest_layer:,}, peak stored "
          f"{sw.peak_stored:,}; max RSS {peak / 1024:.1f} MB (before the sweep {base / 1024:.1f} MB), "
          f"{time.perf_counter() - t:.1f} s; dead markings kept: {sw.info.get('dead markings kept', 'as States')}")


def many_dead(steps: int, choices: int = 10, logs: int = 6, tokens: str = "distinct"):
    """A timed net with a narrow sweep and many dead markings: a clock token ticks ``steps`` times
    (``@+1``); at every tick ``Stop`` may end the run with any of *choices* values, writing the
    tick and the value to *logs* places.  ``(steps + 1) * choices`` dead markings, layers of at most
    ``choices + 1`` states.  With ``tokens="distinct"`` log place *i* gets ``(n * i, v)``: every
    dead marking has tokens of its own (and the best upper multiset bounds hold them all); with
    ``"bits"`` it gets ``(bit i of n, v)``, one place per bit of *steps*: few distinct tokens, so
    the dead markings themselves are what the sweep keeps."""
    import cpn
    from cpn import colours, var

    INT = colours.integer("INT", timed=True)
    PAIR = colours.product("PAIR", colours.integer("I"), colours.integer("V"))
    V = colours.integer("Choice", 1, choices)
    n, v = var("n", INT), var("v", V)
    top = cpn.Module("ManyDead")
    clock = top.place("Clock", INT, init=[0])
    tick = top.transition("Tick", delay=1, guard=lambda n: n < steps)
    top.arc(clock, tick, n)
    top.arc(tick, clock, lambda n: n + 1)
    stop = top.transition("Stop", variables=[v])
    top.arc(clock, stop, n)
    if tokens == "bits":
        for i in range(max(1, steps.bit_length())):
            top.arc(stop, top.place(f"Bit{i}", PAIR), lambda n, v, i=i: cpn.ms(((n >> i) & 1, v)))
    else:
        for i in range(logs):
            log = top.place(f"Log{i + 1}", PAIR)
            top.arc(stop, log, lambda n, v, i=i: cpn.ms((n * (i + 1), v)))
    return cpn.Net(top, name=f"ManyDead{steps}x{choices}{'' if tokens == 'distinct' else '-' + tokens}")


def bench_sweep_dead(steps_counts, full_up_to: int, tokens: str = "distinct") -> None:
    warm = many_dead(2, tokens=tokens)
    state_space(warm), state_space(warm, reduce="sweep")
    _sweep_rows([(f"many_dead({s}, tokens={tokens!r})", s, many_dead(s, tokens=tokens)) for s in steps_counts],
                full_up_to)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", choices=("philosophers", "controller", "mcc-stubborn", "symmetry", "sweep", "sweep-dead", "sweep-rss"))
    ap.add_argument("--mcc", type=Path, default=Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "mcc",
                    help="the MCC models (default ../shared/reference/mcc)")
    ap.add_argument("--instances", nargs="+", default=["Philosophers-COL-000010", "SharedMemory-COL-000010"])
    ap.add_argument("--n", type=int, nargs="+", default=[8, 12, 16, 24, 32])
    ap.add_argument("--full-max", type=int, default=14, help="philosophers: the full graph up to this N")
    ap.add_argument("--stubborn-instances", nargs="+", default=[
        "AirplaneLD-COL-0010", "Peterson-COL-2", "Philosophers-COL-000010", "Referendum-COL-0010",
        "GlobalResAllocation-COL-03", "TokenRing-COL-010", "Dekker-PT-010", "PermAdmissibility-COL-01"])
    ap.add_argument("--packets", type=int, nargs="+", default=[3, 4, 5])
    ap.add_argument("--full-seconds", type=float, default=60.0)
    ap.add_argument("--full-packets", type=int, default=5, help="explore the full graph up to this many packets")
    ap.add_argument("--steps", type=int, nargs="+", default=[2000, 10000],
                    help="sizes of the many-dead-markings net (sweep-dead)")
    ap.add_argument("--full-steps", type=int, default=2000)
    ap.add_argument("--dead-tokens", choices=("distinct", "bits"), default="distinct",
                    help="the many-dead-markings net's log tokens (see many_dead)")
    a = ap.parse_args(argv)
    if a.only in (None, "philosophers"):
        print("\n## Stubborn sets: coloured dining philosophers\n")
        bench_philosophers(a.n, a.full_seconds, a.full_max)
    if a.only in (None, "controller"):
        print("\n## Stubborn sets: the robot controller\n")
        bench_controller()
    if a.only in (None, "mcc-stubborn"):
        print("\n## Stubborn sets: MCC instances\n")
        bench_mcc_stubborn(a.mcc, a.stubborn_instances)
    if a.only in (None, "symmetry"):
        print("\n## Symmetry: MCC instances\n")
        bench_symmetry(a.mcc, a.instances)
    if a.only in (None, "sweep"):
        print("\n## The sweep-line: timed protocol\n")
        bench_sweep(a.packets, a.full_packets)
    if a.only in (None, "sweep-dead"):
        print("\n## The sweep-line: many dead markings\n")
        bench_sweep_dead(a.steps, a.full_steps, a.dead_tokens)
    if a.only == "sweep-rss":  # alone in its process: one sweep per packet count given
        for k in a.packets:
            bench_sweep_rss(k)


if __name__ == "__main__":
    main()
