"""Build the tutorial notebooks from this file (reviewable diffs, no outputs).

Run ``python notebooks/_build.py`` from the repository root (or anywhere) to
(re)write ``notebooks/0*.ipynb``.  The notebooks are saved *without* outputs;
``tests/notebooks/test_notebooks.py`` executes them top to bottom.

Nothing runs at import: the notebooks are written only under ``__main__``.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

SETUP = """\
# Make the checkout importable even when the project is not installed (`pip install -e .`).
import sys, pathlib
_root = pathlib.Path.cwd().resolve()
while _root != _root.parent and not (_root / "cpn" / "__init__.py").exists():
    _root = _root.parent
if (_root / "cpn" / "__init__.py").exists() and str(_root) not in sys.path:
    sys.path.insert(0, str(_root))
"""


def _cells(spec: list[tuple[str, str]]) -> list:
    import nbformat.v4 as v4

    out = []
    for kind, text in spec:
        text = text.strip("\n")
        out.append(v4.new_markdown_cell(text) if kind == "md" else v4.new_code_cell(text))
    return out


def md(text: str) -> tuple[str, str]:
    return ("md", text)


def code(text: str) -> tuple[str, str]:
    return ("code", text)


# ----------------------------------------------------------------------------- 01
def quick_start() -> list[tuple[str, str]]:
    return [
        md("""
# 01 — Quick start: a Coloured Petri Net in Python

This notebook builds the **coloured dining philosophers** step by step with the `cpn` API,
draws it, simulates it, explores its state space, prints CPN Tools' standard report, checks a
CTL property and shows the counterexample path.  Everything runs in a few seconds.

| CPN Tools | here |
|---|---|
| `colset PH = index ph with 1..4;` | `PH = colours.index("PH", 1, 4, label="ph")` |
| `var p : PH;` | `p = var("p", PH)` |
| a page | `cpn.Module("Philosophers")` |
| place with initial marking | `top.place("Think", PH, init=PH.all())` |
| arc inscription (CPN ML) | a pattern (`p`) or a **Python callable** (`lambda p: PH.succ(p)`) |
| guard, code segment | `transition(guard=..., code=..., outputs=...)` |
| State Space tool, Save report | `analysis.state_space`, `analysis.standard_report` |
"""),
        code(SETUP),
        code("""
import cpn
from cpn import colours, ms, var
from cpn.simulator import Simulator
from analysis import state_space, standard_report, render_text, dead_markings, shortest_path
from analysis import check
from analysis.report.draw import show_net, show_state_space
"""),
        md("""
## 1. Colour sets and variables

A **colour set** is the type of the tokens a place may hold.  `index` is CPN Tools' index colour
set: the values `ph(1) … ph(4)` with `PH.succ` wrapping around (philosopher 4's right-hand
neighbour is philosopher 1).  A **variable** is typed by a colour set; the engine binds it by
matching tokens on input arcs.
"""),
        code("""
N = 4
PH = colours.index("PH", 1, N, label="ph")
p = var("p", PH)

print("PH =", PH.all())
print("succ(ph(4)) =", PH.succ(PH(4)))
"""),
        md("""
## 2. Places

A **module** is a CPN Tools page.  Each place has a colour set and an initial marking (a multiset,
or any iterable of tokens).  Every philosopher starts thinking; fork *i* lies left of
philosopher *i*, so all forks are on the table.
"""),
        code("""
top = cpn.Module("Philosophers")
think    = top.place("Think", PH, init=PH.all())
has_left = top.place("HasLeft", PH)
eat      = top.place("Eat", PH)
fork     = top.place("Fork", PH, init=PH.all())
"""),
        md("""
## 3. Transitions and arc inscriptions

This is the textbook version with two separate steps: take the *left* fork, then the *right*
one.  An arc inscription is either

* a **pattern** — a variable such as `p`, a constant, a tuple of patterns, `2*p` — which binds
  variables by matching tokens, or
* a **Python callable** whose parameter names are variables.  It is evaluated once the variables
  are bound (here by the arc from `HasLeft`) and returns a token or a multiset (`ms(...)`).

Two input arcs from the same place add up: `Release` puts back *both* forks with one arc
returning `ms(p, PH.succ(p))` (CPN ML: ``1`p ++ 1`succ p``).
"""),
        code("""
take_left = top.transition("TakeLeft")
top.arc(think, take_left, p)
top.arc(fork, take_left, p)              # the left fork has the philosopher's number
top.arc(take_left, has_left, p)

take_right = top.transition("TakeRight")
top.arc(has_left, take_right, p)
top.arc(fork, take_right, lambda p: PH.succ(p))     # the right fork: evaluated once p is bound
top.arc(take_right, eat, p)

release = top.transition("Release")
top.arc(eat, release, p)
top.arc(release, think, p)
top.arc(release, fork, lambda p: ms(p, PH.succ(p)))  # both forks back: 1`p ++ 1`succ(p)

net = cpn.Net(top, name="philosophers")   # flatten and compile once
[pl.name for pl in net.places], [t.name for t in net.transitions]
"""),
        md("""
`cpn.Net` flattens the module hierarchy into **place instances** and **transition instances**
named as in CPN Tools (`Philosophers'Think 1`) and compiles a fast successor function.

## 4. Draw the net

`show_net` lays the net out with Graphviz and returns an SVG that Jupyter shows inline.  Places
show their current marking, arcs their inscriptions (callables by their source).
"""),
        code("""
