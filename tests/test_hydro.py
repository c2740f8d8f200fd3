"""Tests for flagellum.hydro: RPY / Swan-Brady mobilities, the authors' variant, RFT."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from conftest import reference_file
from flagellum.hydro import (
    RFT,
    RPY,
    Hydrodynamics,
    make_hydrodynamics,
    mobility_matrix,
    rft_coefficients,
    rft_mobility_matrix,
)

MOBILITY_CASES = [
    "mobility_free_bent12",
    "mobility_free_chain10",
    "mobility_free_helix20",
    "mobility_wall_chain10_h2a",
    "mobility_wall_chain10_h5a",
    "mobility_wall_chain10_h40a",
    "mobility_wall_helix20",
]
PI = math.pi


@pytest.fixture(scope="module")
def hydro_reference(reference_dir: Path) -> Path:
    """The independent mobility matrices in ``tests/data`` (missing: the test fails)."""
    return reference_dir


def load_case(directory: Path, name: str) -> dict:
    with np.load(reference_file(f"{name}.npz")) as d:
        return {k: d[k] for k in d.files}


def case_args(d: dict) -> tuple:
    return d["positions"], float(d["radius"]), float(d["viscosity"]), bool(d["wall"])


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def block(m: np.ndarray, i: int, j: int, rows: str, cols: str) -> np.ndarray:
    """3x3 block: rows 't' (velocity) or 'r' (angular velocity) of i, cols 't' (force) /
    'r' (torque) of j."""
    r0 = 6 * i + (0 if rows == "t" else 3)
    c0 = 6 * j + (0 if cols == "t" else 3)
    return m[r0 : r0 + 3, c0 : c0 + 3]


def two_spheres(r: float, a: float = 1.0, height: float = 0.0, axis=(1.0, 0.0, 0.0)):
    d = np.asarray(axis, float)
    d /= np.linalg.norm(d)
    p = np.zeros((2, 3))
    p[:, 2] = height
    p[1] += r * d
    return p


def cross_matrix(v) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


# ---------------------------------------------------------------------------
# Reference matrices
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", MOBILITY_CASES)
def test_correct_tensors_match_reference(hydro_reference: Path, name: str) -> None:
    d = load_case(hydro_reference, name)
    m = mobility_matrix(*case_args(d))
    assert m.shape == d["M"].shape
    assert rel_err(m, d["M"]) < 1e-10


@pytest.mark.parametrize("name", MOBILITY_CASES)
def test_authors_tensors_match_reference(hydro_reference: Path, name: str) -> None:
    d = load_case(hydro_reference, name)
    m = mobility_matrix(*case_args(d), tensors="authors")
    assert rel_err(m, d["M_authors"]) < 1e-10


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
@pytest.mark.parametrize("name", MOBILITY_CASES)
def test_apply_velocities_match_the_reference_matrices(hydro_reference: Path, name: str,
                                                              tensors: str) -> None:
    """``RPY.apply`` (no matrix formed in free space) is the reference matrix times (F, T)."""
    d = load_case(hydro_reference, name)
    pos, a, mu, wall = case_args(d)
    ref = d["M" if tensors == "swan-brady" else "M_authors"]
    h = RPY(a, mu, wall=wall, tensors=tensors)
    rng = np.random.default_rng(7)
    for _ in range(3):
        ft = rng.standard_normal(ref.shape[0])
        expected = ref @ ft
        out = np.full(ref.shape[0], np.nan)
        assert h.apply(pos, None, ft, out) is out
        assert rel_err(out, expected) < 1e-10
        assert rel_err(h.velocities(pos, pos, ft), expected) < 1e-10


@pytest.mark.parametrize("wall", [False, True])
@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
def test_apply_velocities_equal_the_product_with_overlaps(wall: bool, tensors: str) -> None:
    """Overlapping spheres (the r < 2a forms) and a folded chain: apply == mobility @ ft."""
    rng = np.random.default_rng(3)
    a = 0.01
    for n in (2, 9, 40):
        pos = np.cumsum(rng.normal(scale=1.3 * a, size=(n, 3)), axis=0)
        pos[:, 2] += 0.2 - pos[:, 2].min() + a
        h = RPY(a, 1.3, wall=wall, tensors=tensors)
        ft = rng.standard_normal(6 * n)
        out = np.empty(6 * n)
        h.apply(pos, None, ft, out)
        assert rel_err(out, h.mobility(pos) @ ft) < 1e-13


def test_apply_velocities_bad_inputs() -> None:
    h = RPY(0.5, 1.0, tensors="authors")
    pos = two_spheres(1.5, a=0.5)
    with pytest.raises(ValueError, match=r"force_torque must be a C-contiguous float64 array "
                                         r"of shape \(12,\)"):
        h.apply(pos, None, np.zeros(6), np.empty(12))
    with pytest.raises(ValueError, match=r"out must be"):
        h.apply(pos, None, np.zeros(12), np.empty(12, dtype=np.float32))
    with pytest.raises(ValueError, match="spheres 0 and 1 coincide"):
        h.apply(np.zeros((2, 3)), None, np.ones(12), np.empty(12))
    with pytest.raises(ValueError, match="force_torque must have shape"):
        h.velocities(pos, pos, np.zeros(5))
    with pytest.raises(ValueError, match="must lie above the wall"):
        RPY(0.5, 1.0, wall=True).apply(pos, None, np.zeros(12), np.empty(12))


@pytest.mark.parametrize("name", MOBILITY_CASES)
def test_authors_matrix_is_asymmetric(hydro_reference: Path, name: str) -> None:
    d = load_case(hydro_reference, name)
    m = mobility_matrix(*case_args(d), tensors="authors")
    asym = np.abs(m - m.T).max() / np.abs(m).max()
    assert asym > 1e-3  # free space ~0.5 %, much more above a wall
    correct = mobility_matrix(*case_args(d))
    assert np.array_equal(correct, correct.T)


def test_authors_wall_matrix_is_indefinite(hydro_reference: Path) -> None:
    d = load_case(hydro_reference, "mobility_wall_chain10_h2a")
    m = mobility_matrix(*case_args(d), tensors="authors")
    assert np.linalg.eigvalsh(0.5 * (m + m.T)).min() < -1e4
    assert np.linalg.eigvalsh(mobility_matrix(*case_args(d))).min() > 0.0


# ---------------------------------------------------------------------------
# Symmetry and positive definiteness on random configurations
# ---------------------------------------------------------------------------


@st.composite
def chains(draw, wall: bool):
    """Random non-overlapping chains of unit spheres (a = 1), optionally above a wall."""
    n = draw(st.integers(2, 7))
    steps = draw(
        st.lists(
            st.tuples(
                st.floats(0.0, math.pi),
                st.floats(0.0, 2.0 * math.pi),
                st.floats(2.0, 5.0),
            ),
            min_size=n - 1,
            max_size=n - 1,
        )
    )
    pts = [np.zeros(3)]
    for theta, phi, length in steps:
        direction = np.array(
            [math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)]
        )
        pts.append(pts[-1] + length * direction)
    p = np.array(pts)
    diff = p[:, None, :] - p[None, :, :]
    dist = np.sqrt((diff**2).sum(-1)) + 10.0 * np.eye(n)
    assume(dist.min() >= 2.0)
    if wall:
        gap = draw(st.floats(0.0, 20.0))
        p[:, 2] = (p[:, 2] - p[:, 2].min()) + (1.0 + gap)  # lowest exactly at 1 + gap
    return p


def scaled(m: np.ndarray, a: float = 1.0) -> np.ndarray:
    """Nondimensionalise with the single-sphere mobilities, for well-conditioned checks."""
    n = m.shape[0] // 6
    s = np.tile(np.r_[np.full(3, math.sqrt(6 * PI * a)), np.full(3, math.sqrt(8 * PI * a**3))], n)
    return m * s[:, None] * s[None, :]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(p=chains(wall=False))
def test_free_space_symmetric_positive_definite(p: np.ndarray) -> None:
    m = mobility_matrix(p, 1.0, 1.0)
    assert np.array_equal(m, m.T)
    np.linalg.cholesky(scaled(m))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(p=chains(wall=True))
def test_wall_symmetric_positive_definite(p: np.ndarray) -> None:
    m = mobility_matrix(p, 1.0, 1.0, wall=True)
    assert np.array_equal(m, m.T)
    np.linalg.cholesky(scaled(m))


@settings(max_examples=40, deadline=None)
@given(
    p=st.lists(
        st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)),
        min_size=2,
        max_size=6,
    )
)
def test_overlapping_free_space_stays_positive_definite(p) -> None:
    m = mobility_matrix(np.array(p), 1.0, 1.0)
    assert np.array_equal(m, m.T)
    np.linalg.cholesky(scaled(m) + 1e-12 * np.eye(m.shape[0]))


# ---------------------------------------------------------------------------
# Couplings and reciprocity from independent evaluations
# (m == m.T alone cannot fail: the assembly writes the (j, i) blocks as transposes
# of the (i, j) ones, and a sign flip of both couplings keeps m symmetric and
# positive definite.)
# ---------------------------------------------------------------------------


def random_pair(rng: np.random.Generator, wall: bool) -> np.ndarray:
    """Two unit spheres 2.5-6 radii apart, both at least 1.5 radii above z = 0."""
    p = np.zeros((2, 3))
    p[0] = rng.normal(size=3) * 2 + [0.0, 0.0, 6.0]
    d = rng.normal(size=3)
    p[1] = p[0] + d / np.linalg.norm(d) * rng.uniform(2.5, 6.0)
    if wall:
        p[:, 2] += 1.5 - min(p[:, 2].min(), 1.5)
    return p


def half_curl(field, x: np.ndarray, h: float = 1e-4) -> np.ndarray:
    """``(1/2) ∇ × field`` at ``x`` by central differences."""
    jac = np.empty((3, 3))
    for k in range(3):
        dx = np.zeros(3)
        dx[k] = h
        jac[:, k] = (field(x + dx) - field(x - dx)) / (2 * h)
    return 0.5 * np.array([jac[2, 1] - jac[1, 2], jac[0, 2] - jac[2, 0], jac[1, 0] - jac[0, 1]])


@pytest.mark.parametrize("wall", [False, True])
@pytest.mark.parametrize("source", ["t", "r"])
def test_rotation_is_half_the_vorticity_of_the_flow(wall: bool, source: str) -> None:
    """Sphere i turns at half the vorticity of the flow sphere j's force (or torque)
    makes at i: ``M^r?_ij = (1/2) ∇_i × M^t?_ij``, in free space and above the wall.
    The translation block alone fixes the rotation-from-force and rotation-from-torque
    couplings, sign included."""
    rng = np.random.default_rng(5 + wall)
    for _ in range(3):
        p = random_pair(rng, wall)
        load = rng.normal(size=3)

        def velocity_at(x, p=p, load=load):
            q = p.copy()
            q[0] = x
            return block(mobility_matrix(q, 1.0, 1.0, wall=wall), 0, 1, "t", source) @ load

        omega = block(mobility_matrix(p, 1.0, 1.0, wall=wall), 0, 1, "r", source) @ load
        np.testing.assert_allclose(half_curl(velocity_at, p[0]), omega,
                                   atol=1e-7 * np.abs(omega).max())


@pytest.mark.parametrize("wall", [False, True])
def test_lorentz_reciprocity_from_swapped_calls(wall: bool) -> None:
    """``M^ab_ij = (M^ba_ji)^T`` with each side computed as the receiver-first block of
    its own call (sphere i first, then sphere j first), so no block is the transpose
    the assembly wrote. The 2-sphere blocks are also those of a longer chain."""
    rng = np.random.default_rng(11 + wall)
    chain = np.cumsum(rng.normal(size=(6, 3)), axis=0) * 1.5
    chain[:, 2] += 2.0 - chain[:, 2].min()
    big = mobility_matrix(chain, 1.0, 1.0, wall=wall)
    for i, j in [(0, 3), (2, 5), (4, 1)]:
        ij = mobility_matrix(chain[[i, j]], 1.0, 1.0, wall=wall)
        ji = mobility_matrix(chain[[j, i]], 1.0, 1.0, wall=wall)
        scale = np.abs(ij).max()
        for rows, cols in [("t", "t"), ("r", "r"), ("t", "r"), ("r", "t")]:
            np.testing.assert_allclose(block(ij, 0, 1, rows, cols),
                                       block(ji, 0, 1, cols, rows).T, atol=1e-13 * scale)
            if not wall:  # free space is pairwise additive
                np.testing.assert_allclose(block(big, i, j, rows, cols),
                                           block(ij, 0, 1, rows, cols), atol=1e-13 * scale)
    if wall:  # above a wall too, apart from the self terms of each sphere's own height
        ij = mobility_matrix(chain[[0, 3]], 1.0, 1.0, wall=True)
        np.testing.assert_allclose(block(big, 0, 3, "r", "t"), block(ij, 0, 1, "r", "t"),
                                   atol=1e-13 * np.abs(big).max())


def test_reciprocal_theorem_on_random_loads() -> None:
    """Two loadings of the same chain do equal work on each other's motion,
    ``(F2,T2)·(U1,Ω1) = (F1,T1)·(U2,Ω2)``, for the correct tensors only (above a wall
    the authors' couplings break it by orders of magnitude)."""
    rng = np.random.default_rng(2)
    p = np.cumsum(rng.normal(size=(8, 3)), axis=0) * 2.5
    p[:, 2] += 1.5 - p[:, 2].min()
    for tensors, holds in [("swan-brady", True), ("authors", False)]:
        m = mobility_matrix(p, 1.0, 1.0, wall=True, tensors=tensors)
        ft1, ft2 = rng.normal(size=(2, m.shape[0]))
        lhs, rhs = ft2 @ (m @ ft1), ft1 @ (m @ ft2)
        scale = np.abs(ft1) @ np.abs(m) @ np.abs(ft2)
        assert (abs(lhs - rhs) < 1e-12 * scale) == holds, (tensors, lhs, rhs)


# ---------------------------------------------------------------------------
# Known values
# ---------------------------------------------------------------------------


def test_single_sphere_free_space() -> None:
    a, mu = 0.3, 2.5
    m = mobility_matrix([[0.1, -2.0, 4.0]], a, mu)
    expected = np.diag([1 / (6 * PI * mu * a)] * 3 + [1 / (8 * PI * mu * a**3)] * 3)
    np.testing.assert_allclose(m, expected, rtol=1e-15, atol=0)
    np.testing.assert_allclose(mobility_matrix([[0, 0, 0]], a, mu, tensors="authors"), expected)


@pytest.mark.parametrize("h_over_a", [1.0, 1.5, 3.0, 10.0])
def test_single_sphere_wall_self_mobility(h_over_a: float) -> None:
    a, mu = 0.5, 1.3
    h = h_over_a * a
    m = mobility_matrix([[0.2, 0.7, h]], a, mu, wall=True)
    s = a / h
    par = (1 - 9 * s / 16 + s**3 / 8 - s**5 / 16) / (6 * PI * mu * a)
    perp = (1 - 9 * s / 8 + s**3 / 2 - s**5 / 8) / (6 * PI * mu * a)
    rot_par = (1 - 5 * s**3 / 16) / (8 * PI * mu * a**3)
    rot_perp = (1 - s**3 / 8) / (8 * PI * mu * a**3)
    np.testing.assert_allclose(np.diag(m), [par, par, perp, rot_par, rot_par, rot_perp], rtol=1e-14)
    # rotation from force: omega = a^2 / (64 pi mu h^4) e_z x F (rolling sense), and the
    # translation-torque block is its transpose
    k = a**2 / (64 * PI * mu * h**4)
    np.testing.assert_allclose(block(m, 0, 0, "r", "t"), k * cross_matrix((0, 0, 1)), atol=1e-15)
    np.testing.assert_array_equal(block(m, 0, 0, "t", "r"), block(m, 0, 0, "r", "t").T)
    assert m[4, 0] > 0  # F_x pushes the sphere to roll: omega_y > 0
    # authors: opposite translation-from-torque, rotation-from-force -1/a times correct
    ma = mobility_matrix([[0.2, 0.7, h]], a, mu, wall=True, tensors="authors")
    np.testing.assert_allclose(block(ma, 0, 0, "t", "r"), -block(m, 0, 0, "t", "r"), atol=1e-15)
    np.testing.assert_allclose(block(ma, 0, 0, "r", "t"), -block(m, 0, 0, "r", "t") / a, atol=1e-15)


def test_wall_self_mobility_leading_faxen_lorentz_term() -> None:
    a, mu = 1.0, 1.0
    for h in (1e2, 1e3):
        m = mobility_matrix([[0, 0, h]], a, mu, wall=True)
        rel = m[0, 0] * 6 * PI * mu * a - 1.0
        assert rel == pytest.approx(-9 * a / (16 * h), rel=3 * (a / h) ** 2)
        rel_perp = m[2, 2] * 6 * PI * mu * a - 1.0
        assert rel_perp == pytest.approx(-9 * a / (8 * h), rel=3 * (a / h) ** 2)


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
def test_wall_tends_to_free_space_far_above(tensors: str) -> None:
    a = 0.01
    rng = np.random.default_rng(3)
    p = np.cumsum(rng.normal(size=(6, 3)), axis=0) * 4 * a
    errors = []
    for h_over_a in (1e2, 1e4):
        q = p + [0.0, 0.0, h_over_a * a - p[:, 2].min()]
        free = mobility_matrix(q, a, 1.0, tensors=tensors)
        wall = mobility_matrix(q, a, 1.0, wall=True, tensors=tensors)
        errors.append(rel_err(wall, free))
    assert errors[1] < 1e-4  # leading term 9a/(16h) = 5.6e-5 of the self mobility
    assert errors[1] < errors[0] / 50


def test_far_field_pair_values() -> None:
    a, mu, r = 1.0, 1.0, 5.0
    m = mobility_matrix(two_spheres(r, a), a, mu)
    # receiver 0, source 1: x = r0 - r1 = -r e_x
    tt = block(m, 0, 1, "t", "t")
    np.testing.assert_allclose(
        np.diag(tt),
        [2 * (1 - 2 * a**2 / (3 * r**2)) / (8 * PI * mu * r)]
        + [(1 + 2 * a**2 / (3 * r**2)) / (8 * PI * mu * r)] * 2,
        rtol=1e-14,
    )
    rr = block(m, 0, 1, "r", "r")
    np.testing.assert_allclose(
        np.diag(rr), np.array([2.0, -1.0, -1.0]) / (16 * PI * mu * r**3), rtol=1e-14
    )
    # omega_0 = F_1 x e / (8 pi mu r^2), e = (r0 - r1)/r = -e_x: F = e_y gives +e_z
    rt = block(m, 0, 1, "r", "t")
    assert rt[2, 1] == pytest.approx(1 / (8 * PI * mu * r**2), rel=1e-14)
    # reciprocity: M^tr_ij = (M^rt_ji)^T; the authors have the opposite sign
    np.testing.assert_array_equal(block(m, 0, 1, "t", "r"), block(m, 1, 0, "r", "t").T)
    ma = mobility_matrix(two_spheres(r, a), a, mu, tensors="authors")
    np.testing.assert_allclose(block(ma, 0, 1, "t", "r"), -block(m, 0, 1, "t", "r"))
    np.testing.assert_allclose(block(ma, 0, 1, "r", "t"), block(m, 0, 1, "r", "t"))


def test_overlap_form_hand_values() -> None:
    a, mu, r = 1.0, 1.0, 1.0
    m = mobility_matrix(two_spheres(r, a), a, mu)
    st_, sr = 1 / (6 * PI * mu * a), 1 / (8 * PI * mu * a**3)
    np.testing.assert_allclose(
        np.diag(block(m, 0, 1, "t", "t")), st_ * np.array([1 - 6 / 32, 1 - 9 / 32, 1 - 9 / 32])
    )
    iso = 1 - 27 / 32 + 5 / 64
    np.testing.assert_allclose(
        np.diag(block(m, 0, 1, "r", "r")), sr * np.array([iso + 9 / 32 - 3 / 64, iso, iso])
    )
    assert block(m, 0, 1, "r", "t")[2, 1] == pytest.approx((1 - 3 / 8) / (16 * PI * mu * a**2))


@pytest.mark.parametrize("wall", [False, True])
def test_overlap_form_continuous_at_contact(wall: bool) -> None:
    a = 0.01
    axis = (0.3, -0.5, 0.2)
    h = 3 * a if wall else 0.0
    eps = 1e-9
    inner = mobility_matrix(two_spheres(2 * a * (1 - eps), a, h, axis), a, 1.0, wall=wall)
    outer = mobility_matrix(two_spheres(2 * a * (1 + eps), a, h, axis), a, 1.0, wall=wall)
    assert rel_err(inner, outer) < 1e-8
    # the authors use the far-field form inside 2a: it differs there
    far = mobility_matrix(two_spheres(a, a, h, axis), a, 1.0, wall=wall, tensors="authors")
    near = mobility_matrix(two_spheres(a, a, h, axis), a, 1.0, wall=wall)
    assert rel_err(far, near) > 1e-2


def test_coincident_spheres_act_as_one() -> None:
    a, mu = 0.2, 1.0
    m = mobility_matrix([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]], a, mu)
    single = mobility_matrix([[1.0, 2.0, 3.0]], a, mu)
    for i in range(2):
        for j in range(2):
            np.testing.assert_allclose(m[6 * i : 6 * i + 6, 6 * j : 6 * j + 6], single)
    with pytest.raises(ValueError, match="coincide"):
        mobility_matrix([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]], a, mu, tensors="authors")


