"""Several jobs in one program (empirics.ppo.packing, TrainSession's pack, ratebound train
--pack): which jobs pack, the per-seed arena parameters, and a packed run's records equal to
the separate runs' records seed by seed."""

from __future__ import annotations

import argparse
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics.arenas.toy import ToySignalling, default_config
from empirics.experiments.ledger import Ledger
from empirics.ppo import checkpoint, packing
from empirics.ppo import commands as train_commands
from empirics.ppo.session import PackedJob, TrainSession
from empirics.ppo.train import TrainConfig, load_arena

TINY = dict(
    arena="toy",
    condition="vq_k4",
    num_envs=8,
    rollout_len=4,
    update_epochs=1,
    num_minibatches=2,
    hidden=(16,),
    eval_episodes=8,
    total_steps=8 * 4 * 3,
)


def tiny(**arena) -> TrainConfig:
    return TrainConfig(arena_overrides=tuple(sorted(arena.items())), **TINY)


# ------------------------------------------------------------------------ which jobs pack
def test_jobs_differing_in_packable_fields_pack():
    """Toy jobs that differ in step size and step cost (both declared packable) pack, and only
    the fields that differ are carried."""
    a, b = tiny(speed=0.15), tiny(speed=0.25, step_cost=0.01)
    assert packing.pack_problem([a, b]) is None
    arenas = [packing.arena_config("toy", c.arena_overrides) for c in (a, b)]
    assert packing.varying_fields(arenas) == ("speed", "step_cost")


@pytest.mark.parametrize(
    "other, message",
    [
        (tiny(horizon=8), "they differ in horizon"),  # a loop length: not packable
        (TrainConfig(**{**TINY, "num_envs": 16}), "they differ in num_envs"),
        (TrainConfig(**{**TINY, "condition": "silence"}), "they differ in condition"),
    ],
)
def test_jobs_differing_in_anything_else_are_refused(other, message):
    """A trainer setting, the channel or a non-packable arena field that differs is refused
    with a message naming it."""
    problem = packing.pack_problem([tiny(), other])
    assert problem is not None and message in problem


def test_bimanual_backdrive_packs_only_below_one():
    """The bimanual arenas' backdrive packs between values below 1; beta = 1 (MJX's own step,
    another program) packs with no beta < 1. Checked on the configurations alone (no model
    is built)."""
    pc = lambda **kw: TrainConfig(arena="bimanual_pc", arena_overrides=tuple(kw.items()))  # noqa: E731
    assert packing.pack_problem([pc(), pc(backdrive=0.05), pc(backdrive=0.2)]) is None
    problem = packing.pack_problem([pc(backdrive=0.5), pc(backdrive=1.0)])
    assert (
        problem is not None and "at backdrive=1.0" in problem and "differ in backdrive" in problem
    )


# ------------------------------------------------------------------------ parameters
def test_arena_parameters_are_stacked_per_seed_and_bound():
    """Each seed carries its job's values, jobs in order; the bound arena's configuration
    holds them, and a bound toy arena steps exactly as the arena built with that value."""
    arenas = [load_arena("toy", speed=v) for v in (0.15, 0.3)]
    per_job = [packing.arena_params(a, ("speed",)) for a in arenas]
    stacked = packing.stack_params(per_job, [2, 3])
    np.testing.assert_array_equal(stacked["speed"]["value"], np.float32([0.15] * 2 + [0.3] * 3))
    assert packing.bind(arenas[0], {}) is arenas[0]
    base = ToySignalling(default_config())
    bound = packing.bind(base, per_job[1])
    assert base.config.speed == 0.15  # the arena bound to is untouched
    state = arenas[1].reset(jax.random.PRNGKey(0))
    act = {"sender": jnp.zeros(1), "receiver": jnp.array([0.7, -0.4])}
    got, want = bound.step(state, act), arenas[1].step(state, act)
    np.testing.assert_array_equal(np.asarray(got.pipeline_state), np.asarray(want.pipeline_state))
    assert not np.array_equal(
        np.asarray(base.step(state, act).pipeline_state), np.asarray(want.pipeline_state)
    )


