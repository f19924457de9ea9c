"""Tests of the sweep runner's adapter to the trainer (with a stand-in session)."""

from __future__ import annotations

from pathlib import Path

import pytest

from empirics.experiments import runner
from empirics.experiments.ledger import Ledger
from empirics.experiments.specs import PARTIAL, SPECS


def _record(job, **extra):
    return dict(
        spec=job.spec,
        arena=job.arena,
        condition=job.condition,
        seed=job.seed,
        steps=job.steps,
        success=0.5,
        config_hash="h",
        code_version="t",
        device="cpu",
        wall_s=1.0,
        **extra,
    )


class FakeSession:
    """Records how it was built; trains in ``budget`` calls; finishes with one record/seed."""

    made: list = []

    def __init__(
        self, config, seeds, *, spec, label, checkpoint_dir, chunk, warm_start, warm_fresh,
        device_name, pack=None,
    ):  # fmt: skip
        self.config, self.seeds, self.spec, self.label = config, seeds, spec, label
        self.warm_start, self.warm_fresh, self.pack = warm_start, warm_fresh, pack
        FakeSession.made.append(self)

    def train(self, max_wall_s=None, progress=None):
        return max_wall_s is None or max_wall_s > 50

    def finish(self):
        jobs = [(self.spec, self.label, self.config, self.seeds)]
        jobs += [(p.spec, p.label, p.config, p.seeds) for p in self.pack or ()]
        return [
            dict(
                spec=spec,
                arena=config.arena,
                condition=label,
                seed=s,
                steps=config.total_steps,
                success=0.7,
                config_hash="x",
                code_version="t",
                device="fake",
                wall_s=2.0,
            )
            for spec, label, config, seeds in jobs
            for s in seeds
        ]


@pytest.fixture(autouse=True)
def _reset():
    FakeSession.made = []


class _Cfg:
    def __init__(self, **kw):
        self.__dict__.update(kw)


@pytest.fixture(autouse=True)
def _no_jax(monkeypatch):
    monkeypatch.setattr(
        runner,
        "train_config",
        lambda job, overrides=None: _Cfg(
            arena=job.arena,
            total_steps=job.steps,
            critic=dict(job.trainer).get("critic", "ippo"),
            overrides=dict(overrides or {}),
        ),
    )


def test_chunk_trains_and_records(tmp_path):
    """A chunk becomes one session over its seeds; its records land in the ledger."""
    led = Ledger(tmp_path / "l.jsonl")
    jobs = SPECS["mappo"].jobs()[:5]
    status = runner.run_chunk(jobs, led, session_factory=FakeSession, progress=None)
    assert status == runner.EXIT_DONE
    (s,) = FakeSession.made
    assert s.seeds == [0, 1, 2, 3, 4] and s.spec == "mappo" and s.config.critic == "mappo"
    assert all(led.has(j.key) for j in jobs)
    assert runner.run_chunk(jobs, led, session_factory=FakeSession) == runner.EXIT_DONE
    assert len(FakeSession.made) == 1


def test_pause_records_nothing(tmp_path):
    """A session stopped by the wall clock reports EXIT_PAUSED and appends nothing."""
    led = Ledger(tmp_path / "l.jsonl")
    jobs = SPECS["main"].jobs()[:3]
    assert runner.run_chunk(jobs, led, max_wall_s=10, session_factory=FakeSession) == 3
    assert len(led) == 0


def _finals(run_dir: Path, seeds) -> Path:
    run_dir.mkdir(parents=True, exist_ok=True)
    for s in seeds:
        (run_dir / f"final_seed{s}.npz").write_bytes(b"")
    return run_dir


def test_warm_start_found_through_source_checkpoints(tmp_path):
    """Warm-start seeds are grouped by the run dir of their engineered source records."""
    led = Ledger(tmp_path / "l.jsonl")
    eng = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL and j.condition == "engineered"]
    run_a, run_b = _finals(tmp_path / "runA", range(10)), _finals(tmp_path / "runB", range(10, 25))
    for j in eng:
        run = run_a if j.seed < 10 else run_b
        led.append(_record(j, checkpoint=f"{run}/final_seed{j.seed}.npz"))
    jobs = SPECS["warmstart"].jobs()[:15]
    status = runner.run_chunk(jobs, led, session_factory=FakeSession, finals=())
    assert status == runner.EXIT_DONE
    got = {s.warm_start: s.seeds for s in FakeSession.made}
    assert got == {run_a: list(range(10)), run_b: list(range(10, 15))}