# ---------------------------------------------------------------------------
# Resistive force theory
# ---------------------------------------------------------------------------


def test_rft_hand_computed_segment() -> None:
    # a = 0.01, mu = 1, dL = 0.02, L = 1, free space, by hand:
    # 1/C_t = ln(9)/(2 pi 0.02) = 17.484957628..., 1/C_n = (ln 9 + 1/2)/(4 pi 0.02) = 10.7319156...
    inv_ct, inv_cn = rft_coefficients(0.01, 1.0, 0.02, 1.0)
    assert inv_ct == pytest.approx(17.48495762830299, rel=1e-13)
    assert inv_cn == pytest.approx(10.731915602800186, rel=1e-13)
    t = np.array([[1.0, 1.0, 0.0]]) / math.sqrt(2.0)
    m = rft_mobility_matrix([[0.0, 0.0, 0.0]], t, 0.01, 1.0, 0.02, 1.0)
    v = m[:3, :3] @ [1.0, 0.0, 0.0]
    # t t/C_t + (I - t t)/C_n applied to e_x, t = (1,1,0)/sqrt 2
    np.testing.assert_allclose(v, [14.108436615551588, 3.376521012751402, 0.0], rtol=1e-13)
    np.testing.assert_allclose(m[3:, 3:], np.eye(3) / (8 * PI * 1e-6), rtol=1e-14)
    assert not m[:3, 3:].any() and not m[3:, :3].any()


