"""Dynamics of the arenas: determinism, key discipline, finiteness, termination logic.

Compilation dominates on CPU, so each arena's batched step is compiled once (session
fixture ``built``), traced and called under ``jax.debug_key_reuse(True)``: every test that
steps an arena checks the key discipline of reset and step, within a call (at trace time)
and across calls and auto-resets (at call time). The termination tests drive ``_finish``
(reward, success, drop and done of a given physics state) eagerly on constructed states.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics import arenas

NAMES = ("uav_ugv", "bimanual", "bihumanoid")


def _random_actions(env, rng, batch):
    return {
        a: jnp.asarray(rng.uniform(-1.5, 1.5, (batch, env.action_size[a])), jnp.float32)
        for a in env.agents
    }


@pytest.mark.parametrize("name", NAMES)
def test_determinism_finite_and_key_discipline_over_full_horizon(built, batch, name):
    """The same key gives the same episode; a full horizon of random actions (beyond the
    clip range) keeps every observation and reward finite and ends every episode; one more
    step auto-resets, all without reusing a key (the fixture checks under debug_key_reuse)."""
    b = built(name)
    env = b.env
    # equal keys built twice: reusing one key object would (rightly) trip the checker
    s1 = b.reset(jax.random.split(jax.random.key(7), batch))
    s2 = b.reset(jax.random.split(jax.random.key(7), batch))
    for agent in env.agents:
        np.testing.assert_array_equal(np.asarray(s1.obs[agent]), np.asarray(s2.obs[agent]))
    rng = np.random.default_rng(0)
    ended = np.zeros(batch, bool)
    state = s1
    for t in range(env.horizon):
        acts = _random_actions(env, rng, batch)
        state = b.step(state, acts)
        if t == 0:
            again = b.step(s2, acts)
            for agent in env.agents:
                np.testing.assert_array_equal(
                    np.asarray(state.obs[agent]), np.asarray(again.obs[agent])
                )
        for agent in env.agents:
            assert np.all(np.isfinite(np.asarray(state.obs[agent]))), (name, t, agent)
            assert np.all(np.isfinite(np.asarray(state.reward[agent]))), (name, t)
        assert np.all(np.asarray(state.info["step"]) <= env.horizon)
        ended |= np.asarray(state.done)
    assert ended.all()
    state = b.step(state.replace(done=jnp.ones(batch, bool)), _random_actions(env, rng, batch))
    assert np.all(np.asarray(state.info["step"]) == 0)


@pytest.mark.parametrize("name", NAMES)
def test_auto_reset(built, batch, name):
    """Stepping a finished episode starts a fresh one: step counter 0, not done, success
    cleared, and a new hidden draw from the carried key."""
    b = built(name)
    env = b.env
    state = b.reset(jax.random.split(jax.random.key(3), batch))
    state = state.replace(
        done=jnp.ones(batch, bool), info={**state.info, "success": jnp.ones(batch, bool)}
    )
    nxt = b.step(state, _random_actions(env, np.random.default_rng(1), batch))
    assert np.all(np.asarray(nxt.info["step"]) == 0)
    assert not np.any(np.asarray(nxt.done))
    assert not np.any(np.asarray(nxt.info["success"]))


# ----------------------------------------------------------------------------- termination


def _with_qpos(state, **slices):
    qpos = state.pipeline_state.qpos
    for sl, value in slices.values():
        qpos = qpos.at[sl].set(jnp.asarray(value, jnp.float32))
    return state.pipeline_state.replace(qpos=qpos)


def test_uav_ugv_success_reward_and_termination():
    """UGV on the goal: success latched, done, reward = progress + bonus - step cost;
    a success already latched is not paid again; the horizon ends an episode."""
    env = arenas.load("uav_ugv")
    cfg = env.config
    state = env.reset(jax.random.key(5))
    goal = np.asarray(state.info["goal"])
    d0 = float(np.linalg.norm(goal))
    nxt = env._finish(state, _with_qpos(state, ugv=(slice(0, 2), goal + [0.1, 0.0])))
    assert bool(nxt.done) and float(nxt.metrics["success"]) == 1.0
    expected = cfg.progress_reward * (d0 - 0.1) - cfg.step_cost + cfg.success_reward
    assert float(nxt.reward["ugv"]) == pytest.approx(expected, abs=1e-5)
    assert float(nxt.reward["uav"]) == float(nxt.reward["ugv"])
    latched = state.replace(info={**state.info, "success": jnp.array(True)})
    again = env._finish(latched, _with_qpos(state, ugv=(slice(0, 2), goal)))
    assert float(again.metrics["reward/success"]) == 0.0
    outside = env._finish(state, _with_qpos(state, ugv=(slice(0, 2), goal + [0.36, 0.0])))
    assert not bool(outside.done) and float(outside.metrics["success"]) == 0.0
    last = state.replace(info={**state.info, "step": jnp.array(cfg.horizon - 1)})
    end = env._finish(last, state.pipeline_state)
    assert bool(end.done) and float(end.metrics["success"]) == 0.0


def test_uav_ugv_sensing_radius():
    """The receiver sees the goal offset within the sensing radius and zeros beyond it."""
    env = arenas.load("uav_ugv")
    sl = {n: slice(s, s + w) for n, s, w in _offsets(env.receiver_layout)}
    state = env.reset(jax.random.key(2))
    goal = np.asarray(state.info["goal"])
    for gap, sensed in ((0.69, True), (0.71, False)):
        nxt = env._finish(state, _with_qpos(state, ugv=(slice(0, 2), goal - [gap, 0.0])))
        obs = np.asarray(nxt.obs["ugv"])
        assert obs[sl["goal_sensed"]][0] == float(sensed)
        np.testing.assert_allclose(obs[sl["goal_offset"]], [gap, 0.0] if sensed else 0, atol=1e-5)


def _offsets(layout):
    start = 0
    for name, width in layout:
        yield name, start, width
        start += width


def test_bimanual_success_drop_and_horizon():
    """Bar lifted to the target with the hands: success; bar pulled out of the grip: drop
    with its penalty; bar at the target below the lift height: not a success."""
    env = arenas.load("bimanual")
    cfg = env.config
    state = env.reset(jax.random.key(4))
    target = np.asarray(state.info["target"])
    bar0 = np.asarray(env.bar_start)
    shift = np.array([*target - bar0[:2], 0.17 - bar0[2]])
    moved = {
        "bar": (slice(0, 3), bar0 + shift),
        "hands": (slice(7, 13), np.asarray(state.pipeline_state.qpos[7:13]) + np.tile(shift, 2)),
    }
    nxt = env._finish(state, _with_qpos(state, **moved))
    assert bool(nxt.done) and float(nxt.metrics["success"]) == 1.0
    assert float(nxt.metrics["drop"]) == 0.0
    d0 = float(np.linalg.norm(target - bar0[:2]))
    expected = (
        cfg.progress_reward * d0
        + cfg.lift_reward * (cfg.lift - bar0[2])
        - cfg.step_cost
        + cfg.success_reward
    )
    assert float(nxt.reward["right"]) == pytest.approx(expected, abs=1e-4)
    low = dict(moved, bar=(slice(0, 3), bar0 + shift - [0, 0, 0.02]))
    low["hands"] = (slice(7, 13), moved["hands"][1] - np.tile([0, 0, 0.02], 2))
    assert float(env._finish(state, _with_qpos(state, **low)).metrics["success"]) == 0.0
    dropped = env._finish(state, _with_qpos(state, bar=(slice(2, 3), [bar0[2] - 0.1])))
    assert bool(dropped.done) and float(dropped.metrics["drop"]) == 1.0
    assert float(dropped.metrics["reward/drop"]) == -cfg.drop_penalty
    last = state.replace(info={**state.info, "step": jnp.array(cfg.horizon - 1)})
    end = env._finish(last, state.pipeline_state)
    assert bool(end.done) and float(end.metrics["success"]) == 0.0
    assert not bool(env._finish(state, state.pipeline_state).done)


def _quat_about(axis, angle):
    half = angle / 2
    return np.array([np.cos(half), *(np.sin(half) * np.asarray(axis, float))])


def test_bihumanoid_success_drop_and_horizon():
    """Box lifted 0.14 m above its start at the target: success; roll or pitch beyond
    0.55 rad: drop; 0.5 rad: neither; the horizon ends an episode."""
    env = arenas.load("bihumanoid")
    cfg = env.config
    state = env.reset(jax.random.key(6))
    target = np.asarray(state.info["target"])
    z0 = float(env.box_start[2])
    up = env._finish(state, _with_qpos(state, box=(slice(0, 3), [*target, z0 + 0.141])))
    assert bool(up.done) and float(up.metrics["success"]) == 1.0
    short = env._finish(state, _with_qpos(state, box=(slice(0, 3), [*target, z0 + 0.13])))
    assert float(short.metrics["success"]) == 0.0 and not bool(short.done)
    for axis in ((1, 0, 0), (0, 1, 0)):
        for angle, drop in ((0.6, True), (-0.6, True), (0.5, False)):
            s = env._finish(state, _with_qpos(state, q=(slice(3, 7), _quat_about(axis, angle))))
            assert float(s.metrics["drop"]) == float(drop), (axis, angle)
            assert bool(s.done) == drop
    last = state.replace(info={**state.info, "step": jnp.array(cfg.horizon - 1)})
    assert bool(env._finish(last, state.pipeline_state).done)


@pytest.mark.parametrize("visible", [False, True])
def test_uav_ugv_receiver_sees_nothing_the_sender_moves(visible):
    """With ``uav_visible`` off (the default) the receiver's observation is the same wherever
    the sender's UAV is, so the message is the only path from the sector to the UGV; with it
    on, the UAV's position shows up in the receiver's observation (the open side channel)."""
    env = arenas.load("uav_ugv", uav_visible=visible)
    state = env.reset(jax.random.key(3))
    here = env._finish(state, _with_qpos(state, uav=(slice(2, 5), [1.0, -1.0, 0.0])))
    there = env._finish(state, _with_qpos(state, uav=(slice(2, 5), [-1.0, 1.0, 0.2])))
    same = np.array_equal(np.asarray(here.obs["ugv"]), np.asarray(there.obs["ugv"]))
    assert same is not visible
    assert not np.array_equal(np.asarray(here.obs["uav"]), np.asarray(there.obs["uav"]))
