"""The real robot code the controller model runs, with caches.

A :class:`RobotContext` is built once per net from a :class:`~.config.Config`.
Guards and code segments of the modules call its methods; each method is
memoised (``functools.lru_cache`` per context) and keyed by small hashable
values (point indices, rounded joint tuples), so state-space exploration does
not repeat the maths.

Poses on tokens are tuples of joint values rounded to 0.01, in **degrees for
revolute joints and mm for prismatic ones** (SCARA: ``(theta1, theta2, d3,
theta4)``).

>>> from models.controller.config import VERIFY
>>> ctx = RobotContext(VERIFY)
>>> ctx.ik_point(1, VERIFY.home_q)
(4.63, 79.93, 137.0, 84.56)
>>> ctx.ik_point(3, VERIFY.home_q) is None            # out of reach
True
>>> ctx.ik_point(1, VERIFY.home_q, (90.0, 400.0, 50.0, 0.0, 0.0, 0.0))   # a 50 mm tool: d3 50 mm shorter
(4.63, 79.93, 87.0, 84.56)
>>> ctx.check((70.0, 10.0, 100.0, 0.0))
'joint limit: scara joint 1 = 70 deg is outside its range [-50, 50] deg'
>>> ctx.check((40.0, 10.0, 100.0, 0.0), ((-30.0, 30.0), (-88.0, 88.0), (0.0, 210.0), (-360.0, 360.0)))
'joint limit: scara joint 1 = 40 deg is outside its soft limits [-30, 30] deg'
>>> ctx.pmac_line((4.63, 79.93, 137.0, 84.56))
'X4.63Y79.93Z137A84.56'
>>> ctx.parse_line('TM35X4.63Y79.93Z137A84.56'), ctx.move_time_us('TM35X4.63Y79.93Z137A84.56')
((4.63, 79.93, 137.0, 84.56), 35000)
"""

from __future__ import annotations

import functools
import math

import numpy as np

from robot.arms import scara
from robot.kinematics import xyzrpy_to_pose
from robot.transforms import transl
from robot.errors import RobotError
from robot.jointpath import cartesian_to_joint
from robot.lookahead import plan_polyline
from robot.path import arc_path, line_path, polyline_path
from robot.pmac.program import parse_program_line
from robot.trajectory import lspb

from .config import Config

__all__ = ["RobotContext", "Segment", "AXES", "NO_SETTINGS"]

#: PMAC axis letters of the joints, in order.
AXES = ("X", "Y", "Z", "A", "B", "C")

#: One interpolation segment: joint target (rounded) and duration in microseconds.
Segment = tuple[tuple[float, ...], int]

#: Planning settings ``(vmax, amax, tool, fx, fy, fz)`` meaning "the configuration's own"
#: (``()``: the config's ``vmax_deg`` / ``amax_deg``, no tool, no user frame).
NO_SETTINGS: tuple[float, ...] = ()


def _round(q: "np.ndarray | tuple[float, ...]") -> tuple[float, ...]:
    return tuple(round(float(v), 2) + 0.0 for v in q)