@pytest.mark.parametrize(
    "h, branch",
    [(50.0, "far"), (10.0, "middle"), (4.0, "middle"), (1.0, "near"), (0.3, "near")],
)
def test_rft_wall_branches(h: float, branch: str) -> None:
    a, mu, dl, L = 0.01, 0.7, 0.04, 2.0
    two, four = 2 * PI * mu * dl, 4 * PI * mu * dl
    h_abs = h * L
    if branch == "far":
        want = (math.log(2 * L / a) / two, (math.log(2 * L / a) + 0.5) / four)
    elif branch == "middle":
        want = (
            (math.log(2 / a) - 0.807 - 3 * L / (8 * h_abs)) / two,
            (math.log(2 / a) + 0.193 - 3 * L / (4 * h_abs)) / four,
        )
    else:
        want = (math.log(2 * h_abs / a) / two, math.log(2 * h_abs / a) / four)
    got = rft_coefficients(a, mu, dl, L, height=h_abs)
    assert got == pytest.approx(want, rel=1e-14)
    t = np.array([[0.0, 0.0, 3.0]])  # normalised internally
    m = rft_mobility_matrix([[0.0, 0.0, h_abs]], t, a, mu, dl, L, wall=True)
    np.testing.assert_allclose(np.diag(m)[:3], [want[1], want[1], want[0]], rtol=1e-14)


