"""Tests for flagellum.config: defaults, validation messages, round trips, derived values."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flagellum.config import (
    DEFAULT_DT,
    DEFAULT_STEPS_PER_BEAT,
    DEFAULT_STEPS_PER_BEAT_BDF2,
    ConfigError,
    DrivingConfig,
    FilamentConfig,
    FluidConfig,
    InitialConfig,
    OutputConfig,
    SimulationConfig,
    SolverConfig,
    TimeConfig,
    config_from_dict,
    config_from_toml,
    load_config,
)

# ---------------------------------------------------------------------------
# Defaults
# ---------------------------------------------------------------------------


def test_defaults() -> None:
    c = SimulationConfig()
    assert c == config_from_toml("") == config_from_dict({})
    f = c.filament
    assert (f.segments, f.radius, f.spacing) == (50, 0.01, 0.02)
    assert (f.bending_stiffness, f.twist_stiffness) == (1.0, 1.0)
    assert c.fluid == FluidConfig(viscosity=1.0, model="rpy", tensors="swan-brady")
    assert c.fluid.wall_height is None and not c.wall
    assert c.driving.S == (0.0, 0.0, 9.0)
    assert c.driving.A == (0.0, 0.0, 15.0)
    assert c.driving.k == (0.0, 0.0, 12.566370614359172)
    assert c.time.dt is None and c.time.steps_per_beat == DEFAULT_STEPS_PER_BEAT == 40
    assert c.dt == c.beat_period / 40
    assert c.time.steps is None and c.time.beat_cycles == 1.0
    assert not c.time.adaptive and c.time.driving_time == "end" and c.time.order == 3
    undriven = SimulationConfig(driving={"S": [0, 0, 0]}, time={"steps": 3})
    assert undriven.time.dt == DEFAULT_DT == "reference"
    assert undriven.dt == undriven.reference_dt
    assert c.initial == InitialConfig(perturbation=1e-6, seed=0)
    assert c.solver.tolerance == 1e-6
    assert c.solver.max_iterations == 250
    assert c.solver.jacobian == "full" and c.solver.max_retries == 6
    assert c.output.every == 1 and c.output.per_beat is None


def test_the_order_resolves_with_its_step_and_driving_time() -> None:
    """BDF3 at 40 steps a beat, driving at the step's end, where every order is available;
    the BDF2 at 60, driving at the start, where only it is or when chosen."""
    bdf2 = SimulationConfig(time={"order": 2}).time
    assert (bdf2.order, bdf2.steps_per_beat, bdf2.driving_time) == (2, 60, "start")
    assert DEFAULT_STEPS_PER_BEAT_BDF2 == 60
    for cfg in (SimulationConfig(solver={"method": "reference"}),
                SimulationConfig(time={"adaptive": True}, output={"per_beat": 20}),
                SimulationConfig(filament={"model": "cosserat", "shear_stiffness": 1e4})):
        assert cfg.time.order == 2
        assert cfg.time.steps_per_beat in (None, 60)
    assert SimulationConfig(solver={"method": "reference"}).time.driving_time == "start"
    explicit = SimulationConfig(time={"order": 3, "steps_per_beat": 50, "driving_time": "start"})
    assert (explicit.time.order, explicit.time.steps_per_beat) == (3, 50)
    assert explicit.time.driving_time == "start"
    assert config_from_toml(explicit.to_toml()) == explicit


@pytest.mark.parametrize("settings, named", [
    ({"time": {"order": 4}}, "[time] order = 4 is not available"),
    ({"time": {"order": 1}}, "[time] order"),
    ({"time": {"order": 3}, "solver": {"method": "reference"}}, 'method = "reference"'),
    ({"time": {"order": 3, "adaptive": True}, "output": {"per_beat": 20}}, "adaptive"),
    ({"time": {"order": 3}, "filament": {"model": "cosserat", "shear_stiffness": 1e4}},
     "cosserat"),
])
def test_an_order_that_cannot_be_used_is_refused_by_name(settings, named) -> None:
    with pytest.raises(ConfigError, match=re.escape(named)):
        SimulationConfig(**settings)


def test_max_iterations_default_follows_segments() -> None:
    assert SimulationConfig(filament={"segments": 20}).solver.max_iterations == 100
    assert SimulationConfig(filament=FilamentConfig(segments=7)).solver.max_iterations == 35
    c = SimulationConfig(filament={"segments": 7}, solver={"max_iterations": 9})
    assert c.solver.max_iterations == 9
    assert SolverConfig().max_iterations is None  # unresolved on its own


def test_sections_accept_instances_and_mappings() -> None:
    a = SimulationConfig(fluid=FluidConfig(viscosity=2.0, wall_height=0.5))
    b = SimulationConfig(fluid={"viscosity": 2, "wall_height": 0.5})
    assert a == b and a.wall and a.fluid.viscosity == 2.0
    assert isinstance(b.fluid.viscosity, float)


def test_frozen() -> None:
    c = SimulationConfig()
    with pytest.raises(ConfigError, match="immutable"):
        c.filament.radius = 0.001  # type: ignore[misc]
    with pytest.raises(ConfigError, match="immutable"):
        c.fluid = FluidConfig()  # type: ignore[misc]
    hash(c)


def test_no_drive_with_steps_is_fine() -> None:
    c = SimulationConfig(driving={"S": [0, 0, 0]}, time={"steps": 10, "dt": 1e-3})
    assert c.drive_frequency == 0.0 and c.drive_direction == -1 and c.beat_period is None
    assert c.total_steps == 10 and c.end_time == pytest.approx(1e-2)
    assert c.time.beat_cycles is None


def test_every_or_per_beat() -> None:
    c = SimulationConfig(output={"per_beat": 20})
    assert c.output.per_beat == 20 and c.output.every is None
    assert OutputConfig().every == 1


# ---------------------------------------------------------------------------
# Errors: a table of bad TOML inputs, each naming the key as written
# ---------------------------------------------------------------------------

BAD_TOML = [
    # (toml text, text that must appear in the message)
    ("[filament]\nsegments = 2", "[filament] segments"),
    ("[filament]\nsegments = 0", "[filament] segments"),
    ("[filament]\nsegments = -5", "[filament] segments"),
    ("[filament]\nsegments = 50.0", "[filament] segments"),
    ("[filament]\nsegments = true", "[filament] segments = true"),
    ('[filament]\nsegments = "50"', "[filament] segments"),
    ("[filament]\nradius = 0.0", "[filament] radius"),
    ("[filament]\nradius = -0.01", "[filament] radius"),
    ("[filament]\nradius = 0.05", "[filament] radius = 0.05 is larger than [filament] spacing"),
    ("[filament]\nspacing = 0.005", "[filament] radius = 0.01 is larger than"),
    ("[filament]\nspacing = 0", "[filament] spacing"),
    ("[filament]\nbending_stiffness = -1", "[filament] bending_stiffness"),
    ("[filament]\nbending_stiffness = 0", "[filament] bending_stiffness"),
    ("[filament]\ntwist_stiffness = 0.0", "[filament] twist_stiffness"),
    ("[filament]\ntwist_stiffness = false", "[filament] twist_stiffness"),
    ("[filament]\nradius = nan", "[filament] radius = nan"),
    ("[filament]\nspacing = inf", "[filament] spacing = inf"),
    ("[filament]\nbending_stiffness = -inf", "[filament] bending_stiffness = -inf"),
    ("[fluid]\nviscosity = 0", "[fluid] viscosity"),
    ("[fluid]\nviscosity = -2.0", "[fluid] viscosity"),
    ("[fluid]\nviscosity = nan", "[fluid] viscosity"),
    ('[fluid]\nviscosity = "1"', "[fluid] viscosity"),
    ("[fluid]\nviscosty = 1.0", "did you mean viscosity?"),
    ('[fluid]\nmodel = "stokes"', "[fluid] model"),
    ('[fluid]\nmodel = "RPY"', 'did you mean "rpy"?'),
    ("[fluid]\nmodel = 1", "[fluid] model"),
    ('[fluid]\ntensors = "swan_brady"', 'did you mean "swan-brady"?'),
    ("[fluid]\nwall_height = 0.015", "[fluid] wall_height = 0.015 is less than 2 × [filament]"),
    ("[fluid]\nwall_height = 0.0", "[fluid] wall_height"),
    ("[fluid]\nwall_height = -1.0", "[fluid] wall_height"),
    ("[fluid]\nwall_height = inf", "[fluid] wall_height"),
    ("[fluid]\nwall_height = true", "[fluid] wall_height"),
    ("[driving]\nS = [0.0, 9.0]", "[driving] S"),
    ("[driving]\nA = [0.0, 0.0, 1.0, 2.0]", "[driving] A"),
    ("[driving]\nk = []", "[driving] k"),
    ("[driving]\nk = 3.0", "[driving] k"),
    ('[driving]\nS = [0.0, 0.0, "9"]', "[driving] S"),
    ("[driving]\nS = [0.0, 0.0, true]", "[driving] S"),
    ("[driving]\nS = [0.0, 0.0, nan]", "[driving] S"),
    ("[driving]\nA = [inf, 0.0, 0.0]", "[driving] A"),
    ("[driving]\nS = [0.0, 0.0, -9.0]", "[driving] S"),
    ("[driving]\ns = [0.0, 0.0, 9.0]", "did you mean S?"),
    ("[time]\ndt = 0.0", "[time] dt"),
    ("[time]\ndt = -1e-7", "[time] dt"),
    ("[time]\ndt = nan", "[time] dt = nan"),
    ("[time]\ndt = true", "[time] dt"),
    ('[time]\ndt = "refrence"', 'did you mean "reference"?'),
    ("[time]\nsteps = 0", "[time] steps"),
    ("[time]\nsteps = -3", "[time] steps"),
    ("[time]\nsteps = 3.5", "[time] steps"),
    ("[time]\nsteps = true", "[time] steps"),
    ("[time]\nbeat_cycles = 0", "[time] beat_cycles"),
    ("[time]\nbeat_cycles = -1.0", "[time] beat_cycles"),
    ("[time]\nbeat_cycles = inf", "[time] beat_cycles"),
    ("[time]\nsteps_per_beat = 0", "[time] steps_per_beat"),
    ("[time]\nsteps = 10\nbeat_cycles = 2", "[time] beat_cycles"),
    ("[time]\ndt = 1e-7\nsteps_per_beat = 100", "[time] steps_per_beat"),
    ("[time]\nstep = 10", "did you mean steps?"),
    ("[driving]\nS = [0.0, 0.0, 0.0]", "[time] steps is required"),
    ("[driving]\nS = [0.0, 0.0, 0.0]\n[time]\nbeat_cycles = 2", "[time] beat_cycles"),
    ("[driving]\nS = [0.0, 0.0, 0.0]\n[time]\nsteps = 5\nsteps_per_beat = 9",
     "[time] steps_per_beat"),
    ("[driving]\nS = [0.0, 0.0, 0.0]\n[time]\nsteps = 5\n[output]\nper_beat = 9",
     "[output] per_beat"),
    ("[initial]\nperturbation = -1e-6", "[initial] perturbation"),
    ("[initial]\nperturbation = nan", "[initial] perturbation"),
    ("[initial]\nseed = -1", "[initial] seed"),
    ("[initial]\nseed = 1.5", "[initial] seed"),
    ("[initial]\nseed = false", "[initial] seed"),
    ("[solver]\ntolerance = 0", "[solver] tolerance"),
    ("[solver]\ntolerance = -1e-6", "[solver] tolerance"),
    ("[solver]\ntolerance = nan", "[solver] tolerance"),
    ("[solver]\nmax_iterations = 0", "[solver] max_iterations"),
    ("[solver]\nmax_iterations = 2.0", "[solver] max_iterations"),
    ("[solver]\nmax_iterations = true", "[solver] max_iterations"),
    ("[solver]\nmax_retries = -1", "[solver] max_retries"),
    ('[solver]\njacobian = "diag"', "[solver] jacobian"),
    ("[output]\nevery = 0", "[output] every"),
    ("[output]\nevery = 1.0", "[output] every"),
    ("[output]\nper_beat = 0", "[output] per_beat"),
    ("[output]\nevery = 2\nper_beat = 20", "[output] per_beat"),
    ("[output]\nevry = 2", "did you mean every?"),
    ("[fliament]\nsegments = 50", "unknown section [fliament]; did you mean [filament]?"),
    ("[nonsense]\nx = 1", "unknown section [nonsense]"),
    ("segments = 50", "[filament]"),
    ("filament = 3", "[filament]"),
    ("[filament]\nradius = = 0.01", "line 2"),
    ("[fluid]\nviscosity = 1.0\nmodel = rpy\n", "line 3"),
    ("[filament\nsegments = 3", "line 1"),
]


@pytest.mark.parametrize(("text", "needle"), BAD_TOML)
def test_bad_toml(text: str, needle: str) -> None:
    with pytest.raises(ConfigError) as info:
        config_from_toml(text)
    msg = str(info.value)
    assert needle in msg
    assert "\n" not in msg
    assert "pydantic" not in msg.lower() and "validation error" not in msg.lower()
    assert isinstance(info.value, ValueError)


def test_unknown_key_message_exact() -> None:
    with pytest.raises(ConfigError) as info:
        config_from_toml("[fluid]\nviscosty = 1.0\n")
    assert str(info.value) == (
        "unknown key [fluid] viscosty; did you mean viscosity? Allowed keys in [fluid]: "
        "viscosity, model, tensors, wall_height."
    )
    assert info.value.key == "[fluid] viscosty"


def test_radius_message_exact() -> None:
    with pytest.raises(ConfigError) as info:
        config_from_toml("[filament]\nradius = 0.05\n")
    assert str(info.value) == (
        "[filament] radius = 0.05 is larger than [filament] spacing = 0.02; the radius must "
        "be at most the spacing (touching spheres have radius = spacing / 2)."
    )


def test_malformed_toml_reports_line_and_column() -> None:
    with pytest.raises(ConfigError, match=r"line 3, column \d+"):
        config_from_toml("[filament]\nsegments = 5\nradius = 0.01 0.02\n")


def test_touching_and_overlap_allowed() -> None:
    assert SimulationConfig(filament={"radius": 0.01, "spacing": 0.02}).filament.radius == 0.01
    assert SimulationConfig(filament={"radius": 0.02, "spacing": 0.02}).filament.radius == 0.02
    c = SimulationConfig(fluid={"wall_height": 0.02})  # exactly 2a
    assert c.wall


BAD_PY = [
    ({"filament": {"segments": True}}, "[filament] segments"),
    ({"filament": {"radius": float("nan")}}, "[filament] radius"),
    ({"filament": {"radius": 0.05}}, "[filament] radius"),
    ({"filament": 5}, "[filament]"),
    ({"fluid": FilamentConfig()}, "[fluid]"),
    ({"driving": {"S": (1.0, 2.0)}}, "[driving] S"),
    ({"driving": {"S": np.zeros(4)}}, "[driving] S"),
    ({"fluids": {}}, "did you mean [fluid]?"),
    ({"time": {"dt": None, "steps": 0}}, "[time] steps"),
]


@pytest.mark.parametrize(("data", "needle"), BAD_PY)
def test_bad_python(data: dict, needle: str) -> None:
    with pytest.raises(ConfigError, match=None) as info:
        SimulationConfig(**data)
    assert needle in str(info.value)
    with pytest.raises(ConfigError):
        config_from_dict(data)


def test_section_models_raise_config_error() -> None:
    with pytest.raises(ConfigError, match=r"\[filament\] segments"):
        FilamentConfig(segments=2)
    with pytest.raises(ConfigError, match=r"\[fluid\] visc"):
        FluidConfig(visc=1.0)
    with pytest.raises(ConfigError, match=r"\[driving\] k"):
        DrivingConfig(k=[1.0, 2.0])
    with pytest.raises(ConfigError, match=r"\[time\] beat_cycles"):
        TimeConfig(steps=3, beat_cycles=1.0)
    with pytest.raises(ConfigError, match=r"\[output\] per_beat"):
        OutputConfig(every=1, per_beat=3)
    with pytest.raises(ConfigError, match=r"\[solver\] jacobian"):
        SolverConfig.model_validate({"jacobian": "sparse"})


def test_numpy_inputs_accepted() -> None:
    c = SimulationConfig(filament={"segments": np.int64(20), "radius": np.float64(0.005)},
                         driving={"S": np.array([0.0, 0.0, 6.0])})
    assert c.filament.segments == 20 and type(c.filament.segments) is int
    assert c.driving.S == (0.0, 0.0, 6.0)


def test_load_config(tmp_path) -> None:
    p = tmp_path / "run.toml"
    p.write_text("[filament]\nsegments = 20\n[time]\nsteps = 30\ndt = 1.6e-7\n")
    c = load_config(p)
    assert c.filament.segments == 20 and c.total_steps == 30 and c.dt == 1.6e-7
    assert load_config(str(p)) == c
    missing = tmp_path / "nope.toml"
    with pytest.raises(ConfigError, match="does not exist") as info:
        load_config(missing)
    assert str(missing) in str(info.value)
    bad = tmp_path / "bad.toml"
    bad.write_text("[time]\nsteps = \n")
    with pytest.raises(ConfigError, match="line 2") as info:
        load_config(bad)
    assert str(bad) in str(info.value)
    with pytest.raises(ConfigError, match="directory"):
        load_config(tmp_path)


# ---------------------------------------------------------------------------
# Round trips
# ---------------------------------------------------------------------------


def test_round_trip_defaults_and_explicit_values() -> None:
    c = SimulationConfig()
    text = c.to_toml()
    assert "max_iterations = 250" in text
    assert "beat_cycles = 1.0" in text
    assert config_from_toml(text) == c
    assert config_from_dict(c.to_dict()) == c
    c2 = SimulationConfig(fluid={"wall_height": 0.3, "model": "rft", "tensors": "authors"},
                          time={"steps_per_beat": 200, "beat_cycles": 2.5},
                          output={"per_beat": 20}, solver={"jacobian": "local"})
    assert config_from_toml(c2.to_toml()) == c2
    assert "wall_height = 0.3" in c2.to_toml()
    assert "wall_height" not in c.to_toml()


finite = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6)
positive = st.floats(min_value=1e-12, max_value=1e6, allow_nan=False, allow_infinity=False)


@st.composite
def valid_configs(draw: st.DrawFn) -> dict:
    spacing = draw(positive)
    radius = draw(st.floats(min_value=spacing * 1e-3, max_value=spacing))
    d: dict = {
        "filament": {
            "segments": draw(st.integers(3, 500)),
            "radius": radius,
            "spacing": spacing,
            "bending_stiffness": draw(positive),
            "twist_stiffness": draw(positive),
        },
        "fluid": {
            "viscosity": draw(positive),
            "model": draw(st.sampled_from(["rpy", "rft"])),
            "tensors": draw(st.sampled_from(["swan-brady", "authors"])),
        },
        "initial": {"perturbation": draw(st.floats(0, 1)), "seed": draw(st.integers(0, 2**40))},
        "solver": {
            "tolerance": draw(positive),
            "jacobian": draw(st.sampled_from(["full", "local"])),
            "max_retries": draw(st.integers(0, 10)),
        },
    }
    if draw(st.booleans()):
        d["fluid"]["wall_height"] = 2 * radius + draw(st.floats(0, 10))
    if draw(st.booleans()):
        d["solver"]["max_iterations"] = draw(st.integers(1, 10_000))
    driven = draw(st.booleans())
    s = [draw(st.one_of(st.just(0.0), st.floats(1e-3, 100))) for _ in range(3)]
    if driven and max(s) == 0:
        s[2] = 1.0
    if not driven:
        s = [0.0, 0.0, 0.0]
    d["driving"] = {"S": s, "A": [draw(finite) for _ in range(3)],
                    "k": [draw(finite) for _ in range(3)]}
    time: dict = {}
    if driven and draw(st.booleans()):
        time["steps_per_beat"] = draw(st.integers(1, 10_000))
    else:
        time["dt"] = draw(st.one_of(st.just("reference"), positive))
    if driven and draw(st.booleans()):
        time["beat_cycles"] = draw(st.floats(1e-3, 1e3))
    elif not driven or draw(st.booleans()):
        time["steps"] = draw(st.integers(1, 10**9))
    d["time"] = time
    if driven and draw(st.booleans()):
        d["output"] = {"per_beat": draw(st.integers(1, 1000))}
    elif draw(st.booleans()):
        d["output"] = {"every": draw(st.integers(1, 1000))}
    return d


@settings(max_examples=150, deadline=None)
@given(valid_configs())
def test_round_trip_hypothesis(d: dict) -> None:
    c = config_from_dict(d)
    assert config_from_toml(c.to_toml()) == c
    assert config_from_dict(c.to_dict()) == c
    assert SimulationConfig(**c.to_dict()) == c
    assert c.total_steps >= 1 and c.dt > 0


# ---------------------------------------------------------------------------
# Derived quantities
# ---------------------------------------------------------------------------


def test_derived_defaults() -> None:
    c = SimulationConfig(time={"dt": "reference"})
    assert c.length == pytest.approx(1.0)
    assert c.reference_dt == pytest.approx(1.6e-7, rel=1e-12)
    assert c.dt == c.reference_dt
    omega = c.angular_frequencies
    assert isinstance(omega, np.ndarray) and omega.shape == (3,)
    np.testing.assert_allclose(omega, [0.0, 0.0, 6561.0], rtol=1e-12)
    assert c.drive_frequency == pytest.approx(6561.0)
    assert c.drive_direction == 2
    assert c.beat_period == pytest.approx(2 * math.pi / 6561.0)
    ratio = c.beat_period / c.reference_dt  # 5985.35...: not an integer -> ceil
    assert c.total_steps == math.ceil(ratio)
    assert c.end_time == pytest.approx(c.beat_period)


def test_frequency_scaling() -> None:
    c = SimulationConfig(filament={"segments": 10, "spacing": 0.2, "radius": 0.1,
                                   "bending_stiffness": 2.0},
                         fluid={"viscosity": 4.0}, driving={"S": [3.0, 1.0, 0.0]})
    L = 2.0
    np.testing.assert_allclose(c.angular_frequencies,
                               np.array([81.0, 1.0, 0.0]) * 2.0 / (4.0 * L**4))
    assert c.drive_direction == 0
    assert c.reference_dt == pytest.approx(4.0 * 0.2**4 / 2.0)


def test_steps_per_beat_and_rounding() -> None:
    c = SimulationConfig(time={"steps_per_beat": 300, "beat_cycles": 7})
    assert c.time.dt is None
    assert c.dt == pytest.approx(c.beat_period / 300)
    assert c.total_steps == 2100  # exact despite floating point
    assert c.end_time == pytest.approx(7 * c.beat_period)
    # non-integer ratio: ceil
    period = 2 * math.pi / 6561.0
    c = SimulationConfig(time={"dt": period / 10.5, "beat_cycles": 1})
    assert c.total_steps == 11
    # ratio within 1e-9 relative of an integer: round
    c = SimulationConfig(time={"dt": period / 10 * (1 + 1e-12), "beat_cycles": 1})
    assert c.total_steps == 10
    # tiny run still has one step
    c = SimulationConfig(time={"dt": 1.0, "beat_cycles": 0.5})
    assert c.total_steps == 1


def test_step_count_run() -> None:
    c = SimulationConfig(time={"dt": 2e-7, "steps": 30})
    assert c.dt == 2e-7 and c.total_steps == 30
    assert c.end_time == pytest.approx(6e-6)
    c = SimulationConfig(time={"steps": 30})
    assert c.end_time == pytest.approx(30 * c.beat_period / DEFAULT_STEPS_PER_BEAT)


def test_underflowing_driving_frequency_means_no_period():
    """S so small that S⁴ underflows has no period: beats cannot be used."""
    with pytest.raises(ConfigError, match=r"\[time\] steps is required"):
        config_from_dict({"driving": {"S": [1e-234, 0.0, 0.0]}})
    with pytest.raises(ConfigError, match="infinite driving frequency"):
        config_from_dict({"driving": {"S": [0.0, 0.0, 1e100]}})


def test_adaptive_keys():
    cfg = config_from_dict({"time": {"adaptive": True, "beat_cycles": 2,
                                     "error_tolerance": 1e-5}, "output": {"per_beat": 10}})
    assert cfg.time.adaptive and cfg.time.error_tolerance == 1e-5
    assert config_from_toml(cfg.to_toml()) == cfg
    with pytest.raises(ConfigError, match=r"\[time\] adaptive"):
        config_from_dict({"time": {"adaptive": True}})
    with pytest.raises(ConfigError, match=r"\[time\] adaptive"):
        config_from_dict({"time": {"adaptive": "yes"}, "output": {"per_beat": 10}})
    with pytest.raises(ConfigError, match=r"\[time\] steps"):
        config_from_dict({"time": {"adaptive": True, "steps": 10}, "output": {"per_beat": 10}})
