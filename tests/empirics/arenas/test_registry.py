"""Registry and API conformance of the arenas (no compilation: eager resets only)."""

from __future__ import annotations

import dataclasses
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics import arenas, scripted
from empirics.arenas import MESSAGE_SLOTS, MultiAgentArena, commands

NAMES = ("uav_ugv", "bimanual", "bimanual_pc", "bihumanoid", "uav_ugv_balanced")

#: the appendix table, as the specification the configurations must implement
TABLE = {
    "uav_ugv": dict(horizon=160, obs=(23, 19), act=(3, 2), ring=1.9, tol=0.35, progress=0.35),
    "bimanual": dict(horizon=120, obs=(29, 25), act=(3, 3), ring=0.22, tol=0.07, progress=1.2),
    # the paper's partial arena: the bimanual row, arms non-backdrivable
    "bimanual_pc": dict(horizon=120, obs=(29, 25), act=(3, 3), ring=0.22, tol=0.07, progress=1.2),
    "bihumanoid": dict(horizon=150, obs=(30, 26), act=(4, 4), ring=0.95, tol=0.30, progress=0.6),
    # the uncoupled arena's row, with the 4-wide heading one-hot in both observations
    "uav_ugv_balanced": dict(
        horizon=160, obs=(27, 23), act=(3, 2), ring=1.9, tol=0.35, progress=0.35
    ),
}


@pytest.fixture(scope="module")
def envs():
    return {name: arenas.load(name) for name in NAMES}


def test_names():
    """The registry lists the arenas in order of increasing coupling (the partial arena's
    backdrivable construction before its non-backdrivable one), then the balanced-context
    variant of the uncoupled arena."""
    assert arenas.names() == NAMES


def test_unknown_name_and_field_raise():
    """An unknown arena or config field is a ValueError that names it."""
    with pytest.raises(ValueError, match="unknown arena 'nope'"):
        arenas.load("nope")
    with pytest.raises(ValueError, match="horizn"):
        arenas.load("uav_ugv", horizn=3)
    with pytest.raises(TypeError):
        arenas.load(3)
    with pytest.raises(ValueError, match="four values"):
        arenas.load("bimanual", n_targets=3)


@pytest.mark.parametrize("name", NAMES)
def test_sizes_and_config_match_table(envs, name):
    """Widths, horizon and the table's constants are what the configuration declares."""
    env, row = envs[name], TABLE[name]
    assert isinstance(env, MultiAgentArena)
    s, r = env.agents
    assert (env.observation_size[s], env.observation_size[r]) == row["obs"]
    assert (env.action_size[s], env.action_size[r]) == row["act"]
    assert env.horizon == row["horizon"]
    cfg = env.config
    assert (cfg.timestep, cfg.substeps, cfg.n_targets) == (0.005, 5, 4)
    assert (cfg.ring_radius, cfg.tolerance, cfg.progress_reward) == (
        row["ring"],
        row["tol"],
        row["progress"],
    )
    assert (cfg.success_reward, cfg.step_cost) == (1.0, 0.004)
    assert env.mj_model.opt.timestep == cfg.timestep


def test_arena_specific_constants(envs):
    """Lift, lift shaping, drop penalty, jitter, sensing radius and speed per the table; the
    partial arena's configuration differs from the bimanual one in backdrive alone."""
    u, b, h = envs["uav_ugv"].config, envs["bimanual"].config, envs["bihumanoid"].config
    assert (u.goal_jitter, u.sense_radius, u.ugv_speed) == (0.45, 0.7, 1.6)
    assert (b.lift, b.lift_reward, b.drop_penalty, b.preload, b.settle_steps) == (
        0.16,
        0.6,
        0.25,
        0.02,
        40,
    )
    assert (h.lift, h.lift_reward, h.drop_penalty, h.drop_tilt) == (0.14, 0.9, 0.30, 0.55)
    assert b.partner_blind and h.partner_blind
    # the partial arena's configuration is the bimanual one with backdrive 0 instead of 1
    pc = envs["bimanual_pc"].config
    assert (b.backdrive, pc.backdrive) == (1.0, 0.0)
    assert dataclasses.replace(pc, backdrive=b.backdrive) == b


