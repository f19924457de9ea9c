"""Scripted controllers: the engineered symbol, the no-channel floor, informed teams."""

from __future__ import annotations

import argparse
import ctypes.util
import dataclasses
import json
import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics import arenas, scripted
from empirics.arenas import _mjx, commands
from empirics.arenas.uav_ugv import default_config
from empirics.experiments.specs import LEGACY_PARTIAL, PARTIAL


@pytest.fixture(scope="module")
def uav():
    return arenas.load("uav_ugv")


def test_engineered_symbol_names_the_hidden_variable(uav):
    """The engineered sender's symbol, read from its own observation, is the hidden sector
    and takes all four values (2 bits)."""
    symbols = set()
    for seed in range(16):
        state = uav.reset(jax.random.key(seed))
        sym = int(scripted.engineered_symbol(uav, state.obs[uav.sender]))
        assert sym == int(state.info["hidden"]) == int(uav.scripted_symbol(state))
        symbols.add(sym)
    assert symbols == {0, 1, 2, 3}


def test_expected_floor_grows_with_time():
    """The geometric floor k/4 counts the sectors reachable in the horizon: two at the
    paper's 4 s and 1.6 m/s, one when capped at one sector, all four with a long horizon."""
    cfg = default_config()
    assert scripted.expected_floor(cfg) == (0.5, 2)
    assert scripted.expected_floor(cfg, max_sectors=1) == (0.25, 1)
    assert scripted.expected_floor(dataclasses.replace(cfg, horizon=400)) == (1.0, 4)
    assert scripted.expected_floor(dataclasses.replace(cfg, ugv_speed=0.4)) == (0.0, 0)


@pytest.mark.slow  # ~20 s on the CI's CPU; the default suite keeps to ~10 min
def test_evaluate_outcomes_depend_on_the_key_alone(uav):
    """`evaluate`'s outcomes are a function of the arena, the policy, the key and the episode
    count alone: not of the chunk (96 episodes in chunks of 40, the last 16 padded, give
    exactly the outcomes of one batch of 96) and not of the programs earlier calls left in the
    cache. A fresh build's first call, the same call again on an equal arena loaded anew (its
    policy the builder's cached one, its program a cache hit), and a reused program handed
    another key all return exactly what a fresh build gives for that key; the two keys'
    outcomes differ, so a cache that returned earlier results would fail here. Policies are
    shared between equal arenas and arguments only."""
    k_a, k_b = jax.random.key(11), jax.random.key(5)
    scripted.clear_caches()
    fresh_b = scripted.evaluate(uav, scripted.floor_policy(uav), k_b, 96, chunk=40)
    env = arenas.load("uav_ugv")
    policy = scripted.floor_policy(env)
    assert policy is scripted.floor_policy(uav)
    again_b = scripted.evaluate(env, policy, k_b, 96, chunk=40)
    reused_a = scripted.evaluate(env, policy, k_a, 96, chunk=40)
    info = scripted.program_cache_info()
    assert (info.misses, info.hits) == (1, 2)
    scripted.clear_caches()
    fresh_a = scripted.evaluate(uav, scripted.floor_policy(uav), k_a, 96)
    reused_b = scripted.evaluate(uav, scripted.floor_policy(uav), k_b, 96)
    assert scripted.program_cache_info().misses == 1
    assert (
        set(fresh_a) == set(fresh_b) == {"success", "return", "length", "drop", "reached", "target"}
    )
    for name in fresh_a:
        want_a, want_b = np.asarray(fresh_a[name]), np.asarray(fresh_b[name])
        np.testing.assert_array_equal(np.asarray(reused_a[name]), want_a)
        np.testing.assert_array_equal(np.asarray(again_b[name]), want_b)
        np.testing.assert_array_equal(np.asarray(reused_b[name]), want_b)
    assert not np.array_equal(np.asarray(fresh_a["return"]), np.asarray(fresh_b["return"]))
    capped = scripted.FloorConfig(max_sectors=1)
    assert scripted.floor_policy(uav, capped) is not scripted.floor_policy(uav)
    other = arenas.load("uav_ugv", horizon=80)
    assert scripted.floor_policy(other) is not scripted.floor_policy(uav)
    with pytest.raises(ValueError, match="chunk"):
        scripted.evaluate(uav, policy, k_a, 10, chunk=0)


