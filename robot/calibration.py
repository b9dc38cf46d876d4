"""Kinematic calibration from measured point-to-point distances.

The distance-error model
------------------------
For two joint configurations ``q_i, q_j`` the tool centre is at ``p_i``,
``p_j`` and their nominal distance is ``D = |p_i - p_j|``.  To first order a
small error ``dphi`` in the kinematic parameters changes it by

    ``dD = u^T (dp_i/dphi - dp_j/dphi) dphi``,  ``u = (p_i - p_j) / D``,

so the difference between measured and nominal distances is *linear* in the
parameter errors.  Stacking one row per measured pair gives ``r = G dphi``;
:func:`identify` solves it by least squares (``numpy.linalg.lstsq`` on
column-scaled ``G``) and iterates Gauss-Newton on the exact distances until
the step vanishes.  ``dp/dphi`` is taken by central differences of the
vectorised forward kinematics, which keeps the code independent of the D-H
convention.

What distances can identify
---------------------------
A distance does not change when every measured point is moved rigidly, so
nothing that acts as a rigid motion of the whole arm is observable: the
base-frame parameters, in D-H terms ``offset1`` (rotation about axis 1) and
``d1`` (translation along it).  Others are only observable in combination:
with standard D-H at the *parallel* axes 2 and 3 of the HP6 ``d2`` and ``d3``
both translate along the same direction; with the tool centre on the last
axis ``offset6`` and ``alpha6`` do not move it at all, and at the HP6's
spherical wrist ``d5`` and ``offset5`` turn out to be combinations of the
wrist parameters kept before them.  :func:`identifiable`
therefore keeps, in order, each parameter whose column of ``G`` is not
(numerically) a combination of the columns kept before it -- a rank-revealing
Gram-Schmidt pass on the unit-scaled columns -- and :func:`identify` uses that
subset unless told otherwise.  Data can also lose parameters that the
structure keeps: too few pairs, or joints that never move.  :func:`identify`
compares what the data determine with :func:`structurally_identifiable`
(what distances can ever identify on this arm), reports the ``rank``,
``condition`` and ``unidentified`` parameters in its result and warns with
:class:`~robot.errors.CalibrationWarning` (raises with ``strict=True``) when
they differ, since the fit then looks perfect while the identified values
absorb the others' errors.  The lost base parameters are why absolute
positioning error after a distance calibration still contains whatever base
error there was; :func:`positioning_error` can remove the best rigid fit to
show the part the calibration can correct.

Parameters are named ``"a2"``, ``"alpha3"``, ``"d4"``, ``"offset1"``,
``"beta2"`` (1-based link numbers; ``offset`` is the joint zero offset, an
angle for revolute joints, a length for prismatic ones).  ``beta`` errors need
the ``"mdh-beta"`` convention, which :func:`perturb` switches to (beta = 0
gives the standard convention, so nothing else changes): that is the paper's
remedy for the jumps of D-H parameters at nearly parallel axes.

>>> import numpy as np
>>> from robot.arms import hp6
>>> nominal = hp6()
>>> rng = np.random.default_rng(0)
>>> true = perturb(nominal, {"a2": 0.5, "alpha3": 0.002, "offset2": -0.001})
>>> pairs = random_pairs(nominal, 60, rng)
>>> dist = simulate_measurements(true, pairs, noise_std=0.0, rng=rng)
>>> result = identify(nominal, pairs, dist)
>>> {k: round(result.errors[k], 9) for k in ("a2", "alpha3", "offset2")}
{'a2': 0.5, 'alpha3': 0.002, 'offset2': -0.001}
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import CalibrationError, CalibrationWarning
from .kinematics import Link, SerialArm  # noqa: F401 -- the doctests use Link

__all__ = [
    "CalibrationResult",
    "parameter_names",
    "parameter_values",
    "perturb",
    "random_pairs",
    "pair_distances",
    "simulate_measurements",
    "identification_jacobian",
    "identifiable",
    "structurally_identifiable",
    "identify",
    "positioning_error",
]

FloatArray = NDArray[np.float64]
_FIELDS = ("a", "alpha", "d", "offset", "beta")


def _split(name: str, arm: SerialArm) -> tuple[int, str]:
    for f in sorted(_FIELDS, key=len, reverse=True):
        if name.startswith(f) and name[len(f):].isdigit():
            i = int(name[len(f):]) - 1
            if not 0 <= i < arm.n:
                raise CalibrationError(f"parameter {name!r}: link {i + 1} does not exist, arm {arm.name!r} has {arm.n}")
            if f == "d" and not arm.links[i].revolute:
                raise CalibrationError(f"parameter {name!r}: link {i + 1} is prismatic, its d error is 'offset{i + 1}'")
            return i, f
    raise CalibrationError(
        f"unknown parameter {name!r}, expected one of {'/'.join(_FIELDS)} followed by a link number, e.g. 'a2'"
    )


def parameter_names(arm: SerialArm, beta: bool | None = None) -> list[str]:
    """All kinematic parameter names of ``arm`` in chain order.

    ``beta`` parameters are included for ``"mdh-beta"`` arms, or when
    ``beta=True``.

    >>> parameter_names(SerialArm("p", [Link(1.0, 0.0), Link(1.0, 0.0, kind="P")]))
    ['a1', 'alpha1', 'd1', 'offset1', 'a2', 'alpha2', 'offset2']
    """
    use_beta = arm.convention == "mdh-beta" if beta is None else beta
    names = []
    for i, link in enumerate(arm.links):
        for f in _FIELDS:
            if f == "d" and not link.revolute:
                continue
            if f == "beta" and not use_beta:
                continue
            names.append(f"{f}{i + 1}")
    return names


def parameter_values(arm: SerialArm, params: Sequence[str]) -> FloatArray:
    """Current values of the named parameters."""
    out = []
    for name in params:
        i, f = _split(name, arm)
        out.append(getattr(arm.links[i], f))
    return np.array(out)


def perturb(arm: SerialArm, errors: Mapping[str, float]) -> SerialArm:
    """A copy of ``arm`` with parameter errors added, e.g. ``{"a2": 0.3, "beta2": 1e-3}``.

    Switches to the ``"mdh-beta"`` convention when a ``beta`` becomes non-zero.

    >>> from robot.arms import hp6
    >>> perturb(hp6(), {"beta2": 0.001}).convention
    'mdh-beta'
    """
    links = list(arm.links)
    for name, value in errors.items():
        i, f = _split(name, arm)
        v = float(value)
        if not math.isfinite(v):
            raise CalibrationError(f"error of {name!r} must be finite, got {value!r}")
        links[i] = links[i].replace(**{f: getattr(links[i], f) + v})
    convention = arm.convention
    if any(link.beta != 0.0 for link in links):
        if convention == "modified":
            raise CalibrationError(f"arm {arm.name!r} uses modified D-H; beta errors need standard or 'mdh-beta'")
        convention = "mdh-beta"
    return arm.replace(links=links, convention=convention)


def random_pairs(arm: SerialArm, m: int, rng: np.random.Generator, margin: float = 0.1) -> FloatArray:
    """``m`` random pairs of configurations ``(m, 2, n)`` inside the joint ranges.

    Each range is shrunk by ``margin`` of its width at both ends; infinite
    ranges are taken as ``[-pi, pi]``.
    """
    lo = np.where(np.isfinite(arm.qlim[:, 0]), arm.qlim[:, 0], -math.pi)
    hi = np.where(np.isfinite(arm.qlim[:, 1]), arm.qlim[:, 1], math.pi)
    w = hi - lo
    return rng.uniform(lo + margin * w, hi - margin * w, size=(m, 2, arm.n))


def _check_pairs(arm: SerialArm, q_pairs: ArrayLike) -> FloatArray:
    qp = np.asarray(q_pairs, dtype=float)
    if qp.ndim != 3 or qp.shape[1:] != (2, arm.n):
        raise CalibrationError(f"q_pairs must have shape (m, 2, {arm.n}) for arm {arm.name!r}, got {qp.shape}")
    return qp


def pair_distances(arm: SerialArm, q_pairs: ArrayLike) -> FloatArray:
    """Distances ``(m,)`` between the tool centres of each pair of configurations."""
    qp = _check_pairs(arm, q_pairs)
    p = arm.fkine(qp)[..., :3, 3]
    return np.linalg.norm(p[:, 0] - p[:, 1], axis=-1)


def simulate_measurements(
    true_arm: SerialArm, q_pairs: ArrayLike, noise_std: float = 0.0, rng: np.random.Generator | None = None
) -> FloatArray:
    """Distances the ``true_arm`` would produce, plus Gaussian noise of ``noise_std``.

    >>> arm = SerialArm("planar2", [Link(1.0, 0.0), Link(1.0, 0.0)])
    >>> simulate_measurements(arm, [[[0.0, 0.0], [np.pi, 0.0]]]).round(12).tolist()
    [4.0]
    """
    d = pair_distances(true_arm, q_pairs)
    if noise_std < 0 or not math.isfinite(noise_std):
        raise CalibrationError(f"noise_std must be a finite value >= 0, got {noise_std}")
    if noise_std > 0:
        if rng is None:
            raise CalibrationError("noise_std > 0 needs a random generator rng (np.random.default_rng(seed))")
        d = d + rng.normal(0.0, noise_std, size=d.shape)
    return d


def _step(name: str, arm: SerialArm) -> float:
    i, f = _split(name, arm)
    if f in ("alpha", "beta") or (f == "offset" and arm.links[i].revolute):
        return 1e-6
    scale = max(1.0, max(abs(link.a) + abs(link.d) for link in arm.links))
    return 1e-6 * scale


def identification_jacobian(arm: SerialArm, q_pairs: ArrayLike, params: Sequence[str]) -> FloatArray:
    """``G`` with ``G[k, j] = d D_k / d params[j]`` (central differences), shape ``(m, len(params))``.

    Uses the distance-error model: ``dD = u^T (dp_i - dp_j)``.
    """
    qp = _check_pairs(arm, q_pairs)
    p = arm.fkine(qp)[..., :3, 3]
    diff = p[:, 0] - p[:, 1]
    D = np.linalg.norm(diff, axis=-1)
    if np.any(D < 1e-12):
        k = int(np.argmin(D))
        raise CalibrationError(f"pair {k} has coincident points (distance {D[k]:.3g}); it carries no information")
    u = diff / D[:, None]
    G = np.empty((qp.shape[0], len(params)))
    for j, name in enumerate(params):
        h = _step(name, arm)
        pp = perturb(arm, {name: h}).fkine(qp)[..., :3, 3]
        pm = perturb(arm, {name: -h}).fkine(qp)[..., :3, 3]
        dp = (pp - pm) / (2 * h)
        G[:, j] = np.einsum("ki,ki->k", u, dp[:, 0] - dp[:, 1])
    return G


def identifiable(
    arm: SerialArm, q_pairs: ArrayLike, params: Sequence[str] | None = None, tol: float = 1e-6
) -> list[str]:
    """The parameters, in the given order, that the distances can identify.

    A parameter is kept when its unit-scaled column of the identification
    Jacobian has a component of relative size ``> tol`` orthogonal to the
    columns kept before it.

    >>> from robot.arms import hp6
    >>> arm = hp6()
    >>> kept = identifiable(arm, random_pairs(arm, 80, np.random.default_rng(1)))
    >>> [p for p in parameter_names(arm) if p not in kept]
    ['d1', 'offset1', 'd3', 'd5', 'offset5', 'alpha6', 'offset6']
    """
    names = list(parameter_names(arm) if params is None else params)
    G = identification_jacobian(arm, q_pairs, names)
    norms = np.linalg.norm(G, axis=0)
    scale = max(float(norms.max(initial=0.0)), 1e-300)
    basis: list[FloatArray] = []
    kept = []
    for j, name in enumerate(names):
        if norms[j] <= tol * scale:
            continue
        v = G[:, j] / norms[j]
        for b in basis:  # twice is enough (Kahan)
            v = v - (b @ v) * b
        for b in basis:
            v = v - (b @ v) * b
        r = float(np.linalg.norm(v))
        if r > tol:
            basis.append(v / r)
            kept.append(name)
    return kept


def _arm_key(arm: SerialArm) -> tuple:
    return (arm.convention, arm.links, arm.base.tobytes(), arm.tool.tobytes())


@lru_cache(maxsize=32)
def _structural(key: tuple, arm: SerialArm, tol: float) -> tuple[str, ...]:
    pairs = random_pairs(arm, 8 * len(parameter_names(arm)), np.random.default_rng(20240917))
    return tuple(identifiable(arm, pairs, tol=tol))


def structurally_identifiable(arm: SerialArm, params: Sequence[str] | None = None, tol: float = 1e-6) -> list[str]:
    """The parameters that distance measurements can identify for this arm at all.

    :func:`identifiable` over many random pairs spread over the whole joint
    ranges (a fixed generic sample): what is lost there is lost to the arm's
    structure (base frame, parallel axes, wrist), not to the data.  Given
    ``params``, the subset of them, in their order, identifiable together.

    >>> from robot.arms import hp6
    >>> arm = hp6()
    >>> [p for p in parameter_names(arm) if p not in structurally_identifiable(arm)]
    ['d1', 'offset1', 'd3', 'd5', 'offset5', 'alpha6', 'offset6']
    """
    if params is None:
        return list(_structural(_arm_key(arm), arm, tol))
    names = list(params)
    pairs = random_pairs(arm, 8 * max(len(names), 1), np.random.default_rng(20240917))
    return identifiable(arm, pairs, names, tol=tol)


@dataclass(frozen=True)
class CalibrationResult:
    """What :func:`identify` found.

    Attributes
    ----------
    errors : dict
        Identified parameter errors (true minus nominal), by name.
    arm : SerialArm
        The nominal arm corrected by ``errors``.
    params : list of str
        The identified parameters, in order.
    rms_before, rms_after : float
        RMS of measured minus model distances before and after.
    iterations : int
        Gauss-Newton iterations run.
    condition : float
        Condition number of the column-scaled identification Jacobian.
    converged : bool
        True when the last step changed the model distances by less than
        ``tol`` (relative); False when ``max_iter`` ran out first.
    rank : int
        Numerical rank of the identification Jacobian of the data for the
        requested parameters (relative singular value ``rank_tol``).
    unidentified : list of str
        Requested parameters the data do not determine.  With
        ``params=None`` the request is every structurally identifiable
        parameter (:func:`structurally_identifiable`): an empty list means
        the data identify all that distances can.
    history : list of float
        RMS residual before the first and after every iteration.
    """

    errors: dict[str, float]
    arm: SerialArm
    params: list[str]
    rms_before: float
    rms_after: float
    iterations: int
    condition: float
    converged: bool = False
    rank: int = 0
    unidentified: list[str] = field(default_factory=list)
    history: list[float] = field(default_factory=list)


def identify(
    arm: SerialArm,
    q_pairs: ArrayLike,
    measured_distances: ArrayLike,
    params: Sequence[str] | None = None,
    *,
    max_iter: int = 20,
    tol: float = 1e-10,
    rank_tol: float = 1e-6,
    strict: bool = False,
) -> CalibrationResult:
    """Identify kinematic parameter errors from measured distances (Gauss-Newton).

    Parameters
    ----------
    arm : SerialArm
        The nominal model.
    q_pairs : array_like (m, 2, n)
        Commanded configurations of each measured pair.
    measured_distances : array_like (m,)
        Measured distances between the tool centres of each pair.
    params : sequence of str, optional
        Parameters to identify.  Default: every parameter distances can
        identify for this arm (:func:`structurally_identifiable`), of which
        the data's :func:`identifiable` subset is solved for.
    max_iter : int
        Most Gauss-Newton iterations.
    tol : float
        Converged when a step changes the model distances by less than
        ``tol`` times their RMS (the result then has ``converged=True``).
    rank_tol : float
        Relative singular value below which a direction counts as not
        identified.
    strict : bool
        Raise :class:`~robot.errors.CalibrationError` instead of warning
        when the data do not determine the parameters (explicit ``params``
        that the data cannot separate always raise).

    Warns
    -----
    CalibrationWarning
        When the data determine only some of the requested parameters (too
        few pairs, or joints that never move): the result lists them in
        ``unidentified`` and its ``rank``; the identified values then absorb
        the errors of the others, however small the residual.  Also when
        there are no more distances than parameters, so the residual cannot
        reveal a wrong model.

    Raises
    ------
    CalibrationError
        Bad shapes; explicit ``params`` that the distances do not depend on
        or cannot separate; or, with ``strict=True``, any case that warns.

    Returns
    -------
    CalibrationResult
    """
    # Long by design: the identification's one Levenberg-Marquardt loop: residuals, Jacobian, damping and the stop rules share every array.
    qp = _check_pairs(arm, q_pairs)
    m = qp.shape[0]
    meas = np.asarray(measured_distances, dtype=float)
    if meas.shape != (m,):
        raise CalibrationError(f"measured_distances must have shape ({m},), got {meas.shape}")
    wanted = structurally_identifiable(arm, tol=rank_tol) if params is None else list(params)
    for name in wanted:
        _split(name, arm)
    if params is not None and len(wanted) > m:
        raise CalibrationError(f"{len(wanted)} parameters need at least as many distances, got {m}")
    names = identifiable(arm, qp, wanted, tol=rank_tol)
    if params is not None:
        G0 = identification_jacobian(arm, qp, wanted)
        norms0 = np.linalg.norm(G0, axis=0)
        flat = norms0 <= rank_tol * max(float(norms0.max(initial=0.0)), 1e-300)
        if np.any(flat):
            bad = [n for n, f in zip(wanted, flat) if f]
            raise CalibrationError(f"distances do not depend on {bad}; drop them (see identifiable())")
    unidentified = [p for p in wanted if p not in names]
    if params is not None and unidentified:
        raise CalibrationError(
            f"parameters {wanted} are not identifiable from these distances (rank {len(names)}); "
            f"not identified: {unidentified}; use identifiable() or more varied poses"
        )
    problems = []
    if unidentified:
        problems.append(
            f"the {m} distances determine only {len(names)} of the {len(wanted)} requested parameters of "
            f"{arm.name} (rank {len(names)}); not identified: {unidentified}. The identified values absorb "
            "the errors of these, however small the residual: measure more pairs spread over every joint"
        )
    if names and m <= len(names):
        problems.append(
            f"{m} distances for {len(names)} parameters leave no redundancy: the fit is exact whatever "
            "the model error, so the residual proves nothing"
        )
    if problems and strict:
        raise CalibrationError("; ".join(problems))
    for text in problems:
        warnings.warn(text, CalibrationWarning, stacklevel=2)
    errors = np.zeros(len(names))
    current = arm
    r = meas - pair_distances(current, qp)
    rms_before = float(np.sqrt(np.mean(r**2)))
    history = [rms_before]
    cond = math.inf
    it = 0
    converged = False
    scale = float(np.sqrt(np.mean(meas**2))) or 1.0
    for it in range(1, max_iter + 1):
        if not names:
            converged = True
            break
        G = identification_jacobian(current, qp, names)
        norms = np.linalg.norm(G, axis=0)
        Gs = G / norms
        sv = np.linalg.svd(Gs, compute_uv=False)
        cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
        if sv[-1] < rank_tol * sv[0]:  # identifiable() kept them, so only a drifting model gets here
            raise CalibrationError(
                f"parameters {names} are not identifiable from these distances "
                f"(condition {cond:.3g}); use identifiable() or more varied poses"
            )
        scaled = np.linalg.lstsq(Gs, r, rcond=None)[0]
        step = scaled / norms
        errors = errors + step
        current = perturb(arm, dict(zip(names, errors)))
        r = meas - pair_distances(current, qp)
        history.append(float(np.sqrt(np.mean(r**2))))
        change = float(np.sqrt(np.mean((Gs @ scaled) ** 2)))  # RMS change of the model distances
        if change <= tol * scale:
            converged = True
            break
    return CalibrationResult(
        errors={n: float(v) for n, v in zip(names, errors)},
        arm=current,
        params=names,
        rms_before=rms_before,
        rms_after=history[-1],
        iterations=it,
        condition=cond,
        converged=converged,
        rank=len(names),
        unidentified=unidentified,
        history=history,
    )


def positioning_error(arm_model: SerialArm, arm_true: SerialArm, qs: ArrayLike, align: bool = False) -> FloatArray:
    """Distance ``(m,)`` between where the model and the true arm put the tool centre.

    With ``align=True`` the best rigid motion of the model's points onto the
    true ones (Kabsch) is removed first: the error a distance calibration can
    remove, without the unobservable base frame.

    >>> from robot.arms import hp6
    >>> arm = hp6()
    >>> qs = np.zeros((3, 6))
    >>> positioning_error(arm, perturb(arm, {"d1": 1.0}), qs).round(9).tolist()
    [1.0, 1.0, 1.0]
    >>> positioning_error(arm, perturb(arm, {"d1": 1.0}), qs, align=True).round(9).tolist()
    [0.0, 0.0, 0.0]
    """
    q = np.asarray(qs, dtype=float)
    pm = arm_model.fkine(q)[..., :3, 3].reshape(-1, 3)
    pt = arm_true.fkine(q)[..., :3, 3].reshape(-1, 3)
    if align:
        cm, ct = pm.mean(axis=0), pt.mean(axis=0)
        H = (pm - cm).T @ (pt - ct)
        U, _, Vt = np.linalg.svd(H)
        dfix = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
        R = Vt.T @ np.diag([1.0, 1.0, dfix]) @ U.T
        pm = (pm - cm) @ R.T + ct
    return np.linalg.norm(pm - pt, axis=-1).reshape(q.shape[:-1])
