"""PPO learns: on the toy signalling arena a short CPU run with a 2-bit channel reaches held-out
success well above what any receiver without a message can reach, under IPPO and MAPPO.

A wiring error in the loss, the GAE inputs or the channel's gradient path passes the trainer's
shape and determinism tests; it does not pass this one.
"""

from __future__ import annotations

import pytest

from empirics.arenas.toy import ToyConfig, silence_success_bound
from empirics.ppo.train import TrainConfig, Trainer, seed_keys

HORIZON = 8
MARGIN = 0.5


def _held_out_success(condition: str, critic: str) -> list[float]:
    cfg = TrainConfig(
        arena="toy",
        condition=condition,
        critic=critic,
        arena_overrides=(("horizon", HORIZON),),
        num_envs=64,
        rollout_len=16,
        update_epochs=4,
        num_minibatches=4,
        hidden=(32, 32),
        lr=1e-3,
        eval_episodes=256,
        total_steps=100_000,
    )
    trainer = Trainer.for_config(cfg)
    state, _ = trainer.run(trainer.init(seed_keys([0, 1])), cfg.num_updates)
    return [float(x) for x in trainer.evaluate(state)["success"]]


def test_the_silence_bound_of_the_test_arena():
    """At horizon 8 a receiver without a message can enter at most one of the four goal discs,
    so silence's optimum is 1/4 and the learning threshold below is 3/4."""
    assert silence_success_bound(ToyConfig(horizon=HORIZON)) == 0.25


@pytest.mark.slow
@pytest.mark.parametrize("critic", ["ippo", "mappo"])
def test_vq_k4_learns_past_the_silence_optimum(critic):
    """After 100k environment steps per seed (about 100 updates), the held-out greedy success of
    vq_k4 averaged over two seeds exceeds silence's optimum by at least 0.5, and every seed
    exceeds that optimum."""
    bound = float(silence_success_bound(ToyConfig(horizon=HORIZON)))
    success = _held_out_success("vq_k4", critic)
    assert min(success) > bound, success
    assert sum(success) / len(success) >= bound + MARGIN, success
