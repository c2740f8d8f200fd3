"""``flagellum analyze | plot | animate`` from the command line."""

import json

import h5netcdf
import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from flagellum.analysis import synthetic as sy
from flagellum.analysis import write_trajectory
from flagellum.cli import app

FAST = {"n_cycles": 10, "frames_per_beat": 20, "n_points": 40}
REQUIRED = [
    "beat_type",
    "beat_frequency",
    "beat_frequency_hz",
    "pod_variance",
    "swimming_speed",
    "roll_rate",
    "mean_curvature",
    "mean_abs_torsion",
    "accumulation_height",
]
runner = CliRunner()


def _json(args):
    result = runner.invoke(app, ["analyze", *map(str, args), "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    out = {}
    out["rolling"] = d / "rolling.nc"
    write_trajectory(out["rolling"], sy.rolling_planar_wave(roll=0.2, **FAST))
    out["wall"] = d / "wall.nc"
    write_trajectory(
        out["wall"],
        sy.planar_wave(height=(0.6, 0.2, 2.0), n_cycles=16, frames_per_beat=16, n_points=30),
    )
    # a file with nothing but time and position, under other dimension names
    wave = sy.planar_wave(omega=4.0, **FAST)
    out["bare"] = d / "bare.nc"
    with h5netcdf.File(out["bare"], "w") as f:
        f.dimensions = {"frame": wave.n_frames, "bead": wave.n_points, "component": 3}
        f.create_variable("time", ("frame",), float)[...] = wave.time
        f.create_variable("position", ("frame", "bead", "component"), float)[...] = wave.position
    out["rigid"] = d / "rigid.nc"
    write_trajectory(out["rigid"], sy.rigid_helix(n_frames=60, drive_frequency=2 * np.pi))
    return out


def test_json_has_every_required_key(files):
    r = _json([files["rolling"]])
    for key in REQUIRED:
        assert key in r, key
    assert r["beat_type"] == "rolling-planar"
    assert r["beat_frequency"] == pytest.approx(1.0, abs=2e-3)
    assert r["beat_frequency_hz"] == pytest.approx(1.0, abs=2e-3)
    assert r["roll_rate"] == pytest.approx(-0.2, rel=3e-3)
    assert r["accumulation_height"] is None and r["wall"] is False
    assert all(isinstance(v, float) for v in r["pod_variance"])
    assert r["pod_variance"] == sorted(r["pod_variance"], reverse=True)


def test_nulls_where_quantities_do_not_apply(files):
    r = _json([files["rigid"]])
    assert r["beat_type"] == "undetermined"
    for key in ("beat_frequency", "beat_frequency_hz", "roll_rate"):
        assert r[key] is None
    assert r["mean_curvature"] == pytest.approx(8.0, rel=0.01)
    assert r["mean_abs_torsion"] == pytest.approx(4.0, rel=0.01)


def test_wall_file_gives_accumulation_height(files):
    r = _json([files["wall"]])
    assert r["wall"] is True
    assert r["accumulation_height"] == pytest.approx(0.2, abs=3e-3)


def test_skip_cycles_discards_the_transient(files):
    full = _json([files["rolling"]])
    cut = _json([files["rolling"], "--skip-cycles", 4])
    assert full["cycles_analysed"] == pytest.approx(10.0)
    assert cut["cycles_analysed"] == pytest.approx(6.0)
    assert cut["n_frames_analysed"] == full["n_frames_analysed"] - 4 * 20
    assert cut["time_start"] == pytest.approx(4.0)


def test_file_without_attributes_and_drive_frequency_option(files):
    bare = _json([files["bare"]])
    assert bare["drive_frequency"] is None
    assert bare["beat_frequency"] is None  # no driving frequency to normalise by
    f_beat = 4.0 / (2 * np.pi)
    assert bare["beat_frequency_hz"] == pytest.approx(f_beat, rel=2e-3)
    assert bare["beat_type"] == "planar"  # cycles are measured beats
    assert bare["swimming_speed"] == pytest.approx(0.05, abs=1e-3)
    given = _json([files["bare"], "--drive-frequency", 4.0])
    assert given["drive_frequency_source"] == "option"
    assert given["beat_frequency"] == pytest.approx(1.0, abs=2e-3)
    half = _json([files["bare"], "--drive-frequency", 2.0])
    assert half["beat_frequency"] == pytest.approx(2.0, abs=4e-3)
    assert half["beat_frequency_hz"] == pytest.approx(f_beat, rel=2e-3)
    skipped = _json([files["bare"], "--skip-cycles", 2])  # measured beats
    assert skipped["cycles_analysed"] == pytest.approx(8.0, abs=0.1)


def test_human_readable_summary(files):
    result = runner.invoke(app, ["analyze", str(files["rolling"])])
    assert result.exit_code == 0
    assert "rolling-planar" in result.stdout


def _bad(tmp_path):
    missing = tmp_path / "missing.nc"
    text = tmp_path / "text.nc"
    text.write_text("hello")
    no_pos = tmp_path / "nopos.nc"
    with h5py.File(no_pos, "w") as f:
        f["time"] = np.arange(20.0)
    shape = tmp_path / "shape.nc"
    with h5py.File(shape, "w") as f:
        f["time"] = np.arange(20.0)
        f["position"] = np.zeros((20, 4, 4))
    short = tmp_path / "short.nc"
    write_trajectory(short, sy.planar_wave(n_cycles=1, frames_per_beat=5, n_points=20))
    return {"missing": missing, "text": text, "nopos": no_pos, "shape": shape, "short": short}


@pytest.mark.parametrize(
    "case, words",
    [
        ("missing", "no such file"),
        ("text", "not a NetCDF"),
        ("nopos", "'position'"),
        ("shape", "component axis"),
        ("short", "at least 8"),
    ],
)
def test_bad_input_gives_message_and_nonzero_exit(tmp_path, case, words):
    path = _bad(tmp_path)[case]
    result = runner.invoke(app, ["analyze", str(path), "--json"])
    assert result.exit_code == 2
    assert words in result.stderr
    assert "Traceback" not in result.output + result.stderr
    assert len(result.stderr.strip().splitlines()) == 1  # one paragraph
    assert result.stdout == ""


def test_skip_too_many_cycles_is_an_input_error(files):
    result = runner.invoke(app, ["analyze", str(files["rolling"]), "--skip-cycles", "50"])
    assert result.exit_code == 2 and "remain" in result.stderr


def test_plot_and_animate_commands(files, tmp_path):
    out = tmp_path / "figs"
    result = runner.invoke(app, ["plot", str(files["wall"]), "-o", str(out), "--dpi", "40"])
    assert result.exit_code == 0, result.output
    names = {p.name for p in out.iterdir()}
    for name in (
        "beat_cycle",
        "kymographs",
        "pod_modes",
        "limit_cycle",
        "spectra",
        "head_trajectory",
    ):
        assert f"{name}.png" in names
    gif = tmp_path / "beat.gif"
    result = runner.invoke(
        app, ["animate", str(files["rolling"]), "-o", str(gif), "--max-frames", "4", "--fps", "5"]
    )
    assert result.exit_code == 0, result.output
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    bad = runner.invoke(app, ["animate", str(files["rolling"]), "-o", str(tmp_path / "x.avi")])
    assert bad.exit_code == 2 and ".mp4 or .gif" in bad.stderr