def _engineered_source(tmp_path: Path, led: Ledger) -> Path:
    """The warm start's source on the partial arena: 25 recorded engineered seeds whose
    (empty) final parameters are in one run folder, which is returned."""
    eng = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL and j.condition == "engineered"]
    run = _finals(tmp_path / "run", range(25))
    for j in eng:
        led.append(_record(j, checkpoint=f"{run}/final_seed{j.seed}.npz"))
    return run


def test_a_specs_fresh_parts_reach_the_session(tmp_path):
    """Under warmstart_fresh_receiver every session is built with warm_fresh=("receiver",);
    under the plain warm start with none."""
    led = Ledger(tmp_path / "l.jsonl")
    _engineered_source(tmp_path, led)
    FakeSession.made.clear()
    for spec in ("warmstart_fresh_receiver", "warmstart"):
        runner.run_chunk(SPECS[spec].jobs()[:2], led, session_factory=FakeSession, finals=())
    assert [s.warm_fresh for s in FakeSession.made] == [("receiver",), ()]


def test_the_warm_start_controls_train_as_one_program_of_their_jobs(tmp_path, monkeypatch):
    """The warm start and its letters control (one source; the codebook's start is a channel
    field that sets only the first parameters) become one session: the warm start its own
    job, the letters control packed with its channel override, both from the source's
    folder; the fresh-receiver and fresh-sender controls one session whose jobs carry their
    own fresh parts. Every seed is recorded once, under its own spec."""
    monkeypatch.undo()  # the real train_config and pack_problem
    led = Ledger(tmp_path / "l.jsonl")
    run = _engineered_source(tmp_path, led)
    FakeSession.made.clear()
    pairs = (
        ("warmstart", "warmstart_letters"),
        ("warmstart_fresh_receiver", "warmstart_fresh_sender"),
    )
    for a, b in pairs:
        jobs = SPECS[a].jobs()[:2] + SPECS[b].jobs()[:2]
        assert runner.run_chunk(jobs, led, session_factory=FakeSession, finals=()) == 0
    first, second = FakeSession.made
    assert first.warm_start == second.warm_start == run
    assert (first.spec, first.warm_fresh) == ("warmstart", ())
    (letters,) = first.pack
    assert letters.spec == "warmstart_letters" and letters.warm_fresh == ()
    assert dict(letters.config.channel_overrides) == {"init_codebook": "letters"}
    assert (second.spec, second.warm_fresh) == ("warmstart_fresh_receiver", ("receiver",))
    assert [(p.spec, p.warm_fresh) for p in second.pack] == [
        ("warmstart_fresh_sender", ("sender",))
    ]
    assert len(led) == 25 + 8


def test_warm_start_falls_back_to_the_committed_folder(tmp_path):
    """A source recorded at another machine's path is found by its folder name under finals."""
    led = Ledger(tmp_path / "l.jsonl")
    eng = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL and j.condition == "engineered"]
    for j in eng:
        led.append(_record(j, checkpoint=f"/gpu-scratch/ck/main_eng_x/final_seed{j.seed}.npz"))
    committed = _finals(tmp_path / "checkpoints" / "main_eng_x", range(25))
    jobs = SPECS["warmstart"].jobs()[:3]
    groups = runner.warm_start_dirs(jobs, led, finals=[tmp_path / "checkpoints"])
    assert groups == {committed: jobs}


def test_one_warm_start_dir_per_spec_and_arena(tmp_path):
    """warm_start_dir names the single source folder of a warm-start spec's seeds, None for
    a spec without a warm start or outside the paper's, and refuses seeds from two runs."""
    led = Ledger(tmp_path / "l.jsonl")
    eng = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL and j.condition == "engineered"]
    for j in eng:
        run = "main_eng_x" if j.seed < 20 else "main_eng_y"
        led.append(_record(j, checkpoint=f"/gpu-scratch/ck/{run}/final_seed{j.seed}.npz"))
    finals = [tmp_path / "checkpoints"]
    x = _finals(tmp_path / "checkpoints" / "main_eng_x", range(25))
    assert runner.warm_start_dir("main", PARTIAL, led, finals) is None
    assert runner.warm_start_dir("my_own_spec", PARTIAL, led, finals) is None
    _finals(tmp_path / "checkpoints" / "main_eng_y", range(20, 25))
    with pytest.raises(ValueError, match="2 source runs"):
        runner.warm_start_dir("warmstart", PARTIAL, led, finals)
    led2 = Ledger(tmp_path / "l2.jsonl")
    for j in eng:
        led2.append(_record(j, checkpoint=f"/gpu-scratch/ck/main_eng_x/final_seed{j.seed}.npz"))
    assert runner.warm_start_dir("warmstart", PARTIAL, led2, finals) == x