class RobotContext:
    """The arm, the taught points and the cached robot computations of one net."""

    def __init__(self, config: Config) -> None:
        self.config = config
        if config.arm == "hp6":
            from robot.arms import hp6

            self.arm = hp6()
        else:
            self.arm = scara()
        self.revolute = np.array([bool(r) for r in self.arm.revolute])
        self.arm_for = functools.lru_cache(maxsize=None)(self._arm_for)
        self.ik_point = functools.lru_cache(maxsize=None)(self._ik_point)
        self.plan = functools.lru_cache(maxsize=None)(self._plan)
        self.check = functools.lru_cache(maxsize=None)(self._check)
        self.check_plan = functools.lru_cache(maxsize=None)(self._check_plan)
        self.pmac_line = functools.lru_cache(maxsize=None)(self._pmac_line)
        self.parse_line = functools.lru_cache(maxsize=None)(self._parse_line)
        self._tm = functools.lru_cache(maxsize=None)(self._tm_uncached)

    def teach_files(self) -> "object":
        """The teach files of this net (:class:`.teach.TeachFiles`: a temporary directory)."""
        if getattr(self, "_teach", None) is None:
            from .teach import TeachFiles

            self._teach = TeachFiles(self)
        return self._teach

    def soft_card(self) -> "object":
        """The co-simulation's software cards (:class:`.cosim.SoftCard`), one per context."""
        if getattr(self, "_soft", None) is None:
            from .cosim import SoftCard

            self._soft = SoftCard(self.config)
        return self._soft

    # -- units ---------------------------------------------------------------
    def to_model(self, q: tuple[float, ...]) -> np.ndarray:
        """Token joint values (deg / mm) to the arm's (rad / mm)."""
        q = np.asarray(q, float)
        return np.where(self.revolute, np.radians(q), q)

    def to_token(self, q: np.ndarray) -> tuple[float, ...]:
        """The arm's joint values to a rounded token tuple (deg / mm)."""
        q = np.asarray(q, float)
        return _round(np.where(self.revolute, np.degrees(q), q))

    def point_pose(self, i: int, frame: tuple[float, ...] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Pose of taught point ``i`` in the user frame offset by ``frame``: its attitude
        (``config.attitudes``; default tool pointing down, RPY ``(pi, 0, 0)``)."""
        x, y, z = self.config.points[i]
        fx, fy, fz = frame
        att = self.config.attitudes
        r, p, yw = att[i] if i < len(att) else (math.pi, 0.0, 0.0)
        return xyzrpy_to_pose([x + fx, y + fy, z + fz, r, p, yw])

    def _arm_for(self, tool: float) -> "object":
        """The arm with a tool of length ``tool`` mm along its tool z axis."""
        return self.arm if not tool else self.arm.replace(tool=transl(0.0, 0.0, float(tool)))

    def limits(self, settings: tuple[float, ...]) -> tuple[float, float, float, float]:
        """``(vmax, amax, tool, ...)`` of planning settings (the config's when empty)."""
        return tuple(settings) if settings else (self.config.vmax_deg, self.config.amax_deg, 0.0,
                                                 0.0, 0.0, 0.0)

    # -- kinematics analysis ------------------------------------------------
    def _ik_point(self, i: int, q_near: tuple[float, ...],
                  settings: tuple[float, ...] = NO_SETTINGS) -> tuple[float, ...] | None:
        """IK of taught point ``i`` nearest ``q_near``; ``None`` if out of reach.

        ``settings`` (planning settings) give the tool length and the user frame.
        """
        if not 0 <= i < len(self.config.points):
            return None
        _, _, tool, fx, fy, fz = self.limits(settings)
        try:
            arm = self.arm_for(tool)
            return self.to_token(arm.ikine(self.point_pose(i, (fx, fy, fz)), q0=self.to_model(q_near)))
        except RobotError:
            return None

    # -- trajectory planning and interpolation --------------------------------
    def _plan(self, kind: str, q_from: tuple[float, ...], arg: tuple[int, ...],
              qlist: tuple[tuple[float, ...], ...],
              settings: tuple[float, ...] = NO_SETTINGS) -> tuple[Segment, ...] | None:
        """The segments of a move, or ``None`` when a node has no IK solution.

        ``settings`` are the host's validated planning settings ``(vmax, amax,
        tool, fx, fy, fz)`` (the goal's last component): the joint-space
        limits, the tool length and the user frame.

        ``line``/``arc``: :func:`robot.path.line_path` / :func:`~robot.path.arc_path`
        at ``step_mm`` and the Cartesian period (nominal speed ``step / period``),
        each node solved by :func:`robot.jointpath.cartesian_to_joint`, each
        segment timed by the planner's ``path.segment_times``;
        ``polyline``: :func:`robot.path.polyline_path` through the points;
        ``joint``/``jog``/``replay``: :func:`robot.trajectory.lspb` legs through
        ``qlist`` at the joint period.  The plan is at 100 %: the operator's
        speed override is applied by the card (``PMAC'Execute``), not here.

        With ``config.lookahead`` a Cartesian move is timed by the velocity
        look-ahead of :func:`robot.lookahead.plan_polyline` over its nodes
        (forward and backward passes: it starts and ends at rest, slows at
        corners to the ``corner_mm`` deviation limit, never exceeds the
        nominal speed or ``cart_amax_mm``), passed to ``cartesian_to_joint(plan=)``;
        with ``config.blend`` a joint-space move through several points is one
        look-ahead plan in joint space (linear segments with parabolic blends:
        it does not stop at the via points), sampled at the joint period.
        """
        c = self.config
        vmax, amax, tool, fx, fy, fz = self.limits(settings)
        frame = (fx, fy, fz)
        arm = self.arm_for(tool)
        period = c.cart_period_us / 1e6
        q0 = self.to_model(q_from)
        try:
            if kind in ("line", "arc", "polyline"):
                T0 = arm.fkine(q0)
                if kind == "line":
                    path = line_path(T0, self.point_pose(arg[0], frame), step=c.step_mm, period=period)
                elif kind == "arc":
                    path = arc_path(T0, self.point_pose(arg[0], frame), self.point_pose(arg[1], frame),
                                    step=c.step_mm, period=period)
                else:
                    path = polyline_path([T0] + [self.point_pose(i, frame) for i in arg], step=c.step_mm,
                                         period=period)
                if c.lookahead:
                    plan = plan_polyline(path.positions, vmax=c.step_mm / period, amax=c.cart_amax_mm,
                                         deviation=c.corner_mm)
                    jp = cartesian_to_joint(arm, path, q0=q0, plan=plan)
                    times = plan.segment_times
                else:
                    jp = cartesian_to_joint(arm, path, q0=q0)
                    times = path.segment_times
                return tuple((self.to_token(q), max(1, int(round(dt * 1e6))))
                             for q, dt in zip(jp.q[1:], times))
            if c.blend and len(qlist) > 1:
                return self._blended(q_from, qlist, vmax, amax)
            segs: list[Segment] = []
            start = q0
            scale = np.where(self.revolute, math.pi / 180.0, 1.0)
            for target in qlist:
                qf = self.to_model(target)
                traj = lspb(start, qf, vmax=vmax * scale, amax=amax * scale,
                            period=c.joint_period_us / 1e6, method="sync")
                qs, ts = np.asarray(traj.q), np.asarray(traj.t)
                if len(qs) < 2:
                    qs, ts = np.array([start, qf]), np.array([0.0, c.joint_period_us / 1e6])
                if c.joint_segments > 0:
                    idx = np.unique(np.linspace(0, len(qs) - 1, c.joint_segments + 1).round().astype(int))
                    qs, ts = qs[idx], ts[idx]
                for q, dt in zip(qs[1:], np.diff(ts)):
                    segs.append((self.to_token(q), max(1, int(round(dt * 1e6)))))
                start = qf
            return tuple(segs)
        except RobotError:
            return None

    def _blended(self, q_from: tuple[float, ...], qlist: tuple[tuple[float, ...], ...], vmax: float,
                 amax: float) -> tuple[Segment, ...]:
        """A joint-space move through ``qlist`` without stops: look-ahead over the joint polyline
        (token units: the resultant speed and acceleration limited to ``vmax`` / ``amax``, the
        minimum over the axes), corners blended within ``config.blend_deg``."""
        c = self.config
        pts = np.array([q_from] + list(qlist), float)
        plan = plan_polyline(pts, vmax=vmax, amax=amax, deviation=c.blend_deg)
        period = c.joint_period_us / 1e6
        t, s, _, _ = plan.sample(period)
        cum = np.concatenate([[0.0], np.cumsum(plan.lengths)])
        q = np.array([np.interp(s, cum, pts[:, j]) for j in range(pts.shape[1])]).T
        idx = np.arange(len(t))
        if c.joint_segments > 0:
            idx = np.unique(np.linspace(0, len(t) - 1, c.joint_segments * len(qlist) + 1).round().astype(int))
        return tuple((_round(q[i]), max(1, int(round((t[i] - t[j]) * 1e6))))
                     for j, i in zip(idx[:-1], idx[1:]))

    # -- safety check ---------------------------------------------------------
    def hardware_limits(self) -> tuple[tuple[float, float], ...]:
        """The arm's joint ranges in token units (deg / mm)."""
        out = []
        for j, (lo, hi) in enumerate(self.arm.qlim):
            if self.revolute[j]:
                lo, hi = math.degrees(lo), math.degrees(hi)
            out.append((round(float(lo), 6) + 0.0, round(float(hi), 6) + 0.0))
        return tuple(out)

    def _check(self, q: tuple[float, ...], limits: tuple[tuple[float, float], ...] | None = None,
               tool: float = 0.0) -> str | None:
        """Why joint pose ``q`` is unsafe (joint limits, soft limits, workspace), or ``None``.

        ``limits`` are the soft limits the operator set (token units), within
        the hardware ranges; ``tool`` the tool length (the table check is on
        the tool tip).
        """
        qm = self.to_model(q)
        if not bool(self.arm.within_limits(qm)):
            try:
                self.arm.check_limits(qm)
            except RobotError as e:
                return f"joint limit: {_degrees_message(e, q, self)}"
            return "joint limit"
        for j, (v, (lo, hi)) in enumerate(zip(q, limits or ())):
            if not lo - 1e-6 <= v <= hi + 1e-6:
                unit = "deg" if self.revolute[j] else "mm"
                return (f"joint limit: {self.arm.name} joint {j + 1} = {v:g} {unit} is outside its soft "
                        f"limits [{lo:g}, {hi:g}] {unit}")
        z = float(self.arm_for(tool).fkine(qm)[2, 3])
        if z < self.config.z_min - 1e-6:
            return f"workspace: z = {z:.1f} mm below the table at {self.config.z_min:.1f} mm"
        return None

    def _check_plan(self, segments: tuple[Segment, ...] | None,
                    limits: tuple[tuple[float, float], ...] | None = None,
                    tool: float = 0.0) -> str | None:
        """The first reason a plan is unsafe, or ``None``; a plan of ``None`` is unreachable."""
        if segments is None:
            return "workspace: a node of the path has no inverse kinematics solution"
        for q, _ in segments:
            why = self.check(q, limits, tool) if (limits or tool) else self.check(q)
            if why:
                return why
        return None

    # -- PMAC motion program text ---------------------------------------------
    def _pmac_line(self, q: tuple[float, ...], dt_us: int | None = None) -> str:
        """A motion-program move line ``[TMt]X..Y..Z..A..`` (one axis word per joint, TM in ms).

        Fixed-point numbers only (axes to 0.01, ``TM`` to 1 us): the card's
        parser rejects exponents, which ``:g`` formatting would emit.

        >>> ctx = RobotContext(Config())
        >>> ctx.pmac_line((0.00001, -0.0, 120.5, 100000.0), 8442)
        'TM8.442X0Y0Z120.5A100000'
        """
        tm = "" if dt_us is None else "TM" + _fixed(dt_us / 1000, 3)
        return tm + "".join(f"{a}{_fixed(v, 2)}" for a, v in zip(AXES, q))

    def goal_plan(self, goal: tuple) -> tuple[Segment, ...] | None:
        """The plan of ``goal = (cid, kind, q_from, arg, qlist, settings)``."""
        return self.plan(*goal[1:])

    def segment_line(self, goal: tuple, k: int) -> str:
        """The PMAC line of segment ``k`` of the plan of ``goal``."""
        q, dt = self.goal_plan(goal)[k]
        return self.pmac_line(q, dt)

    def n_segments(self, goal: tuple) -> int:
        """How many segments the plan of ``goal`` has (0 when it has none)."""
        return len(self.goal_plan(goal) or ())

    def move_time_us(self, line: str) -> int:
        """The ``TM`` move time of a line, microseconds (0 without ``TM``)."""
        return self._tm(line)

    def _tm_uncached(self, line: str) -> int:
        statements, _ = parse_program_line(line, 0)
        for s in statements:
            if s.op == "TM":
                return int(round(float(s.args[0][1]) * 1000))
        return 0

    def _parse_line(self, line: str) -> tuple[float, ...]:
        """The joint values of a move line, parsed by :mod:`robot.pmac.program`."""
        statements, _ = parse_program_line(line, 0)
        words = dict((axis, val) for s in statements if s.op == "MOVE" for axis, val in s.args[0])
        return tuple(float(words[a][1]) for a in AXES[: self.arm.n] if a in words)


def _fixed(v: float, digits: int) -> str:
    """``v`` in fixed point with at most ``digits`` decimals, trailing zeros stripped."""
    text = f"{v:.{digits}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _degrees_message(err: Exception, q: tuple[float, ...], ctx: RobotContext) -> str:
    """Rewrite the arm's radian message into the token units (deg / mm)."""
    qlim = ctx.arm.qlim
    for j, v in enumerate(q):
        lo, hi = qlim[j]
        if ctx.revolute[j]:
            lo, hi = math.degrees(lo), math.degrees(hi)
        if not lo - 1e-6 <= v <= hi + 1e-6:
            unit = "deg" if ctx.revolute[j] else "mm"
            return f"{ctx.arm.name} joint {j + 1} = {v:g} {unit} is outside its range [{lo:g}, {hi:g}] {unit}"
    return str(err)