def test_a_packed_session_names_each_job_as_alone(tmp_path):
    """A packed session's jobs carry the configuration hash and run folder their sessions
    alone have; the program's state lives in a folder of its own; jobs recording under one
    ledger key are refused."""
    a, b = tiny(), tiny(speed=0.3)
    packed = TrainSession(
        a, [0, 1], spec="sa", checkpoint_dir=tmp_path, pack=[PackedJob(b, (0, 1), "sb")]
    )
    alone = [
        TrainSession(a, [0, 1], spec="sa", checkpoint_dir=tmp_path),
        TrainSession(b, [0, 1], spec="sb", checkpoint_dir=tmp_path),
    ]
    assert [j.config_hash for j in packed.jobs] == [s.config_hash for s in alone]
    assert packed.record_dirs() == [s.run_dir for s in alone]
    assert packed.run_dir not in packed.record_dirs() and packed.packed_fields == ("speed",)
    assert packed.program_seeds == [0, 1, 0, 1]
    with pytest.raises(ValueError, match="one ledger key"):
        TrainSession(a, [0], spec="s", checkpoint_dir=tmp_path, pack=[PackedJob(b, (0,), "s")])
    with pytest.raises(ValueError, match="differ in horizon"):
        TrainSession(a, [0], checkpoint_dir=tmp_path, pack=[PackedJob(tiny(horizon=8), (0,), "x")])


# ------------------------------------------------------------------------ the command line
def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser()
    train_commands.configure_cli(parser)
    return parser


def _argv(tmp_path, *extra: str) -> list[str]:
    return [
        "--arena", "toy", "--condition", "vq_k4", "--seeds", "2", "--steps", "96",
        "--num-envs", "8", "--rollout-len", "4", "--epochs", "1", "--minibatches", "2",
        "--hidden", "16", "--eval-episodes", "8", "--checkpoint-every", "3",
        "--checkpoint-dir", str(tmp_path / "ck"), "--ledger", str(tmp_path / "l.jsonl"),
        *extra,
    ]  # fmt: skip


@pytest.mark.parametrize(
    "extra, message",
    [
        (("--spec", "pa", "--pack", "pa:speed=0.3"), "one ledger key"),
        (("--spec", "pa", "--pack", "pb:horizon=8"), "differ in horizon"),
        (("--spec", "pa", "--pack", "pb:nosuch=1"), "unknown config field"),
        (("--spec", "pa", "--pack", "main"), "--pack main: spec 'main' trains the arenas"),
        (("--spec", "pa", "--pack", "pb", "--warm-start", "d"), "--warm-start d: no such folder"),
    ],
)
def test_train_refuses_a_bad_pack_before_any_work(tmp_path, capsys, extra, message):
    """A pack that cannot be one program (a shared ledger key, a non-packable difference, an
    unknown field, a paper spec's contradiction, a warm start) is one line on stderr, exit 2,
    and nothing is trained or written."""
    assert train_commands.run_cli(_parser().parse_args(_argv(tmp_path, *extra))) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ratebound train: error:") and message in err[0]
    assert not (tmp_path / "ck").exists() and not (tmp_path / "l.jsonl").exists()


def test_pack_syntax_is_a_usage_error(capsys):
    """``--pack`` with no spec or a malformed F=V exits 2 at parsing."""
    for bad in (":speed=0.2", "pb:speed"):
        with pytest.raises(SystemExit) as stop:
            _parser().parse_args(["--arena", "toy", "--condition", "c", "--seeds", "1",
                                  "--steps", "1", "--pack", bad])  # fmt: skip
        assert stop.value.code == 2
    assert "--pack" in capsys.readouterr().err


def _finals(record: dict) -> list[np.ndarray]:
    with np.load(record["checkpoint"]) as data:
        return [data[k] for k in sorted(data.files) if k != "__meta__"]