show_net(net)
"""),
        md("""
## 5. Enabling and firing by hand

`net.enabled(state)` lists the **binding elements** (transition instance + binding) that may occur;
`net.fire` returns a new, immutable state — nothing is mutated.
"""),
        code("""
s0 = net.initial_state
for be in net.enabled(s0):
    print(net.format_binding(be))

s1 = net.fire(s0, net.binding_element("TakeLeft", p=PH(1)))
print()
print(net.format_state(s1))
"""),
        code("""
show_net(net, s1)     # the marking after philosopher 1 took the left fork
"""),
        md("""
## 6. Simulate

The simulator picks a random enabled binding element at each step.  A **seed** makes the run
reproducible; `log=True` keeps the simulation log.
"""),
        code("""
sim = Simulator(net, seed=2024, log=True)
result = sim.run(steps=8)
print(result)
for entry in sim.log:
    print(f"step {entry.step}: {net.format_binding(entry.binding_element)}")
print()
print(net.format_state(sim.state))
"""),
        md("""
## 7. Explore the state space

`state_space(net)` explores every reachable marking breadth-first.  Nodes are numbered from 1 in
the order found (node 1 is the initial marking), arcs are binding elements.
"""),
        code("""
ss = state_space(net)
print(ss.status, "-", ss.num_nodes, "nodes,", ss.num_arcs, "arcs")
"""),
        md("""
## 8. The standard report

The same five sections as CPN Tools' *Save Report*: Statistics, Boundedness, Home, Liveness and
Fairness properties.  The report is data (`report.liveness.dead_markings`, …); `render_text` prints
it in CPN Tools' layout (`analysis.report.html.render_html` makes a self-contained HTML page).
"""),
        code("""
report = standard_report(ss)
print(render_text(report))
"""),
        code("""
print("dead markings:", report.liveness.dead_markings)
print("integer bounds of Eat (upper, lower):", report.boundedness.integer["Philosophers'Eat 1"])
"""),
        md("""
## 9. Check a CTL property and show the counterexample

`AG not dead` — *in every reachable marking something can still happen* — fails: if every
philosopher takes the left fork, nobody can take a right one.  The checker returns a
counterexample path, which we replay marking by marking.
"""),
        code("""
res = check(ss, "AG not dead")
print(res.describe())
"""),
        code("""
for i, (node, state) in enumerate(zip(res.nodes, res.replay())):
    step = "initial marking" if i == 0 else net.format_binding(res.path[i - 1])
    print(f"--- node {node}  ({step})")
    print(net.format_state(state))
"""),
        code("""
show_net(net, res.replay()[-1])     # the deadlock: every philosopher holds the left fork
"""),
        md("""
Properties that hold: at most two of the four philosophers eat at once, two of them *can* eat
at the same time (`EF`, with a witness path), and two neighbours never eat together.  Atomic
propositions may be Python predicates over a state, named in the formula text.
"""),
        code("""
print(check(ss, 'AG (tokens("Eat") <= 2)'))
print(check(ss, 'EF tokens("Eat") == 2'))

def neighbours_eat(state):
    eating = net.tokens(state, "Eat")
    return any(eating.count(q) and eating.count(PH.succ(q)) for q in PH.all())

print(check(ss, "AG not neighbours_eat", predicates={"neighbours_eat": neighbours_eat}))
"""),
        md("""
## 10. Draw the state space

Each node shows its number and marking; the dead marking is the node without successors.
"""),
        code("""
show_state_space(ss)
"""),
        md("""
## 11. Guards and code segments

A **guard** is a Python predicate over the transition's variables; a **code segment** (CPN Tools'
*action*) is a function of input variables returning output variables, which the output arcs use.
This is where the robot controller runs its kinematics.  A tiny counter:
"""),
        code("""
N5 = colours.integer("N5", 0, 5)
n, m = var("n", N5), var("m", N5)
counter = cpn.Module("Counter")
c = counter.place("C", N5, init=[0])
inc = counter.transition("Inc", guard=lambda n: n < 3, code=lambda n: {"m": n + 1}, outputs=("m",))
counter.arc(c, inc, n)
counter.arc(inc, c, m)
cnet = cpn.Net(counter)
css = state_space(cnet)
print(css.num_nodes, "nodes; dead marking:", cnet.format_state(css.state(dead_markings(css)[0])))
"""),
        md("""
## 12. The CPN Tools version

`models.classic.dining_philosophers` is the CPN Tools sample net, where a philosopher takes both
chopsticks in one step.  It has no dead marking, and its state space matches CPN Tools
(11 nodes, 30 arcs for five philosophers).
"""),
        code("""
from models.classic import dining_philosophers
ref = dining_philosophers.net()
rss = state_space(ref)
rrep = standard_report(rss)
print(rss.num_nodes, "nodes,", rss.num_arcs, "arcs; dead markings:", rrep.liveness.dead_markings)
print(check(rss, "AG not dead"))
"""),
        md("""
Next: `02_robot_controller.ipynb` applies the same tools to the robot controller model.
"""),
    ]


# ----------------------------------------------------------------------------- 04
def trajectory_accuracy() -> list[tuple[str, str]]:
    return [
        md("""
# 04 — Trajectory accuracy: A → B → C on the Motoman HP6

