"""``cpn report MODEL``: explore the state space and print the standard report.

``MODEL`` is resolved by :func:`analysis.loading.load_model` (``pkg.mod:attr``,
``file.py[:attr]`` or ``file.pnml``), with ``--param name=value`` passed to it.
``--prop FORMULA`` (repeatable) checks CTL formulas (:mod:`analysis.logic.ctl`);
the exit code is 1 when one fails, and its counterexample is printed.
With ``--out PATH`` the report is written atomically (temporary file, then
``os.replace``) and a short summary goes to stdout.  ``--show dead`` prints
every dead marking with its marking and the shortest path to the first one
(CPN Tools' ``ListDeadMarkings`` and ``ArcsInPath``); ``--path N`` prints the
shortest path to node ``N``.  A timed net explored without ``--condense`` gets
a note on stderr before the exploration starts: its nodes carry model time, so
a model that cycles forever has an infinite state space.

The output path is checked before the exploration (a missing folder, a
folder, an unwritable device, the model's own file), so a bad ``--out`` never
costs the work.

Exit codes (:data:`analysis.cli.EXIT_CODES`): 0 a Full state space and every
property holds, 1 a property fails, 2 a model or usage error, 3 a Partial
state space (a stop option; ``--allow-partial`` gives 0), 130 interrupted
(the report of the explored part is still written).
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from cpn.errors import CPNError

from ..files import write_atomic
from .options import add_model_arguments, count_option, seconds_option

__all__ = ["register", "run", "write_atomic", "timed_note", "dead_markings_text", "path_text"]


class ReportError(CPNError, RuntimeError):
    """A report that cannot be produced as asked (e.g. a renderer is missing)."""


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "report",
        help="explore the state space and print CPN Tools' standard report",
        description="Explore the state space of MODEL and print the standard report "
                    "(Statistics, Boundedness, Home, Liveness, Fairness).",
    )
    add_model_arguments(p)
    p.add_argument("--format", choices=("text", "json", "html"), default="text")
    p.add_argument("--out", metavar="PATH", help="write the report here (atomically) and print a summary")
    p.add_argument("--max-nodes", type=count_option, default=None, metavar="N")
    p.add_argument("--max-arcs", type=count_option, default=None, metavar="N")
    p.add_argument("--max-seconds", type=seconds_option, default=None, metavar="S")
    p.add_argument("--condense", action="store_true", help="time condensation for timed nets")
    p.add_argument("--backend", choices=("auto", "python", "compiled"), default="auto",
                   help="state-space backend: compiled (finite colour sets, machine code), python (any net), "
                        "auto (compiled when it applies; the report says which ran)")
    p.add_argument("--reduce", metavar="METHODS", default=None,
                   help="reduce the state space: stubborn (dead markings; with --prop or model properties, their "
                        "verdicts: LTL without next), symmetry (the quotient by colour permutations, with the full "
                        "counts), sweep (the sweep-line by model time: dead markings and bounds), or a '+' combination; sections and formulas a reduction does not preserve "
                        "are refused (analysis.reduce)")
    p.add_argument("--prop", action="append", default=[], metavar="FORMULA",
                   help="CTL formula to check (repeatable); exit code 1 if one fails, "
                        "3 if all hold but the state space is Partial")
    p.add_argument("--no-model-properties", action="store_true",
                   help="do not check the properties the model declares (cpn.Net(properties=...))")
    p.add_argument("--allow-partial", action="store_true",
                   help="exit 0 on a Partial state space when no property fails (default: exit 3)")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    p.add_argument("--show", action="append", default=[], choices=("dead",),
                   help="dead: print every dead marking with its marking, and the shortest path to the first "
                        "(CPN Tools' ListDeadMarkings / ArcsInPath)")
    p.add_argument("--path", type=int, action="append", default=[], metavar="NODE",
                   help="print the shortest occurrence sequence from the initial marking to node NODE (repeatable)")
    p.add_argument("--show-limit", type=int, default=10, metavar="N",
                   help="print at most N dead markings with --show dead (default 10)")
    p.set_defaults(func=run)
    return p








def _lazy(module: str, what: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ReportError(f"{what} needs {module}, which is not available: {e}") from None


def run(args: argparse.Namespace) -> int:
    # Long by design: the subcommand's steps in order (load, explore, report, write, exit code), each a few lines.
    from ..files import check_output_path
    from ..loading import load_model, model_files, params_for
    from ..report.standard import standard_report
    from ..explore.dispatch import state_space

    if args.out is not None:
        check_output_path(args.out, inputs=model_files(args.model), what="--out")
    net = load_model(args.model, params_for(args.model, args.param))
    claimed = {} if args.no_model_properties else dict(getattr(net, "properties", {}) or {})
    reduce = None
    if args.reduce:
        from ..reduce.explore import for_cli

        reduce = for_cli(args.reduce, list(claimed.values()) + list(args.prop or ()))
    if getattr(net, "is_timed", False) and not args.condense and not (args.reduce and "sweep" in args.reduce):
        print(timed_note(net), file=sys.stderr)
    ss = state_space(net, max_nodes=args.max_nodes, max_arcs=args.max_arcs, max_seconds=args.max_seconds,
                     condense=args.condense, progress=False if args.no_progress else None, backend=args.backend,
                     reduce=reduce)
    if reduce is not None and (args.show or args.path) and not hasattr(ss, "path_to"):
        raise ReportError("--show / --path need paths, and the sweep-line keeps none (its report lists the dead "
                          "markings)")
    for n in args.path:
        if not 1 <= n <= ss.num_nodes:
            raise ReportError(f"--path {n}: no node {n} in the state space of {net.name}; its nodes are "
                              f"1..{ss.num_nodes}")
    results = []
    if args.prop or claimed:
        ctl = _lazy("analysis.logic.ctl", "--prop")
        for name, text in claimed.items():
            if reduce is not None:  # a declared property the reduction does not keep is noted, not checked
                from ..reduce import ReductionRefused

                try:
                    results.append(ctl.check(ss, text, name=name))
                except ReductionRefused as e:
                    print(f"cpn report: property {name} not checked: {e}", file=sys.stderr)
                continue
            results.append(ctl.check(ss, text, name=name))
        for text in args.prop or ():
            results.append(ctl.check(ss, text))
    report = standard_report(ss, results)

    if reduce is not None:  # the reduced report: preserved sections only (analysis.reduce.report)
        doc = report.text(source=args.model) if args.format == "text" else report.json() \
            if args.format == "json" else report.html(ss)
    elif args.format == "text":
        from ..report.render_text import render_text

        doc = render_text(report, source=args.model)
    elif args.format == "json":
        from ..report.render_json import render_json

        doc = render_json(report)
    else:
        html = _lazy("analysis.report.html", "--format html")
        doc = html.render_html(report, ss)

    if args.out:
        write_atomic(args.out, doc)
        st = report.statistics
        print(f"{net.name}: {st.nodes} nodes, {st.arcs} arcs, {st.status}"
              + (f" ({st.stop_reason})" if st.stop_reason else "")
              + f"; SCC {st.scc_nodes} nodes, {st.scc_arcs} arcs; "
              f"{len(getattr(report, 'dead_markings', None) or getattr(report.liveness, 'dead_markings', ()))} "
              f"dead markings; report written to {args.out}")
    else:
        sys.stdout.write(doc)

    # stdout carries the document itself unless --out: then notes go to stderr
    stream = sys.stdout if (args.out or args.format == "text") else sys.stderr
    if "dead" in args.show:
        print(dead_markings_text(ss, limit=args.show_limit), file=stream)
    for n in args.path:
        print(path_text(ss, n), file=stream)
    failed = 0
    for r in results:
        name = getattr(r, "name", None)
        label = f"{name}: {_shorten(_formula_text(r), 150)}" if name else _formula_text(r)
        if r.holds:
            if args.out or args.format != "text":
                print(f"{label}: true", file=stream)
            continue
        failed += 1
        describe = getattr(r, "describe", None)
        print(describe() if callable(describe) else f"{label}: false; counterexample: "
              f"{getattr(r, 'counterexample', None)}", file=stream)
    if failed:
        return 1
    if ss.status != "Full":
        if ss.stop_reason == "interrupted":
            print("cpn report: interrupted: the report describes the explored part only (exit code 130)",
                  file=sys.stderr)
            return 130
        if not args.allow_partial:
            checked = ("the properties were checked on the explored part only and are not conclusive"
                       if results else "the report describes the explored part only")
            print(f"cpn report: the state space is Partial ({ss.stop_reason}): {checked} "
                  "(exit code 3; --allow-partial to accept)", file=sys.stderr)
            return 3
    return 0


def timed_note(net: Any) -> str:
    """What ``cpn report`` says before it explores a timed net without condensation."""
    return (f"cpn report: {net.name} is a timed net, explored without --condense: each node is a marking "
            "with its model time, so if the model can cycle forever (a periodic clock, a retransmission "
            "timer) its state space is infinite and the exploration never ends. Use --condense (time "
            "condensation, CPN Tools' time-equivalence method) to make it finite, or bound the run "
            "with --max-nodes / --max-seconds.")


def dead_markings_text(ss: Any, limit: int = 10) -> str:
    """Every dead marking with its marking (at most *limit*), and the shortest path to the first."""
    net = ss.net
    dead = list(ss.dead_markings())
    if not dead:
        note = " in the explored part (the state space is Partial)" if ss.status != "Full" else ""
        return f"Dead markings: none{note}"
    head = f"Dead markings: {len(dead)} ({_node_summary(dead)})"
    lines = [head]
    for n in dead[:limit]:
        lines.append(f"Dead marking {n}:")
        lines += ["  " + ln for ln in (net.format_state(ss.state(n)) or "(empty)").splitlines()]
    if len(dead) > limit:
        lines.append(f"... {len(dead) - limit} more dead markings (--show-limit N to print more)")
    lines.append(path_text(ss, dead[0]))
    return "\n".join(lines)


def path_text(ss: Any, n: int) -> str:
    """The shortest occurrence sequence from node 1 to node *n*, one binding element a line."""
    net = ss.net
    path = ss.path_to(n)
    nodes = ss.nodes_in_path(n)
    lines = [f"Path to node {n} ({len(path)} steps, a shortest one):", "  node 1"]
    for be, m in zip(path, nodes[1:]):
        lines.append(f"  {net.format_binding(be)} -> node {m}")
    return "\n".join(lines)


def _node_summary(nodes: list[int], first: int = 10) -> str:
    shown = ", ".join(str(n) for n in nodes[:first])
    return f"nodes {shown}" + (f", ... and {len(nodes) - first} more" if len(nodes) > first else "")


def _shorten(text: str, width: int) -> str:
    """A formula text cut to *width* characters (the report has it whole)."""
    return text if len(text) <= width else text[: width - 5] + " ..."


def _formula_text(r: Any) -> str:
    f = getattr(r, "formula", r)
    for how in ("summary", "pretty", "text"):
        if callable(getattr(f, how, None)):
            return getattr(f, how)()
    return str(f)
