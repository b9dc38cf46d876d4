"""Tests of robot.calibration: the distance-error model and least-squares identification."""

from __future__ import annotations

import numpy as np
import pytest

from robot import arms
from robot.calibration import (
    identifiable,
    identification_jacobian,
    identify,
    pair_distances,
    parameter_names,
    parameter_values,
    perturb,
    positioning_error,
    random_pairs,
    simulate_measurements,
)
from robot.errors import CalibrationError


def is_length(name: str) -> bool:
    return name.startswith("d") or (name.startswith("a") and not name.startswith("alpha"))


@pytest.fixture(scope="module")
def setup():
    arm = arms.hp6()
    rng = np.random.default_rng(42)
    pairs = random_pairs(arm, 120, rng)
    kept = identifiable(arm, pairs)
    return arm, pairs, kept


def test_parameter_names_and_perturb():
    arm = arms.scara()
    names = parameter_names(arm)
    assert "d3" not in names and "offset3" in names  # prismatic joint: its d error is the offset
    moved = perturb(arm, {"a1": 0.5, "offset3": 2.0})
    assert parameter_values(moved, ["a1", "offset3"]).tolist() == [325.5, 2.0]
    assert moved.convention == "standard"
    assert perturb(arms.hp6(), {"beta2": 1e-3}).convention == "mdh-beta"
    with pytest.raises(CalibrationError, match="unknown parameter 'x1'"):
        perturb(arm, {"x1": 1.0})
    with pytest.raises(CalibrationError, match="link 9 does not exist"):
        perturb(arm, {"a9": 1.0})


def test_distance_model_is_first_order_accurate(setup):
    """measured - nominal distance = G dphi + O(|dphi|^2)."""
    arm, pairs, kept = setup
    rng = np.random.default_rng(1)
    names = kept
    G = identification_jacobian(arm, pairs, names)
    for scale in (1e-2, 1e-3):
        dphi = rng.normal(size=len(names)) * scale
        true = perturb(arm, dict(zip(names, dphi)))
        dd = pair_distances(true, pairs) - pair_distances(arm, pairs)
        lin = G @ dphi
        assert np.abs(dd - lin).max() < 50 * scale**2 * np.abs(lin).max() / scale + 1e-9


def test_base_parameters_are_not_identifiable(setup):
    arm, pairs, kept = setup
    assert "d1" not in kept and "offset1" not in kept
    assert "d3" not in kept  # parallel axes 2 and 3: d2 and d3 act alike
    assert {"a2", "alpha2", "offset2", "a3", "d4"} <= set(kept)
    G = identification_jacobian(arm, pairs, kept)
    assert np.linalg.matrix_rank(G / np.linalg.norm(G, axis=0)) == len(kept)
    with pytest.raises(CalibrationError, match="not identifiable"):
        identify(arm, pairs, pair_distances(arm, pairs), params=["a2", "d2", "d3"])
    with pytest.raises(CalibrationError, match="do not depend on"):
        identify(arm, pairs, pair_distances(arm, pairs), params=["a2", "d1"])


def test_recovers_injected_errors_without_noise(setup):
    arm, pairs, kept = setup
    rng = np.random.default_rng(2)
    errors = {p: rng.normal() * (0.5 if is_length(p) else 1e-3) for p in kept}
    true = perturb(arm, errors)
    meas = simulate_measurements(true, pairs, noise_std=0.0)
    res = identify(arm, pairs, meas)
    assert res.params == kept
    for p in kept:
        assert abs(res.errors[p] - errors[p]) < 1e-7, p
    assert res.rms_after < 1e-9 < res.rms_before
    q = random_pairs(arm, 50, np.random.default_rng(3)).reshape(-1, arm.n)
    assert positioning_error(res.arm, true, q).max() < 1e-6
    assert positioning_error(arm, true, q).mean() > 0.1


def test_noise_and_unmodelled_beta_still_reduce_positioning_error(setup):
    arm, pairs, _ = setup
    rng = np.random.default_rng(4)
    # every parameter wrong (even the unidentifiable ones), plus a beta at the parallel axes
    errors = {p: rng.normal() * (0.3 if is_length(p) else 5e-4) for p in parameter_names(arm)}
    errors["beta2"] = 5e-4
    true = perturb(arm, errors)
    meas = simulate_measurements(true, pairs, noise_std=0.01, rng=rng)
    res = identify(arm.replace(convention="mdh-beta"), pairs, meas)
    assert "beta2" in res.params
    assert res.rms_after < 0.02 < res.rms_before
    q = random_pairs(arm, 100, np.random.default_rng(5)).reshape(-1, arm.n)
    before = positioning_error(arm, true, q, align=True)
    after = positioning_error(res.arm, true, q, align=True)
    assert after.mean() < 0.1 * before.mean()
    assert after.max() < 0.1
    # without alignment the unobservable base error (d1, offset1) remains
    raw_after = positioning_error(res.arm, true, q)
    assert raw_after.mean() > after.mean()


def test_scara_and_puma_calibrate():
    for arm, scale in ((arms.scara("datasheet"), 0.2), (arms.puma560(), 2e-4)):
        rng = np.random.default_rng(6)
        pairs = random_pairs(arm, 60, rng)
        kept = identifiable(arm, pairs)
        prismatic = {f"offset{i + 1}" for i, link in enumerate(arm.links) if not link.revolute}
        errors = {p: rng.normal() * (scale if is_length(p) or p in prismatic else 1e-3) for p in kept}
        true = perturb(arm, errors)
        res = identify(arm, pairs, simulate_measurements(true, pairs))
        for p in kept:
            assert abs(res.errors[p] - errors[p]) < 1e-6 * max(1.0, abs(errors[p])), (arm.name, p)


def test_input_checks():
    arm = arms.hp6()
    with pytest.raises(CalibrationError, match=r"q_pairs must have shape \(m, 2, 6\)"):
        identify(arm, np.zeros((5, 6)), np.zeros(5))
    pairs = random_pairs(arm, 10, np.random.default_rng(0))
    with pytest.raises(CalibrationError, match=r"measured_distances must have shape \(10,\)"):
        identify(arm, pairs, np.zeros(3))
    with pytest.raises(CalibrationError, match="at least as many distances"):
        identify(arm, pairs[:3], np.zeros(3), params=["a1", "a2", "a3", "a4"])
    with pytest.raises(CalibrationError, match="needs a random generator"):
        simulate_measurements(arm, pairs, noise_std=0.1)
