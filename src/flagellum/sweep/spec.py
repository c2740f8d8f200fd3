"""Sweep files: a base configuration and axes, expanded into the runs of a sweep.

A sweep file (TOML)::

    base = "base.toml"            # a `flagellum simulate` configuration, relative to this file
    catalogue = "phase-map-k4pi"  # directory for run files and the table, relative to this file
    skip_cycles = 50              # transient discarded by each run's analysis
    keep = "analysed"             # what is kept of each run: "analysed", "full" or "record"
    [axes]                        # dotted keys of the simulate configuration; their product
    "driving.S" = [2, 3, 4]       # a scalar for S, A, k means that value on d3, zero on d1, d2
    "driving.A" = { start = 5, stop = 30, step = 2.5 }

    [[points]]                    # optional: explicit points (dotted key = value), each
    "driving.S" = 2.5             # run with every combination of [axes]
    "driving.A" = 25

    [stability]                   # optional: a linear stability map instead of simulations
    beats = 5                     # also steps, seed: the arguments of stability_point

    [[highlight]]                 # optional: points that phasemap marks and joins, in order
    label = "sea urchin 1, 1500, 4000 cP"
    points = [[2.5, 25], [15.6, 25], [19.9, 25]]   # (x, y) of the map, S and A by default
    where = { "driving.k" = 12.566370614359172 }   # optional: only on the panel(s) matching

``base`` may be left out (the defaults of ``flagellum simulate``), ``catalogue``
defaults to the sweep file's name without ``.toml``, ``skip_cycles`` to 0, ``keep`` to
``"analysed"`` (:data:`KEEP_CHOICES`). An axis is a
list of values or a range ``{start, stop, step}`` (``stop`` included when it lies on the
grid) or ``{start, stop, num}`` (``num`` values, both ends included). With
``[[points]]`` the runs are every point times every combination of the axes (a path
or a scattered set of points that is no product). Every problem is
one :class:`~flagellum.config.ConfigError` naming the key and what is allowed.
"""

from __future__ import annotations

import copy
import itertools
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flagellum.config import ConfigError, SimulationConfig, config_from_dict

#: the sections of a simulate configuration and their keys
_TOP_KEYS = ("base", "catalogue", "skip_cycles", "keep", "axes", "points", "highlight",
             "description", "stability")
#: what a sweep keeps of each run once it is analysed (the sweep file's ``keep``):
#: ``"analysed"`` the frames the analysis read, in single precision, compressed
#: (:func:`flagellum.store.keep_window`; about 2 MB for 100 beats of 20 frames at N = 50,
#: against 9 MB for the whole run), ``"full"`` the whole run file as simulated (it can be
#: resumed), ``"record"`` nothing but the record (the run file is deleted). Every record
#: is made from the whole run, whatever is kept; ``flagellum sweep SWEEP --full-run KEY``
#: simulates a point's whole run again (bitwise the same).
KEEP_CHOICES = ("analysed", "full", "record")
#: the keys of a sweep file's [stability] table and their defaults (stability_point's)
STABILITY_DEFAULTS = {"beats": 5, "steps": 200, "seed": 0}
_VECTOR_KEYS = {("driving", "S"), ("driving", "A"), ("driving", "k")}


