"""``cpn simulate MODEL``: automatic simulation with monitors.

``MODEL`` is resolved by :func:`analysis.loading.load_model` with the
``--param name=value`` arguments.  If the model's Python module has a
function ``monitors(net)`` (name set by ``--monitors``), its monitors are
attached.  One run by default; ``--replications N`` runs N with seeds
derived from ``--seed`` and reports means with 90/95/99 % confidence
intervals.  ``--report PATH`` writes the performance report (format by
extension: .txt, .csv, .json, .html), ``--log PATH`` the simulation log
(JSON Lines, single run), ``--plot PATH`` a PNG of monitor data over model
time.  Without ``--steps`` or ``--until`` a run stops after 10000 steps (or
at a breakpoint or a dead marking).

Ctrl-C ends the run: what was simulated so far is reported, marked
*PARTIAL*, and the exit code is 130.  Output paths (``--report``, ``--log``,
``--plot``) are checked before the run; an explicit ``--monitors NAME`` that
the model's module does not have is an error (the default ``monitors`` may be
absent); ``--until`` on an untimed net needs ``--steps`` (its model time stays 0).
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import importlib.util
import math
import os
import sys
from typing import Any

from cpn.simlog import write_log
from cpn.simulator import RunResult, Simulator

from .options import add_model_arguments, count_option
from ..files import check_output_path
from ..loading import ModelLoadError, _guarded, load_model, model_files, params_for
from ..performance.render import FORMATS, plot_monitors, render_text, write_report
from ..performance.replications import performance_report, replicate

__all__ = ["register", "run", "DEFAULT_STEPS"]

DEFAULT_STEPS = 10_000
_CHUNK = 2_000


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "simulate",
        help="simulate a model (random automatic runs with monitors, replications)",
        description="Simulate MODEL: fire randomly chosen enabled binding elements, observe monitors, "
                    "and report their statistics.",
    )
    add_model_arguments(p)
    p.add_argument("--steps", type=count_option, default=None, metavar="N", help="stop after N steps")
    p.add_argument("--until", type=_time_option, default=None, metavar="TIME", help="stop at model time TIME")
    p.add_argument("--seed", type=_seed_option, default=None, help="random seed, an integer >= 0 (default: fresh, printed)")
    p.add_argument("--replications", type=_positive_option, default=1, metavar="N", help="independent runs (>= 1)")
    p.add_argument("--report", metavar="PATH", help="write the performance report (.txt/.csv/.json/.html)")
    p.add_argument("--log", metavar="PATH", help="write the simulation log (JSON Lines; single run)")
    p.add_argument("--plot", metavar="PATH", help="plot monitor data over model time (PNG)")
    p.add_argument("--monitors", default=None, metavar="NAME",
                   help="function of the model's module returning its monitors (default: monitors, if the module "
                        "has one; '' for none)")
    p.add_argument("--policy", choices=("binding", "transition"), default="binding",
                   help="random choice: uniform over binding elements (default) or CPN Tools' transition first")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    p.set_defaults(func=run)
    return p


def _time_option(text: str) -> float:
    """An argparse type: a finite model time."""
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a model time: expected a finite number")
    return v


def _seed_option(text: str) -> int:
    """An argparse type: a seed, an integer >= 0 (as printed by a run: up to 128 bits and more)."""
    t = text.strip()
    if not (t.isascii() and t.isdigit()) or len(t) > 200:
        raise argparse.ArgumentTypeError(f"{text!r} is not a seed: expected an integer >= 0 (at most 200 digits)")
    return int(t)


def _positive_option(text: str) -> int:
    """An argparse type: an integer >= 1."""
    n = count_option(text) if text.strip().isdigit() else -1
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of replications: expected an integer >= 1")
    return n


def _monitor_factory(spec: str, name: str | None) -> Any:
    """The monitors function *name* of the module named by *spec*, or ``None``.

    ``name=None`` is the default: the module's ``monitors`` if it has one.
    An explicit name the module does not have is a :class:`ModelLoadError`.
    """
    explicit = name is not None
    name = "monitors" if name is None else name
    if not name:
        return None
    if spec.lower().endswith(".pnml"):
        if explicit:
            raise ModelLoadError(f"--monitors {name}: a PNML file has no monitors")
        return None
    if spec.lower().endswith(".cpn"):  # the file's own monitors (cpn.cpntools.monitors)
        return lambda net: net.monitors()
    path = spec.partition(":")[0]
    if path.endswith(".py") or os.sep in path:
        s = importlib.util.spec_from_file_location("_cpn_monitors_" + os.path.basename(path)[:-3], path)
        if s is None or s.loader is None:
            return None
        module = importlib.util.module_from_spec(s)
        _guarded(spec, lambda: s.loader.exec_module(module), "importing it for its monitors")  # type: ignore[union-attr]
    else:
        module = _guarded(spec, lambda: importlib.import_module(path), "importing it for its monitors")
    f = getattr(module, name, None)
    if f is None and hasattr(module, "__path__"):  # a package: try its submodule of that name
        try:
            f = importlib.import_module(f"{module.__name__}.{name}")
        except ImportError:
            f = None
    if inspect.ismodule(f):  # a package whose monitors live in a submodule of that name
        f = getattr(f, name, None)
    if not callable(f):
        if explicit:
            raise ModelLoadError(
                f"--monitors {name}: module {module.__name__!r} has no function {name!r} returning monitors"
                + (f" ({name!r} is {type(f).__name__})" if f is not None else "")
            )
        return None
    return f


def _until(value: float | None) -> Any:
    if value is not None and float(value).is_integer():
        return int(value)
    return value


def _single(args: argparse.Namespace, net: Any, factory: Any, progress: bool) -> tuple[Simulator, RunResult]:
    sim = Simulator(net, seed=args.seed, monitors=factory(net) if factory else (), log=bool(args.log),
                    policy=args.policy)
    until = _until(args.until)
    steps = args.steps if args.steps is not None or until is not None else DEFAULT_STEPS
    bar = None
    if progress:
        from tqdm import tqdm

        if steps is not None:
            bar = tqdm(total=steps, unit="step", desc="simulating")
        else:
            bar = tqdm(total=float(until), unit="time", desc="model time")
    done = 0
    result: RunResult | None = None
    try:
        while True:
            chunk = _CHUNK if steps is None else min(_CHUNK, steps - done)
            r = sim.run(steps=chunk, until=until, finish=False)
            t_before = result.time if result is not None else 0
            done += r.steps
            result = RunResult(done, sim.steps, sim.time, sim.state, r.reason, r.breakpoint)
            if bar is not None:
                bar.update(r.steps if steps is not None else float(sim.time) - float(t_before))
            if r.reason != "steps" or (steps is not None and done >= steps):
                break
    except KeyboardInterrupt:
        result = RunResult(done, sim.steps, sim.time, sim.state, "interrupted", None)
    finally:
        if bar is not None:
            bar.close()
    sim.finish()
    assert result is not None
    return sim, result


def run(args: argparse.Namespace) -> int:
    inputs = model_files(args.model)
    if args.report:
        ext = os.path.splitext(args.report)[1].lower()
        if ext not in FORMATS:
            raise ModelLoadError(f"--report {args.report!r}: unknown extension {ext!r}; use one of "
                                 f"{', '.join(sorted(FORMATS))}")
    for option, path in (("--report", args.report), ("--log", args.log), ("--plot", args.plot)):
        if path:
            check_output_path(path, inputs=inputs, what=option)
    params = params_for(args.model, args.param)
    net = load_model(args.model, params)
    factory = _monitor_factory(args.model, args.monitors)
    until = _until(args.until)
    if until is not None and args.steps is None and not net.is_timed:
        raise ModelLoadError(f"--until {args.until:g}: net {net.name} is untimed, so its model time stays 0 and "
                             f"the run would never reach it; use --steps N")
    progress = not args.no_progress and sys.stderr.isatty()
    if args.replications > 1:
        if args.log:
            print("cpn simulate: --log is for a single run; ignored with --replications", file=sys.stderr)
        steps = args.steps if args.steps is not None or until is not None else DEFAULT_STEPS
        reps = replicate(lambda: load_model(args.model, params), args.replications, factory, seed=args.seed,
                         steps=steps, until=until, policy=args.policy, progress=progress)
        report = performance_report(reps)
        interrupted = reps.partial
        print(f"{reps.n} of {args.replications} replications of {net.name} (seed {reps.seed})"
              + ("  *** PARTIAL: interrupted ***" if interrupted else ""))
    else:
        sim, result = _single(args, net, factory, progress)
        interrupted = result.interrupted
        report = performance_report(sim, partial=interrupted)
        report.results[0] = result
        print(f"{net.name}: {result} (seed {sim.seed})")
        if args.log:
            write_log(sim.log or [], args.log, net=net, seed=sim.seed)
            print(f"simulation log: {args.log} ({len(sim.log or [])} steps)")
    if args.report:
        fmt = write_report(report, args.report)
        print(f"performance report ({fmt}): {args.report}")
    else:
        sys.stdout.write(render_text(report))
    if args.plot:
        plot_monitors(report, args.plot)
        print(f"plot: {args.plot}")
    return 130 if interrupted else 0
