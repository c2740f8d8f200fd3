"""The oracle's data ship with the repository, and their absence fails the suite."""

from __future__ import annotations

import numpy as np
import pytest

import conftest
from conftest import REFERENCE_FILES, reference_file

TRAJECTORY_KEYS = {"time", "position", "quaternion", "dt", "steps", "segments", "S", "A", "k"}
MOBILITY_KEYS = {"positions", "radius", "viscosity", "wall", "M", "M_authors"}


def test_missing_oracle_data_fails_instead_of_skipping(monkeypatch, tmp_path):
    monkeypatch.setattr(conftest, "DATA", tmp_path)
    with pytest.raises(BaseException) as outcome:  # pytest's skip and fail are BaseExceptions
        reference_file(REFERENCE_FILES[0])
    assert outcome.type is pytest.fail.Exception, outcome.type  # a failure, not a skip
    assert "oracle data missing" in str(outcome.value)


@pytest.mark.parametrize("name", REFERENCE_FILES)
def test_oracle_files_are_real_arrays(reference_dir, name):
    """Readable npz with the keys the oracle tests use (not, e.g., a Git LFS pointer)."""
    with np.load(reference_dir / name) as d:
        keys = set(d.files)
        want = MOBILITY_KEYS if name.startswith("mobility_") else TRAJECTORY_KEYS
        assert want <= keys, want - keys
        if name.startswith("mobility_"):
            n = d["positions"].shape[0]
            assert d["M"].shape == (6 * n, 6 * n)
        else:
            assert d["position"].shape == (int(d["steps"]), int(d["segments"]), 3)
            assert np.isfinite(d["position"]).all()
