# Shared helpers of the Python module's tests. The module under test is the one on PYTHONPATH
# (ctest sets it to the build tree); a missing module is a failure, never a skip.
import math
import os

import numpy as np
import pytest

import argonaut  # noqa: F401


def env_path(name):
    value = os.environ.get(name)
    assert value, f"{name} is not set (ctest sets it: run through ctest -R python)"
    return value


def deg_err(a_rad, b_rad):
    d = (a_rad - b_rad + math.pi) % (2 * math.pi) - math.pi
    return abs(math.degrees(d))


@pytest.fixture
def rng():
    return np.random.default_rng(12)
