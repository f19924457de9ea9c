"""Provenance: configuration hashes and code versions."""

from __future__ import annotations

import numpy as np
import pytest

from empirics import provenance as P


def test_config_hash_stable_and_sensitive():
    """config_hash ignores key order and tuple/list and numpy types, but sees any value change."""
    a = {"lr": 3e-4, "layers": (64, 64), "n": np.int64(3)}
    b = {"n": 3, "layers": [64, 64], "lr": 3e-4}
    assert P.config_hash(a) == P.config_hash(b)
    assert P.config_hash(a) != P.config_hash({**b, "lr": 1e-3})
    assert len(P.config_hash(a, length=64)) == 64
    with pytest.raises(ValueError, match="non-finite"):
        P.config_hash({"x": float("inf")})


def test_code_version_env_override(monkeypatch, tmp_path):
    """The environment variable wins; outside a git tree the answer is 'unknown'."""
    monkeypatch.setenv("RATEBOUND_CODE_VERSION", "abc123+dirty")
    assert P.code_version() == "abc123+dirty"
    monkeypatch.delenv("RATEBOUND_CODE_VERSION")
    assert P.code_version(tmp_path) == "unknown"
    v = P.code_version()
    assert v and isinstance(v, str)


def test_names_a_commit_rejects_dirty_and_unknown_versions():
    """Only a clean describe answer names committed code; a dirty tree or no git does not."""
    assert P.names_a_commit("5b217a9") and P.names_a_commit("v0.1-3-g5b217a9")
    assert not P.names_a_commit("5b217a9+dirty")
    assert not P.names_a_commit("unknown")
