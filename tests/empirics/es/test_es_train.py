"""The ES trainer on the toy signalling arena: the searched parameters, each member's own key,
a resumed run equal to an uninterrupted one, and (slow) that ES learns through a 2-bit
channel but not past the silent optimum without one."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from empirics.arenas.toy import ToyConfig, silence_success_bound
from empirics.es.config import ESConfig
from empirics.es.session import ESSession
from empirics.es.train import ESTrainer, make_train, member_keys, merged, searched
from empirics.ppo.train import seed_keys

TINY = dict(
    arena="toy",
    arena_overrides=(("horizon", 4),),
    population=8,
    episodes=2,
    hidden=(8,),
    eval_episodes=8,
    total_steps=8 * 2 * 5 * 4,  # four generations
)


def tiny(condition: str = "vq_k4", **kw) -> ESConfig:
    return ESConfig(condition=condition, **{**TINY, **kw})


def leaves(tree) -> list[np.ndarray]:
    return [np.asarray(x) for x in jax.tree_util.tree_leaves(tree)]


def signature(tree) -> list[tuple]:
    """Shape, dtype and weak type of every leaf: what a jitted program is traced for."""
    return [(x.shape, x.dtype, x.weak_type) for x in jax.tree_util.tree_leaves(tree)]


def trees_equal(a, b) -> bool:
    la, lb = leaves(a), leaves(b)
    return len(la) == len(lb) and all(np.array_equal(x, y) for x, y in zip(la, lb))


def test_searched_parameters_are_both_actors_without_log_std_and_the_channel():
    """searched() keeps every actor leaf but log_std and the codebook, drops the critics;
    merged() writes a searched tree back into exactly those leaves."""
    trainer = ESTrainer.for_config(tiny())
    params = trainer.scorer.seed_params(jax.random.PRNGKey(0))
    theta = searched(params)
    assert set(theta) == {"sender", "receiver", "channel"}
    assert "log_std" not in theta["sender"]["params"] and "critic" not in theta["sender"]
    assert set(theta["sender"]["params"]) == set(params["sender"]["actor"]["params"]) - {"log_std"}
    assert trees_equal(merged(params, theta), params)
    moved = jax.tree.map(lambda x: x + 1.0, theta)
    out = merged(params, moved)
    assert trees_equal(searched(out), moved)
    assert trees_equal(out["sender"]["critic"], params["sender"]["critic"])
    assert trees_equal(
        out["receiver"]["actor"]["params"]["log_std"],
        params["receiver"]["actor"]["params"]["log_std"],
    )
    n = sum(x.size for x in leaves(theta))
    assert trainer.num_dims == n


def test_population_and_seed_axes_give_each_member_its_own_key():
    """In one generation of 2 seeds x 8 members every member's episode key is distinct (the
    two members of an antithetic pair included), none is a seed's held-out key, and the keys
    reach the episodes: the members' first episodes do not all have one hidden goal."""
    trainer = ESTrainer.for_config(tiny())
    state = trainer.init(seed_keys([0, 1]))  # the seeds of the other tests: compiled once

    def keys_of(run_key):
        _, _, k_members, _ = trainer.generation_keys(run_key)
        return member_keys(k_members, trainer.config.population)

    keys = jax.vmap(keys_of)(state.key)  # [seeds, population, 2]
    assert keys.shape == (2, 8, 2)
    rows = {tuple(k) for k in np.asarray(keys).reshape(-1, 2).tolist()}
    assert len(rows) == 16
    assert not rows & {tuple(k) for k in np.asarray(state.eval_key).tolist()}
    hidden = jax.vmap(lambda k: trainer.scorer.held_out_start(k)[0].info["hidden"])(keys[0])
    assert len(np.unique(np.asarray(hidden))) > 1


