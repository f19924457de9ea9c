"""Shared fixtures of the experiment tests."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from empirics.experiments.specs import PARTIAL, SPECS


def _write_finished_run(tmp_path: Path, nan_seed: int | None = 1) -> Path:
    """A run folder as a GPU command leaves it: records.json written with NaN (as the
    session did before divergence was recorded) and per-seed parameter files."""
    run = tmp_path / f"warmstart_{PARTIAL}_vq_k4_seeds0-1_64_h"
    run.mkdir()
    recs = []
    for seed in (0, 1):
        diverged = seed == nan_seed
        job = SPECS["warmstart"].jobs()[seed]
        recs.append(
            dict(
                spec=job.spec,
                arena=job.arena,
                condition=job.condition,
                seed=job.seed,
                steps=job.steps,
                success=0.0 if diverged else 0.5,
                config_hash="h",
                code_version="t",
                device="cpu",
                wall_s=1.0,
                **{"return": math.nan if diverged else 0.25},
            )  # fmt: skip
        )
        weights = np.full(3, np.nan if diverged else 1.0, dtype=np.float32)
        np.savez(run / f"final_seed{seed}.npz", arr_0=weights, __meta__=np.array("{}"))
        np.savez(run / f"channel_seed{seed}.npz", arr_0=np.ones(2, np.float32))
    (run / "records.json").write_text(json.dumps(recs))
    return run


@pytest.fixture
def finished_run():
    """``finished_run(tmp_path)``: a finished two-seed run folder whose seed 1 diverged."""
    return _write_finished_run
