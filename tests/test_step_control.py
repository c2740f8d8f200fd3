"""Step control: convergence order, adaptive steps, exact frame times, resuming."""

from __future__ import annotations

import numpy as np
import pytest

from flagellum import SimulationConfig, run, simulate
from flagellum.config import config_from_dict
from flagellum.solver.control import AdaptiveSteps
from flagellum.solver.residual import StepCoefficients
from flagellum.state import RodState
from flagellum.store import open_run


def small(time: dict, output: dict | None = None) -> SimulationConfig:
    return SimulationConfig(
        filament={"segments": 20, "radius": 0.025, "spacing": 0.05},
        driving={"S": [0, 0, 6.0], "A": [0, 0, 10.0], "k": [0, 0, 2 * np.pi]},
        time=time,
        output=output or {"per_beat": 4},
        initial={"perturbation": 0.0},
        solver={"tolerance": 1e-10, "max_iterations": 400},
    )


def final_positions(spb: int, driving_time: str, order: int) -> np.ndarray:
    ds = simulate(small({"steps_per_beat": spb, "beat_cycles": 0.5,
                         "driving_time": driving_time, "order": order}))
    return ds.position.values[-1]


@pytest.mark.parametrize("order, driving_time, measured_order", [
    (2, "end", 2.0), (2, "start", 1.0), (3, "end", 3.0), (3, "start", 1.0)])
def test_convergence_order(order, driving_time, measured_order):
    """Driving at the step end, the BDF2 is second order in time and the BDF3 (started in
    parts of its first step) third; at the start (the reference's choice) the one-step lag
    makes either first order."""
    ref = final_positions(640, driving_time, order)
    e1 = np.abs(final_positions(40, driving_time, order) - ref).max()
    e2 = np.abs(final_positions(80, driving_time, order) - ref).max()
    measured = np.log2(e1 / e2)
    assert measured == pytest.approx(measured_order, abs=0.35), (e1, e2)


def _exact(t: float) -> np.ndarray:
    """A smooth (N = 4, 3) trajectory with nonzero third derivatives."""
    w = np.arange(1.0, 13.0).reshape(4, 3)
    return np.sin(w * t + 0.3 * w)


def _exact_rate(t: float) -> np.ndarray:
    w = np.arange(1.0, 13.0).reshape(4, 3)
    return w * np.cos(w * t + 0.3 * w)


@pytest.mark.parametrize("ratio", [0.2, 0.5, 1.0, 2.0])
@pytest.mark.parametrize("previous_ratio", [1.0, 2.0])
def test_error_estimate_is_the_true_local_error(ratio, previous_ratio):
    """Milne's estimate of the controller against the true local error of the stepper's
    variable-step BDF2 (its own coefficients, exact history, y' = f(t)): within 10 % at
    step ratios h/h' = 0.2 … 2 (the equal-step 2/11 reads 0.79 at 2, 2.5 at 0.2)."""
    t, h1 = 0.4, 2e-3
    h2 = h1 / previous_ratio
    h = ratio * h1
    coef = StepCoefficients.bdf2(h, h1)
    corrector = (coef.a1 * _exact(t) + coef.a2 * _exact(t - h1)
                 + coef.beta * h * _exact_rate(t + h))
    true_error = np.abs(corrector - _exact(t + h)).max()
    zeros = np.zeros((4, 3))
    before = RodState(time=t, step=2, positions=_exact(t), quaternions=np.zeros((4, 4)),
                      previous_positions=_exact(t - h1),
                      earlier_positions=_exact(t - h1 - h2), increments=zeros,
                      previous_increments=zeros, constraint_forces=zeros[:3],
                      previous_constraint_forces=zeros[:3], last_dt=h1, previous_dt=h2)
    after = RodState(**{**before.__dict__, "time": t + h, "positions": corrector})
    control = AdaptiveSteps(first_dt=h, frame_interval=1.0, end_time=1.0, tolerance=1.0)
    assert control.error(before, after) / true_error == pytest.approx(1.0, abs=0.1)


def test_adaptive_lands_on_frames_and_meets_tolerance():
    tol = 1e-4
    cfg = small({"adaptive": True, "error_tolerance": tol, "beat_cycles": 1,
                 "driving_time": "end", "steps_per_beat": 50}, {"per_beat": 8})
    ds = simulate(cfg)
    np.testing.assert_allclose(ds.time.values, np.arange(9) * cfg.beat_period / 8,
                               rtol=1e-13, atol=0)
    fine = simulate(small({"steps_per_beat": 640, "beat_cycles": 1, "driving_time": "end"},
                          {"per_beat": 8}))
    # the global error over a beat stays within 15 local tolerances (8.3 measured, 63
    # steps); fixed BDF2 runs without error control miss that bound: 10 steps a beat by 6.5x,
    # 40 steps by 1.2x
    bound = 15 * tol * cfg.length
    err = np.abs(ds.position.values - fine.position.values).max()
    assert err < bound, err / tol
    coarse = simulate(small({"steps_per_beat": 40, "beat_cycles": 1, "driving_time": "end",
                             "order": 2}, {"per_beat": 8}))  # the controller's own formula
    assert np.abs(coarse.position.values - fine.position.values).max() > bound
    # a tighter tolerance takes more steps and is more accurate: 4.4x here. (When the
    # first two steps, which have no estimate, were taken at T/50, they set a floor of
    # 7e-4 L: tol/10 gained only 10 %.)
    tight = simulate(config_from_dict({**cfg.to_dict(), "time": {
        **cfg.to_dict()["time"], "error_tolerance": tol / 10}}))
    assert tight.step.values[-1] > ds.step.values[-1]
    err_tight = np.abs(tight.position.values - fine.position.values).max()
    assert err_tight < err / 2, (err_tight, err)