The paper's experiment: the tool centre moves from **A** through **B** to **C** either along two
straight lines (35 ms interpolation period) or along the arc through the three points (40 ms),
with Cartesian steps of at most 8 mm.  Every interpolation node is solved by inverse kinematics
(nearest the previous solution, starting from the mastering pose), and we measure how far the
forward kinematics of the joint solution lands from the ideal path — the paper's figures 6 and 7.
Between nodes the joints are sampled every 8 ms (the PMAC servo period).

`robot.experiment.run_experiment` does all of this with numpy only (no Petri nets here); the
same kinematics and interpolation code runs inside the controller CPN's code segments.
"""),
        code(SETUP),
        code("""
%matplotlib inline
import numpy as np
import robot
from robot.experiment import (HP6_POINTS, HP6_ATTITUDES, run_experiment,
                              plot_paths, plot_errors, plot_joints)

arm = robot.hp6()
for name, xyz in HP6_POINTS.items():
    print(name, "position (mm):", xyz, "  RPY (rad):", np.round(HP6_ATTITUDES[name], 3))
"""),
        md("""
## 1. Run the experiment

Default settings: 8 mm steps, constant speed `step / period`, RPY attitude increments, the 8 ms
joint samples at the constant target speed of each segment (the paper's *joint step / t*).
"""),
        code("""
res = run_experiment(arm)
print("line:", res.line.path.n_segments, "segments,", len(res.line.path), "nodes")
print("arc: ", res.arc.path.n_segments, "segments,", len(res.arc.path), "nodes")
"""),
        code("""
display(plot_paths(res))
"""),
        md("""
## 2. Position error per node (figures 6 and 7)

Line: distance of each IK-solved node to the ideal polyline A–B–C.  Arc: the radial error
`| |p − p0| − r |` and the distance from the plane of the circle.  With exact closed-form IK the
node errors are at floating-point level (≈ 1e-13 mm).
"""),
        code("""
display(plot_errors(res))
"""),
        md("""
## 3. Joint trajectories

Joint angles and speeds of the 8 ms servo samples.
"""),
        code("""
display(plot_joints(res, "line"))
"""),
        code("""
display(plot_joints(res, "arc"))
"""),
        md("""
## 4. Summary numbers

Node errors, the error of the 8 ms servo samples between nodes (the chord error of joint-space
interpolation), and the joint-limit ratios (peak / catalogue limit; above 1 means the limit is
exceeded) of the executed 8 ms servo stream; `node_max_accel_ratio` is that of the node sequence
alone.
"""),
        code("""
def table(summary):
    keys = list(next(iter(summary.values())))
    print(f"{'':22s}" + "".join(f"{k:>14s}" for k in summary))
    for k in keys:
        print(f"{k:22s}" + "".join(f"{summary[m][k]:14.4g}" for m in summary))

table(res.summary())
"""),
        md("""
## 5. Ramping from and to rest

The constant-speed run starts and stops abruptly and turns the corner at B at full speed, so even
its node sequence needs several times the HP6's acceleration limit (`node_max_accel_ratio` above
1).  Giving a Cartesian acceleration makes the look-ahead ramp the speed from and to rest and slow
down at the corner (deviation 0.05 mm); at 1000 mm/s² the node sequences of both moves stay within
the joint limits, for a move about 0.4 s longer.  The executed linear 8 ms stream does not: it
changes each joint's speed within one period at every node, so its accelerations
(`max_accel_ratio`) stay far above the limit -- the case for PVT below.  The node errors do not
change: only the timing does.
"""),
        code("""
ramped = run_experiment(arm, accel=1000.0)
table({"line": res.line.summary(), "line ramped": ramped.line.summary(),
       "arc": res.arc.summary(), "arc ramped": ramped.arc.summary()})
"""),
        code("""
display(plot_joints(ramped, "line"))
"""),
        md("""
## 6. Linear versus PVT servo interpolation

Between nodes the 8 ms servo samples can run at each segment's constant joint speed (`"linear"`,
the paper's *joint step / t*) or along PVT cubics (`"pvt"`, position and speed continuous, as a
PMAC PVT move).  With the look-ahead plan each cubic passes its node at the planned speed, so at
the corner at B the stream slows down as planned: it stays within about 0.08 mm of the ideal line
(the planned corner deviation of 0.05 mm plus the chord error of joint-space interpolation between
nodes, which the linear stream has too: 0.045 mm), and its joint accelerations stay at about the
limit instead of ten or more times it.  On the smooth arc PVT is the more accurate of the two.
"""),
        code("""
from matplotlib.figure import Figure

pvt = run_experiment(arm, accel=1000.0, servo="pvt")
fig = Figure(figsize=(11, 3.8))
for k, which in enumerate(("line", "arc")):
    ax = fig.add_subplot(1, 2, k + 1)
    for label, r in (("linear", ramped), ("pvt", pvt)):
        move = getattr(r, which)
        ax.plot(move.trajectory.t, move.servo_errors, label=f"{label}: max {move.servo_errors.max():.3f} mm")
    ax.set_title(f"{which}: error of the 8 ms servo samples")
    ax.set_xlabel("time (s)"); ax.set_ylabel("mm"); ax.grid(True, alpha=0.3); ax.legend(fontsize="small")
fig.tight_layout()
display(fig)
"""),
        code("""
for name, r in (("constant speed", res), ("ramped", ramped), ("ramped + pvt", pvt)):
    for which in ("line", "arc"):
        move = getattr(r, which)
        joints = ["SLURBT"[j] for j in sorted({v.joint for v in move.limits.violations})]
        print(f"{name:15s} {which}: node error mean {move.mean_error:.1e} / max {move.max_error:.1e} mm, "
              f"servo max {move.servo_errors.max():.3f} mm, duration {move.summary()['duration_s']:.2f} s, "
              f"joints over a limit: {joints or 'none'}")
