"""Tests of robot.kinematics and robot.arms: forward kinematics, Jacobians, limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robot
from robot import arms
from robot.errors import JointLimitError
from robot.kinematics import Link, SerialArm, pose_to_xyzrpy, xyzrpy_to_pose
from robot.transforms import angle_error, transl, trotx, troty, trotz

ALL_ARMS = [arms.scara(), arms.hp6(), arms.mh12(), arms.puma560()]


def naive_fkine(arm: SerialArm, q) -> np.ndarray:
    """The chain multiplied out from elementary transforms, one link at a time."""
    T = arm.base.copy()
    for link, qi in zip(arm.links, q):
        theta = qi + link.offset if link.revolute else link.theta
        d = link.d if link.revolute else qi + link.offset
        if arm.convention == "modified":
            A = trotx(link.alpha) @ transl(link.a, 0, 0) @ trotz(theta) @ transl(0, 0, d)
        else:
            A = trotz(theta) @ transl(0, 0, d) @ transl(link.a, 0, 0) @ trotx(link.alpha)
            if arm.convention == "mdh-beta":
                A = A @ troty(link.beta)
        T = T @ A
    return T @ arm.tool


def random_q(arm: SerialArm, shape, seed=0):
    rng = np.random.default_rng(seed)
    lo = np.maximum(arm.qlim[:, 0], -2 * math.pi)
    hi = np.minimum(arm.qlim[:, 1], 2 * math.pi)
    return rng.uniform(lo, hi, size=tuple(shape) + (arm.n,))


def test_init_exports_what_it_lists():
    for name in robot.__all__:
        assert hasattr(robot, name), name
    assert len(set(robot.__all__)) == len(robot.__all__)


def test_robot_imports_only_numpy():
    import subprocess
    import sys

    code = (
        "import sys, robot, robot.arms, robot.ik, robot.calibration; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('scipy', 'cpn', 'matplotlib')]; "
        "print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# ---------------------------------------------------------------- hand-computed poses
def test_scara_simple_angles():
    arm = arms.scara()
    T = arm.fkine([0, 0, 0, 0])
    assert np.allclose(T, [[1, 0, 0, 600], [0, -1, 0, 0], [0, 0, -1, 387], [0, 0, 0, 1]])
    T = arm.fkine([math.pi / 2, 0, 100.0, 0])
    assert np.allclose(T[:3, 3], [0, 600, 287])
    T = arm.fkine([0, math.pi / 2, 0, 0])
    assert np.allclose(T[:3, 3], [325, 275, 387])


@given(
    st.floats(-0.8, 0.8), st.floats(-1.5, 1.5), st.floats(0, 210), st.floats(-6, 6)
)
@settings(max_examples=60, deadline=None)
def test_scara_height_and_yaw_formula(t1, t2, d3, t4):
    """z = d1 - d3 and tool yaw phi = theta1 + theta2 - theta4 (robot.md)."""
    T = arms.scara().fkine([t1, t2, d3, t4])
    assert math.isclose(T[2, 3], 387.0 - d3, abs_tol=1e-9)
    phi = t1 + t2 - t4
    assert np.allclose(T[:3, 0], [math.cos(phi), math.sin(phi), 0], atol=1e-12)
    assert np.allclose(T[:3, 2], [0, 0, -1], atol=1e-12)
    assert np.allclose(T[:2, 3], [325 * math.cos(t1) + 275 * math.cos(t1 + t2), 325 * math.sin(t1) + 275 * math.sin(t1 + t2)])


def test_hp6_mastering_pose():
    arm = arms.hp6()
    q0 = np.radians(arms.HP6_MASTERING_DEG)
    T = arm.fkine(q0)
    assert np.allclose(T[:3, 3], [785, 0, 630], atol=1e-9)
    assert np.allclose(T[:3, 2], [0, 0, -1], atol=1e-12)  # pointing down
    assert arm.within_limits(q0)
    assert not arms.hp6(ranges="table").within_limits(q0)  # B = -90 outside -45..225 literally


def test_puma_at_zero():
    T = arms.puma560().fkine(np.zeros(6))
    assert np.allclose(T, [[1, 0, 0, 0.4521], [0, 1, 0, -0.15], [0, 0, 1, 0.6718 + 0.4318], [0, 0, 0, 1]])


def test_mh12_zero_and_offset():
    arm = arms.mh12()
    T = arm.fkine(np.zeros(6))
    # lower arm vertical (614), forearm forward: x = 155 + 640 + 100, z = 450 + 614 + 200
    assert np.allclose(T[:3, 3], [895, 0, 1264])
    assert np.allclose(T[:3, 2], [1, 0, 0], atol=1e-12)
    assert math.isclose(arm.links[1].offset, -math.pi / 2)


def test_base_and_tool_are_applied():
    base = transl(10, 20, 30) @ trotz(0.3)
    tool = transl(0, 0, 50)
    arm = arms.hp6(base=base, tool=tool)
    q = random_q(arm, ())
    assert np.allclose(arm.fkine(q), base @ arms.hp6().fkine(q) @ tool)


# ---------------------------------------------------------------- vectorised vs loop
@pytest.mark.parametrize("arm", ALL_ARMS, ids=lambda a: a.name)
def test_vectorised_fkine_equals_loop(arm):
    q = random_q(arm, (3, 5), seed=1)
    T = arm.fkine(q)
    assert T.shape == (3, 5, 4, 4)
    for idx in np.ndindex(3, 5):
        ref = naive_fkine(arm, q[idx])
        scale = max(1.0, np.abs(ref[:3, 3]).max())
        assert np.allclose(T[idx], ref, rtol=0, atol=1e-12 * scale)
        assert np.allclose(arm.fkine(q[idx]), ref, rtol=0, atol=1e-12 * scale)


def test_large_batch_uses_blocks_and_threads_correctly():
    from robot import kinematics

    arm = arms.hp6()
    n = kinematics._PARALLEL_MIN + kinematics._CHUNK // 3  # threaded, ragged last block
    q = random_q(arm, (n,), seed=2)
    T = arm.fkine(q)
    F = arm.fkine_all(q)
    b = kinematics._CHUNK
    for k in (0, b - 1, b, n // 2, n - b, n - 1):
        assert np.allclose(T[k], naive_fkine(arm, q[k]), atol=1e-9)
        assert np.allclose(F[k, -1] @ arm.tool, T[k], atol=1e-9)


@pytest.mark.parametrize("convention", ["standard", "modified", "mdh-beta"])
def test_conventions_and_prismatic(convention):
    beta = 0.05 if convention == "mdh-beta" else 0.0
    links = [
        Link(0.3, 0.4, 0.2, offset=0.1, beta=beta),
        Link(0.5, -0.7, offset=0.05, kind="P", theta=0.0, qlim=(0, 1)),
        Link(0.2, 1.1, -0.3, beta=-beta),
    ]
    arm = SerialArm("mix", links, convention, base=transl(1, 2, 3), tool=transl(0, 0, 0.1) @ trotx(0.2))
    q = random_q(arm, (20,), seed=3)
    T = arm.fkine(q)
    for k in range(20):
        assert np.allclose(T[k], naive_fkine(arm, q[k]), atol=1e-12)
    F = arm.fkine_all(q[0])
    assert F.shape == (4, 4, 4)
    assert np.allclose(F[0], arm.base)
    assert np.allclose(F[-1] @ arm.tool, T[0])


def test_mdh_beta_zero_is_standard():
    hp = arms.hp6()
    alt = hp.replace(convention="mdh-beta")
    q = random_q(hp, (10,))
    assert np.allclose(alt.fkine(q), hp.fkine(q))


# ---------------------------------------------------------------- Jacobian
def numeric_jacobian(arm, q, h=1e-7):
    T = arm.fkine(q)
    J = np.zeros((6, arm.n))
    for j in range(arm.n):
        dq = np.zeros(arm.n)
        dq[j] = h
        Tp, Tm = arm.fkine(q + dq), arm.fkine(q - dq)
        J[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        J[3:, j] = (angle_error(Tp, T) - angle_error(Tm, T)) / (2 * h)
    return J


@pytest.mark.parametrize("arm", ALL_ARMS + [SerialArm("mod", [Link(0.2, 0.3, 0.1), Link(0.4, -0.5, kind="P"), Link(0.1, 0.9, 0.2)], "modified", tool=transl(0.1, 0, 0.2))], ids=lambda a: a.name)
def test_jacobian_matches_finite_differences(arm):
    for q in random_q(arm, (4,), seed=4):
        J = arm.jacob0(q)
        Jn = numeric_jacobian(arm, q)
        scale = max(1.0, np.abs(J).max())
        assert np.allclose(J, Jn, atol=1e-6 * scale), (J - Jn)
    qs = random_q(arm, (2, 3), seed=5)
    Jb = arm.jacob0(qs)
    assert Jb.shape == (2, 3, 6, arm.n)
    assert np.allclose(Jb[1, 2], arm.jacob0(qs[1, 2]))


def test_jacobe_is_jacob0_in_tool_frame():
    arm = arms.puma560()
    q = random_q(arm, ())
    R = arm.fkine(q)[:3, :3]
    Je, J0 = arm.jacobe(q), arm.jacob0(q)
    assert np.allclose(R @ Je[:3], J0[:3]) and np.allclose(R @ Je[3:], J0[3:])


# ---------------------------------------------------------------- singularities
def test_manipulability_and_singular_poses():
    puma = arms.puma560()
    q_ok = np.radians([0, 30, -60, 0, 45, 0])
    assert puma.manipulability(q_ok) > 1e-4
    assert not puma.is_singular(q_ok)
    wrist = np.radians([0, 30, -60, 0, 0, 0])  # theta5 = 0: axes 4 and 6 aligned
    assert puma.manipulability(wrist) < 1e-12
    assert puma.is_singular(wrist)
    hp = arms.hp6()
    # elbow stretched: gamma = psi - theta3 = 0 with psi = atan2(635, 155) (see robot.ik)
    stretched = np.array([0.3, -0.4, math.atan2(635, 155), 0.2, 0.5, 0.1])
    bent = stretched + np.array([0, 0, 0.5, 0, 0, 0])
    assert hp.is_singular(stretched)
    assert not hp.is_singular(bent)
    assert hp.manipulability(stretched) < 1e-9 * hp.manipulability(bent)
    # SCARA: stretched arm (theta2 = 0) is singular
    sc = arms.scara()
    assert sc.is_singular([0.1, 0.0, 50.0, 0.0])
    assert not sc.is_singular([0.1, 0.8, 50.0, 0.0])
    assert np.shape(puma.manipulability(np.zeros((3, 6)))) == (3,)


# ---------------------------------------------------------------- limits and validation
def test_limits():
    arm = arms.hp6()
    q = np.radians([0, -90, 0, 0, -90, 0])
    assert arm.within_limits(q)
    bad = q.copy()
    bad[1] = math.radians(100)
    assert not arm.within_limits(bad)
    assert arm.within_limits(np.stack([q, bad])).tolist() == [True, False]
    with pytest.raises(JointLimitError, match=r"hp6 joint 2 \(L\) = 100 deg .* outside its range \[-180, 65\] deg"):
        arm.check_limits(bad)
    arm.check_limits(q)
    with pytest.raises(ValueError):  # JointLimitError is a ValueError
        arms.scara().check_limits([0, 0, 250.0, 0])
    with pytest.raises(JointLimitError, match=r"joint 3 \(d3\) = 250 is outside its range \[0, 210\]"):
        arms.scara().check_limits([0, 0, 250.0, 0])


def test_scara_ranges():
    model, data = arms.scara(), arms.scara("datasheet")
    assert np.allclose(np.degrees(model.qlim[[0, 1, 3]]), [[-50, 50], [-88, 88], [-360, 360]])
    assert np.allclose(model.qlim[2], [0, 210])
    assert np.allclose(np.degrees(data.qlim[[0, 1]]), [[-105, 105], [-150, 150]])
    with pytest.raises(ValueError, match="ranges"):
        arms.scara("wide")


def test_input_validation_messages():
    arm = arms.hp6()
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 6\) for arm 'hp6', got \(4,\)"):
        arm.fkine([0, 0, 0, 0])
    with pytest.raises(ValueError, match="convention"):
        SerialArm("x", [Link(1, 0)], "craig")
    with pytest.raises(ValueError, match="beta needs convention='mdh-beta'"):
        SerialArm("x", [Link(1, 0, beta=0.1)])
    with pytest.raises(ValueError, match="kind"):
        Link(1, 0, kind="X")
    with pytest.raises(ValueError, match="lo <= hi"):
        Link(1, 0, qlim=(1, -1))
    with pytest.raises(TypeError, match="Link.a must be a number"):
        Link("long", 0)
    with pytest.raises(TypeError, match="must be a Link"):
        SerialArm("x", [(1, 0)])
    with pytest.raises(ValueError, match="base"):
        SerialArm("x", [Link(1, 0)], base=np.eye(3))


def test_link_is_frozen_and_arm_read_only():
    link = Link(1.0, 0.0)
    with pytest.raises(AttributeError):
        link.a = 2.0  # type: ignore[misc]
    arm = arms.hp6()
    with pytest.raises(ValueError):
        arm.qlim[0, 0] = 0.0
    assert arm.replace(name="other").name == "other"


def test_pose_helpers_round_trip():
    rng = np.random.default_rng(6)
    p = np.c_[rng.normal(size=(10, 3)) * 100, rng.uniform(-3, 3, (10, 1)), rng.uniform(-1.5, 1.5, (10, 1)), rng.uniform(-3, 3, (10, 1))]
    assert np.allclose(pose_to_xyzrpy(xyzrpy_to_pose(p)), p)
    with pytest.raises(ValueError, match=r"\(\.\.\., 6\)"):
        xyzrpy_to_pose([1, 2, 3])
