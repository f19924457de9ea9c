"""The balanced-context variant of the uncoupled arena: its context, frames and dynamics.

Eager resets and ``_finish`` calls on constructed states, plus the session fixture's batched
reset/step (compiled once, under ``jax.debug_key_reuse(True)``).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics import arenas, scripted
from empirics.arenas import _mjx
from empirics.arenas.uav_ugv_balanced import ROTATIONS, body_sector, to_body, to_world

NAME = "uav_ugv_balanced"


@pytest.fixture(scope="module")
def pair():
    return arenas.load(NAME), arenas.load("uav_ugv")


def test_config_is_the_uncoupled_arenas():
    """Every field the uncoupled arena has keeps its value (rewards, horizon, geometry,
    uav_visible=False); the variant adds only the heading's turning and its render mark."""
    base = dataclasses.asdict(arenas.default_config("uav_ugv"))
    mine = dataclasses.asdict(arenas.default_config(NAME))
    assert set(mine) - set(base) == {"heading_mark", "turn_every"}
    assert {k: mine[k] for k in base} == base
    assert mine["uav_visible"] is False
    with pytest.raises(ValueError, match="heading_mark"):
        arenas.load(NAME, heading_mark=-1.0)


def test_rotations_are_exact_quarter_turns():
    """ROTATIONS[c] is the rotation by c quarter turns, orthogonal with integer entries;
    body and world maps invert each other; a world sector x lies in body sector x - c."""
    r = np.asarray(ROTATIONS)
    for c in range(4):
        ang = c * np.pi / 2
        np.testing.assert_array_equal(
            r[c], np.round([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        )
        np.testing.assert_array_equal(r[c].T @ r[c], np.eye(2))
        v = jnp.array([0.3, -1.2])
        np.testing.assert_array_equal(np.asarray(to_world(c, to_body(c, v))), np.asarray(v))
    env = arenas.load(NAME)
    centres = np.asarray(env.targets)
    for c in range(4):
        for x in range(4):
            b = int(body_sector(jnp.int32(x), jnp.int32(c)))
            np.testing.assert_allclose(
                np.asarray(to_body(c, jnp.asarray(centres[x]))), centres[b], atol=1e-6
            )


def test_context_is_common_uniform_and_independent(pair):
    """The heading is drawn per episode, seen by both agents (the frame one-hot), and over
    many resets every (context, sector) pair appears, about 1/16 each."""
    env, _ = pair
    reset = jax.jit(jax.vmap(env.reset))
    state = reset(jax.random.split(jax.random.key(5), 2048))
    c = np.asarray(state.info["context"])
    x = np.asarray(state.info["hidden"])
    sl_s = _mjx.layout_slices(env.sender_layout)["frame"]
    sl_r = _mjx.layout_slices(env.receiver_layout)["frame"]
    np.testing.assert_array_equal(np.argmax(np.asarray(state.obs["uav"])[:, sl_s], 1), c)
    np.testing.assert_array_equal(np.argmax(np.asarray(state.obs["ugv"])[:, sl_r], 1), c)
    np.testing.assert_array_equal(np.asarray(jax.vmap(env.context_cell)(state)), c)
    joint = np.bincount(4 * c + x, minlength=16) / c.size
    # 2048 draws: a cell's share has standard error 0.0054; 0.025 is > 4.5 of them
    assert np.all(np.abs(joint - 1 / 16) < 0.025), joint
    assert env.n_contexts == 4


@pytest.fixture(scope="module")
def rollout(built, batch):
    """Ten steps of the batched (session-compiled) step from two resets: the states."""
    b = built(NAME)
    state = b.reset(jax.random.split(jax.random.key(11), batch))
    act = {"uav": jnp.zeros((batch, 3)), "ugv": jnp.tile(jnp.array([0.3, 0.1]), (batch, 1))}
    states = [state]
    for _ in range(10):
        states.append(b.step(states[-1], act))
    return b.env, states


def test_heading_turns_every_step_so_every_episode_fills_every_cell(rollout):
    """c_t = (c_0 + t) mod 4 along an episode (the frame one-hot of both agents follows it),
    so each cell holds floor(L/4) or ceil(L/4) of an episode's L steps; with turn_every = 0
    the heading is c_0 throughout, with turn_every = 3 it turns every third step."""
    env, states = rollout
    sl = _mjx.layout_slices(env.receiver_layout)["frame"]
    c0 = np.asarray(states[0].info["heading0"])
    seen = []
    for t, state in enumerate(states):
        want = (c0 + t) % 4
        np.testing.assert_array_equal(np.asarray(state.info["context"]), want)
        np.testing.assert_array_equal(np.argmax(np.asarray(state.obs["ugv"])[:, sl], 1), want)
        np.testing.assert_array_equal(np.asarray(jax.vmap(env.context_cell)(state)), want)
        seen.append(want)
    for e in range(c0.size):
        counts = np.bincount(np.array(seen)[:, e], minlength=4)
        assert counts.max() - counts.min() <= 1
    t = jnp.arange(12)
    still = arenas.load(NAME, turn_every=0)
    np.testing.assert_array_equal(np.asarray(still.heading(jnp.int32(2), t)), 2)
    slow = arenas.load(NAME, turn_every=3)
    np.testing.assert_array_equal(
        np.asarray(slow.heading(jnp.int32(1), t)), (1 + np.arange(12) // 3) % 4
    )
    with pytest.raises(ValueError, match="turn_every"):
        arenas.load(NAME, turn_every=-1)


def test_heading_mark_and_spec(rollout, pair):
    """The render's mark sits heading_mark metres along the current heading; the spec names
    the contexts and keeps the uncoupled arena's values."""
    env, states = rollout
    for state in states[:3]:
        c = np.asarray(state.info["context"])
        mark = np.asarray(state.pipeline_state.mocap_pos[:, 1, :2])
        np.testing.assert_allclose(mark, 0.5 * np.asarray(ROTATIONS)[c][:, :, 0])
    _, base = pair
    spec, ref = env.spec(), base.spec()
    assert spec["contexts"] == 4 and spec["obs_sender"] == 27 and spec["obs_receiver"] == 23
    assert spec["turn_every"] == 1
    for key in ("horizon", "success_reward", "progress_reward", "step_cost", "uav_visible"):
        assert spec[key] == ref[key]


def test_receiver_observes_and_acts_in_its_body_frame(pair, built, batch):
    """The receiver's position, velocity and goal offset are the world ones turned by
    -theta_c; a body-frame command moves the UGV exactly as the uncoupled arena moves it
    under the world command R_c a (both batched steps compiled once per session); the
    sender's observation is the uncoupled arena's, plus the frame."""
    env, base = pair
    sl = _mjx.layout_slices(env.receiver_layout)
    sl_b = _mjx.layout_slices(base.receiver_layout)
    states = []
    for seed in range(batch):
        state = env.reset(jax.random.key(seed))
        c = int(state.info["context"])
        goal = state.info["goal"]
        # place the UGV inside the sensing radius, moving
        data = state.pipeline_state
        data = data.replace(
            qpos=data.qpos.at[0:2].set(goal - jnp.array([0.3, 0.2])),
            qvel=data.qvel.at[0:2].set(jnp.array([0.5, -0.25])),
        )
        obs = env._observe(data, state.info)
        world = base._observe(data, state.info)
        for seg in ("ugv_pos", "ugv_vel", "goal_offset"):
            np.testing.assert_allclose(
                np.asarray(obs["ugv"][sl[seg]]),
                np.asarray(to_body(c, world["ugv"][sl_b[seg]])),
                atol=1e-6,
            )
        assert float(obs["ugv"][sl["goal_sensed"]][0]) == 1.0
        np.testing.assert_array_equal(np.asarray(obs["ugv"][sl["uav_pos"]]), 0.0)
        n = world["uav"].shape[0] - 8 - 1  # up to the clock
        np.testing.assert_array_equal(np.asarray(obs["uav"][:n]), np.asarray(world["uav"][:n]))
        states.append((state.replace(pipeline_state=data, obs=obs), c))
    stack = lambda xs: jax.tree.map(lambda *v: jnp.stack(v), *xs)  # noqa: E731
    mine = stack([s for s, _ in states])
    # the same physics states in the uncoupled arena's scene (one mocap body, the goal)
    theirs = stack(
        [
            s.replace(
                pipeline_state=base._data0.replace(
                    qpos=s.pipeline_state.qpos,
                    qvel=s.pipeline_state.qvel,
                    mocap_pos=s.pipeline_state.mocap_pos[:1],
                ),
                obs=base._observe(s.pipeline_state, s.info),
                info={k: v for k, v in s.info.items() if k not in ("context", "heading0")},
            )
            for s, _ in states
        ]
    )
    body = jnp.array([[0.9, -1.7], [-0.3, 0.8]])[:batch]
    uav = jnp.tile(jnp.array([0.2, -0.4, 0.1]), (batch, 1))
    world_cmd = jnp.stack([to_world(c, body[i]) for i, (_, c) in enumerate(states)])
    a = built(NAME).step(mine, {"uav": uav, "ugv": body})
    b = built("uav_ugv").step(theirs, {"uav": uav, "ugv": world_cmd})
    np.testing.assert_array_equal(
        np.asarray(a.pipeline_state.qpos), np.asarray(b.pipeline_state.qpos)
    )
    np.testing.assert_array_equal(np.asarray(a.reward["ugv"]), np.asarray(b.reward["ugv"]))


@pytest.mark.slow
def test_full_horizon_and_auto_reset(built, batch):
    """Random actions over a full horizon keep everything finite and end every episode;
    the next step auto-resets with a fresh context draw, without reusing a key."""
    b = built(NAME)
    env = b.env
    state = b.reset(jax.random.split(jax.random.key(9), batch))
    rng = np.random.default_rng(0)
    ended = np.zeros(batch, bool)
    for _ in range(env.horizon):
        acts = {
            a: jnp.asarray(rng.uniform(-1.5, 1.5, (batch, env.action_size[a])), jnp.float32)
            for a in env.agents
        }
        state = b.step(state, acts)
        assert np.all(np.isfinite(np.asarray(state.obs["ugv"])))
        ended |= np.asarray(state.done)
    assert ended.all()
    state = b.step(state.replace(done=jnp.ones(batch, bool)), acts)
    assert np.all(np.asarray(state.info["step"]) == 0)
    assert set(np.asarray(state.info["context"]).tolist()) <= {0, 1, 2, 3}


def test_scripted_policies_are_defined(pair):
    """The informed team and the floor exist for the variant and act on the body frame:
    at reset the informed receiver heads for its sector's centre in body coordinates."""
    env, _ = pair
    init, act = scripted.informed_policy(env)
    for seed in range(4):
        state = env.reset(jax.random.key(seed))
        c, x = int(state.info["context"]), int(state.info["hidden"])
        actions, _ = act(state.obs, jnp.int32(x), init(jax.random.key(0)))
        want = np.asarray(to_body(c, env.targets[x]))
        got = np.asarray(actions["ugv"])
        cos = got @ want / (np.linalg.norm(got) * np.linalg.norm(want))
        assert cos > 1 - 1e-5
    scripted.floor_policy(env)  # defined (its success is measured in results/)


@pytest.mark.slow
def test_informed_team_solves_the_variant():
    """The informed scripted team (receiver: the 2-bit symbol and its own heading) succeeds
    in at least 95% of 32 episodes (512 are measured in results/balanced_arena.json)."""
    env = arenas.load(NAME)
    out = scripted.evaluate(env, scripted.informed_policy(env), jax.random.key(0), 32)
    assert np.mean(np.asarray(out["success"])) >= 0.95


@pytest.mark.slow
def test_rollouts_carry_the_heading_as_context():
    """The rollout producer on the variant (fresh tiny nets, 2 episodes): the context of
    every row is the heading (c_0 + t) mod 4 of its episode, not a time cell; features are
    present; cross-play of a seed with itself under the identity is its self-play."""
    from empirics.analysis.producer import CheckpointProducer, episode_keys, stream_key
    from empirics.ppo.train import TrainConfig, Trainer

    cfg = TrainConfig(
        arena=NAME,
        condition="vq_k4",
        num_envs=2,
        rollout_len=2,
        update_epochs=1,
        num_minibatches=1,
        hidden=(8,),
        eval_episodes=2,
        total_steps=4,
    )
    trainer = Trainer.for_config(cfg)
    params = {s: trainer.init_params(jax.random.PRNGKey(s)) for s in (0, 1)}
    prod = CheckpointProducer(cfg, params)
    assert prod.n_contexts == 4 and prod.arena_contexts
    r = prod.selfplay(0, 2)
    reset, _ = episode_keys(stream_key(prod.episode_seed, "fit"), 2, 160)
    c0 = np.array([int(trainer.arena.reset(k).info["heading0"]) for k in reset])
    np.testing.assert_array_equal(r.context, (c0[r.episode] + r.step) % 4)
    assert set(r.features) == {"bearing", "range", "aligned"}
    np.testing.assert_array_equal(
        prod.crossplay(0, 0, np.tile(np.arange(4), (4, 1)), 2),
        prod.selfplay(0, 2, stream="eval").success,
    )
