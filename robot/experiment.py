"""The paper's experiment: A -> B -> C on the Motoman HP6, by lines and by the arc.

The tool centre moves from A through B to C (robot.md, mm)::

    A = (788.59, 0.152, 788.25)   B = (853.25, 105.25, 860.25)   C = (766.58, 188.58, 788.58)

either along the straight lines A-B, B-C (35 ms period) or along the arc
through the three points (40 ms period, as in the paper's arc figure), with
Cartesian steps of at most 8 mm.  Every node is solved by inverse
kinematics, nearest the previous solution, starting from the mastering pose
``q0 = (0, -90, 0, 0, -90, 0)`` deg.

Attitudes
    The paper gives RPY attitudes without listing them.  We use the attitude
    of the mastering pose -- tool pointing straight down, ``R = Rx(pi)``,
    RPY = (pi, 0, 0) -- turned about the vertical by a yaw of 0, 0.15 and
    0.30 rad at A, B and C::

        A: (pi, 0, 0)   B: (pi, 0, 0.15)   C: (pi, 0, 0.30)

    All three poses and every node between them are reachable by the
    :func:`robot.arms.hp6` model within its joint ranges, in the mastering
    configuration (R about 0, B about -105 ... -117 deg); the varying yaw
    exercises the attitude interpolation.  Pass ``attitudes=`` for others.

Errors (per node, mm)
    * line: the node position after IK then FK, its distance to the ideal
      polyline A-B-C;
    * arc: ``| |p - p0| - r |`` (radial) and the distance from the plane of
      the circle (off-plane).
    The same measures are also given for the 8 ms servo samples between the
    nodes (joint-space PVT interpolation, then FK), where the path leaves the
    ideal line or circle by a small chord error.

Joint limits
    Speed limits are the HP6 catalogue values (deg/s) S 150, L 160, U 170,
    R 340, B 340, T 500.  Accelerations are the paper's measured S 450.25,
    L 287.69, U 396.58, R 388.36, reported as "r/s²"; we read them as
    deg/s² (as rad/s² they would be some 50 g at the flange) and use R's
    value for B and T, which the paper does not give.

Run ``python -m robot.experiment [OUTDIR]`` to print the summary and, with an
output directory, save the figures as PNG.

Examples
--------
>>> res = run_experiment()
>>> res.line.path.n_segments, res.arc.path.n_segments
(36, 41)
>>> res.line.max_error < 1e-6 and res.arc.max_error < 1e-6
True
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robot.jointpath import JointPath, LimitReport, cartesian_to_joint, check_joint_limits
from robot.lookahead import plan_polyline
from robot.path import CARTESIAN_PERIOD, MAX_STEP, CartesianPath, arc_path, distance_to_segment, polyline_path
from robot.trajectory import JOINT_PERIOD, JointTrajectory
from robot.transforms import rpy2tr, transl

__all__ = [
    "HP6_POINTS",
    "HP6_ATTITUDES",
    "HP6_MASTER_Q",
    "HP6_VMAX_DEG",
    "HP6_AMAX_DEG",
    "ARC_PERIOD",
    "MoveResult",
    "ExperimentResult",
    "experiment_poses",
    "run_experiment",
    "plot_paths",
    "plot_errors",
    "plot_joints",
]

#: The paper's path points, mm.
HP6_POINTS: Mapping[str, tuple[float, float, float]] = {
    "A": (788.59, 0.152, 788.25),
    "B": (853.25, 105.25, 860.25),
    "C": (766.58, 188.58, 788.58),
}
#: Our attitudes (roll, pitch, yaw) in rad: tool down, yawing 0 -> 0.3 rad.
HP6_ATTITUDES: Mapping[str, tuple[float, float, float]] = {
    "A": (np.pi, 0.0, 0.0),
    "B": (np.pi, 0.0, 0.15),
    "C": (np.pi, 0.0, 0.30),
}
#: Mastering pose of the HP6, rad.
HP6_MASTER_Q = np.radians([0.0, -90.0, 0.0, 0.0, -90.0, 0.0])
#: Joint speed limits (catalogue), deg/s, axes S L U R B T.
HP6_VMAX_DEG = (150.0, 160.0, 170.0, 340.0, 340.0, 500.0)
#: Joint acceleration limits (paper, S L U R; B, T assumed = R), deg/s².
HP6_AMAX_DEG = (450.25, 287.69, 396.58, 388.36, 388.36, 388.36)
#: Cartesian period of the paper's arc figure, s.
ARC_PERIOD = 0.040


@dataclass(frozen=True)
class MoveResult:
    """One planned move of the experiment (the lines or the arc).

    Attributes
    ----------
    path : CartesianPath
        The ideal interpolation nodes.
    joints : JointPath
        IK solution of every node and the target joint speeds.
    trajectory : JointTrajectory
        The 8 ms joint servo trajectory (PVT through the nodes).
    node_positions : ndarray, shape (N+1, 3)
        FK of the joint solutions.
    errors : ndarray, shape (N+1,)
        Position error of every node: distance to the ideal polyline (line)
        or ``sqrt(radial**2 + off_plane**2)`` (arc), mm.
    radial_errors, plane_errors : ndarray or None
        The arc's two error components per node, mm (None for the line).
    servo_errors : ndarray, shape (m,)
        The same error measure for the FK of every 8 ms servo sample.
    limits : LimitReport
        Joint check of the *executed* 8 ms servo stream: the speeds and
        accelerations the servo samples really command, and the joint ranges
        (:func:`robot.jointpath.check_joint_limits` of ``trajectory``).  A
        linear stream changes speed in one period at every node, so its
        accelerations are far above what the node sequence suggests.
    node_limits : LimitReport
        The check of the node sequence only: target speeds per segment,
        speed changes between segments (over the mean segment time),
        starting from and stopping to rest, and the joint ranges.
    """

    path: CartesianPath
    joints: JointPath
    trajectory: JointTrajectory
    node_positions: NDArray[np.float64]
    errors: NDArray[np.float64]
    radial_errors: NDArray[np.float64] | None
    plane_errors: NDArray[np.float64] | None
    servo_errors: NDArray[np.float64]
    limits: LimitReport
    node_limits: LimitReport

    @property
    def mean_error(self) -> float:
        """Mean node error, mm."""
        return float(np.mean(self.errors))

    @property
    def max_error(self) -> float:
        """Largest node error, mm."""
        return float(np.max(self.errors))

    def summary(self) -> dict[str, float]:
        """Node count, duration, node and servo errors (mm) and limit ratios."""
        return {
            "nodes": float(len(self.path)),
            "segments": float(self.path.n_segments),
            "length_mm": self.path.length,
            "duration_s": float(self.joints.times[-1]),
            "mean_error_mm": self.mean_error,
            "max_error_mm": self.max_error,
            "servo_mean_error_mm": float(np.mean(self.servo_errors)),
            "servo_max_error_mm": float(np.max(self.servo_errors)),
            "max_speed_ratio": float(np.max(self.limits.speed_ratio)),
            "max_accel_ratio": float(np.max(self.limits.acceleration_ratio)),
            "node_max_accel_ratio": float(np.max(self.node_limits.acceleration_ratio)),
        }


@dataclass(frozen=True)
class ExperimentResult:
    """Both moves of the experiment and the settings used."""

    line: MoveResult
    arc: MoveResult
    poses: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    q0: NDArray[np.float64]

    def summary(self) -> dict[str, dict[str, float]]:
        """``{"line": {...}, "arc": {...}}`` of :meth:`MoveResult.summary`."""
        return {"line": self.line.summary(), "arc": self.arc.summary()}


def experiment_poses(
    points: Mapping[str, Sequence[float]] = HP6_POINTS,
    attitudes: Mapping[str, Sequence[float]] = HP6_ATTITUDES,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The poses A, B, C as 4x4 transforms ``transl(p) @ rpy2tr(rpy)``.

    Examples
    --------
    >>> A, B, C = experiment_poses()
    >>> A[:3, 3].tolist(), float(A[2, 2])
    ([788.59, 0.152, 788.25], -1.0)
    """
    return tuple(transl(*points[k]) @ rpy2tr(*attitudes[k]) for k in "ABC")  # type: ignore[return-value]


