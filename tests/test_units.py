"""Physical units: the thesis's own conversions (chapters 4 and 6) as worked examples."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from flagellum import units
from flagellum.cli import app
from flagellum.config import ConfigError, config_from_toml
from flagellum.store import run_attributes

runner = CliRunner()
SEA_URCHIN = {"length_um": 50.0, "viscosity_mpas": 1.0, "bending_stiffness_pn_um2": 1000.0}


def S_of(viscosity: float, length: float = 50.0, stiffness: float = 1000.0) -> float:
    return units.swimming_number(length, viscosity, stiffness, 35.0)


def test_definitions_by_hand():
    # S = L (mu omega / K_B)^(1/4): 50 µm, 1 mPa s = 1e-3 pN s/µm², 1000 pN µm², 35 Hz
    by_hand = 50.0 * (1e-3 * 2 * math.pi * 35.0 / 1000.0) ** 0.25
    assert units.swimming_number(50.0, 1.0, 1000.0, 35.0) == pytest.approx(by_hand, rel=1e-12)
    assert units.amplitude_number(200.0, 50.0, 1000.0) == pytest.approx(10.0)
    assert units.elastohydrodynamic_time(50.0, 1.0, 1000.0) == pytest.approx(1e-3 * 50**4 / 1e3)


def test_sea_urchin_chapter_4_viscosity_ratios():
    """Ch. 4: 1500 and 4000 times the viscosity of water give about 6 and 8 times S."""
    assert S_of(1500.0) / S_of(1.0) == pytest.approx(6.0, abs=0.25)
    assert S_of(4000.0) / S_of(1.0) == pytest.approx(8.0, abs=0.1)
    # "initial sperm numbers of 2-3" then give helical beating at S 12-19
    assert 12.0 < 2.0 * 1500**0.25 and 3.0 * 1500**0.25 < 19.0


def test_bull_sperm_chapter_6():
    """Ch. 6: 1.6 times longer and 4-5 times stiffer than sea urchin: A falls by about
    60 % (the same moment), S rises slightly; 5 cP and 150 cP are 1.5 and 3.5 times S."""
    for stiffer in (4.0, 5.0):
        a_ratio = units.amplitude_number(100.0, 80.0, 1000.0 * stiffer) / \
            units.amplitude_number(100.0, 50.0, 1000.0)
        assert a_ratio == pytest.approx(1.6 / stiffer)
        assert 0.3 <= a_ratio <= 0.4  # "A decreasing by 60 %"
        s_ratio = S_of(1.0, 80.0, 1000.0 * stiffer) / S_of(1.0)
        assert 1.05 < s_ratio < 1.14  # "S increasing slightly by 5-10 %" (1.07-1.13)
    assert S_of(5.0) / S_of(1.0) == pytest.approx(1.5, abs=0.01)
    assert S_of(150.0) / S_of(1.0) == pytest.approx(3.5, abs=0.01)
    assert units.viscosity_ratio_for(3.5) == pytest.approx(150.0, rel=0.01)


def test_inverse_conversions():
    S = units.swimming_number(45.0, 20.0, 3000.0, 12.0)
    assert units.beat_frequency(S, 45.0, 20.0, 3000.0) == pytest.approx(12.0, rel=1e-12)
    assert units.moment_amplitude(units.amplitude_number(70.0, 45.0, 3000.0), 45.0,
                                  3000.0) == pytest.approx(70.0)
    sc = units.scales(50.0, 1.0, 1000.0, S=9.0, A=10.0)
    # one drive period is 2 pi / S^4 time units of the L = mu = K_B = 1 configuration
    assert sc.period_s == pytest.approx(2 * math.pi / 9.0**4 * sc.time_scale_s)
    with pytest.raises(ValueError, match="not both"):
        units.scales(50.0, 1.0, 1000.0, 35.0, S=9.0)
    with pytest.raises(ValueError, match="length_um must be a positive"):
        units.swimming_number(-1.0, 1.0, 1.0, 1.0)


def test_physical_section_sets_S_and_A_and_rejects_contradictions():
    base = "[physical]\n" + "".join(f"{k} = {v}\n" for k, v in SEA_URCHIN.items())
    cfg = config_from_toml(base + "frequency_hz = 35.0\nmoment_amplitude_pn_um = 200.0\n")
    assert cfg.driving.S[2] == pytest.approx(units.swimming_number(50.0, 1.0, 1000.0, 35.0))
    assert cfg.driving.A[2] == pytest.approx(10.0)
    assert cfg.physical_scales.frequency_hz == pytest.approx(35.0)
    assert config_from_toml(cfg.to_toml()) == cfg  # written back, read back
    with pytest.raises(ConfigError, match=r"\[physical\] frequency_hz"):
        config_from_toml(base + "frequency_hz = 35.0\n[driving]\nS = [0.0, 0.0, 9.0]\n")
    with pytest.raises(ConfigError, match="missing: bending_stiffness_pn_um2"):
        config_from_toml("[physical]\nlength_um = 50\nviscosity_mpas = 1\n")
    with pytest.raises(ConfigError, match="viscosity_mpas"):
        config_from_toml(base.replace("viscosity_mpas = 1.0", "viscosity_mpas = -1.0"))
    # without [physical] nothing changes, and the section is not written
    assert "physical" not in config_from_toml("").to_toml()


def test_run_file_and_analysis_in_physical_units(tmp_path):
    from flagellum.analysis import beat_report
    from flagellum.simulation import simulate

    text = ("[physical]\nlength_um = 50.0\nviscosity_mpas = 1.0\n"
            "bending_stiffness_pn_um2 = 1000.0\nfrequency_hz = 35.0\n"
            "[filament]\nsegments = 12\nradius = 0.04\nspacing = 0.0833333333333\n"
            "[time]\nbeat_cycles = 0.5\nsteps_per_beat = 40\n[output]\nper_beat = 40\n"
            "[initial]\nperturbation = 0.0\n")
    cfg = config_from_toml(text)
    path = tmp_path / "run.nc"
    simulate(cfg, path)
    attrs = run_attributes(path)
    assert float(np.ravel(attrs["length_scale_um"])[0]) == pytest.approx(50.0 / cfg.length)
    time_scale = float(np.ravel(attrs["time_scale_s"])[0])
    # one drive period in the file's time is 1/35 s
    assert cfg.beat_period * time_scale == pytest.approx(1 / 35.0, rel=1e-9)
    report = beat_report(path).to_dict()
    assert report["units"]["length"] == "L"
    assert report["units"]["beat_frequency_hz"] == "Hz"
    assert report["physical"]["time_scale_s"] == pytest.approx(time_scale)
    assert report["physical"]["length_um"] == pytest.approx(50.0, rel=1e-6)


def test_units_command_both_ways():
    r = runner.invoke(app, ["units", "--length", "50", "--stiffness", "1000", "--frequency",
                            "35", "--moment", "200", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["A"] == pytest.approx(10.0)
    back = runner.invoke(app, ["units", "--length", "50", "--stiffness", "1000", "--S",
                               str(out["S"]), "--A", "10", "--json"])
    assert json.loads(back.stdout)["frequency_hz"] == pytest.approx(35.0)
    assert json.loads(back.stdout)["moment_amplitude_pn_um"] == pytest.approx(200.0)
    bad = runner.invoke(app, ["units", "--length", "50", "--stiffness", "-3", "--S", "9"])
    assert bad.exit_code == 2 and "--stiffness must be a positive" in bad.stderr
    none = runner.invoke(app, ["units", "--length", "50", "--stiffness", "3"])
    assert none.exit_code == 2 and "--frequency" in none.stderr
