"""Shared fixtures: random-state helpers (helpers for tests are in tests/helpers/)."""

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
