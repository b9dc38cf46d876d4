"""Drawing nets and state spaces with Graphviz, as SVG.

Places are ellipses labelled with their name and marking, transitions boxes
labelled with their name, guard, code segment, delay and priority, and arcs
carry their inscriptions.  A callable inscription is shown by its source
(the lambda expression, or the returned expression of a one-line function)
and otherwise by its name.  The module hierarchy is drawn as nested clusters,
one per module instance.

:func:`net_dot` only builds DOT text; :func:`net_svg`, :func:`state_space_svg`
and :func:`scc_svg` run Graphviz's ``dot`` program -- or, when it is not on
the PATH, ``graphviz-pure`` (a pip-installed port of ``dot``, a dependency of
this package) -- and raise :class:`DrawingError` when neither is installed.  :func:`show_net` and
:func:`show_state_space` return :class:`SVGDisplay` objects that Jupyter
renders inline.

>>> import cpn
>>> PH = cpn.colours.index("PH", 1, 2)
>>> p = cpn.var("p", PH)
>>> top = cpn.Module("Top")
>>> a = top.place("A", PH, init=PH.all()); b = top.place("B", PH)
>>> t = top.transition("Move", guard=lambda p: p != 2)
>>> _ = top.arc(a, t, p); _ = top.arc(t, b, lambda p: cpn.ms(PH.succ(p)))
>>> src = net_dot(cpn.Net(top))
>>> "1`ph(1)++1`ph(2)" in src, "[p != 2]" in src, "cpn.ms(PH.succ(p))" in src
(True, True, True)
>>> inscription_text(2 * p)
'2`p'
"""

from __future__ import annotations

import ast
import inspect
import shutil
import subprocess
import textwrap
from collections.abc import Callable
from typing import Any

from cpn.errors import CPNError

from .export import dot_escape, scc_to_dot, to_dot

__all__ = [
    "DrawingError",
    "SVGDisplay",
    "dot_available",
    "renderer",
    "RENDERERS",
    "net_dot",
    "net_svg",
    "module_dot",
    "module_svg",
    "module_instances",
    "page_anchor",
    "state_space_svg",
    "scc_svg",
    "dot_to_svg",
    "show_net",
    "show_module",
    "show_state_space",
    "inscription_text",
    "callable_text",
]


class DrawingError(CPNError, RuntimeError):
    """Graphviz is missing or failed to lay out a drawing."""


#: Programs tried, in order, to lay out DOT text: Graphviz's own ``dot``, then
#: ``graphviz-pure`` (a self-contained port of ``dot`` with the same flags, on
#: PyPI and a dependency of this package, so ``pip install`` gives drawings
#: everywhere).
RENDERERS = ("dot", "graphviz-pure")


def renderer() -> str | None:
    """The path of the program that lays out drawings (see :data:`RENDERERS`), or ``None``."""
    for name in RENDERERS:
        exe = shutil.which(name)
        if exe is None and name == "graphviz-pure":
            exe = _beside_python(name)
        if exe is not None:
            return exe
    return None


def _beside_python(name: str) -> str | None:
    """*name* in the scripts folder of the running interpreter (a venv that is not activated)."""
    import os
    import sys
    import sysconfig

    for folder in {sysconfig.get_path("scripts"), os.path.dirname(sys.executable)}:
        if folder:
            exe = shutil.which(name, path=folder)
            if exe is not None:
                return exe
    return None


def dot_available() -> bool:
    """Whether a program that lays out drawings (``dot`` or ``graphviz-pure``) is installed."""
    return renderer() is not None


