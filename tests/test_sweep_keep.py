"""What a sweep keeps of each run (the sweep file's ``keep``), and ``--full-run``.

``"analysed"`` (the default) keeps the analysed frames in single precision, compressed,
without the checkpoint; ``"full"`` the run file as simulated; ``"record"`` no file. The
record is made from the whole run whatever is kept, a reduced file read again gives the
same analysis, a change of ``skip_cycles`` that the reduced file no longer covers makes
the point run again, and ``--full-run KEY -o RUN.nc`` makes the point's whole run again,
bitwise.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from flagellum.analysis import beat_report
from flagellum.cli import app
from flagellum.config import ConfigError
from flagellum.store import KEPT_FROM_ATTR, run_attributes
from flagellum.sweep import load_sweep, run_sweep

BASE = """\
[filament]
segments = 8
[driving]
S = [0.0, 0.0, 9.0]
k = [0.0, 0.0, 12.566370614359172]
[time]
beat_cycles = 16
[initial]
perturbation = 1e-4
[output]
per_beat = 10
"""


def _sweep(folder: Path, keep: str | None, skip: float = 8) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "base.toml").write_text(BASE)
    line = "" if keep is None else f'keep = "{keep}"\n'
    path = folder / "sweep.toml"
    path.write_text(f'base = "base.toml"\ncatalogue = "cat"\nskip_cycles = {skip}\n{line}'
                    '[axes]\n"driving.A" = [15]\n')
    return path


def _record(folder: Path) -> dict:
    (path,) = (folder / "cat" / "runs").glob("*.json")
    return json.loads(path.read_text())


def test_the_default_keeps_the_analysed_frames_in_single_precision(tmp_path) -> None:
    spec = load_sweep(_sweep(tmp_path, None))
    assert spec.keep == "analysed"
    run_sweep(spec, serial=True, quiet=True)
    rec = _record(tmp_path)
    assert rec["status"] == "done" and rec["kept"] == "analysed"
    path = tmp_path / "cat" / rec["run_file"]
    attrs = run_attributes(path)
    with xr.open_dataset(path) as ds:
        assert ds.position.dtype == np.float32 and ds.quaternion.dtype == np.float32
        assert ds.time.dtype == np.float64
        first = float(ds.time[0])
        frames = ds.sizes["time"]
    period = spec.points()[0].config.beat_period
    assert first == pytest.approx(8 * period, rel=1e-9)  # the analysed window's start
    assert frames == 8 * 10 + 1 and attrs["kept_frames"] == 16 * 10 + 1
    assert attrs[KEPT_FROM_ATTR] == pytest.approx(first)
    with xr.open_dataset(path) as ds:
        assert "checkpoint" not in ds.attrs  # (the group is gone: cannot be resumed)
    import h5netcdf

    with h5netcdf.File(path, "r") as f:
        assert "checkpoint" not in f.groups
    # read again, the reduced file gives the record's analysis
    again = beat_report(str(path)).to_dict()
    for name in ("beat_type", "n_frames_analysed"):
        assert again[name] == rec["summary"][name]
    for name in ("beat_frequency", "swimming_speed", "mean_curvature"):
        assert again[name] == pytest.approx(rec["summary"][name], rel=1e-5)


def test_full_keeps_the_run_and_record_keeps_none(tmp_path) -> None:
    run_sweep(load_sweep(_sweep(tmp_path / "full", "full")), serial=True, quiet=True)
    rec = _record(tmp_path / "full")
    with xr.open_dataset(tmp_path / "full" / "cat" / rec["run_file"]) as ds:
        assert ds.position.dtype == np.float64 and ds.sizes["time"] == 16 * 10 + 1
    run_sweep(load_sweep(_sweep(tmp_path / "rec", "record")), serial=True, quiet=True)
    rec2 = _record(tmp_path / "rec")
    assert rec2["kept"] == "record" and rec2["run_file"] == ""
    assert not list((tmp_path / "rec" / "cat" / "runs").glob("*.nc"))
    assert rec2["summary"] == rec["summary"]  # the same analysis, of the whole run


def test_a_later_window_is_analysed_from_the_reduced_file(tmp_path) -> None:
    """skip_cycles raised: the reduced file covers the new window, so the point is
    analysed again without simulating, its file untouched, the growth kept."""
    spec = load_sweep(_sweep(tmp_path, None, skip=8))
    run_sweep(spec, serial=True, quiet=True)
    first = _record(tmp_path)
    path = tmp_path / "cat" / first["run_file"]
    before = (path.stat().st_ino, path.stat().st_mtime_ns)
    result = run_sweep(load_sweep(_sweep(tmp_path, None, skip=12)), serial=True, quiet=True)
    assert result.executed == 1
    rec = _record(tmp_path)
    assert (path.stat().st_ino, path.stat().st_mtime_ns) == before
    assert rec["summary"]["n_frames_analysed"] == 4 * 10 + 1
    assert rec["summary"]["time_start"] == pytest.approx(12 * spec.points()[0].config.beat_period,
                                                         rel=1e-9)
    assert rec["growth_per_beat"] == first["growth_per_beat"]
    assert rec["growth_trend"] == first["growth_trend"]


def test_a_new_skip_the_reduced_file_does_not_cover_runs_again(tmp_path) -> None:
    spec = load_sweep(_sweep(tmp_path, None, skip=8))
    run_sweep(spec, serial=True, quiet=True)
    first = _record(tmp_path)
    result = run_sweep(load_sweep(_sweep(tmp_path, None, skip=4)), serial=True, quiet=True)
    assert result.executed == 1
    rec = _record(tmp_path)
    assert rec["status"] == "done" and not rec["resumed"]
    assert rec["summary"]["n_frames_analysed"] == 12 * 10 + 1 != \
        first["summary"]["n_frames_analysed"]
    with xr.open_dataset(tmp_path / "cat" / rec["run_file"]) as ds:
        assert float(ds.time[0]) == pytest.approx(4 * spec.points()[0].config.beat_period,
                                                  rel=1e-9)


def test_full_run_makes_the_whole_run_again_bitwise(tmp_path) -> None:
    sweep_file = _sweep(tmp_path, None)
    run_sweep(load_sweep(sweep_file), serial=True, quiet=True)
    rec = _record(tmp_path)
    out = tmp_path / "whole.nc"
    runner = CliRunner()
    result = runner.invoke(app, ["sweep", str(sweep_file), "--full-run", rec["key"],
                                 "-o", str(out), "-q"])
    assert result.exit_code == 0, result.output
    with xr.open_dataset(out) as whole, \
            xr.open_dataset(tmp_path / "cat" / rec["run_file"]) as kept:
        assert whole.sizes["time"] == 16 * 10 + 1
        part = whole.sel(time=kept.time)
        np.testing.assert_array_equal(part.position.values.astype(np.float32),
                                      kept.position.values)
        np.testing.assert_array_equal(part.quaternion.values.astype(np.float32),
                                      kept.quaternion.values)
    again = runner.invoke(app, ["sweep", str(sweep_file), "--full-run", rec["key"],
                                "-o", str(out), "-q"])
    assert again.exit_code == 2 and "exists" in again.output  # never overwritten


@pytest.mark.parametrize(("args", "needle"), [
    (["--full-run", "0123456789abcdef", "-o", "x.nc"], "no point"),
    (["--full-run", "0123456789abcdef"], "go together"),
    (["-o", "x.nc"], "go together"),
])
def test_full_run_refuses_bad_options(tmp_path, args, needle) -> None:
    sweep_file = _sweep(tmp_path, None)
    result = CliRunner().invoke(app, ["sweep", str(sweep_file), *args, "-q"])
    assert result.exit_code == 2 and needle in result.output


def test_an_unknown_keep_is_refused(tmp_path) -> None:
    with pytest.raises(ConfigError, match="keep = 'some'"):
        load_sweep(_sweep(tmp_path, "some"))
