"""Joint-space time laws: trapezoidal (LSPB) and quintic moves.

A *time law* maps time onto progress along a move.  This module holds

* :class:`TrapezoidalProfile` -- the scalar linear-segment-with-parabolic-
  blends law (accelerate at ``amax``, cruise at ``vmax``, decelerate), in its
  minimum-time form or stretched to a given duration;
* :func:`lspb` -- a multi-axis point-to-point move sampled at the joint
  interpolation period (8 ms by default, as in the paper);
* :func:`jtraj` -- the quintic polynomial move of the Robotics Toolbox;
* :func:`concatenate` and :func:`hold` -- building a longer trajectory out of
  moves and dwells;
* :class:`JointTrajectory` -- the sampled result, ``t``, ``q``, ``qd``,
  ``qdd``, with the time on the first axis and the joints on the last.

Units are whatever the joints use (radians for revolute joints, mm for
prismatic ones); time is in seconds.

Examples
--------
>>> import numpy as np
>>> traj = lspb([0.0, 0.0], [1.0, -0.5], vmax=2.0, amax=10.0)
>>> traj.q[0].tolist(), traj.q[-1].tolist()
([0.0, 0.0], [1.0, -0.5])
>>> bool(np.allclose(np.diff(traj.t), 0.008))
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Iterable, Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robot.errors import TrajectoryError

__all__ = [
    "JOINT_PERIOD",
    "JointTrajectory",
    "TrapezoidalProfile",
    "trapezoidal",
    "lspb",
    "jtraj",
    "move_time",
    "concatenate",
    "hold",
]

#: Joint-space interpolation period of the paper's controller, in seconds.
JOINT_PERIOD = 0.008

_EPS = 1e-12


def _frozen(a: ArrayLike) -> NDArray[np.float64]:
    """Return a read-only float copy of ``a``."""
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def _vector(x: ArrayLike, name: str, n: int | None = None) -> NDArray[np.float64]:
    """Turn ``x`` into a 1-D float vector, broadcasting a scalar to ``n``."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 and n is not None:
        a = np.full(n, float(a))
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        want = f"({n},)" if n is not None else "(n,)"
        raise TrajectoryError(f"{name} has shape {a.shape}, expected {want} or a scalar")
    if not np.all(np.isfinite(a)):
        raise TrajectoryError(f"{name} = {a.tolist()} contains a non-finite value")
    return a


def _positive(x: ArrayLike, name: str, n: int) -> NDArray[np.float64]:
    a = _vector(x, name, n)
    if np.any(a <= 0):
        raise TrajectoryError(f"{name} = {a.tolist()} must be > 0 for every axis")
    return a