def test_floor_command_within_its_interval(capsys):
    """`ratebound arena floor --json` on 96 episodes: the floor's success and its share of
    episodes reaching a second sector are within 99% Wilson intervals of the geometric
    expectation (k_max / 4, and 3/4: the first guess is wrong in three of four episodes), and
    the reported ci95 is the 95% Wilson interval of the episodes' success count."""
    parser = argparse.ArgumentParser()
    commands.configure_cli(parser)
    args = parser.parse_args(["floor", "--episodes", "96", "--seed", "11", "--json"])
    assert commands.run_cli(args) == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) >= {"success", "ci95", "second_sector"}
    n = result["episodes"]
    assert n == 96 and result["sectors_reachable"] == 2
    k = round(result["success"] * n)
    assert result["ci95"] == pytest.approx(scripted.wilson_interval(k, n), abs=1e-12)
    lo, hi = scripted.wilson_interval(k, n, z=2.5758)
    assert lo <= result["expected"] <= hi, result
    lo2, hi2 = scripted.wilson_interval(round(result["second_sector"] * n), n, z=2.5758)
    assert lo2 <= 0.75 <= hi2, result


def test_floor_rejects_other_arenas_and_bad_limits(uav):
    """The floor is defined on the uncoupled arena only, with at least one sector."""
    with pytest.raises(ValueError, match="uav_ugv"):
        scripted.floor_policy(arenas.load("bimanual"))
    with pytest.raises(ValueError, match="max_sectors"):
        scripted.floor_policy(uav, scripted.FloorConfig(max_sectors=0))


def test_wilson_interval_matches_statsmodels():
    """The Wilson interval agrees with statsmodels' implementation."""
    proportion = pytest.importorskip("statsmodels.stats.proportion")
    for k, n in ((0, 10), (124, 512), (512, 512), (3, 7)):
        ours = scripted.wilson_interval(k, n)
        ref = proportion.proportion_confint(k, n, alpha=0.05, method="wilson")
        np.testing.assert_allclose(ours, ref, atol=1e-9)
    with pytest.raises(ValueError):
        scripted.wilson_interval(5, 3)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["uav_ugv", "bimanual", "bihumanoid"])
def test_informed_team_solves_each_arena(name):
    """Knowing the target (the receiver from the 2-bit symbol alone, blind where the arena
    is blind), the scripted team succeeds in at least 95% of 32 episodes without drops."""
    env = arenas.load(name)
    out = scripted.evaluate(env, scripted.informed_policy(env), jax.random.key(0), 32)
    assert np.mean(np.asarray(out["success"])) >= 0.95
    assert not np.any(np.asarray(out["drop"]))


@pytest.mark.slow
def test_single_sector_floor(uav):
    """Capped at one sector, the floor succeeds about a quarter of the time and never
    reaches a second sector."""
    floor = scripted.FloorConfig(max_sectors=1)
    out = scripted.evaluate(uav, scripted.floor_policy(uav, floor), jax.random.key(1), 128)
    k = int(np.sum(np.asarray(out["success"])))
    lo, hi = scripted.wilson_interval(k, 128, z=2.5758)
    assert lo <= 0.25 <= hi
    assert np.all(np.asarray(out["reached"]) <= 1)


#: the shared library each MUJOCO_GL backend loads (render.py defaults to osmesa)
GL_LIBRARIES = {"osmesa": "OSMesa", "egl": "EGL", "glfw": "glfw"}


