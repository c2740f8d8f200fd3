"""Registries of the simulator's parts, keyed by the configuration's own words.

A part of the model that a configuration names (``[fluid] model``, ``[filament] model``,
``[driving] law``) is looked up here, so that a new one is one module and one
:meth:`Registry.register` call, from inside the package or from outside it::

    from flagellum.registry import HYDRODYNAMICS

    @HYDRODYNAMICS.register("stokeslet")
    def build_stokeslets(cfg):           # cfg: flagellum.SimulationConfig
        return MyStokeslets(cfg.filament.radius, cfg.fluid.viscosity)

and ``[fluid] model = "stokeslet"`` is then a valid configuration whose runs use it
(``docs/extending.md``). The built-in parts are registered by the dotted path of their
factory (``"module:function"``), imported when first used, so that reading a
configuration imports none of the numerics.

What a factory takes and returns:

* :data:`HYDRODYNAMICS` (``[fluid] model``): ``factory(cfg) -> Hydrodynamics``, an object
  with ``mobility(positions, tangents, out=None)`` (:class:`flagellum.hydro.Hydrodynamics`);
  optionally ``apply(...)``, ``symmetric`` and ``local`` (block-diagonal, one 6 × 6 block
  per segment: the solver then uses the cheaper local Jacobian).
* :data:`DRIVING_LAWS` (``[driving] law``): ``factory(cfg) -> Driving | None``, an object
  with ``moments(time)`` (joint moments, shape (N − 1, 3), along each joint's d1, d2, d3)
  and optionally ``period`` (time, or None); None for a law the rod model carries out
  itself (the Cosserat rod's sliding control).
* :data:`ROD_MODELS` (``[filament] model``): ``factory(cfg, hydrodynamics, driving,
  forces) -> stepper`` (:class:`flagellum.problem.StepperProtocol`).
* :data:`flagellum.analysis.measures.MEASURES`: ``measure(report) -> value``, a number
  the beat analysis reports under ``measures`` (``flagellum analyze``).

Parts from outside the package reach every process (the command line, sweep workers)
as plug-ins: modules that register their parts when imported, named by the entry-point
group ``flagellum.plugins`` of an installed distribution (``[project.entry-points.
"flagellum.plugins"] my_parts = "my_package.parts"`` in its ``pyproject.toml``) or by the
environment variable ``FLAGELLUM_PLUGINS`` (module names separated by commas). They are
imported once, the first time a registry is asked for a name it does not hold or for
the list of its names (so that a run of built-in parts neither scans the installed
distributions, about 3 ms, nor imports a plug-in it does not use).
"""

from __future__ import annotations

import importlib
import os
import threading
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["DRIVING_LAWS", "HYDRODYNAMICS", "PLUGINS_VARIABLE", "ROD_MODELS", "Registry",
           "RegistryError", "load_plugins"]

#: the environment variable naming plug-in modules (comma-separated)
PLUGINS_VARIABLE = "FLAGELLUM_PLUGINS"
#: the entry-point group of plug-in modules
PLUGINS_GROUP = "flagellum.plugins"
_plugins = {"done": False, "loading": False, "error": None}
#: held while the plug-ins are imported: another thread waits for them, the importing
#: thread (a plug-in that asks a registry for a name) goes on
_plugins_lock = threading.RLock()


def load_plugins() -> tuple[str, ...]:
    """Import the plug-in modules (entry points ``flagellum.plugins`` and
    ``$FLAGELLUM_PLUGINS``), once per process.

    A plug-in named twice is imported (and its function called) once. Other threads
    asking for a name meanwhile wait until every plug-in is in; a plug-in that asks a
    registry for a name while it is imported gets the names registered so far.

    Returns
    -------
    tuple of str
        The modules imported by this call (empty after the first).

    Raises
    ------
    flagellum.config.ConfigError
        Naming the plug-in that failed (could not be imported, or raised), and where it
        was named; raised again by every later call, so that no lookup goes on without it.
    """
    with _plugins_lock:
        if _plugins["loading"]:
            return ()
        if _plugins["done"]:
            if _plugins["error"] is not None:
                raise _plugins["error"]
            return ()
        _plugins["loading"] = True
        try:
            return _import_plugins()
        except Exception as exc:
            _plugins["error"] = exc
            raise
        finally:
            _plugins["loading"] = False
            _plugins["done"] = True


def _import_plugins() -> tuple[str, ...]:
    from importlib.metadata import entry_points

    from flagellum.config.errors import ConfigError

    named = [(ep.value, f"entry point {ep.name!r} of group {PLUGINS_GROUP!r}")
             for ep in entry_points(group=PLUGINS_GROUP)]
    named += [(m.strip(), f"${PLUGINS_VARIABLE}")
              for m in os.environ.get(PLUGINS_VARIABLE, "").split(",") if m.strip()]
    loaded: list[str] = []
    seen: set[str] = set()
    for value, where in named:
        if value in seen:
            continue
        seen.add(value)
        module, _, attribute = value.partition(":")
        try:
            imported = importlib.import_module(module)
            if attribute:  # "module:function": a function that registers the parts
                getattr(imported, attribute)()
        except Exception as exc:
            raise ConfigError(f"the flagellum plug-in {value!r} ({where}) failed: "
                              f"{type(exc).__name__}: {exc}", where) from exc
        loaded.append(module)
    return tuple(loaded)


