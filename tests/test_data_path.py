"""One data path from a run to its analysis and figures: the Dataset that ``simulate()``
returns, a run folder, and a run opened with ``open_run`` give the same beat report, the
same wall report and the same figures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagellum import SimulationConfig, simulate
from flagellum.analysis import beat_report
from flagellum.analysis.trajectory import TrajectoryError, from_dataset, read_trajectory
from flagellum.analysis.wall import wall_report
from flagellum.store import open_run

DRIVE = {"S": [0, 0, 9.0], "A": [0, 0, 10.0], "k": [0, 0, 4 * math.pi]}
FILAMENT = {"segments": 20, "radius": 0.01, "spacing": 0.05}


def _config(**sections) -> SimulationConfig:
    base = {"filament": FILAMENT, "driving": DRIVE, "time": {"beat_cycles": 6},
            "output": {"per_beat": 20}}
    for key, value in sections.items():
        base[key] = {**base.get(key, {}), **value}
    return SimulationConfig(**base)


@pytest.fixture(scope="module")
def free_run(tmp_path_factory):
    cfg = _config()
    folder = tmp_path_factory.mktemp("runs") / "free"
    return simulate(cfg), simulate(cfg, folder), folder


def _without_source(report: dict) -> dict:
    return {k: v for k, v in report.items() if k != "source"}


def test_beat_report_of_the_simulate_dataset_is_that_of_its_run_folder(free_run):
    in_memory, _, folder = free_run
    from_memory = beat_report(in_memory, skip_cycles=1).to_dict()
    from_folder = beat_report(folder, skip_cycles=1).to_dict()
    from_open = beat_report(open_run(folder), skip_cycles=1).to_dict()
    assert from_memory["n_frames"] == 121 and from_memory["beat_type"] == "planar"
    assert from_memory["beat_frequency"] == pytest.approx(1.0, abs=0.01)
    assert _without_source(from_memory) == _without_source(from_folder)
    assert from_open == from_folder  # the opened run says where it came from
    assert from_open["source"] == str(folder)


def test_the_trajectory_of_a_dataset_is_the_one_read_from_its_file(free_run):
    _, written, folder = free_run
    a, b = from_dataset(written), read_trajectory(folder)
    np.testing.assert_array_equal(a.time, b.time)
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.quaternion, b.quaternion)
    assert a.attrs["exact_positions"] == 1 and a.attrs["title"] == b.attrs["title"]
    with pytest.raises(TrajectoryError, match="no variable 'position'"):
        from_dataset(written.drop_vars("position"))


def test_a_plain_array_still_needs_a_frame_rate(free_run):
    in_memory = free_run[0]
    with pytest.raises(TrajectoryError, match="needs a frame_rate"):
        beat_report(in_memory.position.values)
    rate = 1.0 / float(np.diff(in_memory.time.values)[0])
    rep = beat_report(in_memory.position.values, frame_rate=rate).to_dict()
    assert rep["n_frames"] == 121


def test_figures_of_the_simulate_dataset(free_run, tmp_path):
    from flagellum.viz import save_figures

    written = save_figures(free_run[0], tmp_path, skip_cycles=1)
    assert {p.stem for p in written} >= {"beat_cycle", "kymographs", "spectra"}
    assert all(p.stat().st_size > 1000 for p in written)


def test_wall_report_of_the_simulate_dataset_is_that_of_its_run_file(tmp_path):
    cfg = _config(fluid={"wall_height": 0.12}, initial={"pitch_deg": 5.0})
    in_memory = simulate(cfg)
    simulate(cfg, tmp_path / "w.nc")
    from_memory = wall_report(in_memory, window_beats=3)
    from_file = wall_report(tmp_path / "w.nc", window_beats=3)
    assert _without_source(from_memory) == _without_source(from_file)
    assert len(from_memory["windows"]) == 2 and from_file["source"] == str(tmp_path / "w.nc")


def test_a_data_array_of_centrelines_is_still_an_array(free_run):
    """A DataArray (which has a to_dataset method) is read as the array it holds, with its
    frame rate, not taken for a track."""
    in_memory = free_run[0]
    rate = 1.0 / float(np.diff(in_memory.time.values)[0])
    plain = beat_report(in_memory.position.values, frame_rate=rate).to_dict()
    for array in (in_memory.position, in_memory.position.rename(None)):
        assert beat_report(array, frame_rate=rate).to_dict() == plain
