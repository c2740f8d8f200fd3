"""Quaternion kernels: the exponential map and its inverse differential."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flagellum.rotations import dexp_inv, exp_map, quat_mul, rotation_matrix

vectors = st.lists(st.floats(-2.5, 2.5), min_size=3, max_size=3).map(np.array)


def _exp(u):
    q = np.empty(4)
    exp_map(np.asarray(u, dtype=float), q)
    return q


@settings(max_examples=60, deadline=None)
@given(u=vectors, udot=vectors)
def test_dexp_inv_inverts_the_angular_velocity_of_exp(u, udot):
    """With q(t) = exp(u + t u̇), ω = 2 vec(q̇ q*) is the lab angular velocity and
    dexp⁻¹_u(ω) = u̇ (the kinematics the solver's orientation equation rests on)."""
    h = 1e-6
    qp, qm = _exp(u + h * udot), _exp(u - h * udot)
    qdot = (qp - qm) / (2 * h)
    q = _exp(u)
    conj = q * np.array([1.0, -1.0, -1.0, -1.0])
    prod = np.empty(4)
    quat_mul(qdot, conj, prod)
    omega = 2 * prod[1:]
    out = np.empty(3)
    dexp_inv(u, omega, out)
    np.testing.assert_allclose(out, udot, atol=1e-6 * (1 + np.abs(udot).max()))


@settings(max_examples=40, deadline=None)
@given(u=vectors)
def test_exp_map_is_the_rotation_by_u(u):
    q = _exp(u)
    assert abs(np.linalg.norm(q) - 1) < 1e-14
    r = np.empty((3, 3))
    rotation_matrix(q, r)
    theta = np.linalg.norm(u)
    if theta > 1e-8:
        axis = u / theta
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        rodrigues = np.eye(3) + np.sin(theta) * k + (1 - np.cos(theta)) * k @ k
        np.testing.assert_allclose(r, rodrigues, atol=1e-12)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)


def test_small_angle_branches_are_continuous():
    for theta in (1e-7, 1e-5, 1.1e-4, 1e-3):
        u = np.array([theta, 0.0, 0.0])
        w = np.array([0.3, -0.2, 0.5])
        out = np.empty(3)
        dexp_inv(u, w, out)
        expected = w - 0.5 * np.cross(u, w) + (1 / 12) * np.cross(u, np.cross(u, w))
        np.testing.assert_allclose(out, expected, atol=1e-12)
        np.testing.assert_allclose(_exp(u), [np.cos(theta / 2), np.sin(theta / 2), 0, 0],
                                   atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
       st.sampled_from([1e-9, 1e-7, 2e-6, 1e-3, 0.5, 3.0]))
def test_log_map_inverts_exp_map_up_to_pi(direction, angle):
    """log(exp(u)) = u for rotations by less than π, across the small-angle branch, and
    the sign of the quaternion does not matter."""
    from flagellum.rotations import exp_map, log_map

    d = np.asarray(direction)
    if np.linalg.norm(d) < 1e-3:
        d = np.array([0.3, -0.2, 0.9])
    u = angle * d / np.linalg.norm(d)
    q = np.empty(4)
    exp_map(u, q)
    for sign in (1.0, -1.0):
        back = np.empty(3)
        log_map(sign * q, back)
        np.testing.assert_allclose(back, u, rtol=1e-12, atol=1e-18)
