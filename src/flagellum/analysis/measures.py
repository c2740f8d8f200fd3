"""Analysis measures as registered parts: numbers of a beat that the report carries.

A measure is a function of a finished :class:`~flagellum.analysis.report.BeatReport`
that returns a number (or a list or dict of numbers, or None where it does not apply).
Every registered measure is evaluated by :meth:`BeatReport.to_dict` and reported under
``measures`` (``flagellum analyze --json``; a ``measure_<name>`` column in ``--table``
for the scalar ones); with none registered the report has no ``measures`` key::

    from flagellum.analysis.measures import MEASURES

    @MEASURES.register("tip_amplitude")
    def tip_amplitude(report):
        '''Peak-to-peak transverse excursion of the tip in the swimmer's frame (L).'''
        ...

The package registers none of its own: the report's built-in numbers are its named
keys. Measures from outside the package reach the command line as plug-ins
(:func:`flagellum.registry.load_plugins`; ``docs/extending.md``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from flagellum.registry import Registry

if TYPE_CHECKING:
    from flagellum.analysis.report import BeatReport

__all__ = ["MEASURES", "MeasureError", "measure_values"]

#: named measures of a beat report: ``measure(report) -> number, list, dict or None``
MEASURES = Registry("analysis measure", "measure")


class MeasureError(RuntimeError):
    """A registered measure that failed, or returned something that is not a number."""


_NUMBER = (bool, int, float, np.bool_, np.integer, np.floating)


def _check_numbers(name: str, value: Any) -> None:
    """Refuse a measure's value that is not a number, None, or a list, tuple, array or
    dict of them (:meth:`BeatReport.to_dict` makes them JSON-able)."""
    if value is None or isinstance(value, _NUMBER):
        return
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return
    if isinstance(value, (list, tuple, dict)):
        for v in (value.values() if isinstance(value, dict) else value):
            _check_numbers(name, v)
        return
    raise MeasureError(f"analysis measure {name!r} returned a {type(value).__name__}; a "
                       "measure returns a number, a list or dict of numbers, or None.")


def measure_values(report: BeatReport) -> dict[str, Any]:
    """Every registered measure of ``report``, in the order they were registered.

    Parameters
    ----------
    report : BeatReport

    Returns
    -------
    dict
        ``name -> value``, as the measures returned them (numbers, None, or lists, arrays
        and dicts of them).

    Raises
    ------
    MeasureError
        Naming the measure that raised or returned something that is not a number.
    """
    values = {}
    for name in MEASURES.names():
        try:
            value = MEASURES.build(name, report)
        except Exception as exc:
            raise MeasureError(f"analysis measure {name!r} failed: "
                               f"{type(exc).__name__}: {exc}") from exc
        _check_numbers(name, value)
        values[name] = value
    return values