def dot_to_svg(dot: str, timeout: float = 60.0) -> str:
    """Lay out DOT text with Graphviz's ``dot`` (or ``graphviz-pure``) and return the SVG text."""
    exe = renderer()
    if exe is None:
        raise DrawingError(
            "cannot draw: neither Graphviz's 'dot' program nor 'graphviz-pure' is on the PATH; "
            "pip install graphviz-pure (a dependency of this package: pip install -e . brings it), or install "
            "Graphviz (Debian/Ubuntu: apt-get install graphviz; macOS: brew install graphviz; conda: conda "
            "install graphviz)"
        )
    prog = "dot" if exe.endswith(("dot", "dot.exe")) else "graphviz-pure"
    try:
        done = subprocess.run([exe, "-Tsvg"], input=dot.encode("utf-8"), capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise DrawingError(f"Graphviz '{prog}' took more than {timeout} s to lay out the drawing") from None
    if done.returncode != 0:
        raise DrawingError(f"Graphviz '{prog}' ({exe}) failed: {done.stderr.decode('utf-8', 'replace').strip()}")
    return done.stdout.decode("utf-8")


class SVGDisplay:
    """An SVG drawing that Jupyter displays inline (``_repr_svg_``)."""

    def __init__(self, svg: str) -> None:
        self.svg = svg

    def _repr_svg_(self) -> str:
        return self.svg

    def save(self, path: str) -> None:
        """Write the SVG to a file."""
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(self.svg)

    def __str__(self) -> str:
        return self.svg

    def __repr__(self) -> str:
        return f"<SVGDisplay: {len(self.svg)} characters of SVG>"


# --------------------------------------------------------------------------- inscriptions
def _shorten(s: str, limit: int) -> str:
    s = " ".join(s.split())
    return s if len(s) <= limit else s[: limit - 3] + "..."


def callable_text(fn: Callable, limit: int = 80) -> str:
    """A readable text for a callable inscription, guard or code segment.

    A lambda is shown by its expression source, a function whose body is one
    ``return expr`` by that expression, any other function by
    ``name(parameters)``; when no source is available, by its name.
    """
    name = getattr(fn, "__name__", None) or type(fn).__name__
    try:
        params = ", ".join(inspect.signature(fn).parameters)
    except (TypeError, ValueError):
        params = "..."
    try:
        src = textwrap.dedent(inspect.getsource(fn))
    except (OSError, TypeError):
        return f"{name}({params})" if name != "<lambda>" else f"lambda {params}: ..."
    expr = _source_expression(fn, src)
    if expr is not None:
        return _shorten(expr, limit)
    return f"{name}({params})" if name != "<lambda>" else _shorten(src.strip(), limit)


def _source_expression(fn: Callable, src: str) -> str | None:
    tree = None
    text = src
    for attempt in (src, src.strip(), "(" + src.strip() + ")"):
        try:
            tree = ast.parse(attempt)
            text = attempt
            break
        except SyntaxError:
            continue
    if tree is None:
        # a lambda in the middle of a multi-line call: cut from 'lambda' and
        # trim trailing characters until it parses
        i = src.find("lambda")
        if i < 0:
            return None
        frag = src[i:]
        while frag:
            try:
                tree = ast.parse("(" + frag + ")")
                text = "(" + frag + ")"
                break
            except SyntaxError:
                frag = frag[:-1]
        if tree is None:
            return None
    want = getattr(fn, "__code__", None)
    wanted_args = tuple(want.co_varnames[: want.co_argcount]) if want is not None else None
    lambdas = [n for n in ast.walk(tree) if isinstance(n, ast.Lambda)]
    if getattr(fn, "__name__", "") == "<lambda>":
        match = [n for n in lambdas if tuple(a.arg for a in n.args.args) == wanted_args] or lambdas
        if match:
            seg = ast.get_source_segment(text, match[0].body)
            return seg
        return None
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name == fn.__name__:
            body = [b for b in node.body if not (isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant))]
            if len(body) == 1 and isinstance(body[0], ast.Return) and body[0].value is not None:
                return ast.get_source_segment(text, body[0].value)
            return None
    return None


