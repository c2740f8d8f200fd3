"""The oracle: trajectories of the authors' own solver (``shared/reference``).

Same discretisation, ``tensors = "authors"``, no perturbation, the same dt, solved
to 1e-10: agree with the ``_tight`` files to 1e-7 at every step, and with the
1e-6 files to within their own solver error (3e-5 in position, 3e-4 in quaternion).
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import oracle_config
from flagellum import SimulationConfig, simulate

CASES = ["free_rpy_S9_A15_k4pi", "free_rft_S9_A15_k4pi", "wall_rpy_S9_A12_k4pi_h03"]


def config_of(ref) -> SimulationConfig:
    """The oracle's configuration, solved tightly by our own solver."""
    return oracle_config(ref, solver={"tolerance": 1e-10, "max_iterations": 500})


@pytest.fixture(scope="module", params=CASES)
def case(request, reference_dir):
    tight = np.load(reference_dir / f"{request.param}_tight.npz")
    loose = np.load(reference_dir / f"{request.param}.npz")
    ds = simulate(config_of(tight))
    return request.param, ds, tight, loose


def test_times_are_step_multiples(case):
    _, ds, tight, _ = case
    np.testing.assert_allclose(ds.time.values[1:], tight["time"], rtol=0, atol=1e-18)
    assert ds.time.values[0] == 0.0


def test_matches_tight_reference_every_step(case):
    name, ds, tight, _ = case
    pos = ds.position.values[1:]
    quat = ds.quaternion.values[1:]
    assert np.abs(pos - tight["position"]).max() < 1e-7, name
    assert np.abs(quat - tight["quaternion"]).max() < 1e-7, name


def test_matches_loose_reference_within_its_solver_error(case):
    name, ds, _, loose = case
    assert np.abs(ds.position.values[1:] - loose["position"]).max() < 3e-5, name
    assert np.abs(ds.quaternion.values[1:] - loose["quaternion"]).max() < 3e-4, name


def test_correct_tensors_differ_from_authors_near_wall(reference_dir):
    """The default physics is not the published computation near a wall."""
    tight = np.load(reference_dir / "wall_rpy_S9_A12_k4pi_h03_tight.npz")
    cfg = config_of(tight)
    d = cfg.to_dict()
    d["fluid"]["tensors"] = "swan-brady"
    d["time"]["steps"] = 10
    from flagellum.config import config_from_dict

    ds = simulate(config_from_dict(d))
    diff = np.abs(ds.position.values[1:] - tight["position"][:10]).max()
    assert diff > 1e-7