@pytest.mark.slow
def test_bench_and_render_commands(tmp_path, capsys):
    """`arena bench` reports both rates for a tiny batch; `arena render`, run as its own
    process so that it picks the OpenGL backend before MuJoCo is imported, writes a PNG. Only
    a missing backend library skips the render; any other failure fails the test."""
    parser = argparse.ArgumentParser()
    commands.configure_cli(parser)
    args = parser.parse_args(["bench", "--envs", "2", "--steps", "2", "--arena", "uav_ugv"])
    assert commands.run_cli(args) == 0
    assert "control steps/s" in capsys.readouterr().out
    backend = os.environ.get("MUJOCO_GL", "osmesa")
    library = GL_LIBRARIES.get(backend)
    if library is None or ctypes.util.find_library(library) is None:
        pytest.skip(f"no {library or backend} library for MUJOCO_GL={backend}")
    cmd = [sys.executable, "-m", "empirics.cli", "arena", "render", "--arena", "uav_ugv"]
    proc = subprocess.run([*cmd, "--out", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "uav_ugv.png").stat().st_size > 1000


def _random_obs(env, key):
    """Observations of the arena's widths, uniform in [-1, 1] (no physics needed)."""
    k_s, k_r = jax.random.split(key)
    width = env.observation_size
    return {
        env.sender: jax.random.uniform(k_s, (width[env.sender],), minval=-1.0, maxval=1.0),
        env.receiver: jax.random.uniform(k_r, (width[env.receiver],), minval=-1.0, maxval=1.0),
    }


@pytest.mark.parametrize("name", ["bimanual", "bihumanoid"])
def test_follower_receiver_reads_neither_symbol_nor_blinded_coordinates(name):
    """The follower's receiver acts the same whatever the symbol and whatever the
    coordinates `partner_blind` zeroes; it does react to its own velocity."""
    env = arenas.load(name)
    init, act = scripted.follower_policy(env)
    memory = init(jax.random.key(0))
    obs = _random_obs(env, jax.random.key(1))
    base = np.asarray(act(obs, jnp.int32(0), memory)[0][env.receiver])
    for symbol in (1, 2, 3):
        np.testing.assert_array_equal(base, act(obs, jnp.int32(symbol), memory)[0][env.receiver])
    blinded = np.asarray(obs[env.receiver]).copy()
    blinded[list(env.blind_zeroed)] = 0.7
    moved = {**obs, env.receiver: jnp.asarray(blinded)}
    np.testing.assert_array_equal(base, act(moved, jnp.int32(0), memory)[0][env.receiver])
    velocity = "hand_vel" if name == "bimanual" else "base_vel"
    sl = _mjx.layout_slices(env.receiver_layout)[velocity]
    pushed = np.asarray(obs[env.receiver]).copy()
    pushed[sl] = -pushed[sl]
    pushed = {**obs, env.receiver: jnp.asarray(pushed)}
    assert not np.allclose(base[:2], act(pushed, jnp.int32(0), memory)[0][env.receiver][:2])


def test_follower_rejects_bad_gain_and_arena(uav):
    """Only the contact-rich arenas have a follower, and its gain is finite and >= 0."""
    with pytest.raises(ValueError, match="no follower for arena 'uav_ugv'"):
        scripted.follower_policy(uav)
    env = arenas.load("bimanual")
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="gain"):
            scripted.follower_policy(env, bad)


def test_follower_command_offers_every_follower_arena(capsys):
    """`arena follower --arena` takes exactly the arenas with a follower gain (the paper's
    partial arena bimanual_pc among them) and refuses any other with a usage error."""
    parser = argparse.ArgumentParser()
    commands.configure_cli(parser)
    for name in scripted.FOLLOWER_GAIN:
        assert parser.parse_args(["follower", "--arena", name]).arena == name
    assert {PARTIAL, "bihumanoid"} <= set(scripted.FOLLOWER_GAIN)
    with pytest.raises(SystemExit) as exit_:
        parser.parse_args(["follower", "--arena", "uav_ugv"])
    assert exit_.value.code == 2 and "invalid choice: 'uav_ugv'" in capsys.readouterr().err


@pytest.mark.slow
def test_follower_command_bimanual_needs_following(capsys):
    """On the earlier, backdrivable construction of the partially coupled arena without a
    channel, a receiver that follows its own hand velocity at the default gain succeeds in at
    least 90% of 16 episodes, and one that only lifts (gain 0) in at most 10%: there the
    coupling carries the target, if followed."""
    parser = argparse.ArgumentParser()
    commands.configure_cli(parser)
    args = parser.parse_args(
        [
            "follower",
            "--arena",
            LEGACY_PARTIAL,
            "--gain",
            "0",
            "--gain",
            "3",
            "--episodes",
            "16",
            "--json",
        ]
    )
    assert commands.run_cli(args) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["seed"] == 0 and record["code_version"]
    result = record["arenas"][LEGACY_PARTIAL]
    assert result["3"]["success"] >= 0.9 and result["3"]["drop"] == 0.0
    assert result["0"]["success"] <= 0.1