def test_warm_start_with_absent_parameters_is_a_clear_error(tmp_path):
    """Recorded sources whose parameters are nowhere here are named, with where was looked."""
    led = Ledger(tmp_path / "l.jsonl")
    eng = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL and j.condition == "engineered"]
    for j in eng:
        led.append(_record(j, checkpoint=f"/gpu-scratch/ck/main_eng_x/final_seed{j.seed}.npz"))
    _finals(tmp_path / "checkpoints" / "main_eng_x", [0])  # seed 1's file is missing
    with pytest.raises(ValueError, match=r"final parameters of seeds \[1\] are not on this"):
        runner.warm_start_dirs(
            SPECS["warmstart"].jobs()[:2], led, finals=[tmp_path / "checkpoints"]
        )


def test_warm_start_without_source_is_a_clear_error(tmp_path):
    """Warm start before its source spec ran names the missing seeds."""
    led = Ledger(tmp_path / "l.jsonl")
    with pytest.raises(ValueError, match=r"no recorded checkpoint for seeds \[0, 1\]"):
        runner.run_chunk(SPECS["warmstart"].jobs()[:2], led, session_factory=FakeSession)


def _knob_jobs(condition="vq_k4", seeds=(0, 1, 2), specs=("coupling_b0", "coupling_b0p003")):
    return [j for s in specs for j in SPECS[s].jobs(seeds) if j.condition == condition]


def test_a_packed_chunk_is_one_session_of_its_jobs(tmp_path, monkeypatch):
    """A chunk of two coupling knob values is one session: the first spec's job its own, the
    second a PackedJob with that spec's TrainConfig (its backdrive), label and the seeds it
    has left (seed 0, recorded, is dropped); every job-seed is recorded under its own key, and
    a re-run trains nothing."""
    monkeypatch.undo()  # the real train_config: packing compares TrainConfigs
    from empirics.ppo.session import PackedJob

    led = Ledger(tmp_path / "l.jsonl")
    jobs = _knob_jobs()
    led.append(_record(jobs[3]))  # coupling_b0p003 seed 0
    assert runner.run_chunk(jobs, led, session_factory=FakeSession, progress=None) == 0
    (s,) = FakeSession.made
    assert (s.spec, s.label, s.seeds) == ("coupling_b0", "vq_k4", [0, 1, 2])
    assert s.config == runner.train_config(jobs[0]) and s.warm_start is None
    assert s.pack == [PackedJob(runner.train_config(jobs[3]), (1, 2), "coupling_b0p003", "vq_k4")]
    assert dict(s.pack[0].config.arena_overrides)["backdrive"] == 0.003
    assert all(led.has(j.key) for j in jobs) and len(led) == 6
    assert runner.run_chunk(jobs, led, session_factory=FakeSession) == runner.EXIT_DONE
    assert len(FakeSession.made) == 1


def test_a_packed_chunk_with_one_job_left_trains_it_alone(tmp_path, monkeypatch):
    """Where every seed of one job of a packed chunk is recorded, the other job trains in a
    session of its own (no pack), as its chunk alone would."""
    monkeypatch.undo()
    led = Ledger(tmp_path / "l.jsonl")
    jobs = _knob_jobs(seeds=(0, 1))
    led.extend([_record(j) for j in jobs[:2]])  # coupling_b0, both seeds
    assert runner.run_chunk(jobs, led, session_factory=FakeSession, progress=None) == 0
    (s,) = FakeSession.made
    assert (s.spec, s.seeds, s.pack) == ("coupling_b0p003", [0, 1], None)


def test_a_paused_packed_chunk_records_nothing(tmp_path, monkeypatch):
    """A packed session stopped by the wall clock reports EXIT_PAUSED and appends nothing; a
    re-run builds the same program (the same jobs and seeds, so the same checkpoint folder)."""
    monkeypatch.undo()
    led = Ledger(tmp_path / "l.jsonl")
    jobs = _knob_jobs()
    assert runner.run_chunk(jobs, led, max_wall_s=10, session_factory=FakeSession) == 3
    assert len(led) == 0
    assert runner.run_chunk(jobs, led, session_factory=FakeSession, progress=None) == 0
    first, second = FakeSession.made
    assert (first.config, first.seeds, first.pack) == (second.config, second.seeds, second.pack)


