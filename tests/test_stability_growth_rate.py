"""``growth_rate_per_beat`` of a stability point is ln |μ|, the Floquet exponent per beat.

A perturbation of the planar beat along the leading Floquet mode is multiplied by the
leading multiplier μ every beat, so it grows like ``exp(t ln|μ| / T)``: ``ln |μ|`` per beat
is negative where the planar beat is stable (|μ| < 1) and positive where it is unstable,
and ``flagellum stability --json`` divides it by the period in seconds for
``physical.growth_rate_per_s``. Issue 31: writing it as |μ| instead (always positive) left
the suite green. The checks:

* the field equals ``ln`` of the other fields' leading modulus (``leading_multiplier``,
  ``leading_multiplier_complex``, ``multipliers[0]``);
* undriven (A = 0), about the straight rod, it is minus the slowest out-of-plane bending
  rate of the linear operator times the period (the free–free beam's decay per beat);
* at two points of the thesis's fig. 5.5(a) (k = 4π, local drag; docs/reports/stability.md):
  S = 5, A = 5 (|μ| = 0.33 at N = 50, stable) it is negative, and S = 12, A = 20 (|μ| = 21 at
  N = 50, unstable) positive — here at N = 20 (|μ| = 0.32 and 5.4·10³, the same verdicts);
* the CLI's ``growth_rate_per_s`` is that ln |μ| over the period in seconds, negative for the
  undriven rod.

The two driven points use a looser periodic orbit than the default (``rtol`` 1e-4 and a
shape tolerance of 1e-3 rad instead of 1e-8 and 1e-7): measured, their leading multipliers
move by 6e-6 and 3e-3 relative (0.3208384 against 0.3208403, 5383.6 against 5398.2), far
from deciding the sign, and each point costs about 1 s of CPU instead of 6 s.
"""

from __future__ import annotations

import json
import math
from functools import partial
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import flagellum.stability.point as point_module
from flagellum import SimulationConfig
from flagellum.cli import app
from flagellum.planar import periodic_orbit, planar_rod
from flagellum.stability import OutOfPlaneOperator, stability_point


def config(segments: int, radius: float, S: float, A: float, k: float) -> SimulationConfig:
    return SimulationConfig(
        filament={"segments": segments, "spacing": 1.0 / segments, "radius": radius},
        fluid={"model": "rft"},
        driving={"S": [0, 0, S], "A": [0, 0, A], "k": [0, 0, k]},
    )


def assert_rate_is_log_of_leading_modulus(out: dict) -> None:
    """``growth_rate_per_beat`` against the other fields of the same result."""
    rate = out["growth_rate_per_beat"]
    assert rate == pytest.approx(math.log(out["leading_multiplier"]), rel=1e-12, abs=1e-15)
    assert rate == pytest.approx(math.log(math.hypot(*out["leading_multiplier_complex"])),
                                 rel=1e-12, abs=1e-15)
    assert rate == pytest.approx(math.log(out["multipliers"][0]), rel=1e-12, abs=1e-15)
    assert (rate < 0.0) == out["stable"]


def slowest_bending_rate(cfg: SimulationConfig) -> float:
    """The slowest non-rigid decay rate (1/time) of the out-of-plane operator about the
    straight, undriven rod: the first free–free bending mode."""
    rod = planar_rod(cfg)
    state = rod.state(0.0, np.zeros(rod.segments + 2))
    rates = -np.sort(np.linalg.eigvals(OutOfPlaneOperator(rod).matrix(state)).real)[::-1]
    assert np.all(np.abs(rates[:3]) < 1e-6 * rates[3])  # the three rigid-body motions
    return float(rates[3])


def test_undriven_growth_rate_is_minus_the_beam_decay_per_beat() -> None:
    """A = 0: the straight rod only relaxes; ln |μ| = −(slowest bending rate) × T < 0."""
    cfg = config(30, 0.002, S=9.0, A=0.0, k=4 * math.pi)
    out = stability_point(cfg, beats=1, steps=60)
    assert_rate_is_log_of_leading_modulus(out)
    expected = -slowest_bending_rate(cfg) * out["period"]
    assert expected < -0.05  # a visible decay per beat, not a rounding-level one
    assert out["growth_rate_per_beat"] == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("S, A, stable", [(5.0, 5.0, True), (12.0, 20.0, False)],
                         ids=["S5-A5-stable", "S12-A20-unstable"])
def test_growth_rate_sign_at_thesis_points(monkeypatch: pytest.MonkeyPatch, S: float, A: float,
                                          stable: bool) -> None:
    """Fig. 5.5(a), k = 4π, local drag: ln |μ| < 0 at the stable S = 5, A = 5 and > 0 at the
    unstable S = 12, A = 20 (both far from |μ| = 1 at any resolution we have run)."""
    monkeypatch.setattr(point_module, "periodic_orbit",
                        partial(periodic_orbit, rtol=1e-4, tolerance=1e-3))
    out = stability_point(config(20, 0.01, S=S, A=A, k=4 * math.pi), beats=1, steps=20)
    assert out["stable"] is stable
    assert_rate_is_log_of_leading_modulus(out)
    if stable:
        assert -2.0 < out["growth_rate_per_beat"] < -0.5  # ln 0.32 = −1.14
    else:
        assert out["growth_rate_per_beat"] > 2.0  # ln 5.4e3 = +8.6 at N = 20


def test_cli_growth_rate_per_second_is_log_multiplier_over_period(tmp_path: Path) -> None:
    """``flagellum stability --json`` with [physical]: ``growth_rate_per_s`` = ln |μ| / T(s),
    negative for the relaxing undriven rod, and the text line prints the same signed rate."""
    path = tmp_path / "human.toml"
    path.write_text("[physical]\nlength_um = 50.0\nviscosity_mpas = 1.0\n"
                    "bending_stiffness_pn_um2 = 1000.0\n"
                    "[filament]\nsegments = 20\nspacing = 0.05\nradius = 0.005\n")
    args = ["stability", "--config", str(path), "--S", "9", "--A", "0", "--k",
            str(4 * math.pi), "--beats", "1", "--steps", "40"]
    res = CliRunner().invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    phys = out["physical"]
    assert phys["period_s"] == pytest.approx(out["period"] * phys["time_scale_s"], rel=1e-12)
    per_s = math.log(out["leading_multiplier"]) / phys["period_s"]
    assert per_s < 0.0
    assert phys["growth_rate_per_s"] == pytest.approx(per_s, rel=1e-12)
    line = CliRunner().invoke(app, args).stdout
    assert f"growth rate {per_s:+.4g} per s" in line
    assert f"(rate {math.log(out['leading_multiplier']):+.4g})" in line
