"""Simulation speed: steps per second (a script, not a test).

    python benchmarks/bench_simulation.py [--steps 200000] [--n 5] [--profile] [--backends reference auto]

Runs the automatic simulator (uniform choice among enabled binding elements,
no log, no monitors, then with a log, with two monitors, and CPN Tools' transition-first
choice) on the coloured dining
philosophers and on the timed and performance protocols, and prints steps per CPU second
(process time, so that other load on the machine matters less) for each backend:
``reference`` is the simulator before the dependency index (issue 11, part 4),
``auto`` the default (the Python path for its first 5000 steps, 20000 on a timed
net, then the kernel where it applies, at once when it was built before:
:mod:`cpn.sim_kernel` on the untimed philosophers, :mod:`cpn.timed_kernel` on the
timed protocol; the performance protocol's tokens record their times, so it stays
on the Python path), ``python`` the Python path alone, ``compiled`` the kernels
from the first step.  Every backend makes
the same choices for the same seed; the script checks that the final states agree.
``--profile`` prints the top of a cProfile of the philosophers run.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time

import cpn
from cpn.monitors import CountTransitionOccurrences, MarkingSize
from cpn.simulator import Simulator


def philosophers(n: int) -> cpn.Net:
    """The coloured dining philosophers (models.classic.philosophers.coloured if present)."""
    try:
        from models.classic.philosophers import coloured  # type: ignore[import-not-found]

        return coloured(n)
    except ImportError:
        pass
    PH = cpn.colours.index("PH", 1, n)
    p = cpn.var("p", PH)
    top = cpn.Module("Philosophers")
    think = top.place("Think", PH, init=PH.all())
    fork = top.place("Fork", PH, init=PH.all())
    has_left = top.place("HasLeft", PH)
    eat = top.place("Eat", PH)
    take_left = top.transition("TakeLeft")
    top.arc(think, take_left, p)
    top.arc(fork, take_left, p)
    top.arc(take_left, has_left, p)
    take_right = top.transition("TakeRight")
    top.arc(has_left, take_right, p)
    top.arc(fork, take_right, lambda p: PH(p % n + 1))
    top.arc(take_right, eat, p)
    release = top.transition("Release")
    top.arc(eat, release, p)
    top.arc(release, think, p)
    top.arc(release, fork, lambda p: cpn.ms(p, PH(p % n + 1)))
    return cpn.Net(top)


def measure(net: cpn.Net, steps: int, monitors: list | None = None, **kw: object) -> tuple[int, float, object]:
    """Run *steps* steps; a dead marking restarts from the initial state (the
    philosophers deadlock after a few dozen steps).  Returns the steps, the CPU
    seconds and the final state."""
    sim = Simulator(net, seed=1, monitors=monitors or (), **kw)  # type: ignore[arg-type]
    done = 0
    t0 = time.process_time()
    while done < steps:
        r = sim.run(steps=steps - done, finish=False)
        done += r.steps
        if r.reason == "dead":
            sim.state = net.initial_state
        elif r.reason != "steps":
            break
    dt = time.process_time() - t0
    sim.finish()
    return done, dt, sim.state


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--n", type=int, default=5, help="number of philosophers")
    ap.add_argument("--backends", nargs="+", default=["reference", "auto"],
                    choices=["reference", "python", "compiled", "auto"])
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args(argv)

    from models.classic import performance_protocol, timed_protocol

    net = philosophers(args.n)
    tsteps = max(args.steps // 10, 1000)
    tp = timed_protocol.net()
    tp50 = timed_protocol.net(net_delay=(50, 50))
    pp = performance_protocol.net()
    cases = [
        (f"philosophers n={args.n}", net, args.steps, None, {}),
        (f"philosophers n={args.n}, log", net, args.steps, None, {"log": True}),
        (f"philosophers n={args.n}, 2 monitors", net, args.steps,
         lambda n: [MarkingSize("Eat"), CountTransitionOccurrences("Release")], {}),
        (f"philosophers n={args.n}, policy=transition", net, args.steps, None, {"policy": "transition"}),
        ("timed protocol (delays 25..75)", tp, tsteps, None, {}),
        ("timed protocol (fixed delay 50)", tp50, tsteps, None, {}),
        ("performance protocol + monitors", pp, tsteps, performance_protocol.monitors, {}),
    ]
    if "compiled" in args.backends or "auto" in args.backends:
        # numba's load (or first compile) and the timed protocol's unfolding are not the figure
        measure(net, 10, backend="compiled")
        measure(tp, 200, backend="compiled")
        measure(tp50, 200, backend="compiled")
    head = f"{'model':42} {'steps':>9}" + "".join(f" {b + ' st/s':>16}" for b in args.backends)
    if len(args.backends) > 1:
        head += f" {'speed-up':>9}"
    print(head)
    for name, the_net, steps, mons, kw in cases:
        rates = []
        states = []
        n = 0
        for b in args.backends:
            n, dt, st = measure(the_net, steps, mons(the_net) if mons else None, backend=b, **kw)
            rates.append(n / dt)
            states.append(st)
        same = all(s == states[0] for s in states)
        line = f"{name:42} {n:9d}" + "".join(f" {r:16.0f}" for r in rates)
        if len(rates) > 1:
            line += f" {rates[-1] / rates[0]:8.1f}x"
        print(line + ("" if same else "  (final states differ!)"))

    if args.profile:
        prof = cProfile.Profile()
        sim = Simulator(net, seed=1)
        prof.runcall(sim.run, steps=args.steps)
        pstats.Stats(prof, stream=sys.stdout).sort_stats("tottime").print_stats(12)
        tp = timed_protocol.net()
        prof = cProfile.Profile()
        sim = Simulator(tp, seed=1)
        prof.runcall(sim.run, steps=tsteps)
        pstats.Stats(prof, stream=sys.stdout).sort_stats("tottime").print_stats(12)
    return 0


if __name__ == "__main__":
    sys.exit(main())
