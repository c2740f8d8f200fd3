"""The registries of parts: names, errors, lazy built-ins, plug-ins and measures."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from flagellum import SimulationConfig
from flagellum.analysis.measures import MEASURES, MeasureError
from flagellum.config import ConfigError
from flagellum.problem import assemble
from flagellum.registry import DRIVING_LAWS, HYDRODYNAMICS, ROD_MODELS, Registry, RegistryError


def test_the_built_in_parts_are_registered_by_the_configurations_words():
    assert HYDRODYNAMICS.names()[:2] == ("rpy", "rft")
    assert DRIVING_LAWS.names()[:2] == ("travelling_wave", "sliding_control")
    assert ROD_MODELS.names()[:2] == ("kirchhoff", "cosserat")
    problem = assemble(SimulationConfig(filament={"segments": 10}, fluid={"model": "rft"}))
    assert type(problem.hydrodynamics).__name__ == "RFT" and problem.hydrodynamics.local
    assert [(b.name, b.kind, b.segments) for b in problem.bodies] == [("flagellum", "rod", 10)]


def test_a_registry_refuses_what_it_cannot_keep():
    parts = Registry("test part", "[test] part")
    parts.register("one", lambda: 1)
    with pytest.raises(RegistryError, match="registered already"):
        parts.register("one", lambda: 2)
    parts.register("one", lambda: 3, replace=True)
    assert parts.build("one") == 3
    with pytest.raises(RegistryError, match=r"\[test\] part = 'two'.*registered: \"one\""):
        parts.factory("two")
    for bad in ("", " one", 3):
        with pytest.raises(ValueError, match="non-empty name"):
            parts.register(bad, lambda: 0)
    with pytest.raises(ValueError, match="callable or 'module:attribute'"):
        parts.register("three", "no_colon")
    parts.register("lazy", "math:sqrt")
    assert parts.build("lazy", 16.0) == 4.0
    parts.unregister("lazy")
    assert "lazy" not in parts and list(parts) == ["one"] and len(parts) == 1


def test_an_unknown_name_in_a_configuration_names_the_registered_ones():
    with pytest.raises(ConfigError, match=r'"rpy", "rft".*FLAGELLUM_PLUGINS'):
        SimulationConfig(fluid={"model": "stokeslets"})
    with pytest.raises(ConfigError, match=r'did you mean "travelling_wave"'):
        SimulationConfig(driving={"law": "travelling_wav"})


def test_a_part_registered_at_run_time_is_a_valid_configuration():
    @HYDRODYNAMICS.register("test_rft_again")
    def again(cfg):
        return HYDRODYNAMICS.build("rft", cfg)

    try:
        cfg = SimulationConfig(filament={"segments": 10}, fluid={"model": "test_rft_again"})
        assert type(assemble(cfg).hydrodynamics).__name__ == "RFT"
    finally:
        HYDRODYNAMICS.unregister("test_rft_again")
    with pytest.raises(ConfigError, match="not a registered hydrodynamic model"):
        SimulationConfig(fluid={"model": "test_rft_again"})


def _python(code: str, plugins: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "FLAGELLUM_PLUGINS": plugins}
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=120)


def test_plugins_named_by_the_environment_are_imported_once(tmp_path):
    (tmp_path / "plugin_a.py").write_text(
        "from flagellum.registry import DRIVING_LAWS\n"
        "DRIVING_LAWS.register('from_plugin', 'flagellum.driving:travelling_wave_from_config')\n")
    code = (f"import sys; sys.path.insert(0, {str(tmp_path)!r})\n"
            "from flagellum.registry import DRIVING_LAWS, load_plugins\n"
            "print('from_plugin' in DRIVING_LAWS, load_plugins())\n")
    done = _python(code, " plugin_a ,")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "()"]  # loaded by the lookup, not again
    broken = _python("from flagellum.registry import HYDRODYNAMICS; HYDRODYNAMICS.names()",
                     "no_such_plugin_module")
    assert broken.returncode != 0
    assert "plug-in 'no_such_plugin_module' ($FLAGELLUM_PLUGINS) failed" in broken.stderr


def test_a_failing_plugin_fails_every_lookup_and_the_command_says_so(tmp_path):
    """A plug-in that raises is a ConfigError naming it, at the first lookup that needs the
    plug-ins and at every later one (no lookup goes on without it); the command line
    exits 2 (bad input). (A run of built-in parts never imports the plug-ins.)"""
    (tmp_path / "raising_plugin.py").write_text("raise RuntimeError('half-installed')\n")
    (tmp_path / "later_plugin.py").write_text("print('later imported')\n")
    code = (f"import sys; sys.path.insert(0, {str(tmp_path)!r})\n"
            "from flagellum.config import ConfigError\n"
            "from flagellum.registry import HYDRODYNAMICS\n"
            "for _ in range(2):\n"
            "    try:\n"
            "        HYDRODYNAMICS.names()\n"
            "    except ConfigError as exc:\n"
            "        print('refused:', exc)\n")
    done = _python(code, "raising_plugin,later_plugin")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) == 2 and all("plug-in 'raising_plugin'" in line and
                                   "RuntimeError: half-installed" in line for line in lines)
    env = {**os.environ, "FLAGELLUM_PLUGINS": "raising_plugin",
           "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    (tmp_path / "run.toml").write_text('[fluid]\nmodel = "from_the_plugin"\n')
    cli = subprocess.run([sys.executable, "-m", "flagellum", "simulate", "run.toml", "-o",
                          str(tmp_path / "run.nc"), "-q"], env=env, capture_output=True,
                         text=True, timeout=120, cwd=tmp_path)
    assert cli.returncode == 2, cli.stderr
    assert "raising_plugin" in cli.stderr and not (tmp_path / "run.nc").exists()


def test_threads_wait_for_the_plugins_being_imported(tmp_path):
    """A second thread asking for a plug-in's name while another imports it waits for it
    instead of finding it missing."""
    (tmp_path / "slow_plugin.py").write_text(
        "import time\n"
        "from flagellum.registry import HYDRODYNAMICS\n"
        "time.sleep(1.0)\n"
        "HYDRODYNAMICS.register('slow_rft', 'flagellum.hydro.models:rft_from_config')\n")
    code = (f"import sys, threading; sys.path.insert(0, {str(tmp_path)!r})\n"
            "from flagellum.registry import HYDRODYNAMICS\n"
            "found = {}\n"
            "def ask(i):\n"
            "    found[i] = 'slow_rft' in HYDRODYNAMICS\n"
            "threads = [threading.Thread(target=ask, args=(i,)) for i in range(3)]\n"
            "[t.start() for t in threads]; [t.join() for t in threads]\n"
            "print(sorted(found.values()))\n")
    done = _python(code, "slow_plugin")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[True, True, True]"


def test_a_failing_measure_is_named():
    from flagellum import simulate
    from flagellum.analysis import beat_report

    report = beat_report(simulate(SimulationConfig(filament={"segments": 10},
                                                   time={"beat_cycles": 1},
                                                   output={"per_beat": 20})))
    assert "measures" not in report.to_dict()  # none registered: the report as before
    MEASURES.register("test_tip_x")(lambda r: r.geometry.centreline.r[:, -1, 0])
    try:
        values = report.to_dict()["measures"]["test_tip_x"]
        np.testing.assert_allclose(values, report.geometry.centreline.r[:, -1, 0])
        MEASURES.register("test_broken")(lambda r: 1 / 0)
        with pytest.raises(MeasureError, match="'test_broken' failed: ZeroDivisionError"):
            report.to_dict()
        MEASURES.unregister("test_broken")
        MEASURES.register("test_text")(lambda r: "planar")
        with pytest.raises(MeasureError, match="'test_text' returned a str"):
            report.to_dict()
    finally:
        for name in ("test_tip_x", "test_broken", "test_text"):
            if name in MEASURES:
                MEASURES.unregister(name)


def test_a_run_of_built_in_parts_never_scans_for_plugins():
    """The plug-ins are scanned for and imported only when a name is missing or the list
    is asked for, so a run of built-in parts does not import them."""
    code = ("import flagellum.registry as r\n"
            "from flagellum import SimulationConfig\n"
            "from flagellum.problem import assemble\n"
            "assemble(SimulationConfig(filament={'segments': 10}, fluid={'model': 'rft'}))\n"
            "print(r._plugins['done'])\n"
            "r.HYDRODYNAMICS.names()\n"
            "print(r._plugins['done'])\n")
    done = _python(code, "")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True"]


def test_the_rod_body_says_its_state_and_its_run_file_variables():
    """The loop takes the checkpoint's state class and the run file's extra variables from
    the problem's body, not from the rod model's name."""
    from flagellum.cosserat import CosseratState
    from flagellum.state import RodState

    kirchhoff = assemble(SimulationConfig(filament={"segments": 10})).bodies[0]
    assert kirchhoff.state_type is RodState and kirchhoff.variables is None
    cosserat = assemble(SimulationConfig(
        filament={"segments": 10, "model": "cosserat", "shear_stiffness": 1e6},
        fluid={"model": "rft"})).bodies[0]
    assert cosserat.state_type is CosseratState
    assert list(cosserat.variables.variables) == ["sliding", "active_force", "shear"]
    assert cosserat.variables.dimensions == {"joint": 9, "d123": 3}