def _polyline_distance(p: NDArray[np.float64], vias: NDArray[np.float64]) -> NDArray[np.float64]:
    d = np.stack([distance_to_segment(p, a, b) for a, b in zip(vias[:-1], vias[1:])])
    return d.min(axis=0)


def _solve(
    arm: Any,
    path: CartesianPath,
    q0: NDArray[np.float64],
    joint_period: float,
    accel: float | None,
    deviation: float,
    servo: Literal["linear", "pvt"],
    vmax: NDArray[np.float64],
    amax: NDArray[np.float64],
) -> tuple[JointPath, JointTrajectory, LimitReport, LimitReport]:
    plan = None
    if accel is not None:
        plan = plan_polyline(path.positions, path.speed, accel, deviation=deviation)
    joints = cartesian_to_joint(arm, path, q0=q0, plan=plan, max_joint_step=0.5)
    traj = joints.sample(joint_period, mode=servo)
    executed = check_joint_limits(traj, vmax, amax, qlim=arm.qlim)
    nodes = check_joint_limits(joints, vmax, amax, qlim=arm.qlim, from_rest=True)
    return joints, traj, executed, nodes


def run_experiment(
    arm: Any = None,
    *,
    points: Mapping[str, Sequence[float]] = HP6_POINTS,
    attitudes: Mapping[str, Sequence[float]] = HP6_ATTITUDES,
    q0: ArrayLike | None = None,
    step: float = MAX_STEP,
    line_period: float = CARTESIAN_PERIOD,
    arc_period: float = ARC_PERIOD,
    speed: float | None = None,
    orientation: Literal["rpy", "slerp"] = "rpy",
    joint_period: float = JOINT_PERIOD,
    accel: float | None = None,
    deviation: float = 0.05,
    servo: Literal["linear", "pvt"] = "linear",
    vmax: ArrayLike | None = None,
    amax: ArrayLike | None = None,
) -> ExperimentResult:
    """Plan A -> B -> C by lines and by the arc, solve by IK and measure the errors.

    Parameters
    ----------
    arm : SerialArm, optional
        The arm (default :func:`robot.arms.hp6`).
    points, attitudes : mapping "A", "B", "C" -> 3 floats
        Positions (mm) and RPY attitudes (rad).
    q0 : array_like, optional
        IK seed for the first node (default the HP6 mastering pose).
    step, line_period, arc_period, speed, orientation
        Cartesian interpolation settings (8 mm, 35 ms, 40 ms, the highest
        speed ``step / period``, RPY increments).
    joint_period : float
        Joint servo period (8 ms).
    accel : float, optional
        Cartesian acceleration (mm/s²); when given, node times come from the
        look-ahead (ramping from and to rest) instead of the paper's
        constant speed ``t = d_r / v``.
    deviation : float
        Corner deviation (mm) of the look-ahead's corner speed limit, used
        with ``accel``.
    servo : {"linear", "pvt"}
        How the 8 ms servo samples run between the nodes: at the constant
        target speed of each segment (the paper's "joint step / t"), or by
        PVT cubics (see :meth:`robot.jointpath.JointPath.sample`).
    vmax, amax : array_like, optional
        Joint limits in rad/s and rad/s² (default the HP6 values above).

    Returns
    -------
    ExperimentResult
    """
    if arm is None:
        from robot.arms import hp6

        arm = hp6()
    seed = HP6_MASTER_Q if q0 is None else np.asarray(q0, dtype=float)
    v = np.radians(HP6_VMAX_DEG) if vmax is None else np.asarray(vmax, dtype=float)
    a = np.radians(HP6_AMAX_DEG) if amax is None else np.asarray(amax, dtype=float)
    A, B, C = experiment_poses(points, attitudes)
    vias = np.array([A[:3, 3], B[:3, 3], C[:3, 3]])

    line = polyline_path([A, B, C], step=step, period=line_period, speed=speed, orientation=orientation)
    lj, ltr, llim, lnodes = _solve(arm, line, seed, joint_period, accel, deviation, servo, v, a)
    lpos = np.asarray(arm.fkine(lj.q))[:, :3, 3]
    lservo = np.asarray(arm.fkine(ltr.q))[:, :3, 3]
    line_res = MoveResult(
        line, lj, ltr, lpos, _polyline_distance(lpos, vias), None, None,
        _polyline_distance(lservo, vias), llim, lnodes,
    )

    arc_speed = None if speed is None else min(speed, step / arc_period)
    arc = arc_path(A, B, C, step=step, period=arc_period, speed=arc_speed, orientation=orientation)
    aj, atr, alim, anodes = _solve(arm, arc, seed, joint_period, accel, deviation, servo, v, a)
    apos = np.asarray(arm.fkine(aj.q))[:, :3, 3]
    aservo = np.asarray(arm.fkine(atr.q))[:, :3, 3]
    circle = arc.circle
    assert circle is not None
    radial, plane = circle.radial_error(apos), circle.plane_distance(apos)
    servo = np.hypot(circle.radial_error(aservo), circle.plane_distance(aservo))
    arc_res = MoveResult(arc, aj, atr, apos, np.hypot(radial, plane), radial, plane, servo, alim, anodes)
    return ExperimentResult(line_res, arc_res, (A, B, C), np.array(seed))