class RegistryError(KeyError):
    """A name that no part is registered under, or one registered twice."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class Registry:
    """Named factories of one kind of part.

    Parameters
    ----------
    what : str
        What the parts are, for messages (``"hydrodynamic model"``).
    key : str
        The configuration key that names them (``"[fluid] model"``).
    """

    def __init__(self, what: str, key: str) -> None:
        self.what = what
        self.key = key
        self._entries: dict[str, Callable[..., Any] | str] = {}

    def register(self, name: str, factory: Callable[..., Any] | str | None = None, *,
                 replace: bool = False) -> Any:
        """Register ``factory`` under ``name``; without ``factory``, a decorator.

        Parameters
        ----------
        name : str
            The word a configuration uses (non-empty, no surrounding spaces).
        factory : callable or str, optional
            The factory, or ``"module:attribute"`` imported when first used.
        replace : bool, default False
            Replace an existing entry instead of refusing it.

        Returns
        -------
        callable
            ``factory`` (or the decorator, which returns the function it decorates).

        Raises
        ------
        RegistryError
            If ``name`` is taken and ``replace`` is False.
        ValueError
            If ``name`` is not a non-empty string without surrounding spaces.
        """
        if not isinstance(name, str) or not name or name != name.strip():
            raise ValueError(f"a {self.what} needs a non-empty name without surrounding "
                             f"spaces; got {name!r}")
        if factory is None:
            def decorate(function: Callable[..., Any]) -> Callable[..., Any]:
                self.register(name, function, replace=replace)
                return function
            return decorate
        if name in self._entries and not replace:
            raise RegistryError(f"a {self.what} named {name!r} is registered already "
                                "(pass replace=True to replace it)")
        if not (callable(factory) or (isinstance(factory, str) and ":" in factory)):
            raise ValueError(f"the factory of {self.what} {name!r} must be callable or "
                             f"'module:attribute'; got {factory!r}")
        self._entries[name] = factory
        return factory

    def unregister(self, name: str) -> None:
        """Remove the entry ``name`` (a test's or a plug-in's own)."""
        self._check(name)
        del self._entries[name]

    def names(self) -> tuple[str, ...]:
        """The registered names, in the order they were registered."""
        load_plugins()
        return tuple(self._entries)

    def __contains__(self, name: object) -> bool:
        if name in self._entries:  # a registered name needs no scan for plug-ins
            return True
        load_plugins()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def factory(self, name: str) -> Callable[..., Any]:
        """The factory registered under ``name`` (imported on first use).

        Raises
        ------
        RegistryError
            Naming the allowed values, if nothing is registered under ``name``.
        """
        self._check(name)
        entry = self._entries[name]
        if isinstance(entry, str):
            module, _, attribute = entry.partition(":")
            entry = getattr(importlib.import_module(module), attribute)
            self._entries[name] = entry
        return entry

    def build(self, name: str, *args: Any, **kwargs: Any) -> Any:
        """``factory(name)(*args, **kwargs)``."""
        return self.factory(name)(*args, **kwargs)

    def _check(self, name: str) -> None:
        if name not in self:
            allowed = ", ".join(f'"{n}"' for n in self._entries)
            raise RegistryError(f"{self.key} = {name!r}: no {self.what} of that name; "
                                f"registered: {allowed}")

    def __repr__(self) -> str:
        return f"Registry({self.what!r}, {self.key!r}, names={list(self._entries)!r})"


#: ``[fluid] model``: the mobility of the segments (and of any other body)
HYDRODYNAMICS = Registry("hydrodynamic model", "[fluid] model")
HYDRODYNAMICS.register("rpy", "flagellum.hydro.models:rpy_from_config")
HYDRODYNAMICS.register("rft", "flagellum.hydro.models:rft_from_config")

#: ``[driving] law``: the active moments
DRIVING_LAWS = Registry("driving law", "[driving] law")
DRIVING_LAWS.register("travelling_wave", "flagellum.driving:travelling_wave_from_config")
DRIVING_LAWS.register("sliding_control", "flagellum.driving:sliding_control_from_config")

#: ``[filament] model``: the rod and its time stepper
ROD_MODELS = Registry("rod model", "[filament] model")
ROD_MODELS.register("kirchhoff", "flagellum.problem:kirchhoff_stepper")
ROD_MODELS.register("cosserat", "flagellum.problem:cosserat_stepper")
