"""The paper's experiments, reproduced: ``python -m models.controller.experiments NAME [OUTDIR]``.

========================  ====================================================================
name                      what it runs
========================  ====================================================================
``accelerations``         single-axis jogs on the software PMAC card (:mod:`robot.pmac`), the
                          set acceleration (Ixx19) stepped from small to large, for the S, L,
                          U and R axes; the table of set against actual acceleration
``line_arc``              the straight lines A -> B -> C and the arc through A, B, C on the
                          HP6 with interpolation points every 40 ms: node errors (IK then
                          FK), the planned 8 ms servo stream's errors, and the *executed*
                          servo errors (the nodes run as a PMAC motion program on the software
                          card, the FK of the actual motor positions every servo cycle)
``cycle``                 ``cpn simulate models.controller:timed_net --replications 20``: the
                          cycle time, buffer level, round trip and underruns with their
                          confidence intervals, in the simulation report (``OUTDIR/cycle.json``);
                          then the same on a marginal link (3 ms one-way, ``--param
                          latency_us=3000``: ``OUTDIR/cycle_3ms.json``), where the
                          buffer starves now and then, so the joint cycle time and the
                          underruns vary from run to run too
``calibration``           the distance-error calibration of the SCARA (:mod:`robot.calibration`):
                          identified parameter errors, positioning error before and after
========================  ====================================================================

Each experiment is a function returning a result with a ``text()`` summary;
with ``OUTDIR`` the figures (PNG) and reports are written there.  Notebook
05 (``notebooks/05_cycle_performance.ipynb``) runs ``cycle``.

The acceleration experiment, and how our servo model compares
---------------------------------------------------------------
The paper measured the maximum single-axis accelerations 450.25, 287.69,
396.58 and 388.36 "r/s^2" (read as deg/s^2, as in :mod:`robot.experiment`)
for S, L, U and R.  Our card has no motors of its own: each axis is a
:class:`robot.pmac.servo.Plant`, an amplifier and inertia whose acceleration
at full DAC output is ``max_accel``.  We set ``max_accel`` of each axis to
the paper's measured value (:data:`PAPER_MAX_ACCEL`) and retune the gains in
proportion (:func:`axis_card`), so the maxima are *inputs*, not predictions;
what the experiment shows is the servo loop's behaviour below and at that
limit: the actual acceleration follows the set Ixx19 closely while the
amplifier has headroom, then saturates a little *below* the plant's maximum
(the viscous term of the plant and the PID's damping take part of the
output), with a following error that grows with the set value.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

__all__ = ["accelerations", "line_arc", "cycle", "calibration", "EXPERIMENTS", "main", "PAPER_MAX_ACCEL",
           "MARGINAL_LATENCY_US", "axis_card"]

#: The paper's measured single-axis maximum accelerations, deg/s^2 (S, L, U, R).
PAPER_MAX_ACCEL = {"S": 450.25, "L": 287.69, "U": 396.58, "R": 388.36}
COUNTS = 1000.0        # counts per degree


# -- accelerations -----------------------------------------------------------------------------

def axis_card(max_accel_deg: float, time_constant: float = 2.0) -> Any:
    """A one-motor software card whose plant saturates at ``max_accel_deg`` deg/s^2.

    The default gains of ``robot.pmac`` are tuned for the default plant
    (1e7 counts/s^2 at full output); the loop keeps its dynamics when Kp, Kd,
    Kvff and Kaff scale with ``1e7 / max_accel``.
    """
    from robot.pmac import PComm32
    from robot.pmac.card import Card
    from robot.pmac.servo import Plant
    from robot.pmac.variables import MOTOR_ITEMS

    m = max_accel_deg * COUNTS
    card = Card(motors=1, coord_systems=1, plants=[Plant(max_accel=m, time_constant=time_constant)])
    pmac = PComm32(card=card, latency=0.0)
    k = 1.0e7 / m
    # gains scaled; a generous fatal following error (no trip: the experiment measures)
    pmac.command(" ".join(f"I1{item}={MOTOR_ITEMS[item][0] * k:.4f}" for item in (30, 31, 32, 35)))
    pmac.command("I111=0 I120=0 I121=0")
    return pmac


def _peak_accel(pmac: Any, a_set: float, distance: float = 90.0, speed: float = 200.0) -> tuple[float, float]:
    """Jog ``distance`` deg at ``speed`` deg/s with Ixx19 for ``a_set`` deg/s^2: (actual, commanded) peaks."""
    pmac.command(f"I119={a_set * COUNTS / 1e6:.9f} I122={speed * COUNTS / 1000:.4f}")
    pmac.card.clear_trace()
    pmac.command(f"#1J={distance * COUNTS:.0f}")
    ramp = speed / a_set
    pmac.advance(min(ramp + 0.3, 3.0))
    tr = pmac.trace(1)
    dt = pmac.card.servo_period
    w = max(2, int(round(0.020 / dt)))        # accelerations averaged over 20 ms (encoder quantisation)

    def peak(x: np.ndarray) -> float:
        if x.size <= 2 * w:
            return 0.0
        acc = (x[2 * w:] - 2 * x[w:-w] + x[: -2 * w]) / (w * dt) ** 2 / COUNTS
        return float(np.max(acc))

    return peak(tr.actual), peak(tr.commanded)


@dataclass
class AccelerationResult:
    """Set against actual peak acceleration per axis, deg/s^2."""

    set_values: tuple[float, ...]
    actual: dict[str, tuple[float, ...]]
    commanded: dict[str, tuple[float, ...]]

    def maxima(self) -> dict[str, float]:
        """The largest actual acceleration reached on each axis."""
        return {ax: max(v) for ax, v in self.actual.items()}

    def text(self) -> str:
        rows = ["set (deg/s^2)  " + "  ".join(f"{ax:>14s}" for ax in self.actual)]
        for i, a in enumerate(self.set_values):
            rows.append(f"{a:13.1f}  " + "  ".join(f"{self.actual[ax][i]:14.1f}" for ax in self.actual))
        mx = self.maxima()
        rows.append("max reached    " + "  ".join(f"{mx[ax]:14.1f}" for ax in self.actual))
        rows.append("paper's max    " + "  ".join(f"{PAPER_MAX_ACCEL[ax]:14.2f}" for ax in self.actual))
        rows.append("(each axis: a robot.pmac Plant saturating at the paper's value, gains retuned; the "
                    "actual\n acceleration follows the set Ixx19 until the amplifier saturates, then "
                    "levels off just below\n the plant's maximum: the maxima are inputs of our model, "
                    "the shape is what the servo adds)")
        return "\n".join(rows)

    def figure(self) -> Any:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(7, 4.5))
        ax = fig.subplots()
        for name, vals in self.actual.items():
            ax.plot(self.set_values, vals, marker="o", label=f"{name} (paper max {PAPER_MAX_ACCEL[name]})")
        ax.plot(self.set_values, self.set_values, "k--", lw=0.8, label="actual = set")
        ax.set_xlabel("set acceleration Ixx19 (deg/s²)")
        ax.set_ylabel("actual peak acceleration (deg/s²)")
        ax.set_title("Single-axis acceleration on the software PMAC")
        ax.legend(fontsize=8)
        fig.tight_layout()
        return fig


def accelerations(set_values: Sequence[float] = (50, 100, 150, 200, 250, 300, 350, 400, 450, 500, 550, 600),
                  axes: Sequence[str] = ("S", "L", "U", "R")) -> AccelerationResult:
    """Single-axis jogs with the set acceleration stepped from small to large."""
    actual: dict[str, tuple[float, ...]] = {}
    commanded: dict[str, tuple[float, ...]] = {}
    for name in axes:
        a_out, c_out = [], []
        for a in set_values:
            pmac = axis_card(PAPER_MAX_ACCEL[name])
            act, cmd = _peak_accel(pmac, float(a))
            a_out.append(act)
            c_out.append(cmd)
        actual[name], commanded[name] = tuple(a_out), tuple(c_out)
    return AccelerationResult(tuple(float(a) for a in set_values), actual, commanded)


# -- line_arc ---------------------------------------------------------------------------------

@dataclass
class LineArcResult:
    """Node, planned-servo and executed-servo errors of the lines and the arc, mm."""

    node: dict[str, np.ndarray]
    planned: dict[str, np.ndarray]
    executed: dict[str, np.ndarray]
    times: dict[str, np.ndarray] = field(default_factory=dict)

    def text(self) -> str:
        rows = ["move   nodes  node error mean/max (mm)   planned 8 ms servo mean/max   executed on the card "
                "mean/max"]
        for k in ("line", "arc"):
            n, p, e = self.node[k], self.planned[k], self.executed[k]
            rows.append(f"{k:5s} {len(n):6d}  {n.mean():11.2e} / {n.max():8.2e}   {p.mean():11.4f} / "
                        f"{p.max():8.4f}     {e.mean():11.4f} / {e.max():8.4f}")
        rows.append("(node: IK then FK against the ideal path; planned: robot.experiment's 8 ms joint stream; "
                    "executed: the\n nodes as TM40 moves of a PMAC program on the software card, FK of the "
                    "actual motor positions every servo cycle)")
        return "\n".join(rows)

    def figure(self) -> Any:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(11, 4))
        axes = fig.subplots(1, 2)
        for ax, k, title in zip(axes, ("line", "arc"), ("fig. 6: straight lines A-B-C", "fig. 7: arc through A, B, C")):
            t = self.times.get(k)
            ax.plot(np.arange(len(self.node[k])), self.node[k], "o", ms=3, label="nodes (IK + FK)")
            if t is not None:
                ax2 = ax.twiny()
                ax2.plot(t, self.executed[k], lw=0.8, color="C3", label="executed (card)")
                ax2.set_xlabel("time (s)")
                ax2.legend(loc="upper right", fontsize=8)
            ax.set_xlabel("node")
            ax.set_ylabel("position error (mm)")
            ax.set_title(title)
            ax.legend(loc="upper left", fontsize=8)
        fig.tight_layout()
        return fig


def _execute_on_card(q_nodes: np.ndarray, seg_time: float, arm: Any) -> tuple[np.ndarray, np.ndarray]:
    """Run joint nodes (rad) as ``TM`` moves of a PMAC program on a software card; (t, FK positions)."""
    from robot.pmac import PComm32
    from robot.pmac.card import Card

    deg = np.degrees(q_nodes)
    n = deg.shape[1]
    card = Card(motors=n, coord_systems=1)
    pmac = PComm32(card=card, latency=0.0)
    axes = "XYZABC"
    q0 = deg[0]
    defs = "".join(f"#{m + 1}->{COUNTS:.0f}{axes[m]}{-round(q0[m] * COUNTS):+d}" for m in range(n))
    pmac.command("&1" + defs)
    pmac.command(" ".join(f"I{m}16=100000 I{m}17=100 I{m}11=0" for m in range(1, n + 1)))
    pmac.command("I5187=10 I5188=0")                    # TA 10 ms, no S-curve
    lines = ["OPEN PROG 1", "CLEAR", "LINEAR", "ABS"]
    for q in deg[1:]:
        lines.append(f"TM{seg_time * 1000:.3f}" + "".join(f"{axes[m]}{q[m]:.5f}" for m in range(n)))
    lines.append("CLOSE")
    pmac.download("\n".join(lines))
    card.clear_trace()
    pmac.command("&1B1R")
    pmac.advance(seg_time * (len(deg) - 1) + 0.3)
    t = None
    qs = []
    for m in range(1, n + 1):
        tr = pmac.trace(m)
        t = tr.time
        qs.append(tr.actual / COUNTS + q0[m - 1])
    q_act = np.radians(np.array(qs).T)
    return t - t[0], np.asarray(arm.fkine(q_act))[..., :3, 3]


def line_arc(period: float = 0.040) -> LineArcResult:
    """The paper's lines and arc on the HP6, interpolation points every ``period`` s."""
    from robot.experiment import run_experiment
    from robot.path import circle_through, distance_to_segment

    res = run_experiment(line_period=period, arc_period=period)
    A, B, C = (res.poses[i][:3, 3] for i in range(3))
    circle = circle_through(A, B, C)
    node, planned, executed, times = {}, {}, {}, {}
    from robot.arms import hp6

    arm = hp6()
    for k, mv in (("line", res.line), ("arc", res.arc)):
        node[k] = np.asarray(mv.errors)
        planned[k] = np.asarray(mv.servo_errors)
        t, p = _execute_on_card(np.asarray(mv.joints.q), period, arm)
        if k == "line":
            e = np.minimum(distance_to_segment(p, A, B), distance_to_segment(p, B, C))
        else:
            e = np.hypot(circle.radial_error(p), circle.plane_distance(p))
        executed[k], times[k] = e, t
    return LineArcResult(node, planned, executed, times)