@pytest.mark.parametrize(
    "jobs, message",
    [
        # two conditions: the channel differs
        (lambda: _knob_jobs(specs=("coupling_b0",)) + _knob_jobs("silence", specs=("coupling_b1",)),
         "chunk coupling_b0/vq_k4+coupling_b1/silence on bimanual_pc cannot be one program: "
         "jobs packed into one program must share every training setting but the arena's "
         "fields; they differ in condition ('vq_k4' and 'silence')"),
        # backdrive 1 runs MuJoCo's own step: another program
        (lambda: _knob_jobs(specs=("coupling_b0", "coupling_b1")),
         "they differ in backdrive"),
        (lambda: SPECS["main"].jobs()[:1] + SPECS["warmstart"].jobs()[:1],
         "the jobs of one program start cold or from one warm-start source, and these start "
         "main/oracle from a cold start, warmstart/vq_k4 from main/engineered"),
    ],
)  # fmt: skip
def test_groups_that_cannot_share_a_program_are_refused(tmp_path, monkeypatch, jobs, message):
    """A chunk of several groups that differ in more than packable arena fields, or that
    do not all start alike (cold, or warm from one source), is refused with a one-line
    message before any session is built."""
    monkeypatch.undo()
    led = Ledger(tmp_path / "l.jsonl")
    with pytest.raises(ValueError) as err:
        runner.run_chunk(jobs(), led, session_factory=FakeSession)
    assert message in str(err.value) and "\n" not in str(err.value)
    assert FakeSession.made == [] and len(led) == 0


@pytest.mark.slow  # compiles a real (tiny) training program with JAX
def test_real_session_on_the_toy_arena(tmp_path, monkeypatch):
    """End to end through TrainSession: a 2-seed toy chunk trains, then warm-starts."""
    monkeypatch.undo()  # the real train_config
    from empirics.experiments.specs import Job

    tiny = dict(
        num_envs=8, rollout_len=8, update_epochs=1, num_minibatches=2, hidden=(16,), eval_episodes=4
    )
    led = Ledger(tmp_path / "l.jsonl")
    eng = [Job("main", "toy", "engineered", s, 256) for s in (0, 1)]
    status = runner.run_chunk(
        eng, led, checkpoint_dir=tmp_path / "ck", overrides=tiny, progress=None
    )
    assert status == runner.EXIT_DONE and all(led.has(j.key) for j in eng)
    warm = [
        Job("warm", "toy", "vq_k4", s, 256, trainer=(("warm_start", "main/engineered"),))
        for s in (0, 1)
    ]
    assert (
        runner.run_chunk(warm, led, checkpoint_dir=tmp_path / "ck", overrides=tiny, progress=None)
        == runner.EXIT_DONE
    )
    rec = led.get(warm[0].key)
    assert rec["warm_start"] and 0.0 <= rec["success"] <= 1.0


def _final_arrays(record) -> list:
    import numpy as np

    with np.load(record["checkpoint"]) as data:
        return [data[k] for k in sorted(data.files) if k != "__meta__"]


