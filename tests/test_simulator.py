"""Known answers and invariants of the simulator."""

from __future__ import annotations

import numpy as np
import pytest

from flagellum import SimulationConfig, simulate
from flagellum.problem import build_stepper, initial_state
from flagellum.rod import joint_strains
from flagellum.solver.control import FixedSteps


def small(**sections) -> SimulationConfig:
    base = {"filament": {"segments": 20, "radius": 0.025, "spacing": 0.05}}
    for key, value in sections.items():
        base[key] = {**base.get(key, {}), **value}
    return SimulationConfig(**base)


@pytest.mark.parametrize("model", ["rft", "rpy"])
def test_constant_moment_relaxes_to_circular_arc(model):
    """Thesis's first check: M^a = A K_B/L d3 gives Ω3 = -A/L at every joint."""
    A = 2.0
    cfg = small(
        fluid={"model": model},
        driving={"S": [0, 0, 0], "A": [0, 0, A], "k": [0, 0, 0]},
        time={"dt": 0.02, "steps": 150},
        initial={"perturbation": 0.0},
        solver={"tolerance": 1e-9},
        output={"every": 150},
    )
    ds = simulate(cfg)
    strains = joint_strains(ds.quaternion.values[-1], cfg.filament.spacing)
    np.testing.assert_allclose(strains[:, 2], -A / cfg.length, rtol=0.01)
    assert np.abs(strains[:, :2]).max() < 1e-6
    # the centreline is an arc of radius L/A: equal distance of all centres to one point
    pos = ds.position.values[-1][:, :2]
    chord = pos[[0, len(pos) // 2, -1]]
    # circumcentre of three points
    (ax, ay), (bx, by), (cx, cy) = chord
    d = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    ux = ((ax**2 + ay**2) * (by - cy) + (bx**2 + by**2) * (cy - ay) + (cx**2 + cy**2) * (ay - by))
    uy = ((ax**2 + ay**2) * (cx - bx) + (bx**2 + by**2) * (ax - cx) + (cx**2 + cy**2) * (bx - ax))
    centre = np.array([ux / d, uy / d])
    radii = np.linalg.norm(pos - centre, axis=1)
    np.testing.assert_allclose(radii, cfg.length / A, rtol=0.02)


def test_straight_rod_without_driving_stays_put():
    cfg = small(driving={"A": [0, 0, 0], "S": [0, 0, 0], "k": [0, 0, 0]},
                time={"dt": 1e-3, "steps": 10}, initial={"perturbation": 0.0})
    ds = simulate(cfg)
    np.testing.assert_allclose(ds.position.values, ds.position.values[:1].repeat(11, 0),
                               atol=1e-12)
    np.testing.assert_allclose(ds.quaternion.values[:, :, 0], 1.0, atol=1e-12)


@pytest.mark.parametrize("wall", [None, 0.3])
def test_free_swimmer_is_force_and_torque_free(wall):
    """Σ F = 0 and Σ (T + r × F) = 0 on the converged state, to solver tolerance."""
    fluid = {"wall_height": wall} if wall else {}
    cfg = small(fluid=fluid, time={"dt": 2e-4, "steps": 3}, solver={"tolerance": 1e-10})
    stepper = build_stepper(cfg)
    state = initial_state(cfg)
    for k in range(1, 4):
        state, _ = stepper.advance(state, k * 2e-4)
    r = stepper.residual
    n = cfg.filament.segments
    x = np.concatenate([state.positions[0], state.increments.ravel(),
                        state.constraint_forces.ravel()])
    r.configure(x)
    ft = r.force_torque
    scale = np.abs(ft).max()
    assert np.abs(ft[:, :3].sum(0)).max() < 1e-9 * scale
    total_torque = ft[:, 3:].sum(0) + np.cross(r.positions, ft[:, :3]).sum(0)
    assert np.abs(total_torque).max() < 1e-9 * scale * cfg.length
    assert r.positions.shape == (n, 3)


def test_solution_does_not_depend_on_jacobian_approximation():
    cfgs = [small(time={"dt": 5e-5, "steps": 6}, solver={"tolerance": 1e-11, "jacobian": j,
                                                            "max_iterations": 400})
            for j in ("full", "local")]
    a, b = (simulate(c) for c in cfgs)
    assert np.abs(a.position.values - b.position.values).max() < 1e-9
    assert np.abs(a.quaternion.values - b.quaternion.values).max() < 1e-8
    # and they did take different routes
    assert not np.array_equal(a.iterations.values, b.iterations.values)


def test_perturbation_breaks_planarity_reproducibly():
    flat = simulate(small(time={"dt": 1e-4, "steps": 5}, initial={"perturbation": 0.0}))
    assert np.all(flat.position.values[..., 2] == 0.0)
    assert np.all(flat.quaternion.values[..., 1:3] == 0.0)
    p = 1e-6
    tilted = simulate(small(time={"dt": 1e-4, "steps": 5}, initial={"perturbation": p}))
    again = simulate(small(time={"dt": 1e-4, "steps": 5}, initial={"perturbation": p}))
    other = simulate(small(time={"dt": 1e-4, "steps": 5},
                           initial={"perturbation": p, "seed": 1}))
    z = np.abs(tilted.position.values[..., 2]).max()
    assert 0 < z < 20 * 0.05 * p * 2
    np.testing.assert_array_equal(tilted.position.values, again.position.values)
    assert not np.array_equal(tilted.position.values, other.position.values)
    # the initial tilts are within ±p about d1 and d2
    q0 = tilted.quaternion.values[0]
    assert np.abs(2 * q0[:, 1:3]).max() <= p * (1 + 1e-9)
    assert np.abs(q0[:, 3]).max() < p * p


@pytest.mark.parametrize("direction, flat_axis", [(1, 1), (2, 2)])
def test_driving_along_d2_and_d3_bends_in_the_matching_plane(direction, flat_axis):
    """Bending moments along d3 bend the rod in the x-y plane; along d2 in x-z."""
    S, A, k = [0.0] * 3, [0.0] * 3, [0.0] * 3
    S[direction], A[direction], k[direction] = 4.0, 8.0, 2 * np.pi
    cfg = small(driving={"S": S, "A": A, "k": k}, initial={"perturbation": 0.0},
                time={"steps_per_beat": 40, "beat_cycles": 0.5}, output={"every": 20})
    ds = simulate(cfg)
    pos = ds.position.values[-1]
    assert np.abs(pos[:, flat_axis]).max() < 1e-12
    other = 3 - flat_axis  # the bending direction (y for d3, z for d2)
    assert np.ptp(pos[:, other]) > 0.01 * cfg.length


def test_driving_along_d1_twists():
    cfg = small(driving={"S": [4.0, 0, 0], "A": [8.0, 0, 0], "k": [2 * np.pi, 0, 0]},
                initial={"perturbation": 0.0},
                time={"steps_per_beat": 40, "beat_cycles": 0.25}, output={"every": 10})
    ds = simulate(cfg)
    strains = joint_strains(ds.quaternion.values[-1], cfg.filament.spacing)
    assert np.abs(strains[:, 0]).max() > 0.1          # twist
    assert np.abs(strains[:, 1:]).max() < 1e-9        # no bending
    np.testing.assert_allclose(ds.position.values[-1][:, 1:], 0.0, atol=1e-12)


def test_schedule_fixed_steps_and_per_beat():
    cfg = small(time={"dt": 1e-4, "steps": 10}, output={"every": 3})
    s = FixedSteps.from_config(cfg)
    assert [k for k in range(1, 11) if k % s.steps_per_frame == 0] == [3, 6, 9]
    assert s.time(7) == 7 * 1e-4
    cfg = small(time={"dt": 1e-4, "beat_cycles": 2}, output={"per_beat": 4})
    s = FixedSteps.from_config(cfg)
    period = cfg.beat_period
    assert s.dt <= 1e-4
    frames = [s.time(k) for k in range(0, s.total_steps + 1, s.steps_per_frame)]
    np.testing.assert_allclose(frames, np.arange(9) * period / 4, rtol=1e-15, atol=0)
    assert s.time(s.total_steps) == pytest.approx(2 * period, rel=1e-15)


def test_per_beat_output_times_exact():
    cfg = small(time={"steps_per_beat": 30, "beat_cycles": 1}, output={"per_beat": 5})
    ds = simulate(cfg)
    np.testing.assert_allclose(ds.time.values, np.arange(6) * cfg.beat_period / 5, rtol=1e-14)
    assert (ds.iterations.values[1:] > 0).all()


def _frozen_residual(r, frozen, forces=None):
    """A step residual prepared as ``r`` is, with the mobility ``frozen`` (and ``forces``
    instead of the rod's steric repulsion, when given)."""
    from flagellum.solver.residual import StepResidual

    fr = StepResidual(r.rod, frozen, forces)
    fr.prepare(r.old_quaternions, r.old_positions, r.older_positions, r.old_increments,
               r.active_moments, r.coefficients)
    return fr


def test_approximate_jacobian_is_exact_for_frozen_mobility():
    """The compiled Jacobian kernel equals finite differences of the residual with the
    mobility frozen, and is close to the full Jacobian (the mobility changes slowly)."""
    from flagellum.solver.jacobian import (
        FrozenMobility,
        approximate_jacobian,
        finite_difference_jacobian,
    )

    cfg = small(time={"dt": 1e-4, "steps": 3}, initial={"perturbation": 1e-3})
    stepper = build_stepper(cfg)
    state = initial_state(cfg)
    for k in range(1, 4):
        state, _ = stepper.advance(state, k * 1e-4)
    r = stepper.residual
    x = np.concatenate([state.positions[0], 0.9 * state.increments.ravel(),
                        state.constraint_forces.ravel()])
    r.configure(x)
    frozen = FrozenMobility(r.hydrodynamics.mobility(r.positions, r.tangents).copy())
    fr = _frozen_residual(r, frozen)
    analytic = approximate_jacobian(fr, x, frozen.matrix)
    scale = np.abs(analytic).max()
    assert np.abs(analytic - finite_difference_jacobian(fr, x)).max() < 1e-5 * scale
    full = finite_difference_jacobian(r, x)
    assert np.abs(analytic - full).max() < 1e-2 * scale
    # into a caller's Fortran-ordered buffer (what the stepper reuses): the same matrix
    buffer = np.full(analytic.shape, np.nan, order="F")
    assert approximate_jacobian(fr, x, frozen.matrix, out=buffer) is buffer
    np.testing.assert_array_equal(buffer, analytic)
    with pytest.raises(ValueError, match="out must be a Fortran-ordered float64 array"):
        approximate_jacobian(fr, x, frozen.matrix, out=np.empty(analytic.shape))


def test_approximate_jacobian_carries_the_steric_contact():
    """A rod folded so that segments two apart touch. Differentiated exactly, the steric
    columns of the Jacobian kernel equal finite differences of the frozen-mobility
    residual (without them it is off by the contact stiffness times βh M); the stepper's
    Jacobian keeps only the restoring part of each pair's stiffness, along the pair."""
    from flagellum.forces import StericRepulsion, add_steric
    from flagellum.solver.jacobian import (
        FrozenMobility,
        _steric_pairs,
        approximate_jacobian,
        finite_difference_jacobian,
    )

    cfg = small(time={"dt": 1e-4, "steps": 3}, initial={"perturbation": 1e-3})
    stepper = build_stepper(cfg)
    state = initial_state(cfg)
    for k in range(1, 3):
        state, _ = stepper.advance(state, k * 1e-4)
    r = stepper.residual
    u = 0.9 * state.increments.copy()
    u[6] += [0.0, 0.0, 2.1]    # segment 6 turned by 120°: centres 5 and 7 overlap
    u[12] += [0.0, 2.2, 0.3]   # and a second, three-dimensional fold at 11-13
    x = np.concatenate([state.positions[0], u.ravel(), state.constraint_forces.ravel()])
    r.configure(x)
    gap = [np.linalg.norm(r.positions[m] - r.positions[m + 2]) for m in (5, 11)]
    assert max(gap) < 2.2 * r.rod.radius  # both pairs inside the steric range
    frozen = FrozenMobility(r.hydrodynamics.mobility(r.positions, r.tangents).copy())
    steric = StericRepulsion(r.rod.radius, 1e4)
    fr = _frozen_residual(r, frozen, [steric])
    fd = finite_difference_jacobian(fr, x)
    exact = approximate_jacobian(fr, x, frozen.matrix, exact_steric=True)
    scale = np.abs(fd).max()
    assert np.abs(exact - fd).max() < 1e-5 * scale
    blind = approximate_jacobian(fr, x, frozen.matrix, steric=False)
    assert np.abs(blind - fd).max() > 1e-3 * scale  # the contact matters at this strength

    # the stiffness kept: K = min(0, D̂ᵀ K_exact D̂) D̂ D̂ᵀ, K_exact from the force law itself
    positions = fr.positions.copy()
    m, p, kept = _steric_pairs(positions, steric.radius, steric.strength)
    assert sorted(zip(m.tolist(), p.tolist(), strict=True)) == [(5, 7), (11, 13)]
    for pm, pp, k_kept in zip(m, p, kept, strict=True):
        d = positions[pm] - positions[pp]
        k_fd = np.empty((3, 3))
        for c in range(3):
            moved = positions.copy()
            moved[pm, c] += 1e-8
            f0, f1 = np.zeros((len(positions), 6)), np.zeros((len(positions), 6))
            add_steric(positions, steric.radius, steric.strength, f0)
            add_steric(moved, steric.radius, steric.strength, f1)
            k_fd[:, c] = (f1[pm, :3] - f0[pm, :3]) / 1e-8
        unit = d / np.linalg.norm(d)
        along = unit @ k_fd @ unit
        np.testing.assert_allclose(k_kept, min(0.0, along) * np.outer(unit, unit),
                                   atol=1e-5 * np.abs(k_fd).max())
    assert np.abs(approximate_jacobian(fr, x, frozen.matrix) - blind).max() > 0.0
    # the stepper carries the steric terms with the correct couplings only
    assert stepper.steric_jacobian
    assert not build_stepper(small(fluid={"tensors": "authors"})).steric_jacobian


def test_default_retries_get_a_violent_start_through():
    """S = 2, A = 18, k = 2π with the authors' couplings: the first default step (1/60 of a
    slow beat) on the straight rod needs halvings today. The default retry budget gets it
    through and stays on the grid. (How many halvings it needs is not asserted: a better
    solver may need fewer; a step that truly cannot converge is tested with a NaN residual
    in test_run_files.)"""

    def cfg(**solver):
        return SimulationConfig(
            fluid={"tensors": "authors"},
            driving={"S": [0.0, 0.0, 2.0], "A": [0.0, 0.0, 18.0], "k": [0.0, 0.0, 2 * np.pi]},
            time={"steps": 4, "steps_per_beat": 60},
            initial={"perturbation": 1e-4},
            solver=solver,
        )

    from flagellum.simulation import run

    done = run(cfg(), None)
    assert done.status == "completed"
    assert int(done.dataset.retries.sum()) > 0
    period = 2 * np.pi / 2.0**4
    np.testing.assert_allclose(done.dataset.time.values, np.arange(5) * period / 60, rtol=1e-12)


def test_a_signal_never_lands_inside_a_commit_or_an_import(tmp_path, monkeypatch):
    """A SIGTERM that comes while the run is writing (a commit, or the import of a file
    library inside one) must not cut that work in half: the work finishes, the loop stops
    at the next step, and the run ends as an interrupt. (Raised where it came, it had left a
    half-imported extension module that failed the interrupt's own commit:
    "KeyError: '__reduce_cython__'", a sweep point recorded as failed.)"""
    import os
    import signal

    from flagellum.simulation import run
    from flagellum.store import RunWriter, run_status

    real_commit = RunWriter.commit
    done = []

    def signal_inside_commit(self, checkpoint, status):
        if status == "running" and self.frames > 2 and not done:
            os.kill(os.getpid(), signal.SIGTERM)  # in the middle of the commit's work
            done.append("after the signal")
        return real_commit(self, checkpoint, status)

    monkeypatch.setattr(RunWriter, "commit", signal_inside_commit)
    monkeypatch.setattr(RunWriter, "due", lambda self: True)  # a commit at every frame
    cfg = small(driving={"S": [0, 0, 9], "A": [0, 0, 10], "k": [0, 0, 12.566370614359172]},
                time={"beat_cycles": 1})
    path = tmp_path / "run.nc"
    with pytest.raises(KeyboardInterrupt, match="interrupted by SIGTERM"):
        run(cfg, path)
    assert done == ["after the signal"]  # the commit went on past the signal
    assert run_status(path).startswith("interrupted by SIGTERM")
    monkeypatch.setattr(RunWriter, "commit", real_commit)
    resumed = run(cfg, path, resume=True)
    assert resumed.status == "completed" and resumed.frames == cfg.total_steps + 1


def test_a_second_signal_while_the_interrupt_commits_still_ends_as_an_interrupt(tmp_path,
                                                                                 monkeypatch):
    """A cluster's SIGTERM can come twice, or while the run is saving what it has: the run
    must still end as an interrupt (KeyboardInterrupt, the file saved and resumable), never
    with the internal signal exception, which a sweep would record as a failed point."""
    import os
    import signal

    from flagellum.simulation import run
    from flagellum.store import RunWriter, run_status

    real_commit = RunWriter.commit

    def commit_then_signal(self, checkpoint, status):
        if status.startswith("interrupted"):  # the interrupt's own save: a second SIGTERM
            os.kill(os.getpid(), signal.SIGTERM)
        return real_commit(self, checkpoint, status)

    monkeypatch.setattr(RunWriter, "commit", commit_then_signal)
    steps = []

    def progress(fraction, time, step):  # noqa: ARG001
        steps.append(step)
        if len(steps) == 3:
            os.kill(os.getpid(), signal.SIGTERM)

    cfg = small(driving={"S": [0, 0, 9], "A": [0, 0, 10], "k": [0, 0, 12.566370614359172]},
                time={"beat_cycles": 1})
    path = tmp_path / "run.nc"
    with pytest.raises(KeyboardInterrupt, match="interrupted by SIGTERM"):
        run(cfg, path, progress=progress)
    assert run_status(path).startswith("interrupted by SIGTERM")
    monkeypatch.setattr(RunWriter, "commit", real_commit)
    assert run(cfg, path, resume=True).status == "completed"