"""),
    ]

# ----------------------------------------------------------------------------- shared helper
TRACE_HELPER = """\
def marking_lines(net, state):
    \"\"\"{place instance: marking text} of every place instance (empty ones included).\"\"\"
    out = {}
    for line in net.format_state(state, empty=True).splitlines():
        name, _, text = line.partition(": ")
        out[name] = text
    return out

def show_trace(net, result, ss=None, last=None):
    \"\"\"Replay a CTL witness/counterexample: each step and the place instances it changes.\"\"\"
    states = result.replay()
    steps = list(enumerate(zip(result.path, states[1:]), start=1))
    if last is not None and len(steps) > last:
        print(f"... {len(steps) - last} earlier steps omitted ...")
        steps = steps[-last:]
    prev = marking_lines(net, states[steps[0][0] - 1]) if steps else marking_lines(net, states[0])
    if not steps or steps[0][0] == 1:
        print(f"node {result.nodes[0]}: initial marking")
    for i, (be, state) in steps:
        cur = marking_lines(net, state)
        print(f"step {i}: {net.format_binding(be)}  -> node {result.nodes[i]}")
        for place in cur:
            if cur[place] != prev.get(place):
                print(f"      {place}: {prev.get(place) or 'empty'}  ->  {cur[place] or 'empty'}")
        prev = cur
    if ss is not None and result.nodes and ss.out_degree(result.nodes[-1]) == 0:
        print(f"node {result.nodes[-1]} is a dead marking")
"""


# ----------------------------------------------------------------------------- 02
def robot_controller() -> list[tuple[str, str]]:
    return [
        md("""
# 02 — The robot controller: verification before coding

The controller of the open-architecture robot is a hierarchical CPN (`models.controller`): one
module per controller function — HMI, system management (start-up, homing, modes, fault latch
and recovery, shutdown), parameter setting, kinematics analysis, teach/replay, trajectory
interpolation, safety check, the PComm32 communication link, and the PMAC card (motion buffer,
servo loop, PLC with the gripper and the E-stop interlock, homing) — each a substitution
transition of `Top`.  The real `robot` code (inverse kinematics, path interpolation, joint-limit
and workspace checks, the PMAC program parser) runs inside the guards and code segments.

The **verification configuration** is small on purpose: a SCARA arm, twenty operator commands
(start-up, a move before homing, homing, modes, a recovery, parameter settings — one beyond the
hardware —, a jog that is unsafe from B, an unreachable point, a point below the table, a move in
the wrong mode, teach and replay, shutdown), coarse interpolation, a 2-segment PMAC buffer, at
most one lost message and one fault (an emergency-stop press or a following error).  Its full
state space takes a second or two.  Every run of it ends (the state space is acyclic); section 4
adds a configuration with cycles.
"""),
        code(SETUP),
        code("""
import models.controller as controller
from models.controller.config import VERIFY
from models.controller.properties import properties
from analysis import state_space, standard_report, render_text
from analysis import check
from analysis.report.draw import show_module

print("modules:", list(controller.MODULES))
print("buffer size:", VERIFY.buffer_size, " max lost messages:", VERIFY.max_losses)
for cid, (kind, arg) in enumerate(VERIFY.script, start=1):
    print(f"  command {cid}: {kind} {arg}")
"""),
        code("""
net = controller.net()           # the verification configuration
print(net.name, "-", len(net.places), "place instances,", len(net.transitions), "transition instances")
show_module(net, "Top")          # the top page: each double box is a module (show_net(net) draws it all, flat)
"""),
        code("""
show_module(net, "Communication")   # one page: PComm32, retransmission timer, lossy link
"""),
        md("""
## 1. State space and standard report

We explore the full state space and check the named design properties; the report lists the
properties after CPN Tools' five sections.
"""),
        code("""
ss = state_space(net, progress=False)
props = net.properties            # = properties(VERIFY): what `cpn report` checks
results = {name: check(ss, formula) for name, formula in props.items()}
report = standard_report(ss, properties=list(results.values()))
text = render_text(report)

def section(text, title):
    \"\"\"One section of a text report, from its title to the next section.\"\"\"
    lines, out, on = text.splitlines(), [], False
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if nxt.startswith("-----") and line.strip():
            on = line.strip().startswith(title)
        if on:
            out.append(line)
    return "\\n".join(out)

print(section(text, "Statistics"))
print(section(text, "Liveness"))
"""),
        code("""
print(section(text, "Home"))
print(section(text, "Boundedness")[:2500], "...")
"""),
        md("""
## 2. The design properties

| name | formula meaning |
|---|---|
| `terminal` | every dead marking is the designated terminal one: the HMI has finished its script — *no unexpected deadlock* |
| `can_finish` | from every reachable marking the HMI can still finish (`AG EF`) |
| `finishes` | on every path the HMI finishes (`AF`) |
| `safe` | no segment the card's own check finds unsafe ever reaches the PMAC buffer |
| `buffer` | the PMAC buffer never holds more than its size |
| `can_ack` / `acknowledged` | for every request `(c, k)`: while it is pending, *its own* response can still reach (`EF`) / reaches (`AF`) the host — *commands acknowledged* |
| `can_answer` / `answered` | for every operator command `c`: while it is in progress, *its own* result can still reach / reaches the HMI |
| `homed_motion` | no segment reaches the card while its axes are not homed — *no motion before homing* |
| `mode_motion` | no move starts in an operating mode that does not allow it |
| `fault_stop` | while the card is faulted (E-stop, following error) no segment is executed — *every fault ends in a safe stop* |
| `fault_latched` | every fault of the card ends latched on the host |
| `params_checked` | no parameter outside the card's own bounds reaches it — *no unvalidated parameter is used* |
| `shutdown` | a finished run leaves the motors killed |