# ---------------------------------------------------------------- figures
def plot_paths(result: ExperimentResult):
    """3-D view of the ideal paths and the IK-solved nodes (cf. the paper's figures).

    Returns a :class:`matplotlib.figure.Figure` (no window, no pyplot).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 5))
    vias = np.array([T[:3, 3] for T in result.poses])
    for k, (name, move) in enumerate((("straight lines", result.line), ("arc", result.arc))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        if move.path.circle is None:
            ideal = vias
        else:
            ideal = arc_path(*result.poses, step=0.5).positions
        ax.plot(ideal[:, 0], ideal[:, 1], ideal[:, 2], "-", color="0.6", label="ideal path")
        p = move.node_positions
        ax.plot(p[:, 0], p[:, 1], p[:, 2], ".", color="C0", ms=4, label=f"IK nodes ({len(p)})")
        ax.scatter(vias[:, 0], vias[:, 1], vias[:, 2], color="C3", s=30)
        for label, q in zip("ABC", vias):
            ax.text(q[0], q[1], q[2], f" {label}")
        ax.set_title(f"A -> B -> C, {name}")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_zlabel("z (mm)")
        ax.legend(loc="upper left", fontsize="small")
    fig.tight_layout()
    return fig


def plot_errors(result: ExperimentResult):
    """Position error of every interpolation node, line (left) and arc (right).

    The paper's figures 6 and 7: error (mm) against node number.  Returns a
    Figure.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4))
    ax = fig.add_subplot(1, 2, 1)
    ax.plot(result.line.errors, ".-", label="distance to line")
    ax.set_title(
        f"line: mean {result.line.mean_error:.2e} mm, max {result.line.max_error:.2e} mm"
    )
    ax.set_xlabel("node")
    ax.set_ylabel("position error (mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax = fig.add_subplot(1, 2, 2)
    ax.plot(result.arc.radial_errors, ".-", label="| |p - p0| - r |")
    ax.plot(result.arc.plane_errors, ".-", label="off-plane")
    ax.set_title(f"arc: mean {result.arc.mean_error:.2e} mm, max {result.arc.max_error:.2e} mm")
    ax.set_xlabel("node")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return fig


def plot_joints(result: ExperimentResult, which: Literal["line", "arc"] = "line"):
    """Joint angles (deg) and speeds (deg/s) of the 8 ms servo trajectory; a Figure."""
    from matplotlib.figure import Figure

    move = {"line": result.line, "arc": result.arc}[which]
    tr = move.trajectory
    fig = Figure(figsize=(10, 6))
    names = ("S", "L", "U", "R", "B", "T")
    for row, (data, unit) in enumerate(((tr.q, "deg"), (tr.qd, "deg/s"))):
        ax = fig.add_subplot(2, 1, row + 1)
        for j in range(tr.n):
            ax.plot(tr.t, np.degrees(data[:, j]), label=names[j] if j < len(names) else f"q{j + 1}")
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small", ncol=6)
    ax.set_xlabel("time (s)")
    fig.suptitle(f"joint trajectory, {which} (8 ms servo samples)")
    fig.tight_layout()
    return fig


def main(argv: Sequence[str] | None = None) -> int:
    """Print the summary; with an output directory, save the figures there."""
    args = list(sys.argv[1:] if argv is None else argv)
    res = run_experiment()
    for name, stats in res.summary().items():
        print(name)
        for key, value in stats.items():
            print(f"  {key:22s} {value:.6g}")
    if args:
        from pathlib import Path

        out = Path(args[0])
        out.mkdir(parents=True, exist_ok=True)
        figures = {
            "paths.png": plot_paths(res),
            "errors.png": plot_errors(res),
            "joints_line.png": plot_joints(res, "line"),
            "joints_arc.png": plot_joints(res, "arc"),
        }
        for fname, fig in figures.items():
            fig.savefig(out / fname, dpi=100)
            print(f"wrote {out / fname}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