def test_rft_block_diagonal_and_matches_class() -> None:
    rng = np.random.default_rng(0)
    p = rng.normal(size=(5, 3)) + [0, 0, 5]
    t = rng.normal(size=(5, 3))
    m = rft_mobility_matrix(p, t, 0.01, 1.0, 0.02, 1.0)
    mask = np.kron(np.eye(5), np.ones((6, 6))).astype(bool)
    assert not m[~mask].any()
    assert np.array_equal(m, m.T)
    assert np.linalg.eigvalsh(m).min() > 0
    np.testing.assert_array_equal(RFT(0.01, 1.0, 0.02, 1.0).mobility(p, t), m)


# ---------------------------------------------------------------------------
# Interface
# ---------------------------------------------------------------------------


def test_interface_objects() -> None:
    rng = np.random.default_rng(1)
    p = np.cumsum(rng.normal(size=(4, 3)), axis=0) * 0.05 + [0, 0, 1.0]
    t = rng.normal(size=(4, 3))
    ft = rng.normal(size=24)
    rpy = make_hydrodynamics(
        "rpy", radius=0.01, viscosity=1.0, spacing=0.02, length=0.08, wall=True
    )
    assert isinstance(rpy, RPY) and isinstance(rpy, Hydrodynamics)
    first = rpy.mobility(p, t).copy()
    np.testing.assert_array_equal(first, mobility_matrix(p, 0.01, 1.0, wall=True))
    # the class reuses its buffer: a second, different configuration must overwrite all
    # of it (the self blocks too), a smaller one must not see stale entries
    moved = p * 1.3 + [0.0, 0.0, 0.2]
    np.testing.assert_array_equal(rpy.mobility(moved, t),
                                  mobility_matrix(moved, 0.01, 1.0, wall=True))
    np.testing.assert_array_equal(rpy.mobility(p[:2], t[:2]),
                                  mobility_matrix(p[:2], 0.01, 1.0, wall=True))
    np.testing.assert_array_equal(rpy.mobility(p, t), first)
    np.testing.assert_allclose(rpy.velocities(p, t, ft), first @ ft, rtol=1e-12)
    authors = make_hydrodynamics(
        "rpy",
        radius=0.01,
        viscosity=1.0,
        spacing=0.02,
        length=0.08,
        wall=False,
        tensors="authors",
    )
    np.testing.assert_array_equal(
        authors.mobility(p, t), mobility_matrix(p, 0.01, 1.0, tensors="authors")
    )
    rft = make_hydrodynamics(
        "rft",
        radius=0.01,
        viscosity=1.0,
        spacing=0.02,
        length=1.0,
        wall=False,
        tensors="authors",
    )
    assert isinstance(rft, RFT) and isinstance(rft, Hydrodynamics)
    np.testing.assert_array_equal(
        rft.mobility(p, t), rft_mobility_matrix(p, t, 0.01, 1.0, 0.02, 1.0)
    )
    np.testing.assert_allclose(rft.velocities(p, t, ft), rft.mobility(p, t) @ ft)