The per-request properties quantify over the finite set of request ids
(`properties.request_ids`), ASK-CTL style: `forall (c, k) in {...}: AG (...)`. Each instance is
checked, and when one fails the result names the request: `r.instance == {"c": 2, "k": 0}`.
"""),
        code("""
from models.controller.properties import request_ids, acknowledged_one
print(len(request_ids(VERIFY)), "request ids:", request_ids(VERIFY))
print("acknowledged:", props["acknowledged"])
print("its instance for request (2, 0):", acknowledged_one(2, 0))
for name, r in results.items():
    print(f"{name:13s} {'holds' if r.holds else 'FAILS':6s} {props[name][:90]}{'...' if len(props[name]) > 90 else ''}")
"""),
        code("""
from analysis import upper_integer_bound, dead_markings
print("PMAC buffer bound:", upper_integer_bound(ss, "PMAC'Buffer 1"))
print("dead markings:", dead_markings(ss))
print(net.format_state(ss.state(dead_markings(ss)[0])))
"""),
        md("""
## 3. A faulty variant: the lost acknowledgement

`controller.net(fault="lost_ack")` removes the host's retransmission timeout: PComm32 waits for
the card's answer, and when the link loses the request (or the answer) the host waits forever.
The liveness properties fail (and `fault_latched`, whose `AF` needs the run to go on); the
counterexample is a shortest path to the deadlock.
"""),
        code("""
faulty = controller.net(fault="lost_ack")
fss = state_space(faulty, progress=False)
fresults = {name: check(fss, formula) for name, formula in props.items()}
print(fss.status, fss.num_nodes, "nodes,", fss.num_arcs, "arcs")
for name, r in fresults.items():
    print(f"{name:13s} {'holds' if r.holds else 'FAILS'}")
"""),
        code("""
cex = fresults["terminal"]
print(cex.describe())
"""),
        md("""
Replayed marking by marking: each step with the binding element that occurs and the place
instances whose marking it changes.
"""),
        code(TRACE_HELPER),
        code("""
show_trace(faulty, cex, fss)
"""),
        md("""
## 4. Cycles: a link that may lose any number of messages

In the verification configuration every run ends, so `AF p` only says "every dead marking
reached satisfies p".  `controller.net(max_losses=None)` removes the loss budget: the link may
lose every retransmission, and the state space has cycles.  Such a net declares only the
home-style properties (`can_finish`, `can_ack`, `can_answer`); the `AF` ones fail with a
*lasso* — a run that loses the same message forever — because CTL has no fairness assumption.
The fairness section of the standard report says the same: `Deliver Request` and
`Deliver Response` are only *just*, not *fair*, while `Timeout` is impartial.
"""),
        code("""
lossy = controller.net(max_losses=None)
lss = state_space(lossy, progress=False)
print(lss.status, lss.num_nodes, "nodes,", lss.num_arcs, "arcs")
for name, f in lossy.properties.items():
    print(f"{name:13s} {'holds' if check(lss, f).holds else 'FAILS'}")
lasso = check(lss, props["acknowledged"])
print("acknowledged (AF):", "holds" if lasso.holds else "FAILS", "- lasso of", len(lasso.path),
      "steps, cycle from step", lasso.loop)
for be in lasso.path[lasso.loop:]:
    print("   cycle:", lossy.format_binding(be))
print("Fairness Properties (Communication)")
for t, kind in standard_report(lss).fairness.per_transition.items():
    if t.startswith("Communication'"):
        print(f"   {t:36s} {kind}")
"""),
        md("""
## 5. The other seeded faults

* `no_safety` — the safety check passes every plan: the jog from B reaches the PMAC buffer,
  where the card's own check (restated soft limits) flags it;
* `buffer_overflow` — the interpolator does not wait for free slots in the rotary buffer;
* `naive_dedup` with `preset="early"` — premature timeouts duplicate requests, and a card that
  only compares a request with its *last* one runs a late duplicate again;
* `no_interlock` — the card's PLC flags an E-stop but neither flushes the buffer nor kills the
  motors.

Each breaks the property that guards against it (`properties.FAULT_BREAKS` names one for every
property; `docs/controller.md` lists them all).
"""),
        code("""
for fault, kw in (("no_safety", {}), ("buffer_overflow", {}), ("naive_dedup", {"preset": "early"}),
                  ("no_interlock", {})):
    fnet = controller.net(fault=fault, **kw)
    s = state_space(fnet, progress=False)
    failing = {name: check(s, f) for name, f in fnet.properties.items()}
    failing = {name: r for name, r in failing.items() if not r.holds}
    print(f"{fault}: {s.num_nodes} nodes; fails {sorted(failing)}")
    for name, r in failing.items():
        print(f"  {name}: counterexample of {len(r.path)} steps; last steps:")
        for be in r.path[-3:]:
            print("     ", fnet.format_binding(be))
