"""A finished run's agents under fresh channels: the evaluated state is the warm start's own
first state, and the source's own channel re-reads the source run's held-out success."""

from __future__ import annotations

import argparse
import json

import jax
import numpy as np
import pytest

from empirics.analysis import transfer as T
from empirics.analysis import transfer_commands as TC
from empirics.ppo.session import TrainSession, warm_start_state
from empirics.ppo.train import TrainConfig, Trainer

TINY = dict(
    arena="toy", num_envs=8, rollout_len=4, update_epochs=1, num_minibatches=2,
    hidden=(16,), eval_episodes=8, total_steps=8 * 4 * 4,
)  # fmt: skip


@pytest.fixture(scope="module")
def engineered_run(tmp_path_factory):
    """A finished two-seed engineered run on the toy arena and its per-seed records."""
    root = tmp_path_factory.mktemp("transfer")
    session = TrainSession(TrainConfig(condition="engineered", **TINY), [0, 1], checkpoint_dir=root)
    assert session.train()
    records = session.finish()
    return session.run_dir, {int(r["seed"]): r for r in records}


def test_the_source_channel_rereads_the_source_runs_held_out_success(engineered_run):
    """Evaluating the final agents with their own (parameter-free) channel on the seed's own
    held-out episodes gives exactly the success and return the run recorded."""
    run_dir, records = engineered_run
    got = T.transfer_success(run_dir, [0, 1], [T.Target("own", "engineered")])
    for seed, rec in records.items():
        assert got["own"][seed]["success"] == pytest.approx(rec["success"], abs=1e-7)
        assert got["own"][seed]["return"] == pytest.approx(rec["return"], rel=1e-5, abs=1e-6)


def test_the_evaluated_state_is_the_warm_starts_first_state(engineered_run, tmp_path):
    """warm_start_state is what a warm-started session starts from: the inherited agents,
    the codebook its own seed key draws, and a letters target's codebook the one-hot letters."""
    run_dir, _ = engineered_run
    config = TrainConfig(condition="vq_k4", **TINY)
    session = TrainSession(config, [0, 1], checkpoint_dir=tmp_path, warm_start=run_dir)
    session.load_or_init()
    state = warm_start_state(Trainer.for_config(config), run_dir, [0, 1])
    for a, b in zip(jax.tree_util.tree_leaves(session.state), jax.tree_util.tree_leaves(state)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    letters = T.target_config(config, T.parse_target("l=vq_k4:init_codebook=letters"))
    book = warm_start_state(Trainer.for_config(letters), run_dir, [0, 1]).params["channel"]
    np.testing.assert_array_equal(np.asarray(book["codebook"])[1], np.eye(4, 8))


def test_targets_keep_the_source_configuration_but_the_channel():
    source = TrainConfig(condition="engineered", arena_overrides=(("horizon", 9),), **TINY)
    got = T.target_config(source, T.Target("x", "vq_k2", (("beta", 0.5),)), eval_episodes=3)
    assert (got.condition, got.channel_overrides, got.eval_episodes) == (
        "vq_k2", (("beta", 0.5),), 3)  # fmt: skip
    assert got.arena_overrides == source.arena_overrides and got.hidden == source.hidden


@pytest.mark.parametrize(
    "text, message",
    [("=vq_k4", "not LABEL=CONDITION"), ("a=vq_k4:beta", "not FIELD=VALUE")],
)
def test_malformed_targets_are_refused(text, message):
    with pytest.raises(ValueError, match=message):
        T.parse_target(text)


def test_bad_input_to_the_command_is_a_clear_error(engineered_run, tmp_path, capsys):
    """A missing run, a missing seed and a repeated label each exit 2 and say which."""
    run_dir, _ = engineered_run
    parser = argparse.ArgumentParser()
    TC.configure_cli(parser)
    cases = [
        (["--run-dir", str(tmp_path / "none")], "no run directory"),
        (["--run-dir", str(run_dir), "--seeds", "0-2"], "no final_seed2.npz"),
        (["--run-dir", str(run_dir), "--target", "a=silence", "--target", "a=vq_k4"],
         "labels repeat"),
        (["--run-dir", str(run_dir), "--seeds", "0,0"], "distinct"),
    ]  # fmt: skip
    for argv, message in cases:
        assert TC.run_cli(parser.parse_args(argv)) == 2
        assert message in capsys.readouterr().err


def test_json_output_carries_every_seed_and_target(engineered_run, capsys):
    run_dir, records = engineered_run
    parser = argparse.ArgumentParser()
    TC.configure_cli(parser)
    args = parser.parse_args(["--run-dir", str(run_dir), "--json", "--target", "s=silence"])
    assert TC.run_cli(args) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["source"]["config"]["condition"] == "engineered"
    assert sorted(doc["per_seed"]["s"]) == ["0", "1"]
    assert all(0.0 <= v["success"] <= 1.0 for v in doc["per_seed"]["s"].values())


def test_the_command_passes_its_program_to_the_cpu_hang_guard(engineered_run, monkeypatch):
    """Every seed's held-out episodes run in one program, so the guard sees seeds x episodes
    (the run's own count unless --eval-episodes), with the --all-cores override."""
    from empirics import host_cores

    run_dir, _ = engineered_run
    guarded = []
    monkeypatch.setattr(host_cores, "avoid_cpu_hang", lambda *a: guarded.append(a))
    parser = argparse.ArgumentParser()
    TC.configure_cli(parser)
    base = ["--run-dir", str(run_dir), "--target", "s=silence"]
    assert TC.run_cli(parser.parse_args(base)) == 0
    assert TC.run_cli(parser.parse_args(base + ["--eval-episodes", "5", "--all-cores"])) == 0
    assert guarded == [("transfer", "toy", 2 * 8, False), ("transfer", "toy", 2 * 5, True)]
