"""One worker per device and SLURM-array shards (``empirics.experiments.workers``,
``ratebound sweep run --devices / --shard``).

The dispatcher is checked cheaply with stand-in workers (a few lines of Python that trace
what they are handed); the slow checks run real workers that train a 4-job toy sweep on
a fake device list."""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

import pytest

from empirics.cli import main as cli_main
from empirics.experiments.ledger import Ledger
from empirics.experiments.specs import SPECS, Job
from empirics.experiments.workers import (
    WorkerSettings,
    job_from_json,
    job_to_json,
    parse_devices,
    parse_shard,
    run_workers,
    shard_jobs,
)

REPO = Path(__file__).resolve().parents[3]

# ------------------------------------------------------------------ shards and devices


def test_shards_partition_the_paper_sweep_and_spread_every_condition():
    """The N shards of every spec's jobs are disjoint, cover them all, differ in size by at
    most one, and each holds seeds of every condition of a 25-seed spec."""
    jobs = [j for spec in SPECS.values() for j in spec.jobs()]
    shards = [shard_jobs(jobs, i, 8) for i in range(8)]
    keys = [j.key for s in shards for j in s]
    assert len(keys) == len(set(keys)) == len(jobs)
    assert max(map(len, shards)) - min(map(len, shards)) <= 1
    groups = {j.group for j in SPECS["main"].jobs()}
    for s in shards:
        assert groups <= {j.group for j in s}


def test_parse_shard_takes_i_of_n_only():
    """``I/N`` with ``0 <= I < N``; anything else is refused with the flag's name."""
    assert parse_shard("0/1") == (0, 1)
    for bad in ("2/2", "-1/3", "1", "a/b", "1/0", "1/2/3"):
        with pytest.raises(ValueError, match="--shard takes I/N"):
            parse_shard(bad)


def test_parse_devices_all_and_lists():
    """``all`` is the scheduler's ``CUDA_VISIBLE_DEVICES`` where set, else the GPUs
    ``nvidia-smi`` lists; none found or a device named twice is an error."""
    assert parse_devices("all", env={}, probe=lambda: ["0", "1", "2"]) == ["0", "1", "2"]
    assert parse_devices("all", env={"CUDA_VISIBLE_DEVICES": "GPU-ab, 3"}) == ["GPU-ab", "3"]
    with pytest.raises(ValueError, match="no GPU found"):
        parse_devices("all", env={}, probe=list)
    with pytest.raises(ValueError, match="no GPU found"):
        parse_devices("all", env={"CUDA_VISIBLE_DEVICES": ""}, probe=lambda: ["0"])
    with pytest.raises(ValueError, match="names 1 more than once"):
        parse_devices("0,1,1", env={})
    with pytest.raises(ValueError, match="comma-separated"):
        parse_devices(" , ", env={})