@dataclass(frozen=True)
class JointTrajectory:
    """A sampled joint trajectory.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Sample times in seconds, increasing, starting at 0.
    q, qd, qdd : ndarray, shape (m, n)
        Joint positions, velocities and accelerations at ``t``.

    Examples
    --------
    >>> traj = jtraj([0.0], [1.0], 5)
    >>> traj.n, len(traj), traj.duration
    (1, 5, 1.0)
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]

    def __post_init__(self) -> None:
        t = _frozen(self.t)
        q, qd, qdd = (_frozen(a) for a in (self.q, self.qd, self.qdd))
        if t.ndim != 1 or q.ndim != 2 or q.shape[0] != t.shape[0]:
            raise TrajectoryError(
                f"trajectory t has shape {t.shape} and q {q.shape}, expected (m,) and (m, n)"
            )
        if qd.shape != q.shape or qdd.shape != q.shape:
            raise TrajectoryError(
                f"trajectory qd {qd.shape} / qdd {qdd.shape} must match q {q.shape}"
            )
        if t.shape[0] > 1 and np.any(np.diff(t) <= 0):
            raise TrajectoryError("trajectory times must be strictly increasing")
        for name, value in (("t", t), ("q", q), ("qd", qd), ("qdd", qdd)):
            object.__setattr__(self, name, value)

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    @property
    def duration(self) -> float:
        """Time of the last sample, in seconds."""
        return float(self.t[-1] - self.t[0])

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def plot(self, what: Literal["q", "qd", "qdd"] = "q", labels: Sequence[str] | None = None):
        """Plot one of ``q``, ``qd``, ``qdd`` against time; returns a Figure.

        matplotlib is imported here, lazily, and no window is opened.
        """
        from matplotlib.figure import Figure

        data = {"q": self.q, "qd": self.qd, "qdd": self.qdd}
        if what not in data:
            raise TrajectoryError(f"what = {what!r}, expected 'q', 'qd' or 'qdd'")
        fig = Figure(figsize=(7, 4))
        ax = fig.add_subplot(1, 1, 1)
        names = labels or [f"q{i + 1}" for i in range(self.n)]
        for i in range(self.n):
            ax.plot(self.t, data[what][:, i], label=names[i])
        ax.set_xlabel("time (s)")
        ax.set_ylabel(what)
        ax.legend(loc="best", fontsize="small")
        ax.grid(True, alpha=0.3)
        return fig


@dataclass(frozen=True)
class TrapezoidalProfile:
    """A scalar LSPB law from 0 to ``distance``.

    The move accelerates at ``accel`` for ``blend`` seconds, cruises at
    ``peak`` and decelerates symmetrically, ending at rest at ``duration``.
    When the distance is too short to reach the speed limit the cruise
    vanishes (a triangular profile).  Build it with :func:`trapezoidal`.

    Examples
    --------
    >>> p = trapezoidal(1.0, vmax=1.0, amax=2.0)
    >>> p.duration, p.blend, p.peak
    (1.5, 0.5, 1.0)
    >>> s, sd, sdd = p(0.75)
    >>> float(s), float(sd), float(sdd)
    (0.5, 1.0, 0.0)
    """

    distance: float
    duration: float
    blend: float
    accel: float
    peak: float

    def __call__(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Return progress, speed and acceleration at times ``t`` (clipped to the move)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        a, tb, tf, v, dist = self.accel, self.blend, self.duration, self.peak, self.distance
        s = np.empty_like(t)
        sd = np.empty_like(t)
        sdd = np.empty_like(t)
        up = t < tb
        down = t > tf - tb
        mid = ~(up | down)
        s[up] = 0.5 * a * t[up] ** 2
        sd[up] = a * t[up]
        sdd[up] = a
        s[mid] = 0.5 * a * tb**2 + v * (t[mid] - tb)
        sd[mid] = v
        sdd[mid] = 0.0
        rest = tf - t[down]
        s[down] = dist - 0.5 * a * rest**2
        sd[down] = a * rest
        sdd[down] = -a
        if tf > 0:
            at_end = t >= tf
            s[at_end], sd[at_end], sdd[at_end] = dist, 0.0, 0.0
        else:
            s[:], sd[:], sdd[:] = dist, 0.0, 0.0
        return s, sd, sdd


def trapezoidal(
    distance: float, vmax: float, amax: float, duration: float | None = None
) -> TrapezoidalProfile:
    """Plan a scalar LSPB (trapezoidal velocity) law over ``distance``.

    Parameters
    ----------
    distance : float
        Length of the move, >= 0.
    vmax, amax : float
        Speed and acceleration limits, > 0.
    duration : float, optional
        Stretch the move to last exactly this long.  It must be at least the
        minimum time; the acceleration stays ``amax`` and the cruise speed
        drops, so both limits still hold.

    Examples
    --------
    >>> trapezoidal(0.5, vmax=1.0, amax=2.0).duration   # triangular
    1.0
    >>> p = trapezoidal(1.0, vmax=1.0, amax=2.0, duration=2.0)
    >>> round(p.peak, 6) <= 1.0
    True
    """
    distance, vmax, amax = float(distance), float(vmax), float(amax)
    if not (distance >= 0 and math.isfinite(distance)):
        raise TrajectoryError(f"distance = {distance} must be finite and >= 0")
    if not (vmax > 0 and amax > 0):
        raise TrajectoryError(f"vmax = {vmax} and amax = {amax} must both be > 0")
    if distance <= _EPS:
        tf = 0.0 if duration is None else float(duration)
        return TrapezoidalProfile(distance, tf, 0.0, amax, 0.0)
    if distance >= vmax * vmax / amax:
        tb, peak = vmax / amax, vmax
        tmin = distance / vmax + tb
    else:
        tb = math.sqrt(distance / amax)
        peak = amax * tb
        tmin = 2.0 * tb
    if duration is None:
        return TrapezoidalProfile(distance, tmin, tb, amax, peak)
    tf = float(duration)
    if tf < tmin * (1.0 - 1e-9):
        raise TrajectoryError(
            f"duration = {tf:.6g} s is shorter than the minimum time {tmin:.6g} s "
            f"for distance {distance:.6g} at vmax {vmax:.6g}, amax {amax:.6g}"
        )
    disc = max(tf * tf - 4.0 * distance / amax, 0.0)
    tb = 0.5 * (tf - math.sqrt(disc))
    return TrapezoidalProfile(distance, tf, tb, amax, amax * tb)


#: the most samples one planned trajectory has (22 hours at 8 ms); more is an error, not a MemoryError
MAX_SAMPLES = 10_000_000


def _grid(duration: float, period: float) -> tuple[float, NDArray[np.float64]]:
    """Round ``duration`` up to whole periods; return it and the sample times."""
    if not math.isfinite(duration) or not 0 < period < math.inf:
        raise TrajectoryError(f"duration {duration!r} s at period {period!r} s cannot be sampled; expected finite values")
    k = math.ceil(duration / period - 1e-9) if duration > 0 else 0
    if k + 1 > MAX_SAMPLES:
        raise TrajectoryError(
            f"a trajectory of {duration:.6g} s at period {period:g} s has {k + 1} samples, more than {MAX_SAMPLES}"
        )
    return k * period, period * np.arange(k + 1)


def lspb(
    q0: ArrayLike,
    qf: ArrayLike,
    vmax: ArrayLike,
    amax: ArrayLike,
    *,
    period: float = JOINT_PERIOD,
    duration: float | None = None,
    method: Literal["paper", "sync"] = "paper",
) -> JointTrajectory:
    """Multi-axis point-to-point LSPB move sampled every ``period`` seconds.

    All axes follow one common time law, so they start and stop together
    and the joint-space path is the straight line from ``q0`` to ``qf``.

    Two ways to pick the common limits:

    ``method="paper"`` (default)
        As in the paper: the *resultant* joint speed ``|qd|`` (Euclidean norm
        over the axes) is limited to ``min_i vmax_i`` and the resultant
        acceleration to ``min_i amax_i``.  Each axis moves a fraction
        ``|dq_i| / |dq|`` <= 1 of the resultant, so every axis stays within
        its own limits; the price is that the move is slower than needed.
        (Mixing revolute and prismatic joints makes the norm unit-dependent;
        use ``"sync"`` for such arms.)
    ``method="sync"``
        Plan the progress ``s`` from 0 to 1 with ``vmax_s = min_i vmax_i/|dq_i|``
        and ``amax_s = min_i amax_i/|dq_i|``: the slowest axis runs at its
        limit, the others in proportion.  Never slower than ``"paper"``.

    The duration is rounded up to a whole number of periods (the law is
    stretched, which only lowers speed and acceleration), so the last sample
    lands exactly on ``qf``.

    Parameters
    ----------
    q0, qf : array_like, shape (n,)
        Start and goal joint positions.
    vmax, amax : float or array_like, shape (n,)
        Per-axis speed and acceleration limits, > 0.
    period : float
        Sampling period in seconds (8 ms by default).
    duration : float, optional
        Make the move last this long (rounded up to whole periods); it must
        not be shorter than the minimum time.
    method : {"paper", "sync"}
        How the common limits are chosen, see above.

    Returns
    -------
    JointTrajectory

    Examples
    --------
    >>> import numpy as np
    >>> tr = lspb([0, 0], [0.3, 0.4], vmax=[1.0, 2.0], amax=[4.0, 5.0])
    >>> float(np.max(np.linalg.norm(tr.qd, axis=1))) <= 1.0 + 1e-12
    True
    >>> fast = lspb([0, 0], [0.3, 0.4], vmax=[1.0, 2.0], amax=[4.0, 5.0], method="sync")
    >>> fast.duration <= tr.duration
    True
    """
    q0 = _vector(q0, "q0")
    n = q0.shape[0]
    qf = _vector(qf, "qf", n)
    vmax = _positive(vmax, "vmax", n)
    amax = _positive(amax, "amax", n)
    if not period > 0:
        raise TrajectoryError(f"period = {period} must be > 0 s")
    dist, v_lim, a_lim, direction = _move_limits(q0, qf, vmax, amax, method)
    tmin = trapezoidal(dist, v_lim, a_lim).duration
    target = tmin if duration is None else max(float(duration), 0.0)
    if duration is not None and target < tmin * (1.0 - 1e-9):
        raise TrajectoryError(
            f"duration = {target:.6g} s is shorter than the minimum time {tmin:.6g} s "
            f"of the move from {q0.tolist()} to {qf.tolist()}"
        )
    tf, t = _grid(target, period)
    profile = trapezoidal(dist, v_lim, a_lim, duration=tf)
    s, sd, sdd = profile(t)
    q = q0 + s[:, None] * direction
    q[-1] = qf
    return JointTrajectory(t, q, sd[:, None] * direction, sdd[:, None] * direction)


def move_time(q0: ArrayLike, qf: ArrayLike, vmax: ArrayLike, amax: ArrayLike, *,
              method: Literal["paper", "sync"] = "paper") -> float:
    """The minimum duration of the :func:`lspb` move from *q0* to *qf*, in seconds,
    computed without sampling it (to check a plan before allocating it).

    >>> round(move_time([0.0], [1.0], vmax=1.0, amax=4.0), 3)
    1.25
    """
    q0 = _vector(q0, "q0")
    n = q0.shape[0]
    dist, v_lim, a_lim, _ = _move_limits(q0, _vector(qf, "qf", n), _positive(vmax, "vmax", n),
                                         _positive(amax, "amax", n), method)
    return trapezoidal(dist, v_lim, a_lim).duration


def _move_limits(q0: NDArray[np.float64], qf: NDArray[np.float64], vmax: NDArray[np.float64],
                 amax: NDArray[np.float64], method: str) -> tuple[float, float, float, NDArray[np.float64]]:
    """``(distance, speed limit, acceleration limit, direction)`` of the common time law."""
    n = q0.shape[0]
    dq = qf - q0
    if method == "paper":
        dist = float(np.linalg.norm(dq))
        v_lim, a_lim = float(vmax.min()), float(amax.min())
        direction = dq / dist if dist > _EPS else np.zeros(n)
    elif method == "sync":
        moving = np.abs(dq) > _EPS
        dist = 1.0 if moving.any() else 0.0
        if moving.any():
            v_lim = float(np.min(vmax[moving] / np.abs(dq[moving])))
            a_lim = float(np.min(amax[moving] / np.abs(dq[moving])))
        else:
            v_lim, a_lim = 1.0, 1.0
        direction = dq
    else:
        raise TrajectoryError(f"method = {method!r}, expected 'paper' or 'sync'")
    return dist, v_lim, a_lim, direction


def jtraj(
    q0: ArrayLike,
    qf: ArrayLike,
    t: int | ArrayLike,
    qd0: ArrayLike | None = None,
    qdf: ArrayLike | None = None,
) -> JointTrajectory:
    """Quintic polynomial joint move, as the Robotics Toolbox ``jtraj``.

    Parameters
    ----------
    q0, qf : array_like, shape (n,)
        Start and goal joint positions.
    t : int or array_like
        Either a number of samples (time then runs 0..1 s in equal steps) or
        the increasing sample times; the move lasts ``t[-1] - t[0]``.
    qd0, qdf : array_like, shape (n,), optional
        Start and end velocities (zero by default); accelerations at both
        ends are zero.

    Examples
    --------
    >>> import numpy as np
    >>> tr = jtraj([0.0, 1.0], [1.0, 0.0], np.linspace(0, 2, 21))
    >>> tr.q[10].round(6).tolist(), tr.qd[0].tolist(), tr.qd[-1].tolist()
    ([0.5, 0.5], [0.0, 0.0], [0.0, 0.0])
    """
    q0 = _vector(q0, "q0")
    n = q0.shape[0]
    qf = _vector(qf, "qf", n)
    if isinstance(t, (int, np.integer)):
        if t < 2:
            raise TrajectoryError(f"t = {t} samples, expected at least 2")
        times = np.linspace(0.0, 1.0, int(t))
    else:
        times = np.asarray(t, dtype=float)
        if times.ndim != 1 or times.shape[0] < 2 or np.any(np.diff(times) <= 0):
            raise TrajectoryError(f"t has shape {times.shape}, expected >= 2 increasing times")
    tscale = float(times[-1] - times[0])
    tau = (times - times[0]) / tscale
    v0 = np.zeros(n) if qd0 is None else _vector(qd0, "qd0", n) * tscale
    v1 = np.zeros(n) if qdf is None else _vector(qdf, "qdf", n) * tscale
    # q(tau) = A tau^5 + B tau^4 + C tau^3 + E tau + F (zero end accelerations)
    A = 6 * (qf - q0) - 3 * (v1 + v0)
    B = -15 * (qf - q0) + 8 * v0 + 7 * v1
    C = 10 * (qf - q0) - 6 * v0 - 4 * v1
    E, F = v0, q0
    tt = tau[:, None]
    q = A * tt**5 + B * tt**4 + C * tt**3 + E * tt + F
    qd = (5 * A * tt**4 + 4 * B * tt**3 + 3 * C * tt**2 + E) / tscale
    qdd = (20 * A * tt**3 + 12 * B * tt**2 + 6 * C * tt) / tscale**2
    return JointTrajectory(times - times[0], q, qd, qdd)


def hold(q: ArrayLike, seconds: float, period: float = JOINT_PERIOD) -> JointTrajectory:
    """Stand still at ``q`` for ``seconds`` (rounded up to whole periods).

    Examples
    --------
    >>> len(hold([0.0, 1.0], 0.02, period=0.01))
    3
    """
    q = _vector(q, "q")
    if not seconds >= 0:
        raise TrajectoryError(f"dwell seconds = {seconds} must be >= 0")
    _, t = _grid(float(seconds), period)
    m = t.shape[0]
    z = np.zeros((m, q.shape[0]))
    return JointTrajectory(t, np.tile(q, (m, 1)), z, z.copy())


def concatenate(parts: Iterable[JointTrajectory]) -> JointTrajectory:
    """Join trajectories end to start into one, shifting their times.

    Each part after the first must start where the previous one ended; its
    first sample (a duplicate) is dropped.

    Examples
    --------
    >>> a = lspb([0.0], [1.0], vmax=1.0, amax=4.0)
    >>> b = lspb([1.0], [0.0], vmax=1.0, amax=4.0)
    >>> ab = concatenate([a, b])
    >>> len(ab) == len(a) + len(b) - 1, ab.q[-1].tolist()
    (True, [0.0])
    """
    parts = list(parts)
    if not parts:
        raise TrajectoryError("concatenate needs at least one trajectory, got none")
    ts, qs, qds, qdds = [parts[0].t], [parts[0].q], [parts[0].qd], [parts[0].qdd]
    end_t, end_q = float(parts[0].t[-1]), parts[0].q[-1]
    for k, p in enumerate(parts[1:], start=1):
        if p.n != parts[0].n:
            raise TrajectoryError(f"part {k} has {p.n} joints, expected {parts[0].n}")
        if not np.allclose(p.q[0], end_q, atol=1e-9):
            raise TrajectoryError(
                f"part {k} starts at {p.q[0].tolist()}, expected the previous end {end_q.tolist()}"
            )
        if len(p) > 1:
            ts.append(p.t[1:] - p.t[0] + end_t)
            qs.append(p.q[1:])
            qds.append(p.qd[1:])
            qdds.append(p.qdd[1:])
            end_t = float(ts[-1][-1])
        end_q = p.q[-1]
    return JointTrajectory(np.concatenate(ts), np.vstack(qs), np.vstack(qds), np.vstack(qdds))
