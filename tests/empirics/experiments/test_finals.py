"""Compact finals (:mod:`empirics.experiments.finals`): dropping the critics keeps every actor
leaf byte-identical, so cross-play of a compacted run is the full run's; readers that need a
critic refuse a compacted run instead of getting a fresh one."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from empirics.analysis.producer import CheckpointProducer
from empirics.experiments.finals import compact_run
from empirics.ppo import checkpoint
from empirics.ppo.train import TrainConfig, Trainer

CFG = TrainConfig(
    arena="toy",
    condition="vq_k4",
    num_envs=8,
    rollout_len=4,
    update_epochs=1,
    num_minibatches=2,
    hidden=(16,),
    eval_episodes=16,
    total_steps=128,
)
SEEDS = (0, 1)


def _write_run(folder):
    trainer = Trainer.for_config(CFG)
    params = {}
    for s in SEEDS:
        p = trainer.init_params(jax.random.PRNGKey(10 + s))
        # a receiver sharp enough that its actions depend on the message
        head = p["receiver"]["actor"]["params"]["Dense_0"]
        head["kernel"] = head["kernel"] * 100.0
        agents = {"sender": p["sender"], "receiver": p["receiver"]}
        meta = {"seed": s, "config": CFG.to_dict()}
        checkpoint.save(folder / f"final_seed{s}.npz", agents, meta)
        checkpoint.save(folder / f"channel_seed{s}.npz", p["channel"], {"seed": s})
        params[s] = p
    return trainer, params


@pytest.mark.slow  # about 15 s on 2 cores; the default suite's byte-identity test below covers
# the actors it plays with, hence its rollouts
def test_compacted_run_plays_exactly_as_the_full_run(tmp_path):
    """Self-play and cross-play rollouts from a compacted folder equal the full folder's
    bit for bit, and the files shrink by at least the critics' bytes."""
    full, small = tmp_path / "full", tmp_path / "small"
    full.mkdir()
    small.mkdir()
    _write_run(full)
    _, params = _write_run(small)
    done = compact_run(small)
    assert done.files == len(SEEDS)
    critics = sum(
        np.asarray(x).nbytes
        for s in SEEDS
        for kp, x in jax.tree_util.tree_flatten_with_path(params[s])[0]
        if "critic" in str(kp)
    )
    assert done.bytes_after <= done.bytes_before - critics
    a = CheckpointProducer.from_run_dir(CFG, full, SEEDS)
    b = CheckpointProducer.from_run_dir(CFG, small, SEEDS)
    for s in SEEDS:
        x, y = a.selfplay(s, 16), b.selfplay(s, 16)
        np.testing.assert_array_equal(x.message, y.message)
        np.testing.assert_array_equal(x.success, y.success)
    pairs = [(0, 1), (1, 0)]
    ident = np.tile(np.arange(4), (len(pairs), 4, 1))  # [P, C, K]: no relabeling
    np.testing.assert_array_equal(
        a.crossplay_pairs(pairs, ident, 16), b.crossplay_pairs(pairs, ident, 16)
    )


def test_actor_leaves_are_byte_identical_and_critics_are_gone(tmp_path):
    """Every kept array equals the original; the dropped ones are exactly the critics'."""
    _, params = _write_run(tmp_path)
    compact_run(tmp_path)
    agents = {"sender": params[0]["sender"], "receiver": params[0]["receiver"]}
    with np.load(tmp_path / "final_seed0.npz") as data:
        stored = len(data.files) - 1
    leaves = jax.tree_util.tree_flatten_with_path(agents)[0]
    actors = [np.asarray(x) for kp, x in leaves if "critic" not in str(kp)]
    assert stored == len(actors) < len(leaves)
    loaded, meta = checkpoint.load(tmp_path / "final_seed0.npz", agents, fill_missing=True)
    assert meta["seed"] == 0
    got = jax.tree_util.tree_flatten_with_path(loaded)[0]
    for (kp, x), (_, y) in zip(leaves, got, strict=True):
        if "critic" not in str(kp):
            assert np.asarray(x).tobytes() == np.asarray(y).tobytes()


def test_readers_needing_a_critic_refuse_a_compacted_run(tmp_path):
    """A plain load (what a warm start does) names the compact file; compacting twice, or a
    folder without finals, is refused."""
    _, params = _write_run(tmp_path)
    compact_run(tmp_path)
    agents = {"sender": params[0]["sender"], "receiver": params[0]["receiver"]}
    with pytest.raises(ValueError, match="compact"):
        checkpoint.load(tmp_path / "final_seed0.npz", agents)
    with pytest.raises(ValueError, match="compact already"):
        compact_run(tmp_path)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(FileNotFoundError):
        compact_run(empty)


def test_sweep_compact_command(tmp_path, capsys):
    """`ratebound sweep compact` compacts in place and reports the bytes; a missing folder is
    a one-line error and exit 2."""
    from empirics.cli import main

    _write_run(tmp_path)
    assert main(["sweep", "compact", str(tmp_path)]) == 0
    assert "compacted 2 final_seed<s>.npz" in capsys.readouterr().out
    assert main(["sweep", "compact", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nowhere" in err[0]