@pytest.mark.parametrize("name", NAMES)
def test_reset_state_shapes(envs, name):
    """A reset state has per-agent float32 observations of the declared widths, zeroed
    message slots, scalar rewards, a bool done and the documented info/metrics keys."""
    env = envs[name]
    state = env.reset(jax.random.key(0))
    for agent in env.agents:
        obs = state.obs[agent]
        assert obs.shape == (env.observation_size[agent],) and obs.dtype == jnp.float32
        assert np.all(np.asarray(obs[-MESSAGE_SLOTS:]) == 0)
        assert state.reward[agent].shape == ()
    assert state.done.dtype == jnp.bool_ and not bool(state.done)
    assert {"key", "step", "hidden", "success"} <= set(state.info)
    assert "success" in state.metrics and any(k.startswith("reward/") for k in state.metrics)
    written = env.write_message(state.obs[env.receiver], jnp.ones(MESSAGE_SLOTS))
    assert np.all(np.asarray(written[-MESSAGE_SLOTS:]) == 1)


@pytest.mark.parametrize("name", NAMES)
def test_symbol_and_oracle(envs, name):
    """The scripted symbol is the hidden variable, readable from the sender's observation;
    the oracle features are the target's xy coordinates padded to the message width."""
    env = envs[name]
    seen = set()
    for seed in range(12):
        state = env.reset(jax.random.key(seed))
        k = int(state.info["hidden"])
        seen.add(k)
        assert int(env.scripted_symbol(state)) == k
        assert int(scripted.engineered_symbol(env, state.obs[env.sender])) == k
        feats = np.asarray(env.oracle_features(state))
        assert feats.shape == (MESSAGE_SLOTS,) and np.all(feats[2:] == 0)
        target = state.info["goal"] if name.startswith("uav_ugv") else state.info["target"]
        np.testing.assert_allclose(feats[:2], np.asarray(target))
    assert len(seen) >= 3


def test_blind_mask_exact():
    """partner_blind zeroes exactly 10 of 17 (bimanual) and 9 of 18 (bi-humanoid) receiver
    coordinates, the listed segments, and leaves every other coordinate and the widths."""
    for name, count, of in (("bimanual", 10, 17), ("bihumanoid", 9, 18)):
        blind, open_ = arenas.load(name), arenas.load(name, partner_blind=False)
        assert len(blind.blind_zeroed) == count
        assert blind.observation_size == open_.observation_size
        assert blind.observation_size[blind.receiver] - MESSAGE_SLOTS == of
        ob = np.asarray(blind.reset(jax.random.key(1)).obs[blind.receiver])
        oo = np.asarray(open_.reset(jax.random.key(1)).obs[open_.receiver])
        idx = np.array(blind.blind_zeroed)
        keep = np.setdiff1d(np.arange(ob.size), idx)
        assert np.all(ob[idx] == 0)
        np.testing.assert_array_equal(ob[keep], oo[keep])
        assert np.count_nonzero(oo[idx]) >= 3  # bar/box height, partner hand: non-zero open
        # the sender is never blinded
        np.testing.assert_array_equal(
            np.asarray(blind.reset(jax.random.key(1)).obs[blind.sender]),
            np.asarray(open_.reset(jax.random.key(1)).obs[open_.sender]),
        )


def test_spec_command(capsys):
    """`ratebound arena spec --json` reports the widths, horizon, blind mask and rewards."""
    parser = __import__("argparse").ArgumentParser()
    commands.configure_cli(parser)
    assert commands.run_cli(parser.parse_args(["spec", "--json"])) == 0
    spec = json.loads(capsys.readouterr().out)
    assert list(spec) == list(NAMES)
    assert spec["uav_ugv"]["blind_zeroed"] is None
    assert spec["bimanual"]["blind_zeroed"]["count"] == 10
    assert spec["bihumanoid"]["blind_zeroed"]["of"] == 18
    for name, row in TABLE.items():
        assert spec[name]["horizon"] == row["horizon"]
        assert (spec[name]["obs_sender"], spec[name]["obs_receiver"]) == row["obs"]
        assert (spec[name]["act_sender"], spec[name]["act_receiver"]) == row["act"]
        assert spec[name]["control_hz"] == pytest.approx(40.0)
        assert spec[name]["step_cost"] == 0.004
    assert spec["bihumanoid"]["lift_above_start"] and not spec["bimanual"]["lift_above_start"]
    # the paper's partial arena is the bimanual arena with non-backdrivable arms, nothing else
    legacy, partial = spec["bimanual"], spec["bimanual_pc"]
    assert (legacy["backdrive"], partial["backdrive"]) == (1.0, 0.0)
    assert set(partial) == set(legacy)
    assert {k: v for k, v in partial.items() if k != "backdrive"} == {
        k: v for k, v in legacy.items() if k != "backdrive"
    }
