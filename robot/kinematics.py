"""Serial-link arms in Denavit-Hartenberg form: links, forward kinematics, Jacobians.

Conventions (``shared/reference/robot.md``):

* ``"standard"`` D-H: ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``;
* ``"modified"`` D-H (Craig): ``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``,
  link *i* stores ``a_{i-1}``, ``alpha_{i-1}``;
* ``"mdh-beta"`` (Hayati, the paper's MD-H): ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i) Ry(beta_i)``;
  with every ``beta = 0`` it is the standard convention.

Revolute joints: ``theta = q + offset``; prismatic: ``d = q + offset``.
The chain is ``T = base @ A_1 @ ... @ A_n @ tool``.  Angles are radians,
lengths in whatever unit the D-H table uses.

Forward kinematics is vectorised over leading axes of ``q`` without a Python
loop over poses: the pose is kept as four column vectors of shape ``(3, N)``
and each link multiplies them by its joint screw ``Rz(theta) Tz(d)`` and by a
constant matrix (the links' fixed parts, the base and the tool merged).  The
poses go through in blocks of ``_CHUNK`` (small temporaries), big batches on
all cores (numpy releases the GIL), and ``cos``/``sin`` come from one
vectorised ``tan`` of the half angle.  A single pose multiplies stacked 4x4
matrices instead.

>>> import numpy as np
>>> arm = SerialArm("planar2", [Link(1.0, 0.0), Link(1.0, 0.0)])
>>> np.round(arm.fkine([0.0, np.pi / 2])[:3, 3], 12) + 0.0
array([1., 1., 0.])
>>> arm.fkine(np.zeros((5, 7, 2))).shape
(5, 7, 4, 4)
"""

# Long by design: SerialArm is the one arm class roboticists expect (fkine, jacob0, jacobe, ikine, ...); its link model and thread runner are already apart (dh.py, _threads.py).

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _jit, ik
from ._threads import run_blocks
from .dh import CONVENTIONS, Convention, Link, link_parts
from .errors import ArgumentError, ArgumentTypeError, JointLimitError
from .transforms import check_transform, rpy2tr, tr2rpy

__all__ = [
    "Link",
    "SerialArm",
    "CONVENTIONS",
    "pose_to_xyzrpy",
    "xyzrpy_to_pose",
]

FloatArray = NDArray[np.float64]

_CHUNK = 2048  # poses per block: temporaries stay small (cache, no mmap per array)
_PARALLEL_MIN = 16 * _CHUNK  # below this many poses, one thread
_SMALL = 64  # up to this many poses fkine_all multiplies stacked 4x4 matrices


