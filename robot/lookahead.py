"""Velocity look-ahead over a chain of short straight segments.

A path made of many short segments (the 8 mm steps of a Cartesian line, or
any polyline) cannot be run at full speed from node to node: the speed must
ramp up from rest, slow down at sharp corners and reach zero exactly at the
end.  Look-ahead plans the speed at every node in two passes:

1. *forward*: from the start speed, ``v[j+1] = min(limit[j+1],
   sqrt(v[j]**2 + 2 a L[j]))`` -- no node is reached faster than the
   acceleration allows;
2. *backward*: from the end speed, ``v[j] = min(v[j], sqrt(v[j+1]**2 +
   2 a L[j]))`` -- every node can still brake to what follows.

Inside each segment the speed follows a trapezoid (accelerate, cruise at
most at the segment speed limit, decelerate) between the two node speeds.
The result never exceeds a speed limit, never needs more than ``amax``, and
the progress along the path is monotonic and stops exactly at the end (no
overshoot).

The planner only sees segment lengths and, for corner limits, unit
direction vectors of any dimension: it is the same for a 3-D Cartesian path
and for a path in the joint space of any number of axes.

Examples
--------
>>> plan = lookahead([10.0, 10.0, 10.0], vmax=20.0, amax=100.0)
>>> plan.node_speeds.round(3).tolist()
[0.0, 20.0, 20.0, 0.0]
>>> round(plan.duration, 4)
1.7
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robot.errors import TrajectoryError

__all__ = ["SpeedPlan", "lookahead", "corner_speeds", "plan_polyline"]

_EPS = 1e-12


def _frozen(a: ArrayLike) -> NDArray[np.float64]:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def _segment_shape(
    length: float, v0: float, v1: float, vmax: float, amax: float
) -> tuple[float, float, float, float]:
    """Peak speed and the acceleration / cruise / deceleration times of one segment."""
    if length <= _EPS:
        return max(v0, v1), 0.0, 0.0, 0.0
    peak = min(vmax, math.sqrt(max((2.0 * amax * length + v0 * v0 + v1 * v1) / 2.0, 0.0)))
    peak = max(peak, v0, v1)
    d_acc = (peak * peak - v0 * v0) / (2.0 * amax)
    d_dec = (peak * peak - v1 * v1) / (2.0 * amax)
    d_cruise = max(length - d_acc - d_dec, 0.0)
    t_cruise = d_cruise / peak if peak > _EPS else 0.0
    return peak, (peak - v0) / amax, t_cruise, (peak - v1) / amax


@dataclass(frozen=True)
class SpeedPlan:
    """The speed plan of a segment chain, from :func:`lookahead`.

    Attributes
    ----------
    lengths : ndarray, shape (N,)
        Segment lengths.
    node_speeds : ndarray, shape (N+1,)
        Planned speed at every node (start, corners, end).
    peak_speeds : ndarray, shape (N,)
        Highest speed reached inside each segment.
    segment_times : ndarray, shape (N,)
        Time to run each segment.
    amax : float
        Acceleration limit used.
    """

    lengths: NDArray[np.float64]
    node_speeds: NDArray[np.float64]
    peak_speeds: NDArray[np.float64]
    segment_times: NDArray[np.float64]
    amax: float

    def __post_init__(self) -> None:
        for name in ("lengths", "node_speeds", "peak_speeds", "segment_times"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    @property
    def times(self) -> NDArray[np.float64]:
        """Time at which every node is reached, shape (N+1,), from 0."""
        return np.concatenate([[0.0], np.cumsum(self.segment_times)])

    @property
    def duration(self) -> float:
        """Total time of the plan in seconds."""
        return float(np.sum(self.segment_times))

    def sample(self, period: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Sample the plan every ``period`` seconds (the last sample is the end).

        Returns
        -------
        t, s, v, a : ndarray, shape (m,)
            Time, distance along the path, speed and acceleration.

        Examples
        --------
        >>> plan = lookahead([1.0], vmax=1.0, amax=2.0)
        >>> t, s, v, a = plan.sample(0.25)
        >>> t.tolist(), s.tolist()
        ([0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5], [0.0, 0.0625, 0.25, 0.5, 0.75, 0.9375, 1.0])
        """
        if not period > 0:
            raise TrajectoryError(f"period = {period} must be > 0 s")
        total = self.duration
        k = int(math.ceil(total / period - 1e-9))
        t = np.minimum(period * np.arange(k + 1), total)
        s, v, a = self.at(t)
        return t, s, v, a

    def at(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Distance, speed and acceleration at times ``t`` (clipped to the plan)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        starts = self.times
        seg = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.lengths) - 1)
        s_start = np.concatenate([[0.0], np.cumsum(self.lengths)])
        s = np.empty_like(t)
        v = np.empty_like(t)
        a = np.empty_like(t)
        am = self.amax
        for j in np.unique(seg):
            mask = seg == j
            v0, v1 = self.node_speeds[j], self.node_speeds[j + 1]
            peak = self.peak_speeds[j]
            t_acc = (peak - v0) / am
            t_dec = (peak - v1) / am
            t_cru = max(self.segment_times[j] - t_acc - t_dec, 0.0)
            tau = t[mask] - starts[j]
            d_acc = v0 * t_acc + 0.5 * am * t_acc**2
            d_cru = peak * t_cru
            in_acc = tau < t_acc
            in_dec = tau > t_acc + t_cru
            in_cru = ~(in_acc | in_dec)
            ss = np.empty_like(tau)
            vv = np.empty_like(tau)
            aa = np.empty_like(tau)
            ta = tau[in_acc]
            ss[in_acc] = v0 * ta + 0.5 * am * ta**2
            vv[in_acc] = v0 + am * ta
            aa[in_acc] = am
            tc = tau[in_cru] - t_acc
            ss[in_cru] = d_acc + peak * tc
            vv[in_cru] = peak
            aa[in_cru] = 0.0
            td = np.minimum(tau[in_dec] - t_acc - t_cru, t_dec)
            ss[in_dec] = d_acc + d_cru + peak * td - 0.5 * am * td**2
            vv[in_dec] = peak - am * td
            aa[in_dec] = -am
            s[mask] = s_start[j] + np.minimum(ss, self.lengths[j])
            v[mask] = np.maximum(vv, 0.0)
            a[mask] = aa
        end = t >= self.duration
        s[end] = s_start[-1]
        v[end] = self.node_speeds[-1]
        return s, v, a


