"""``cpn export MODEL --format cpn|pnml --out FILE``: write a model to a file.

``--format cpn`` writes a CPN Tools file (:func:`cpn.save_cpn`) and prints
what it wrote, including every inscription that had no CPN ML translation
and was written as a marked stand-in; ``--format pnml`` writes PNML
(:func:`cpn.pnml.dump`).
"""

from __future__ import annotations

import argparse

from .options import add_model_arguments

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("export", help="write a model as a CPN Tools .cpn file or as PNML",
                              description=__doc__.split("\n\n")[0])
    add_model_arguments(p)
    p.add_argument("--format", choices=("cpn", "pnml"), default="cpn", help="the file format (default: cpn)")
    p.add_argument("--out", required=True, metavar="FILE", help="the file to write")
    p.add_argument("--layout", choices=("auto", "dot", "grid"), default="auto",
                   help="node positions for .cpn: Graphviz dot (auto: when installed) or a grid")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..files import check_output_path
    from ..loading import load_model, model_files, params_for

    check_output_path(args.out, inputs=model_files(args.model), what="--out")
    net = load_model(args.model, params_for(args.model, args.param))
    if args.format == "pnml":
        from cpn import pnml

        pnml.dump(net, args.out)
        print(f"wrote {args.out}")
        return 0
    from cpn.cpntools import save

    res = save(net, args.out, layout=args.layout)
    print(res.report())
    return 0
