"""Near-wall runs: starting pose, the settle stop, which stop happened, the wall report."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from flagellum import SimulationConfig
from flagellum.analysis.wall import wall_report
from flagellum.cli import app
from flagellum.config import ConfigError, config_from_dict
from flagellum.problem import initial_state
from flagellum.rotations import frames
from flagellum.simulation import run
from flagellum.stops import stop_reason

runner = CliRunner()

SMALL = {"segments": 12, "radius": 0.01, "spacing": 0.02}  # L = 0.24
DRIVE = {"S": [0, 0, 9.0], "A": [0, 0, 12.0]}


def small(**sections):
    base = {"filament": SMALL, "driving": DRIVE, "fluid": {"wall_height": 0.1}}
    for key, value in sections.items():
        base[key] = {**base.get(key, {}), **value}
    return SimulationConfig(**base)


# -- configuration ---------------------------------------------------------------------


@pytest.mark.parametrize("initial, message", [
    ({"pitch_deg": 91.0}, "[initial] pitch_deg = 91.0 must lie in [-90, 90]"),
    ({"roll_deg": -181}, "[initial] roll_deg = -181 must lie in [-180, 180]"),
    ({"roll_deg": True}, "[initial] roll_deg = true must be a number"),
    ({"align": True}, "[initial] align needs [initial] start_from"),
    ({"start_from": "x.nc", "pitch_deg": 5.0}, "needs [initial] align = true"),
])
def test_bad_pose_settings_are_refused(initial, message):
    with pytest.raises(ConfigError) as err:
        config_from_dict({"initial": initial})
    assert message in str(err.value)


def test_settle_settings_need_a_wall_and_beats():
    with pytest.raises(ConfigError, match="settle_beats needs a wall"):
        config_from_dict({"time": {"settle_beats": 10}})
    with pytest.raises(ConfigError, match="settle_tolerance needs"):
        config_from_dict({"fluid": {"wall_height": 1.0}, "time": {"settle_tolerance": 0.1}})
    with pytest.raises(ConfigError, match="at least 2"):
        config_from_dict({"fluid": {"wall_height": 1.0}, "time": {"settle_beats": 1}})
    cfg = config_from_dict({"fluid": {"wall_height": 1.0},
                            "time": {"settle_beats": 10, "settle_tolerance": 0.001},
                            "initial": {"pitch_deg": 3.0, "roll_deg": 45.0}})
    assert config_from_dict(cfg.to_dict()) == cfg


# -- starting pose ---------------------------------------------------------------------


def test_pitch_and_roll_turn_the_rod_about_its_head():
    cfg = small(initial={"pitch_deg": 10.0, "roll_deg": 90.0, "perturbation": 0.0})
    state = initial_state(cfg)
    pos = state.positions
    np.testing.assert_allclose(pos[0], [0.0, 0.0, 0.1], atol=1e-15)
    axis = (pos[-1] - pos[0]) / np.linalg.norm(pos[-1] - pos[0])
    np.testing.assert_allclose(axis, [np.cos(np.radians(10)), 0, np.sin(np.radians(10))],
                               atol=1e-12)  # head lowest: pointing at the wall
    d = frames(state.quaternions)
    np.testing.assert_allclose(d[:, :, 2], np.tile([0.0, -1.0, 0.0], (12, 1)), atol=1e-12)


def test_a_pose_that_dips_below_2a_is_refused():
    cfg = small(fluid={"wall_height": 0.03}, initial={"pitch_deg": -20.0})
    with pytest.raises(ConfigError, match=r"\[initial\] pitch_deg: segment 11"):
        initial_state(cfg)


def test_align_places_a_free_space_frame_at_the_wall(tmp_path):
    # the earlier run swims in free space in an arbitrary pose
    free = SimulationConfig(filament=SMALL, driving=DRIVE, time={"beat_cycles": 0.6},
                            output={"per_beat": 10},
                            initial={"pitch_deg": 40.0, "roll_deg": 60.0})
    run(free, tmp_path / "free.nc")
    cfg = small(fluid={"wall_height": 0.2},
                initial={"start_from": str(tmp_path / "free.nc"), "align": True,
                         "perturbation": 0.0, "roll_deg": 90.0})
    pos = initial_state(cfg).positions
    np.testing.assert_allclose(pos[0], [0.0, 0.0, 0.2], atol=1e-12)
    centred = pos - pos.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred)
    assert sv[2] < 0.2 * sv[1]  # a bent, planar frame
    assert abs(vt[0, 0]) > 0.95  # long axis along x
    assert abs(vt[2, 1]) > 0.99  # rolled by 90 degrees: the plane normal along y
    assert pos[-1, 0] > pos[0, 0]  # head to tail along +x


# -- stops -----------------------------------------------------------------------------


def test_settle_stop_is_recorded(tmp_path):
    cfg = small(time={"beat_cycles": 6, "settle_beats": 2, "settle_tolerance": 0.5},
                output={"per_beat": 10})
    result = run(cfg, tmp_path / "settle.nc")
    assert stop_reason(result.status) == "settled", result.status
    report = wall_report(tmp_path / "settle.nc", window_beats=1)
    assert report["stop"] == "settled"
    assert report["beats"]["beat"][-1] < 4  # stopped after 3 complete beats, not 6


def test_strict_settle_tolerance_does_not_stop(tmp_path):
    cfg = small(time={"beat_cycles": 3, "settle_beats": 2, "settle_tolerance": 1e-9},
                output={"per_beat": 10})
    assert run(cfg, None).status == "completed"


def test_wall_contact_is_told_apart_from_settling(tmp_path):
    cfg = SimulationConfig(filament={"segments": 20, "radius": 0.025, "spacing": 0.05},
                           fluid={"wall_height": 0.05}, time={"dt": 1e-4, "steps": 50},
                           initial={"perturbation": 1e-2})
    status = run(cfg, None).status
    assert stop_reason(status) == "wall", status
    assert stop_reason("completed") is None


def test_simulate_exits_0_when_settled_and_3_at_the_wall(tmp_path):
    import tomli_w

    settle = small(time={"beat_cycles": 6, "settle_beats": 2, "settle_tolerance": 0.5},
                   output={"per_beat": 10})
    contact = SimulationConfig(filament={"segments": 20, "radius": 0.025, "spacing": 0.05},
                               fluid={"wall_height": 0.05}, time={"dt": 1e-4, "steps": 50},
                               initial={"perturbation": 1e-2})
    codes = {}
    for name, cfg in (("settle", settle), ("contact", contact)):
        path = tmp_path / f"{name}.toml"
        path.write_text(tomli_w.dumps(cfg.to_dict()))
        out = runner.invoke(app, ["simulate", str(path), "-o", str(tmp_path / f"{name}.nc"),
                                  "-q"])
        codes[name] = out.exit_code
    assert codes == {"settle": 0, "contact": 3}
    report = json.loads(runner.invoke(app, ["analyze", str(tmp_path / "settle.nc"),
                                            "--json"]).stdout)
    assert "ended early" not in report["beat_type_reason"]
    assert any("settled" in note for note in report["notes"])


# -- wall report -----------------------------------------------------------------------


@pytest.mark.parametrize("roll, plane_angle", [(0.0, 0.0), (90.0, 90.0)])
def test_wall_report_measures_the_pose(tmp_path, roll, plane_angle):
    cfg = small(fluid={"wall_height": 0.12}, time={"beat_cycles": 4},
                initial={"pitch_deg": 5.0, "roll_deg": roll}, output={"per_beat": 20})
    run(cfg, tmp_path / "w.nc")
    report = wall_report(tmp_path / "w.nc", window_beats=2)
    beats = report["beats"]
    assert len(beats["beat"]) == 4 and len(report["windows"]) == 2
    assert beats["head_height"][0] == pytest.approx(0.12 / 0.24, abs=0.02)
    assert beats["pitch_deg"][0] == pytest.approx(5.0, abs=1.5)
    assert beats["beat_plane_wall_angle_deg"][0] == pytest.approx(plane_angle, abs=10.0)
    assert report["windows"][0]["beat_type"] in ("planar", "undetermined")
    out = runner.invoke(app, ["wall-report", str(tmp_path / "w.nc"), "--json",
                              "--window-beats", "2"])
    assert out.exit_code == 0, out.output
    assert json.loads(out.stdout)["windows"][1]["start_beat"] == pytest.approx(2.0)


def test_wall_report_refuses_free_space(tmp_path):
    free = SimulationConfig(filament=SMALL, driving=DRIVE, time={"beat_cycles": 0.5},
                            output={"per_beat": 20})
    run(free, tmp_path / "free.nc")
    out = runner.invoke(app, ["wall-report", str(tmp_path / "free.nc")])
    assert out.exit_code == 2 and "above a wall" in out.output
    assert runner.invoke(app, ["wall-report", str(tmp_path / "none.nc")]).exit_code == 2


# -- local drag does not bring a swimmer to the wall -----------------------------------


@pytest.mark.slow
def test_rft_swimmer_does_not_approach_the_wall_while_rpy_does(tmp_path):
    """Thesis sec. 7.2 / fig. 7.4: with wall RFT a planar swimmer parallel to the wall
    neither descends nor tilts; with RPY it pitches towards the wall and descends (the
    start of accumulation; the full run to 0.2-0.3 L takes thousands of beats, see
    docs/reports/wall.md)."""
    heights = {}
    for model in ("rft", "rpy"):
        cfg = SimulationConfig(driving={"S": [0, 0, 9.0], "A": [0, 0, 12.0]},
                               fluid={"model": model, "wall_height": 1.5},
                               time={"beat_cycles": 60}, output={"per_beat": 20})
        run(cfg, tmp_path / f"{model}.nc")
        rep = wall_report(tmp_path / f"{model}.nc", window_beats=20)
        heights[model] = rep
    rft, rpy = heights["rft"]["beats"], heights["rpy"]["beats"]
    rft_drop = rft["centroid_height"][0] - rft["centroid_height"][-1]
    rpy_drop = rpy["centroid_height"][0] - rpy["centroid_height"][-1]
    numbers = (rft_drop, rpy_drop, rft["pitch_deg"][-1], rpy["pitch_deg"][-1])
    assert abs(rft_drop) < 1e-5 and abs(rft["pitch_deg"][-1]) < 1e-3, numbers
    assert rpy_drop > 1e-4 and rpy["pitch_deg"][-1] > 0.01, numbers


def test_a_sweep_counts_a_settled_run_as_done_and_a_wall_contact_as_failed(tmp_path):
    """The settle stop is an end the configuration asked for: the point is done,
    analysed (its accumulation height) and marked ``stop = settled``; the 2a stop is a
    failure with its reason and ``stop = wall``."""
    import csv

    from flagellum.sweep import load_sweep, run_sweep

    (tmp_path / "base.toml").write_text(
        "[filament]\nsegments = 12\nradius = 0.01\nspacing = 0.02\n"
        "[fluid]\nwall_height = 0.021\n"
        "[driving]\nS = [0.0, 0.0, 9.0]\nA = [0.0, 0.0, 12.0]\n"
        "[time]\nbeat_cycles = 20\nsettle_beats = 8\nsettle_tolerance = 0.5\n"
        "[output]\nper_beat = 10\n")
    (tmp_path / "sweep.toml").write_text(
        'base = "base.toml"\ncatalogue = "cat"\nskip_cycles = 0\n'
        '[axes]\n"initial.roll_deg" = [0.0, 90.0]\n')
    run_sweep(load_sweep(tmp_path / "sweep.toml"), serial=True)
    with open(tmp_path / "cat" / "runs.csv", newline="") as fh:
        rows = {float(r["initial.roll_deg"]): r for r in csv.DictReader(fh)}
    # beat plane parallel to the wall 2.1a above it: settles; turned across it: touches
    settled, dived = rows[0.0], rows[90.0]
    assert settled["status"] == "done" and settled["stop"] == "settled", settled
    assert settled["reason"] == "" and settled["beat_type"] != ""
    assert float(settled["time_end"]) < 10 * 2 * np.pi / 9.0**4  # stopped at beat 9
    assert settled["accumulation_reason"] != ""
    assert dived["status"] == "failed" and dived["stop"] == "wall", dived
    assert "below 2a" in dived["reason"]