# ---------------------------------------------------------------------------
# Bad inputs
# ---------------------------------------------------------------------------

GOOD = np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.0]])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"positions": np.zeros(3)}, "positions"),
        ({"positions": np.zeros((2, 2))}, "positions"),
        ({"positions": np.zeros((0, 3))}, "positions"),
        ({"positions": [[0, 0, np.nan]]}, "positions"),
        ({"positions": [[0, 0, np.inf]]}, "positions"),
        ({"positions": "abc"}, "positions"),
        ({"radius": 0.0}, "radius"),
        ({"radius": -1.0}, "radius"),
        ({"radius": np.nan}, "radius"),
        ({"radius": "0.1"}, "radius"),
        ({"radius": True}, "radius"),
        ({"viscosity": 0.0}, "viscosity"),
        ({"viscosity": np.inf}, "viscosity"),
        ({"tensors": "rpy"}, "tensors.*swan-brady.*authors"),
        ({"tensors": None}, "tensors"),
        ({"wall": "yes"}, "wall"),
    ],
)
def test_mobility_matrix_bad_inputs(kwargs: dict, match: str) -> None:
    args = {"positions": GOOD, "radius": 0.01, "viscosity": 1.0, "wall": False}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        mobility_matrix(**args)


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
def test_wall_rejects_spheres_below_one_radius(tensors: str) -> None:
    p = np.array([[0.0, 0.0, 0.05], [0.1, 0.0, 0.004], [0.2, 0.0, 0.02]])
    with pytest.raises(ValueError, match=r"sphere 1 .* z = 0\.004"):
        mobility_matrix(p, 0.01, 1.0, wall=True, tensors=tensors)
    with pytest.raises(ValueError, match="sphere 1"):
        RPY(0.01, 1.0, wall=True, tensors=tensors).mobility(p, None)
    with pytest.raises(ValueError, match="sphere 1"):
        rft_mobility_matrix(p, np.ones((3, 3)), 0.01, 1.0, 0.02, 0.06, wall=True)
    mobility_matrix(p, 0.01, 1.0)  # free space accepts anything
    p[1, 2] = 0.01
    mobility_matrix(p, 0.01, 1.0, wall=True, tensors=tensors)  # touching the wall is allowed