@pytest.mark.slow
def test_follower_solves_bihumanoid():
    """On the rigidly coupled arena a passive receiver (gain 1) without a channel succeeds in
    at least 90% of 16 episodes without drops."""
    env = arenas.load("bihumanoid")
    out = scripted.evaluate(env, scripted.follower_policy(env), jax.random.key(2), 16)
    assert np.mean(np.asarray(out["success"])) >= 0.9
    assert not np.any(np.asarray(out["drop"]))


@pytest.mark.slow  # two bimanual evaluation programs compiled
def test_listening_at_step_zero_with_the_true_target_is_the_informed_team():
    """Read at control step 0 with the oracle guess, the listening team never probes and never
    pauses: it is the informed team, episode for episode (returns and successes identical)."""
    from empirics.analysis.listening import oracle_guess

    env = arenas.load(PARTIAL)
    probe = scripted.follower_policy(env, 3.0)
    team = scripted.listening_policy(env, probe, oracle_guess, 0)
    got = scripted.evaluate(env, team, jax.random.key(3), 8)
    want = scripted.evaluate(env, scripted.informed_policy(env), jax.random.key(3), 8)
    for k in ("success", "return", "length", "drop"):
        np.testing.assert_array_equal(np.asarray(got[k]), np.asarray(want[k]))


def test_listening_team_probes_then_pauses_the_sender_then_acts_on_its_guess():
    """Before the read step the team is the probe; at the read the receiver's guess is fixed
    from its own observation and kept; for as many steps as it listened the sender holds still;
    the receiver then moves as the informed receiver on the guess, not on the symbol."""
    env = arenas.load(PARTIAL)
    probe = scripted.follower_policy(env, 3.0)
    init_i, informed = scripted.informed_policy(env)
    team_init, team = scripted.listening_policy(env, probe, lambda o, s: jnp.int32(2), 3)
    obs = _random_obs(env, jax.random.key(4))
    memory = team_init(jax.random.key(0))
    sym = jnp.int32(1)
    for t in range(8):
        actions, memory = team(obs, sym, memory)
        if t < 3:
            want, _ = probe[1](obs, sym, {})
        else:
            want, _ = informed(obs, jnp.int32(2), init_i(jax.random.key(0)))
        np.testing.assert_array_equal(actions[env.receiver], want[env.receiver])
        if 3 <= t < 6:
            assert not np.any(np.asarray(actions[env.sender]))
        else:
            np.testing.assert_array_equal(actions[env.sender], want[env.sender])
        assert int(memory["t"]) == t + 1 and int(memory["guess"]) == (2 if t >= 3 else 0)


def test_listening_rejects_other_arenas_and_negative_steps(uav):
    """Only the bimanual arenas have a listening team, and its read step is >= 0."""
    probe = scripted.follower_policy(arenas.load(PARTIAL))
    with pytest.raises(ValueError, match="no listening team for arena 'uav_ugv'"):
        scripted.listening_policy(uav, probe, lambda o, s: s, 2)
    with pytest.raises(ValueError, match="step must be >= 0"):
        scripted.listening_policy(arenas.load(PARTIAL), probe, lambda o, s: s, -1)


def test_the_pivot_receiver_acts_on_its_own_hand_alone():
    """The pivot team is silent: whatever the symbol and whatever the sender sees, the
    receiver's command is a function of its own observation; the sender's turns with the
    target it reads from its one-hot."""
    env = arenas.load(PARTIAL)
    _, act = scripted.pivot_policy(env, (0.0, 0.175))
    sl_s = _mjx.layout_slices(env.sender_layout)
    obs = _random_obs(env, jax.random.key(5))
    start = env.hand_start  # the sender at its start grip, so its turn does not saturate
    mine = obs[env.sender].at[sl_s["hand_pos"]].set(start[0])
    mine = mine.at[sl_s["partner_hand"]].set(start[1])
    got = []
    for k in range(4):
        o = {**obs, env.sender: mine.at[sl_s["target"]].set(jnp.eye(4)[k])}
        actions, _ = act(o, jnp.int32((k + 1) % 4), {})
        got.append(actions)
    for a in got[1:]:
        np.testing.assert_array_equal(a[env.receiver], got[0][env.receiver])
    assert len({tuple(np.asarray(a[env.sender]).round(6)) for a in got}) > 1


