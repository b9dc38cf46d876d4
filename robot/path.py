"""Cartesian path geometry: straight lines, polylines and the spatial arc.

The paper interpolates in Cartesian space every 35 ms with steps of at most
``d`` = 8 mm (so the path speed is at most ``d / period`` ~ 228.6 mm/s):

* **Line** of length ``L``: ``N = ceil(L / d)`` segments, corrected step
  ``d_r = L / N``, segment time ``t = d_r / v``; the position advances by
  ``d_r`` per step and the attitude by equal increments of the RPY angles
  (or, as an option, by quaternion SLERP).
* **Arc** through ``p1, p2, p3``: the plane through the three points and the
  two perpendicular-bisector planes of ``p1p2`` and ``p1p3`` meet in the
  centre ``p0`` (a 3x3 linear system); the arc is cut by angle so that every
  chord is at most ``d``.

Every function returns a frozen :class:`CartesianPath` whose nodes are the
poses to be solved by inverse kinematics (:mod:`robot.jointpath`).  Lengths
are in the caller's unit (mm for the paper's arms), time in seconds, angles
in radians.  Poses are ``(4, 4)`` homogeneous transforms ``base2tool``; a
bare 3-vector is taken as a position with the identity attitude.

Examples
--------
>>> import numpy as np
>>> path = line_path([0, 0, 0], [20, 0, 0])          # 20 mm at d = 8 mm
>>> path.n_segments, path.segment_lengths.round(6).tolist()
(3, [6.666667, 6.666667, 6.666667])
>>> bool(np.allclose(path.positions[-1], [20, 0, 0]))
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robot.errors import TrajectoryError
from robot.transforms import angle_error, check_transform, q2r, r2q, rpy2r, slerp, tr2rpy

__all__ = [
    "CARTESIAN_PERIOD",
    "MAX_STEP",
    "MAX_ROTATION_STEP",
    "Circle",
    "CartesianPath",
    "circle_through",
    "line_path",
    "polyline_path",
    "arc_path",
    "distance_to_segment",
]

#: Cartesian interpolation period of the paper, in seconds.
CARTESIAN_PERIOD = 0.035
#: Maximum Cartesian step (segment length) of the paper, in mm.
MAX_STEP = 8.0
#: Maximum attitude change per segment, rad (5 deg; our choice, the paper gives none).
#: With the 35 ms period it bounds the tool's angular speed to about 143 deg/s.
MAX_ROTATION_STEP = math.radians(5.0)

Orientation = Literal["rpy", "slerp"]


def _frozen(a: ArrayLike) -> NDArray[np.float64]:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def _as_pose(x: ArrayLike, name: str) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=float)
    if a.shape == (3,):
        T = np.eye(4)
        T[:3, 3] = a
        return T
    if a.shape != (4, 4):
        raise TrajectoryError(f"{name} has shape {a.shape}, expected a (4, 4) pose or a (3,) point")
    try:
        return check_transform(a, name=name)
    except ValueError as e:
        raise TrajectoryError(f"{name} is not a rigid transform: {e}") from e


def _as_point(x: ArrayLike, name: str) -> NDArray[np.float64]:
    a = np.asarray(x, dtype=float)
    if a.shape == (4, 4):
        a = a[:3, 3]
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise TrajectoryError(f"{name} = {np.asarray(x).tolist()}, expected a finite (3,) point or (4, 4) pose")
    return a


def _wrap(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Wrap angles to (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def _attitudes(R0: NDArray[np.float64], R1: NDArray[np.float64], s: NDArray[np.float64], how: Orientation) -> NDArray[np.float64]:
    """Rotations from ``R0`` (s = 0) to ``R1`` (s = 1) at fractions ``s``."""
    if how == "rpy":
        rpy0 = tr2rpy(R0)
        delta = _wrap(tr2rpy(R1) - rpy0)
        R = rpy2r(rpy0 + s[:, None] * delta)
    elif how == "slerp":
        R = q2r(slerp(r2q(R0), r2q(R1), s))
    else:
        raise TrajectoryError(f"orientation = {how!r}, expected 'rpy' or 'slerp'")
    R[s >= 1.0] = R1
    R[s <= 0.0] = R0
    return R


def _check_speed(step: float, period: float, speed: float | None) -> float:
    if not (step > 0 and math.isfinite(step)):
        raise TrajectoryError(f"step = {step}, expected a finite maximum segment length > 0")
    if not period > 0:
        raise TrajectoryError(f"period = {period}, expected > 0 s")
    vmax = step / period
    if speed is None:
        return vmax
    if not speed > 0:
        raise TrajectoryError(f"speed = {speed}, expected > 0")
    if speed > vmax * (1 + 1e-9):
        raise TrajectoryError(
            f"speed = {speed:.6g} exceeds step / period = {step:.6g} / {period:.6g} = {vmax:.6g}: "
            "a segment would be longer than the step allowed in one period"
        )
    return float(speed)


@dataclass(frozen=True)
class Circle:
    """A circle in space: ``centre`` (3,), ``radius`` and unit plane ``normal`` (3,).

    Examples
    --------
    >>> c = circle_through([1, 0, 0], [0, 1, 0], [-1, 0, 0])
    >>> (c.centre.round(12) + 0.0).tolist(), round(c.radius, 12), c.normal.tolist()
    ([0.0, 0.0, 0.0], 1.0, [0.0, 0.0, 1.0])
    >>> c.radial_error([[2.0, 0.0, 0.0]]).tolist(), c.plane_distance([[0.0, 0.0, 0.5]]).tolist()
    ([1.0], [0.5])
    """

    centre: NDArray[np.float64]
    radius: float
    normal: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _frozen(self.centre))
        object.__setattr__(self, "normal", _frozen(self.normal))
        object.__setattr__(self, "radius", float(self.radius))

    def radial_error(self, points: ArrayLike) -> NDArray[np.float64]:
        """``| |p - centre| - radius |`` for points of shape (..., 3)."""
        p = np.asarray(points, dtype=float)
        return np.abs(np.linalg.norm(p - self.centre, axis=-1) - self.radius)

    def plane_distance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Distance of points (..., 3) from the circle's plane."""
        p = np.asarray(points, dtype=float)
        return np.abs((p - self.centre) @ self.normal)


