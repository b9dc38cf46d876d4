"""Tests of robot.ik: closed-form solutions (SCARA, spherical wrist 6R) and LM."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot import arms
from robot.errors import UnreachableError
from robot.ik import ScaraSolver, SphericalWristSolver, closed_form_solver
from robot.kinematics import Link, SerialArm
from robot.transforms import angle_error, rpy2tr, transl, trotx, trotz

SIX_AXIS = [arms.hp6(), arms.mh12(), arms.puma560()]
ALL_ARMS = [arms.scara(), arms.scara("datasheet")] + SIX_AXIS


def pos_tol(arm: SerialArm) -> float:
    """1e-9 m: 1e-9 for the Puma (metres), 1e-6 for the mm arms."""
    return 1e-9 if arm.name == "puma560" else 1e-6


def unlimited(arm: SerialArm) -> SerialArm:
    return arm.replace(links=[link.replace(qlim=(-math.inf, math.inf)) for link in arm.links])


def random_q(arm: SerialArm, m: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(arm.qlim[:, 0], arm.qlim[:, 1], size=(m, arm.n))


def assert_solutions(arm: SerialArm, T: np.ndarray, sols: np.ndarray, q0: np.ndarray) -> None:
    assert sols.ndim == 2 and sols.shape[1] == arm.n and len(sols) >= 1
    Ts = arm.fkine(sols)
    assert np.abs(Ts[:, :3, 3] - T[:3, 3]).max() < pos_tol(arm)
    assert np.abs(angle_error(T, Ts)).max() < 1e-9
    assert np.all(arm.within_limits(sols))
    d = np.linalg.norm(sols - q0, axis=1)
    assert np.all(np.diff(d) >= -1e-12), "not nearest-first"
    # distinct
    for i in range(len(sols)):
        for j in range(i):
            assert np.abs(sols[i] - sols[j]).max() > 1e-9


def test_solver_detection():
    assert isinstance(closed_form_solver(arms.scara()), ScaraSolver)
    for arm in SIX_AXIS:
        assert isinstance(closed_form_solver(arm), SphericalWristSolver)
        assert arm.has_closed_form
    offset_wrist = arms.hp6().links[4].replace(a=10.0)
    odd = arms.hp6().replace(links=list(arms.hp6().links[:4]) + [offset_wrist, arms.hp6().links[5]])
    assert closed_form_solver(odd) is None
    assert closed_form_solver(arms.hp6().replace(convention="modified")) is None


@pytest.mark.parametrize("arm", ALL_ARMS, ids=lambda a: f"{a.name}-{a.qlim[0, 1]:.2f}")
def test_round_trip_random_poses(arm):
    for q in random_q(arm, 150, seed=7):
        T = arm.fkine(q)
        sols = arm.ikine_all(T, q0=q)
        assert_solutions(arm, T, sols, q)
        assert np.allclose(sols[0], q, atol=1e-7)  # the original comes first
        q1 = arm.ikine(T, q0=q)
        assert np.allclose(q1, sols[0])
        q_default = arm.ikine(T)  # q0 = zeros
        assert np.allclose(arm.fkine(q_default), T, atol=pos_tol(arm))


@pytest.mark.parametrize("arm", SIX_AXIS, ids=lambda a: a.name)
def test_eight_solutions_without_limits(arm):
    free = unlimited(arm)
    counts = []
    for q in random_q(arm, 40, seed=8):
        T = free.fkine(q)
        sols = free.ikine_all(T, q0=q)
        assert_solutions(free, T, sols, q)
        counts.append(len(sols))
    assert max(counts) == 8 and min(counts) >= 4  # Puma-like arms may lose the far shoulder


def test_scara_two_elbows_and_yaw():
    arm = arms.scara("datasheet")
    q = np.array([0.4, 0.9, 120.0, -1.0])
    T = arm.fkine(q)
    sols = arm.ikine_all(T, q0=q)
    assert len(sols) == 2
    assert np.sign(sols[0, 1]) == -np.sign(sols[1, 1])  # elbow left / right
    phi = sols[:, 0] + sols[:, 1] - sols[:, 3]
    assert np.allclose(np.cos(phi), math.cos(0.4 + 0.9 + 1.0)) and np.allclose(np.sin(phi), math.sin(2.3))
    assert np.allclose(sols[:, 2], 120.0)  # z = d1 - d3
    # the model ranges drop the mirror elbow when it would break +-88 deg
    model = arms.scara()
    T = model.fkine([0.0, math.radians(80), 10.0, 0.0])
    assert len(model.ikine_all(T)) == 1


@given(st.floats(-3, 3), st.floats(0.05, 3.0), st.floats(0, 210), st.floats(-3, 3))
@settings(max_examples=80, deadline=None)
def test_scara_round_trip_property(t1, t2, d3, t4):
    arm = unlimited(arms.scara())
    for sign in (1, -1):
        q = np.array([t1, sign * t2, d3, t4])
        T = arm.fkine(q)
        sols = arm.ikine_all(T, q0=q)
        assert np.allclose(sols[0], q, atol=1e-7)
        assert np.abs(arm.fkine(sols)[:, :3, 3] - T[:3, 3]).max() < 1e-6


def test_scara_rejects_tilted_tool():
    arm = arms.scara()
    T = arm.fkine([0.1, 0.2, 30.0, 0.0]) @ trotx(0.1)
    with pytest.raises(UnreachableError, match="tool axis vertical"):
        arm.ikine(T)


def test_wrist_singularity_keeps_theta4_of_q0():
    arm = arms.puma560()
    q = np.radians([20, 30, -50, 40, 0, 10])  # theta5 = 0
    T = arm.fkine(q)
    q0 = q.copy()
    q0[3] = math.radians(25)
    sols = arm.ikine_all(T, q0=q0)
    assert_solutions(arm, T, sols, q0)
    assert math.isclose(sols[0, 3], q0[3], abs_tol=1e-12)
    assert math.isclose(sols[0, 3] + sols[0, 5], q[3] + q[5], abs_tol=1e-9)
    # near (not at) the singularity it still round-trips precisely
    for s5 in (1e-6, 1e-9, 1e-11):
        qn = q.copy()
        qn[4] = s5
        Tn = arm.fkine(qn)
        assert_solutions(arm, Tn, arm.ikine_all(Tn, q0=qn), qn)


def test_hp6_wrist_singular_mastering_pose_and_shoulder_singularity():
    arm = arms.hp6()
    q0 = np.radians(arms.HP6_MASTERING_DEG)
    T = arm.fkine(q0)
    sols = arm.ikine_all(T, q0=q0)
    assert_solutions(arm, T, sols, q0)
    assert np.allclose(sols[0], q0, atol=1e-12)
    # wrist centre on axis 1: theta1 is free, the solver keeps q0's
    free = unlimited(arm)
    R = np.diag([1.0, -1.0, -1.0])
    w = np.array([0.0, 0.0, 700.0])
    alpha6, d6 = free.links[5].alpha, free.links[5].d
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = w + d6 * R @ np.array([0.0, math.sin(alpha6), math.cos(alpha6)])
    q0 = np.array([0.3, -1.0, 0.5, 0.0, -1.0, 0.0])
    sols = free.ikine_all(T, q0=q0)
    assert_solutions(free, T, sols, q0)
    assert np.allclose(np.cos(sols[:, 0] - 0.3) ** 2, 1.0)  # theta1 = q0's or q0's + pi
    assert np.allclose(free.fkine_all(sols[0])[5, :3, 3], w, atol=1e-9)


def test_unreachable_pose_message():
    arm = arms.hp6()
    T = transl(3000, 0, 0) @ trotx(math.pi)
    with pytest.raises(UnreachableError, match=r"hp6: pose at \(3000, 0, 0\) is out of reach: wrist centre .* outside"):
        arm.ikine(T)
    with pytest.raises(ValueError):  # UnreachableError is a ValueError
        arm.ikine_all(T)
    with pytest.raises(UnreachableError, match="radius"):
        arms.scara().ikine(transl(1000, 0, 300) @ trotx(math.pi))
    with pytest.raises(UnreachableError, match="shoulder offset"):
        arms.puma560().ikine(transl(0.01, 0.0, 0.8))


def test_pose_reachable_only_outside_limits():
    arm = arms.scara()
    free = unlimited(arm)
    T = free.fkine([math.radians(150), math.radians(10), 10.0, 0.0])
    with pytest.raises(UnreachableError, match=r"reachable, but none of its closed-form solutions is within the joint limits; e\.g\. joint 1 \(theta1\) would be 150 deg"):
        arm.ikine(T)


def test_q0_far_away_still_finds_in_range_representatives():
    arm = arms.hp6()
    q = np.radians([10, -100, 20, 30, -50, 40])
    T = arm.fkine(q)
    far = q + 2 * math.pi * np.array([3, -2, 0, 1, 0, 1])
    sols = arm.ikine_all(T, q0=far)
    assert len(sols) == len(arm.ikine_all(T, q0=q))
    assert np.all(arm.within_limits(sols))
    assert np.allclose(arm.ikine(T, q0=q + 0.01), q)


def test_bad_inputs():
    arm = arms.hp6()
    with pytest.raises(ValueError, match=r"shape \(4, 4\)"):
        arm.ikine(np.eye(3))
    with pytest.raises(ValueError, match=r"q0 must have shape \(6,\)"):
        arm.ikine(arm.fkine(np.zeros(6)), q0=[0, 0])
    with pytest.raises(ValueError, match="non-finite"):
        arm.ikine(np.full((4, 4), np.nan))


def test_base_and_tool_in_closed_form():
    base = transl(100, -50, 200) @ trotz(0.4)
    tool = transl(10, 0, 120) @ trotx(0.3)
    arm = arms.hp6(base=base, tool=tool)
    for q in random_q(arm, 20, seed=9):
        T = arm.fkine(q)
        assert_solutions(arm, T, arm.ikine_all(T, q0=q), q)
    sc = arms.scara(base=transl(5, 5, 5) @ trotz(1.0), tool=transl(0, 0, 40))
    q = np.array([0.2, 0.5, 80.0, 1.0])
    assert np.allclose(sc.ikine(sc.fkine(q), q0=q), q)


# ---------------------------------------------------------------- Levenberg-Marquardt
def test_lm_on_puma_and_hp6():
    for arm in (arms.puma560(), arms.hp6()):
        for q in random_q(arm, 5, seed=10):
            T = arm.fkine(q)
            q0 = q + 0.2
            sol = arm.ikine_LM(T, q0=np.clip(q0, arm.qlim[:, 0], arm.qlim[:, 1]))
            Ts = arm.fkine(sol)
            assert np.abs(Ts[:3, 3] - T[:3, 3]).max() < pos_tol(arm)
            assert np.abs(angle_error(T, Ts)).max() < 1e-9
            assert arm.within_limits(sol)


def test_lm_fallback_for_arm_without_closed_form():
    links = [
        Link(0.0, math.pi / 2, 0.4, qlim=(-3, 3)),
        Link(0.5, 0.0, 0.0, qlim=(-3, 3)),
        Link(0.1, math.pi / 2, 0.05, qlim=(-3, 3)),
        Link(0.02, -math.pi / 2, 0.45, qlim=(-3, 3)),  # a4 != 0: no spherical wrist
        Link(0.0, math.pi / 2, 0.0, qlim=(-3, 3)),
        Link(0.0, 0.0, 0.1, qlim=(-3, 3)),
    ]
    arm = SerialArm("offset-wrist", links)
    assert not arm.has_closed_form
    q = np.array([0.3, 0.4, -0.5, 0.6, 0.7, -0.2])
    T = arm.fkine(q)
    sol = arm.ikine(T, q0=q + 0.1)
    assert np.allclose(arm.fkine(sol), T, atol=1e-9)
    with pytest.raises(NotImplementedError, match="ikine_LM"):
        arm.ikine_all(T)
    with pytest.raises(UnreachableError, match="ikine_LM found no solution"):
        arm.ikine_LM(transl(5, 0, 0), slimit=2, ilimit=30)


def test_lm_with_mask_for_scara():
    arm = arms.scara()
    q = np.array([0.2, 0.6, 30.0, 0.3])
    T = arm.fkine(q)
    sol = arm.ikine_LM(T, q0=[0.1, 0.5, 10.0, 0.0], mask=[1, 1, 1, 0, 0, 1])
    assert np.allclose(arm.fkine(sol)[:3, 3], T[:3, 3], atol=1e-6)
    assert arm.within_limits(sol)


def test_paper_path_points_are_reachable():
    """A, B, C of the paper's experiment with a downward tool (RPY roll = pi)."""
    arm = arms.hp6()
    q0 = np.radians(arms.HP6_MASTERING_DEG)
    for p in [(788.59, 0.152, 788.25), (853.25, 105.25, 860.25), (766.58, 188.58, 788.58)]:
        T = transl(p) @ rpy2tr(math.pi, 0.0, 0.0)
        q = arm.ikine(T, q0=q0)
        assert np.allclose(arm.fkine(q), T, atol=1e-6)
        q0 = q


