"""Seeds x environments sharded over several (forced host) devices give the single-device
results, seed by seed. XLA_FLAGS must be set before JAX is imported, so each check runs in
a fresh subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]

SCRIPT = r"""
import json, sys
import jax, numpy as np
from empirics.ppo.train import TrainConfig, Trainer, seed_keys
n_seeds = int(sys.argv[1])
cfg = TrainConfig(arena="toy", condition="vq_k4", num_envs=8, rollout_len=4, update_epochs=1,
                  num_minibatches=2, hidden=(16,), eval_episodes=8, total_steps=128)
devs = jax.local_devices()
one, many = Trainer(cfg, devices=devs[:1]), Trainer(cfg, devices=devs)
keys = seed_keys(range(n_seeds))
results = {}
for name, tr in (("one", one), ("many", many)):
    state = tr.init(keys)
    state, metrics = tr.run(state, 2)
    ev = tr.evaluate(state)
    leaves = [np.asarray(x) for x in jax.tree_util.tree_leaves((state, metrics, ev))]
    shards = {len(x.sharding.device_set) for x in jax.tree_util.tree_leaves(state)}
    results[name] = (leaves, shards, np.asarray(ev["success"]).tolist())
a, b = results["one"][0], results["many"][0]
mesh = many.mesh(n_seeds)
print(json.dumps({
    "n_devices": len(devs),
    "mesh": None if mesh is None else dict(mesh.shape),
    "devices_used_many": sorted(results["many"][1]),
    "exact": all(np.array_equal(x, y) for x, y in zip(a, b)),
    "max_abs_diff": max(float(np.max(np.abs(x.astype(float) - y.astype(float))))
                        if x.size else 0.0 for x, y in zip(a, b)),
    "success_one": results["one"][2],
    "success_many": results["many"][2],
}))
"""


def _run(n_seeds: int) -> dict:
    env = dict(os.environ)
    env["XLA_FLAGS"] = env.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=4"
    env["JAX_PLATFORMS"] = "cpu"
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(n_seeds)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_seeds_sharded_over_four_devices_match_one_device():
    """4 seeds on 4 forced host devices (one seed per device) reproduce the single-device
    run seed by seed: identical held-out success, and training state, metrics and returns
    equal to float32 rounding (each device compiles the program for 1 seed instead of 4,
    which XLA may fuse differently; measured max |diff| 1.5e-8)."""
    out = _run(4)
    assert out["n_devices"] == 4 and out["mesh"] == {"seed": 4, "env": 1}
    assert out["devices_used_many"] == [4]
    assert out["max_abs_diff"] < 1e-6, out
    assert out["success_one"] == out["success_many"]


@pytest.mark.slow
def test_seeds_and_environments_sharded_match_one_device():
    """2 seeds on 4 devices shard seeds (2) x environments (2); the results equal the
    single-device run seed by seed up to float reassociation of cross-device reductions."""
    out = _run(2)
    assert out["mesh"] == {"seed": 2, "env": 2}
    assert out["max_abs_diff"] < 1e-4, out
    assert out["success_one"] == out["success_many"]