def test_adaptive_resume_matches(tmp_path):
    base = {"adaptive": True, "error_tolerance": 1e-4, "driving_time": "end",
            "steps_per_beat": 50}
    whole = run(small({**base, "beat_cycles": 1.0}), tmp_path / "whole.nc")
    part = tmp_path / "part.nc"
    run(small({**base, "beat_cycles": 0.5}), part)
    resumed = run(small({**base, "beat_cycles": 1.0}), part, resume=True)
    assert whole.completed and resumed.completed
    a = open_run(tmp_path / "whole.nc")
    b = open_run(part)
    np.testing.assert_array_equal(a.time.values, b.time.values)
    np.testing.assert_array_equal(a.step.values, b.step.values)
    assert np.abs(a.position.values - b.position.values).max() < 1e-9


def _rotation_path(t: float) -> np.ndarray:
    """Unit quaternions (3, 4) of three segments turning about moving axes (no two of their
    increments commute)."""
    from flagellum.rotations import exp_map_many, quat_mul_many

    a = np.array([[0.9, -0.4, 0.3], [0.2, 1.1, -0.5], [-0.7, 0.3, 0.8]])
    b = np.array([[0.3, 0.8, -0.6], [-0.9, 0.1, 0.4], [0.5, -0.5, 0.2]])
    return quat_mul_many(exp_map_many(np.sin(2.0 * t) * a), exp_map_many(t * t * b))


def _lab_angular_velocity(t: float) -> np.ndarray:
    """ω (3, 3) of :func:`_rotation_path` from q̇ = ½ ω q (central difference)."""
    from flagellum.rotations import quat_mul_many

    d = 1e-5
    rate = (_rotation_path(t + d) - _rotation_path(t - d)) / (2 * d)
    q = _rotation_path(t)
    conjugate = q * np.array([1.0, -1.0, -1.0, -1.0])
    return 2.0 * quat_mul_many(rate, conjugate)[:, 1:]


@pytest.mark.parametrize("ratios", [(1.0, 1.0), (0.7, 1.0), (1.0, 0.5), (1.4, 0.8)])
def test_bdf3_history_is_fourth_order_locally(ratios):
    """The BDF3 residual of the exact motion (positions along smooth curves, orientations
    along :func:`_rotation_path`) is O(h⁴): halving every step divides it by about 16, where
    a formula of one order less (the BDF2's O(h³)) divides it by 8."""
    from flagellum.hydro import make_hydrodynamics
    from flagellum.rod.kirchhoff import RodParameters
    from flagellum.rotations import dexp_inv, log_map, quat_mul_many
    from flagellum.solver.residual import StepResidual

    rod = RodParameters(3, 0.01, 0.05, 1.0, 1.0, 0.0)
    hydro = make_hydrodynamics("rft", radius=0.01, viscosity=1.0, spacing=0.05, length=0.15,
                               wall=False)
    residual = StepResidual(rod, hydro, [])
    errors = []
    for h in (0.02, 0.01):
        steps = (h * ratios[1], h * ratios[0], h)  # h'', h', h
        times = [0.3, 0.3 + steps[0], 0.3 + steps[0] + steps[1]]
        t_new = times[2] + h
        q = [_rotation_path(t) for t in times]
        r = [_exact(t)[:3] for t in times]

        def increment(later, earlier):
            conjugate = earlier * np.array([1.0, -1.0, -1.0, -1.0])
            out = np.empty((later.shape[0], 3))
            for i, row in enumerate(quat_mul_many(later, conjugate)):
                log_map(row, out[i])
            return out

        state = RodState(
            time=times[2], step=2, positions=r[2], quaternions=q[2],
            previous_positions=r[1], earlier_positions=r[0],
            increments=increment(q[2], q[1]), previous_increments=increment(q[1], q[0]),
            constraint_forces=np.zeros((2, 3)), previous_constraint_forces=np.zeros((2, 3)),
            last_dt=steps[1], previous_dt=steps[0])
        c = residual.prepare_step(state, h, np.zeros((2, 3)), order=3)
        assert c.a3 != 0.0
        r_new = _exact(t_new)[:3]
        position = (r_new - c.a1 * residual.old_positions - c.a2 * residual.older_positions
                    - c.beta * h * _exact_rate(t_new)[:3])
        u = increment(_rotation_path(t_new), q[2])
        omega = _lab_angular_velocity(t_new)
        orientation = np.empty((3, 3))
        for i in range(3):
            g = np.empty(3)
            dexp_inv(u[i], omega[i], g)
            orientation[i] = u[i] - c.c * residual.old_increments[i] - c.beta * h * g
        errors.append((np.abs(position).max(), np.abs(orientation).max()))
    ratio = np.array(errors[0]) / np.array(errors[1])
    assert np.all(ratio > 12.0) and np.all(ratio < 20.0), (errors, ratio)