def corner_speeds(
    directions: ArrayLike, vmax: float, amax: float, deviation: float
) -> NDArray[np.float64]:
    """Speed limits at the interior nodes of a chain, by junction deviation.

    At the corner between unit directions ``u`` and ``w`` the path is
    thought of as rounded by a circle that stays within ``deviation`` of the
    corner; the centripetal acceleration ``v**2 / r`` on it must not exceed
    ``amax``.  With ``sin_h = sqrt((1 + u.w) / 2)`` (the sine of half the
    corner's inner angle) this gives ``v**2 = amax * deviation * sin_h /
    (1 - sin_h)``: full speed when the path runs straight on, zero when it
    turns back.

    Parameters
    ----------
    directions : array_like, shape (N, k)
        Direction of each segment (any number ``k`` of axes).  Zero vectors
        (empty segments) are treated as a full stop.
    vmax, amax, deviation : float
        Speed limit, acceleration limit and allowed corner deviation (> 0).

    Returns
    -------
    ndarray, shape (N-1,)
        Speed limit at each interior node.

    Examples
    --------
    >>> corner_speeds([[1, 0], [1, 0], [0, 1], [-1, 0]], vmax=100.0, amax=1000.0,
    ...               deviation=0.05).round(3).tolist()
    [100.0, 10.987, 10.987]
    >>> corner_speeds([[1, 0], [-1, 0]], 100.0, 1000.0, 0.05).tolist()
    [0.0]
    """
    u = np.asarray(directions, dtype=float)
    if u.ndim != 2:
        raise TrajectoryError(f"directions have shape {u.shape}, expected (N, k)")
    if not (vmax > 0 and amax > 0 and deviation > 0):
        raise TrajectoryError(
            f"vmax = {vmax}, amax = {amax} and deviation = {deviation} must all be > 0"
        )
    norm = np.linalg.norm(u, axis=1)
    unit = np.divide(u, norm[:, None], out=np.zeros_like(u), where=norm[:, None] > _EPS)
    cos = np.einsum("ij,ij->i", unit[:-1], unit[1:])
    sin_h = np.sqrt(np.clip((1.0 + cos) / 2.0, 0.0, 1.0))
    out = np.full(cos.shape, float(vmax))
    bent = sin_h < 1.0 - 1e-9
    out[bent] = np.minimum(vmax, np.sqrt(amax * deviation * sin_h[bent] / (1.0 - sin_h[bent])))
    empty = (norm[:-1] <= _EPS) | (norm[1:] <= _EPS)
    out[empty] = 0.0
    return out


