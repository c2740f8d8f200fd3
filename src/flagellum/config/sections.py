"""The sections of a simulation's TOML file, one pydantic model each, rules declared on them.

Each key's type, default and check are stated once, on its field (the checks of
:mod:`flagellum.config.checks`); rules between keys of one section are the models'
``model_validator``\\ s. What each key means: ``docs/configuration.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal, get_args

from pydantic import (
    BaseModel,
    ConfigDict,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from flagellum.config.checks import (
    Check,
    Choice,
    Flag,
    Integer,
    Lengths,
    Real,
    RealOrPair,
    Registered,
    RunFile,
    TimeStep,
    Vector3,
    as_float,
)
from flagellum.config.errors import (
    ConfigError,
    fmt,
    key_name,
    refuse,
    suggest,
    type_name,
)
from flagellum.registry import DRIVING_LAWS, HYDRODYNAMICS, ROD_MODELS

Vector = Annotated[tuple[float, float, float], Vector3()]
Positive = Annotated[float, Real()]
SolverMethod = Literal["flagellum", "reference"]
SOLVER_METHODS: tuple[str, ...] = get_args(SolverMethod)


def translate(exc: ValidationError, where: str) -> ConfigError:
    """A pydantic ``ValidationError`` as one :class:`ConfigError`: the first raised by our
    own checks, unchanged, or else (which should not happen) the first error reworded
    without pydantic's text, naming the key (``where``: the section, or "" for the whole
    configuration)."""
    errors = exc.errors(include_url=False)
    for err in errors:
        if isinstance(original := (err.get("ctx") or {}).get("error"), ConfigError):
            return original
    loc = [where] * bool(where) + [str(p) for p in errors[0].get("loc", ())
                                   if not isinstance(p, int)]
    key = key_name(loc[0], ".".join(loc[1:])) if len(loc) > 1 else \
        f"[{loc[0]}]" if loc else "configuration"
    value = errors[0].get("input")
    return ConfigError(f"{key} = {fmt(value)} is not a valid value ({type_name(value)} "
                       "given).", key)


class Frozen(BaseModel):
    """A model whose construction errors are ConfigErrors and that cannot be changed.

    Messages name a section model by its TOML table, ``section`` (``""`` for the whole
    configuration).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    #: The TOML table this model reads ("" for the whole configuration).
    section: ClassVar[str] = ""

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise translate(exc, self.section) from None

    @classmethod
    def model_validate(cls, obj: Any, **kwargs: Any) -> Any:  # noqa: D102
        try:
            return super().model_validate(obj, **kwargs)
        except ValidationError as exc:
            raise translate(exc, cls.section) from None

    def _immutable(self, name: str, verb: str) -> ConfigError:
        where = self.section
        what = f"configuration [{where}]" if where else "the configuration"
        key = key_name(where, name) if where else f"[{name}]"
        hint = " Build a new configuration instead." if verb == "set" else ""
        return ConfigError(f"{what} is immutable; cannot {verb} {name}.{hint}", key)

    def __setattr__(self, name: str, value: Any) -> None:
        raise self._immutable(name, "set")

    def __delattr__(self, name: str) -> None:
        raise self._immutable(name, "delete")


