"""Partitioned exploration: one process vs the processes backend vs the Ray backend.

    python benchmarks/bench_parallel.py                      # coloured philosophers N=12, 2 partitions
    python benchmarks/bench_parallel.py --n 10 --partitions 2 3 --runs single inline processes ray
    python benchmarks/bench_parallel.py --json results.json
    PYTHONPATH=. python benchmarks/bench_parallel.py --pnml ../shared/reference/mcc/FMS-PT-00005/model.pnml \
        --runs compiled processes --partitions 1 2 --repeat 3     # the compiled kernel, 1 and 2 processes

With ``--pnml`` the model is that P/T net and the runs are ``compiled`` (the
single-process compiled backend, :func:`analysis.state_space` with
``backend="compiled"``) and ``processes`` (partitioned, the compiled kernel in
each worker, packed rows exchanged); figures are states per wall second and
per CPU second (all processes), and the exchange volume in bytes per state.

Every configuration runs in a fresh Python process (so peak memory is its own):

* ``single``     -- :func:`analysis.state_space` (stores the whole graph, arcs included);
* ``inline``     -- the partitioned algorithm in one process, one partition, counts only
                    (the cost of the algorithm itself: digests, out-boxes, rounds);
* ``processes``  -- spawned worker processes, ``--partitions`` of them;
* ``ray``        -- a local Ray (``num_cpus`` = cores), one actor per partition.

Reported: wall seconds end to end (start-up included), the exploration seconds
alone, states/s over the exploration, and peak resident memory (driver plus
workers; for Ray also its daemons when they can be found).  The partitioned
runs keep counts only (``keep="counts"``), as a run too large for one machine would.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

TARGET = "models.classic.philosophers:coloured"


def _rss_hwm_kb(pid: int) -> int:
    """Peak resident set of a process from /proc (0 if unavailable)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def run_pnml(kind: str, path: str, partitions: int) -> dict:
    from analysis import state_space
    from analysis.explore.partitioned import ModelSpec, partitioned_state_space
    from cpn import pnml

    out: dict = {"run": kind, "model": os.path.basename(os.path.dirname(path)), "partitions": partitions,
                 "load": os.getloadavg()[0]}
    t_all = time.perf_counter()
    if kind == "compiled":
        net = pnml.load(path)
        state_space(net, backend="compiled", max_nodes=2000, progress=False)  # warm-up: kernels loaded
        c0, t0 = time.process_time(), time.perf_counter()
        ss = state_space(net, backend="compiled", progress=False)
        out.update(nodes=ss.num_nodes, arcs=ss.num_arcs, seconds=time.perf_counter() - t0,
                   cpu=time.process_time() - c0, exchange_bytes=0, explorer="compiled")
    else:
        spec = ModelSpec(path)
        from analysis.explore.partitioned import ProcessBackend

        with ProcessBackend() as be:
            # warm-up: workers started, kernels loaded
            partitioned_state_space(spec, partitions=partitions, backend=be, keep="counts", max_nodes=2000)
            r0 = partitioned_state_space(spec, partitions=partitions, backend=be, keep="counts", max_nodes=0)
            cpu0 = sum(r0.cpu_seconds)
            drv0 = time.process_time()
            r = partitioned_state_space(spec, partitions=partitions, backend=be, keep="counts")
            out.update(nodes=r.nodes, arcs=r.arcs, seconds=r.seconds, explorer=r.explorer,
                       cpu=sum(r.cpu_seconds) - cpu0 + time.process_time() - drv0,
                       worker_cpu_s=[c - c0 for c, c0 in zip(r.cpu_seconds, r0.cpu_seconds)],
                       exchange_bytes=r.exchange_bytes, partition_nodes=r.partition_nodes, levels=r.levels)
    out["wall"] = time.perf_counter() - t_all
    out["states_per_s"] = out["nodes"] / out["seconds"]
    out["states_per_cpu_s"] = out["nodes"] / out["cpu"]
    out["load_end"] = os.getloadavg()[0]
    return out


def main_pnml(args: argparse.Namespace) -> list:
    results = []
    print(f"{args.pnml} on {os.cpu_count()} cores")
    print(f"{'run':<10}{'parts':>6}{'nodes':>9}{'arcs':>10}{'explore s':>10}{'st/s wall':>11}{'st/s CPU':>10}"
          f"{'B/state':>8}{'load':>11}")
    for rep in range(args.repeat):
        for kind in args.runs:
            for p in (args.partitions if kind == "processes" else [1]):
                cmd = [sys.executable, __file__, "--one", kind, "--pnml", args.pnml, "--partitions", str(p)]
                proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
                if proc.returncode != 0:
                    print(f"{kind:<10}{p:>6}  failed:\n{proc.stderr[-2000:]}")
                    continue
                r = json.loads(proc.stdout.strip().splitlines()[-1])
                results.append(r)
                print(f"{kind:<10}{p:>6}{r['nodes']:>9}{r['arcs']:>10}{r['seconds']:>10.2f}"
                      f"{r['states_per_s']:>11.0f}{r['states_per_cpu_s']:>10.0f}"
                      f"{r['exchange_bytes'] / r['nodes']:>8.1f}{r['load']:>6.1f}-{r['load_end']:.1f}", flush=True)
    return results