def lookahead(
    lengths: ArrayLike,
    vmax: ArrayLike,
    amax: float,
    *,
    corner_limits: ArrayLike | None = None,
    v_start: float = 0.0,
    v_end: float = 0.0,
) -> SpeedPlan:
    """Plan node speeds over a segment chain by a forward and a backward pass.

    Parameters
    ----------
    lengths : array_like, shape (N,)
        Segment lengths, >= 0.
    vmax : float or array_like, shape (N,)
        Speed limit of every segment, > 0.
    amax : float
        Acceleration (and deceleration) limit, > 0.
    corner_limits : array_like, shape (N-1,), optional
        Extra speed limits at the interior nodes, e.g. from
        :func:`corner_speeds`.
    v_start, v_end : float
        Speeds at the first and last node (rest by default).  They are
        lowered if the limits or the path length do not allow them.

    Returns
    -------
    SpeedPlan

    Examples
    --------
    >>> plan = lookahead([1.0, 1.0], vmax=10.0, amax=2.0)   # too short to reach vmax
    >>> plan.node_speeds.round(4).tolist()
    [0.0, 2.0, 0.0]
    >>> float(plan.peak_speeds.max()) <= 10.0
    True
    """
    L = np.asarray(lengths, dtype=float)
    if L.ndim != 1 or L.shape[0] == 0:
        raise TrajectoryError(f"lengths have shape {L.shape}, expected (N,) with N >= 1")
    if np.any(~np.isfinite(L)) or np.any(L < 0):
        raise TrajectoryError(f"segment lengths must be finite and >= 0, got min {L.min()}")
    n = L.shape[0]
    vlim = np.asarray(vmax, dtype=float)
    vlim = np.full(n, float(vlim)) if vlim.ndim == 0 else vlim
    if vlim.shape != (n,) or np.any(vlim <= 0):
        raise TrajectoryError(f"vmax must be > 0, a scalar or shape ({n},), got {np.asarray(vmax).tolist()}")
    if not amax > 0:
        raise TrajectoryError(f"amax = {amax} must be > 0")
    node_lim = np.empty(n + 1)
    node_lim[0] = min(float(v_start), vlim[0])
    node_lim[-1] = min(float(v_end), vlim[-1])
    node_lim[1:-1] = np.minimum(vlim[:-1], vlim[1:])
    if corner_limits is not None:
        c = np.asarray(corner_limits, dtype=float)
        if c.shape != (n - 1,):
            raise TrajectoryError(f"corner_limits have shape {c.shape}, expected ({n - 1},)")
        node_lim[1:-1] = np.minimum(node_lim[1:-1], np.maximum(c, 0.0))
    if node_lim[0] < 0 or node_lim[-1] < 0:
        raise TrajectoryError(f"v_start = {v_start} and v_end = {v_end} must be >= 0")
    v = node_lim.copy()
    for j in range(n):  # forward pass
        v[j + 1] = min(v[j + 1], math.sqrt(v[j] ** 2 + 2.0 * amax * L[j]))
    for j in range(n - 1, -1, -1):  # backward pass
        v[j] = min(v[j], math.sqrt(v[j + 1] ** 2 + 2.0 * amax * L[j]))
    peaks = np.empty(n)
    times = np.empty(n)
    for j in range(n):
        peak, ta, tc, td = _segment_shape(L[j], v[j], v[j + 1], vlim[j], amax)
        peaks[j] = peak
        times[j] = ta + tc + td
    if np.any((times <= 0) & (L > _EPS)):
        raise TrajectoryError("a segment of positive length got zero time (all speeds zero?)")
    return SpeedPlan(L, v, peaks, times, float(amax))


def plan_polyline(
    points: ArrayLike,
    vmax: float,
    amax: float,
    *,
    deviation: float | None = None,
    v_start: float = 0.0,
    v_end: float = 0.0,
) -> SpeedPlan:
    """Look-ahead over the polyline through ``points`` (shape (N+1, k), any k).

    Corner limits come from :func:`corner_speeds` when ``deviation`` is
    given; otherwise corners are only limited by ``vmax``.

    Examples
    --------
    >>> square = [[0, 0], [10, 0], [10, 10], [0, 10]]
    >>> plan = plan_polyline(square, vmax=50.0, amax=500.0, deviation=0.01)
    >>> bool(plan.node_speeds[1] < 50.0), float(plan.node_speeds[-1])
    (True, 0.0)
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[0] < 2:
        raise TrajectoryError(f"points have shape {p.shape}, expected (N+1, k) with N >= 1")
    d = np.diff(p, axis=0)
    lengths = np.linalg.norm(d, axis=1)
    corners = None
    if deviation is not None and len(lengths) > 1:
        corners = corner_speeds(d, vmax, amax, deviation)
    return lookahead(lengths, vmax, amax, corner_limits=corners, v_start=v_start, v_end=v_end)
