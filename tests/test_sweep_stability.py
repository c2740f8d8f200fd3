"""Stability maps through ``flagellum sweep`` and their overlay in ``flagellum phasemap``.

The sweep's points are tiny (8 segments, 10 Radau steps per period, A = 0: the straight
rod is its own periodic beat, so a point costs well under a second); the overlay is
checked on hand-made tables whose boundary is known exactly.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flagellum.cli import app
from flagellum.config import ConfigError, config_from_toml
from flagellum.stability import stability_point
from flagellum.sweep import load_sweep, run_sweep
from flagellum.sweep.keys import run_key
from flagellum.viz.phasemap import Catalogue, MapError, stability_boundary

BASE = """\
[filament]
segments = 8
spacing = 0.125
radius = 0.005
[fluid]
model = "rft"
[driving]
A = [0.0, 0.0, 0.0]
k = [0.0, 0.0, 12.566370614359172]
"""

SWEEP = """\
base = "base.toml"
catalogue = "cat"
[stability]
beats = 2
steps = 10
[axes]
"driving.S" = [0, 9]
"fluid.model" = ["rft", "rpy"]
"""

TIMING = ("seconds", "cpu_seconds")


def write_sweep(folder: Path, text: str = SWEEP) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "base.toml").write_text(BASE)
    (folder / "sweep.toml").write_text(text)
    return folder / "sweep.toml"


def raw_table(catalogue: Path) -> list[dict[str, str]]:
    with open(catalogue / "runs.csv", newline="") as fh:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(fh)]


@pytest.mark.parametrize("extra, words", [
    ("[stability]\nbeat = 3\n", "no key 'beat'"),
    ("[stability]\nbeats = 0\n", "beats = 0 must be a whole number >= 1"),
    ("[stability]\nsteps = 2.5\n", "steps = 2.5"),
    ("skip_cycles = 3\n[stability]\n", "skip_cycles"),
    ("stability = 5\n", "[stability] must be a table"),
])
def test_bad_stability_settings_are_one_clear_error(tmp_path, extra, words):
    path = write_sweep(tmp_path, 'base = "base.toml"\n' + extra
                       + '[axes]\n"driving.S" = [8, 9]\n')
    with pytest.raises(ConfigError) as err:
        load_sweep(path)
    assert words in str(err.value)


def test_stability_points_have_their_own_keys(tmp_path):
    plain = load_sweep(write_sweep(tmp_path / "a", '[axes]\n"driving.S" = [8, 9]\n'))
    linear = load_sweep(write_sweep(tmp_path / "b", '[stability]\n[axes]\n"driving.S" = [8, 9]\n'))
    longer = load_sweep(write_sweep(tmp_path / "c", '[stability]\nbeats = 6\n'
                                    '[axes]\n"driving.S" = [8, 9]\n'))
    assert linear.stability == {"beats": 5, "steps": 200, "seed": 0}
    keys = [{p.key for p in s.points()} for s in (plain, linear, longer)]
    assert keys[0] == {run_key(p.config) for p in plain.points()}
    assert not keys[0] & keys[1] and not keys[1] & keys[2] and len(keys[1]) == 2
    assert json.loads(json.dumps(linear.describe()))["stability"] == linear.stability


@pytest.fixture(scope="module")
def serial(tmp_path_factory) -> Path:
    """The 2 × 2 stability sweep in this process (the S = 0 points fail: no beat)."""
    folder = tmp_path_factory.mktemp("serial")
    result = run_sweep(load_sweep(write_sweep(folder)), serial=True)
    assert result.counts == {"done": 2, "failed": 2, "running": 0, "pending": 0}
    return folder / "cat"


def test_a_column_per_key_of_stability_point(serial):
    rows = raw_table(serial)
    done = [r for r in rows if r["status"] == "done"]
    assert [(r["driving.S"], r["fluid.model"]) for r in done] == [("9", "rft"), ("9", "rpy")]
    points = load_sweep(serial.parent / "sweep.toml").points()
    for row, point in zip(done, points[2:], strict=True):
        check_row_is_the_point(row, config_from_toml(point.config.to_toml()))
    failed = [r for r in rows if r["status"] == "failed"]
    assert [r["driving.S"] for r in failed] == ["0", "0"]
    assert all("bad setting" in r["reason"] and "S = [0.0, 0.0, 0.0]" in r["reason"]
               for r in failed)
    assert all(r["run_file"] == "" for r in rows)  # nothing simulated


def check_row_is_the_point(row: dict[str, str], cfg) -> None:
    """Every key of a direct ``stability_point`` call is its cell in the row."""
    direct = stability_point(cfg, beats=2, steps=10)
    assert direct["model"] == row["fluid.model"]
    assert set(direct) - set(TIMING) <= set(row)
    for name, value in direct.items():
        if name in TIMING:
            continue
        cell = row[name]
        if isinstance(value, list):  # lists as JSON strings
            assert json.loads(cell) == pytest.approx(value, rel=1e-12, abs=1e-300)
        elif isinstance(value, bool):
            assert cell == str(value).lower()
        elif isinstance(value, float):
            assert float(cell) == pytest.approx(value, rel=1e-12)
        else:
            assert cell == str(value)


def test_second_invocation_recomputes_nothing(serial):
    records = {p: p.stat().st_mtime_ns for p in (serial / "runs").iterdir()}
    again = run_sweep(load_sweep(serial.parent / "sweep.toml"), serial=True)
    assert again.executed == 0
    assert {p: p.stat().st_mtime_ns for p in (serial / "runs").iterdir()} == records


def test_local_and_dask_give_the_serial_table(tmp_path, serial):
    from distributed import Client, LocalCluster

    local = run_sweep(load_sweep(write_sweep(tmp_path / "local")), workers=2)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        dask = run_sweep(load_sweep(write_sweep(tmp_path / "dask")), scheduler=client)
    assert local.executed == dask.executed == 4
    assert raw_table(tmp_path / "local" / "cat") == raw_table(serial)
    assert raw_table(tmp_path / "dask" / "cat") == raw_table(serial)


def catalogue(folder: Path, header: list[str], rows: list[tuple]) -> Path:
    folder.mkdir(parents=True)
    lines = [",".join(header)] + [",".join(map(str, r)) for r in rows]
    (folder / "runs.csv").write_text("\n".join(lines) + "\n")
    keys = [h for h in header if "." in h]
    (folder / "sweep.json").write_text(json.dumps({"keys": keys, "axes": {}, "highlight": []}))
    return folder


K2, K4 = 2 * math.pi, 4 * math.pi


@pytest.fixture
def maps(tmp_path) -> tuple[Path, Path]:
    """A nonlinear map with panels k = 2π, 4π and a stability map whose multiplier is
    exp(S − 2.5) at k = 2π and exp(A − 7) at k = 4π: boundaries S = 2.5 and A = 7."""
    nonlinear = catalogue(tmp_path / "map", ["driving.k", "driving.S", "driving.A", "status",
                                             "beat_type"],
                          [(k, s, a, "done", "planar") for k in (K2, K4) for s in (2, 3, 4)
                           for a in (5, 10)])
    rows = [(k, s, a, "done", math.exp(s - 2.5 if k == K2 else a - 7.0))
            for k in (K2, K4) for s in (1, 2, 3, 4) for a in (0, 5, 10)]
    rows.append((K2, 3.5, 5, "failed", ""))
    linear = catalogue(tmp_path / "stab", ["driving.k", "driving.S", "driving.A", "status",
                                           "leading_multiplier"], rows)
    return nonlinear, linear


def test_boundary_is_where_the_multiplier_crosses_one(maps):
    panels = stability_boundary(Catalogue(maps[0]), Catalogue(maps[1]), "driving.S", "driving.A")
    assert [p["driving.k"] for p in panels] == pytest.approx([K2, K4])
    assert [len(p["points"]) for p in panels] == [12, 12]  # the failed row left out
    (s_line,), (a_line,) = (p["boundary"] for p in panels)
    assert [v[0] for v in s_line] == pytest.approx([2.5] * len(s_line))
    assert {v[1] for v in s_line} >= {0.0, 10.0}
    assert [v[1] for v in a_line] == pytest.approx([7.0] * len(a_line))
    assert min(v[0] for v in a_line) == pytest.approx(1) and max(v[0] for v in a_line) == 4


def test_no_crossing_no_boundary(tmp_path):
    nonlinear = catalogue(tmp_path / "map", ["driving.S", "driving.A", "status", "beat_type"],
                          [(s, a, "done", "planar") for s in (2, 3) for a in (5, 10)])
    stable = catalogue(tmp_path / "stab", ["driving.S", "driving.A", "status",
                                           "leading_multiplier"],
                       [(s, a, "done", 0.5) for s in (2, 3) for a in (5, 10)])
    (panel,) = stability_boundary(Catalogue(nonlinear), Catalogue(stable), "driving.S",
                                  "driving.A")
    assert panel["boundary"] == [] and len(panel["points"]) == 4


def test_phasemap_cli_overlays_and_reports_the_boundary(maps, tmp_path):
    image = tmp_path / "map.png"
    res = CliRunner().invoke(app, ["phasemap", str(maps[0]), "--stability", str(maps[1]),
                                   "-o", str(image), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["stability"] == str(maps[1])
    assert [v[0] for v in out["stability_boundary"][0]["boundary"][0]] == pytest.approx(
        [2.5] * len(out["stability_boundary"][0]["boundary"][0]))
    assert image.stat().st_size > 10_000
    plain = tmp_path / "plain.png"  # the overlay is drawn: the image differs without it
    assert CliRunner().invoke(app, ["phasemap", str(maps[0]), "-o", str(plain)]).exit_code == 0
    assert plain.read_bytes() != image.read_bytes()


def test_phasemap_refuses_a_stability_catalogue_it_cannot_use(maps, tmp_path):
    flat = catalogue(tmp_path / "flat", ["driving.S", "driving.A", "status", "beat_type"],
                     [(s, a, "done", "planar") for s in (2, 3) for a in (5, 10)])
    with pytest.raises(MapError, match="varies 'driving.k'"):
        stability_boundary(Catalogue(flat), Catalogue(maps[1]), "driving.S", "driving.A")
    res = CliRunner().invoke(app, ["phasemap", str(maps[0]), "--stability", str(maps[0]),
                                   "--json"])
    assert res.exit_code == 2 and "leading_multiplier" in res.output
