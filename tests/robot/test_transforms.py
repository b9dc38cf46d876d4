"""Tests of robot.transforms: elementary rotations, RPY, quaternions, validators."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot import transforms as tf

angles = st.floats(-math.pi, math.pi, allow_nan=False)
rpy_st = st.tuples(angles, st.floats(-1.5, 1.5), angles)


def test_public_names_are_listed():
    for name in tf.__all__:
        assert hasattr(tf, name), name


def test_elementary_rotations_by_hand():
    c, s = math.cos(0.3), math.sin(0.3)
    assert np.allclose(tf.rotx(0.3), [[1, 0, 0], [0, c, -s], [0, s, c]])
    assert np.allclose(tf.roty(0.3), [[c, 0, s], [0, 1, 0], [-s, 0, c]])
    assert np.allclose(tf.rotz(0.3), [[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert np.allclose(tf.trotz(0.3)[:3, :3], tf.rotz(0.3))


def test_batched_shapes():
    th = np.linspace(0, 1, 6).reshape(2, 3)
    assert tf.rotx(th).shape == (2, 3, 3, 3)
    assert np.allclose(tf.rotz(th)[1, 2], tf.rotz(th[1, 2]))
    assert tf.transl(np.zeros((4, 3))).shape == (4, 4, 4)
    assert tf.rpy2tr(np.zeros((5, 3))).shape == (5, 4, 4)
    assert tf.tr2rpy(np.tile(np.eye(4), (7, 1, 1))).shape == (7, 3)


def test_transl():
    T = tf.transl(1, 2, 3)
    assert np.array_equal(T, [[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]])
    assert np.array_equal(tf.transl([1, 2, 3]), T)
    with pytest.raises(TypeError, match="either"):
        tf.transl(1, 2)


def test_rpy_convention_is_zyx():
    R = tf.rpy2r(0.1, 0.2, 0.3)
    assert np.allclose(R, tf.rotz(0.3) @ tf.roty(0.2) @ tf.rotx(0.1))
    assert np.allclose(tf.rpy2r([0.1, 0.2, 0.3]), R)


@given(rpy_st)
@settings(deadline=None)
def test_rpy_round_trip(rpy):
    R = tf.rpy2r(rpy)
    assert np.allclose(tf.tr2rpy(R), rpy, atol=1e-9)


def test_rpy_gimbal_lock_keeps_rotation():
    for p in (math.pi / 2, -math.pi / 2):
        R = tf.rpy2r(0.4, p, -0.7)
        assert np.allclose(tf.rpy2r(tf.tr2rpy(R)), R, atol=1e-12)


@given(rpy_st)
@settings(deadline=None)
def test_quaternion_round_trip(rpy):
    R = tf.rpy2r(rpy)
    q = tf.r2q(R)
    assert q[0] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
    assert np.allclose(tf.q2r(q), R, atol=1e-12)


def test_quaternion_near_pi_rotations():
    for axis in np.eye(3):
        R = tf.rotx(math.pi) if axis[0] else (tf.roty(math.pi) if axis[1] else tf.rotz(math.pi))
        assert np.allclose(tf.q2r(tf.r2q(R)), R, atol=1e-12)
    assert tf.r2q(np.tile(np.eye(3), (3, 2, 1, 1))).shape == (3, 2, 4)


def test_qmul_matches_matrix_product():
    rng = np.random.default_rng(0)
    A, B = tf.rpy2r(rng.uniform(-1, 1, 3)), tf.rpy2r(rng.uniform(-1, 1, 3))
    assert np.allclose(tf.q2r(tf.qmul(tf.r2q(A), tf.r2q(B))), A @ B)
    assert np.allclose(tf.q2r(tf.qconj(tf.r2q(A))), A.T)


def test_slerp_endpoints_midpoint_and_short_arc():
    q0, q1 = tf.r2q(tf.rotz(0.2)), tf.r2q(tf.rotz(1.4))
    assert np.allclose(tf.slerp(q0, q1, 0.0), q0)
    assert np.allclose(tf.slerp(q0, q1, 1.0), q1)
    assert np.allclose(tf.q2r(tf.slerp(q0, q1, 0.5)), tf.rotz(0.8))
    # -q1 is the same rotation: slerp takes the shorter arc
    assert np.allclose(tf.q2r(tf.slerp(q0, -q1, 0.5)), tf.rotz(0.8))
    # identical ends
    assert np.allclose(tf.slerp(q0, q0, np.linspace(0, 1, 4)), np.tile(q0, (4, 1)))


def test_trnorm_and_trinv():
    rng = np.random.default_rng(1)
    T = tf.transl(rng.normal(size=3)) @ tf.rpy2tr(rng.uniform(-1, 1, 3))
    noisy = T.copy()
    noisy[:3, :3] += 1e-5 * rng.normal(size=(3, 3))
    Tn = tf.trnorm(noisy)
    assert np.allclose(Tn[:3, :3] @ Tn[:3, :3].T, np.eye(3), atol=1e-14)
    assert np.allclose(Tn, T, atol=1e-4)
    assert np.allclose(tf.trinv(T) @ T, np.eye(4))


@given(rpy_st, rpy_st)
@settings(max_examples=50, deadline=None)
def test_angle_error_is_rotation_vector(a, b):
    Ra, Rb = tf.rpy2r(a), tf.rpy2r(b)
    v = tf.angle_error(Ra, Rb)
    angle = np.linalg.norm(v)
    K = np.zeros((3, 3)) if angle == 0 else np.cross(np.eye(3), v / angle)
    R = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
    assert np.allclose(R @ Rb, Ra, atol=1e-7)


def test_validators_explain_the_problem():
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3, 3\), got \(2, 2\)"):
        tf.check_matrix(np.eye(2))
    with pytest.raises(ValueError, match="not a rotation matrix"):
        tf.check_matrix(2 * np.eye(3))
    with pytest.raises(ValueError, match="reflection"):
        tf.check_matrix(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="last row"):
        tf.check_transform(np.ones((4, 4)))
    with pytest.raises(ValueError, match="unit quaternion"):
        tf.check_quaternion([0, 0, 0, 2])
    with pytest.raises(TypeError, match="array of numbers"):
        tf.check_matrix("abc")
    assert tf.check_transform(np.eye(4)).dtype == float
