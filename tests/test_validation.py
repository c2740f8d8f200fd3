"""The near-wall validations (flagellum.validation) against exact limits and published forms."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from flagellum.cli import app
from flagellum.hydro import mobility_matrix
from flagellum.validation import multiblob as mb
from flagellum.validation import run_validation
from flagellum.validation._doublet_reference import LEVELS as REFERENCE_LEVELS
from flagellum.validation._doublet_reference import TABLE as REFERENCE_TABLE
from flagellum.validation.doublet import doublet_reference, doublet_rotation_rate
from flagellum.validation.rod_drag import rod_drag_coefficients
from flagellum.validation.wall_limits import (
    PUBLISHED_SELF_COEFFICIENTS,
    RADIUS,
    VISCOSITY,
    brenner_perpendicular_mobility,
    configuration,
    far_wall_difference,
    faxen_parallel_mobility,
    self_term_coefficients,
    spectrum,
)

runner = CliRunner()


@pytest.fixture(autouse=True)
def _one_blas_thread():
    """Small dense eigenproblems: BLAS threads only cost time on a shared machine."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


# -- doublet ---------------------------------------------------------------------------


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
def test_doublet_does_not_turn_in_free_space(tensors: str) -> None:
    for h, r in [(1.1, 2.0), (1.5, 3.0), (3.0, 12.0)]:
        assert abs(doublet_rotation_rate(h, r, tensors=tensors, wall=False)) < 1e-12


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
def test_doublet_stops_turning_far_from_the_wall(tensors: str) -> None:
    near = abs(doublet_rotation_rate(1.1, 2.0, tensors=tensors))
    far = abs(doublet_rotation_rate(1e4, 2.0, tensors=tensors))
    assert near > 1e-2
    assert far < 1e-6 * near


def test_doublet_far_apart_is_twice_the_single_sphere_coupling() -> None:
    # r -> oo: Omega = 2 U_y / r with U_y = a² T / (64 π μ h⁴) (Goldman, Cox & Brenner 1967)
    for h in (1.2, 2.0, 4.0):
        r = 1e5
        expected = 1.0 / (4.0 * h**4 * r)
        assert doublet_rotation_rate(h, r) == pytest.approx(expected, rel=1e-4)


def test_doublet_rate_does_not_depend_on_the_radius_with_correct_couplings() -> None:
    for h, r in [(1.05, 2.0), (1.5, 4.0)]:
        a_small = doublet_rotation_rate(h, r, radius=0.01)
        assert doublet_rotation_rate(h, r, radius=1.0) == pytest.approx(a_small, rel=1e-9)
        # the authors' rate does (their couplings mix a and a²)
        auth = [doublet_rotation_rate(h, r, tensors="authors", radius=a) for a in (0.01, 1.0)]
        assert abs(auth[0] / auth[1]) > 10.0


def test_doublet_rows_and_the_thesis_saturation() -> None:
    result = run_validation("doublet")
    rows = [row for row in result["rows"] if row["tensors"] == "swan-brady"]
    assert {"h_over_a", "r_over_a", "rotation_rate", "reference_rotation_rate",
            "reference_method"} <= rows[0].keys()
    with_ref = [row for row in rows if row["reference_rotation_rate"] is not None]
    assert {(row["r_over_a"], row["h_over_a"]) for row in with_ref} == set(REFERENCE_TABLE)
    assert all(row["reference_method"].startswith("rigid multiblob") for row in with_ref)
    assert min(row["h_over_a"] for row in rows) < 1.01
    assert max(row["h_over_a"] for row in rows) >= 10.0
    # thesis fig. 10.3 (F-T): saturates at about 0.11 near the wall, small above h = 2a
    peak = result["summary"]["swan-brady_a0.01"]["peak_rotation_rate"]
    assert 0.08 < peak < 0.12
    assert all(abs(row["rotation_rate"]) < 0.01 for row in rows if row["h_over_a"] >= 2.0)


# -- multiblob reference -----------------------------------------------------------------


def _radii(n: np.ndarray) -> tuple[float, float]:
    """Translational and rotational hydrodynamic radii of a 6x6 mobility (mu = 1)."""
    return 1.0 / (6.0 * math.pi * n[0, 0]), (1.0 / (8.0 * math.pi * n[3, 3])) ** (1.0 / 3.0)


def test_icosphere_counts_and_symmetry() -> None:
    for level, count in enumerate((12, 42, 162)):
        u = mb.icosphere(level)
        assert u.shape == (count, 3)
        np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, rtol=1e-14)
        for axis in range(3):  # mirror-symmetric in each coordinate plane
            mirrored = u.copy()
            mirrored[:, axis] *= -1.0
            d = np.linalg.norm(mirrored[:, None] - u[None], axis=2).min(axis=1)
            assert d.max() < 1e-12


