"""`ratebound train` under a paper spec: the spec's settings are applied or the run refused."""

from __future__ import annotations

import argparse

import pytest

from empirics.experiments.specs import LEGACY_PARTIAL, PARTIAL
from empirics.ppo import commands


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    commands.configure_cli(parser)
    return parser.parse_args(["--seeds", "1", "--steps", "16384", *argv])


def test_open_channel_spec_turns_the_blind_mask_off():
    """Under `open_channel` the arena override comes from the spec, so a run cannot be
    recorded there with the receiver still blind; the critic defaults to the spec's."""
    args = _args("--arena", PARTIAL, "--condition", "silence", "--spec", "open_channel")
    assert commands.apply_spec(args) is None
    config = commands.config_from_args(args)
    assert config.arena_overrides == (("partner_blind", False),) and config.critic == "ippo"


def test_spec_settings_merge_with_other_overrides():
    args = _args(
        "--arena", PARTIAL, "--condition", "vq_k4", "--spec", "mappo",
        "--arena-set", "horizon=60",
    )  # fmt: skip
    assert commands.apply_spec(args) is None
    config = commands.config_from_args(args)
    assert dict(config.arena_overrides) == {"partner_blind": True, "horizon": 60}
    assert config.critic == "mappo"


def test_spec_channel_overrides_reach_the_config():
    """Under warmstart_letters the channel's codebook initialisation comes from the spec."""
    args = _args(
        "--arena", PARTIAL, "--condition", "vq_k4", "--spec", "warmstart_letters",
        "--warm-start", "d",
    )  # fmt: skip
    assert commands.apply_spec(args) is None
    config = commands.config_from_args(args)
    assert config.channel_overrides == (("init_codebook", "letters"),)


@pytest.mark.parametrize(
    "argv, message",
    [
        (("--arena", "toy", "--condition", "vq_k4"), "trains the arenas"),
        # the earlier construction of the partial arena is no paper spec's arena
        (("--arena", LEGACY_PARTIAL, "--condition", "vq_k4", "--spec", "main"),
         f"trains the arenas ['uav_ugv', '{PARTIAL}', 'bihumanoid'], not '{LEGACY_PARTIAL}'"),
        (("--arena", "uav_ugv", "--condition", "vq_k4", "--spec", "baselines"), "reads 'vq_k4'"),
        (
            ("--arena", PARTIAL, "--condition", "silence", "--spec", "open_channel",
             "--arena-set", "partner_blind=true"),
            "sets partner_blind=false",
        ),
        (("--arena", PARTIAL, "--condition", "vq_k4", "--spec", "mappo", "--critic", "ippo"),
         "mappo critic"),
        (("--arena", PARTIAL, "--condition", "vq_k4", "--spec", "warmstart"), "--warm-start"),
        (("--arena", PARTIAL, "--condition", "vq_k4", "--warm-start", "d"), "not a warm start"),
        (
            ("--arena", PARTIAL, "--condition", "vq_k4", "--spec", "warmstart_letters",
             "--warm-start", "d", "--channel-set", "init_codebook=normal"),
            "sets the channel's init_codebook=\"letters\"",
        ),
        (
            ("--arena", PARTIAL, "--condition", "vq_k4", "--spec", "warmstart",
             "--warm-start", "d", "--warm-fresh", "log_std"),
            "takes [] fresh in its warm start; got --warm-fresh log_std",
        ),
        # es_<spec> is where ES runs are recorded: a PPO run named so would share their keys
        (("--arena", PARTIAL, "--condition", "vq_k4", "--spec", "es_main"),
         "train spec 'main' with --learner es"),
    ],
)  # fmt: skip
def test_runs_that_contradict_their_spec_are_refused(argv, message, capsys):
    """A contradiction is a clear error (exit 2) before anything is trained or recorded."""
    args = _args(*argv)
    assert message in commands.apply_spec(args)
    assert commands.run_cli(args) == 2
    assert message in capsys.readouterr().err


def test_a_packed_job_named_like_an_es_spec_is_refused(capsys):
    """--pack es_<name> is refused like --spec es_<name>, naming the packed job, before any
    compile."""
    args = _args("--arena", "toy", "--condition", "vq_k4", "--spec", "probe",
                 "--pack", "es_probe")  # fmt: skip
    assert commands.run_cli(args) == 2
    err = capsys.readouterr().err
    assert "--pack es_probe: spec 'es_probe': names beginning es_ are the ledger specs" in err