"""),
        md("""
The HTML version of this report (net drawing, tables, the properties with their paths) is one
call: `analysis.report.html.write_html("controller.html", report, ss)`, or from the command line
`cpn report models.controller:net --format html --out report.html`.
"""),
    ]


# ----------------------------------------------------------------------------- 03
def extending_a_subnet() -> list[tuple[str, str]]:
    return [
        md("""
# 03 — Extending a subnet: swapping the communication module

Each controller module is built by a function `(config, ctx) -> cpn.Module`;
`controller.net(modules={"Communication": my_builder})` puts another module behind the same
substitution transition, as long as it has the same **ports**:

| port | colour set | direction |
|---|---|---|
| `Request` | REQ `(cid, segment, text)` | In — host requests |
| `Response` | RESP `(cid, segment, status)` | Out — answers to the host |
| `To PMAC` | REQ | Out — requests delivered to the card |
| `From PMAC` | RESP | In — the card's responses |

We write two variants of the PComm32 link here, in the notebook, and re-check the same
properties on each:

1. **reliable link** — a perfect wire: nothing is lost, no retransmission needed;
2. **lossy link without retransmission** — messages may be lost and the host just waits;
3. the shipped module: lossy link **with** retransmission on timeout (the reference design).
"""),
        code(SETUP),
        code("""
import cpn
from cpn import var, colours
import models.controller as controller
from models.controller.colours import colour_sets
from models.controller.config import VERIFY
from models.controller.properties import properties
from analysis import state_space, standard_report
from analysis import check
from analysis.report.draw import show_net

props = properties(VERIFY)        # what controller.net() declares
"""),
        md("""
## 1. A reliable link

Stop-and-wait without losses: `Send` puts the request on the wire and remembers its id
`(cid, k)` as `Pending` (the per-request properties look there); the card's response clears it.
"""),
        code("""
def reliable_link(config, ctx):
    cs = colour_sets(config.timed)
    lat = config.latency_us if config.timed else None
    m = cpn.Module("Communication")
    request   = m.place("Request", cs.REQ, port="in")
    response  = m.place("Response", cs.RESP, port="out")
    to_pmac   = m.place("To PMAC", cs.REQ, port="out")
    from_pmac = m.place("From PMAC", cs.RESP, port="in")
    pending   = m.place("Pending", cs.RID)     # the id (cid, k) the host waits for
    c, k = var("c", cs.CID), var("k", colours.INT)
    line, st = var("line", colours.STRING), var("st", colours.STRING)

    send = m.transition("Send")
    m.arc(request, send, (c, k, line))
    m.arc(send, pending, (c, k))
    m.arc(send, to_pmac, (c, k, line), delay=lat)

    back = m.transition("Deliver Response")
    m.arc(from_pmac, back, (c, k, st))
    m.arc(pending, back, (c, k))
    m.arc(back, response, (c, k, st), delay=lat)
    return m

reliable = controller.net(modules={"Communication": reliable_link})
show_net(cpn.Net(reliable_link(VERIFY, None), name="reliable link"))
"""),
        md("""
## 2. A lossy link without retransmission

The wire may lose a request or a response (`Loss Budget`: at most `config.max_losses` in a run,
one in the verification configuration) and the host has no timeout.
"""),
        code("""
def lossy_link(config, ctx):
    cs = colour_sets(config.timed)
    lat = config.latency_us if config.timed else None
    m = cpn.Module("Communication")
    request   = m.place("Request", cs.REQ, port="in")
    response  = m.place("Response", cs.RESP, port="out")
    to_pmac   = m.place("To PMAC", cs.REQ, port="out")
    from_pmac = m.place("From PMAC", cs.RESP, port="in")
    pending   = m.place("Pending", cs.RID)     # the id (cid, k) the host waits for
    link      = m.place("Link", cs.REQ)
    budget    = m.place("Loss Budget", cs.UNIT, init=[()] * config.max_losses)
    c, k = var("c", cs.CID), var("k", colours.INT)
    line, st = var("line", colours.STRING), var("st", colours.STRING)

    send = m.transition("Send")
    m.arc(request, send, (c, k, line))
    m.arc(send, pending, (c, k))
    m.arc(send, link, (c, k, line))

    deliver = m.transition("Deliver Request")
    m.arc(link, deliver, (c, k, line))
    m.arc(deliver, to_pmac, (c, k, line), delay=lat)

    lose = m.transition("Lose Request")
    m.arc(link, lose, (c, k, line))
    m.arc(budget, lose, None)

    back = m.transition("Deliver Response")
    m.arc(from_pmac, back, (c, k, st))
    m.arc(pending, back, (c, k))
    m.arc(back, response, (c, k, st), delay=lat)

    lose_r = m.transition("Lose Response")
    m.arc(from_pmac, lose_r, (c, k, st))
    m.arc(budget, lose_r, None)
    return m

lossy = controller.net(modules={"Communication": lossy_link})
show_net(cpn.Net(lossy_link(VERIFY, None), name="lossy link"))
"""),
        md("""
## 3. Re-check the properties on every variant
"""),
        code("""
variants = {
    "reference (lossy + retransmission)": controller.net(),
    "reliable link": reliable,
    "lossy, no retransmission": lossy,
}
spaces, checks = {}, {}
for name, n in variants.items():
    spaces[name] = state_space(n, progress=False)
    checks[name] = {p: check(spaces[name], f) for p, f in props.items()}