def circle_through(p1: ArrayLike, p2: ArrayLike, p3: ArrayLike, tolerance: float = 1e-9) -> Circle:
    """The circle through three points (the paper's construction).

    The centre solves the 3x3 system of the plane through the points and the
    perpendicular-bisector planes of ``p1p2`` and ``p1p3``.  The normal is
    ``(p2 - p1) x (p3 - p1)``, normalised, so ``p1 -> p2 -> p3`` runs
    counter-clockwise about it.

    Raises
    ------
    TrajectoryError
        If the points are (nearly) collinear or coincide; ``tolerance``
        bounds the sine of the angle at ``p1``.

    Examples
    --------
    >>> circle_through([0, 0, 0], [1, 1, 1], [2, 2, 2])       # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    robot.errors.TrajectoryError: points p1 = [0.0, 0.0, 0.0], p2 = [1.0, 1.0, 1.0], p3 = [2.0, 2.0, 2.0] are collinear...
    """
    a, b, c = _as_point(p1, "p1"), _as_point(p2, "p2"), _as_point(p3, "p3")
    u, w = b - a, c - a
    n = np.cross(u, w)
    scale = np.linalg.norm(u) * np.linalg.norm(w)
    if scale == 0.0 or np.linalg.norm(n) <= tolerance * scale:
        raise TrajectoryError(
            f"points p1 = {a.tolist()}, p2 = {b.tolist()}, p3 = {c.tolist()} are collinear "
            "(or coincide): no unique circle passes through them"
        )
    A = np.array([n, u, w])
    rhs = np.array([n @ a, u @ (a + b) / 2.0, w @ (a + c) / 2.0])
    centre = np.linalg.solve(A, rhs)
    radius = float(np.mean([np.linalg.norm(p - centre) for p in (a, b, c)]))
    return Circle(centre, radius, n / np.linalg.norm(n))


