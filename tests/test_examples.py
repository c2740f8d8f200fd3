"""The examples: shipped inside the package, each loads, says what it shows and how long."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import flagellum
from flagellum.config import load_config

EXAMPLES = Path(flagellum.__file__).parent / "examples"
ROOT = Path(__file__).resolve().parents[1]
SWEEPS = EXAMPLES / "sweeps"
CONFIGS = sorted(p for p in EXAMPLES.rglob("*.toml") if SWEEPS not in p.parents)
#: the simulate configurations the sweep files start from (``base = ...``)
SWEEP_BASES = sorted(p for p in SWEEPS.glob("*.toml")
                     if p.name == "base-map.toml" or p.name.endswith("-base.toml"))
SWEEP_FILES = sorted(p for p in SWEEPS.glob("*.toml") if p not in SWEEP_BASES)


def test_examples_live_in_the_package_and_the_repository_links_to_them():
    assert (EXAMPLES / "quickstart.toml").is_file()
    assert len(list((EXAMPLES / "thesis_ch4").glob("*.toml"))) >= 6
    link = ROOT / "examples"
    if link.exists():  # a source checkout
        assert link.is_symlink() and link.resolve() == EXAMPLES.resolve()


def test_package_data_ships_every_example():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = pyproject["tool"]["setuptools"]["package-data"]["flagellum"]
    package = EXAMPLES.parent
    files = {p for p in EXAMPLES.rglob("*") if p.is_file() and "__pycache__" not in p.parts}
    # setuptools globs each pattern in the package folder ('*' does not cross folders)
    shipped = {p for pat in patterns for p in package.glob(pat)}
    assert not files - shipped
    for pat in patterns:  # no pattern that matches nothing
        assert list(package.glob(pat)), pat


@pytest.mark.parametrize("path", CONFIGS, ids=[p.name for p in CONFIGS])
def test_every_example_configuration_loads_and_states_what_and_how_long(path):
    load_config(path)
    header = "".join(line for line in path.read_text().splitlines(keepends=True)
                     if line.startswith("#"))
    assert "thesis" in header.lower() or "illustration" in header.lower()
    assert " s " in header or " s of CPU" in header  # its run time


@pytest.mark.parametrize("path", SWEEP_FILES, ids=[p.name for p in SWEEP_FILES])
def test_every_example_sweep_loads_and_states_what_it_maps(path):
    from flagellum.sweep.spec import load_sweep

    sweep = load_sweep(path)
    assert sweep.description and (sweep.axes or sweep.explicit)
    header = "".join(line for line in path.read_text().splitlines(keepends=True)
                     if line.startswith("#"))
    assert any(w in header.lower() for w in ("thesis", "studies/", "illustration"))
    assert "flagellum sweep" in header  # how to run it


@pytest.mark.parametrize("path", SWEEP_BASES, ids=[p.name for p in SWEEP_BASES])
def test_the_sweeps_base_configurations_load_and_every_one_is_used(path):
    load_config(path)
    assert any(f'base = "{path.name}"' in sweep.read_text() for sweep in SWEEP_FILES)


@pytest.mark.slow
def test_quickstart_yields_a_label(tmp_path):
    out = tmp_path / "quickstart.nc"
    cli = [sys.executable, "-m", "flagellum.cli"]
    subprocess.run([*cli, "simulate", str(EXAMPLES / "quickstart.toml"), "-o", str(out), "-q"],
                   check=True)
    r = subprocess.run([*cli, "analyze", str(out), "--json", "--skip-cycles", "6"],
                       check=True, capture_output=True, text=True)
    assert json.loads(r.stdout)["beat_type"] == "planar"