header = f"{'variant':36s}{'nodes':>7s}{'arcs':>7s}{'dead':>6s}  " + "  ".join(f"{p:>12s}" for p in props)
print(header)
print("-" * len(header))
for name, s in spaces.items():
    rep = standard_report(s)
    cells = "  ".join(f"{('ok' if checks[name][p].holds else 'FAILS'):>12s}" for p in props)
    print(f"{name:36s}{s.num_nodes:7d}{s.num_arcs:7d}{len(rep.liveness.dead_markings):6d}  {cells}")
"""),
        md("""
## 4. The difference

The reliable link is the smallest space and satisfies everything, but it assumes a wire that never
fails.  Once losses are possible, the variant without retransmission deadlocks: the host waits
for an answer that never comes.  The counterexample (shortest path to such a dead marking):
"""),
        code(TRACE_HELPER),
        code("""
cex = checks["lossy, no retransmission"]["terminal"]
print(cex.describe())
print()
show_trace(lossy, cex, spaces["lossy, no retransmission"])
"""),
        md("""
The reference module starts a retransmission timer at `Send` (a copy of the request on
`Timer`) and adds a `Timeout` transition that consumes it and retransmits the pending request
when nothing of it is left on the wire or at the card; the card answers duplicates from its last
reply: with one loss allowed, every property holds again.  (`Discard Duplicate` is dead here:
without premature timeouts there are no late duplicates; `controller.net(preset="early")`
exercises it.)  How much each variant's link
transitions occur in its state space (the number of arcs they label), and which are dead:
"""),
        code("""
from collections import Counter
for name, s in spaces.items():
    counts = Counter(s.arc(a)[2].transition.name for a in s.arcs())
    comm = {t.name.split("'")[1][:-2]: counts[t.name]
            for t in s.net.transitions if t.name.startswith("Communication'")}
    dead = [t for t in standard_report(s).liveness.dead_transitions if t.startswith("Communication'")]
    print(f"{name:36s} {comm}  dead: {dead or 'none'}")
"""),
        md("""
To try two losses, pass `max_losses=2` — every variant accepts the configuration overrides of
`controller.net` (`buffer_size`, `max_losses`, `estop`, `following_error`, ...);
`max_losses=None` removes the budget (a state space with cycles, see notebook 02).
"""),
        code("""
two = state_space(controller.net(max_losses=2), progress=False)
print("reference with 2 losses:", two.num_nodes, "nodes;",
      {p: check(two, f).holds for p, f in props.items()})
"""),
    ]


# ----------------------------------------------------------------------------- 05
def cycle_performance() -> list[tuple[str, str]]:
    return [
        md("""
# 05 — Cycle performance by timed simulation

The **timed configuration** of the controller (`controller.timed_net()`) runs the paper's
interpolation: Cartesian steps of at most 8 mm per 35 ms period, joint-space moves every 8 ms, a one-way PComm32
latency of 2 ms plus an exponential jitter of mean 0.5 ms, a host processing delay uniform on
0..1 ms, a PMAC reply at its next servo interrupt (one to two periods of 442 µs) and an
8-segment rotary buffer (`models.controller.timing` documents the distributions).
Time is in **integer microseconds**.  The script is a working cycle: power, homing, automatic
mode, arc A→B→C, teach, line C→A, joint move A→B, grip, replay, shutdown.

We simulate it with monitors, replicate the run, compute confidence intervals, and ask a what-if
question: *how much link latency can stop-and-wait streaming take before the PMAC buffer runs dry?*
"""),
        code(SETUP),
        code("""
%matplotlib inline
import numpy as np
from matplotlib.figure import Figure
import models.controller as controller
from models.controller import monitors as cm
from models.controller.config import TIMED
from cpn.simulator import Simulator
from cpn.monitors import MarkingSize, CountTransitionOccurrences
from analysis.performance import replicate, performance_report, confidence_interval
from analysis.performance.render import render_text as performance_text

print("Cartesian period", TIMED.cart_period_us, "us; joint period", TIMED.joint_period_us,
      "us; latency", TIMED.latency_us, "us; buffer", TIMED.buffer_size, "segments")
net = controller.timed_net()
print(net.name, "timed:", net.is_timed)
"""),
        md("""
## 1. One run with monitors

Two of CPN Tools' monitor kinds from `cpn.monitors` observe the run from outside the model: a
timed *marking size* monitor on the PMAC buffer (time-weighted buffer level) and a
*count transition occurrences* monitor on the servo's `Execute`.  The simulation log feeds the
controller's own measures (`models.controller.monitors.measures`): the cycle time of every
segment at the PMAC, the host's request → acknowledgement round trip, and underruns (a segment
that starts after the previous one has ended: the servo found the buffer empty).
"""),
        code("""
def engine_monitors(net):
    return [MarkingSize("PMAC'Buffer 1", name="buffer level"),
            CountTransitionOccurrences("PMAC'Execute", name="segments executed")]

