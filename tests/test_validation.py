"""The near-wall validations (flagellum.validation) against exact limits and published forms."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from flagellum.cli import app
from flagellum.hydro import mobility_matrix
from flagellum.validation import run_validation
from flagellum.validation.doublet import doublet_rotation_rate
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
    assert {"h_over_a", "r_over_a", "rotation_rate"} <= rows[0].keys()
    assert min(row["h_over_a"] for row in rows) < 1.01
    assert max(row["h_over_a"] for row in rows) >= 10.0
    # thesis fig. 10.3 (F-T): saturates at about 0.11 near the wall, small above h = 2a
    peak = result["summary"]["swan-brady_a0.01"]["peak_rotation_rate"]
    assert 0.08 < peak < 0.12
    assert all(abs(row["rotation_rate"]) < 0.01 for row in rows if row["h_over_a"] >= 2.0)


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