def test_pivot_rejects_other_arenas_bad_points_and_bad_swings(uav):
    """Only the bimanual arenas have a pivot team; its point is two finite numbers and its
    swing rate a positive number."""
    env = arenas.load(PARTIAL)
    with pytest.raises(ValueError, match="no pivot team for arena 'uav_ugv'"):
        scripted.pivot_policy(uav, (0.0, 0.0))
    with pytest.raises(ValueError, match="two finite numbers"):
        scripted.pivot_policy(env, (0.0, float("nan")))
    with pytest.raises(ValueError, match="swing rate must be finite and > 0"):
        scripted.pivot_policy(env, (0.0, 0.0), 0.0)


@pytest.mark.slow
def test_a_short_swing_keeps_the_grip_and_a_long_one_drops_the_bar():
    """On the paper's arena, with the receiver parked at (0, 0.175), the two targets whose bar
    centres lie about 25 degrees of swing from the start are reached in every episode; the two
    the geometry does not reach there are not. Parked at (0.1, 0.1), where the geometry reaches
    target 1 too after about 100 degrees of swing, the friction grip gives way first: target 1
    ends in a drop. ``evaluate``'s ``target`` is what splits the outcomes."""
    env = arenas.load(PARTIAL)
    for point, won in (((0.0, 0.175), {2, 3}), ((0.1, 0.1), {2, 3})):
        out = scripted.evaluate(env, scripted.pivot_policy(env, point), jax.random.key(6), 24)
        hit, tgt = np.asarray(out["success"]), np.asarray(out["target"])
        assert set(np.unique(tgt)) == {0, 1, 2, 3}
        assert {int(t) for t in np.unique(tgt) if hit[tgt == t].all()} == won
        assert not hit[~np.isin(tgt, list(won))].any()
    assert np.asarray(out["drop"])[tgt == 1].all()


@pytest.mark.slow  # a bimanual evaluation program compiled
def test_evaluate_names_each_episodes_target():
    """``evaluate``'s ``target`` is the episode's hidden index: on the bimanual arena it is the
    engineered symbol, which a policy keeping the symbol in its memory's ``reached`` reports."""
    env = arenas.load(PARTIAL)
    _, informed = scripted.informed_policy(env)

    def act(obs, symbol, memory):
        actions, _ = informed(obs, symbol, {})
        return actions, {"reached": symbol}

    pol = (lambda key: {"reached": jnp.int32(0)}, act)
    out = scripted.evaluate(env, pol, jax.random.key(7), 12)
    np.testing.assert_array_equal(np.asarray(out["target"]), np.asarray(out["reached"]))
    assert out["target"].dtype == jnp.int32


def test_the_tour_path_is_smooth_followable_and_passes_every_target():
    """``tour_path`` starts at the start grip, moves each axis by at most one full command per
    control step (the clipped commands can follow it), turns its heading by under 0.25 rad a
    step (no corner: a jump along the bar's axis sheds the grip), rises to within a
    centimetre of its planned height, and its bar centre passes every target of the paper's
    arena within the tolerance at radius 0.17 m, but not at 0.05 m."""
    env = arenas.load(PARTIAL)
    step_len, rise = scripted._bimanual_motion(env, scripted.TOUR_LIFT_MARGIN)
    path = scripted.tour_path(env, 0.17)
    assert path.shape == (env.horizon + 1, 3) and np.all(path[0] == 0)
    steps = np.diff(path, axis=0)
    assert np.all(np.abs(steps) <= step_len + 1e-12)
    moving = np.linalg.norm(steps[:, :2], axis=1) > 1e-6
    heading = np.unwrap(np.arctan2(steps[moving, 1], steps[moving, 0]))
    assert np.max(np.abs(np.diff(heading))) < 0.25
    assert rise - 0.01 <= path[-1, 2] <= rise + 1e-12
    tol = env.config.tolerance
    gap = np.linalg.norm(path[None, :, :2] - np.asarray(env.targets)[:, None, :], axis=-1)
    assert np.all(gap.min(axis=1) <= tol)
    small = scripted.tour_path(env, 0.05)
    gap = np.linalg.norm(small[None, :, :2] - np.asarray(env.targets)[:, None, :], axis=-1)
    assert not np.all(gap.min(axis=1) <= tol)


