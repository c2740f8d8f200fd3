"""Step control: convergence order, adaptive steps, exact frame times, resuming."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from flagellum import SimulationConfig, run, simulate
from flagellum.config import config_from_dict


def small(time: dict, output: dict | None = None) -> SimulationConfig:
    return SimulationConfig(
        filament={"segments": 20, "radius": 0.025, "spacing": 0.05},
        driving={"S": [0, 0, 6.0], "A": [0, 0, 10.0], "k": [0, 0, 2 * np.pi]},
        time=time,
        output=output or {"per_beat": 4},
        initial={"perturbation": 0.0},
        solver={"tolerance": 1e-10, "max_iterations": 400},
    )


def final_positions(spb: int, driving_time: str) -> np.ndarray:
    ds = simulate(small({"steps_per_beat": spb, "beat_cycles": 0.5,
                         "driving_time": driving_time}))
    return ds.position.values[-1]


@pytest.mark.parametrize("driving_time, order", [("end", 2.0), ("start", 1.0)])
def test_convergence_order(driving_time, order):
    """Driving at the step end is second order in time; at the start (the reference's
    choice) the one-step lag makes it first order."""
    ref = final_positions(640, driving_time)
    e1 = np.abs(final_positions(40, driving_time) - ref).max()
    e2 = np.abs(final_positions(80, driving_time) - ref).max()
    measured = np.log2(e1 / e2)
    assert measured == pytest.approx(order, abs=0.35), (e1, e2)


def test_adaptive_lands_on_frames_and_meets_tolerance():
    tol = 1e-4
    cfg = small({"adaptive": True, "error_tolerance": tol, "beat_cycles": 1,
                 "driving_time": "end", "steps_per_beat": 50}, {"per_beat": 8})
    ds = simulate(cfg)
    np.testing.assert_allclose(ds.time.values, np.arange(9) * cfg.beat_period / 8,
                               rtol=1e-13, atol=0)
    fine = simulate(small({"steps_per_beat": 640, "beat_cycles": 1, "driving_time": "end"},
                          {"per_beat": 8}))
    # the global error stays within a few hundred local tolerances over a beat
    err = np.abs(ds.position.values - fine.position.values).max() / cfg.length
    assert err < 300 * tol
    # a tighter tolerance takes more steps and is more accurate
    tight = simulate(config_from_dict({**cfg.to_dict(), "time": {
        **cfg.to_dict()["time"], "error_tolerance": tol / 10}}))
    assert tight.step.values[-1] > ds.step.values[-1]
    err_tight = np.abs(tight.position.values - fine.position.values).max() / cfg.length
    assert err_tight < err


def test_adaptive_resume_matches(tmp_path):
    base = {"adaptive": True, "error_tolerance": 1e-4, "driving_time": "end",
            "steps_per_beat": 50}
    whole = run(small({**base, "beat_cycles": 1.0}), tmp_path / "whole.nc")
    part = tmp_path / "part.nc"
    run(small({**base, "beat_cycles": 0.5}), part)
    resumed = run(small({**base, "beat_cycles": 1.0}), part, resume=True)
    assert whole.completed and resumed.completed
    a = xr.load_dataset(tmp_path / "whole.nc", engine="h5netcdf")
    b = xr.load_dataset(part, engine="h5netcdf")
    np.testing.assert_array_equal(a.time.values, b.time.values)
    np.testing.assert_array_equal(a.step.values, b.step.values)
    assert np.abs(a.position.values - b.position.values).max() < 1e-9
