"""Shared fixtures."""

from __future__ import annotations

import numpy as np
import pytest

from lucontrol_env.model.airframe import load_airframe


@pytest.fixture(scope="session")
def airframe():
    """The shipped airframe."""
    return load_airframe()


@pytest.fixture
def rng():
    """A seeded generator."""
    return np.random.default_rng(12345)
