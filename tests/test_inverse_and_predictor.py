"""The Broyden start of a step: the LU factors' precision and the quadratic predictor.

Neither changes a converged step (that depends on the residual and the tolerance), so
these tests pin what each promises: factors accurate enough or refused for double, and a
guess exact on data that are quadratic in time.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from flagellum.config import config_from_dict
from flagellum.problem import build_stepper, initial_state
from flagellum.solver.jacobian import SINGLE_PRECISION_LIMIT, InverseJacobian
from flagellum.solver.residual import StepCoefficients
from flagellum.state import RodState
from flagellum.store.checkpoint import Checkpoint, read_checkpoint_group, write_checkpoint_group


def _well_conditioned(n: int = 60) -> np.ndarray:
    rng = np.random.default_rng(3)
    return np.eye(n) * 4.0 + rng.standard_normal((n, n)) * 0.3


@pytest.mark.parametrize("count", [0, 5])
def test_single_precision_factors_apply_the_inverse_to_float32_accuracy(count):
    """A well-conditioned matrix is factorised in single precision, and ``H v`` is the
    exact ``J⁻¹ v`` (plus the corrections, in double) to float32 rounding."""
    jac = _well_conditioned()
    inv = InverseJacobian.factorise(jac, 0.1)
    assert inv.precision == "single" and inv.lu.dtype == np.float32
    rng = np.random.default_rng(4)
    for _ in range(count):
        inv.add(rng.standard_normal(60), rng.standard_normal(60))
    v = rng.standard_normal(60)
    out = np.empty(60)
    inv.apply(v, out)
    exact = np.linalg.solve(jac, v) + inv.a[:count].T @ (inv.b[:count] @ v)
    assert np.max(np.abs(out - exact)) < 1e-5 * np.max(np.abs(exact))
    assert np.max(np.abs(out - exact)) > 0.0  # it is the float32 solve, not dgetrs


def test_an_ill_conditioned_matrix_is_factorised_in_double():
    """The Hilbert matrix (condition 1e13 at n = 10): single-precision factors would solve
    it to no digit, so the probe refuses them and the double factors solve it as LAPACK's
    ``dgesv`` does."""
    jac = scipy.linalg.hilbert(10)
    lu, piv, _ = scipy.linalg.lapack.sgetrf(jac.astype(np.float32))
    probe_error = np.abs(scipy.linalg.lapack.sgetrs(lu, piv, jac.sum(axis=1))[0] - 1).max()
    assert probe_error > SINGLE_PRECISION_LIMIT  # what the guard is for
    inv = InverseJacobian.factorise(jac, 0.1)
    assert inv.precision == "double" and inv.lu.dtype == np.float64
    v = np.arange(1.0, 11.0)
    out = np.empty(10)
    inv.apply(v, out)
    np.testing.assert_array_equal(out, scipy.linalg.lapack.dgesv(jac, v)[2])


def test_a_singular_matrix_is_refused():
    jac = np.ones((6, 6))
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        InverseJacobian.factorise(jac, 0.1)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_the_factors_keep_their_precision_through_arrays(dtype):
    """A checkpoint's factors come back in the precision they were computed in (old
    checkpoints hold float64 factors: they resume with double-precision solves)."""
    jac = _well_conditioned(12)
    lu, piv, _ = scipy.linalg.lapack.get_lapack_funcs("getrf", dtype=dtype)(jac.astype(dtype))
    inv = InverseJacobian(lu, piv, 0.2)
    inv.add(np.ones(12), np.arange(12.0))
    back = InverseJacobian.from_arrays(inv.arrays(), 0.2)
    assert back.lu.dtype == dtype and back.count == 1
    v = np.linspace(-1.0, 1.0, 12)
    a, b = np.empty(12), np.empty(12)
    inv.apply(v, a)
    back.apply(v, b)
    np.testing.assert_array_equal(a, b)


def _state(n: int, step: float, u: list, lam: list, steps: tuple) -> RodState:
    """A state with increments ``u[k]`` and forces ``lam[k]`` of the last three steps
    (newest first) and the given (last, previous, earlier) step sizes."""
    pos = np.zeros((n, 3))
    pos[:, 0] = np.arange(n) / n
    quats = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    return RodState(time=1.0, step=3, positions=pos, quaternions=quats,
                    previous_positions=pos - 0.01, earlier_positions=pos - 0.02,
                    increments=u[0], previous_increments=u[1], constraint_forces=lam[0],
                    previous_constraint_forces=lam[1], last_dt=steps[0],
                    previous_dt=steps[1], earlier_increments=u[2],
                    earlier_constraint_forces=lam[2], earlier_dt=steps[2])


def _stepper(n: int):
    cfg = config_from_dict({"filament": {"segments": n},
                            "driving": {"S": [0, 0, 4.0], "A": [0, 0, 5.0],
                                        "k": [0, 0, 6.283185307179586]},
                            "time": {"steps_per_beat": 40, "beat_cycles": 1}})
    return build_stepper(cfg), cfg


def test_the_predictor_is_exact_on_quadratics_in_time_at_equal_steps():
    """``u_k = a + b k + c k²`` and the same for ``λ``: the guess for the next step is the
    next value exactly; with unequal steps it is the linear extrapolation."""
    n = 6
    stepper, cfg = _stepper(n)
    rng = np.random.default_rng(5)
    coef_u = rng.standard_normal((3, n, 3))
    coef_l = rng.standard_normal((3, n - 1, 3))

    def value(c, k):
        return c[0] + c[1] * k + c[2] * k * k

    h = 0.01
    u = [value(coef_u, k) for k in (3, 2, 1)]
    lam = [value(coef_l, k) for k in (3, 2, 1)]
    coefficients = StepCoefficients.bdf3(h, h, h)
    x = stepper._guess(_state(n, h, u, lam, (h, h, h)), coefficients)
    np.testing.assert_allclose(x[3:3 + 3 * n], value(coef_u, 4).ravel(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(x[3 + 3 * n:], value(coef_l, 4).ravel(), rtol=0, atol=1e-12)
    # one unequal step in the past: linear in u (2 u_n - u_{n-1}) and in λ
    x = stepper._guess(_state(n, h, u, lam, (h, h, 0.5 * h)), coefficients)
    np.testing.assert_allclose(x[3:3 + 3 * n], (2 * u[0] - u[1]).ravel(), atol=1e-12)
    np.testing.assert_allclose(x[3 + 3 * n:], (2 * lam[0] - lam[1]).ravel(), atol=1e-12)
    # no third point (a state from an older checkpoint): linear too
    old = _state(n, h, u, lam, (h, h, h))
    old.earlier_increments = None
    x = stepper._guess(old, coefficients)
    np.testing.assert_allclose(x[3:3 + 3 * n], (2 * u[0] - u[1]).ravel(), atol=1e-12)


def test_the_checkpoint_keeps_the_predictors_third_point(tmp_path):
    """The earlier increments, forces and step go through a checkpoint; a checkpoint
    written without them reads back with None (the linear predictor)."""
    import h5netcdf

    stepper, cfg = _stepper(8)
    state = initial_state(cfg)
    for _ in range(4):
        state, _ = stepper.advance(state, state.time + cfg.dt)
    assert state.earlier_increments is not None and state.earlier_dt > 0.0
    cp = Checkpoint(state=state, inverse=None, inverse_step=0.0, stale=True, frames=1,
                    control={})
    with h5netcdf.File(tmp_path / "c.nc", "w") as f:
        write_checkpoint_group(f, cp)
    with h5netcdf.File(tmp_path / "c.nc", "r") as f:
        back = read_checkpoint_group(f["checkpoint"]).state
    np.testing.assert_array_equal(back.earlier_increments, state.earlier_increments)
    np.testing.assert_array_equal(back.earlier_constraint_forces,
                                  state.earlier_constraint_forces)
    assert back.earlier_dt == state.earlier_dt
    state.earlier_increments = state.earlier_constraint_forces = None
    state.earlier_dt = 0.0
    with h5netcdf.File(tmp_path / "d.nc", "w") as f:
        write_checkpoint_group(f, Checkpoint(state=state, inverse=None, inverse_step=0.0,
                                             stale=True, frames=1, control={}))
    with h5netcdf.File(tmp_path / "d.nc", "r") as f:
        assert "earlier_increments" not in f["checkpoint"].variables
        back = read_checkpoint_group(f["checkpoint"]).state
    assert back.earlier_increments is None and back.earlier_dt == 0.0


def test_a_configured_residual_gives_the_same_jacobian_without_configuring_again():
    """``configured=True`` (the stepper's refresh, which places the segments first to get
    the mobility) changes nothing but the work; at a residual configured elsewhere it
    would linearise about the wrong shape, which is why it is opt-in."""
    from flagellum.solver.jacobian import approximate_jacobian

    stepper, cfg = _stepper(8)
    state = initial_state(cfg)
    for _ in range(3):
        state, _ = stepper.advance(state, state.time + cfg.dt)
    r = stepper.residual
    r.prepare_step(state, cfg.dt, stepper.driving.moments(state.time), stepper.order)
    x = stepper._guess(state, r.coefficients)
    mobility = stepper.hydrodynamics.mobility(state.positions, state.quaternions[:, :3])
    r.configure(x)
    once = approximate_jacobian(r, x, mobility, configured=True)
    np.testing.assert_array_equal(once, approximate_jacobian(r, x, mobility))
    r.configure(np.zeros_like(x))
    assert np.abs(approximate_jacobian(r, x, mobility, configured=True) - once).max() > 0.0


def test_a_large_jacobian_is_factorised_in_double_without_trying_single(monkeypatch):
    """Above ``SINGLE_PRECISION_MAX_SIZE`` rows single precision is not even tried (at
    N = 200 its probe fails most of the time, and each failed try is wasted work)."""
    import flagellum.solver.jacobian as jacobian_module

    tried = []
    real = jacobian_module.lapack.sgetrf

    class Spy:
        def __getattr__(self, name):
            return getattr(scipy.linalg.lapack, name)

        @staticmethod
        def sgetrf(*args, **kwargs):
            tried.append(args[0].shape[0])
            return real(*args, **kwargs)

    monkeypatch.setattr(jacobian_module, "lapack", Spy())
    small = InverseJacobian.factorise(_well_conditioned(60), 0.1)
    size = jacobian_module.SINGLE_PRECISION_MAX_SIZE + 6
    large = InverseJacobian.factorise(_well_conditioned(size), 0.1)
    assert small.precision == "single" and large.precision == "double"
    assert tried == [60]