def test_rft_and_factory_bad_inputs() -> None:
    t = np.ones((2, 3))
    with pytest.raises(ValueError, match="tangents"):
        rft_mobility_matrix(GOOD, np.ones((3, 3)), 0.01, 1.0, 0.02, 0.04)
    with pytest.raises(ValueError, match="tangents"):
        rft_mobility_matrix(GOOD, [[1, 0, 0], [0, 0, 0]], 0.01, 1.0, 0.02, 0.04)
    with pytest.raises(ValueError, match="spacing"):
        rft_mobility_matrix(GOOD, t, 0.01, 1.0, -0.02, 0.04)
    with pytest.raises(ValueError, match="length"):
        rft_mobility_matrix(GOOD, t, 0.01, 1.0, 0.02, 0.0)
    with pytest.raises(ValueError, match="not positive"):  # ln(0.09 L / a) < 0
        rft_mobility_matrix(GOOD, t, 0.01, 1.0, 0.02, 0.04)
    with pytest.raises(ValueError, match="height"):
        rft_coefficients(0.01, 1.0, 0.02, 1.0, height=0.001)
    with pytest.raises(ValueError, match="model.*rpy.*rft"):
        make_hydrodynamics("sph", radius=0.01, viscosity=1.0, spacing=0.02, length=1.0, wall=False)
    with pytest.raises(ValueError, match="tensors"):
        make_hydrodynamics(
            "rft", radius=0.01, viscosity=1.0, spacing=0.02, length=1.0, wall=False, tensors="x"
        )
    with pytest.raises(ValueError, match="radius"):
        RPY(-0.01, 1.0)
    with pytest.raises(ValueError, match="viscosity"):
        RFT(0.01, 0.0, 0.02, 1.0)
    with pytest.raises(ValueError, match="force_torque"):
        RPY(0.01, 1.0).velocities(GOOD, t, np.ones(6))


