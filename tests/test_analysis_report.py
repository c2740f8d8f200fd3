"""The beat report's shape: typed stages, ``to_dict``, ``to_dataset``, the exact-data switch."""

import dataclasses
import json

import numpy as np
import pytest

from flagellum import SIMULATION_TITLE
from flagellum.analysis import BeatReport, Trajectory, TrajectoryError, beat_report
from flagellum.analysis import synthetic as sy

SMALL = {"n_cycles": 6, "frames_per_beat": 16, "n_points": 30}


@pytest.fixture(scope="module")
def helix() -> BeatReport:
    return beat_report(sy.helical_wave(height=0.4, **SMALL), skip_cycles=1.0)


def test_to_dataset_has_time_and_arclength_coordinates_and_units(helix):
    ds = helix.to_dataset()
    t_n, s_n = helix.window.time.size, helix.geometry.centreline.s.size
    assert ds.sizes["time"] == t_n and ds.sizes["s"] == s_n
    np.testing.assert_array_equal(ds["time"].values, helix.window.time)
    np.testing.assert_array_equal(ds["s"].values, helix.geometry.centreline.s)
    for name in ("curvature", "torsion", "tangent_angle"):
        assert ds[name].dims == ("time", "s"), name
    assert ds["position"].dims == ("time", "s", "xyz")
    assert ds["signed_curvature"].dims == ("time", "s_signed")
    assert ds["material_curvature"].dims == ("time", "s_omega", "component")
    for name in ("roll_angle", "height", "out_of_plane", "length"):
        assert ds[name].dims == ("time",), name
    # a simulation-like file in units of L: lengths in L, curvatures in 1/L
    assert ds["position"].attrs["units"] == "L" and ds["s"].attrs["units"] == "L"
    assert ds["curvature"].attrs["units"] == "1/L" and ds["torsion"].attrs["units"] == "1/L"
    assert ds["tangent_angle"].attrs["units"] == "rad"
    assert ds["time"].attrs["units"] == helix.to_dict()["units"]["time"]
    assert all("units" in ds[v].attrs for v in [*ds.data_vars, *ds.coords])
    np.testing.assert_array_equal(ds["torsion"].values, helix.geometry.tau)
    np.testing.assert_array_equal(ds["height"].values, helix.wall.height)


def test_to_dataset_of_2d_microscope_data_in_micrometres():
    wave = sy.project_2d(sy.planar_wave(**SMALL))
    traj = Trajectory(wave.time * 0.05, wave.position * 50.0, None,
                      {"length_units": "um", "time_units": "s"})
    ds = beat_report(traj).to_dataset()
    assert list(ds["xyz"].values) == ["x", "y"]
    assert "torsion" not in ds and "material_curvature" not in ds and "height" not in ds
    assert ds["curvature"].attrs["units"] == "1/µm" and ds["time"].attrs["units"] == "s"


def test_to_dict_is_the_json_and_stages_are_frozen(helix):
    report = helix.to_dict()
    assert json.loads(json.dumps(report, allow_nan=False)) == report
    assert report["beat_type"] == helix.classification.label
    assert report["cycles_analysed"] == pytest.approx(helix.modes.cycles)
    assert report["torsion_free_fraction"] == helix.shape.torsion_free_fraction
    for stage in (helix, helix.record, helix.window, helix.geometry, helix.curvature,
                  helix.modes, helix.recurrence, helix.swimming, helix.roll, helix.wall,
                  helix.shape, helix.classification):
        field = dataclasses.fields(stage)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(stage, field, None)


def _noisy(attrs_extra: dict) -> Trajectory:
    w = sy.planar_wave(n_cycles=6, noise=2e-3)
    return Trajectory(w.time, w.position, None, {**w.attrs, **attrs_extra})


@pytest.mark.parametrize(
    ("attrs", "exact"),
    [
        ({}, False),  # no attribute, another title: measured data, smoothed
        ({"title": SIMULATION_TITLE}, True),  # a run file from before exact_positions
        ({"exact_positions": 1}, True),
        ({"exact_positions": np.int8(0), "title": SIMULATION_TITLE}, False),  # attribute wins
    ],
)
def test_exact_defaults_to_the_file_attribute_then_the_title(attrs, exact):
    rep = beat_report(_noisy(attrs))
    assert rep.record.exact is exact
    assert rep.geometry.centreline.smoothed is (not exact)


def test_exact_argument_overrides_the_file():
    sim = _noisy({"exact_positions": 1})
    assert beat_report(sim, exact=False).geometry.centreline.smoothed is True
    assert beat_report(_noisy({}), exact=True).geometry.centreline.smoothed is False


def test_bad_exact_positions_attribute_is_a_clear_error():
    with pytest.raises(TrajectoryError, match="exact_positions.*must be 1"):
        beat_report(_noisy({"exact_positions": "yes"}))
