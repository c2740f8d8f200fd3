"""The checkpoint of a run: what ``--resume`` needs to continue exactly, as a NetCDF group.

The Kirchhoff rod's state (:class:`~flagellum.state.RodState`) is written in the layout
of every earlier version (its arrays over dimensions ``n``, ``joint``, ``three``,
``four``), with the predictor's third point where the state has it
(``earlier_increments``, ``earlier_constraint_forces`` and the attribute
``earlier_step``, the state's ``earlier_dt``; a checkpoint without them resumes with the
linear predictor for its first steps). Another rod model's state is any dataclass with
the scalar fields ``time``, ``step``, ``last_dt``, ``previous_dt`` (stored as the
attributes ``last_step`` and ``previous_step``, their names before), the rest arrays
whose first axis is the segments (N) or the joints (N − 1), and a class attribute
``CHECKPOINT_MODEL`` naming it: its checkpoint carries the attribute ``state_model``
(the name) and every array field, and is read back only as that class
(``read_checkpoint_group(g, state_class)``). A group without ``state_model`` is a
Kirchhoff rod's, as before.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from flagellum.state import RodState
from flagellum.store.errors import RunFileError

#: the scalar fields of every state: stored name -> (field, type); the stored names are
#: those of every earlier version, so that earlier runs resume
_SCALARS = {"time": ("time", float), "step": ("step", int), "last_step": ("last_dt", float),
            "previous_step": ("previous_dt", float)}
#: the attribute naming a rod model's state (absent for the Kirchhoff rod)
STATE_MODEL_ATTR = "state_model"
#: names of the component axes of a model state's arrays
_COMPONENT_DIMS = {2: "two", 3: "three", 4: "four"}


@dataclass
class Checkpoint:
    """What a resumed run needs: the state, the solver's Jacobian state and the frame count.

    Attributes
    ----------
    state : RodState or a rod model's state
        Everything the next step's equations depend on (another model's state: a
        dataclass with ``CHECKPOINT_MODEL``, e.g.
        :class:`flagellum.cosserat.CosseratState`).
    inverse : dict of ndarray, or None
        The approximate inverse Jacobian carried into the next step
        (:meth:`flagellum.solver.jacobian.InverseJacobian.arrays`).
    inverse_step : float
        The effective step ``β h`` it was computed for.
    stale : bool
        Whether the next step recomputes it.
    frames : int
        Frames in the file, the initial one included.
    control : dict
        The step controller's state (:mod:`flagellum.solver.control`).
    unconverged_since_frame : int
        Steps accepted without meeting the tolerance since the last saved frame (counted
        into the next frame's ``unconverged``).
    predictor : dict of ndarray, or None
        The periodic predictor's history
        (:meth:`flagellum.solver.predictor.PeriodicPredictor.arrays`); None where the
        stepper keeps none (a checkpoint without it resumes with an empty history,
        filled again within a beat).
    halving : dict, or None
        The stepper's remembered halving depth
        (:meth:`flagellum.solver.stepper.HalvingSteps.halving_state`): ``depth`` and
        ``calm``; None where the stepper remembers none (a checkpoint without it resumes
        at depth 0, as it was written before the depth was remembered).
    """

    state: Any
    inverse: dict | None
    inverse_step: float
    stale: bool
    frames: int
    control: dict
    unconverged_since_frame: int = 0
    predictor: dict | None = None
    halving: dict | None = None


def write_checkpoint_group(f, cp: Checkpoint) -> None:
    """Write ``cp`` as group ``checkpoint`` of the open h5netcdf file ``f``."""
    g = f.create_group("checkpoint")
    s = cp.state
    g.attrs["time"] = float(s.time)
    g.attrs["step"] = int(s.step)
    g.attrs["last_step"] = float(s.last_dt)
    g.attrs["previous_step"] = float(s.previous_dt)
    if isinstance(s, RodState):
        g.attrs["earlier_step"] = float(s.earlier_dt)
    g.attrs["frames"] = int(cp.frames)
    g.attrs["jacobian_stale"] = int(cp.stale)
    g.attrs["unconverged_since_frame"] = int(cp.unconverged_since_frame)
    if cp.halving is not None:
        g.attrs["halving_depth"] = int(cp.halving["depth"])
        g.attrs["halving_calm"] = int(cp.halving["calm"])
    n = s.positions.shape[0]
    if isinstance(s, RodState):  # the layout of every earlier version
        g.dimensions = {"n": n, "joint": n - 1, "three": 3, "four": 4, "unknown": 6 * n}
        for name in RodState.ARRAYS + RodState.OPTIONAL_ARRAYS:
            arr = getattr(s, name)
            if arr is None:
                continue
            dims = ("joint", "three") if arr.shape[0] == n - 1 else (
                ("n", "four") if arr.shape[1] == 4 else ("n", "three"))
            g.create_variable(name, dims, data=arr)
    else:
        _write_model_state(g, s, n)
    g.attrs["inverse_step"] = float(cp.inverse_step)
    for key, value in cp.control.items():
        g.attrs[f"control_{key}"] = value
    g.attrs["has_inverse"] = int(cp.inverse is not None)
    if cp.inverse is not None:
        h = g.create_group("inverse_jacobian")
        corrections = cp.inverse["corrections_a"].shape[0]
        size = cp.inverse["lu"].shape[0]  # 6N for the Kirchhoff rod, 9N - 3 the Cosserat
        h.dimensions = {"row": size, "col": size, "correction": corrections}
        h.create_variable("lu", ("row", "col"), data=cp.inverse["lu"])
        h.create_variable("pivots", ("row",), data=cp.inverse["pivots"])
        h.create_variable("corrections_a", ("correction", "col"), data=cp.inverse["corrections_a"])
        h.create_variable("corrections_b", ("correction", "col"), data=cp.inverse["corrections_b"])
    if cp.predictor is not None:
        _write_predictor(g.create_group("predictor"), cp.predictor)


def _write_predictor(h, arrays: dict) -> None:
    """The predictor's history as group ``predictor``: ``history`` (entry, element; oldest
    first, each in the frame of its step's start), ``newest`` (element; lab frame),
    ``errors`` (guess, block; the periodic guess's, then the polynomial's) and the
    attributes ``step`` and ``capacity``."""
    history, errors = arrays["history"], arrays["errors"]
    h.dimensions = {"entry": history.shape[0], "element": history.shape[1],
                    "guess": errors.shape[0], "block": errors.shape[1]}
    h.create_variable("history", ("entry", "element"), data=history)
    h.create_variable("newest", ("element",), data=arrays["newest"])
    h.create_variable("errors", ("guess", "block"), data=errors)
    h.attrs["step"] = float(arrays["step"])
    h.attrs["capacity"] = int(arrays["capacity"])


def _read_predictor(g) -> dict | None:
    """What :func:`_write_predictor` wrote (None where the group is absent)."""
    if "predictor" not in g.groups:
        return None
    h = g.groups["predictor"]
    return {"history": np.array(h["history"][:]), "newest": np.array(h["newest"][:]),
            "errors": np.array(h["errors"][:]),
            "step": np.array(float(h.attrs["step"])),
            "capacity": np.array(int(h.attrs["capacity"]))}


def _array_fields(state_class: type) -> list[str]:
    """The array fields of a model's state dataclass (all but the scalars)."""
    scalar_fields = {field for field, _ in _SCALARS.values()}
    return [f.name for f in fields(state_class) if f.name not in scalar_fields]


def _write_model_state(g, state: Any, n: int) -> None:
    """Write a rod model's state (not a :class:`RodState`): ``state_model`` and every
    array field, over ``n``/``joint`` (first axis) and ``two``/``three``/``four``."""
    model = getattr(type(state), "CHECKPOINT_MODEL", None)
    if not model:
        raise TypeError(f"{type(state).__name__} has no CHECKPOINT_MODEL: it cannot be "
                        "checkpointed")
    g.attrs[STATE_MODEL_ATTR] = str(model)
    names = _array_fields(type(state))
    arrays = {name: np.asarray(getattr(state, name)) for name in names}
    g.dimensions = {"n": n, "joint": n - 1, **{d: k for k, d in _COMPONENT_DIMS.items()
                                               if any(a.shape[1:] == (k,)
                                                      for a in arrays.values())}}
    for name, arr in arrays.items():
        first = {n: "n", n - 1: "joint"}.get(arr.shape[0]) if arr.ndim else None
        if first is None or arr.ndim > 2 or (arr.ndim == 2 and arr.shape[1] not in
                                             _COMPONENT_DIMS):
            raise ValueError(f"{type(state).__name__}.{name} of shape {arr.shape} is not "
                             "(N,), (N - 1,) or (N or N - 1, 2 to 4)")
        dims = (first,) if arr.ndim == 1 else (first, _COMPONENT_DIMS[arr.shape[1]])
        g.create_variable(name, dims, data=arr)


def _read_state(g, state_class: type | None) -> Any:
    """The state of the group ``g``: a :class:`RodState`, or ``state_class``'s."""
    scalars = {field: kind(g.attrs[stored]) for stored, (field, kind) in _SCALARS.items()}
    model = g.attrs.get(STATE_MODEL_ATTR)
    model = None if model is None else str(model)
    wanted = None if state_class in (None, RodState) else \
        str(getattr(state_class, "CHECKPOINT_MODEL", ""))
    if model != wanted:
        def name(m: str | None) -> str:
            return "the Kirchhoff rod" if m is None else f"the {m!r} rod model"

        raise RunFileError(f"the checkpoint holds the state of {name(model)}, not of "
                           f"{name(wanted)}")
    if model is None:
        arrays = {name: np.array(g[name][:]) for name in RodState.ARRAYS}
        # the predictor's third point, absent from checkpoints written before it existed
        arrays.update({name: np.array(g[name][:]) for name in RodState.OPTIONAL_ARRAYS
                       if name in g.variables})
        earlier = float(g.attrs["earlier_step"]) if "earlier_step" in g.attrs else 0.0
        return RodState(**scalars, **arrays, earlier_dt=earlier)
    return state_class(**scalars, **{name: np.array(g[name][:])
                                     for name in _array_fields(state_class)})


def read_checkpoint_group(g, state_class: type | None = None) -> Checkpoint:
    """The checkpoint stored in the h5netcdf group ``g``.

    Parameters
    ----------
    g : h5netcdf.Group
        Group ``checkpoint``.
    state_class : type, optional
        The state dataclass of the run's rod model (with ``CHECKPOINT_MODEL``); None or
        :class:`RodState` for the Kirchhoff rod.

    Raises
    ------
    RunFileError
        If the group holds another model's state than ``state_class``.
    """
    state = _read_state(g, state_class)
    inverse = None
    if int(g.attrs["has_inverse"]):
        h = g.groups["inverse_jacobian"]
        inverse = {k: np.array(h[k][:]) for k in ("lu", "pivots", "corrections_a", "corrections_b")}
    control = {k[len("control_"):]: g.attrs[k] for k in g.attrs if k.startswith("control_")}
    return Checkpoint(state=state, inverse=inverse, inverse_step=float(g.attrs["inverse_step"]),
                      stale=bool(int(g.attrs["jacobian_stale"])), frames=int(g.attrs["frames"]),
                      control=control,
                      unconverged_since_frame=int(g.attrs["unconverged_since_frame"])
                      if "unconverged_since_frame" in g.attrs else 0,
                      predictor=_read_predictor(g),
                      halving={"depth": int(g.attrs["halving_depth"]),
                               "calm": int(g.attrs["halving_calm"])}
                      if "halving_depth" in g.attrs else None)
