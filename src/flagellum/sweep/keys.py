"""Run keys: a hash of a run's fully resolved settings.

Two points with the same resolved configuration (every default filled in, as
:meth:`~flagellum.config.SimulationConfig.to_dict` gives it) have the same key, whatever
sweep file, axis order or spelling produced them; any change of a setting (the run
length included) gives a new key, so a new run. The key names the run's files in the
catalogue (``runs/KEY.nc``, ``runs/KEY.json``).
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from flagellum.config import SimulationConfig

#: hex digits of the SHA-256 kept: 64 bits, no collision in any sweep a cluster can run
KEY_LENGTH = 16


def _digest(data: Any) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:KEY_LENGTH]


def _keyed_settings(cfg: SimulationConfig) -> dict[str, Any]:
    """``cfg.to_dict()`` without ``[time] order = 2``: the BDF2 was the only order before
    the key existed, so a BDF2 configuration keeps the key it had then (a catalogue of that
    time goes on with ``order = 2`` in its base). The Cosserat rod's driving law is keyed
    in its old spelling, ``[axoneme] driving = "prescribed" | "sliding_control"``, for the
    same reason."""
    data = cfg.to_dict()
    if data["time"].get("order") == 2:
        del data["time"]["order"]
    if "axoneme" in data and cfg.driving.law in ("travelling_wave", "sliding_control"):
        data["driving"].pop("law", None)
        data["axoneme"]["driving"] = ("sliding_control" if cfg.driving.law == "sliding_control"
                                      else "prescribed")
    return data


def run_key(cfg: SimulationConfig) -> str:
    """The key of a run: SHA-256 (first 16 hex digits) of its resolved settings
    (:meth:`SimulationConfig.to_dict`, without ``[time] order`` when it is 2).

    Parameters
    ----------
    cfg : SimulationConfig
        The run's configuration.

    Returns
    -------
    str
        16 lower-case hex digits.
    """
    return _digest(_keyed_settings(cfg))


def stability_key(cfg: SimulationConfig, settings: dict[str, Any]) -> str:
    """The key of a linear stability point: its resolved settings and ``[stability]``'s.

    Parameters
    ----------
    cfg : SimulationConfig
        The point's configuration.
    settings : dict
        ``beats``, ``steps``, ``seed`` (:func:`flagellum.stability.stability_point`).

    Returns
    -------
    str
        16 hex digits, never equal to the :func:`run_key` of a simulation.
    """
    return _digest({"stability": settings, "config": _keyed_settings(cfg)})


def raw_key(raw: dict[str, Any]) -> str:
    """The key of settings that do not make a valid configuration (a failed point).

    Parameters
    ----------
    raw : dict
        ``{section: {key: value}}`` as written.

    Returns
    -------
    str
        ``"invalid-"`` and 16 hex digits, never equal to a :func:`run_key`.
    """
    return "invalid-" + _digest(raw)
