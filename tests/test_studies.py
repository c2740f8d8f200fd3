"""The studies: modules of one package, run from the repository root, sharing one helper."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
MOVED = ["thesis_labels", "stability_map", "continuation", "reference_tolerance"]


def _python(*args: str) -> subprocess.CompletedProcess:
    """``python ARGS`` from the repository root, with this checkout's package first."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])]))
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=120)


@pytest.mark.parametrize("name", [*MOVED, "stability.seeded_growth", "accumulation",
                                  "self_regulated", "wall_runs", "cosserat_onset"])
def test_every_study_runs_as_a_module_of_the_studies_package(name):
    done = _python("-m", f"studies.{name}", "--help")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage:")


def test_the_studies_left_benchmarks_and_nothing_points_to_the_old_place():
    for name in MOVED:
        assert (ROOT / "studies" / f"{name}.py").is_file()
        assert not (ROOT / "benchmarks" / f"{name}.py").exists()
    for path in [*ROOT.glob("studies/**/*.py"), *ROOT.glob("benchmarks/*.py")]:
        text = path.read_text()
        assert "sys.path.insert(0, str(ROOT / \"benchmarks\"))" not in text, path
        for name in MOVED:
            assert f"benchmarks/{name}.py" not in text, (path, name)
            assert f"from {name} import" not in text, (path, name)


def test_the_shared_helper_reads_a_run_and_measures_its_out_of_plane_extent(tmp_path):
    """A two-beat run through ``read_run`` and ``extent_per_beat`` (20 frames a beat)."""
    code = (
        "import sys, numpy as np\n"
        "from studies import _common as c\n"
        "from flagellum import SimulationConfig\n"
        "from flagellum.simulation import run\n"
        "cfg = SimulationConfig(filament={'segments': 8, 'spacing': 0.125, 'radius': 0.05},\n"
        "    fluid={'model': 'rft'}, driving=c.d3_driving(9, 15, 4 * np.pi),\n"
        "    time={'beat_cycles': 2}, initial={'perturbation': 1e-3},\n"
        "    output={'per_beat': c.PER_BEAT})\n"
        "run(cfg, sys.argv[1])\n"
        "pos, attrs = c.read_run(sys.argv[1])\n"
        "np.save(sys.argv[2], pos)\n"
        "print(attrs['status'], *c.extent_per_beat(pos, cfg.length))\n"
    )
    done = _python("-c", code, str(tmp_path / "run.nc"), str(tmp_path / "pos.npy"))
    assert done.returncode == 0, done.stderr
    status, *extent = done.stdout.split()
    pos = np.load(tmp_path / "pos.npy")
    assert status == "completed" and pos.shape == (41, 8, 3)
    assert len(extent) == 2
    # the extent of the first beat, from its own frames: the RMS distance from the best-fit
    # plane of each centred centreline, median over the beat
    beat = pos[1:21]  # frame 0 is t = 0; the first beat is frames 1 … 20
    centred = beat - beat.mean(axis=1, keepdims=True)
    sigma3 = np.linalg.svd(centred, compute_uv=False)[:, 2] / np.sqrt(pos.shape[1])
    assert float(extent[0]) == pytest.approx(np.median(sigma3) / 1.0, rel=1e-6)