class Section(Frozen):
    """Base of the section models: strict, with every given value checked as its field
    declares (``None`` means absent for an optional key) and unknown keys refused by name."""

    model_config = ConfigDict(frozen=True, strict=True, extra="forbid")

    #: Pairs of keys that cannot both be given: (key, other key, why).
    exclusive: ClassVar[tuple[tuple[str, str, str], ...]] = ()

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, cls):
            return data
        if not isinstance(data, Mapping):
            key = f"[{cls.section}]"
            raise ConfigError(f"{key} must be a table of keys, not {type_name(data)} "
                              f"({fmt(data)}).", key)
        allowed = list(cls.__pydantic_fields__)
        for name in data:
            if not isinstance(name, str):
                raise ConfigError(f"key {name!r} in [{cls.section}] must be a string.",
                                  f"[{cls.section}]")
            if name not in allowed:
                guess = suggest(name, allowed)
                hint = f"; did you mean {guess}?" if guess else "."
                raise ConfigError(f"unknown key [{cls.section}] {name}{hint} Allowed keys in "
                                  f"[{cls.section}]: {', '.join(allowed)}.",
                                  key_name(cls.section, name))
        for a, b, why in cls.exclusive:
            if data.get(a) is not None and data.get(b) is not None:
                raise ConfigError(f"[{cls.section}] {a} = {fmt(data[a])} and [{cls.section}] "
                                  f"{b} = {fmt(data[b])} are both given; {why}",
                                  key_name(cls.section, a))
        return cls._fill(data)

    @classmethod
    def _fill(cls, data: Mapping[str, Any]) -> Mapping[str, Any]:
        """Defaults that depend on other keys of the section (none unless overridden)."""
        return data

    @field_validator("*", mode="before")
    @classmethod
    def _declared(cls, value: Any, info: ValidationInfo) -> Any:
        field = cls.__pydantic_fields__[info.field_name]  # (model_fields is slower)
        if value is None and field.default is None:  # an optional key left out
            return None
        for check in field.metadata:
            if isinstance(check, Check):
                return check(key_name(cls.section, info.field_name), value, field.annotation)
        return value

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML-ready mapping of this section (``None`` values omitted).

        Returns
        -------
        dict
            Key -> value, with vectors as lists of floats.
        """
        return {name: list(v) if isinstance(v, tuple) else v
                for name in type(self).model_fields if (v := getattr(self, name)) is not None}


TAPER_TABLE_HELP = ("rows [s, K_B/K_B0, K_T/K_T0, a/a0] with s the arclength fraction, "
                    "increasing from 0 to 1, the ratios positive and 1 at s = 0")


@dataclass(frozen=True)
class TaperTable(Check):
    """``[filament] taper_table``: rows ``[s, K_B/K_B0, K_T/K_T0, a/a0]``, ``s`` increasing from
    0 to 1 (arclength over L), the ratios finite and positive and all 1 at ``s = 0`` (the
    ``[filament]`` values are the proximal ones)."""

    def __call__(self, key: str, value: Any, annotation: Any
                 ) -> tuple[tuple[float, float, float, float], ...]:
        if not isinstance(value, list | tuple) or len(value) < 2:
            raise refuse(key, value, f"must be an array of at least 2 {TAPER_TABLE_HELP}")
        rows = []
        for i, row in enumerate(value):
            if not isinstance(row, list | tuple) or len(row) != 4:
                raise ConfigError(f"{key} = {fmt(value)}: row {i + 1} must be 4 numbers "
                                  f"[s, K_B/K_B0, K_T/K_T0, a/a0], not {fmt(row)}.", key)
            numbers = tuple(as_float(f"{key} row {i + 1}", v) for v in row)
            if min(numbers[1:]) <= 0.0:
                raise ConfigError(f"{key}: row {i + 1} = {fmt(row)} has a ratio that is not "
                                  "positive; the ratios must be > 0.", key)
            rows.append(numbers)
        s = [r[0] for r in rows]
        if s[0] != 0.0 or s[-1] != 1.0 or any(b <= a for a, b in zip(s[:-1], s[1:], strict=True)):
            raise ConfigError(f"{key}: the arclength fractions s = {fmt(s)} must increase "
                              "strictly from 0 (the proximal end) to 1 (the tip).", key)
        if rows[0][1:] != (1.0, 1.0, 1.0):
            raise ConfigError(f"{key}: the first row (s = 0) is {fmt(list(rows[0]))}; its "
                              "ratios must be 1 ([filament] bending_stiffness, "
                              "twist_stiffness and radius are the proximal values).", key)
        return tuple(rows)  # type: ignore[return-value]


#: the keys of each [filament] taper kind (beside ``taper`` itself)
TAPER_KEYS: dict[str, tuple[str, ...]] = {
    "constant": (),
    "linear": ("taper_bending", "taper_twist", "taper_radius"),
    "power": ("taper_bending", "taper_twist", "taper_radius", "taper_exponent"),
    "table": ("taper_table",),
}


class FilamentConfig(Section):
    """``[filament]``: geometry (length) and elasticity (force × length²) of the rod, and
    which rod: the Kirchhoff rod, or the shearable Cosserat rod of chapter 8
    (``docs/reports/cosserat.md``) with its shear stiffness (force) and axoneme diameter (length),
    and, for that rod, a ``base`` that is ``"free"`` (a swimmer) or ``"clamped"`` (its
    first segment held where it starts, as a basal body fixed to a pipette).
    The rules between these and ``[axoneme]`` are the whole configuration's
    (:class:`~flagellum.config.SimulationConfig`)."""

    section: ClassVar[str] = "filament"

    segments: Annotated[int, Integer(3, "a filament needs at least 3 segments")] = 50
    radius: Positive = 0.01
    spacing: Positive = 0.02
    bending_stiffness: Positive = 1.0
    twist_stiffness: Positive = 1.0
    #: a name of :data:`flagellum.registry.ROD_MODELS` ("kirchhoff", "cosserat", …)
    model: Annotated[str, Registered(ROD_MODELS)] = "kirchhoff"
    shear_stiffness: Annotated[float | tuple[float, float] | None, RealOrPair(
        "force; S_2, S_3 along d2, d3")] = None
    axoneme_diameter: Annotated[float | None, Real(what="length")] = None
    base: Annotated[Literal["free", "clamped"], Choice()] = "free"
    #: the taper law (``flagellum.rod.taper``): the stiffnesses and radius above are the
    #: proximal values, K_B(s) = K_B0 f_B(s/L), …
    taper: Annotated[Literal["constant", "linear", "power", "table"], Choice()] = "constant"
    taper_bending: Annotated[float | None, Real(what="distal ratio K_B(L)/K_B0")] = None
    taper_twist: Annotated[float | None, Real(what="distal ratio K_T(L)/K_T0")] = None
    taper_radius: Annotated[float | None, Real(what="distal ratio a(L)/a0")] = None
    taper_exponent: Annotated[float | None, Real(what="the power p of taper = \"power\"")] = None
    taper_table: Annotated[tuple[tuple[float, float, float, float], ...] | None,
                           TaperTable()] = None

    def to_dict(self) -> dict[str, Any]:
        """As :meth:`Section.to_dict`, without ``base`` when it is ``"free"`` and ``taper``
        when it is ``"constant"`` (the defaults), so that the TOML and sweep run key of every
        configuration written before they existed are unchanged; ``taper_table`` as lists."""
        out = super().to_dict()
        if out.get("base") == "free":
            del out["base"]
        if out.get("taper") == "constant":
            del out["taper"]
        if "taper_table" in out:
            out["taper_table"] = [list(row) for row in out["taper_table"]]
        return out

    @model_validator(mode="after")
    def _taper_keys(self) -> FilamentConfig:
        allowed = TAPER_KEYS[self.taper]
        for name in ("taper_bending", "taper_twist", "taper_radius", "taper_exponent",
                     "taper_table"):
            if getattr(self, name) is not None and name not in allowed:
                key = key_name("filament", name)
                kinds = [k for k, names in TAPER_KEYS.items() if name in names]
                raise ConfigError(f"{key} is given but [filament] taper = {self.taper!r}; "
                                  f"{name} belongs to taper = "
                                  f"{' or '.join(repr(k) for k in kinds)}"
                                  + (f" (the keys of {self.taper!r}: {', '.join(allowed)})."
                                     if allowed else "."), key)
        if self.taper != "constant" and self.model != "kirchhoff":
            raise ConfigError(f"[filament] taper = {self.taper!r} is the Kirchhoff rod's "
                              f'(model = "kirchhoff"); [filament] model = {self.model!r} has '
                              'no taper (leave taper out, or "constant").', "[filament] taper")
        if self.taper == "power" and self.taper_exponent is None:
            raise ConfigError('[filament] taper = "power" needs [filament] taper_exponent, the '
                              "power p of f(x) = (1 − (1 − r^(1/p)) x)^p.",
                              "[filament] taper_exponent")
        if self.taper == "table" and self.taper_table is None:
            raise ConfigError(f'[filament] taper = "table" needs [filament] taper_table, '
                              f"{TAPER_TABLE_HELP}.", "[filament] taper_table")
        if self.taper in ("linear", "power"):
            largest = max(1.0, self.taper_radius or 1.0)
        elif self.taper == "table":
            largest = max(row[3] for row in self.taper_table or ((0, 1, 1, 1),))
        else:
            largest = 1.0
        if self.taper != "constant" and largest * self.radius > self.spacing:
            key = ("[filament] taper_table" if self.taper == "table"
                   else "[filament] taper_radius")
            raise ConfigError(f"{key}: the tapered radius reaches {fmt(largest * self.radius)}, "
                              f"larger than [filament] spacing = {fmt(self.spacing)}; the "
                              "radius must be at most the spacing everywhere.", key)
        return self

    @model_validator(mode="after")
    def _radius_within_spacing(self) -> FilamentConfig:
        if self.radius > self.spacing:
            rk = "[filament] radius"
            raise ConfigError(f"{rk} = {fmt(self.radius)} is larger than [filament] spacing = "
                              f"{fmt(self.spacing)}; the radius must be at most the spacing "
                              f"(touching spheres have radius = spacing / 2).", rk)
        return self

    @property
    def length(self) -> float:
        """Filament length ``L = N ΔL`` (length)."""
        return self.segments * self.spacing


class FluidConfig(Section):
    """``[fluid]``: viscosity μ (force × time / length²), mobility model, optional wall."""

    section: ClassVar[str] = "fluid"

    viscosity: Positive = 1.0
    #: a name of :data:`flagellum.registry.HYDRODYNAMICS` ("rpy", "rft", …)
    model: Annotated[str, Registered(HYDRODYNAMICS)] = "rpy"
    tensors: Annotated[Literal["swan-brady", "authors"], Choice()] = "swan-brady"
    wall_height: Annotated[float | None, Real(what="omit the key for free space")] = None

    @property
    def wall(self) -> bool:
        """Whether a plane wall at ``z = 0`` is present."""
        return self.wall_height is not None


class DrivingConfig(Section):
    """``[driving]``: the law of the active moments (``law``, a name of
    :data:`flagellum.registry.DRIVING_LAWS`: the travelling wave by default, or the
    Cosserat rod's sliding control) and the travelling wave's sperm numbers, amplitudes
    and wavenumbers, components along (d1, d2, d3). ``law`` is absent from
    :meth:`to_dict` when it is the travelling wave, so that the TOML and sweep run key of
    every configuration written before it existed are unchanged."""

    section: ClassVar[str] = "driving"

    S: Vector = (0.0, 0.0, 9.0)
    A: Vector = (0.0, 0.0, 15.0)
    k: Vector = (0.0, 0.0, 4.0 * math.pi)
    law: Annotated[str, Registered(DRIVING_LAWS)] = "travelling_wave"
    #: a constant active moment added to the wave, in the units of A: m_j K_B0 / L
    mean: Annotated[tuple[float, float, float] | None, Vector3()] = None

    def to_dict(self) -> dict[str, Any]:
        """As :meth:`Section.to_dict`, without ``law`` when it is the travelling wave (and
        without ``mean`` when it is not given, as every optional key)."""
        out = super().to_dict()
        if out.get("law") == "travelling_wave":
            del out["law"]
        return out

    @model_validator(mode="after")
    def _mean_is_the_waves(self) -> DrivingConfig:
        if self.mean is not None and self.law != "travelling_wave":
            raise ConfigError(f'[driving] mean is added to the travelling wave (law = '
                              f'"travelling_wave"); [driving] law = {self.law!r} takes no mean.',
                              "[driving] mean")
        return self

    @field_validator("S", mode="after")
    @classmethod
    def _swimming_numbers_non_negative(cls, S: tuple[float, float, float]) -> Any:
        if min(S) < 0:
            key = "[driving] S"
            raise ConfigError(f"{key} = {fmt(S)} has a negative component; sperm numbers "
                              f"S = L (μ ω / K_B)^(1/4) are >= 0 (reverse the travelling wave "
                              f"with the sign of [driving] k instead).", key)
        return S


class TimeConfig(Section):
    """``[time]``: time step and run length; :class:`~flagellum.config.SimulationConfig`
    resolves the keys left ``None`` here (``dt``/``steps_per_beat``, ``steps``/
    ``beat_cycles``, ``driving_time``)."""

    section: ClassVar[str] = "time"
    exclusive: ClassVar[tuple[tuple[str, str, str], ...]] = (
        ("steps", "beat_cycles",
         "give the run length either as a number of steps or as a number of beats."),
        ("dt", "steps_per_beat",
         "give the time step either explicitly or as a number of steps per beat."),
    )

    dt: Annotated[float | Literal["reference"] | None, TimeStep()] = None
    steps_per_beat: Annotated[int | None, Integer()] = None
    steps: Annotated[int | None, Integer()] = None
    beat_cycles: Annotated[float | None, Real()] = None
    adaptive: Annotated[bool, Flag()] = False
    order: Annotated[int | None, Integer(2, "the order of the multistep formula: 2 or 3")] = None
    error_tolerance: Positive = 1e-4
    driving_time: Annotated[Literal["start", "end"] | None, Choice()] = None
    settle_beats: Annotated[int | None, Integer(
        2, "complete beats the height must stay steady over")] = None
    settle_tolerance: Annotated[float | None, Real(what="filament lengths")] = None
    periodic_beats: Annotated[int | None, Integer(
        2, "complete beats the shape must repeat itself over")] = None
    periodic_tolerance: Annotated[float | None, Real(what="filament lengths")] = None

    @field_validator("order", mode="after")
    @classmethod
    def _order_two_or_three(cls, order: int | None) -> Any:
        if order is not None and order > 3:
            raise ConfigError(f"[time] order = {order} is not available; the multistep formula "
                              "is the BDF2 (2, the thesis's) or the BDF3 (3).", "[time] order")
        return order

    @model_validator(mode="after")
    def _settle_tolerance_needs_beats(self) -> TimeConfig:
        if self.settle_tolerance is not None and self.settle_beats is None:
            raise ConfigError("[time] settle_tolerance needs [time] settle_beats (over how "
                              "many beats the height must be steady).", "[time] settle_tolerance")
        if self.periodic_tolerance is not None and self.periodic_beats is None:
            raise ConfigError("[time] periodic_tolerance needs [time] periodic_beats (over how "
                              "many beats the shape must repeat itself).",
                              "[time] periodic_tolerance")
        return self


class InitialConfig(Section):
    """``[initial]``: the straight rod with seeded tilts (radians), or a frame of a run."""

    section: ClassVar[str] = "initial"

    perturbation: Annotated[float, Real("non-negative", what="radians")] = 1e-6
    seed: Annotated[int, Integer(0)] = 0
    start_from: Annotated[str | None, RunFile()] = None
    start_frame: Annotated[int | None, Integer(None)] = None
    pitch_deg: Annotated[float | None, Real("none", 90.0, "degrees")] = None
    roll_deg: Annotated[float | None, Real("none", 180.0, "degrees")] = None
    align: Annotated[bool | None, Flag()] = None

    @model_validator(mode="after")
    def _start_from_rules(self) -> InitialConfig:
        if self.start_from is None and self.start_frame is not None:
            raise ConfigError("[initial] start_frame needs [initial] start_from (the run file "
                              "whose frame to start from).", "[initial] start_frame")
        if self.start_from is None and self.align:
            raise ConfigError("[initial] align needs [initial] start_from (the run whose "
                              "frame to move into place).", "[initial] align")
        posed = [n for n in ("pitch_deg", "roll_deg") if getattr(self, n) is not None]
        if posed and self.start_from is not None and not self.align:
            key = key_name("initial", posed[0])
            raise ConfigError(f"{key} with [initial] start_from needs [initial] align = true: "
                              "the pose is measured from the aligned frame (long axis along x, "
                              "best-fit plane parallel to the wall).", key)
        return self


class SolverConfig(Section):
    """``[solver]``: the implicit step's Broyden iteration, or the published solver's
    replica; ``max_iterations`` ``None`` here is resolved to ``5 N``."""

    section: ClassVar[str] = "solver"

    tolerance: Positive = 1e-6
    max_iterations: Annotated[int | None, Integer()] = None
    jacobian: Annotated[Literal["full", "local"], Choice()] = "full"
    max_retries: Annotated[int, Integer(0)] = 6
    method: Annotated[SolverMethod, Choice()] = "flagellum"


class OutputConfig(Section):
    """``[output]``: save every n-th step (1 unless ``per_beat`` is given) or n per beat."""

    section: ClassVar[str] = "output"
    exclusive: ClassVar[tuple[tuple[str, str, str], ...]] = (
        ("every", "per_beat", "save either every n-th step or a number of frames per beat."),
    )

    every: Annotated[int | None, Integer()] = None
    per_beat: Annotated[int | None, Integer()] = None

    @classmethod
    def _fill(cls, data: Mapping[str, Any]) -> Mapping[str, Any]:
        if data.get("every") is None and data.get("per_beat") is None:
            return {**data, "every": 1}
        return data


PHYSICAL_SCALES = ("length_um", "viscosity_mpas", "bending_stiffness_pn_um2")


class PhysicalConfig(Section):
    """``[physical]``: the sperm in µm, mPa·s and pN·µm² (optional; :mod:`flagellum.units`);
    ``frequency_hz`` and ``moment_amplitude_pn_um`` then set [driving] S and A, and
    ``wavelength_um`` sets [driving] k (``k = 2π (L/λ) / L_config``; it is a way of writing
    k: :class:`~flagellum.config.SimulationConfig` resolves it into k and leaves it out,
    so the run, its TOML and its sweep key are those of that k)."""

    section: ClassVar[str] = "physical"

    length_um: Annotated[float | None, Real()] = None
    viscosity_mpas: Annotated[float | None, Real()] = None
    bending_stiffness_pn_um2: Annotated[float | None, Real()] = None
    frequency_hz: Annotated[float | None, Real()] = None
    moment_amplitude_pn_um: Annotated[float | None, Real()] = None
    wavelength_um: Annotated[float | None, Real()] = None
    #: the head's semi-axes in µm (instead of [head] semi_axes; flagellum.head)
    head_semi_axes_um: Annotated[tuple[float, ...] | None,
                                 Lengths("the head's semi-axes, µm")] = None

    @model_validator(mode="after")
    def _scales_together(self) -> PhysicalConfig:
        missing = [name for name in PHYSICAL_SCALES if getattr(self, name) is None]
        if missing and self.to_dict():
            raise ConfigError(f"[physical] needs {', '.join(PHYSICAL_SCALES)} together (the "
                              f"length, viscosity and stiffness that fix the units); missing: "
                              f"{', '.join(missing)}.", key_name("physical", missing[0]))
        return self


class AxonemeConfig(Section):
    """``[axoneme]``: the motors of the Cosserat rod (only with ``[filament] model =
    "cosserat"``) under ``[driving] law = "sliding_control"``: the sliding control of eq. 8.15,
    ``f^a + α ∂f^a/∂t = f0 + β Δ + γ ∂Δ/∂t``, with the optional saturation
    ``− κ3 Δ³`` on its right-hand side (``cubic_gain``, force / length⁴, ≥ 0; default 0,
    the linear law, and then absent from :meth:`to_dict`, so that the TOML and sweep run
    key of every configuration written before it existed are unchanged)."""

    section: ClassVar[str] = "axoneme"

    alpha: Annotated[float, Real("non-negative", what="α is a relaxation time")] = 0.0
    beta: Annotated[float, Real("none", what="force / length²")] = 0.0
    gamma: Annotated[float, Real("none", what="force × time / length²")] = 0.0
    basal_sliding: Annotated[float, Real("none", what="length")] = 0.0
    prescribed_force: Annotated[float, Real("none", what="force / length")] = 0.0
    cubic_gain: Annotated[float, Real("non-negative", what="κ3 of the saturating motor "
                                                           "term − κ3 Δ³, force / length⁴")] = 0.0

    def to_dict(self) -> dict[str, Any]:
        """As :meth:`Section.to_dict`, without ``cubic_gain`` when it is 0 (the linear law)."""
        out = super().to_dict()
        if out.get("cubic_gain") == 0.0:
            del out["cubic_gain"]
        return out


HEAD_SHAPES = {"sphere": 1, "spheroid": 2, "ellipsoid": 3}


class HeadConfig(Section):
    """``[head]``: a rigid ellipsoidal head clamped to the proximal end of the flagellum
    (optional; :mod:`flagellum.head`). ``preset`` (``"human"``, ``"bull"``: published
    dimensions), or ``semi_axes`` in the configuration's lengths (``a1`` along the
    flagellum; one value for a sphere, two for a spheroid ``a1, a2 = a3``, three for an
    ellipsoid) with an optional ``shape`` that must agree with their number, or
    ``[physical] head_semi_axes_um``; ``neck``: the gap between the head and the
    flagellum (length, default 0). Absent, the run is the headless run, bitwise."""

    section: ClassVar[str] = "head"
    exclusive: ClassVar[tuple[tuple[str, str, str], ...]] = (
        ("preset", "semi_axes", "a preset gives the semi-axes; give one of them."),
        ("preset", "shape", "a preset's head is an ellipsoid; give one of them."),
    )

    preset: Annotated[Literal["human", "bull"] | None, Choice()] = None
    shape: Annotated[Literal["sphere", "spheroid", "ellipsoid"] | None, Choice()] = None
    semi_axes: Annotated[tuple[float, ...] | None,
                         Lengths("a1 along the flagellum, then a2, a3; length")] = None
    neck: Annotated[float | None, Real("non-negative", what="length")] = None

    @property
    def present(self) -> bool:
        """Whether the section gives a head (any key set)."""
        return bool(self.to_dict())

    @property
    def resolved_shape(self) -> str:
        """``shape``, or the shape the number of semi-axes gives."""
        if self.shape is not None:
            return self.shape
        count = len(self.semi_axes or (0, 0, 0))
        return {1: "sphere", 2: "spheroid"}.get(count, "ellipsoid")

    @model_validator(mode="after")
    def _shape_and_axes_agree(self) -> HeadConfig:
        if self.shape is not None and self.semi_axes is not None and \
                len(self.semi_axes) != HEAD_SHAPES[self.shape]:
            raise ConfigError(f"[head] shape = {self.shape!r} takes "
                              f"{HEAD_SHAPES[self.shape]} semi-axes; [head] semi_axes = "
                              f"{fmt(list(self.semi_axes))} has {len(self.semi_axes)}.",
                              "[head] semi_axes")
        return self


SECTION_MODELS: dict[str, type[Section]] = {
    model.section: model
    for model in (FilamentConfig, FluidConfig, DrivingConfig, TimeConfig, InitialConfig,
                  SolverConfig, OutputConfig, PhysicalConfig, AxonemeConfig, HeadConfig)
}
SECTIONS: tuple[str, ...] = tuple(SECTION_MODELS)