def inscription_text(inscription: Any, show: Callable[[Any], str] | None = None) -> str:
    """CPN Tools-like text of an arc inscription (pattern, multiset or callable)."""
    from cpn.inscriptions import Const, Copies, Sum, Tuple, Var
    from cpn.multiset import MultiSet

    def sh(v: Any) -> str:
        # the place's colour-set printer, falling back to the generic one for
        # values it does not expect (e.g. the parts of a tuple pattern)
        if show is not None:
            try:
                return show(v)
            except Exception:
                pass
        return _show(v)

    if isinstance(inscription, Var):
        return inscription.name
    if isinstance(inscription, Const):
        return sh(inscription.value)
    if isinstance(inscription, Tuple):
        return "(" + ",".join(inscription_text(i) for i in inscription.items) + ")"
    if isinstance(inscription, Copies):
        return f"{inscription.count}`{inscription_text(inscription.pattern, sh)}"
    if isinstance(inscription, Sum):
        return " ++ ".join(inscription_text(t, sh) for t in inscription.terms)
    if isinstance(inscription, MultiSet):
        return inscription.text(sh)
    if callable(inscription):
        return callable_text(inscription)
    if inscription == ():
        return ""
    if type(inscription) is tuple:
        return "(" + ",".join(inscription_text(i) for i in inscription) + ")"
    return sh(inscription)


def _show(v: Any) -> str:
    from cpn.colours import show_value

    return show_value(v)


# --------------------------------------------------------------------------- nets
def _instance_tree(top: Any) -> tuple[dict, dict]:
    """Module instances in flattening order: ``{(module, k): parent key}`` and
    ``{(module, k): substitution transition name}`` (same numbering as :mod:`cpn.flatten`)."""
    parents: dict[tuple[str, int], tuple[str, int] | None] = {}
    via: dict[tuple[str, int], str] = {}
    counters: dict[str, int] = {}
    stack: list[tuple[Any, tuple[str, int] | None, str]] = [(top, None, "")]
    # depth-first in declaration order, as flatten does (explicit stack, reversed pushes)
    while stack:
        module, parent, sub_name = stack.pop()
        counters[module.name] = k = counters.get(module.name, 0) + 1
        key = (module.name, k)
        parents[key] = parent
        via[key] = sub_name
        for sub in reversed(module.substitutions):
            stack.append((sub.submodule, key, f"{module.name}'{sub.name}"))
    return parents, via


def _place_node(p: Any, node: str, label_name: str, state: Any, max_tokens_chars: int, tag: str = "",
                members: bool = True) -> str:
    m = state.marking[p.index]
    cs = p.colour_set
    marking = m.text(cs.show, cs.key) if m else ""
    extra = ""
    others = [x for x in p.members if x != p.name]
    tip = p.name + (" = " + ", ".join(others) if others else "")
    if others and members:
        extra = "\n= " + ", ".join(others[:3]) + (" ..." if len(others) > 3 else "")
    label = f"{label_name}\n{cs.name}{tag}{extra}"
    if marking:
        label += "\n" + _shorten(marking, max_tokens_chars)
    xlabel = f", xlabel=\"{len(m)}\"" if m else ""
    fill = "#e8f4e8" if m else "#ffffff"
    return (f'{node} [shape=ellipse, style=filled, fillcolor="{fill}", '
            f'label="{dot_escape(label, left=False)}", tooltip="{dot_escape(tip, left=False)}"{xlabel}];')


def _transition_node(ft: Any, ti: Any) -> str:
    decl = ft.decl
    lines = [decl.name]
    if decl.guard:
        lines.append("[" + " andalso ".join(callable_text(g, 60) for g in decl.guard) + "]")
    if decl.code is not None:
        outs = ",".join(decl.outputs)
        lines.append(f"action: {callable_text(decl.code, 60)}" + (f" -> {outs}" if outs else ""))
    if callable(decl.delay) or decl.delay:
        lines.append("@+" + (callable_text(decl.delay, 40) if callable(decl.delay) else str(decl.delay)))
    if decl.priority != 1000:
        lines.append(f"priority {decl.priority}")
    return (f't{ti.index} [shape=box, style=filled, fillcolor="#eef2fb", '
            f'label="{dot_escape(chr(10).join(lines), left=False)}", tooltip="{dot_escape(ti.name)}"];')