def _cos_sin(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``cos`` and ``sin`` from one ``tan`` of the half angle.

    ``t = tan(theta / 2)``, ``cos = (1 - t^2) / (1 + t^2)``, ``sin = 2 t / (1 + t^2)``:
    numpy's float64 ``tan`` is vectorised (SIMD) where ``cos``/``sin`` are not,
    so this is several times faster on big arrays, and accurate to about 1 ulp
    (at ``theta = pi``, ``t`` is about 1.6e16 and the formulas still give -1, 1.2e-16).

    >>> c, s = _cos_sin(np.array([0.0, 0.5, np.pi, -2.0]))
    >>> bool(np.allclose(c, np.cos([0.0, 0.5, np.pi, -2.0]), rtol=0, atol=1e-15))
    True
    """
    t = np.tan(0.5 * theta)
    t2 = t * t
    inv = 1.0 / (1.0 + t2)
    return (1.0 - t2) * inv, 2.0 * t * inv


class SerialArm:
    """A serial-link arm: D-H links, a convention, a base and a tool transform.

    Parameters
    ----------
    name : str
        Used in messages.
    links : sequence of Link
    convention : {"standard", "modified", "mdh-beta"}
    base, tool : array_like (4, 4)
        ``T = base @ A_1 ... A_n @ tool``.

    Attributes
    ----------
    n : int
        Number of joints.
    qlim : ndarray (n, 2)
        Joint ranges (read-only).

    Examples
    --------
    >>> arm = SerialArm("rp", [Link(0.0, 0.0, qlim=(-1, 1)), Link(0.0, 0.0, kind="P", qlim=(0, 2))])
    >>> arm.n, arm.qlim.tolist()
    (2, [[-1.0, 1.0], [0.0, 2.0]])
    >>> arm.within_limits([0.5, 3.0])
    False
    """

    def __init__(
        self,
        name: str,
        links: Sequence[Link],
        convention: Convention = "standard",
        base: ArrayLike | None = None,
        tool: ArrayLike | None = None,
    ) -> None:
        self._name = str(name)
        links = tuple(links)
        if not links:
            raise ArgumentError(f"arm {name!r} needs at least one link, got none")
        for i, link in enumerate(links):
            if not isinstance(link, Link):
                raise ArgumentTypeError(f"links[{i}] of arm {name!r} must be a Link, got {type(link).__name__}")
        if convention not in CONVENTIONS:
            raise ArgumentError(f"convention must be one of {CONVENTIONS}, got {convention!r}")
        if convention != "mdh-beta":
            for i, link in enumerate(links):
                if link.beta != 0.0:
                    raise ArgumentError(
                        f"link {i + 1} of arm {name!r} has beta = {link.beta}; beta needs convention='mdh-beta'"
                    )
        self._links = links
        self._convention: str = convention
        base_ = np.eye(4) if base is None else check_transform(base, name="base").copy()
        tool_ = np.eye(4) if tool is None else check_transform(tool, name="tool").copy()
        base_.setflags(write=False)
        tool_.setflags(write=False)
        self._base, self._tool = base_, tool_
        qlim = np.array([link.qlim for link in links], dtype=float)
        qlim.setflags(write=False)
        self._qlim = qlim
        self._build_plan()
        # per-instance memo of what other modules build from this (immutable) arm: the IK solvers
        self._memo: dict[Hashable, Any] = {}

    # ------------------------------------------------------------ properties
    @property
    def name(self) -> str:
        """Arm name."""
        return self._name

    @property
    def links(self) -> tuple[Link, ...]:
        """The links, in order from the base."""
        return self._links

    @property
    def convention(self) -> str:
        """``"standard"``, ``"modified"`` or ``"mdh-beta"``."""
        return self._convention

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self._links)

    @property
    def qlim(self) -> FloatArray:
        """Joint ranges, shape ``(n, 2)``, read-only."""
        return self._qlim

    @property
    def base(self) -> FloatArray:
        """Base transform (read-only)."""
        return self._base

    @property
    def tool(self) -> FloatArray:
        """Tool transform (read-only)."""
        return self._tool

    @property
    def revolute(self) -> NDArray[np.bool_]:
        """Boolean mask of revolute joints, shape ``(n,)``."""
        return np.array([link.revolute for link in self._links])

    def joint_name(self, i: int) -> str:
        """Name of joint ``i`` (0-based) for messages: ``"joint 2 (L)"``."""
        link = self._links[i]
        return f"joint {i + 1} ({link.name})" if link.name else f"joint {i + 1}"

    def replace(self, **changes: Any) -> SerialArm:
        """A new arm with some of ``name, links, convention, base, tool`` changed."""
        kw: dict[str, Any] = {
            "name": self._name,
            "links": self._links,
            "convention": self._convention,
            "base": self._base,
            "tool": self._tool,
        }
        unknown = set(changes) - set(kw)
        if unknown:
            raise ArgumentTypeError(f"SerialArm.replace got unknown fields {sorted(unknown)}, expected some of {sorted(kw)}")
        kw.update(changes)
        return SerialArm(**kw)

    def __repr__(self) -> str:
        kinds = "".join(link.kind for link in self._links)
        return f"SerialArm({self._name!r}, {kinds}, convention={self._convention!r})"

    # ---------------------------------------------------------- chain plan
    def _build_plan(self) -> None:
        parts = [link_parts(link, self._convention) for link in self._links]
        n = self.n
        # fast plan: M_0 J_1 M_1 ... J_n M_n with M_0 = base L_1, M_i = R_i L_{i+1}, M_n = R_n tool
        consts = [self._base @ parts[0][0]]
        consts += [parts[i][1] @ parts[i + 1][0] for i in range(n - 1)]
        consts.append(parts[-1][1] @ self._tool)
        self._consts = [np.ascontiguousarray(M) for M in consts]
        self._stacked = np.array(consts[1:])
        self._parts = parts
        self._lefts = np.array([p[0] for p in parts])
        self._rights = np.array([p[1] for p in parts])
        rev = np.array([link.revolute for link in self._links])
        self._rev = rev
        self._offset = np.array([link.offset for link in self._links])
        # constant d of revolute links and constant theta of prismatic ones
        self._dconst = np.array([link.d if link.revolute else 0.0 for link in self._links])
        self._thconst = np.array([0.0 if link.revolute else link.theta for link in self._links])
        # the same plan as contiguous arrays for the compiled kernels (robot._kernels)
        self._chain = (
            np.ascontiguousarray(consts[0][:3]),
            np.ascontiguousarray(np.array(consts[1:])[:, :3]),
            rev.astype(float),
            np.ascontiguousarray(self._offset, dtype=float),
            np.ascontiguousarray(self._dconst, dtype=float),
            np.ascontiguousarray(self._thconst, dtype=float),
        )

    # ------------------------------------------------------------ validation
    def _q(self, q: ArrayLike, name: str = "q") -> FloatArray:
        try:
            qa = np.asarray(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ArgumentTypeError(f"{name} must be an array of numbers, got {type(q).__name__}") from exc
        if qa.ndim == 0 or qa.shape[-1] != self.n:
            raise ArgumentError(f"{name} must have shape (..., {self.n}) for arm {self._name!r}, got {qa.shape}")
        return qa

    # ---------------------------------------------------- forward kinematics
    def _screw(self, qT: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """cos(theta), sin(theta), d for joint-major ``qT`` of shape ``(n, B)``."""
        v = qT + self._offset[:, None]
        theta = np.where(self._rev[:, None], v, self._thconst[:, None])
        d = np.where(self._rev[:, None], self._dconst[:, None], v)
        c, s = _cos_sin(theta)
        return c, s, d

    @staticmethod
    def _mul_const(W: FloatArray, M: FloatArray) -> None:
        """``W <- W @ M`` for poses stored as columns ``W[j]`` of shape ``(3, B)``."""
        B = W.shape[2]
        W3 = W[:3].reshape(3, 3 * B)
        t = M[:3, 3]
        if np.any(t != 0.0):
            W[3] += (t @ W3).reshape(3, B)
        R = M[:3, :3]
        if not np.array_equal(R, np.eye(3)):
            W[:3] = (R.T @ W3).reshape(3, 3, B)

    @staticmethod
    def _mul_joint(W: FloatArray, c: FloatArray, s: FloatArray, d: FloatArray) -> None:
        """``W <- W @ Rz(theta) @ Tz(d)``."""
        c0 = W[0] * c
        c0 += W[1] * s
        c1 = W[1] * c
        c1 -= W[0] * s
        W[0] = c0
        W[1] = c1
        W[3] += W[2] * d

    def _start(self, M: FloatArray, B: int) -> FloatArray:
        W = np.empty((4, 3, B))
        W[:] = M[:3, :].T[:, :, None]
        return W

    @staticmethod
    def _store(W: FloatArray, out: FloatArray) -> None:
        out[..., :3, :] = W.transpose(2, 1, 0)
        out[..., 3, :3] = 0.0
        out[..., 3, 3] = 1.0

    def _fk_block(self, qT: FloatArray, out: FloatArray) -> None:
        c, s, d = self._screw(qT)
        W = self._start(self._consts[0], qT.shape[1])
        for i in range(self.n):
            self._mul_joint(W, c[i], s[i], d[i])
            self._mul_const(W, self._consts[i + 1])
        self._store(W, out)

    def _fk_single(self, q: FloatArray) -> FloatArray:
        """One pose: ``M_0 (J_1 M_1) ... (J_n M_n)`` with all ``J_i M_i`` built at once."""
        v = q + self._offset
        theta = np.where(self._rev, v, self._thconst)
        c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
        d = np.where(self._rev, self._dconst, v)[:, None]
        M = self._stacked  # (n, 4, 4): M_1 ... M_n
        JM = np.empty_like(M)
        JM[:, 0] = c * M[:, 0] - s * M[:, 1]
        JM[:, 1] = s * M[:, 0] + c * M[:, 1]
        JM[:, 2] = M[:, 2] + d * M[:, 3]
        JM[:, 3] = M[:, 3]
        T = self._consts[0]
        for i in range(self.n):
            T = T.dot(JM[i])  # ndarray.dot is about twice as fast as @ on 4x4
        return T

    def _blocks(self, N: int, work: Any, min_parallel: int = _PARALLEL_MIN, chunk: int = _CHUNK) -> None:
        """``work(lo, hi)`` over blocks of ``chunk`` poses, threaded from ``min_parallel`` (:func:`robot._threads.run_blocks`)."""
        run_blocks(N, work, min_parallel, chunk)

    def fkine(self, q: ArrayLike) -> FloatArray:
        """Pose of the tool, ``base @ A_1(q_1) ... A_n(q_n) @ tool``.

        Parameters
        ----------
        q : array_like, shape (n,) or (..., n)
            Joint values (radians for revolute joints).

        Returns
        -------
        ndarray, shape (4, 4) or (..., 4, 4)

        Examples
        --------
        >>> arm = SerialArm("planar2", [Link(1.0, 0.0), Link(1.0, 0.0)])
        >>> q = np.random.default_rng(1).uniform(-3, 3, (100, 2))
        >>> bool(np.allclose(arm.fkine(q)[7], arm.fkine(q[7])))
        True
        """
        qa = self._q(q)
        if _jit.compiled():
            flat = np.ascontiguousarray(qa.reshape(-1, self.n))
            out = np.empty((flat.shape[0], 4, 4))
            chain = self._chain
            if flat.shape[0] < _PARALLEL_MIN:
                _jit.kernels().fk_batch(flat, *chain, out)
            else:  # the kernel releases the GIL: one share of the poses per core
                self._blocks(flat.shape[0], lambda lo, hi: _jit.kernels().fk_batch(flat[lo:hi], *chain, out[lo:hi]))
            return out.reshape(qa.shape[:-1] + (4, 4))
        if qa.ndim == 1:
            return self._fk_single(qa)
        lead = qa.shape[:-1]
        flat = qa.reshape(-1, self.n)
        N = flat.shape[0]
        out = np.empty((N, 4, 4))

        def work(lo: int, hi: int) -> None:
            self._fk_block(np.ascontiguousarray(flat[lo:hi].T), out[lo:hi])

        self._blocks(N, work)
        return out.reshape(lead + (4, 4))

    def _fk_all_small(self, flat: FloatArray) -> FloatArray:
        """Frames for a few poses: link matrices stacked, then chained with matmul."""
        N, n = flat.shape
        v = flat + self._offset
        theta = np.where(self._rev, v, self._thconst)
        c, s = _cos_sin(theta)
        J = np.zeros((N, n, 4, 4))
        J[..., 0, 0] = c
        J[..., 1, 1] = c
        J[..., 0, 1] = -s
        J[..., 1, 0] = s
        J[..., 2, 2] = 1.0
        J[..., 3, 3] = 1.0
        J[..., 2, 3] = np.where(self._rev, self._dconst, v)
        A = self._lefts @ J @ self._rights
        out = np.empty((N, n + 1, 4, 4))
        out[:, 0] = self._base
        for i in range(n):
            out[:, i + 1] = out[:, i] @ A[:, i]
        return out

    def fkine_all(self, q: ArrayLike) -> FloatArray:
        """Frames of every link: ``base``, ``base @ A_1``, ..., ``base @ A_1 ... A_n``.

        The tool transform is *not* applied to the last frame (``fkine`` is
        ``fkine_all(q)[..., -1, :, :] @ tool``).

        Returns
        -------
        ndarray, shape (..., n + 1, 4, 4)

        Examples
        --------
        >>> arm = SerialArm("planar2", [Link(1.0, 0.0), Link(1.0, 0.0)])
        >>> F = arm.fkine_all([0.0, 0.0])
        >>> F.shape, F[:, 0, 3].tolist()
        ((3, 4, 4), [0.0, 1.0, 2.0])
        """
        qa = self._q(q)
        lead = qa.shape[:-1]
        flat = qa.reshape(-1, self.n)
        N = flat.shape[0]
        if N <= _SMALL:
            return self._fk_all_small(flat).reshape(lead + (self.n + 1, 4, 4))
        out = np.empty((N, self.n + 1, 4, 4))

        def work(lo: int, hi: int) -> None:
            qT = np.ascontiguousarray(flat[lo:hi].T)
            c, s, d = self._screw(qT)
            W = self._start(self._base, hi - lo)
            self._store(W, out[lo:hi, 0])
            for i, (left, right) in enumerate(self._parts):
                self._mul_const(W, left)
                self._mul_joint(W, c[i], s[i], d[i])
                self._mul_const(W, right)
                self._store(W, out[lo:hi, i + 1])

        self._blocks(N, work)
        return out.reshape(lead + (self.n + 1, 4, 4))

    # ----------------------------------------------------------- Jacobians
    def jacob0(self, q: ArrayLike) -> FloatArray:
        """Geometric Jacobian in the base frame, rows ``(vx, vy, vz, wx, wy, wz)``.

        The velocity is that of the tool centre point.  Shape ``(6, n)`` or
        ``(..., 6, n)``.

        Examples
        --------
        >>> arm = SerialArm("planar2", [Link(1.0, 0.0), Link(1.0, 0.0)])
        >>> np.round(arm.jacob0([0.0, 0.0]), 12) + 0.0
        array([[0., 0.],
               [2., 1.],
               [0., 0.],
               [0., 0.],
               [0., 0.],
               [1., 1.]])
        """
        qa = self._q(q)
        if _jit.compiled():
            flat = np.ascontiguousarray(qa.reshape(-1, self.n))
            out = np.empty((flat.shape[0], 6, self.n))
            _jit.kernels().jacob0_batch(flat, *self._chain, out)
            return out.reshape(qa.shape[:-1] + (6, self.n))
        F = self.fkine_all(qa)
        pe = (F[..., -1, :, :] @ self._tool)[..., :3, 3]
        axes = F[..., 1:, :, :] if self._convention == "modified" else F[..., :-1, :, :]
        z = axes[..., :3, 2]  # (..., n, 3): joint axes
        r = pe[..., None, :] - axes[..., :3, 3]  # from a point on each axis to the tool centre
        zx, zy, zz = z[..., 0], z[..., 1], z[..., 2]
        rx, ry, rz = r[..., 0], r[..., 1], r[..., 2]
        J = np.empty(qa.shape[:-1] + (6, self.n))
        J[..., 0, :] = zy * rz - zz * ry
        J[..., 1, :] = zz * rx - zx * rz
        J[..., 2, :] = zx * ry - zy * rx
        J[..., 3:, :] = np.swapaxes(z, -1, -2)
        if not self._rev.all():
            pris = ~self._rev
            J[..., :3, pris] = J[..., 3:, pris]
            J[..., 3:, pris] = 0.0
        return J

    def jacobe(self, q: ArrayLike) -> FloatArray:
        """Geometric Jacobian expressed in the tool frame, shape ``(..., 6, n)``."""
        qa = self._q(q)
        J = self.jacob0(qa)
        Rt = np.swapaxes(self.fkine(qa)[..., :3, :3], -1, -2)
        return np.concatenate([Rt @ J[..., :3, :], Rt @ J[..., 3:, :]], axis=-2)

    def manipulability(self, q: ArrayLike, axes: Literal["all", "trans", "rot"] = "all") -> FloatArray | float:
        """Yoshikawa's manipulability ``sqrt(det(J J^T))``.

        Computed as the product of the singular values of ``J`` (rows chosen by
        ``axes``), which equals ``sqrt(det(J J^T))`` for ``n >= rows`` and
        ``sqrt(det(J^T J))`` for arms with fewer joints (the SCARA).  Units mix
        length and angle, so compare values of one arm only.

        Examples
        --------
        >>> arm = SerialArm("planar2", [Link(1.0, 0.0), Link(1.0, 0.0)])
        >>> round(float(arm.manipulability([0.0, np.pi / 2], axes="trans")), 12)
        1.0
        >>> float(arm.manipulability([0.0, 0.0], axes="trans")) < 1e-12
        True
        """
        sv = self._singular_values(q, axes)
        m = np.prod(sv, axis=-1)
        return float(m) if np.ndim(m) == 0 else m

    def _singular_values(self, q: ArrayLike, axes: str) -> FloatArray:
        rows = {"all": slice(0, 6), "trans": slice(0, 3), "rot": slice(3, 6)}
        if axes not in rows:
            raise ArgumentError(f"axes must be 'all', 'trans' or 'rot', got {axes!r}")
        J = self.jacob0(q)[..., rows[axes], :]
        return np.linalg.svd(J, compute_uv=False)

    def is_singular(self, q: ArrayLike, tol: float = 1e-6, axes: Literal["all", "trans", "rot"] = "all") -> Any:
        """True where the Jacobian loses rank: ``sigma_min / sigma_max < tol``.

        Examples
        --------
        >>> arm = SerialArm("planar2", [Link(1.0, 0.0), Link(1.0, 0.0)])
        >>> arm.is_singular([0.3, 0.0], axes="trans"), arm.is_singular([0.3, 1.0], axes="trans")
        (True, False)
        """
        sv = self._singular_values(q, axes)
        ratio = sv[..., -1] / np.maximum(sv[..., 0], np.finfo(float).tiny)
        out = ratio < tol
        return bool(out) if np.ndim(out) == 0 else out

    # --------------------------------------------------------------- limits
    def within_limits(self, q: ArrayLike, tol: float = 1e-9) -> Any:
        """True where every joint is inside its range (``tol`` slack).  Batched."""
        qa = self._q(q)
        ok = np.all((qa >= self._qlim[:, 0] - tol) & (qa <= self._qlim[:, 1] + tol), axis=-1)
        return bool(ok) if np.ndim(ok) == 0 else ok

    def check_limits(self, q: ArrayLike, tol: float = 1e-9) -> None:
        """Raise :class:`JointLimitError` for the first joint out of range.

        Examples
        --------
        >>> arm = SerialArm("rp", [Link(0.0, 0.0, qlim=(-1, 1)), Link(0.0, 0.0, kind="P", qlim=(0, 2))])
        >>> arm.check_limits([0.0, 2.5])
        Traceback (most recent call last):
        ...
        robot.errors.JointLimitError: rp joint 2 = 2.5 is outside its range [0, 2]
        """
        qa = self._q(q)
        bad = (qa < self._qlim[:, 0] - tol) | (qa > self._qlim[:, 1] + tol)
        if not np.any(bad):
            return
        idx = np.argwhere(bad)[0]
        j = int(idx[-1])
        where = f" (pose {tuple(int(k) for k in idx[:-1])})" if qa.ndim > 1 else ""
        raise JointLimitError(f"{self._name} {self.joint_name(j)} = {self.format_joint(j, float(qa[tuple(idx)]))}"
                              f" is outside its range {self.format_range(j)}{where}")

    def format_joint(self, j: int, value: float) -> str:
        """A joint value for messages: degrees for revolute joints."""
        if self._links[j].revolute:
            return f"{math.degrees(value):.6g} deg ({value:.6g} rad)"
        return f"{value:.6g}"

    def format_range(self, j: int) -> str:
        """Joint range for messages: degrees for revolute joints."""
        lo, hi = self._qlim[j]
        if self._links[j].revolute:
            return f"[{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] deg"
        return f"[{lo:.6g}, {hi:.6g}]"

    # ---------------------------------------------------- inverse kinematics
    def ikine(self, T: ArrayLike, q0: ArrayLike | None = None) -> FloatArray:
        """One joint solution reaching pose ``T``, within the joint limits.

        Closed form when the arm has one (SCARA, spherical-wrist 6R), the
        solution nearest ``q0`` (default zeros); otherwise Levenberg-Marquardt
        from ``q0``.  Raises :class:`~robot.errors.UnreachableError`.
        ``T`` may be a stack ``(..., 4, 4)``: the result is then ``(..., n)``.
        See :mod:`robot.ik`.
        """
        return ik.ikine(self, T, q0)

    def ikine_all(self, T: ArrayLike, q0: ArrayLike | None = None) -> FloatArray:
        """All closed-form solutions ``(k, n)`` within limits, nearest ``q0`` first.

        Raises :class:`NotImplementedError` for arms without a closed form and
        :class:`~robot.errors.UnreachableError` when ``k`` would be 0.
        """
        return ik.ikine_all(self, T, q0)

    def ikine_LM(self, T: ArrayLike, q0: ArrayLike | None = None, **options: Any) -> FloatArray:
        """Numerical inverse kinematics (Levenberg-Marquardt) for any arm.

        Options are those of :func:`robot.ik.ikine_LM`.
        """
        return ik.ikine_LM(self, T, q0, **options)

    @property
    def has_closed_form(self) -> bool:
        """True when :meth:`ikine_all` has an analytic solver for this arm."""
        return ik.closed_form_solver(self) is not None


# ------------------------------------------------------------ pose helpers
def pose_to_xyzrpy(T: ArrayLike) -> FloatArray:
    """Position and RPY angles ``(..., 6)`` = ``(x, y, z, roll, pitch, yaw)`` of poses.

    >>> p = pose_to_xyzrpy(xyzrpy_to_pose([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]))
    >>> np.round(p, 12).tolist()
    [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]
    """
    Ta = np.asarray(T, dtype=float)
    if Ta.ndim < 2 or Ta.shape[-2:] != (4, 4):
        raise ArgumentError(f"T must have shape (..., 4, 4), got {Ta.shape}")
    return np.concatenate([Ta[..., :3, 3], tr2rpy(Ta)], axis=-1)


def xyzrpy_to_pose(p: ArrayLike) -> FloatArray:
    """Poses ``(..., 4, 4)`` from ``(..., 6)`` = ``(x, y, z, roll, pitch, yaw)``.

    >>> xyzrpy_to_pose(np.zeros((3, 6))).shape
    (3, 4, 4)
    """
    pa = np.asarray(p, dtype=float)
    if pa.ndim < 1 or pa.shape[-1] != 6:
        raise ArgumentError(f"p must have shape (..., 6) = (x, y, z, roll, pitch, yaw), got {pa.shape}")
    T = rpy2tr(pa[..., 3:])
    T[..., :3, 3] = pa[..., :3]
    return T

