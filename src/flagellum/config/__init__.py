"""Simulation settings: validated, immutable, read from and written to TOML.

Every key, its default, what it means and the rules between keys are described once, in
``docs/configuration.md``; the key names are a public contract. The package is split by
job: :mod:`~flagellum.config.errors` (:class:`ConfigError` and its messages),
:mod:`~flagellum.config.checks` (the rules a key declares), :mod:`~flagellum.config.sections`
(one model per TOML table), :mod:`~flagellum.config.simulation_config` (the whole
configuration, its resolved defaults and derived quantities) and
:mod:`~flagellum.config.reading` (mapping, TOML text, TOML file).
"""

from flagellum.config.errors import ConfigError
from flagellum.config.reading import config_from_dict, config_from_toml, load_config
from flagellum.config.sections import SECTION_MODELS as _SECTION_MODELS  # noqa: F401 (sweep spec)
from flagellum.config.sections import (
    SOLVER_METHODS,
    AxonemeConfig,
    DrivingConfig,
    FilamentConfig,
    FluidConfig,
    InitialConfig,
    OutputConfig,
    PhysicalConfig,
    SolverConfig,
    TimeConfig,
)
from flagellum.config.simulation_config import (
    DEFAULT_BEAT_CYCLES,
    DEFAULT_DT,
    DEFAULT_ORDER,
    DEFAULT_PERIODIC_TOLERANCE,
    DEFAULT_SETTLE_TOLERANCE,
    DEFAULT_STEPS_PER_BEAT,
    DEFAULT_STEPS_PER_BEAT_BDF2,
    SimulationConfig,
)

__all__ = [
    "DEFAULT_BEAT_CYCLES",
    "DEFAULT_DT",
    "DEFAULT_PERIODIC_TOLERANCE",
    "DEFAULT_SETTLE_TOLERANCE",
    "DEFAULT_ORDER",
    "DEFAULT_STEPS_PER_BEAT",
    "DEFAULT_STEPS_PER_BEAT_BDF2",
    "SOLVER_METHODS",
    "AxonemeConfig",
    "ConfigError",
    "DrivingConfig",
    "FilamentConfig",
    "FluidConfig",
    "InitialConfig",
    "OutputConfig",
    "PhysicalConfig",
    "SimulationConfig",
    "SolverConfig",
    "TimeConfig",
    "config_from_dict",
    "config_from_toml",
    "load_config",
]