@dataclass(frozen=True)
class Highlight:
    """A path of points that a phase map marks and joins.

    Attributes
    ----------
    label : str
        Legend text.
    points : list of (float, float)
        The points, in order, in the map's (x, y) axis units.
    where : dict
        Axis values (dotted key → value) of the panels it is drawn on; empty: all.
    """

    label: str
    points: list[tuple[float, float]]
    where: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Point:
    """One run of a sweep.

    Attributes
    ----------
    values : dict
        Axis key → value of this run, as written in the sweep file (scalars stay scalars).
    config : SimulationConfig or None
        The fully resolved configuration; None when the values make an invalid one.
    error : str or None
        Why the configuration is invalid (the :class:`ConfigError` message).
    key : str
        The run key: a hash of the fully resolved settings (of the raw settings when
        they are invalid).
    """

    values: dict[str, Any]
    config: SimulationConfig | None
    error: str | None
    key: str


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file.

    Attributes
    ----------
    source : Path
        The sweep file.
    base : dict
        The base configuration as written (``{section: {key: value}}``).
    catalogue : Path
        Directory of the run files and the table.
    skip_cycles : float
        Transient discarded by each run's analysis (beat cycles).
    axes : dict
        Dotted key → list of values, in the order of the file.
    highlight : list of Highlight
        Paths to mark on the phase maps.
    description : str
        Free text.
    explicit : list of dict
        The ``[[points]]``: dotted key → value each (empty: the axes alone).
    stability : dict or None
        The ``[stability]`` settings (``beats``, ``steps``, ``seed``, defaults filled in):
        each point is then the linear stability of its planar beat
        (:func:`flagellum.stability.stability_point`), not a simulation; None: simulations.
    keep : str
        What is kept of each run once it is analysed (:data:`KEEP_CHOICES`).
    """

    source: Path
    base: dict[str, Any]
    catalogue: Path
    skip_cycles: float
    axes: dict[str, list[Any]]
    highlight: list[Highlight]
    description: str = ""
    explicit: list[dict[str, Any]] = field(default_factory=list)
    stability: dict[str, Any] | None = None
    keep: str = "analysed"

    @property
    def keys(self) -> list[str]:
        """The dotted keys that vary: those of ``[[points]]``, then the axes."""
        out: list[str] = []
        for p in self.explicit:
            out += [k for k in p if k not in out]
        return out + [k for k in self.axes if k not in out]

    def points(self) -> list[Point]:
        """The runs: the product of the axes, the last axis varying fastest."""
        from flagellum.sweep.keys import raw_key, run_key, stability_key

        names = list(self.axes)
        out = []
        for extra, combo in itertools.product(self.explicit or [{}],
                                              itertools.product(*(self.axes[n] for n in names))):
            values = {**extra, **dict(zip(names, combo, strict=True))}
            raw = copy.deepcopy(self.base)
            for name, value in values.items():
                section, key = name.split(".", 1)
                raw.setdefault(section, {})[key] = _setting(section, key, value)
            try:
                cfg = config_from_dict(raw)
            except ConfigError as exc:
                marked = raw if self.stability is None else {**raw, "[stability]": self.stability}
                out.append(Point(values, None, str(exc), raw_key(marked)))
                continue
            key = run_key(cfg) if self.stability is None else stability_key(cfg, self.stability)
            out.append(Point(values, cfg, None, key))
        return out

    def describe(self) -> dict[str, Any]:
        """JSON-able summary, kept in the catalogue as ``sweep.json``."""
        return {
            "source": str(self.source),
            "description": self.description,
            "skip_cycles": self.skip_cycles,
            "keep": self.keep,
            "axes": self.axes,
            "points": self.explicit,
            "keys": self.keys,
            "highlight": [{"label": h.label, "points": h.points, "where": h.where}
                          for h in self.highlight],
            "stability": self.stability,
        }


def _setting(section: str, key: str, value: Any) -> Any:
    """The configuration value of an axis value: a scalar S, A, k means (0, 0, value)."""
    if (section, key) in _VECTOR_KEYS and isinstance(value, int | float) \
            and not isinstance(value, bool):
        return [0.0, 0.0, float(value)]
    return value


def _grid(name: str, spec: dict[str, Any]) -> list[float]:
    where = f"[axes] {name}"
    keys = set(spec)
    if keys not in ({"start", "stop", "step"}, {"start", "stop", "num"}):
        raise ConfigError(f"{where} = {spec!r}: a range is {{start, stop, step}} or "
                          "{start, stop, num}, nothing else.", where)
    for k, v in spec.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ConfigError(f"{where}: {k} = {v!r} must be a finite number.", where)
    start, stop = float(spec["start"]), float(spec["stop"])
    if "num" in spec:
        num = spec["num"]
        if not isinstance(num, int) or num < 1:
            raise ConfigError(f"{where}: num = {num!r} must be an integer >= 1.", where)
        if num == 1:
            return [start]
        values = [start + (stop - start) * i / (num - 1) for i in range(num)]
    else:
        step = float(spec["step"])
        if step == 0 or (stop - start) * step < 0:
            raise ConfigError(f"{where}: step = {step!r} must be non-zero and go from "
                              f"start = {start!r} towards stop = {stop!r}.", where)
        n = math.floor((stop - start) / step + 1e-9)
        if n > 100_000:
            raise ConfigError(f"{where}: {n + 1} values; at most 100001 are allowed.", where)
        values = [start + i * step for i in range(n + 1)]
    # 12 significant digits: 0.1 + 2 * 0.1 is 0.3, the value a user writes
    return [float(f"{v:.12g}") for v in values]


def _dotted(name: Any, where: str) -> tuple[str, str]:
    """Check a dotted key 'section.key' of the simulate configuration."""
    from flagellum.config import _SECTION_MODELS  # the sections and their keys

    section, _, key = str(name).partition(".")
    if section not in _SECTION_MODELS or not key:
        raise ConfigError(f"{where}: an axis is a dotted key 'section.key' of the simulate "
                          f"configuration, with section one of {', '.join(_SECTION_MODELS)}.",
                          where)
    allowed = list(_SECTION_MODELS[section].model_fields)
    if key not in allowed and (section, key) not in _OLD_SPELLINGS:
        raise ConfigError(f"{where}: [{section}] has no key {key!r}; allowed: "
                          f"{', '.join(allowed)}.", where)
    return section, key


#: keys a sweep may still name in their old spelling: the configuration moves them (with a
#: FutureWarning) and the run keys are those of the old spelling (``[axoneme] driving``,
#: now ``[driving] law``)
_OLD_SPELLINGS = {("axoneme", "driving")}


def _axis(name: Any, spec: Any) -> list[Any]:
    where = f"[axes] {name}"
    section, key = _dotted(name, where)
    if isinstance(spec, dict):
        values = _grid(name, spec)
    elif isinstance(spec, list):
        values = list(spec)
    else:
        raise ConfigError(f"{where} = {spec!r} must be a list of values or a range "
                          "{start, stop, step}.", where)
    if not values:
        raise ConfigError(f"{where} has no values.", where)
    seen = set()
    for v in values:
        r = repr(_setting(section, key, v))
        if r in seen:
            raise ConfigError(f"{where}: the value {v!r} appears twice.", where)
        seen.add(r)
    return values


def _highlights(raw: Any) -> list[Highlight]:
    where = "[[highlight]]"
    if not isinstance(raw, list):
        raise ConfigError(f"{where} must be an array of tables (label, points, where).", where)
    out = []
    for h in raw:
        if not isinstance(h, dict) or set(h) - {"label", "points", "where"} or "points" not in h:
            raise ConfigError(f"{where}: each entry has points = [[x, y], ...] and optional "
                              f"label and where = {{axis = value}}; got {h!r}.", where)
        pts = h["points"]
        if not isinstance(pts, list) or not all(
                isinstance(p, list) and len(p) == 2 and all(isinstance(c, int | float)
                                                            for c in p) for p in pts):
            raise ConfigError(f"{where}: points = {pts!r} must be a list of [x, y] numbers.",
                              where)
        out.append(Highlight(str(h.get("label", "")), [(float(x), float(y)) for x, y in pts],
                             dict(h.get("where", {}))))
    return out


def _stability(raw: Any) -> dict[str, Any]:
    """Check a ``[stability]`` table: whole numbers ``beats >= 1``, ``steps >= 1``, ``seed``."""
    where = "[stability]"
    if not isinstance(raw, dict):
        raise ConfigError(f"{where} must be a table with optional keys "
                          f"{', '.join(STABILITY_DEFAULTS)}; got {raw!r}.", where)
    unknown = sorted(set(raw) - set(STABILITY_DEFAULTS))
    if unknown:
        raise ConfigError(f"{where} has no key {unknown[0]!r}; allowed: "
                          f"{', '.join(STABILITY_DEFAULTS)}.", f"{where} {unknown[0]}")
    out = {**STABILITY_DEFAULTS, **raw}
    for name, value in out.items():
        least = 0 if name == "seed" else 1
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ConfigError(f"{where} {name} = {value!r} must be a whole number >= {least}.",
                              f"{where} {name}")
    return out


def load_sweep(path: str | os.PathLike[str]) -> Sweep:
    """Read and check a sweep file.

    Parameters
    ----------
    path : path-like
        The sweep file (TOML).

    Returns
    -------
    Sweep

    Raises
    ------
    ConfigError
        If the file cannot be read, is malformed, has an unknown key, a bad axis, or a
        base configuration that is itself invalid.
    """
    source = Path(path)
    if not source.is_file():
        raise ConfigError(f"sweep file {source} does not exist (or is not a file).")
    try:
        data = tomllib.loads(source.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"cannot read sweep file {source}: {exc}.") from None
    unknown = sorted(set(data) - set(_TOP_KEYS))
    if unknown:
        raise ConfigError(f"sweep file {source}: unknown key {unknown[0]!r}; allowed: "
                          f"{', '.join(_TOP_KEYS)}.", unknown[0])
    here = source.resolve().parent
    base: dict[str, Any] = {}
    if "base" in data:
        if not isinstance(data["base"], str):
            raise ConfigError(f"base = {data['base']!r} must be the path of a simulate "
                              "configuration (TOML), relative to the sweep file.", "base")
        base_path = here / data["base"]
        if not base_path.is_file():
            raise ConfigError(f"base = {data['base']!r}: {base_path} does not exist.", "base")
        try:
            base = tomllib.loads(base_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise ConfigError(f"base = {data['base']!r}: cannot read {base_path}: {exc}.",
                              "base") from None
        try:
            config_from_dict(base)
        except ConfigError as exc:
            raise ConfigError(f"base = {data['base']!r} ({base_path}): {exc}", "base") from None
    start = base.get("initial", {}).get("start_from")
    if isinstance(start, str) and not os.path.isabs(start):  # relative to the base file
        base["initial"]["start_from"] = str((here / data["base"]).parent / start)
    catalogue = data.get("catalogue", source.stem)
    if not isinstance(catalogue, str) or not catalogue:
        raise ConfigError(f"catalogue = {catalogue!r} must be a directory path (a string), "
                          "relative to the sweep file.", "catalogue")
    skip = data.get("skip_cycles", 0)
    if isinstance(skip, bool) or not isinstance(skip, int | float) or not skip >= 0:
        raise ConfigError(f"skip_cycles = {skip!r} must be a number >= 0 (beat cycles).",
                          "skip_cycles")
    keep = data.get("keep", "analysed")
    if keep not in KEEP_CHOICES:
        raise ConfigError(f"keep = {keep!r} is not one of {', '.join(map(repr, KEEP_CHOICES))}: "
                          "what a sweep keeps of each run (the analysed frames in single "
                          "precision, the whole run, or the record only).", "keep")
    axes_raw = data.get("axes", {})
    if not isinstance(axes_raw, dict):
        raise ConfigError("[axes] must be a table of dotted keys, e.g. \"driving.S\" = [2, 3].",
                          "axes")
    axes = {str(name): _axis(name, spec) for name, spec in axes_raw.items()}
    explicit = _explicit(data.get("points", []))
    for name, values in axes.items():  # relative start_from values: relative to the sweep file
        if name == "initial.start_from":
            axes[name] = [_relative(here, v) for v in values]
    for p in explicit:
        if "initial.start_from" in p:
            p["initial.start_from"] = _relative(here, p["initial.start_from"])
    clash = sorted({k for p in explicit for k in p} & set(axes))
    if clash:
        raise ConfigError(f"{clash[0]} is both an axis and a key of [[points]]; give it in "
                          "one place.", clash[0])
    if "stability" in data and "skip_cycles" in data:
        raise ConfigError("skip_cycles: a [stability] sweep simulates nothing, so there is no "
                          "transient to skip; leave skip_cycles out.", "skip_cycles")
    return Sweep(source=source, base=base, catalogue=here / catalogue, skip_cycles=float(skip),
                 axes=axes, highlight=_highlights(data.get("highlight", [])),
                 description=str(data.get("description", "")), explicit=explicit,
                 stability=_stability(data["stability"]) if "stability" in data else None,
                 keep=keep)


def _relative(here: Path, value: Any) -> Any:
    return str(here / value) if isinstance(value, str) and not os.path.isabs(value) else value


def _explicit(raw: Any) -> list[dict[str, Any]]:
    where = "[[points]]"
    if not isinstance(raw, list) or not all(isinstance(p, dict) and p for p in raw):
        raise ConfigError(f"{where} must be an array of tables of dotted keys, e.g. "
                          "[[points]] \"driving.S\" = 2.5.", where)
    seen = set()
    for p in raw:
        for name in p:
            _dotted(name, f"{where} {name}")
        r = repr(sorted(p.items()))
        if r in seen:
            raise ConfigError(f"{where}: the point {p!r} appears twice.", where)
        seen.add(r)
    return [dict(p) for p in raw]