sim = Simulator(net, seed=1, log=True, monitors=engine_monitors(net))
run = sim.run()
print(run)
m = cm.measures(sim.log)
print(f"segments executed     {sim.monitor('segments executed').count}")
print(f"Cartesian cycle time  {m.cycle_mean_cart / 1000:.2f} ms   ({len(m.cycles_cart)} segments)")
print(f"joint cycle time      {m.cycle_mean_joint / 1000:.2f} ms   ({len(m.cycles_joint)} segments)")
print(f"round trip (mean)     {m.round_trip_mean / 1000:.2f} ms   (includes waiting for a free buffer slot)")
print(f"underruns             {m.underruns}  (starvation {m.starvation_us / 1000:.1f} ms)")
print(f"buffer level          mean {m.buffer_mean:.2f}, max {m.buffer_max} of {TIMED.buffer_size}")
print(f"   (monitor)          time-weighted mean {sim.monitor('buffer level').statistics.average:.2f}")
print(f"makespan              {m.makespan_us / 1e6:.3f} s")
"""),
        code("""
level = sim.monitor("buffer level").statistics
fig = Figure(figsize=(12, 3.6))
ax = fig.add_subplot(1, 3, 1)
ax.step(np.array(level.times) / 1e6, level.values, where="post")
ax.set_title("PMAC buffer level"); ax.set_xlabel("model time (s)"); ax.set_ylabel("segments")
ax = fig.add_subplot(1, 3, 2)
ax.plot(np.array(m.cycles_cart) / 1000, ".", label="Cartesian")
ax.plot(np.array(m.cycles_joint) / 1000, ".", label="joint")
ax.set_title("cycle time per segment"); ax.set_xlabel("segment"); ax.set_ylabel("ms"); ax.legend()
ax = fig.add_subplot(1, 3, 3)
ax.plot(np.array(m.round_trips) / 1000, ".")
ax.set_title("request -> ack round trip"); ax.set_xlabel("segment"); ax.set_ylabel("ms")
for a in fig.axes:
    a.grid(True, alpha=0.3)
fig.tight_layout()
display(fig)
"""),
        md("""
## 2. Replications and confidence intervals

`analysis.performance.replicate` runs independent simulations with seeds spawned from one seed
(fresh monitors each run), and `performance_report` gives the mean of every statistic with
90/95/99 % Student-t confidence intervals — CPN Tools' performance report.

The link and host delays are random, so the round trip and the buffer level vary from run to run
and their intervals have a width.  The segment cycle time does not: while the buffer has
segments the card runs each for its `TM` time, whatever the host does — the buffer absorbs the
jitter.  Only underruns (section 3) make the cycle time depend on the link.
"""),
        code("""
reps = replicate(net, 4, engine_monitors, seed=7)
print(performance_text(performance_report(reps)))
"""),
        code("""
runs = cm.replicate(4, seed=7, net=net)
for label, values in (("Cartesian cycle (ms)", [r.cycle_mean_cart / 1000 for r in runs]),
                      ("round trip (ms)", [r.round_trip_mean / 1000 for r in runs]),
                      ("underruns", [r.underruns for r in runs]),
                      ("makespan (s)", [r.makespan_us / 1e6 for r in runs])):
    print(f"{label:22s} {confidence_interval(values, 0.95)}")
"""),
        md("""
## 3. What if the link is slower?

Stop-and-wait streaming needs a round trip of `2 × latency + 0.44 ms` per segment.  We sweep the
one-way latency and measure underruns and the segment cycle time (two replications per point to
keep the notebook quick).
"""),
        code("""
study = cm.what_if_latency([500, 2000, 4000, 8000, 20000], replications=2)
print(study.table())
"""),
        code("""
import matplotlib.pyplot as plt
fig = cm.plot_what_if(study)
display(fig)
plt.close(fig)
"""),
        md("""
The same study from the command line is `python -m models.controller.experiments cycle`, which
runs `cpn simulate models.controller:timed_net --replications 20` and reads the cycle time, buffer
level, round trip and underruns with their confidence intervals from the simulation report:
"""),
        code("""
from models.controller import experiments
print(experiments.cycle(replications=2).text())
"""),
        md("""
Up to 2 ms the 8-segment buffer hides the link: no underruns, each segment takes exactly its
planned time (the planner's `path.segment_times`: about 34.15 ms for the 8 mm-or-shorter
Cartesian steps, 8 ms in joint space).  Joint-space streaming at 8 ms starves once a round trip exceeds the
period (latency above about 3.8 ms): its cycle time grows with the latency.  Cartesian streaming
at 35 ms holds out until about 17 ms.  A controller design that streams joint-space segments over
PComm32 must therefore either keep the link latency below ~3.5 ms or send several segments per
request.
"""),
    ]


NOTEBOOKS = {
    "01_quick_start.ipynb": quick_start,
    "02_robot_controller.ipynb": robot_controller,
    "03_extending_a_subnet.ipynb": extending_a_subnet,
    "04_trajectory_accuracy.ipynb": trajectory_accuracy,
    "05_cycle_performance.ipynb": cycle_performance,
}


def build(names: list[str] | None = None) -> list[Path]:
    """Write the notebooks (all, or those named) into this directory; return the paths."""
    import nbformat
    import nbformat.v4 as v4

    written = []
    for fname, make in NOTEBOOKS.items():
        if names and fname not in names and fname.split("_")[0] not in names:
            continue
        nb = v4.new_notebook(cells=_cells(make()))
        nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
        nb.metadata["language_info"] = {"name": "python"}
        # stable cell ids so rebuilding gives a clean diff
        for i, cell in enumerate(nb.cells):
            cell["id"] = f"c{i:02d}"
        nbformat.validate(nb)
        path = HERE / fname
        path.write_text(nbformat.writes(nb) + "\n", encoding="utf-8")
        written.append(path)
    return written


if __name__ == "__main__":
    for p in build(sys.argv[1:]):
        print("wrote", p)