def test_multiblob_shell_tends_to_the_sphere_in_free_space() -> None:
    # uncalibrated shells (R_g = a, a_b = half the spacing): both radii -> a with refinement
    trans, rot = [], []
    for level in (0, 1, 2):
        s = mb.calibrated_shell(level)
        probe = mb.Shell(level, 1.0, 1.0, s.blob_radius / s.geometric_radius, 1.0, 1.0)
        t, r = _radii(mb.body_mobility(np.zeros((1, 3)), probe))
        trans.append(t - 1.0)
        rot.append(r - 1.0)
    assert trans[0] > trans[1] > trans[2] > 0.0 and trans[2] < 0.06
    assert rot[0] > rot[1] > rot[2] > 0.0 and rot[2] < 0.05
    # calibrated: 1/(8 pi mu a^3) exactly, 1/(6 pi mu a) to a residual that falls
    residual = []
    for level in (0, 1, 2):
        t, r = _radii(mb.single_sphere_mobility(None, level))
        assert r == pytest.approx(1.0, rel=1e-12)
        residual.append(t - 1.0)
    assert 0.0 < residual[2] < residual[1] < residual[0] < 0.03 and residual[2] < 0.006
    # isotropic, and no translation-rotation coupling in free space
    n = mb.single_sphere_mobility(None, 2)
    np.testing.assert_allclose(np.diag(n)[:3], n[0, 0], rtol=1e-12)
    assert np.abs(n[:3, 3:]).max() < 1e-12 * n[0, 0]


@pytest.mark.parametrize("level", [0, 1, 2])
def test_multiblob_doublet_does_not_turn_in_free_space(level: int) -> None:
    for h, r in [(1.5, 2.3), (3.0, 6.0)]:
        assert abs(mb.multiblob_doublet_rate(h, r, level, wall=False)) < 1e-12


def test_multiblob_sphere_far_from_the_wall() -> None:
    # coupling -> (3/32)(a/h)^4/(6 pi mu a^2) (Goldman, Cox & Brenner 1967) with an O(a/h)
    # correction; parallel translation -> Faxen's series
    ratios = []
    for h in (10.0, 20.0, 40.0):
        n = mb.single_sphere_mobility(h, 2)
        coupling = 6.0 * math.pi * n[0, 4] / (3.0 / 32.0 / h**4)
        assert 6.0 * math.pi * n[4, 0] / (3.0 / 32.0 / h**4) == pytest.approx(coupling,
                                                                             rel=1e-6)
        ratios.append(coupling)
        assert 6.0 * math.pi * n[0, 0] == pytest.approx(faxen_parallel_mobility(h), rel=0.01)
        assert 6.0 * math.pi * n[2, 2] == pytest.approx(brenner_perpendicular_mobility(h),
                                                        rel=0.01)
    assert ratios[0] < ratios[1] < ratios[2]
    assert abs(ratios[2] - 1.0) < 0.03
    for h, ratio in zip((10.0, 20.0, 40.0), ratios, strict=True):
        assert abs(ratio - 1.0) < 1.2 / h


def test_multiblob_sphere_near_the_wall_is_brenners_sphere() -> None:
    # Brenner's perpendicular mobility is exact at every height; the F-T level is not
    for h in (1.5, 2.0, 3.0):
        n = mb.single_sphere_mobility(h, 2)
        exact = brenner_perpendicular_mobility(h)
        assert 6.0 * math.pi * n[2, 2] == pytest.approx(exact, rel=0.025)
        if h < 3.0:  # 22 % and 5 % off at the F-T level, 1.8 % and 1.2 % at 162 blobs
            ft = mobility_matrix(np.array([[0.0, 0.0, h]]), 1.0, 1.0, wall=True)
            ft_error = abs(ft[2, 2] * 6.0 * math.pi / exact - 1.0)
            assert abs(6.0 * math.pi * n[2, 2] / exact - 1.0) < 0.5 * ft_error


def test_multiblob_refuses_blobs_at_the_wall_and_interpenetrating_shells() -> None:
    shell = mb.calibrated_shell(2)
    low = mb.lowest_height(shell)
    assert low == pytest.approx(shell.geometric_radius + shell.blob_radius, rel=1e-12)
    mb.single_sphere_mobility(low + 1e-9, 2)
    with pytest.raises(ValueError, match="blob radius"):
        mb.single_sphere_mobility(low - 1e-3, 2)
    with pytest.raises(ValueError, match="interpenetrate"):
        mb.multiblob_doublet_rate(3.0, 1.9, 2)