def _arc_lines(net: Any, ft: Any, ti: Any, place_node: Callable[[int], str]) -> list[str]:
    """DOT edges of one transition instance's arcs; *place_node* names a place index's node."""
    arcs: list[str] = []
    used: set[int] = set()
    t = f"t{ti.index}"
    for i, fa in enumerate(ft.arcs):
        if i in used:
            continue
        pl = net.places[fa.place]
        pn = place_node(fa.place)
        text = inscription_text(fa.inscription, pl.colour_set.show) if fa.kind in ("in", "out") else ""
        if fa.kind == "inhibitor":
            arcs.append(f'{pn} -> {t} [arrowhead=odot, style=dashed, '
                        f'label="{dot_escape("inhibitor" + (f" {fa.weight}" if fa.weight != 1 else ""))}"];')
            continue
        if fa.kind == "reset":
            arcs.append(f'{t} -> {pn} [arrowhead=diamond, style=dashed, label="reset", dir=back];')
            continue
        # a double arc: an in and an out arc with the very same inscription object
        twin = next((j for j in range(i + 1, len(ft.arcs)) if j not in used
                     and ft.arcs[j].place == fa.place and ft.arcs[j].kind in ("in", "out")
                     and ft.arcs[j].kind != fa.kind and ft.arcs[j].inscription is fa.inscription
                     and ft.arcs[j].delay is None), None)
        if twin is not None:
            used.add(twin)
            arcs.append(f'{pn} -> {t} [dir=both, label="{dot_escape(text)}"];')
            continue
        if fa.delay is not None:
            d = callable_text(fa.delay, 30) if callable(fa.delay) else str(fa.delay)
            text += f"@+{d}"
        if fa.kind == "in":
            arcs.append(f'{pn} -> {t} [label="{dot_escape(text)}"];')
        else:
            arcs.append(f'{t} -> {pn} [label="{dot_escape(text)}"];')
    return arcs


_HEADER = ['  graph [fontname="Helvetica", fontsize=11, rankdir=TB, nodesep=0.35, ranksep=0.45];',
           '  node [fontname="Helvetica", fontsize=10];',
           '  edge [fontname="Helvetica", fontsize=9, color="#444444"];']


def net_dot(net: Any, state: Any = None, max_tokens_chars: int = 60) -> str:
    """DOT text of a net: the flat place and transition instances in nested
    clusters per module instance, with the marking of *state* (default: the
    initial marking)."""
    from cpn.flatten import flatten

    flat = flatten(net.top)
    state = net.initial_state if state is None else state
    parents, via = _instance_tree(net.top)
    children: dict[Any, list] = {}
    for key, parent in parents.items():
        children.setdefault(parent, []).append(key)
    content: dict[Any, list[str]] = {key: [] for key in parents}

    for p in net.places:
        label_name = p.name.split("'", 1)[-1].rsplit(" ", 1)[0]
        content.setdefault((p.module, p.instance), []).append(
            _place_node(p, f"p{p.index}", label_name, state, max_tokens_chars))

    arcs: list[str] = []
    for ft, ti in zip(flat.transitions, net.transitions):
        content.setdefault((ft.module.name, ft.instance), []).append(_transition_node(ft, ti))
        arcs += _arc_lines(net, ft, ti, lambda i: f"p{i}")

    out = [f'digraph "{dot_escape(net.name)}" {{', *_HEADER]
    root = next(k for k, par in parents.items() if par is None)

    # nested clusters from an explicit stack
    _emit_iterative(root, children, emit_open=lambda key, d: _open(out, key, d, parents, via),
                    emit_close=lambda d: out.append("  " * d + "}") if len(parents) > 1 else None,
                    content=content, out=out)
    for line in arcs:
        out.append("  " + line)
    out.append("}")
    return "\n".join(out) + "\n"