def test_the_tour_team_reads_nothing_but_its_own_hands_and_its_clock():
    """Whatever the symbol, the sender's one-hot and every coordinate but each agent's own
    hand position and clock, the tour team's actions are the same; they change with the
    clock, and each hand's command is the deadbeat step toward its start shifted by the
    path's point one step after its observed clock. The team keeps no memory."""
    env = arenas.load(PARTIAL)
    init, act = scripted.tour_policy(env, 0.17)
    sl = {env.sender: _mjx.layout_slices(env.sender_layout),
          env.receiver: _mjx.layout_slices(env.receiver_layout)}  # fmt: skip
    path = scripted.tour_path(env, 0.17)
    start = {env.sender: env.hand_start[0], env.receiver: env.hand_start[1]}

    def at(obs, step):  # the hands where the path has them at ``step``, the clocks at it
        out = {}
        for agent, o in obs.items():
            o = o.at[sl[agent]["hand_pos"]].set(start[agent] + jnp.asarray(path[30], jnp.float32))
            out[agent] = o.at[sl[agent]["clock"]].set(step / env.horizon)
        return out

    base = at(_random_obs(env, jax.random.key(8)), 30)
    want, memory = act(base, jnp.int32(0), init(jax.random.key(0)))
    assert memory == {}
    for seed in range(4):
        got, _ = act(at(_random_obs(env, jax.random.key(100 + seed)), 30), jnp.int32(seed), {})
        for agent in (env.sender, env.receiver):
            np.testing.assert_array_equal(np.asarray(got[agent]), np.asarray(want[agent]))
    later, _ = act(at(_random_obs(env, jax.random.key(8)), 60), jnp.int32(0), {})
    assert not np.array_equal(np.asarray(later[env.receiver]), np.asarray(want[env.receiver]))
    step_len, _ = scripted._bimanual_motion(env, scripted.TOUR_LIFT_MARGIN)
    for agent in (env.sender, env.receiver):
        aim = np.asarray(start[agent]) + path[31] - np.asarray(base[agent][sl[agent]["hand_pos"]])
        np.testing.assert_allclose(
            np.asarray(want[agent]), np.clip(aim / float(step_len), -1, 1), rtol=1e-5, atol=1e-5
        )


def test_tour_rejects_other_arenas_and_bad_loops(uav):
    """Only the bimanual arenas have a tour team; its radius is a positive number, its rise
    takes at least one step and its speed is a fraction of full command (0 holds the bar
    still, lifted)."""
    env = arenas.load(PARTIAL)
    with pytest.raises(ValueError, match="no tour team for arena 'uav_ugv'"):
        scripted.tour_policy(uav, 0.17)
    with pytest.raises(ValueError, match="tour radius must be finite and > 0"):
        scripted.tour_policy(env, float("nan"))
    with pytest.raises(ValueError, match="rise_steps must be >= 1"):
        scripted.tour_path(env, 0.17, rise_steps=0)
    with pytest.raises(ValueError, match=r"tour speed must be in \[0, 1\], got 1.5"):
        scripted.tour_policy(env, 0.17, speed=1.5)
    held = scripted.tour_path(env, 0.17, speed=0.0)  # speed 0: lifted, held still
    assert np.abs(held[:, :2]).max() < 1e-12 and held[-1, 2] > 0.1


@pytest.mark.slow  # a bimanual evaluation program compiled
def test_on_the_paper_arena_a_team_that_knows_nothing_reaches_every_target():
    """The physics claim the tour team makes: on the paper's partially coupled arena (stiff
    arms), carrying the bar along the 0.17 m loop succeeds in every one of 24 episodes, with
    every target among them and no drop, although neither agent reads the target."""
    env = arenas.load(PARTIAL)
    out = scripted.evaluate(env, scripted.tour_policy(env, 0.17), jax.random.key(9), 24)
    assert set(np.unique(np.asarray(out["target"]))) == {0, 1, 2, 3}
    assert np.asarray(out["success"]).all() and not np.asarray(out["drop"]).any()