@pytest.mark.parametrize("model", ["rpy", "rft"])
@pytest.mark.parametrize("wall", [False, True])
def test_mobility_returns_fresh_arrays_or_fills_out(model, wall) -> None:
    """Like numpy: a new array per call, or the caller's ``out``, never a shared buffer."""
    rng = np.random.default_rng(3)
    p = np.cumsum(rng.normal(size=(5, 3)), axis=0) * 0.05 + [0, 0, 1.0]
    t = rng.normal(size=(5, 3))
    hydro = make_hydrodynamics(model, radius=0.01, viscosity=1.0, spacing=0.02, length=1.0,
                               wall=wall)
    first = hydro.mobility(p, t)
    kept = first.copy()
    second = hydro.mobility(p * 1.2 + [0, 0, 0.1], t[::-1])
    assert second is not first and not np.shares_memory(first, second)
    np.testing.assert_array_equal(first, kept)  # the second call left the first result alone
    out = np.full((30, 30), np.nan)
    assert hydro.mobility(p, t, out=out) is out
    np.testing.assert_array_equal(out, kept)
    for bad in (np.empty((30, 29)), np.empty((30, 30), dtype=np.float32),
                np.empty((30, 30), order="F")):
        with pytest.raises(ValueError, match="out must be"):
            hydro.mobility(p, t, out=bad)