def distance_to_segment(points: ArrayLike, a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Distance of points (..., 3) to the segment from ``a`` to ``b``.

    Examples
    --------
    >>> distance_to_segment([[5, 3, 0], [-4, 0, 0]], [0, 0, 0], [10, 0, 0]).tolist()
    [3.0, 4.0]
    """
    p = np.asarray(points, dtype=float)
    a = np.asarray(a, dtype=float)
    ab = np.asarray(b, dtype=float) - a
    denom = float(ab @ ab)
    s = np.zeros(p.shape[:-1]) if denom == 0 else np.clip((p - a) @ ab / denom, 0.0, 1.0)
    return np.linalg.norm(p - (a + s[..., None] * ab), axis=-1)


@dataclass(frozen=True)
class CartesianPath:
    """Interpolation nodes of a Cartesian path.

    Attributes
    ----------
    poses : ndarray, shape (N+1, 4, 4)
        Node poses; the first and last are exactly the given end poses.
    times : ndarray, shape (N+1,)
        Time at each node, from 0, with ``times[k+1] - times[k] =
        max(segment_lengths[k] / speed, segment_angles[k] / angular_speed)``
        (the length term alone unless a segment turns the tool faster than
        ``angular_speed``).
    segment_lengths : ndarray, shape (N,)
        Length of every segment (the chord for an arc), each <= ``step``.
    speed, step, period : float
        Path speed, maximum segment length and interpolation period.
    kind : {"line", "polyline", "arc"}
        Which construction made the path.
    breaks : tuple of int
        Node indices of the given via points (start, corners, end).
    circle : Circle or None
        The circle of an arc.
    rot_step, angular_speed : float
        Maximum attitude change per segment (rad) and the tool's angular
        speed limit (rad/s).
    """

    poses: NDArray[np.float64]
    times: NDArray[np.float64]
    segment_lengths: NDArray[np.float64]
    speed: float
    step: float
    period: float
    kind: str
    breaks: tuple[int, ...] = ()
    circle: Circle | None = field(default=None)
    rot_step: float = MAX_ROTATION_STEP
    angular_speed: float = MAX_ROTATION_STEP / CARTESIAN_PERIOD

    def __post_init__(self) -> None:
        for name in ("poses", "times", "segment_lengths"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    @property
    def positions(self) -> NDArray[np.float64]:
        """Node positions, shape (N+1, 3)."""
        return self.poses[:, :3, 3]

    @property
    def n_segments(self) -> int:
        """Number of segments N."""
        return int(self.segment_lengths.shape[0])

    @property
    def segment_times(self) -> NDArray[np.float64]:
        """Time of every segment, shape (N,)."""
        return np.diff(self.times)

    @property
    def segment_angles(self) -> NDArray[np.float64]:
        """Attitude change of every segment (rad), shape (N,)."""
        return np.linalg.norm(angle_error(self.poses[1:], self.poses[:-1]), axis=-1)

    @property
    def length(self) -> float:
        """Sum of the segment lengths."""
        return float(np.sum(self.segment_lengths))

    @property
    def duration(self) -> float:
        """Time from the first to the last node."""
        return float(self.times[-1])

    def __len__(self) -> int:
        return int(self.poses.shape[0])


def _line_nodes(T0: NDArray[np.float64], T1: NDArray[np.float64], step: float, how: Orientation,
                rot_step: float = MAX_ROTATION_STEP) -> NDArray[np.float64]:
    p0, p1 = T0[:3, 3], T1[:3, 3]
    L = float(np.linalg.norm(p1 - p0))
    turn = float(np.linalg.norm(angle_error(T1, T0)))
    n = max(int(math.ceil(L / step - 1e-12)), int(math.ceil(turn / rot_step - 1e-12)), 1)
    s = np.arange(n + 1) / n
    poses = np.zeros((n + 1, 4, 4))
    poses[:, 3, 3] = 1.0
    poses[:, :3, :3] = _attitudes(T0[:3, :3], T1[:3, :3], s, how)
    poses[:, :3, 3] = p0 + s[:, None] * (p1 - p0)
    poses[0], poses[-1] = T0, T1
    return poses


def _check_rotation(rot_step: float, period: float, angular_speed: float | None) -> float:
    if not (rot_step > 0 and math.isfinite(rot_step)):
        raise TrajectoryError(f"rot_step = {rot_step}, expected a finite maximum attitude change per segment > 0 rad")
    wmax = rot_step / period
    if angular_speed is None:
        return wmax
    if not angular_speed > 0:
        raise TrajectoryError(f"angular_speed = {angular_speed}, expected > 0 rad/s")
    return float(angular_speed)


def _timed(poses: NDArray[np.float64], speed: float, step: float, period: float, kind: str,
           breaks: Sequence[int], circle: Circle | None = None, rot_step: float = MAX_ROTATION_STEP,
           angular_speed: float | None = None) -> CartesianPath:
    w = rot_step / period if angular_speed is None else angular_speed
    lengths = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
    angles = np.linalg.norm(angle_error(poses[1:], poses[:-1]), axis=-1)
    times = np.concatenate([[0.0], np.cumsum(np.maximum(lengths / speed, angles / w))])
    return CartesianPath(poses, times, lengths, speed, step, period, kind, tuple(breaks), circle, rot_step, w)


def line_path(
    T0: ArrayLike,
    T1: ArrayLike,
    *,
    step: float = MAX_STEP,
    period: float = CARTESIAN_PERIOD,
    speed: float | None = None,
    orientation: Orientation = "rpy",
    rot_step: float = MAX_ROTATION_STEP,
    angular_speed: float | None = None,
) -> CartesianPath:
    """Straight line from pose ``T0`` to pose ``T1``.

    ``N = ceil(L / step)`` segments of ``d_r = L / N``, each taking
    ``d_r / speed``; the attitude moves by equal RPY increments (the shorter
    way round for each angle) or by SLERP.  The attitude also bounds the
    segments: at least ``ceil(angle / rot_step)`` of them, each taking at
    least its attitude change over ``angular_speed``.  So a pure
    re-orientation (L = 0) is a move of its own, cut into steps of at most
    ``rot_step`` at ``angular_speed``; on the paper's paths, which turn
    little per 8 mm, the length alone decides, as in the paper.

    Parameters
    ----------
    T0, T1 : array_like, shape (4, 4) or (3,)
        End poses (or points).
    step : float
        Maximum segment length ``d`` (8 mm).
    period : float
        Interpolation period (35 ms).
    speed : float, optional
        Path speed, at most ``step / period`` (the default).
    orientation : {"rpy", "slerp"}
        How the attitude is interpolated.
    rot_step : float
        Maximum attitude change per segment (default
        :data:`MAX_ROTATION_STEP`, 5 deg).
    angular_speed : float, optional
        Angular speed limit of the tool, rad/s (default ``rot_step / period``).

    Examples
    --------
    >>> p = line_path([0, 0, 0], [0, 0, 16], speed=100.0)
    >>> p.n_segments, p.times.round(3).tolist()
    (2, [0.0, 0.08, 0.16])
    >>> from robot.transforms import trotz
    >>> turn = line_path(np.eye(4), trotz(0.3))      # re-orientation only: 4 steps of 4.3 deg
    >>> turn.n_segments, turn.times.round(4).tolist()
    (4, [0.0, 0.0301, 0.0602, 0.0902, 0.1203])
    """
    A, B = _as_pose(T0, "T0"), _as_pose(T1, "T1")
    v = _check_speed(step, period, speed)
    w = _check_rotation(rot_step, period, angular_speed)
    poses = _line_nodes(A, B, step, orientation, rot_step)
    return _timed(poses, v, step, period, "line", (0, len(poses) - 1), None, rot_step, w)


def polyline_path(
    poses: Sequence[ArrayLike] | ArrayLike,
    *,
    step: float = MAX_STEP,
    period: float = CARTESIAN_PERIOD,
    speed: float | None = None,
    orientation: Orientation = "rpy",
    rot_step: float = MAX_ROTATION_STEP,
    angular_speed: float | None = None,
) -> CartesianPath:
    """Straight lines through a sequence of poses (A -> B -> C ...).

    Each leg is cut and timed as by :func:`line_path`; ``breaks`` holds the
    node index of every given pose.

    Examples
    --------
    >>> p = polyline_path([[0, 0, 0], [10, 0, 0], [10, 10, 0]])
    >>> p.n_segments, p.breaks
    (4, (0, 2, 4))
    """
    seq = [_as_pose(T, f"poses[{i}]") for i, T in enumerate(poses)]
    if len(seq) < 2:
        raise TrajectoryError(f"polyline needs at least 2 poses, got {len(seq)}")
    v = _check_speed(step, period, speed)
    w = _check_rotation(rot_step, period, angular_speed)
    nodes = [seq[0][None]]
    breaks = [0]
    for A, B in zip(seq[:-1], seq[1:]):
        leg = _line_nodes(A, B, step, orientation, rot_step)
        nodes.append(leg[1:])
        breaks.append(breaks[-1] + len(leg) - 1)
    return _timed(np.concatenate(nodes), v, step, period, "polyline", breaks, None, rot_step, w)


def arc_path(
    T1: ArrayLike,
    T2: ArrayLike,
    T3: ArrayLike,
    *,
    step: float = MAX_STEP,
    period: float = CARTESIAN_PERIOD,
    speed: float | None = None,
    orientation: Orientation = "rpy",
) -> CartesianPath:
    """The circular arc from ``T1`` through ``T2`` to ``T3``.

    The circle comes from :func:`circle_through`.  Each of the two sub-arcs
    (``p1 -> p2`` and ``p2 -> p3``) is cut into equal angles no larger than
    ``2 asin(step / 2r)``, so every chord is <= ``step`` and ``p2`` is a node;
    the attitude is interpolated from ``T1`` to ``T2`` on the first sub-arc
    and from ``T2`` to ``T3`` on the second, in proportion to the angle.

    Examples
    --------
    >>> import numpy as np
    >>> p = arc_path([100, 0, 0], [0, 100, 0], [-100, 0, 0])     # half circle, r = 100
    >>> bool(p.segment_lengths.max() <= 8.0), p.n_segments, p.breaks
    (True, 40, (0, 20, 40))
    >>> float(p.circle.radial_error(p.positions).max()) < 1e-9
    True
    """
    A, B, C = _as_pose(T1, "T1"), _as_pose(T2, "T2"), _as_pose(T3, "T3")
    v = _check_speed(step, period, speed)
    circle = circle_through(A[:3, 3], B[:3, 3], C[:3, 3])
    c, r, n = circle.centre, circle.radius, circle.normal
    e1 = (A[:3, 3] - c) / r
    e2 = np.cross(n, e1)

    def angle(p: NDArray[np.float64]) -> float:
        d = p - c
        return float(np.mod(math.atan2(d @ e2, d @ e1), 2.0 * math.pi))

    th2, th3 = angle(B[:3, 3]), angle(C[:3, 3])
    if not 0.0 < th2 < th3:  # cannot happen for a counter-clockwise triangle
        raise TrajectoryError(f"arc angles p2 = {th2:.6g}, p3 = {th3:.6g} rad are not increasing")
    dmax = 2.0 * math.asin(min(step / (2.0 * r), 1.0))
    nodes = [A[None]]
    breaks = [0]
    for (t0, t1, P, Q) in ((0.0, th2, A, B), (th2, th3, B, C)):
        k = max(int(math.ceil((t1 - t0) / dmax - 1e-12)), 1)
        s = np.arange(1, k + 1) / k
        th = t0 + s * (t1 - t0)
        leg = np.zeros((k, 4, 4))
        leg[:, 3, 3] = 1.0
        leg[:, :3, :3] = _attitudes(P[:3, :3], Q[:3, :3], s, orientation)
        leg[:, :3, 3] = c + r * (np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2)
        leg[-1] = Q
        nodes.append(leg)
        breaks.append(breaks[-1] + k)
    return _timed(np.concatenate(nodes), v, step, period, "arc", breaks, circle)