@pytest.mark.slow  # compiles four tiny training programs
def test_a_packed_toy_chunk_records_what_separate_chunks_record(tmp_path, monkeypatch):
    """Two toy jobs (step size 0.15 and 0.3, a packable field) x 2 seeds as one chunk: the
    chunk pauses after its first update with its state in the pack's own folder, a re-run
    resumes it there and records every job-seed; each record carries the key and
    configuration hash of its job's chunk run alone, its success, return, training curve and
    final parameters equal that run's to float tolerance, and it says ``n_jobs_program: 2``."""
    import numpy as np

    from empirics.experiments.specs import Job
    from empirics.ppo import checkpoint

    monkeypatch.undo()  # the real train_config
    tiny = dict(
        num_envs=8, rollout_len=4, update_epochs=1, num_minibatches=2, hidden=(16,), eval_episodes=8
    )
    jobs = [Job("pa", "toy", "vq_k4", s, 96) for s in (0, 1)]
    jobs += [Job("pb", "toy", "vq_k4", s, 96, arena_overrides=(("speed", 0.3),)) for s in (0, 1)]

    def run(chunk, where, **kw):
        kw = dict(checkpoint_dir=where / "ck", checkpoint_every=1, overrides=tiny, **kw)
        return runner.run_chunk(chunk, Ledger(where / "l.jsonl"), progress=None, **kw)

    assert run(jobs, tmp_path / "p", max_wall_s=0.5) == runner.EXIT_PAUSED
    (pack_dir,) = (tmp_path / "p" / "ck").iterdir()
    assert pack_dir.name.startswith("pack2_toy_vq_k4_seeds0-1_96_")
    meta = checkpoint.read_meta(pack_dir / "state.npz")
    assert meta["updates_done"] == 1 and meta["seeds"] == [0, 1, 0, 1]
    assert len(Ledger(tmp_path / "p" / "l.jsonl")) == 0
    assert run(jobs, tmp_path / "p") == runner.EXIT_DONE
    assert checkpoint.read_meta(pack_dir / "state.npz")["updates_done"] == 3  # resumed there
    for alone in (jobs[:2], jobs[2:]):
        assert run(alone, tmp_path / "s") == runner.EXIT_DONE
    got = Ledger(tmp_path / "p" / "l.jsonl").records()
    want = Ledger(tmp_path / "s" / "l.jsonl").records()
    assert [(r["spec"], r["seed"]) for r in got] == [(j.spec, j.seed) for j in jobs]
    assert [(r["spec"], r["seed"]) for r in want] == [(j.spec, j.seed) for j in jobs]
    for g, w in zip(got, want, strict=True):
        assert g["config_hash"] == w["config_hash"] and g["condition"] == w["condition"]
        assert g["n_jobs_program"] == 2 and g["n_seeds_program"] == 4
        assert "n_jobs_program" not in w and w["n_seeds_program"] == 2
        np.testing.assert_allclose(g["success"], w["success"], atol=1e-6)
        np.testing.assert_allclose(g["return"], w["return"], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(
            np.array(g["train_success_curve"]), np.array(w["train_success_curve"]), atol=1e-6
        )
        for x, y in zip(_final_arrays(g), _final_arrays(w), strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6)
        # each job's finals lie in the folder its chunk alone writes
        assert Path(g["checkpoint"]).parent.name == Path(w["checkpoint"]).parent.name
    assert not np.allclose(_final_arrays(got[0])[-1], _final_arrays(got[2])[-1])


def test_adopt_marks_the_seed_whose_parameters_are_nan(tmp_path, finished_run):
    """Adopting a finished folder gives one storable record per seed: the NaN seed is
    ``diverged`` with its return None, the other is not, both say ``adopted``."""
    got = runner.adopt_run_records(finished_run(tmp_path))
    assert [(r["seed"], r["diverged"], r["adopted"]) for r in got] == [
        (0, False, True),
        (1, True, True),
    ]
    assert got[0]["return"] == 0.25 and got[1]["return"] is None
    assert got[1]["nonfinite"] == ["return"]
    assert Ledger(tmp_path / "l.jsonl").extend(got) == 2


def test_adopt_refuses_a_folder_that_is_not_a_finished_run(tmp_path, finished_run):
    with pytest.raises(ValueError, match="no records.json"):
        runner.adopt_run_records(tmp_path)
    run = finished_run(tmp_path)
    (run / "channel_seed1.npz").unlink()
    with pytest.raises(ValueError, match="lacks channel_seed1.npz for the record of seed 1"):
        runner.adopt_run_records(run)
    (run / "records.json").write_text("[]")
    with pytest.raises(ValueError, match="non-empty list"):
        runner.adopt_run_records(run)
    (run / "records.json").write_text('[{"seed": "0"}]')
    with pytest.raises(ValueError, match="int 'seed'"):
        runner.adopt_run_records(run)


def test_spec_channel_overrides_configure_the_trained_channel(monkeypatch):
    """A spec's ``channel_overrides`` trainer option becomes the TrainConfig's channel
    overrides, so the trained channel is the one the spec names (here the letters codebook
    of ``warmstart_letters``)."""
    monkeypatch.undo()  # the real train_config
    from empirics.experiments.specs import SPECS
    from empirics.ppo.train import Trainer

    job = SPECS["warmstart_letters"].jobs()[0]
    config = runner.train_config(job, {"num_envs": 8, "rollout_len": 8, "hidden": (16,)})
    assert config.channel_overrides == (("init_codebook", "letters"),)
    assert config.arena_overrides == (("partner_blind", True),)
    assert Trainer.for_config(config).channel.init_codebook == "letters"
    plain = runner.train_config(SPECS["warmstart"].jobs()[0])
    assert plain.channel_overrides == ()


def test_module_doctests():
    """The runner's docstring examples (job groups, the recorded-meanwhile message) hold."""
    import doctest

    result = doctest.testmod(runner, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
