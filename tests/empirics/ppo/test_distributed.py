"""Training over several processes (``empirics.ppo.distributed``, ``ratebound train
--coordinator``): where the processes are read from, the agreement check, and two real
processes on the CPU joined through gloo on the loopback address.

The multi-process checks run ``ratebound train`` in fresh subprocesses without
``--xla_force_host_platform_device_count`` (CPU collectives and forced host devices are not
combined; the forced-device check is ``test_sharding.py``)."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from empirics.cli import main as cli_main
from empirics.ppo import distributed
from empirics.ppo.distributed import ProcessGroup, disagreement, process_group, slurm_coordinator

REPO = Path(__file__).resolve().parents[3]

# ------------------------------------------------------------------ where processes come from


def test_flags_win_and_one_process_is_no_group():
    """The three flags make a group (over any environment); ``--num-processes 1`` and no
    flags nor variables are a run of one process."""
    env = {"JAX_COORDINATOR_ADDRESS": "h:1", "JAX_NUM_PROCESSES": "4", "JAX_PROCESS_ID": "3"}
    assert process_group("a:5", 2, 0, env=env) == ProcessGroup("a:5", 2, 0, "flags")
    assert process_group("a:5", 1, 0, env=env) is None
    assert process_group(env={}) is None


def test_partial_flags_and_variables_are_refused():
    """A coordinator without a process count (or the reverse) names what is missing."""
    with pytest.raises(ValueError, match="--coordinator also needs --num-processes, --process-id"):
        process_group("a:5", None, None, env={})
    with pytest.raises(ValueError, match="JAX_NUM_PROCESSES, JAX_PROCESS_ID is not"):
        process_group(env={"JAX_COORDINATOR_ADDRESS": "h:1"})
    with pytest.raises(ValueError, match="must be in 0..1, got 2"):
        process_group("a:5", 2, 2, env={})
    with pytest.raises(ValueError, match="HOST:PORT"):
        process_group("nohost", 2, 0, env={})
    with pytest.raises(ValueError, match="JAX_PROCESS_ID must be an integer"):
        process_group(
            env={"JAX_COORDINATOR_ADDRESS": "h:1", "JAX_NUM_PROCESSES": "2", "JAX_PROCESS_ID": "x"}
        )


def test_jax_variables_then_slurm_steps():
    """JAX's variables come before SLURM's; a SLURM step of several tasks is a group on its
    first node; one task (an ``sbatch --array`` task, a batch shell) is not."""
    jax_env = {"JAX_COORDINATOR_ADDRESS": "h:9", "JAX_NUM_PROCESSES": "2", "JAX_PROCESS_ID": "1"}
    slurm = {
        "SLURM_STEP_NUM_TASKS": "8",
        "SLURM_PROCID": "5",
        "SLURM_JOB_ID": "4096",
        "SLURM_STEP_NODELIST": "gpu-a[3-6]",
        "SLURM_NTASKS": "8",
    }
    assert process_group(env={**slurm, **jax_env}) == ProcessGroup("h:9", 2, 1, "jax-env")
    assert process_group(env=slurm) == ProcessGroup("gpu-a3:61440", 8, 5, "slurm")
    assert process_group(env={**slurm, "SLURM_STEP_NUM_TASKS": "1"}) is None
    assert process_group(env={"SLURM_NTASKS": "8", "SLURM_PROCID": "0"}) is None
    with pytest.raises(ValueError, match="without SLURM_STEP_NODELIST"):
        process_group(env={k: v for k, v in slurm.items() if k != "SLURM_STEP_NODELIST"})


@pytest.mark.parametrize(
    "nodelist, head",
    [
        ("node001", "node001"),
        ("node001,host2", "node001"),
        ("node[001-015],host2", "node001"),
        ("node[007,009-015]", "node007"),
        ("a-b.c[10-11]", "a-b.c10"),
    ],
)
def test_slurm_coordinator_is_the_first_node(nodelist, head):
    """Every SLURM node-list form names its first host, at JAX's port for the job."""
    assert slurm_coordinator(nodelist, "1") == f"{head}:61441"


# ------------------------------------------------------------------ the agreement check


