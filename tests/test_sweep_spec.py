"""Sweep files: axes, ranges, explicit points, run keys, and one clear error per mistake."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from flagellum.config import ConfigError, SimulationConfig
from flagellum.sweep import load_sweep, run_key

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "sweeps"


def sweep_file(tmp_path: Path, body: str, base: str | None = "[filament]\nsegments = 10\n"):
    if base is not None:
        (tmp_path / "base.toml").write_text(base)
    path = tmp_path / "s.toml"
    path.write_text(body)
    return path


def test_product_of_axes_with_ranges_and_scalar_vectors(tmp_path):
    s = load_sweep(sweep_file(tmp_path, 'base = "base.toml"\ncatalogue = "c"\nskip_cycles = 5\n'
                              '[axes]\n"driving.S" = [2, 3]\n'
                              '"driving.A" = { start = 5, stop = 10, step = 2.5 }\n'))
    assert s.catalogue == tmp_path / "c"
    assert s.skip_cycles == 5
    assert s.axes == {"driving.S": [2, 3], "driving.A": [5.0, 7.5, 10.0]}
    pts = s.points()
    assert len(pts) == 6
    assert [p.values for p in pts[:3]] == [{"driving.S": 2, "driving.A": a} for a in (5, 7.5, 10)]
    cfg = pts[4].config  # S = 3, A = 7.5: a scalar means that value on d3
    assert cfg.driving.S == (0.0, 0.0, 3.0) and cfg.driving.A == (0.0, 0.0, 7.5)
    assert cfg.filament.segments == 10  # from the base
    assert cfg.solver.max_iterations == 50  # resolved per point (5 N)
    assert len({p.key for p in pts}) == 6


def test_range_forms_and_float_noise(tmp_path):
    s = load_sweep(sweep_file(tmp_path, '[axes]\n"driving.A" = { start = 0.1, stop = 0.5, '
                              'step = 0.1 }\n"driving.S" = { start = 2, stop = 3, num = 3 }\n'
                              '"initial.perturbation" = { start = 0, stop = 0.3, step = 0.1 }\n',
                              base=None))
    assert s.axes["driving.A"] == [0.1, 0.2, 0.3, 0.4, 0.5]
    assert s.axes["initial.perturbation"] == [0.0, 0.1, 0.2, 0.3]  # 0.3 / 0.1 < 3 in floats
    assert s.axes["driving.S"] == [2.0, 2.5, 3.0]
    assert s.catalogue == tmp_path / "s"  # default: the sweep file's name


def test_explicit_points_times_axes(tmp_path):
    s = load_sweep(sweep_file(tmp_path, '[axes]\n"fluid.tensors" = ["swan-brady", "authors"]\n'
                              '[[points]]\n"driving.S" = 2.5\n"driving.A" = 25\n'
                              '[[points]]\n"driving.S" = 15.6\n"driving.A" = 25\n', base=None))
    assert s.keys == ["driving.S", "driving.A", "fluid.tensors"]
    vals = [p.values for p in s.points()]
    assert vals[1] == {"driving.S": 2.5, "driving.A": 25, "fluid.tensors": "authors"}
    assert len(vals) == 4


def test_key_is_a_hash_of_the_resolved_settings(tmp_path):
    a = SimulationConfig(driving={"S": [0, 0, 9]})
    b = SimulationConfig(driving={"S": [0.0, 0.0, 9.0]}, solver={"max_iterations": 250})
    assert run_key(a) == run_key(b)  # the same settings, spelt differently
    assert run_key(a) != run_key(SimulationConfig(driving={"S": [0, 0, 9.000001]}))
    assert run_key(a) != run_key(SimulationConfig(driving={"S": [0, 0, 9]},
                                                  time={"beat_cycles": 101}))
    s = load_sweep(sweep_file(tmp_path, '[axes]\n"driving.S" = [9]\n', base=None))
    assert s.points()[0].key == run_key(a)


def test_a_bdf2_point_keeps_the_key_it_had_before_the_order_key():
    """A catalogue computed when the BDF2 was the only scheme goes on with ``order = 2`` in
    its base: the keys below are those of 936e644 (before ``[time] order`` existed), and
    the BDF3 default is another run."""
    from flagellum.sweep.keys import stability_key

    bdf2 = SimulationConfig(driving={"S": [0, 0, 2.0], "A": [0, 0, 5.0]},
                            time={"beat_cycles": 150, "order": 2},
                            initial={"perturbation": 1e-4})
    assert run_key(bdf2) == "a546b256e570989b"
    assert stability_key(bdf2, {"beats": 5, "steps": 200, "seed": 0}) == "82185245bfb7f92c"
    bdf3 = SimulationConfig(driving={"S": [0, 0, 2.0], "A": [0, 0, 5.0]},
                            time={"beat_cycles": 150}, initial={"perturbation": 1e-4})
    assert bdf3.time.order == 3 and run_key(bdf3) != run_key(bdf2)


def test_an_invalid_point_is_kept_with_its_reason(tmp_path):
    s = load_sweep(sweep_file(tmp_path, '[axes]\n"driving.S" = [9, -1]\n', base=None))
    good, bad = s.points()
    assert good.config is not None and good.error is None
    assert bad.config is None and "negative component" in bad.error
    assert bad.key.startswith("invalid-")


@pytest.mark.parametrize(("body", "words"), [
    ('[axes]\n"driving.Q" = [1]\n', "[driving] has no key 'Q'"),
    ('[axes]\n"drive.S" = [1]\n', "dotted key 'section.key'"),
    ('[axes]\n"driving.S" = 3\n', "must be a list of values or a range"),
    ('[axes]\n"driving.S" = []\n', "has no values"),
    ('[axes]\n"driving.S" = [2, 2]\n', "appears twice"),
    ('[axes]\n"driving.S" = { start = 2, stop = 5 }\n', "{start, stop, step}"),
    ('[axes]\n"driving.S" = { start = 5, stop = 2, step = 1 }\n', "towards stop"),
    ('skip_cycles = -1\n', "skip_cycles = -1 must be a number >= 0"),
    ('axis = 1\n', "unknown key 'axis'"),
    ('base = "missing.toml"\n', "does not exist"),
    ('[axes]\n"driving.S" = [2]\n[[points]]\n"driving.S" = 3\n', "both an axis and a key"),
])
def test_mistakes_give_one_clear_error(tmp_path, body, words):
    with pytest.raises(ConfigError) as info:
        load_sweep(sweep_file(tmp_path, body, base=None))
    assert words in str(info.value)


def test_an_invalid_base_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="base = 'base.toml'.*segments"):
        load_sweep(sweep_file(tmp_path, 'base = "base.toml"\n',
                              base="[filament]\nsegments = -3\n"))


def test_the_thesis_sweep_files_expand_to_the_thesis_grids():
    both = load_sweep(EXAMPLES / "fig4.12-swan-brady.toml")
    assert len(both.points()) == 418  # 2 wavenumbers × 19 S × 11 A
    assert both.axes["driving.S"] == [float(s) for s in range(2, 21)]
    assert both.axes["driving.A"][0] == 5.0 and both.axes["driving.A"][-1] == 30.0
    cfg = both.points()[0].config
    assert cfg.time.beat_cycles == 150 and cfg.fluid.tensors == "swan-brady"
    assert math.isclose(cfg.driving.k[2], 2 * math.pi)
    authors = load_sweep(EXAMPLES / "fig4.12-authors.toml")
    assert {p.config.fluid.tensors for p in authors.points()} == {"authors"}
    rft = load_sweep(EXAMPLES / "fig5.1-rft.toml")
    assert len(rft.points()) == 209 and rft.points()[0].config.fluid.model == "rft"
    paths = load_sweep(EXAMPLES / "fig6.3-viscosity-paths.toml")
    assert len(paths.points()) == 12
    assert len(load_sweep(EXAMPLES / "stability-map.toml").points()) == 98


COSSERAT_BASE = """[filament]
model = "cosserat"
segments = 12
radius = 0.04
spacing = 0.08333333333333333
shear_stiffness = 1e6
axoneme_diameter = 0.05
[fluid]
model = "rft"
[axoneme]
beta = -2.0
prescribed_force = 4.0
[time]
beat_cycles = 0.25
"""


def test_a_sweep_over_the_driving_law_in_either_spelling_has_the_same_points(tmp_path):
    """``"axoneme.driving"`` (the spelling before ``[driving] law``) still names an axis,
    and its runs keep the keys they had before ``[driving] law`` existed (the four keys
    below, as the code of 15a7606 gave them), which are those of the new spelling's axis."""
    old = load_sweep(sweep_file(tmp_path, 'base = "base.toml"\n[axes]\n"axoneme.driving" = '
                                '["sliding_control", "prescribed"]\n'
                                '"axoneme.beta" = [-2.0, -3.0]\n', base=COSSERAT_BASE))
    (tmp_path / "new").mkdir()
    new = load_sweep(sweep_file(tmp_path / "new", 'base = "base.toml"\n[axes]\n'
                                '"driving.law" = ["sliding_control", "travelling_wave"]\n'
                                '"axoneme.beta" = [-2.0, -3.0]\n', base=COSSERAT_BASE))
    with pytest.warns(FutureWarning, match=r"\[driving\] law"):
        old_keys = [p.key for p in old.points()]
    assert old_keys == [p.key for p in new.points()]
    assert sorted(old_keys) == ["87faaa4e6ba76205", "8f7f249171ab84df", "9bee13f26bef938e",
                                "f3d4e81972b60078"]
