"""``ratebound train --learner es``: records under es_<spec> carrying the learner and its
hyperparameters, re-runs skip recorded seeds, and PPO-only or invalid settings are refused
with one line on stderr and exit status 2 before any work."""

from __future__ import annotations

import argparse

import pytest

from empirics.experiments.ledger import Ledger
from empirics.ppo import commands as train_commands

TOY = [
    "--arena", "toy", "--condition", "vq_k4", "--seeds", "2", "--steps", "320",
    "--learner", "es", "--population", "8", "--es-episodes", "2", "--hidden", "8",
    "--eval-episodes", "8", "--arena-set", "horizon=4", "--checkpoint-every", "2",
    "--spec", "test",
]  # fmt: skip


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser()
    train_commands.configure_cli(parser)
    return parser


def test_learner_defaults_to_ppo():
    """Without --learner the command trains PPO, as before."""
    args = _parser().parse_args(["--arena", "toy", "--condition", "vq_k4", "--seeds", "1",
                                 "--steps", "1"])  # fmt: skip
    assert args.learner == "ppo"


def test_train_es_appends_records_and_skips_recorded_seeds(tmp_path, capsys):
    """A toy ES run appends one record per seed under spec es_test with learner es, its
    hyperparameters and budget, writes final parameters, and a re-run skips both seeds."""
    ledger = tmp_path / "ledger.jsonl"
    argv = TOY + ["--checkpoint-dir", str(tmp_path / "ck"), "--ledger", str(ledger)]
    assert train_commands.run_cli(_parser().parse_args(argv)) == 0
    records = Ledger(ledger).records()
    assert [(r["spec"], r["seed"]) for r in records] == [("es_test", 0), ("es_test", 1)]
    rec = records[0]
    assert rec["learner"] == "es" and rec["algorithm"] == "open_es"
    assert rec["condition"] == "vq_k4" and rec["steps"] == 320 and rec["rate_bits"] == 2.0
    assert rec["population"] == 8 and rec["episodes"] == 2 and rec["generations"] == 4
    assert 0.0 <= rec["success"] <= 1.0
    assert list((tmp_path / "ck").glob("es_test_toy_vq_k4_*/final_seed1.npz"))
    out = capsys.readouterr().out
    assert "update 4/4" in out
    assert train_commands.run_cli(_parser().parse_args(argv)) == 0
    assert "nothing to do" in capsys.readouterr().out
    assert len(Ledger(ledger).records()) == 2


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--warm-start", "somewhere"], "cannot take a warm start (set by --warm-start"),
        (["--critic", "mappo"], "a critic (mappo)"),
        (["--layout", "1:1"], "a PPO layout (set by --layout"),
        (["--population", "7"], "even"),
        (["--sigma", "0"], "sigma"),
        (["--steps", "79"], "less than one generation"),
    ],
)
def test_bad_es_settings_exit_2_before_work(tmp_path, capsys, extra, words):
    """Each setting an ES run cannot take is refused with one stderr line naming it, exit 2,
    and nothing is written."""
    argv = TOY + ["--checkpoint-dir", str(tmp_path / "ck"), "--ledger", str(tmp_path / "l")]
    assert train_commands.run_cli(_parser().parse_args(argv + extra)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0] and err[0].startswith("ratebound train: error:")
    assert not (tmp_path / "ck").exists() and not (tmp_path / "l").exists()