# -- cycle ------------------------------------------------------------------------------------

#: A one-way link latency at which joint-space streaming at 8 ms starves now and then (us).
MARGINAL_LATENCY_US = 3000


@dataclass
class CycleResult:
    """The measures of ``cpn simulate ... --replications N`` read from its JSON report."""

    command: list[str]
    measures: dict[str, tuple[float, float]]     # name -> (mean, 95 % half width)
    report_path: str | None

    def text(self) -> str:
        rows = ["$ " + " ".join(self.command[2:] if self.command[:2] == [sys.executable, "-m"] else self.command)]
        for name, (mean, hw) in self.measures.items():
            rows.append(f"{name:34s} {mean:12.2f} +- {hw:.2f} (95 %)")
        if self.report_path:
            rows.append(f"simulation report: {self.report_path}")
        return "\n".join(rows)


def cycle(replications: int = 20, seed: int = 1, latency_us: int | None = None,
          outdir: str | None = None) -> CycleResult:
    """Run ``cpn simulate models.controller:timed_net --replications N`` and read its report."""
    import json
    import tempfile

    out = outdir or tempfile.mkdtemp(prefix="controller-cycle-")
    stem = "cycle" if latency_us is None else f"cycle_{int(latency_us) / 1000:g}ms"
    path_json = os.path.join(out, stem + ".json")
    args = ["models.controller:timed_net", "--replications", str(replications), "--seed", str(seed),
            "--no-progress"]
    if latency_us is not None:
        args += ["--param", f"latency_us={int(latency_us)}"]
    cmd = [sys.executable, "-m", "analysis.cli", "simulate"] + args
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    subprocess.run(cmd + ["--report", path_json], check=True, env=env, capture_output=True, text=True)
    with open(path_json) as f:
        data = json.load(f)
    want = {"Cartesian cycle (us)": "average", "joint cycle (us)": "average", "round trip (us)": "average",
            "underrun": "sum", "buffer level": "average"}
    measures = {}
    for mon in data["monitors"]:
        if mon["name"] in want:
            stat = want[mon["name"]]
            lo_hi = mon.get("intervals", {}).get(stat, {}).get("95")
            hw = (lo_hi[1] - lo_hi[0]) / 2 if lo_hi and None not in lo_hi else float("nan")
            label = f"{mon['name']} [{stat}]"
            measures[label] = (float(mon["statistics"][stat]), float(hw))
    return CycleResult(["cpn", "simulate"] + args, measures, path_json)