@pytest.mark.parametrize("model", [
    RPY(0.01, 1.0), RPY(0.01, 1.0, wall=True), RPY(0.01, 1.0, tensors="authors"),
    RPY(0.01, 1.0, wall=True, tensors="authors"), RFT(0.01, 1.0, 0.02, 1.0),
    RFT(0.01, 1.0, 0.02, 1.0, wall=True)], ids=repr)
def test_a_model_declares_symmetry_exactly_when_its_matrix_is_symmetric(model) -> None:
    """The solver reads a model's C-ordered mobility as Fortran-ordered when the model says
    it is symmetric (:func:`flagellum.hydro.base.mobility_is_symmetric`): the declaration
    must match the matrix, bit for bit, on a bent chain above the wall."""
    from flagellum.hydro.base import mobility_is_symmetric
    from flagellum.solver.jacobian import SelfMobility

    rng = np.random.default_rng(7)
    pos = np.cumsum(rng.standard_normal((12, 3)) * 0.02, axis=0) + [0.0, 0.0, 0.5]
    tangents = rng.standard_normal((12, 3))
    tangents /= np.linalg.norm(tangents, axis=1)[:, None]
    m = model.mobility(pos, tangents)
    assert mobility_is_symmetric(model) == np.array_equal(m, m.T)
    assert mobility_is_symmetric(model) == (not getattr(model, "tensors", "") == "authors")
    local = SelfMobility(12, 0.01, 1.0)
    assert mobility_is_symmetric(local)
    assert np.array_equal(local.mobility(pos, tangents), local.mobility(pos, tangents).T)