def test_disagreement_names_each_field_and_process():
    """Every field that differs from process 0's is named with the processes it differs on;
    a field one process lacks counts as different."""
    ref = {"config_hash": "a", "seeds": "s", "updates_done": "0"}
    assert disagreement([ref] * 3) is None
    assert disagreement([]) is None
    got = disagreement([ref, {**ref, "updates_done": "4"}, {**ref, "config_hash": "b"}])
    assert got == (
        "the processes of this run disagree: config_hash differs from process 0 on "
        "process(es) [2]; updates_done differs from process 0 on process(es) [1]"
    )
    assert "seeds differs" in disagreement([ref, {"config_hash": "a", "updates_done": "0"}])


def test_digest_sees_values_not_spelling():
    """Equal values digest alike whatever their key order; different seeds do not."""
    assert distributed.digest({"a": 1, "b": [0, 1]}) == distributed.digest({"b": [0, 1], "a": 1})
    assert distributed.digest([0, 1]) != distributed.digest([0, 2])


def test_one_process_agrees_with_itself():
    """In a run of one process the check compares nothing and the writer is this process."""
    distributed.check_agreement({"config_hash": "x"})
    assert distributed.is_writer() and not distributed.is_distributed()
    assert distributed.writer_says(True) is True


def test_fetch_returns_host_values_and_keeps_typed_keys():
    """On one process ``fetch`` is ``device_get`` leaf by leaf: arrays come back as numpy
    with their values, typed PRNG keys as key arrays over the same key data."""
    import jax

    tree = {"x": jax.numpy.arange(3.0), "k": jax.random.split(jax.random.key(1), 2)}
    got = distributed.fetch(tree)
    assert isinstance(got["x"], np.ndarray) and got["x"].tolist() == [0.0, 1.0, 2.0]
    assert jax.numpy.issubdtype(got["k"].dtype, jax.dtypes.prng_key)
    assert np.array_equal(jax.random.key_data(got["k"]), jax.random.key_data(tree["k"]))
    assert int(distributed.first_local(jax.numpy.full(4, 7))) == 7