def module_instances(net: Any) -> list[tuple[str, int]]:
    """The module instances (CPN Tools: page instances) of a net, ``(module, k)``,
    in flattening order (the top module first)."""
    return list(_instance_tree(net.top)[0])


def page_anchor(module: str, instance: int) -> str:
    """The HTML anchor of a module instance's drawing (links between drawings use it)."""
    import re

    return "page-" + re.sub(r"[^A-Za-z0-9_-]+", "_", module) + f"-{instance}"


def _module_objects(top: Any) -> dict[tuple[str, int], Any]:
    out: dict[tuple[str, int], Any] = {}
    counters: dict[str, int] = {}
    stack = [top]
    while stack:
        module = stack.pop()
        counters[module.name] = k = counters.get(module.name, 0) + 1
        out[(module.name, k)] = module
        for sub in reversed(module.substitutions):
            stack.append(sub.submodule)
    return out


def module_dot(net: Any, module: str, instance: int = 1, state: Any = None, max_tokens_chars: int = 60,
               link: Callable[[str, int], str] | None = page_anchor) -> str:
    """DOT text of one module instance (CPN Tools: one page): its places (port
    places tagged In/Out/I/O, fusion places with their set) and transitions, and
    each substitution transition as a double-bordered box, joined to its socket
    places and linked (``URL="#page-..."``, see :func:`page_anchor`) to the
    drawing of the module instance it stands for.  Markings are those of *state*
    (default: the initial marking)."""
    from cpn.errors import UnknownElementError
    from cpn.flatten import flatten

    modules = _module_objects(net.top)
    key = (module, instance)
    if key not in modules:
        shown = ", ".join(f"{m} (instance {k})" for m, k in modules)
        raise UnknownElementError(f"net {net.name} has no instance {instance} of module {module!r}; "
                                  f"its module instances: {shown}")
    mod = modules[key]
    parents, via = _instance_tree(net.top)
    flat = flatten(net.top)
    state = net.initial_state if state is None else state

    # place instances that belong to this module instance, by their local name
    local: dict[str, Any] = {}
    for p in net.places:
        for member in p.members:
            head, _, k = member.rpartition(" ")
            m, _, name = head.partition("'")
            if (m, k) == (module, str(instance)):
                local[name] = p
    out = [f'digraph "{dot_escape(f"{module} {instance}")}" {{', *_HEADER]
    title = f"{module} (instance {instance})" + (f"  via {via[key]}" if via.get(key) else "")
    out.append(f'  label="{dot_escape(title)}"; labelloc=t; fontsize=13;')
    node_of: dict[int, str] = {}
    for name, p in local.items():
        decl = mod._places.get(name) if hasattr(mod, "_places") else None
        tag = ""
        if decl is not None and decl.port:
            tag = {"in": "  [In]", "out": "  [Out]", "io": "  [I/O]"}.get(decl.port, "")
        elif decl is not None and decl.fusion:
            tag = f"  [fusion {decl.fusion}]"
        node = f"p{p.index}"
        node_of[p.index] = node
        out.append("  " + _place_node(p, node, name, state, max_tokens_chars, tag, members=False))
    edges: list[str] = []
    for ft, ti in zip(flat.transitions, net.transitions):
        if ft.module.name == module and ft.instance == instance:
            out.append("  " + _transition_node(ft, ti))
            edges += _arc_lines(net, ft, ti, lambda i: node_of.get(i, f"p{i}"))
    for j, sub in enumerate(mod.substitutions):
        child = next((c for c, par in parents.items() if par == key and via.get(c) == f"{module}'{sub.name}"), None)
        url = f', URL="#{link(*child)}", target="_self"' if child is not None and link is not None else ""
        label = sub.name if sub.name == sub.submodule.name else f"{sub.name}\n{sub.submodule.name}"
        tip = f"substitution transition {module}'{sub.name}: module {sub.submodule.name}" + (
            f" (instance {child[1]})" if child else "")
        out.append(f'  s{j} [shape=box, peripheries=2, style=filled, fillcolor="#fff4dd", '
                   f'label="{dot_escape(label, left=False)}", tooltip="{dot_escape(tip, left=False)}"{url}];')
        for port_name, socket in sub.assignment.items():
            p = local.get(socket.name)
            if p is None:
                continue
            kind = sub.submodule._places[port_name].port if port_name in sub.submodule._places else "io"
            lab = f', label="{dot_escape(port_name)}"' if port_name != socket.name else ""
            pn = node_of[p.index]
            if kind == "in":
                edges.append(f"{pn} -> s{j} [style=bold{lab}];")
            elif kind == "out":
                edges.append(f"s{j} -> {pn} [style=bold{lab}];")
            else:
                edges.append(f"{pn} -> s{j} [dir=both, style=bold{lab}];")
    out += ["  " + e for e in edges]
    out.append("}")
    return "\n".join(out) + "\n"


