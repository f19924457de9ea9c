"""Hypothesis profiles, the shared-data fixture, and the release of compiled programs.

Profiles: ``ci`` (the default: no deadline, the budget set per test by ``max_examples`` caps)
and ``derandomized`` (the same, reproducible run to run). Select with HYPOTHESIS_PROFILE.
"""

from __future__ import annotations

import gc
import os
import sys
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


#: module-level caches that keep compiled programs alive: ``(module, function to clear)``
_PROGRAM_CACHES = (
    ("empirics.scripted", "clear_caches"),
    ("empirics.ppo.train", "_cached_trainer"),
    ("empirics.es.train", "_cached_trainer"),
    ("empirics.analysis.producer", "_program"),
)


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    """Release every compiled program when a test module ends.

    One pytest process compiles thousands of XLA CPU executables over the slow suite, kept
    alive by JAX's caches and ours. Without this release, XLA's compiler segfaulted at the
    59th slow test in two full runs out of two, a test that passes in a process of its own;
    with it the suite runs through. A module's programs are not shared with the next
    module's, so dropping them costs little."""
    yield
    for module, name in _PROGRAM_CACHES:
        if module in sys.modules:
            fn = getattr(sys.modules[module], name)
            getattr(fn, "cache_clear", fn)()
    if "jax" in sys.modules:
        sys.modules["jax"].clear_caches()
    gc.collect()