def test_free_form_specs_are_left_alone():
    """A spec name outside the paper's (a CPU check) takes any arena; the critic is IPPO."""
    args = _args("--arena", "toy", "--condition", "vq_k4", "--spec", "cpu_check")
    assert commands.apply_spec(args) is None
    assert args.critic == "ippo" and args.arena_set == []


def test_warm_fresh_needs_a_warm_start_and_known_parts(capsys):
    """A fresh part without a warm start is refused before training; an unknown part is an
    argparse error that lists the known ones."""
    args = _args(
        "--arena", "toy", "--condition", "vq_k4", "--spec", "cpu", "--warm-fresh", "log_std"
    )
    assert commands.run_cli(args) == 2
    assert "pass --warm-start too" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        _args("--arena", "toy", "--condition", "vq_k4", "--warm-fresh", "log_std,motor")
    assert "unknown part(s) ['motor']; known: ['log_std'" in capsys.readouterr().err
    args = _args("--arena", "toy", "--condition", "vq_k4", "--warm-fresh", "log_std, critics")
    assert args.warm_fresh == ("critics", "log_std")


def test_train_says_what_it_spent_outside_the_update_chunks(tmp_path, capsys, monkeypatch):
    """A finished run prints, just before its per-seed lines, the session's seconds beyond
    the records' ``wall_s`` by phase, with the command's own setup (training stood in for:
    the session's accounting is tested in test_session)."""
    import json

    from empirics.cli import main
    from empirics.ppo.session import TrainSession

    def finish(self):
        return [{**commands.planned_record(self, s), "success": 0.5} for s in self.seeds]

    monkeypatch.setattr(TrainSession, "train", lambda self, **kw: True)
    monkeypatch.setattr(TrainSession, "finish", finish)
    phases = {"init": 9.6, "save": 12.4, "finish": 48.2}
    monkeypatch.setattr(TrainSession, "phase_seconds", lambda self: phases)
    argv = ["train", "--arena", "toy", "--condition", "vq_k4", "--seeds", "1", "--steps", "32"]
    argv += ["--num-envs", "4", "--rollout-len", "4", "--spec", "phases", "--no-ledger"]
    argv += ["--checkpoint-dir", str(tmp_path)]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    (i,) = [k for k, x in enumerate(lines) if x.startswith("outside the update chunks")]
    head, setup = lines[i].split(": setup ")
    assert setup.split(", ", 1)[1] == "first state 10, checkpoints 12, evaluation 48"
    assert int(head.removeprefix("outside the update chunks ").removesuffix(" s")) >= 70
    assert json.loads(lines[i + 1])["seed"] == 0


def test_check_runs_every_check_and_stops_before_training(tmp_path, capsys, monkeypatch):
    """``--check`` says what would train and exits 0 without training, recording or making a
    run folder; a program that cannot be packed is refused as the real run would be."""
    from empirics.cli import main
    from empirics.ppo.session import TrainSession

    def never(self, **kw):
        raise AssertionError("--check trained")

    monkeypatch.setattr(TrainSession, "train", never)
    ledger, ck = tmp_path / "l.jsonl", tmp_path / "ck"
    argv = ["train", "--arena", "toy", "--condition", "vq_k4", "--seeds", "2", "--steps", "64"]
    argv += ["--num-envs", "4", "--rollout-len", "4", "--spec", "probe", "--check"]
    argv += ["--ledger", str(ledger), "--checkpoint-dir", str(ck)]
    assert main(argv) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out == ["check passed: toy/vq_k4 x 64 steps: probe (free-form spec) seeds 0-1"]
    assert not ck.exists() and (not ledger.exists() or ledger.read_text() == "")
    bad = ["train", "--arena", PARTIAL, "--condition", "vq_k4", "--seeds", "1"]
    bad += ["--steps", "16384", "--spec", "coupling_b0", "--pack", "coupling_b1", "--check"]
    assert main([*bad, "--no-ledger", "--checkpoint-dir", str(ck)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "they differ in backdrive" in err[0]