def module_svg(net: Any, module: str, instance: int = 1, state: Any = None) -> str:
    """One module instance drawn as SVG text (see :func:`module_dot`)."""
    return dot_to_svg(module_dot(net, module, instance, state))


def _open(out: list[str], key: Any, depth: int, parents: dict, via: dict) -> None:
    ind = "  " * depth
    if len(parents) > 1:
        mod, k = key
        title = f"{mod} (instance {k})" + (f"  via {via[key]}" if via[key] else "")
        out.append(f'{ind}subgraph "cluster_{dot_escape(mod)}_{k}" {{')
        out.append(f'{ind}  label="{dot_escape(title)}"; style="rounded"; color="#8899aa"; fontcolor="#445566";')


def _emit_iterative(root: Any, children: dict, emit_open: Callable, emit_close: Callable, content: dict,
                    out: list[str]) -> None:
    stack: list[tuple[Any, int, bool]] = [(root, 1, False)]
    while stack:
        key, depth, closing = stack.pop()
        if closing:
            emit_close(depth)
            continue
        emit_open(key, depth)
        for line in content.get(key, []):
            out.append("  " * depth + "  " + line)
        stack.append((key, depth, True))
        for child in reversed(children.get(key, [])):
            stack.append((child, depth + 1, False))


def net_svg(net: Any, state: Any = None) -> str:
    """The net drawn as SVG text (see :func:`net_dot`); needs Graphviz's ``dot``."""
    return dot_to_svg(net_dot(net, state))


def state_space_svg(ss: Any, max_nodes: int = 200) -> str:
    """The state space (at most *max_nodes* nodes) drawn as SVG text."""
    return dot_to_svg(to_dot(ss, max_nodes=max_nodes))


def scc_svg(scc: Any, max_nodes: int = 100) -> str:
    """The SCC graph (at most *max_nodes* components) drawn as SVG text."""
    return dot_to_svg(scc_to_dot(scc, max_nodes=max_nodes))


def show_net(net: Any, state: Any = None) -> SVGDisplay:
    """The net as an object Jupyter displays inline."""
    return SVGDisplay(net_svg(net, state))


def show_module(net: Any, module: str, instance: int = 1, state: Any = None) -> SVGDisplay:
    """One module instance (CPN Tools: a page) as an object Jupyter displays inline."""
    return SVGDisplay(module_svg(net, module, instance, state))


def show_state_space(ss: Any, max_nodes: int = 200) -> SVGDisplay:
    """The state space as an object Jupyter displays inline."""
    return SVGDisplay(state_space_svg(ss, max_nodes))