def test_every_paper_job_travels_through_a_job_file():
    """A job comes back from its JSON equal (so its group and config hash are kept)."""
    for spec in SPECS.values():
        for job in spec.jobs()[:: max(1, spec.n_jobs // 10)]:
            back = job_from_json(json.loads(json.dumps(job_to_json(job))))
            assert back == job and back.group == job.group


def test_sweep_plan_shards_split_the_pending_jobs(tmp_path, capsys):
    """``sweep plan --shard I/2`` of one spec: the two shards' chunks hold disjoint seeds
    that together are the whole spec's."""
    (tmp_path / "l.jsonl").touch()  # an empty ledger
    got = []
    for i in (0, 1):
        args = ["sweep", "plan", "--spec", "warmstart", "--steps-per-s", "1e5", "--json"]
        assert cli_main([*args, "--ledger", str(tmp_path / "l.jsonl"), "--shard", f"{i}/2"]) == 0
        plan = json.loads(capsys.readouterr().out)
        got.append({(c["arena"], c["condition"], s) for c in plan for s in c["seeds"]})
    whole = {(j.arena, j.condition, j.seed) for j in SPECS["warmstart"].jobs()}
    assert got[0] and got[1] and not got[0] & got[1] and got[0] | got[1] == whole


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--shard", "3/2"], "--shard takes I/N with 0 <= I < N, got '3/2'"),
        (["--devices", "0,0"], "--devices names 0 more than once"),
        (
            ["--devices", "0", "--coordinator", "h:1"],
            "--devices runs one process per device; drop --coordinator",
        ),
    ],
)
def test_sweep_run_refuses_bad_flags_before_work(tmp_path, capsys, flags, message):
    """A bad shard or device list is a one-line usage error, before anything trains."""
    status = cli_main(
        [
            "sweep",
            "run",
            "--spec",
            "warmstart",
            "--steps-per-s",
            "1e5",
            "--ledger",
            str(tmp_path / "l.jsonl"),
            *flags,
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and err == [f"ratebound sweep: error: {message}"]


# ------------------------------------------------------------------ the dispatcher

#: a stand-in worker: traces (chunk seeds, device, attempt) and ends as its chunk's seed says:
#: seed 1 is killed by SIGKILL on its first attempt, seed 2 refuses (exit 2), the rest succeed
FAKE = r"""
import json, os, signal, sys, time
job = json.load(open(sys.argv[1]))
seed = job["jobs"][0]["seed"]
trace = os.environ["TRACE"]
with open(trace, "a") as fh:
    fh.write(json.dumps([seed, os.environ["CUDA_VISIBLE_DEVICES"], sys.argv[1]]) + "\n")
time.sleep(0.3)
if seed == 1 and sys.argv[1].endswith("try1.json"):
    os.kill(os.getpid(), signal.SIGKILL)
sys.exit(2 if seed == int(os.environ.get("REFUSE", -1)) else 0)
"""


def _fake(tmp_path: Path, monkeypatch, refuse: int | None = None) -> list[str]:
    script = tmp_path / "fake_worker.py"
    script.write_text(FAKE)
    monkeypatch.setenv("TRACE", str(tmp_path / "trace.jsonl"))
    if refuse is not None:
        monkeypatch.setenv("REFUSE", str(refuse))
    return [sys.executable, str(script)]


def _chunks(n: int = 4, steps: int = 256) -> list[list[Job]]:
    return [[Job("wk", "toy", "vq_k4", s, steps)] for s in range(n)]


def _trace(tmp_path: Path) -> list[list]:
    return [json.loads(x) for x in (tmp_path / "trace.jsonl").read_text().splitlines()]


def test_a_killed_workers_chunk_is_handed_out_again(tmp_path, monkeypatch):
    """Four chunks over two devices: every chunk is started once, except the one whose
    worker was killed, which is started once more (first in line) and then succeeds; both
    devices work and each worker sees only its own device."""
    settings = WorkerSettings(ledger=str(tmp_path / "l.jsonl"), checkpoint_dir=str(tmp_path))
    status, outcomes = run_workers(
        _chunks(), ["fake0", "fake1"], settings, command=_fake(tmp_path, monkeypatch),
        progress=None, poll_s=0.02,
    )  # fmt: skip
    assert status == 0
    starts = [seed for seed, _, _ in _trace(tmp_path)]
    assert sorted(starts) == [0, 1, 1, 2, 3]
    assert {dev for _, dev, _ in _trace(tmp_path)} == {"fake0", "fake1"}
    by = {(o.chunk, o.attempt): o.status for o in outcomes}
    assert by == {(0, 1): 0, (1, 1): -signal.SIGKILL, (1, 2): 0, (2, 1): 0, (3, 1): 0}


def test_refused_chunks_are_not_retried_and_attempts_are_bounded(tmp_path, monkeypatch):
    """A worker that refuses its chunk (exit 2) is not retried; with one attempt allowed the
    killed chunk is not either; the sweep then reports failure (1) after the others ran."""
    settings = WorkerSettings(ledger=str(tmp_path / "l.jsonl"), checkpoint_dir=str(tmp_path))
    status, outcomes = run_workers(
        _chunks(), ["a"], settings, command=_fake(tmp_path, monkeypatch, refuse=2),
        max_attempts=1, progress=None, poll_s=0.02,
    )  # fmt: skip
    assert status == 1
    assert [seed for seed, _, _ in _trace(tmp_path)] == [0, 1, 2, 3]
    assert [o.status for o in outcomes] == [0, -signal.SIGKILL, 2, 0]


def test_no_chunk_starts_once_the_budget_is_spent(tmp_path, monkeypatch):
    """With the wall-clock budget spent, the queued chunks are left for a re-run (exit 3)."""
    settings = WorkerSettings(ledger=str(tmp_path / "l.jsonl"), checkpoint_dir=str(tmp_path))
    lines: list[str] = []
    status, outcomes = run_workers(
        _chunks(), ["a"], settings, command=_fake(tmp_path, monkeypatch), max_wall_s=0.2,
        progress=lines.append, poll_s=0.02,
    )  # fmt: skip
    assert status == 3 and [o.chunk for o in outcomes] == [0]
    assert any("3 chunk(s) left for a re-run" in line for line in lines)


# ------------------------------------------------------------------ real workers

TINY = (
    ("num_envs", 8), ("rollout_len", 8), ("update_epochs", 1), ("num_minibatches", 2),
    ("hidden", (16,)), ("eval_episodes", 4),
)  # fmt: skip


def _real(tmp_path: Path, monkeypatch) -> WorkerSettings:
    monkeypatch.setenv("JAX_PLATFORMS", "cpu")
    monkeypatch.setenv("XLA_FLAGS", "")
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", str(tmp_path / "jax-cache"))
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    return WorkerSettings(
        ledger=str(tmp_path / "ledger.jsonl"),
        checkpoint_dir=str(tmp_path / "ck"),
        checkpoint_every=1,
        overrides=TINY,
    )


def _one_record_per_job(ledger: Path, chunks) -> None:
    records = Ledger(ledger, must_exist=True).records()  # reads cleanly: a valid ledger
    keys = [tuple(r[k] for k in ("spec", "arena", "condition", "seed", "steps")) for r in records]
    assert sorted(keys) == sorted(tuple(j.key) for c in chunks for j in c)


@pytest.mark.slow  # four toy trainings in two worker processes
def test_two_workers_train_a_four_job_sweep_each_job_once(tmp_path, monkeypatch):
    """Two workers on a fake device list train the 4 jobs, each exactly once (one start
    each), both devices working; the ledger holds one record per job."""
    settings = _real(tmp_path, monkeypatch)
    chunks = _chunks()
    status, outcomes = run_workers(chunks, ["0", "1"], settings, progress=None)
    assert status == 0, [o for o in outcomes]
    assert sorted(o.chunk for o in outcomes) == [0, 1, 2, 3]
    assert all(o.status == 0 and o.attempt == 1 for o in outcomes)
    assert {o.device for o in outcomes} == {"0", "1"}
    _one_record_per_job(Path(settings.ledger), chunks)


@pytest.mark.slow  # toy trainings in worker processes, one killed mid-job, then a rerun
def test_a_worker_killed_mid_job_leaves_a_valid_ledger_and_the_rerun_finishes(
    tmp_path, monkeypatch
):
    """Killing chunk 0's worker after its first update (attempts limited to one): the other
    three are recorded, the ledger reads cleanly, and a rerun of what is pending resumes the
    killed job from its checkpoint and records it, so every job is recorded exactly once."""
    settings = _real(tmp_path, monkeypatch)
    chunks = _chunks()
    killed: list[int] = []

    def kill_mid_job(index, device, proc, log):
        if index != 0:
            return

        def watch():
            t0 = time.monotonic()
            while proc.poll() is None and time.monotonic() - t0 < 600:
                if "update 1/4" in log.read_text():
                    os.kill(proc.pid, signal.SIGKILL)
                    killed.append(proc.pid)
                    return
                time.sleep(0.1)

        threading.Thread(target=watch, daemon=True).start()

    status, _ = run_workers(
        chunks, ["0", "1"], settings, max_attempts=1, on_start=kill_mid_job, progress=None
    )
    assert status == 1 and killed
    ledger = Ledger(settings.ledger, must_exist=True)
    assert {r["seed"] for r in ledger.records()} == {1, 2, 3}
    assert list(Path(settings.checkpoint_dir).glob("wk_toy_vq_k4_seeds0_*/state.npz"))
    pending = [c for c in chunks if not all(ledger.has(j.key) for j in c)]
    assert pending == chunks[:1]
    said: list[str] = []
    status, outcomes = run_workers(pending, ["0", "1"], settings, progress=said.append)
    assert status == 0 and len(outcomes) == 1, "\n".join(said)  # a failure shows the log's tail
    _one_record_per_job(Path(settings.ledger), chunks)


def test_docstring_examples_hold():
    """The examples in ``empirics.experiments.workers``'s docstrings hold."""
    import doctest

    from empirics.experiments import workers

    result = doctest.testmod(workers, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