def run_one(kind: str, n: int, partitions: int) -> dict:
    from analysis import state_space
    from analysis.explore.partitioned import ModelSpec, partitioned_state_space

    spec = ModelSpec(TARGET, {"n": n})
    out: dict = {"run": kind, "n": n, "partitions": partitions if kind in ("processes", "ray") else 1}
    t_all = time.perf_counter()
    if kind == "single":
        net = spec.build()
        t0 = time.perf_counter()
        ss = state_space(net, progress=False)
        out.update(nodes=ss.num_nodes, arcs=ss.num_arcs, seconds=time.perf_counter() - t0, startup=t0 - t_all)
        out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    elif kind == "inline":
        r = partitioned_state_space(spec, partitions=1, backend="inline", keep="counts")
        out.update(nodes=r.nodes, arcs=r.arcs, seconds=r.seconds, startup=r.startup_seconds)
        out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    elif kind == "processes":
        r = partitioned_state_space(spec, partitions=partitions, backend="processes", keep="counts")
        out.update(nodes=r.nodes, arcs=r.arcs, seconds=r.seconds, startup=r.startup_seconds,
                   partition_nodes=r.partition_nodes)
        driver = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        out["peak_rss_mb"] = (driver + sum(r.peak_rss_kb)) / 1024
        out["worker_rss_mb"] = [k / 1024 for k in r.peak_rss_kb]
        out["worker_cpu_s"] = list(r.cpu_seconds)
    elif kind == "ray":
        import ray

        from analysis.explore.partitioned.ray_backend import RayBackend

        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        t_ray = time.perf_counter()
        ray.init(num_cpus=os.cpu_count() or 2, include_dashboard=False, log_to_driver=False)
        out["ray_init"] = time.perf_counter() - t_ray
        be = RayBackend()
        r = partitioned_state_space(spec, partitions=partitions, backend=be, keep="counts")
        out.update(nodes=r.nodes, arcs=r.arcs, seconds=r.seconds, startup=r.startup_seconds + out["ray_init"],
                   partition_nodes=r.partition_nodes)
        driver = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        out["worker_rss_mb"] = [k / 1024 for k in r.peak_rss_kb]
        out["worker_cpu_s"] = list(r.cpu_seconds)
        daemons = 0
        try:  # Ray's own processes on this node (private API: best effort)
            node = ray._private.worker.global_worker.node
            for infos in node.all_processes.values():
                for info in infos:
                    daemons += _rss_hwm_kb(info.process.pid)
        except Exception:  # noqa: BLE001
            daemons = 0
        out["ray_daemons_rss_mb"] = daemons / 1024
        out["peak_rss_mb"] = (driver + sum(r.peak_rss_kb) + daemons) / 1024
        be.close()
        ray.shutdown()
    else:
        raise SystemExit(f"unknown run {kind!r}")
    out["wall"] = time.perf_counter() - t_all
    ru = resource.getrusage(resource.RUSAGE_SELF)
    out["driver_cpu_s"] = ru.ru_utime + ru.ru_stime
    out["states_per_s"] = out["nodes"] / out["seconds"] if out["seconds"] else float("nan")
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=12, help="philosophers (default 12)")
    ap.add_argument("--partitions", type=int, nargs="+", default=[2])
    ap.add_argument("--runs", nargs="+", default=["single", "inline", "processes", "ray"])
    ap.add_argument("--json", help="also write the results here")
    ap.add_argument("--pnml", help="a P/T net: compiled single process vs partitioned compiled kernel")
    ap.add_argument("--repeat", type=int, default=1, help="rounds of every run (--pnml)")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.pnml:
        if args.one:
            print(json.dumps(run_pnml(args.one, args.pnml, args.partitions[0])))
            return
        if args.runs == ap.get_default("runs"):
            args.runs = ["compiled", "processes"]
        results = main_pnml(args)
        if args.json:
            with open(args.json, "w") as f:
                json.dump(results, f, indent=1)
        return
    if args.one:
        print(json.dumps(run_one(args.one, args.n, args.partitions[0])))
        return
    results = []
    print(f"coloured philosophers N={args.n} on {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.1f} at start")
    print(f"{'run':<12}{'parts':>6}{'nodes':>8}{'arcs':>9}{'wall s':>9}{'explore s':>11}"
          f"{'start-up s':>12}{'states/s':>10}{'peak MB':>10}  worker CPU s")
    for kind in args.runs:
        for p in (args.partitions if kind in ("processes", "ray") else [1]):
            cmd = [sys.executable, __file__, "--one", kind, "--n", str(args.n), "--partitions", str(p)]
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            if proc.returncode != 0:
                print(f"{kind:<12}{p:>6}  failed:\n{proc.stderr[-2000:]}")
                continue
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            results.append(r)
            print(f"{kind:<12}{r['partitions']:>6}{r['nodes']:>8}{r['arcs']:>9}{r['wall']:>9.1f}"
                  f"{r['seconds']:>11.1f}{r['startup']:>12.1f}{r['states_per_s']:>10.0f}{r['peak_rss_mb']:>10.0f}  "
                  + " ".join(f"{c:.1f}" for c in r.get("worker_cpu_s", [])))
    print(f"load average {os.getloadavg()[0]:.1f} at end (other work on the machine skews wall times)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
