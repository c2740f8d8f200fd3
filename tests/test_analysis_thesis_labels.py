"""The thesis's representative parameters, simulated, get the thesis's labels (slow).

Run with ``pytest -m slow tests/test_analysis_thesis_labels.py`` (a few minutes:
each case runs ``flagellum simulate`` as a subprocess, then ``flagellum analyze``).
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

FLAGELLUM = str(Path(sys.executable).with_name("flagellum"))
K2, K4 = 2 * math.pi, 4 * math.pi

# (name, S, A, k, beats, skip, adaptive, extra TOML, thesis label, where in the thesis)
CASES = [
    ("planar", 9, 10, K4, 20, 5, True, "", "planar", "fig. 4.10"),
    ("helical", 12, 20, K4, 40, 20, True, "", "helical", "fig. 4.7c"),
    ("complex", 15, 20, K4, 50, 30, False, "", "complex", "fig. 4.7d"),
    ("rolling", 7, 18, K2, 50, 30, False, "", "rolling-planar", "fig. 7.3"),
    # near a wall, with the published (authors') tensors: accumulates near 0.2 L and
    # switches to a quasi-planar beat (thesis 7.2, figs. 7.1-7.3)
    (
        "quasi-planar",
        9,
        12,
        K4,
        100,
        60,
        False,
        '[fluid]\ntensors = "authors"\nwall_height = 0.2\n',
        "quasi-planar",
        "fig. 7.1",
    ),
]


def _toml(s, a, k, beats, adaptive, extra):
    return (
        f"[driving]\nS = [0.0, 0.0, {s}]\nA = [0.0, 0.0, {a}]\nk = [0.0, 0.0, {k!r}]\n"
        f"[time]\nbeat_cycles = {beats}\nadaptive = {str(adaptive).lower()}\n"
        f"steps_per_beat = 2000\n[initial]\nperturbation = 1e-3\n[output]\nper_beat = 24\n" + extra
    )


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_thesis_parameters_give_thesis_labels(tmp_path, case):
    name, s, a, k, beats, skip, adaptive, extra, label, where = case
    cfg = tmp_path / f"{name}.toml"
    cfg.write_text(_toml(s, a, k, beats, adaptive, extra))
    run = tmp_path / f"{name}.nc"
    subprocess.run(
        [FLAGELLUM, "simulate", str(cfg), "-o", str(run), "-q"], check=True, timeout=1200
    )
    out = subprocess.run(
        [FLAGELLUM, "analyze", str(run), "--json", "--skip-cycles", str(skip)],
        check=True,
        capture_output=True,
        text=True,
        timeout=600,
    )
    report = json.loads(out.stdout)
    assert report["beat_type"] == label, (where, report["beat_type_reason"])
    assert report["beat_frequency"] == pytest.approx(1.0, abs=0.01)
    if label == "helical":  # pulsing (thesis fig. 4.9): about two head oscillations per beat
        assert 1.5 < report["head_oscillations_per_beat"] < 2.5
    if label == "rolling-planar":  # the roll keeps its direction, the torsion its sign
        assert report["head_roll_reversal"] < 0.05
        assert abs(report["torsion_sign_balance"]) > 0.8
    if label == "quasi-planar":  # the roll alternates, and the swimmer stays near 0.2 L
        assert report["roll_direction"] == "alternating"
        assert 0.15 < report["height_end"] < 0.25
