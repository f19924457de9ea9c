"""Hypothesis profiles and the shared-data fixture.

Profiles: ``ci`` (the default: no deadline, the budget set per test by ``max_examples`` caps)
and ``derandomized`` (the same, reproducible run to run). Select with HYPOTHESIS_PROFILE.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "derandomized",
    deadline=None,
    max_examples=40,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"


@pytest.fixture(scope="session")
def shared_dpomdp_dir() -> Path:
    """``../shared/data/dpomdp`` when present; tests that need it skip with the reason."""
    path = SHARED / "data" / "dpomdp"
    if not path.is_dir():
        pytest.skip(f"reference data not present at {path} (the ../shared checkout is absent)")
    return path
