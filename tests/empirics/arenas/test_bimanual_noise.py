"""Tests of the receiver's proprioceptive noise ``proprio_noise`` of the bimanual arena.

The cheap tests call the arena's observation function on its settled physics state (no
physics step is compiled); the slow one steps both arenas side by side.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics import arenas
from empirics.arenas import bimanual

SIGMA = 2e-4
#: samples per coordinate in the statistical tests: the std estimate's relative standard
#: error is 1 / sqrt(2 N) = 1.1%, so a 5% tolerance is 4.5 standard errors
N_DRAWS = 4096


@pytest.fixture(scope="module")
def pair():
    """The paper's arena without and with noise (same physics), each with one reset state and
    its observation function compiled once: ``observe(keys, steps)`` observes that state's
    physics under info keys ``keys`` at steps ``steps``."""
    out = []
    for noise in (0.0, SIGMA):
        env = arenas.load("bimanual_pc", proprio_noise=noise)
        state = jax.jit(env.reset)(jax.random.key(0))

        def one(key, step, env=env, state=state):
            return env._observe(state.pipeline_state, {**state.info, "key": key, "step": step})

        out.append(SimpleNamespace(env=env, state=state, observe=jax.jit(jax.vmap(one))))
    return tuple(out)


def test_noise_free_default_and_config_hash_unchanged():
    """The default is 0 (the noise-free arena); a training config that names no override keeps
    its hash (the hash covers the arena name and its overrides, not the arena's defaults)."""
    from empirics.experiments import specs
    from empirics.ppo.train import TrainConfig

    assert bimanual.default_config().proprio_noise == 0.0
    assert arenas.default_config("bimanual_pc").proprio_noise == 0.0
    job = next(j for j in specs.get_spec("main").jobs() if j.arena == specs.PARTIAL)
    train = TrainConfig(arena=job.arena, arena_overrides=job.arena_overrides)
    assert "proprio_noise" not in repr((job.config(), train.to_dict()))
    assert arenas.load("bimanual_pc").spec()["proprio_noise"] == 0.0


@pytest.mark.parametrize("value", [-1e-4, float("nan"), float("inf")])
def test_bad_noise_is_refused(value):
    """A negative or non-finite noise std is a configuration error naming the field."""
    with pytest.raises(ValueError, match="proprio_noise"):
        arenas.load("bimanual", proprio_noise=value)


def test_scale_is_position_std_and_finite_difference_velocity_std():
    """Position std is sigma, velocity std sqrt(2) sigma / control period, in the layout order
    of the receiver's hand position then hand velocity."""
    cfg = bimanual.BimanualConfig(proprio_noise=SIGMA)
    dt_c = cfg.substeps * cfg.timestep
    expected = [SIGMA] * 3 + [math.sqrt(2) * SIGMA / dt_c] * 3
    np.testing.assert_allclose(bimanual.proprio_noise_scale(cfg), expected, rtol=1e-6)
    env = bimanual.Bimanual(cfg)
    assert env.proprio_indices == tuple(range(6))


def test_noise_zero_is_the_exact_masked_layout(pair):
    """At sigma 0 the receiver's observation is bit for bit its layout of the physics state
    (own hand, own hand velocity, masked bar and partner, clock, zero message)."""
    clean, state = pair[0].env, pair[0].state
    data, info = state.pipeline_state, state.info
    hands = np.asarray(clean.hands(data))
    vel = np.asarray(data.qvel[6:12]).reshape(2, 3)
    bar = np.concatenate([data.qpos[0:3], data.qvel[0:3], [clean.tilt(data)]])
    clock = np.float32(0.0)
    raw = np.concatenate([hands[1], vel[1], bar, hands[0], [clock], np.zeros(8)]).astype(np.float32)
    expected = raw * np.asarray(clean._receiver_mask)
    got = np.asarray(clean._observe(data, info)["right"])
    assert got.tobytes() == expected.astype(np.float32).tobytes()


def test_noise_perturbs_only_receiver_proprioception_with_the_stated_std(pair):
    """With sigma > 0, over many (key, step) draws: the sender's observation and every receiver
    coordinate outside its hand position and velocity are bit for bit the noise-free ones; the
    standardised noise on each of the six proprioceptive coordinates has mean 0 (within 5
    standard errors) and std 1 (within 5%)."""
    clean, noisy = pair
    keys = jax.random.split(jax.random.key(2), N_DRAWS)
    steps = jnp.arange(N_DRAWS, dtype=jnp.int32) % noisy.env.horizon
    a, b = clean.observe(keys, steps), noisy.observe(keys, steps)
    noisy = noisy.env
    assert np.asarray(a["left"]).tobytes() == np.asarray(b["left"]).tobytes()
    ra, rb = np.asarray(a["right"], np.float64), np.asarray(b["right"], np.float64)
    idx = list(noisy.proprio_indices)
    rest = [i for i in range(ra.shape[1]) if i not in idx]
    assert np.asarray(a["right"])[:, rest].tobytes() == np.asarray(b["right"])[:, rest].tobytes()
    e = (rb[:, idx] - ra[:, idx]) / bimanual.proprio_noise_scale(noisy.config)
    assert np.all(np.abs(e.mean(axis=0)) < 5.0 / math.sqrt(N_DRAWS)), e.mean(axis=0)
    np.testing.assert_allclose(e.std(axis=0), 1.0, rtol=0.05)


def test_noise_is_fresh_per_step_and_independent_across_coordinates(pair):
    """The noise of step t and t + 1 under one key, and of two coordinates, are uncorrelated
    (|r| < 5 / sqrt(N)); the same (key, step) gives the same draw (it comes from the key)."""
    clean, noisy = pair
    keys = jax.random.split(jax.random.key(4), N_DRAWS)
    t = jnp.full(N_DRAWS, 5, jnp.int32)
    scale = bimanual.proprio_noise_scale(noisy.env.config)
    idx = list(noisy.env.proprio_indices)

    def noise(steps):
        a = np.asarray(clean.observe(keys, steps)["right"], np.float64)[:, idx]
        b = np.asarray(noisy.observe(keys, steps)["right"], np.float64)[:, idx]
        return (b - a) / scale

    now, nxt, again = noise(t), noise(t + 1), noise(t)
    np.testing.assert_array_equal(now, again)
    bound = 5.0 / math.sqrt(N_DRAWS)
    for j in range(len(idx)):
        assert abs(np.corrcoef(now[:, j], nxt[:, j])[0, 1]) < bound
    r = np.corrcoef(now.T)
    assert np.all(np.abs(r[~np.eye(len(idx), dtype=bool)]) < bound)


@pytest.mark.slow
def test_noise_leaves_the_physics_and_the_sender_unchanged_over_steps():
    """Stepping both arenas (auto-reset included, under debug_key_reuse) from the same keys
    with the same actions: physics state, rewards, done flags and the sender's observation are
    bit for bit equal, and the receiver's observations differ only in its proprioception, by
    noise of the stated std."""
    clean = arenas.load("bimanual", horizon=12)
    noisy = arenas.load("bimanual", horizon=12, proprio_noise=SIGMA)
    envs, steps = 8, 30
    actions = jax.random.uniform(jax.random.key(6), (steps, 2, envs, 3), minval=-1, maxval=1)

    def roll(env):
        def tick(state, a):
            nxt = jax.vmap(env.step)(state, {"left": a[0], "right": a[1]})
            return nxt, (nxt.pipeline_state.qpos, nxt.reward["left"], nxt.done, nxt.obs)

        with jax.debug_key_reuse(True):
            keys = jax.random.split(jax.random.key(5), envs)  # the same keys, made anew per run
            return jax.jit(lambda k: jax.lax.scan(tick, jax.vmap(env.reset)(k), actions)[1])(keys)

    (qa, ra, da, oa), (qb, rb, db, ob) = roll(clean), roll(noisy)
    for x, y in ((qa, qb), (ra, rb), (da, db), (oa["left"], ob["left"])):
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes()
    idx = list(noisy.proprio_indices)
    a, b = np.asarray(oa["right"], np.float64), np.asarray(ob["right"], np.float64)
    rest = [i for i in range(a.shape[-1]) if i not in idx]
    assert np.array_equal(a[..., rest], b[..., rest])
    e = ((b[..., idx] - a[..., idx]) / bimanual.proprio_noise_scale(noisy.config)).reshape(-1, 6)
    np.testing.assert_allclose(e.std(axis=0), 1.0, rtol=0.2)  # 240 draws: SE 4.6%


@pytest.mark.parametrize("condition", ["vq_k4", "silence"])
def test_records_trained_before_the_noise_field_keep_their_config_hash(condition):
    """The committed main-spec records on the paper's partial arena, trained before
    ``proprio_noise`` existed, carry the configuration hash today's code computes for their
    job: the new field (default 0) enters no hash."""
    from pathlib import Path

    from empirics.experiments.ledger import Ledger
    from empirics.experiments.runner import train_config
    from empirics.experiments.specs import PARTIAL, SPECS
    from empirics.ppo.session import job_run

    ledger = Path(__file__).resolve().parents[3] / "results" / "ledger.jsonl"
    job = next(j for j in SPECS["main"].jobs() if j.arena == PARTIAL and j.condition == condition)
    recorded = {
        r["config_hash"]
        for r in Ledger(ledger, must_exist=True).records()
        if (r["spec"], r["arena"], r["condition"], r["steps"]) == ("main", PARTIAL, condition,
                                                                   job.steps)
    }  # fmt: skip
    assert len(recorded) == 1
    assert job_run(train_config(job), [0], "main", None, Path(".")).config_hash in recorded
