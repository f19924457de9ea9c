"""Scripted controllers: the engineered symbol, the no-channel floor, informed teams."""

from __future__ import annotations

import argparse
import dataclasses
import json

import jax
import numpy as np
import pytest

from empirics import arenas, scripted
from empirics.arenas import commands
from empirics.arenas.uav_ugv import default_config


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


def test_floor_command_within_its_interval(capsys):
    """`ratebound arena floor --json` on 96 episodes: the floor's success and its share of
    episodes reaching a second sector are within 99% Wilson intervals of the geometric
    expectation (k_max / 4, and 3/4: the first guess is wrong in three of four episodes)."""
    parser = argparse.ArgumentParser()
    commands.configure_cli(parser)
    args = parser.parse_args(["floor", "--episodes", "96", "--seed", "11", "--json"])
    assert commands.run_cli(args) == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) >= {"success", "ci95", "second_sector"}
    n = result["episodes"]
    assert n == 96 and result["sectors_reachable"] == 2
    lo, hi = result["ci95"]
    assert lo <= result["success"] <= hi
    k = round(result["success"] * n)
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


@pytest.mark.slow
def test_bench_and_render_commands(tmp_path, capsys):
    """`arena bench` reports both rates for a tiny batch; `arena render` writes PNGs
    (skipped without an OpenGL backend)."""
    parser = argparse.ArgumentParser()
    commands.configure_cli(parser)
    args = parser.parse_args(["bench", "--envs", "2", "--steps", "2", "--arena", "uav_ugv"])
    assert commands.run_cli(args) == 0
    assert "control steps/s" in capsys.readouterr().out
    try:
        import mujoco

        mujoco.Renderer(arenas.load("uav_ugv").mj_model, 32, 32).close()
    except Exception as err:  # no GL backend on this machine
        pytest.skip(f"no OpenGL backend for mujoco.Renderer: {err}")
    args = parser.parse_args(["render", "--arena", "uav_ugv", "--out", str(tmp_path)])
    assert commands.run_cli(args) == 0
    assert (tmp_path / "uav_ugv.png").stat().st_size > 1000