@pytest.mark.slow
def test_packed_records_equal_separate_runs_seed_by_seed(tmp_path, capsys):
    """`ratebound train --pack` trains two toy jobs (step size 0.15 and 0.3) x 2 seeds in one
    program; every job-seed's record carries the key and configuration hash of the job run
    alone, its success, return, training curve and final parameters equal that run's to float
    tolerance, it says ``n_jobs_program: 2``, and a re-run finds everything recorded."""
    packed = _argv(tmp_path / "p", "--spec", "pa", "--pack", "pb:speed=0.3")
    assert train_commands.run_cli(_parser().parse_args(packed)) == 0
    assert "x 2 jobs" in capsys.readouterr().out
    got = Ledger(tmp_path / "p" / "l.jsonl").records()
    want = []
    for extra in (("--spec", "pa"), ("--spec", "pb", "--arena-set", "speed=0.3")):
        assert train_commands.run_cli(_parser().parse_args(_argv(tmp_path / "s", *extra))) == 0
    want = Ledger(tmp_path / "s" / "l.jsonl").records()
    assert [(r["spec"], r["seed"]) for r in got] == [("pa", 0), ("pa", 1), ("pb", 0), ("pb", 1)]
    assert [(r["spec"], r["seed"]) for r in got] == [(r["spec"], r["seed"]) for r in want]
    for g, w in zip(got, want):
        assert g["config_hash"] == w["config_hash"] and g["condition"] == w["condition"]
        assert g["n_jobs_program"] == 2 and g["n_seeds_program"] == 4
        assert "n_jobs_program" not in w and w["n_seeds_program"] == 2
        np.testing.assert_allclose(g["success"], w["success"], atol=1e-6)
        np.testing.assert_allclose(g["return"], w["return"], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(
            np.array(g["train_success_curve"]), np.array(w["train_success_curve"]), atol=1e-6
        )
        for x, y in zip(_finals(g), _finals(w), strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6)
        meta = checkpoint.read_meta(g["checkpoint"])
        assert meta["config_hash"] == w["config_hash"] and meta["seeds"] == [0, 1]
    # the two jobs differ: the packed program did not train one job twice
    assert not np.allclose(_finals(got[0])[-1], _finals(got[2])[-1])
    for r in got:  # each job's folder holds its own records, as alone
        on_disk = json.loads((tmp_path / "p" / "ck" / r["checkpoint"].split("/")[-2] /
                              "records.json").read_text())  # fmt: skip
        assert {d["spec"] for d in on_disk} == {r["spec"]}
    assert train_commands.run_cli(_parser().parse_args(packed)) == 0
    assert "nothing to do" in capsys.readouterr().out


@pytest.mark.slow
def test_a_packed_run_resumes_from_its_checkpoint(tmp_path):
    """A packed session stopped after one chunk and resumed by a new session on the same
    folder ends with the parameters and records of the uninterrupted packed run; its
    checkpoint carries the seeds' arena parameters and lives in the pack's folder."""
    a, b = tiny(), tiny(speed=0.3)

    def session(where):
        return TrainSession(
            a, [0, 1], spec="sa", checkpoint_dir=where, chunk=1,
            pack=[PackedJob(b, (0, 1), "sb")],
        )  # fmt: skip

    whole = session(tmp_path / "whole")
    assert whole.train()
    first = session(tmp_path / "split")
    assert not first.train(max_updates=1)
    meta = checkpoint.read_meta(first.run_dir / "state.npz")
    assert meta["seeds"] == [0, 1, 0, 1] and [j["spec"] for j in meta["pack"]] == ["sa", "sb"]
    resumed = session(tmp_path / "split")
    assert resumed.train() and resumed.updates_done == a.num_updates
    np.testing.assert_array_equal(
        resumed.state.arena_params["speed"]["value"], np.float32([0.15, 0.15, 0.3, 0.3])
    )
    for x, y in zip(
        jax.tree_util.tree_leaves(whole.state.params),
        jax.tree_util.tree_leaves(resumed.state.params),
        strict=True,
    ):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
    got, want = resumed.finish(), whole.finish()
    assert [(r["spec"], r["seed"], r["return"]) for r in got] == [
        (r["spec"], r["seed"], r["return"]) for r in want
    ]


def test_module_doctests():
    """The packing module's docstring examples (packable and varying fields, how a session of
    several jobs is built) hold."""
    import doctest

    result = doctest.testmod(packing)
    assert result.attempted > 0 and result.failed == 0


# ------------------------------------------------------------------------ warm starts
def _leaves(tree) -> list[np.ndarray]:
    return [np.asarray(x) for x in jax.tree_util.tree_leaves(tree)]


def _assert_starts_as_alone(packed: TrainSession, alone: list[TrainSession]) -> None:
    """Each job's seeds of ``packed`` begin from the parameters of its session ``alone``,
    bit for bit (jobs in order, the same number of seeds each)."""
    packed.load_or_init()
    n = len(packed.seeds)
    for i, s in enumerate(alone):
        s.load_or_init()
        mine = jax.tree.map(lambda x, i=i: x[n * i : n * (i + 1)], packed.state.params)
        for x, y in zip(_leaves(mine), _leaves(s.state.params), strict=True):
            np.testing.assert_array_equal(x, y)


def test_a_cold_job_whose_codebook_starts_elsewhere_starts_as_alone(tmp_path):
    """Two cold jobs that differ only in where the codebook starts share a program; each
    seed's first parameters are its session's alone (the letters job's codebook at the
    one-hot letters, the other's from its key), bit for bit."""
    letters = TrainConfig(channel_overrides=(("init_codebook", "letters"),), **TINY)
    packed = TrainSession(
        tiny(), [0, 1], spec="sa", checkpoint_dir=tmp_path, pack=[PackedJob(letters, (0, 1), "sb")]
    )
    alone = [
        TrainSession(config, [0, 1], spec=spec, checkpoint_dir=tmp_path / "alone")
        for config, spec in ((tiny(), "sa"), (letters, "sb"))
    ]
    _assert_starts_as_alone(packed, alone)
    book = np.asarray(packed.state.params["channel"]["codebook"])
    np.testing.assert_array_equal(book[2], np.eye(*book.shape[1:], dtype=np.float32))
    assert not np.allclose(book[0], book[2])


@pytest.mark.slow
def test_packed_warm_starts_equal_separate_runs_seed_by_seed(tmp_path):
    """Three warm-start jobs from one source share one program: the warm start itself, one
    that takes the receiver fresh, one whose codebook starts at the engineered letters (a
    channel field that sets only the first parameters). Each job's first state is the one its
    session alone begins from; its records carry its own hash, ``warm_fresh`` and success,
    and its final parameters equal the separate run's to float tolerance."""
    source = TrainSession(tiny(), [0, 1], spec="src", checkpoint_dir=tmp_path / "src")
    assert source.train()
    source.finish()
    src = source.run_dir
    letters = TrainConfig(channel_overrides=(("init_codebook", "letters"),), **TINY)
    jobs = [
        ("wa", tiny(), ()),
        ("wb", tiny(), ("receiver",)),
        ("wc", letters, ()),
    ]
    assert packing.pack_problem([c for _, c, _ in jobs]) is None

    def alone(spec, config, fresh):
        return TrainSession(
            config, [0, 1], spec=spec, checkpoint_dir=tmp_path / "s", warm_start=src,
            warm_fresh=fresh,
        )  # fmt: skip

    (s0, c0, f0), *rest = jobs
    packed = TrainSession(
        c0, [0, 1], spec=s0, checkpoint_dir=tmp_path / "p", warm_start=src, warm_fresh=f0,
        pack=[PackedJob(c, (0, 1), sp, warm_fresh=f) for sp, c, f in rest],
    )  # fmt: skip
    separate = [alone(*j) for j in jobs]
    assert [j.config_hash for j in packed.jobs] == [s.config_hash for s in separate]
    _assert_starts_as_alone(packed, separate)
    # the letters job's codebook starts at the one-hot letters, the others' from their keys
    book = np.asarray(packed.state.params["channel"]["codebook"])
    np.testing.assert_array_equal(book[4], np.eye(*book.shape[1:], dtype=np.float32))
    assert not np.allclose(book[0], book[4])
    assert packed.train()
    got = packed.finish()
    want = []
    for s in separate:
        assert s.train()
        want.extend(s.finish())
    assert [(r["spec"], r["seed"]) for r in got] == [(r["spec"], r["seed"]) for r in want]
    for g, w in zip(got, want, strict=True):
        assert g["config_hash"] == w["config_hash"] and g["warm_start"] == str(src)
        assert g.get("warm_fresh") == w.get("warm_fresh") and g["n_jobs_program"] == 3
        np.testing.assert_allclose(g["success"], w["success"], atol=1e-6)
        np.testing.assert_allclose(g["return"], w["return"], rtol=1e-5, atol=1e-6)
        for x, y in zip(_finals(g), _finals(w), strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6)
    assert got[2]["warm_fresh"] == ["receiver"] and "warm_fresh" not in got[0]


def test_a_warm_start_packed_with_a_cold_start_is_refused_before_any_work(tmp_path, capsys):
    """A program has one first-state rule: the warm start packed with the main spec's cold
    start is one line on stderr naming the cold spec, exit 2, nothing written."""
    argv = [
        "--arena", "bimanual_pc", "--condition", "vq_k4", "--seeds", "1", "--steps", "96",
        "--spec", "warmstart", "--pack", "main", "--warm-start", str(tmp_path / "src"),
        "--checkpoint-dir", str(tmp_path / "ck"), "--ledger", str(tmp_path / "l.jsonl"),
    ]  # fmt: skip
    assert train_commands.run_cli(_parser().parse_args(argv)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--pack main: spec 'main' is not a warm start" in err[0]
    assert not (tmp_path / "ck").exists() and not (tmp_path / "l.jsonl").exists()
