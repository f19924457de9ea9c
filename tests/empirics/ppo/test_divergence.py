"""Diverged seeds: detected from non-finite parameters, stored as JSON with None for the
metrics they cannot have, and never dropped."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from empirics.experiments.ledger import validate_record
from empirics.ppo import divergence

BASE = dict(
    spec="s", arena="toy", condition="vq_k4", seed=3, steps=64, success=0.0,
    config_hash="h", code_version="v", device="cpu", wall_s=1.0,
)  # fmt: skip


def test_all_finite_looks_only_at_floating_point_entries():
    """An inf or a NaN anywhere in a float array makes the set non-finite; integer and
    string arrays (a checkpoint's metadata) are ignored."""
    assert divergence.all_finite([np.zeros(3), np.arange(4), np.array("meta")])
    assert not divergence.all_finite([np.zeros(3), np.array([1.0, np.inf])])
    assert not divergence.all_finite([np.array([[np.nan]], dtype=np.float32)])
    assert divergence.all_finite([])


def test_npz_all_finite_reads_a_checkpoint_file(tmp_path):
    good, bad = tmp_path / "good.npz", tmp_path / "bad.npz"
    np.savez(good, arr_0=np.ones(2), __meta__=np.array('{"seed": 0}'))
    np.savez(bad, arr_0=np.ones(2), arr_1=np.array([0.0, np.nan]))
    assert divergence.npz_all_finite(good) and not divergence.npz_all_finite(bad)


@pytest.mark.parametrize(
    "series, first",
    [([0.1, 0.2, 0.3], None), ([0.1, np.inf, np.nan], 1), ([np.nan], 0), ([], None)],
)
def test_first_nonfinite_update(series, first):
    assert divergence.first_nonfinite_update(np.array(series)) == first


def test_annotate_a_diverged_seed_is_storable_and_says_why():
    """NaN return and NaN curve readings become None and are named; the record says the
    seed diverged and when; the ledger accepts it; the input is not modified."""
    rec = {**BASE, "return": math.nan, "perplexity_curve": [[16, 2.0], [32, math.nan]],
           "train_success_curve": [[16, 0.0], [32, 0.0]]}  # fmt: skip
    out = divergence.annotate(rec, params_finite=False, diverged_at_step=32)
    assert out["diverged"] is True and out["diverged_at_step"] == 32
    assert out["return"] is None and out["perplexity_curve"] == [[16, 2.0], [32, None]]
    assert out["nonfinite"] == ["perplexity_curve", "return"]
    assert out["success"] == 0.0 and out["train_success_curve"] == rec["train_success_curve"]
    assert math.isnan(rec["return"])
    plain = validate_record(out)
    assert json.loads(json.dumps(plain, allow_nan=False)) == plain


def test_annotate_a_healthy_seed_adds_only_diverged_false():
    rec = {**BASE, "return": 0.5, "perplexity_curve": [[16, 2.0]]}
    out = divergence.annotate(rec, params_finite=True, diverged_at_step=None)
    assert out == {**rec, "diverged": False}


def test_annotate_keeps_the_step_only_for_a_diverged_seed():
    """A non-finite loss with finite parameters (a metric blew up, the weights did not) is
    not a divergence, so no divergence step is recorded."""
    out = divergence.annotate({**BASE, "return": 1.0}, params_finite=True, diverged_at_step=8)
    assert out["diverged"] is False and "diverged_at_step" not in out


def test_the_ledger_still_refuses_an_unannotated_nan():
    """The guard that caught the diverged seed stays: NaN never reaches the ledger file."""
    from empirics.experiments.ledger import InvalidRecordError

    with pytest.raises(InvalidRecordError, match="non-finite"):
        validate_record({**BASE, "return": math.nan})