# ---------------------------------------------------------------- many poses at once
@pytest.mark.parametrize("arm", ALL_ARMS + [arms.hp6(base=transl(10, 0, 5) @ trotz(0.2), tool=transl(0, 0, 30))],
                         ids=lambda a: f"{a.name}-{a.qlim[0, 1]:.2f}-{a.tool[2, 3]:g}")
def test_batch_equals_one_by_one(arm):
    q = random_q(arm, 60, seed=11).reshape(3, 20, arm.n)
    T = arm.fkine(q)
    qb = arm.ikine(T, q0=q)
    assert qb.shape == q.shape
    assert np.allclose(qb, q, atol=1e-7)
    one = np.array([arm.ikine(t, q0=s) for t, s in zip(T.reshape(-1, 4, 4), q.reshape(-1, arm.n))])
    assert np.allclose(qb.reshape(-1, arm.n), one, atol=1e-10)
    q_default = arm.ikine(T)  # one q0 for all
    assert np.allclose(q_default.reshape(-1, arm.n), [arm.ikine(t) for t in T.reshape(-1, 4, 4)], atol=1e-10)


def test_batch_singular_and_errors():
    from robot.ik_batch import solve_batch

    arm = arms.puma560()
    q = np.radians([[20, 30, -50, 40, 0, 10], [0, 10, -20, 0, 30, 0]])  # first: wrist singular
    T = arm.fkine(q)
    qb = arm.ikine(T, q0=q)
    assert np.allclose(arm.fkine(qb), T, atol=1e-12)
    assert math.isclose(qb[0, 3], q[0, 3], abs_tol=1e-12)
    bad = np.stack([T[0], transl(5.0, 0, 0), T[1]])
    with pytest.raises(UnreachableError, match=r"pose \(1,\): puma560: pose at \(5, 0, 0\) is out of reach"):
        arm.ikine(bad)
    out = solve_batch(closed_form_solver(arm), bad, errors="nan")
    assert np.isnan(out[1]).all() and np.isfinite(out[[0, 2]]).all()
    with pytest.raises(ValueError, match=r"q0 must have shape \(\.\.\., 6\)"):
        arm.ikine(T, q0=[0, 0])


def test_batch_lm_for_arm_without_closed_form():
    links = [Link(0.0, math.pi / 2, 0.4), Link(0.5, 0.0), Link(0.1, math.pi / 2, 0.05),
             Link(0.02, -math.pi / 2, 0.45), Link(0.0, math.pi / 2), Link(0.0, 0.0, 0.1)]
    arm = SerialArm("offset-wrist", links)
    q = np.array([[0.3, 0.4, -0.5, 0.6, 0.7, -0.2], [0.2, 0.5, -0.4, 0.5, 0.8, -0.1]])
    sol = arm.ikine(arm.fkine(q), q0=q + 0.05)
    assert np.allclose(arm.fkine(sol), arm.fkine(q), atol=1e-9)
