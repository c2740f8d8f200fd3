"""The thesis's near-wall cases (ch. 7) run from the shipped wall recipes, and their wall reports.

    python -m studies.wall_runs --list                  # the twelve runs and their settings
    python -m studies.wall_runs                         # run (or reuse) all, write the reports
    python -m studies.wall_runs --names roll_S7_A18_authors --reuse

Each run is a shipped recipe of ``examples/wall/`` (the one home of those configurations)
with what the run changes set in code (the couplings, ``[fluid] model = "rft"`` for the
wall-RFT cases, the number of beats). It is simulated with ``flagellum simulate`` into
``out/wall_runs/`` (gitignored; ``--reuse`` analyses a run file already there), and its
wall report (:func:`flagellum.analysis.wall.wall_report`, 50-beat windows, the report of
``flagellum wall-report RUN --window-beats 50 --json``) is written to
``docs/reports/wall/runs/<name>.json`` with the per-beat series condensed to their first
and last values (``beats_summary``) and the run named by its recipe (``source``).
``docs/reports/wall.md`` discusses them.

Slow: about 13-15 CPU s for each 400-beat wall-RFT run, 1-5 min for the 200-400-beat RPY
runs and 5-20 min for the 1500- and 3000-beat ones (2-core development machine,
2026-12-16), about an hour for all twelve.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tomllib
from importlib.resources import files

import tomli_w

from studies._common import REPORTS, runs_dir

#: Where the reports go.
RESULTS = REPORTS / "wall" / "runs"

#: name: (recipe in ``examples/wall/``, ``section.key -> value`` set on it)
RUNS: dict[str, tuple[str, dict]] = {
    "helical_S12_A21_authors": ("helical_S12_A21.toml", {"fluid.tensors": "authors"}),
    "helical_S12_A21_swan-brady": ("helical_S12_A21.toml", {}),
    "planar_S7_A12_authors": ("planar_S7_A12.toml", {"fluid.tensors": "authors"}),
    "rft_S9_A12_swan-brady": ("rft_S9_A12.toml", {"time.beat_cycles": 400}),
    "rft_helical_S12_A21_swan-brady": ("helical_S12_A21.toml",
                                       {"fluid.model": "rft", "time.beat_cycles": 400}),
    "rft_planar_S7_A12_swan-brady": ("planar_S7_A12.toml",
                                     {"fluid.model": "rft", "time.beat_cycles": 400}),
    "rft_roll_S7_A18_swan-brady": ("roll_S7_A18.toml",
                                   {"fluid.model": "rft", "time.beat_cycles": 400}),
    "rft_rolling_S2_A5_k2pi_swan-brady": ("rolling_S2_A5_k2pi.toml",
                                          {"fluid.model": "rft", "time.beat_cycles": 400}),
    "roll_S7_A18_authors": ("roll_S7_A18.toml",
                            {"fluid.tensors": "authors", "time.beat_cycles": 1500}),
    "roll_S7_A18_swan-brady": ("roll_S7_A18.toml", {"time.beat_cycles": 1500}),
    "rolling_S2_A5_k2pi_authors": ("rolling_S2_A5_k2pi.toml",
                                   {"fluid.tensors": "authors", "time.beat_cycles": 200}),
    "rolling_S2_A5_k2pi_swan-brady": ("rolling_S2_A5_k2pi.toml", {"time.beat_cycles": 200}),
}
WINDOW_BEATS = 50.0


def source(name: str) -> str:
    """The run as its report names it: the run file and the recipe it was made from."""
    recipe, changes = RUNS[name]
    said = ", ".join(f"{'[fluid] ' if key == 'fluid.model' else ''}{key.partition('.')[2]} = "
                     f"{json.dumps(value)}" for key, value in changes.items())
    return f"{name}.nc (examples/wall/{recipe}{' with ' + said if said else ''})"


def config_toml(name: str) -> str:
    """The recipe with the run's changes."""
    recipe, changes = RUNS[name]
    cfg = tomllib.loads((files("flagellum") / "examples" / "wall" / recipe).read_text())
    for key, value in changes.items():
        section, _, item = key.partition(".")
        cfg.setdefault(section, {})[item] = value
    return f"# written by studies/wall_runs.py: {source(name)}\n" + tomli_w.dumps(cfg)


def report(name: str, path) -> dict:
    """The wall report of a run, its per-beat series condensed to first and last values."""
    from flagellum.analysis.wall import wall_report

    rep = wall_report(path, window_beats=WINDOW_BEATS)
    beats = rep.pop("beats")
    rep["source"] = source(name)
    rep["beats_summary"] = {"beats": len(beats["beat"])} | {
        key: {"first": values[0], "last": values[-1]}
        for key, values in beats.items() if key != "beat" and values}
    return {"source": rep.pop("source"), **rep}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--names", nargs="*", default=list(RUNS), choices=list(RUNS))
    parser.add_argument("--reuse", action="store_true",
                        help="report on the run files already in out/wall_runs/")
    parser.add_argument("--list", action="store_true", help="print the runs and exit")
    args = parser.parse_args()
    if args.list:
        for name in args.names:
            print(source(name))
        return
    folder = runs_dir("wall_runs")
    RESULTS.mkdir(parents=True, exist_ok=True)
    for name in args.names:
        cfg, nc = folder / f"{name}.toml", folder / f"{name}.nc"
        cfg.write_text(config_toml(name))
        if not (args.reuse and nc.exists()):
            # a run that fails part-way (the authors' helical swimmer) still leaves its file
            subprocess.run([sys.executable, "-m", "flagellum.cli", "simulate", str(cfg), "-o",
                            str(nc), "-q", "--force"], check=False)
        (RESULTS / f"{name}.json").write_text(json.dumps(report(name, nc), indent=1))
        print(name, "->", (RESULTS / f"{name}.json").relative_to(REPORTS.parents[1]), flush=True)


if __name__ == "__main__":
    main()