# -- calibration ------------------------------------------------------------------------------

@dataclass
class CalibrationResultSummary:
    """Identified parameter errors and the positioning error before and after (mm)."""

    true_errors: dict[str, float]
    identified: dict[str, float]
    before: np.ndarray
    after: np.ndarray
    after_rigid: np.ndarray
    pairs: int
    noise_std: float

    def text(self) -> str:
        rows = [f"SCARA, {self.pairs} measured point pairs, distance noise {self.noise_std} mm",
                "parameter      true error     identified"]
        for k in sorted(set(self.true_errors) | set(self.identified)):
            t, i = self.true_errors.get(k, 0.0), self.identified.get(k, float("nan"))
            rows.append(f"{k:12s} {t:12.5f}   {i:12.5f}")
        rows.append(f"positioning error before: mean {self.before.mean():.3f} mm, max {self.before.max():.3f} mm")
        rows.append(f"after (absolute):         mean {self.after.mean():.3f} mm, max {self.after.max():.3f} mm")
        rows.append(f"after (best rigid fit):   mean {self.after_rigid.mean():.3f} mm, max "
                    f"{self.after_rigid.max():.3f} mm  (distances cannot see the base)")
        return "\n".join(rows)


def calibration(pairs: int = 80, noise_std: float = 0.01, seed: int = 0) -> CalibrationResultSummary:
    """The paper's distance-error calibration on the SCARA (:mod:`robot.calibration`)."""
    import warnings

    from robot.arms import scara
    from robot.calibration import (identify, perturb, positioning_error, random_pairs, simulate_measurements,
                                   structurally_identifiable)

    nominal = scara()
    rng = np.random.default_rng(seed)
    names = structurally_identifiable(nominal)
    true_err = {}
    for name in names:
        angle = name.startswith(("alpha", "offset", "beta")) and not (name.startswith("offset") and
                                                                      not nominal.links[int(name[-1]) - 1].revolute)
        scale = math.radians(0.2) if angle else 0.5
        true_err[name] = float(rng.normal(0.0, scale))
    true = perturb(nominal, true_err)
    q_pairs = random_pairs(nominal, pairs, rng)
    dist = simulate_measurements(true, q_pairs, noise_std=noise_std, rng=rng)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = identify(nominal, q_pairs, dist)
    calibrated = perturb(nominal, dict(result.errors))
    test_q = random_pairs(nominal, 100, rng).reshape(-1, nominal.n)
    before = positioning_error(nominal, true, test_q)
    after = positioning_error(calibrated, true, test_q)
    after_rigid = positioning_error(calibrated, true, test_q, align=True)
    return CalibrationResultSummary(true_err, dict(result.errors), np.asarray(before), np.asarray(after),
                                    np.asarray(after_rigid), pairs, noise_std)


#: The experiments by name.
EXPERIMENTS = {"accelerations": accelerations, "line_arc": line_arc, "cycle": cycle, "calibration": calibration}


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m models.controller.experiments NAME [OUTDIR]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] not in EXPERIMENTS:
        print(f"usage: python -m models.controller.experiments {{{','.join(EXPERIMENTS)}}} [OUTDIR]",
              file=sys.stderr)
        return 2
    name, outdir = args[0], (args[1] if len(args) > 1 else None)
    if outdir:
        os.makedirs(outdir, exist_ok=True)
    if name == "cycle":
        result = cycle(outdir=outdir)
        print(result.text())
        print(f"\nthe same on a marginal link ({MARGINAL_LATENCY_US / 1000:g} ms one-way): the buffer starves "
              "now and then")
        print(cycle(latency_us=MARGINAL_LATENCY_US, outdir=outdir).text())
        return 0
    result = EXPERIMENTS[name]()
    print(result.text())
    if outdir and hasattr(result, "figure"):
        path = os.path.join(outdir, f"{name}.png")
        result.figure().savefig(path, dpi=120)
        print(f"figure: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
