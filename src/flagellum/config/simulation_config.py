"""All settings of one simulation: the sections, the defaults that depend on several of
them, and the quantities derived from them (frequency, period, step, run length)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any, Literal

import numpy as np
import tomli_w
from pydantic import model_validator

from flagellum.config.errors import ConfigError, fmt, key_name, suggest, type_name
from flagellum.config.sections import (
    SECTION_MODELS,
    SECTIONS,
    AxonemeConfig,
    DrivingConfig,
    FilamentConfig,
    FluidConfig,
    Frozen,
    HeadConfig,
    InitialConfig,
    OutputConfig,
    PhysicalConfig,
    Section,
    SolverConfig,
    TimeConfig,
)
from flagellum.driving import angular_frequency, drive_period

#: Default ``[time] dt`` when neither ``dt`` nor ``steps_per_beat`` is given:
#: a positive float or the string ``"reference"`` (``μ ΔL⁴ / K_B``).
DEFAULT_DT: float | Literal["reference"] = "reference"

#: Default ``[time] steps_per_beat`` of driven runs when neither ``dt`` nor
#: ``steps_per_beat`` is given, with the default BDF3 (``[time] order = 3``; chosen by the
#: convergence study in ``benchmarks/convergence.py``; undriven runs fall back to
#: :data:`DEFAULT_DT`).
DEFAULT_STEPS_PER_BEAT: int = 40

#: The same with the BDF2 (``[time] order = 2``: the published solver's replica, the
#: adaptive controller, the shearable rod, or chosen).
DEFAULT_STEPS_PER_BEAT_BDF2: int = 60

#: Default ``[time] order`` where every order is available (the Kirchhoff rod, our solver,
#: fixed steps).
DEFAULT_ORDER: int = 3

#: Run length (periods of the fastest driving component) when neither
#: ``[time] steps`` nor ``[time] beat_cycles`` is given.
DEFAULT_BEAT_CYCLES: float = 1.0

#: Default ``[time] settle_tolerance``: the beat-averaged centroid height may vary by this
#: many filament lengths over ``settle_beats`` beats for the swimmer to count as settled.
DEFAULT_SETTLE_TOLERANCE: float = 0.01

#: Default ``[time] periodic_tolerance``: the shape may differ from the shape one beat
#: earlier by this many filament lengths (at any segment and phase) for the beat to count
#: as periodic; the solver's own noise is about 1e-7 L at the default tolerance, and 1e-5 L is
#: 1e-4 of a beat's amplitude (0.1–0.3 L).
DEFAULT_PERIODIC_TOLERANCE: float = 1e-5

#: Relative tolerance within which ``beat_cycles · period / dt`` counts as an
#: integer number of steps.
_STEP_ROUNDING_RTOL = 1e-9


def _section_instance(name: str, value: Any) -> Section:
    model = SECTION_MODELS[name]
    if value is None:
        return model()
    if isinstance(value, model):
        return value
    if isinstance(value, Section):
        key = f"[{name}]"
        raise ConfigError(f"{key} must be a {model.__name__} or a table of keys, not a "
                          f"{type(value).__name__}.", key)
    return model.model_validate(value)


def _unknown_section(name: Any, value: Any) -> ConfigError:
    name = str(name)
    listed = ", ".join(f"[{s}]" for s in SECTIONS)
    guess = suggest(name, list(SECTIONS))
    hint = f"; did you mean [{guess}]?" if guess else "."
    if not isinstance(value, Mapping):
        # A bare key at the top level: maybe it belongs in a section.
        owners = [s for s, m in SECTION_MODELS.items() if name in m.model_fields]
        if owners:
            hint = f"; it belongs in [{owners[0]}]."
        return ConfigError(f"unknown top-level key {name}{hint} Only sections are allowed at "
                           f"the top level: {listed}.", name)
    return ConfigError(f"unknown section [{name}]{hint} Allowed sections: {listed}.",
                       f"[{name}]")


def _check_reference_method(tim: TimeConfig, sol: SolverConfig) -> None:
    """Settings the replica of the published solver cannot honour are errors."""
    why = '[solver] method = "reference" (the published solver: fixed steps, driving at the ' \
          "start of each step, its own Jacobian)"
    if tim.adaptive:
        raise ConfigError(f"[time] adaptive = true cannot be used with {why}.", "[time] adaptive")
    if tim.driving_time != "start":
        raise ConfigError(f'[time] driving_time = "{tim.driving_time}" cannot be used with {why}; '
                          'use "start".', "[time] driving_time")
    if sol.jacobian != "full":
        raise ConfigError(f'[solver] jacobian = "{sol.jacobian}" cannot be used with {why}; '
                          "leave it out.", "[solver] jacobian")


#: the old spelling of ``[driving] law``: ``[axoneme] driving`` -> the law it names
OLD_LAW_SPELLING = {"prescribed": "travelling_wave", "sliding_control": "sliding_control"}


def _old_law_spelling(data: Mapping[str, Any]) -> Mapping[str, Any]:
    """``data`` with ``[axoneme] driving`` (the old spelling) moved to ``[driving] law``,
    saying so in one line (a :class:`FutureWarning`)."""
    axo = data.get("axoneme")
    if not isinstance(axo, Mapping) or "driving" not in axo:
        return data
    old = axo["driving"]
    key = "[axoneme] driving"
    law = OLD_LAW_SPELLING.get(old) if isinstance(old, str) else None
    if law is None:
        allowed = ", ".join(f'"{o}"' for o in OLD_LAW_SPELLING)
        raise ConfigError(f"{key} = {fmt(old)} is not a valid choice. Allowed values: "
                          f"{allowed} (the old spelling of [driving] law).", key)
    drv = data.get("driving")
    drv = dict(drv) if isinstance(drv, Mapping) else ({} if drv is None else drv)
    if isinstance(drv, dict):
        given = drv.get("law")
        if given is not None and given != law:
            raise ConfigError(f'{key} = "{old}" and [driving] law = {fmt(given)} disagree; '
                              f"give [driving] law alone.", "[driving] law")
        drv["law"] = law
    warnings.warn(f'{key} = "{old}" is now written [driving] law = "{law}"',
                  FutureWarning, stacklevel=2)
    return {**data, "axoneme": {k: v for k, v in axo.items() if k != "driving"},
            "driving": drv}


def _check_cosserat(fil: FilamentConfig, axo: AxonemeConfig, drv: DrivingConfig) -> None:
    """The rules between the Cosserat rod's keys (``[filament] model``, ``shear_stiffness``,
    ``axoneme_diameter``, ``[axoneme]`` and ``[driving] law = "sliding_control"``): the
    shearable rod needs its shear stiffness, the sliding control its axoneme diameter,
    and the Kirchhoff rod takes none of them."""
    if drv.law == "sliding_control" and fil.model != "cosserat":
        raise ConfigError('[driving] law = "sliding_control" drives the shearable rod\'s '
                          'motors: set [filament] model = "cosserat", or leave the law out '
                          "(the travelling wave).", "[driving] law")
    if fil.model != "cosserat":
        if fil.base != "free":
            raise ConfigError('[filament] base = "clamped" is only available for the shearable '
                              'rod: set [filament] model = "cosserat", or base = "free" (the '
                              "Kirchhoff rod always swims free).", "[filament] base")
        for name in ("shear_stiffness", "axoneme_diameter"):
            if getattr(fil, name) is not None:
                key = key_name("filament", name)
                raise ConfigError(f"{key} is only used by the shearable rod: set [filament] "
                                  'model = "cosserat" or remove it.', key)
        if axo != AxonemeConfig():
            raise ConfigError('[axoneme] is only used by the shearable rod: set [filament] '
                              'model = "cosserat" or remove the section.', "[axoneme]")
        return
    if fil.shear_stiffness is None:
        raise ConfigError('[filament] shear_stiffness is required with model = "cosserat" '
                          "(force; one number > 0 or a pair [S_2, S_3]).",
                          "[filament] shear_stiffness")
    if drv.law == "sliding_control" and fil.axoneme_diameter is None:
        raise ConfigError("[filament] axoneme_diameter is required with [driving] law = "
                          '"sliding_control" (a_t, length > 0).', "[filament] axoneme_diameter")


def _physical_driving(phy: PhysicalConfig, drv: DrivingConfig, raw: Any,
                      config_length: float) -> DrivingConfig:
    """[driving] with S (from ``frequency_hz``), A (from ``moment_amplitude_pn_um``) and k
    (from ``wavelength_um``: ``2π (L/λ) / L_config``, the configuration's L =
    ``config_length``) set on the driven components (those with S > 0; d3 when none is),
    checked against an explicit [driving] S or A; an explicit [driving] k with
    ``wavelength_um`` is an error naming both."""
    from flagellum import units

    driven = [j for j in range(3) if drv.S[j] > 0] or [2]
    raw = raw if isinstance(raw, Mapping) else {}
    update = {}
    if phy.wavelength_um is not None:
        if "k" in raw:
            raise ConfigError(f"[physical] wavelength_um = {fmt(phy.wavelength_um)} and "
                              f"[driving] k = {fmt(raw['k'])} both set the wavenumber "
                              "(k = 2π L/λ); give one of them.", "[physical] wavelength_um")
        k = units.wavenumber(phy.wavelength_um, phy.length_um, config_length)
        current = list(drv.k)
        for j in driven:
            current[j] = k
        update["k"] = tuple(current)
    scale = (phy.length_um, phy.viscosity_mpas, phy.bending_stiffness_pn_um2)
    for name, value, key in (
        ("S", None if phy.frequency_hz is None else
         units.swimming_number(*scale, phy.frequency_hz), "frequency_hz"),
        ("A", None if phy.moment_amplitude_pn_um is None else
         units.amplitude_number(phy.moment_amplitude_pn_um, phy.length_um,
                                phy.bending_stiffness_pn_um2), "moment_amplitude_pn_um"),
    ):
        if value is None:
            continue
        current = list(getattr(drv, name))
        if name in raw and any(not math.isclose(current[j], value, rel_tol=1e-9)
                               for j in driven):
            pk = key_name("physical", key)
            raise ConfigError(f"{pk} gives {name} = {value:.10g}, but [driving] {name} = "
                              f"{fmt(getattr(drv, name))}; give one of them (or make them "
                              "agree).", pk)
        for j in driven:
            current[j] = value
        update[name] = tuple(current)
    return drv.model_copy(update=update)


def _bdf2_only(tim: TimeConfig, fil: FilamentConfig, sol: SolverConfig) -> str | None:
    """Why only the BDF2 can be used with these settings, or None if the BDF3 can."""
    if sol.method == "reference":
        return '[solver] method = "reference" (the published solver\'s BDF2)'
    if tim.adaptive:
        return "[time] adaptive = true (its error estimate is the BDF2's)"
    if fil.model == "cosserat":
        return '[filament] model = "cosserat" (its step is the BDF2)'
    return None


def _resolve_time(tim: TimeConfig, out: OutputConfig, drv: DrivingConfig,
                  omega: float, bdf2_only: str | None = None) -> TimeConfig:
    """``[time]`` with the run length, the step, ``order`` and ``driving_time`` filled in,
    given the fastest driving frequency ``omega`` of ``drv`` (0: undriven) and why only the
    BDF2 can be used (:func:`_bdf2_only`; None: both orders can)."""
    if tim.order == 3 and bdf2_only is not None:
        raise ConfigError(f"[time] order = 3 cannot be used with {bdf2_only}; use order = 2 "
                          "or leave it out.", "[time] order")
    if omega == 0.0:
        why = ("there is no driving period because all components of [driving] S = "
               f"{fmt(drv.S)} are zero (or so small that S⁴ K_B / (μ L⁴) is zero)")
        for s_name, k_name, v in (("time", "beat_cycles", tim.beat_cycles),
                                  ("time", "steps_per_beat", tim.steps_per_beat),
                                  ("time", "settle_beats", tim.settle_beats),
                                  ("time", "periodic_beats", tim.periodic_beats),
                                  ("output", "per_beat", out.per_beat)):
            if v is not None:
                key = key_name(s_name, k_name)
                raise ConfigError(f"{key} = {fmt(v)} cannot be used: {why}.", key)
        if tim.steps is None:
            raise ConfigError(f"[time] steps is required: {why}, so the run length cannot "
                              f"be given in beats.", "[time] steps")
    update: dict[str, Any] = {}
    order = tim.order or (2 if bdf2_only is not None else DEFAULT_ORDER)
    update["order"] = order
    if omega > 0.0 and tim.steps is None and tim.beat_cycles is None:
        update["beat_cycles"] = DEFAULT_BEAT_CYCLES
    if tim.dt is None and tim.steps_per_beat is None and omega > 0.0:
        update["steps_per_beat"] = DEFAULT_STEPS_PER_BEAT if order == 3 \
            else DEFAULT_STEPS_PER_BEAT_BDF2
    elif tim.dt is None and tim.steps_per_beat is None:
        update["dt"] = DEFAULT_DT
    if tim.driving_time is None:
        # the moments at the step's end keep the scheme's order (at its start the lag is
        # first order: the published solver's choice, kept for the BDF2)
        update["driving_time"] = "end" if tim.adaptive or order == 3 else "start"
    tim = tim.model_copy(update=update)
    if tim.adaptive:
        if out.per_beat is None:
            raise ConfigError("[time] adaptive = true needs [output] per_beat: an adaptive "
                              "run saves frames at fixed times, not every n-th step.",
                              "[time] adaptive")
        if tim.steps is not None:
            raise ConfigError("[time] adaptive = true cannot be used with [time] steps: "
                              "give the run length as [time] beat_cycles.", "[time] steps")
    return tim


class SimulationConfig(Frozen):
    """All settings of one simulation, validated and with defaults resolved.

    Construct from Python with mappings or section instances, e.g.
    ``SimulationConfig(filament={"segments": 20}, fluid=FluidConfig(viscosity=2))``,
    or from TOML with :func:`~flagellum.config.load_config` /
    :func:`~flagellum.config.config_from_toml`. Invalid input raises
    :class:`~flagellum.config.ConfigError`. Instances are immutable. The keys and the
    resolution rules: ``docs/configuration.md``.

    Attributes
    ----------
    filament, fluid, driving, time, initial, solver, output, physical, axoneme, head
        The section models.
    """

    filament: FilamentConfig = FilamentConfig()
    fluid: FluidConfig = FluidConfig()
    driving: DrivingConfig = DrivingConfig()
    time: TimeConfig = TimeConfig()
    initial: InitialConfig = InitialConfig()
    solver: SolverConfig = SolverConfig()
    output: OutputConfig = OutputConfig()
    physical: PhysicalConfig = PhysicalConfig()
    axoneme: AxonemeConfig = AxonemeConfig()
    head: HeadConfig = HeadConfig()

    @model_validator(mode="before")
    @classmethod
    def _resolve(cls, data: Any) -> Any:
        if isinstance(data, cls):
            return data
        if not isinstance(data, Mapping):
            raise ConfigError(f"a configuration must be a table of sections, not "
                              f"{type_name(data)}.")
        for name, value in data.items():
            if name not in SECTIONS:
                raise _unknown_section(name, value)
        data = _old_law_spelling(data)
        sec: dict[str, Any] = {name: _section_instance(name, data.get(name))
                               for name in SECTIONS}
        fil, flu, drv = sec["filament"], sec["fluid"], sec["driving"]
        tim, sol, phy = sec["time"], sec["solver"], sec["physical"]
        _check_cosserat(fil, sec["axoneme"], drv)
        if phy.frequency_hz is not None or phy.moment_amplitude_pn_um is not None or \
                phy.wavelength_um is not None:
            drv = sec["driving"] = _physical_driving(phy, drv, data.get("driving"), fil.length)
        if phy.wavelength_um is not None:
            # a way of writing k: the resolved configuration (its TOML, the run file, the
            # sweep key) holds k alone, so a run given by its wavelength is the run of k
            phy = sec["physical"] = phy.model_copy(update={"wavelength_um": None})

        if phy.head_semi_axes_um is not None:
            hd = sec["head"]
            for other in ("preset", "semi_axes"):
                if getattr(hd, other) is not None:
                    raise ConfigError(f"[physical] head_semi_axes_um and [head] {other} both "
                                      "give the head's size; give one of them.",
                                      "[physical] head_semi_axes_um")
            if hd.shape is not None and len(phy.head_semi_axes_um) != \
                    {"sphere": 1, "spheroid": 2, "ellipsoid": 3}[hd.shape]:
                raise ConfigError(f"[head] shape = {hd.shape!r} does not match the "
                                  f"{len(phy.head_semi_axes_um)} values of [physical] "
                                  "head_semi_axes_um.", "[physical] head_semi_axes_um")
        if flu.wall_height is not None and flu.wall_height < 2.0 * fil.radius:
            key = "[fluid] wall_height"
            raise ConfigError(f"{key} = {fmt(flu.wall_height)} is less than 2 × [filament] "
                              f"radius = {fmt(2.0 * fil.radius)}; the first segment must be "
                              f"at least one diameter above the wall at z = 0.", key)
        if tim.periodic_beats is not None and sec["output"].per_beat is None:
            raise ConfigError("[time] periodic_beats needs [output] per_beat (frames at the "
                              "same phases of every beat, which it compares).",
                              "[time] periodic_beats")
        if tim.settle_beats is not None and flu.wall_height is None:
            raise ConfigError("[time] settle_beats needs a wall ([fluid] wall_height): it stops "
                              "the run once the height above the wall is steady.",
                              "[time] settle_beats")

        omega = float(np.max(angular_frequency(drv.S, length=fil.length,
                                               bending_stiffness=fil.bending_stiffness,
                                               viscosity=flu.viscosity)))
        if not math.isfinite(omega):
            raise ConfigError(f"[driving] S = {fmt(drv.S)} gives an infinite driving frequency "
                              "S⁴ K_B / (μ L⁴); use smaller values.", "[driving] S")
        sec["time"] = tim = _resolve_time(tim, sec["output"], drv, omega,
                                          _bdf2_only(tim, fil, sol))
        if sol.max_iterations is None:
            sec["solver"] = sol = sol.model_copy(update={"max_iterations": 5 * fil.segments})
        if sol.method == "reference":
            _check_reference_method(tim, sol)
        return sec

    # -- serialisation -----------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Plain nested mapping, as it would be written in TOML.

        Returns
        -------
        dict
            ``{section: {key: value}}`` with resolved values, vectors as lists,
            and absent (``None``) keys omitted. ``config_from_dict`` of the
            result gives an equal configuration. A Kirchhoff rod's has neither
            ``[filament] model`` nor ``[axoneme]``: its TOML (and its sweep run key)
            is the same as before the Cosserat rod existed. Where the BDF2 is the only
            order (the replica, adaptive steps, the Cosserat rod), ``[time] order`` is
            left out too, for the same reason.
        """
        out = {name: getattr(self, name).to_dict() for name in SECTIONS}
        if not out["physical"]:  # optional: absent unless given
            del out["physical"]
        if not out["head"]:  # a headless run: its TOML and sweep key as before heads
            del out["head"]
        if _bdf2_only(self.time, self.filament, self.solver) is not None:
            # the one order there is: the TOML and run key as before ``order`` existed
            del out["time"]["order"]
        if self.filament.model == "kirchhoff":  # the Kirchhoff rod's settings as before
            del out["filament"]["model"], out["axoneme"]
        return out

    def to_toml(self) -> str:
        """TOML text of this configuration with every value written explicitly.

        Returns
        -------
        str
            TOML document; ``config_from_toml`` of it gives an equal configuration.
        """
        return tomli_w.dumps(self.to_dict())

    # -- derived quantities -------------------------------------------------

    @property
    def length(self) -> float:
        """Filament length ``L = N ΔL`` (length)."""
        return self.filament.length

    @property
    def wall(self) -> bool:
        """Whether a plane wall at ``z = 0`` is present (``[fluid] wall_height`` given)."""
        return self.fluid.wall

    @property
    def physical_scales(self):
        """:class:`flagellum.units.PhysicalScales` of ``[physical]``, or None without it."""
        p = self.physical
        if p.length_um is None:
            return None
        from flagellum import units

        driven = [j for j in range(3) if self.driving.S[j] > 0]
        S = max(self.driving.S) if driven else None
        A = float(self.driving.A[driven[0]]) if driven and self.driving.A[driven[0]] > 0 \
            else None
        k = float(self.driving.k[driven[0]]) if driven else None
        return units.scales(p.length_um, p.viscosity_mpas, p.bending_stiffness_pn_um2, S=S,
                            A=A, k=k, config_length=self.length,
                            config_viscosity=self.fluid.viscosity,
                            config_stiffness=self.filament.bending_stiffness)

    @property
    def angular_frequencies(self) -> np.ndarray:
        """Angular frequencies ``ω_j = S_j⁴ K_B / (μ L⁴)`` of the three driving components.

        Returns
        -------
        numpy.ndarray, shape (3,)
            Radians per unit time, along (d1, d2, d3). A fresh array each call.
        """
        return angular_frequency(self.driving.S, length=self.length,
                                 bending_stiffness=self.filament.bending_stiffness,
                                 viscosity=self.fluid.viscosity)

    @property
    def drive_frequency(self) -> float:
        """Largest driving angular frequency ``max_j ω_j`` (radians per unit time); 0 if none."""
        return float(np.max(self.angular_frequencies))

    @property
    def drive_direction(self) -> int:
        """Index (0, 1, 2 for d1, d2, d3) of the fastest driving component; -1 if none.

        Ties go to the lowest index.
        """
        omega = self.angular_frequencies
        return int(np.argmax(omega)) if omega.max() > 0 else -1

    @property
    def beat_period(self) -> float | None:
        """Period ``2π / drive_frequency`` of the fastest component (time); ``None`` if undriven."""
        return drive_period(self.angular_frequencies)

    @property
    def reference_dt(self) -> float:
        """Reference time step ``μ ΔL⁴ / K_B`` (time), the system's smallest time scale."""
        return (self.fluid.viscosity * self.filament.spacing**4
                / self.filament.bending_stiffness)

    @property
    def dt(self) -> float:
        """The resolved time step (time).

        An explicit ``dt``; ``reference_dt`` for ``dt = "reference"``; or
        ``beat_period / steps_per_beat``.
        """
        t = self.time
        if t.steps_per_beat is not None:
            assert self.beat_period is not None
            return self.beat_period / t.steps_per_beat
        if t.dt == "reference":
            return self.reference_dt
        assert isinstance(t.dt, float)
        return t.dt

    @property
    def total_steps(self) -> int:
        """Number of time steps of the run.

        ``[time] steps`` when given. For ``beat_cycles`` runs the ratio
        ``r = beat_cycles · beat_period / dt`` is rounded to the
        nearest integer when it is within a relative 1e-9 of one (so that
        e.g. ``steps_per_beat`` runs give exactly ``beat_cycles ·
        steps_per_beat`` steps despite floating-point error); otherwise it is
        rounded up (``ceil``), so the run covers at least ``end_time`` and
        ``total_steps · dt`` may exceed ``end_time`` by less than one
        step. Always >= 1.
        """
        t = self.time
        if t.steps is not None:
            return t.steps
        assert t.beat_cycles is not None and self.beat_period is not None
        ratio = t.beat_cycles * self.beat_period / self.dt
        nearest = round(ratio)
        if abs(ratio - nearest) <= _STEP_ROUNDING_RTOL * ratio:
            n = int(nearest)
        else:
            n = math.ceil(ratio)
        return max(n, 1)

    @property
    def end_time(self) -> float:
        """Nominal end time of the run (time), starting from t = 0.

        ``total_steps · dt`` for runs given in steps, and
        ``beat_cycles · beat_period`` for runs given in beats.
        """
        t = self.time
        if t.steps is not None:
            return t.steps * self.dt
        assert t.beat_cycles is not None and self.beat_period is not None
        return t.beat_cycles * self.beat_period
