"""docs/extending.md, run as written: its module (a hydrodynamic model, a driving law and
an analysis measure registered from outside the package) is saved and loaded as a
plug-in by the command line, and its Python script runs in a process of its own."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "extending.md"
MODULE = "my_flagellum_parts"


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", PAGE.read_text(), flags=re.S)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    """The page's module and configuration saved as it says: the Python blocks up to the
    script (the one that imports the module) as ``my_flagellum_parts.py``."""
    here = tmp_path_factory.mktemp("extending")
    python = _blocks("python")
    module = [b for b in python if f"import {MODULE}" not in b]
    assert len(module) == 3 and module[0].startswith(f"# {MODULE}.py")
    (here / f"{MODULE}.py").write_text("\n\n".join(module))
    toml = [b for b in _blocks("toml") if "[filament]" in b]
    assert len(toml) == 1
    (here / "standing.toml").write_text(toml[0])
    return here


def _environment(workdir: Path) -> dict[str, str]:
    """This interpreter's environment without plug-ins, its ``flagellum`` first on PATH."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "FLAGELLUM_PLUGINS")}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def test_the_console_session_runs_and_analyze_reports_the_measure(workdir):
    console = _blocks("console")
    assert len(console) == 1
    commands = [line[2:] for line in console[0].splitlines() if line.startswith("$ ")]
    assert any("simulate" in c for c in commands) and any("analyze" in c for c in commands)
    script = "set -e\n" + "\n".join(commands) + "\n"
    done = subprocess.run(["bash", "-c", script], cwd=workdir, env=_environment(workdir),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads((workdir / "standing.json").read_text())
    assert report["status"] == "completed" and report["beat_type"] == "planar"
    # the measure is reported, and is the tip's swing: a bent tip, less than a half turn
    amplitude = report["measures"]["tip_angle_amplitude"]
    assert 0.2 < amplitude < np.pi / 2
    # spheres that do not interact drag alike along and across: the rod hardly swims
    assert abs(report["swimming_speed"]) < 1e-4


def test_the_run_file_was_made_by_the_registered_parts(workdir):
    """The run of the console session used the page's model and law (its stored
    configuration names them), and its moments are the standing wave's."""
    from flagellum import SimulationConfig
    from flagellum.store import open_run

    path = workdir / "standing.nc"
    if not path.exists():
        pytest.skip("the console session did not run")
    ds = open_run(path)
    assert 'model = "isolated_spheres"' in ds.attrs["config_toml"]
    assert 'law = "standing_wave"' in ds.attrs["config_toml"]
    sys.path.insert(0, str(workdir))
    try:
        import my_flagellum_parts as parts
    finally:
        sys.path.remove(str(workdir))
    from flagellum.problem import assemble
    from flagellum.registry import DRIVING_LAWS, HYDRODYNAMICS

    try:
        cfg = SimulationConfig(filament={"segments": 20, "spacing": 0.05},
                               fluid={"model": "isolated_spheres"},
                               driving={"law": "standing_wave"})
        problem = assemble(cfg)
        assert isinstance(problem.hydrodynamics, parts.IsolatedSpheres)
        assert isinstance(problem.driving, parts.StandingWave)
        # the moments: (A K_B / L) cos(k s) at t = 0, nothing a quarter period later
        s = 0.05 * np.arange(1, 20)
        m0 = problem.driving.moments(0.0)
        np.testing.assert_allclose(m0[:, 2], 15.0 * np.cos(4 * np.pi * s), rtol=1e-13)
        quarter = problem.driving.moments(problem.driving.period / 4)
        np.testing.assert_allclose(quarter, 0.0, atol=1e-12)
        # the model is the self-mobility of a sphere: the diagonal blocks of the RPY one
        rpy = HYDRODYNAMICS.build("rpy", cfg)
        x = np.stack([s[:3], np.zeros(3), np.zeros(3)], axis=1)
        t = np.tile([1.0, 0.0, 0.0], (3, 1))
        mine, theirs = problem.hydrodynamics.mobility(x, t), rpy.mobility(x, t)
        for n in range(3):
            block = slice(6 * n, 6 * n + 6)
            np.testing.assert_allclose(mine[block, block], theirs[block, block], rtol=1e-13)
        assert np.count_nonzero(mine) == 18
    finally:
        HYDRODYNAMICS.unregister("isolated_spheres")
        DRIVING_LAWS.unregister("standing_wave")
        from flagellum.analysis.measures import MEASURES

        MEASURES.unregister("tip_angle_amplitude")
        sys.modules.pop(MODULE, None)


def test_the_python_script_runs_in_a_fresh_process(workdir):
    script = [b for b in _blocks("python") if f"import {MODULE}" in b]
    assert len(script) == 1
    env = _environment(workdir)
    env["PYTHONPATH"] = str(workdir)
    done = subprocess.run([sys.executable, "-c", script[0]], cwd=workdir, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "tip_angle_amplitude" in done.stdout


def test_the_travelling_wave_swims_with_drag_anisotropy_only(workdir):
    """The page's claim: the travelling wave swims with RFT and hardly with isolated
    spheres (thrust goes with C_n - C_t)."""
    code = """
import my_flagellum_parts
from flagellum import SimulationConfig, simulate
from flagellum.analysis import beat_report
for model in ("rft", "isolated_spheres"):
    cfg = SimulationConfig(filament={"segments": 20, "spacing": 0.05},
                           fluid={"model": model}, driving={"A": [0.0, 0.0, 10.0],
                           "k": [0.0, 0.0, 6.283185307179586]},
                           time={"beat_cycles": 6}, initial={"perturbation": 0.0})
    print(beat_report(simulate(cfg), skip_cycles=2).to_dict()["swimming_speed"])
"""
    env = _environment(workdir)
    env["PYTHONPATH"] = str(workdir)
    done = subprocess.run([sys.executable, "-c", code], cwd=workdir, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    rft, isolated = (float(v) for v in done.stdout.split())
    assert rft == pytest.approx(0.006, rel=0.1)
    assert abs(isolated) < 0.01 * rft


def test_without_the_plugin_the_model_is_refused_by_name(workdir):
    done = subprocess.run([sys.executable, "-m", "flagellum", "simulate", "standing.toml",
                           "-o", "refused.nc", "-q"], cwd=workdir,
                          env=_environment(workdir), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2
    assert 'isolated_spheres" is not a registered hydrodynamic model' in done.stderr
    assert '"rpy", "rft"' in done.stderr and "FLAGELLUM_PLUGINS" in done.stderr
    assert not (workdir / "refused.nc").exists()