def test_resumed_run_equals_uninterrupted_run(tmp_path):
    """Two generations, a new session on the same run directory, two more: the final state,
    the metric history and the records' results equal one uninterrupted four-generation run,
    bit for bit. The run moves the search mean, every metric is finite, and the state has one
    type (shapes, dtypes, weak types) before and after training."""
    cfg = tiny()
    one = ESSession(cfg, [0, 1], spec="es_test", checkpoint_dir=tmp_path / "a", chunk=2)
    assert one.train() is True
    first = ESSession(cfg, [0, 1], spec="es_test", checkpoint_dir=tmp_path / "b", chunk=2)
    assert first.train(max_updates=2) is False and first.updates_done == 2
    second = ESSession(cfg, [0, 1], spec="es_test", checkpoint_dir=tmp_path / "b", chunk=2)
    second.load_or_init()
    assert second.updates_done == 2
    assert second.train() is True and second.updates_done == 4
    assert trees_equal(one.state, second.state)
    assert set(one.history) == set(second.history)
    for k, v in one.history.items():
        assert v.shape == (2, 4), k
        assert np.all(np.isfinite(v)), k
        np.testing.assert_array_equal(v, second.history[k])
    start = ESTrainer.for_config(cfg).init(seed_keys([0, 1]))
    assert not trees_equal(searched(start.params), searched(one.state.params))
    # one type before and after a generation: every chunk reuses the first chunk's program
    assert signature(start) == signature(one.state)
    rec_a, rec_b = one.finish(), second.finish()
    assert [r["success"] for r in rec_a] == [r["success"] for r in rec_b]
    assert [r["return"] for r in rec_a] == [r["return"] for r in rec_b]
    rec = rec_a[0]
    assert rec["learner"] == "es" and rec["critic"] == "none" and rec["layout"] == "es"
    assert rec["population"] == 8 and rec["sigma"] == cfg.sigma and rec["generations"] == 4
    assert rec["steps_trained"] == 4 * 80 and rec["rate_bits"] == 2.0
    assert "throughput_steps_per_s" not in rec


def test_a_checkpoint_of_another_configuration_is_refused(tmp_path):
    """A session whose hyperparameters differ does not resume another run's checkpoint: its
    run directory differs, and a state file planted there is refused by its hash."""
    cfg = tiny()
    a = ESSession(cfg, [0, 1], spec="es_test", checkpoint_dir=tmp_path, chunk=2)
    assert a.train(max_updates=2) is False
    b = ESSession(tiny(sigma=0.5), [0, 1], spec="es_test", checkpoint_dir=tmp_path, chunk=2)
    assert b.run_dir != a.run_dir
    b.run_dir = a.run_dir
    with pytest.raises(ValueError, match="another configuration"):
        b.load_or_init()


@pytest.mark.slow
def test_make_train_equals_the_chunked_trainer():
    """jit(vmap(make_train)) over two seeds gives the chunked trainer's final state."""
    cfg = tiny()
    keys = seed_keys([0, 1])
    out = jax.jit(jax.vmap(make_train(cfg)))(keys)
    trainer = ESTrainer.for_config(cfg)
    state, _ = trainer.run(trainer.init(keys), cfg.generations)
    for x, y in zip(leaves(out["state"]), leaves(state)):
        np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6)
    assert out["eval"]["success"].shape == (2,)


# ------------------------------------------------------------------------------ learning
HORIZON = 8
#: what no receiver without a message can exceed at horizon 8: one goal disc of four
SILENT_OPTIMUM = float(silence_success_bound(ToyConfig(horizon=HORIZON)))


def _held_out_success(condition: str) -> list[float]:
    cfg = ESConfig(
        arena="toy",
        condition=condition,
        arena_overrides=(("horizon", HORIZON),),
        population=64,
        episodes=4,
        sigma=0.1,
        lr=0.05,
        weight_decay=0.0,
        hidden=(16,),
        eval_episodes=256,
        total_steps=150_000,
    )
    trainer = ESTrainer.for_config(cfg)
    state, _ = trainer.run(trainer.init(seed_keys([0, 1])), cfg.generations)
    return [float(x) for x in trainer.evaluate(state)["success"]]


@pytest.mark.slow
def test_es_learns_through_a_2_bit_channel():
    """After 150k environment steps per seed (65 generations of 64 members), the held-out
    greedy success of vq_k4 exceeds the silent optimum (1/4) on every seed and by at least
    0.4 on the average of two seeds."""
    assert SILENT_OPTIMUM == 0.25
    success = _held_out_success("vq_k4")
    assert min(success) > SILENT_OPTIMUM, success
    assert sum(success) / 2 >= SILENT_OPTIMUM + 0.4, success


@pytest.mark.slow
def test_es_with_silence_does_not_beat_the_silent_optimum():
    """The same ES run with silence stays at or below the silent optimum on each seed's 256
    held-out episodes, up to 0.1 (four binomial standard deviations of a quarter of 256
    episodes): with nothing on the channel the search finds no way past it."""
    success = _held_out_success("silence")
    assert max(success) <= SILENT_OPTIMUM + 0.1, success