def test_multiblob_chunked_blob_mobility_is_the_whole_one() -> None:
    shell = mb.calibrated_shell(1)
    pos = np.concatenate([shell.blobs + [0.0, 0.0, 1.3], shell.blobs + [3.0, 0.0, 1.3]])
    whole = mb._tt_blocks(pos, shell.blob_radius, 1.0, True)
    np.testing.assert_array_equal(mb._tt_blocks(pos, shell.blob_radius, 1.0, True, chunk=30),
                                  whole)


def test_shipped_reference_is_what_the_code_computes() -> None:
    assert REFERENCE_LEVELS == mb.REFERENCE_LEVELS
    assert set(REFERENCE_TABLE) == {(r, h) for r in mb.REFERENCE_SEPARATIONS
                                    for h in mb.REFERENCE_HEIGHTS}
    for key in [(2.3, 1.2), (4.0, 2.0), (6.0, 10.0)]:
        r, h = key
        for level, stored in zip(REFERENCE_LEVELS[:3], REFERENCE_TABLE[key][:3], strict=True):
            assert mb.multiblob_doublet_rate(h, r, level) == pytest.approx(stored, rel=1e-9)


def test_multiblob_reference_converges_and_the_ft_level_departs_near_the_wall() -> None:
    for (r, h), values in REFERENCE_TABLE.items():
        rate, err = doublet_reference(h, r)
        assert rate > 0.0 and err / rate < 0.07
        if h >= 1.2:  # levels 1-3 all reach: the change shrinks with refinement or is < 1 %
            last = abs(values[3] - values[2])
            assert last < abs(values[2] - values[1]) or last < 0.01 * rate
    for r in mb.REFERENCE_SEPARATIONS:
        ref, _ = doublet_reference(1.2, r)
        assert doublet_rotation_rate(1.2, r) > 1.8 * ref  # F-T about twice too fast
    ref, err = doublet_reference(10.0, 6.0)
    assert doublet_rotation_rate(10.0, 6.0) == pytest.approx(ref, rel=0.03)
    ref, _ = doublet_reference(10.0, 2.3)
    assert doublet_rotation_rate(10.0, 2.3) < 0.3 * ref  # F-T misses the stresslets


@pytest.mark.slow
def test_multiblob_reference_at_642_and_2562_blobs() -> None:
    stored = REFERENCE_TABLE[(3.0, 1.2)]
    fine = mb.multiblob_doublet_rate(1.2, 3.0, 3)
    assert fine == pytest.approx(stored[3], rel=1e-9)
    assert mb.multiblob_doublet_rate(1.2, 3.0, 4) == pytest.approx(fine, rel=0.003)
    for h, tol in [(1.1, 0.06), (1.2, 0.005), (1.5, 0.005), (3.0, 0.005)]:
        n = mb.single_sphere_mobility(h, 3)
        assert 6.0 * math.pi * n[2, 2] == pytest.approx(brenner_perpendicular_mobility(h),
                                                        rel=tol)


# -- rod drag --------------------------------------------------------------------------


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
def test_rod_drag_tends_to_free_space(tensors: str) -> None:
    free = rod_drag_coefficients(None, tensors)
    far = rod_drag_coefficients(1e7, tensors)
    np.testing.assert_allclose(far, free, rtol=1e-6)
    assert free[1] == pytest.approx(free[2], rel=1e-12)  # no wall: normal = binormal
    near = rod_drag_coefficients(0.05, tensors)
    assert near[0] > 1.5 * free[0] and near[2] > near[1]


def test_rod_drag_rows() -> None:
    result = run_validation("rod-drag")
    row = result["rows"][0]
    assert {"h_over_L", "tangential", "normal_over_tangential",
            "binormal_over_tangential"} <= row.keys()
    far = [r for r in result["rows"] if r["tensors"] == "swan-brady"][-1]
    assert far["tangential"] == pytest.approx(1.0, abs=0.01)


@pytest.mark.slow
def test_rod_drag_log_slopes_of_slender_body_theory() -> None:
    # a << h << L: 1/C_n and 1/C_b grow like ln(h)/(4πμ) (Katz et al. 1975)
    n = 200
    c = np.array([rod_drag_coefficients(h / (2 * n), segments=n) for h in (16.0, 32.0)])
    slope = np.diff(1.0 / c, axis=0)[0] / math.log(2.0)
    np.testing.assert_allclose(slope[1:], 1.0 / (4.0 * math.pi), rtol=0.08)
    assert slope[0] == pytest.approx(1.0 / (2.0 * math.pi), rel=0.25)