def test_train_refuses_half_a_process_group_before_work(capsys):
    """``--coordinator`` without the process count is a one-line usage error (exit 2)."""
    args = ["train", "--arena", "toy", "--condition", "vq_k4", "--seeds", "2", "--steps", "64"]
    status = cli_main([*args, "--spec", "t", "--coordinator", "127.0.0.1:1", "--no-ledger"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert err == ["ratebound train: error: --coordinator also needs --num-processes, --process-id"]


# ------------------------------------------------------------------ two real processes

TINY = [
    "train", "--arena", "toy", "--condition", "vq_k4", "--spec", "dist", "--seeds", "2",
    "--steps", "256", "--num-envs", "8", "--rollout-len", "8", "--epochs", "1",
    "--minibatches", "2", "--hidden", "16", "--eval-episodes", "4", "--checkpoint-every", "1",
]  # fmt: skip
#: what a record of a seed says about its training, to compare across runs
COMPARED = ("success", "return", "perplexity_eval", "train_success_curve", "perplexity_curve")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(tmp: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("JAX_", "SLURM_"))}
    env["XLA_FLAGS"] = ""  # no forced host devices with CPU collectives
    env["JAX_PLATFORMS"] = "cpu"
    env["JAX_COMPILATION_CACHE_DIR"] = str(tmp / "jax-cache")
    env["PYTHONPATH"] = str(REPO)
    return env


def _start(tmp: Path, name: str, extra: list[str]) -> subprocess.Popen:
    out = open(tmp / f"{name}.log", "w")  # noqa: SIM115 (closed with the process)
    return subprocess.Popen(
        [sys.executable, "-u", "-m", "empirics.cli", *TINY, *extra],
        cwd=tmp, env=_env(tmp), stdout=out, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip


def _pair(tmp: Path, name: str, extra: list[str], per: dict[int, list[str]] | None = None):
    port = _free_port()
    per = per or {}
    return [
        _start(
            tmp,
            f"{name}{i}",
            [
                *extra,
                "--coordinator",
                f"127.0.0.1:{port}",
                "--num-processes",
                "2",
                "--process-id",
                str(i),
                "--heartbeat-timeout-s",
                "10",
                *per.get(i, []),
            ],
        )  # fmt: skip
        for i in (0, 1)
    ]


def _wait(procs, timeout: float) -> list[int]:
    t0 = time.monotonic()
    try:
        return [p.wait(timeout=max(1.0, timeout - (time.monotonic() - t0))) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()


def _records(path: Path) -> dict[int, dict]:
    lines = [json.loads(x) for x in path.read_text().splitlines() if x.strip()]
    by = {r["seed"]: r for r in lines}
    assert len(by) == len(lines), "one record per seed"
    return by


@pytest.mark.slow  # three toy runs, two of them of two processes (minutes on 2 shared cores)
def test_two_processes_train_the_one_process_run_and_stop_when_one_dies(tmp_path):
    """Two processes joined through gloo train the seeds of a one-process run, one seed
    per process: a process killed mid-run makes the other exit with a clear error (no hang),
    and the rerun resumes from the checkpoint process 0 wrote and appends exactly one record
    per seed, equal to the one-process run's seed by seed."""
    ref = _start(tmp_path, "ref", ["--ledger", "ref.jsonl", "--checkpoint-dir", "ck_ref"])
    assert _wait([ref], 600) == [0], (tmp_path / "ref.log").read_text()[-2000:]

    flags = ["--ledger", "d.jsonl", "--checkpoint-dir", "ck"]
    p0, p1 = _pair(tmp_path, "kill", flags)
    t0 = time.monotonic()
    while "update 1/4" not in (tmp_path / "kill1.log").read_text():
        assert p1.poll() is None and time.monotonic() - t0 < 600, "process 1 never trained"
        time.sleep(0.2)
    p1.send_signal(signal.SIGKILL)
    killed_at = time.monotonic()
    status = _wait([p0], 120)  # the heartbeat timeout is 10 s; a hang would run out
    log0 = (tmp_path / "kill0.log").read_text()
    assert status == [1], log0[-2000:]
    assert time.monotonic() - killed_at < 60
    assert "ratebound train: error: process 0 of 2 stops: the distributed run failed" in log0
    assert "another process has probably died" in log0
    assert not (tmp_path / "d.jsonl").exists() or not (tmp_path / "d.jsonl").read_text().strip()
    assert list((tmp_path / "ck").glob("*/state.npz")), "process 0 checkpointed before the kill"

    procs = _pair(tmp_path, "again", flags)
    assert _wait(procs, 600) == [0, 0], (tmp_path / "again0.log").read_text()[-2000:]
    assert "appended 2 record(s)" in (tmp_path / "again0.log").read_text()
    assert "appended" not in (tmp_path / "again1.log").read_text()  # process 0 alone writes
    one, two = _records(tmp_path / "ref.jsonl"), _records(tmp_path / "d.jsonl")
    assert sorted(two) == [0, 1]
    assert two[0]["device"] == "cpu:cpu x2 over 2 processes"
    for seed in (0, 1):
        for field in COMPARED:
            got, want = np.asarray(two[seed][field]), np.asarray(one[seed][field])
            np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6, err_msg=field)
        assert two[seed]["config_hash"] == one[seed]["config_hash"]


@pytest.mark.slow  # two processes compile the initial state before comparing
def test_processes_of_different_configurations_refuse_together(tmp_path):
    """Process 1 with another learning rate: both processes stop before training with the
    one-line message naming the configuration hash (exit 2), and nothing is recorded."""
    flags = ["--ledger", "d.jsonl", "--checkpoint-dir", "ck"]
    procs = _pair(tmp_path, "p", flags, per={1: ["--lr", "1e-3"]})
    assert _wait(procs, 600) == [2, 2], (tmp_path / "p0.log").read_text()[-2000:]
    for i in (0, 1):
        log = (tmp_path / f"p{i}.log").read_text()
        assert (
            "ratebound train: error: the processes of this run disagree: config_hash differs "
            "from process 0 on process(es) [1]"
        ) in log
        assert "update 1/4" not in log
    assert not (tmp_path / "d.jsonl").exists()


def test_docstring_examples_hold():
    """The examples in ``empirics.ppo.distributed``'s docstrings hold."""
    import doctest

    result = doctest.testmod(distributed, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