# -- wall limits -----------------------------------------------------------------------


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
@pytest.mark.parametrize("name", ["sphere", "doublet", "rod-parallel", "wave-tilted-45"])
def test_rpy_wall_mobility_tends_to_free_space(name: str, tensors: str) -> None:
    assert far_wall_difference(name, "rpy", tensors, height_over_a=1e8) < 1e-6
    assert far_wall_difference(name, "rpy", tensors, height_over_a=10.0) > 1e-3


def test_wall_rft_far_branch_is_not_the_free_space_rft() -> None:
    # a documented limit: Katz's ln(2L/a) against Lighthill's ln(0.09 L/a)
    assert far_wall_difference("rod-parallel", "rft", height_over_a=1e8) > 1.0


@pytest.mark.parametrize("name", ["sphere", "doublet", "rod-parallel", "rod-pitched-30",
                                  "rod-upright", "wave-tilted-45"])
def test_correct_wall_mobility_is_spd_down_to_contact(name: str) -> None:
    for h in (1.0, 1.3, 2.0):
        pos, _ = configuration(name, h * RADIUS)
        lam, asym = spectrum(mobility_matrix(pos, RADIUS, VISCOSITY, wall=True))
        assert lam > 0.1 and asym < 1e-12


def test_authors_wall_mobility_is_indefinite() -> None:
    pos, _ = configuration("rod-parallel", 2.0 * RADIUS)
    lam, asym = spectrum(mobility_matrix(pos, RADIUS, VISCOSITY, wall=True, tensors="authors"))
    assert lam < -1.0 and asym > 1.0
    free, _ = spectrum(mobility_matrix(pos, RADIUS, VISCOSITY, tensors="authors"))
    assert free > 0.0  # the free-space part alone is not the culprit


def test_self_terms_have_the_published_far_field_coefficients() -> None:
    got = self_term_coefficients("swan-brady")
    for key, value in PUBLISHED_SELF_COEFFICIENTS.items():
        assert got[key] == pytest.approx(value, rel=1e-6), key
    auth = self_term_coefficients("authors")
    assert auth["coupling"] == pytest.approx(-3.0 / 32.0, rel=1e-6)  # opposite sign
    assert auth["coupling_rotation_from_force"] == pytest.approx(-3.0 / 32.0 / RADIUS, rel=1e-6)


def test_published_sphere_mobilities() -> None:
    # Brenner (1961), table: alpha = 1 -> lambda = 3.0361, alpha = 2 -> 1.4129
    assert 1.0 / brenner_perpendicular_mobility(math.cosh(1.0)) == pytest.approx(3.0361, abs=2e-4)
    assert 1.0 / brenner_perpendicular_mobility(math.cosh(2.0)) == pytest.approx(1.4129, abs=2e-4)
    assert faxen_parallel_mobility(1e4) == pytest.approx(1.0 - 9.0 / 16e4, rel=1e-9)


# -- command line ----------------------------------------------------------------------


def test_cli_validate_json_and_figure(tmp_path) -> None:
    fig = tmp_path / "doublet.png"
    out = runner.invoke(app, ["validate", "doublet", "--json", "-o", str(fig)])
    assert out.exit_code == 0, out.output
    data = json.loads(out.stdout)
    assert data["name"] == "doublet" and {r["tensors"] for r in data["rows"]} == {
        "swan-brady", "authors"}
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = runner.invoke(app, ["validate", "doublet", "-o", str(fig)])
    assert again.exit_code == 4 and "--force" in again.output
    assert runner.invoke(app, ["validate", "doublet", "-o", str(fig), "--force"]).exit_code == 0


def test_cli_validate_bad_input(tmp_path) -> None:
    out = runner.invoke(app, ["validate", "doublets"])
    assert out.exit_code == 2 and "rod-drag" in out.output
    out = runner.invoke(app, ["validate", "doublet", "-o", str(tmp_path / "x.pdf")])
    assert out.exit_code == 2
    out = runner.invoke(app, ["validate", "doublet", "-o", str(tmp_path / "no" / "x.png")])
    assert out.exit_code == 4


@pytest.mark.slow
def test_wall_limits_summary_states_the_limits() -> None:
    result = run_validation("wall-limits")
    row = result["rows"][0]
    assert {"tensors", "configuration", "h_over_a", "min_eigenvalue"} <= row.keys()
    summary = result["summary"]
    assert set(summary["smallest_spd_h_over_a"]["swan-brady"].values()) == {1.0}
    assert set(summary["smallest_spd_h_over_a"]["authors"].values()) == {None}
    assert all(v["min_eigenvalue"] < 0
               for v in summary["most_negative_eigenvalue"]["authors"].values())
    assert all(v["rpy_swan-brady"] < 1e-6 for v in summary["far_wall"].values())
