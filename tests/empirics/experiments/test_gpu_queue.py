"""The device queue (`empirics/experiments/gpu_queue.sh`) and the wheel slimmer.

The queue is run for real on the toy arena with a tiny trainer: the claims are that it
records every job in its own copy of the ledger (never in results/), brings back the final
parameters of the kept conditions only, skips a job that cannot finish in time, and refuses
to record under a code version that names no commit unless ALLOW_DIRTY=1.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

from empirics.experiments.slim_wheels import UNUSED_PREFIXES, main, slim_wheel

ROOT = Path(__file__).resolve().parents[3]
QUEUE = ROOT / "empirics" / "experiments" / "gpu_queue.sh"
PINNED = "queue-test-version"  # what a launcher passes; the machine's git view may lag
TINY = "--num-envs 8 --rollout-len 4 --epochs 1 --minibatches 2 --hidden 16 --eval-episodes 8"


def _run_queue(
    tmp_path: Path, jobs: str, deadline: int, version: str = PINNED, **more: str
) -> subprocess.CompletedProcess:
    out = tmp_path / "out"
    out.mkdir()
    env = dict(
        os.environ,
        OUT=str(out),
        WORK=str(tmp_path / "r"),
        CK=str(tmp_path / "ck"),
        JAX_COMPILATION_CACHE_DIR=str(tmp_path / "jc"),
        WHEELS=str(tmp_path / "no-wheels"),
        PYTHON=sys.executable,
        SEEDS="2",
        STEPS="256",
        TRAIN_ARGS=TINY,
        DEADLINE=str(deadline),
        KEEP_FINALS="vq_k4",
        JOBS=jobs,
        RATEBOUND_CODE_VERSION=version,
    )
    env.update(more)  # a test's settings win over the defaults above
    return subprocess.run(
        ["bash", str(QUEUE)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=600
    )


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.slow  # two fresh JAX processes that each compile a trainer: about 50 s on 2 cores
def test_queue_records_each_job_and_returns_the_kept_finals(tmp_path):
    """Two toy jobs: 2 records each in the queue's ledger copy, results/ledger.jsonl untouched,
    r.tgz holding that ledger and a log per job, and final parameters for vq_k4 alone."""
    ledger = ROOT / "results" / "ledger.jsonl"
    before = _digest(ledger)
    proc = _run_queue(tmp_path, "toy:vq_k4:queue_test toy:silence:queue_test", 2000)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert _digest(ledger) == before
    rows = [json.loads(x) for x in (tmp_path / "r" / "ledger.jsonl").read_text().splitlines()]
    mine = [r for r in rows if r["spec"] == "queue_test"]
    assert {r["code_version"] for r in mine} == {PINNED}
    assert sorted((r["condition"], r["seed"]) for r in mine) == [
        ("silence", 0),
        ("silence", 1),
        ("vq_k4", 0),
        ("vq_k4", 1),
    ]
    out = tmp_path / "out"
    with tarfile.open(out / "r.tgz") as tar:
        names = set(tar.getnames())
    assert {
        "./ledger.jsonl",
        "./logs/train_toy_vq_k4_queue_test.log",
        "./logs/train_toy_silence_queue_test.log",
    } <= names
    finals = sorted(p.name for p in out.glob("f_*.tgz"))
    assert len(finals) == 1 and finals[0].startswith("f_queue_test_toy_vq_k4_seeds0-1_256_")
    with tarfile.open(out / finals[0]) as tar:
        kept = {Path(n).name for n in tar.getnames()}
    assert {"final_seed0.npz", "final_seed1.npz", "channel_seed0.npz"} <= kept


@pytest.mark.slow  # two fresh JAX processes that each compile a trainer: about 50 s on 2 cores
def test_a_replica_job_trains_under_a_scratch_ledger_and_reproduces_on_the_cpu(tmp_path):
    """A job, then its replica (ARENA:CONDITION:SPEC:replica) in one call: the replica's
    records stay out of the queue's ledger copy, its finals come back although KEEP_FINALS
    does not name its condition, and `sweep replica` keeps them with every seed identical
    (on the CPU the second run is the same run)."""
    from empirics.experiments.ledger import Ledger
    from empirics.experiments.replica import install_replica

    jobs = "toy:silence:queue_test toy:silence:queue_test:replica"
    proc = _run_queue(tmp_path, jobs, 2000)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    ledger = Ledger(tmp_path / "r" / "ledger.jsonl", must_exist=True)
    mine = [r for r in ledger.records() if r["spec"] == "queue_test"]
    assert sorted(r["seed"] for r in mine) == [0, 1]
    (tar_path,) = (tmp_path / "out").glob("f_queue_test_toy_silence_*.tgz")
    back = tmp_path / "back"
    with tarfile.open(tar_path) as tar:
        tar.extractall(back, filter="data")
    (run,) = back.iterdir()
    rep = install_replica(run, ledger, tmp_path / "kept")
    assert rep.identical == 2 and (tmp_path / "kept" / run.name / "replica.json").is_file()


def test_queue_skips_a_job_that_cannot_finish(tmp_path):
    """With 100 s before the deadline a job of an arena with no records, assumed to take a
    contact-rich job's ~380 s, is not started."""
    proc = _run_queue(tmp_path, "toy:vq_k4:queue_test", 100)
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"^skip toy:vq_k4:queue_test: \d+ s left, needs ~380$", proc.stdout, re.M)
    assert not (tmp_path / "r" / "logs" / "train_toy_vq_k4_queue_test.log").exists()


def test_a_job_needs_what_the_plan_prices_from_the_records(tmp_path):
    """A job of a recorded arena is assumed to take what ``ratebound sweep plan`` prices its
    program at from the committed records (``job_seconds``): 25 seeds x 15 M steps, under a
    200 s uncoupled physics (the balanced variant runs it too) and over 300 s contact-rich; a
    pack of two specs needs more than one; with 70 s left none starts."""
    from empirics.experiments.commands import job_seconds
    from empirics.experiments.ledger import Ledger

    jobs = [
        "uav_ugv:vq_k4",
        "uav_ugv_balanced:vq_k4:balanced",
        "bimanual:vq_k4",
        "bimanual_pc:vq_k4",
        "bimanual_pc:vq_k4:coupling_b0+coupling_b0p3",
    ]
    proc = _run_queue(tmp_path, " ".join(jobs), 100, SEEDS="25", STEPS="15000000")
    assert proc.returncode == 0, proc.stderr
    skipped = re.findall(r"^skip (\S+): \d+ s left, needs ~(\d+)$", proc.stdout, re.M)
    assert [j for j, _ in skipped] == jobs
    need = [int(n) for _, n in skipped]
    ledger = Ledger(ROOT / "results" / "ledger.jsonl")
    arenas = [j.split(":")[0] for j in jobs]
    priced = [job_seconds(ledger, a, 25 * (1 + (i == 4)), 15_000_000) for i, a in enumerate(arenas)]
    assert need == [round(t) for t in priced]
    assert max(need[:2]) < 200 and min(need[2:4]) > 300 and need[4] > need[3]


def test_need_overrides_the_assumed_job_time(tmp_path):
    """NEED replaces the seconds a job is assumed to take: 1000 s do not fit in the
    1000 - 30 s left before the deadline (the ~380 s assumed would)."""
    proc = _run_queue(tmp_path, "toy:vq_k4:queue_test", 1000, NEED="1000")
    assert proc.returncode == 0, proc.stderr
    assert "needs ~1000" in proc.stdout


@pytest.mark.slow  # one fresh JAX process that compiles a trainer: about 25 s on 2 cores
def test_queue_trains_part_of_the_seeds(tmp_path):
    """SEED_OFFSET=3 SEEDS=2 records seeds 3 and 4 only, and their kept finals come back
    under the run's own name; NEED lets the job start with 100 s to the deadline."""
    proc = _run_queue(tmp_path, "toy:vq_k4:queue_test", 100, SEED_OFFSET="3", NEED="20")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = [json.loads(x) for x in (tmp_path / "r" / "ledger.jsonl").read_text().splitlines()]
    assert sorted(r["seed"] for r in rows if r["spec"] == "queue_test") == [3, 4]
    finals = [p.name for p in (tmp_path / "out").glob("f_*.tgz")]
    assert len(finals) == 1 and finals[0].startswith("f_queue_test_toy_vq_k4_seeds3-4_256_")


@pytest.mark.slow  # two fresh JAX processes that each compile a trainer: about 40 s on 2 cores
def test_a_paused_run_comes_back_and_resumes_in_the_next_call(tmp_path):
    """A run that pauses (train's exit 3) records nothing and returns its checkpoint as
    ck_<run>.tgz; a second call on a fresh machine (new CK) given CK_IN resumes it past the
    paused update and records every seed."""
    first = tmp_path / "first"
    first.mkdir()
    slow = TINY + " --max-wall-s 0.5"  # a later --max-wall-s wins: pause after one chunk
    proc = _run_queue(first, "toy:vq_k4:queue_test", 2000, STEPS="4096", NEED="1",
                      TRAIN_ARGS=slow)  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    carried = sorted((first / "out").glob("ck_*.tgz"))
    assert len(carried) == 1 and "carried out" in proc.stdout
    log = (first / "r" / "logs" / "train_toy_vq_k4_queue_test.log").read_text()
    paused = int(re.search(r"paused at update (\d+)/", log).group(1))
    rows = (first / "r" / "ledger.jsonl").read_text().splitlines()
    assert not [r for r in map(json.loads, rows) if r["spec"] == "queue_test"]
    with tarfile.open(carried[0]) as tar:
        assert any(n.endswith("state.npz") for n in tar.getnames())

    second = tmp_path / "second"
    second.mkdir()
    proc = _run_queue(second, "toy:vq_k4:queue_test", 2000, STEPS="4096", NEED="1",
                      CK_IN=str(first / "out"))  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"checkpoint carried in: {carried[0].name}" in proc.stdout
    log = (second / "r" / "logs" / "train_toy_vq_k4_queue_test.log").read_text()
    updates = [int(u) for u in re.findall(r"update (\d+)/128", log)]
    assert updates and updates[0] > paused and updates[-1] == 128
    rows = [json.loads(x) for x in (second / "r" / "ledger.jsonl").read_text().splitlines()]
    assert sorted(r["seed"] for r in rows if r["spec"] == "queue_test") == [0, 1]
    assert not list((second / "out").glob("ck_*.tgz"))  # finished: nothing to carry


def test_ck_in_must_be_a_folder(tmp_path):
    """A CK_IN that is not a folder is refused before any job (exit 2)."""
    proc = _run_queue(tmp_path, "toy:vq_k4:queue_test", 100, CK_IN=str(tmp_path / "nowhere"))
    assert proc.returncode == 2 and "CK_IN" in proc.stderr


def test_queue_says_the_code_version_its_records_carry(tmp_path):
    """The version passed in is the one the queue pins, prints and writes to code.txt, with no
    warning for a version that names a commit."""
    proc = _run_queue(tmp_path, "toy:vq_k4:queue_test", 100)
    assert f"records carry code version {PINNED}" in proc.stdout
    assert (tmp_path / "r" / "code.txt").read_text().strip() == PINNED
    assert "warning" not in proc.stdout


@pytest.mark.parametrize("version", ["abc1234+dirty", "unknown"])
def test_queue_refuses_a_version_that_names_no_commit(tmp_path, version):
    """A dirty or unknown code version stops the queue before any job, exit 2 with a one-line
    error naming the version and ALLOW_DIRTY; with ALLOW_DIRTY=1 it goes on with a warning (the
    job is then skipped for time here, so no trainer is compiled)."""
    refused = tmp_path / "refused"
    refused.mkdir()
    proc = _run_queue(refused, "toy:vq_k4:queue_test", 100, version=version, NEED="1000")
    assert proc.returncode == 2
    (line,) = proc.stderr.strip().splitlines()
    assert version in line and "ALLOW_DIRTY=1" in line
    assert "==" not in proc.stdout and "skip" not in proc.stdout
    allowed = tmp_path / "allowed"
    allowed.mkdir()
    proc = _run_queue(
        allowed, "toy:vq_k4:queue_test", 100, version=version, NEED="1000", ALLOW_DIRTY="1"
    )
    assert proc.returncode == 0, proc.stderr
    assert f"warning: recording under {version} (ALLOW_DIRTY=1)" in proc.stdout
    assert "skip toy:vq_k4:queue_test" in proc.stdout


def _wheel(path: Path, members: list[str]) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for m in members:
            z.writestr(m, m * 50)
    return path


def test_slimming_drops_exactly_the_unused_members(tmp_path):
    """Members under UNUSED_PREFIXES go, every other member stays byte for byte."""
    kept = [
        "mujoco/__init__.py",
        "mujoco/libmujoco.so.3.17.0",
        "mujoco/mjx/_src/io.py",
        "mujoco/plugin/libelasticity.so",
        "mujoco-3.17.0.dist-info/RECORD",
    ]
    dropped = [p + "x.bin" for p in UNUSED_PREFIXES]
    wheel = _wheel(tmp_path / "mujoco-3.17.0-cp312-cp312-linux_x86_64.whl", kept + dropped)
    before, after = slim_wheel(wheel)
    assert after < before
    with zipfile.ZipFile(wheel) as z:
        assert sorted(z.namelist()) == sorted(kept)
        assert all(z.read(m) == (m * 50).encode() for m in kept)


def test_slimming_refuses_what_is_not_a_wheel(tmp_path, capsys):
    bad = tmp_path / "mujoco-broken.whl"
    bad.write_text("not a zip")
    with pytest.raises(ValueError, match="not a wheel"):
        slim_wheel(bad)
    with pytest.raises(SystemExit):
        main([str(tmp_path / "empty")])
    assert "no mujoco" in capsys.readouterr().err


def test_an_es_job_is_priced_from_the_es_records(tmp_path):
    """With ``--learner es`` in TRAIN_ARGS a job is priced from the ES records of its arena
    (10 seeds x 15 M on bimanual_pc), not at the PPO price of the same job; an arena without
    ES records, its own or its physics twin's (bihumanoid), falls back on the queue's assumed
    seconds for contact-rich physics."""
    from empirics.experiments.commands import job_seconds
    from empirics.experiments.ledger import Ledger

    jobs = ["bimanual_pc:vq_k4", "bihumanoid:vq_k4"]
    more = dict(SEEDS="10", STEPS="15000000", TRAIN_ARGS="--learner es")
    proc = _run_queue(tmp_path, " ".join(jobs), 100, **more)
    assert proc.returncode == 0, proc.stderr
    skipped = dict(re.findall(r"^skip (\S+): \d+ s left, needs ~(\d+)$", proc.stdout, re.M))
    ledger = Ledger(ROOT / "results" / "ledger.jsonl")
    es = job_seconds(ledger, "bimanual_pc", 10, 15_000_000, "es")
    assert int(skipped["bimanual_pc:vq_k4"]) == round(es)
    assert round(es) != round(job_seconds(ledger, "bimanual_pc", 10, 15_000_000))
    assert job_seconds(ledger, "bihumanoid", 10, 15_000_000, "es") is None
    assert skipped["bihumanoid:vq_k4"] == "380"


def test_an_es_spec_in_jobs_makes_that_job_es_and_the_others_ppo(tmp_path):
    """SPEC es_NAME names the ES learner under spec NAME for that job alone: one JOBS line
    then holds a PPO job priced from PPO's records and an ES job priced from ES's, and
    CHECK=1 checks the ES job as `ratebound train --learner es --spec NAME` (its ledger spec
    es_NAME) while the PPO job stays PPO."""
    from empirics.experiments.commands import job_seconds
    from empirics.experiments.ledger import Ledger

    jobs = "bimanual_pc:vq_k4:main bimanual_pc:vq_k4:es_main"
    proc = _run_queue(tmp_path, jobs, 100, SEEDS="10", STEPS="15000000", TRAIN_ARGS="")
    assert proc.returncode == 0, proc.stderr
    skipped = dict(re.findall(r"^skip (\S+): \d+ s left, needs ~(\d+)$", proc.stdout, re.M))
    ledger = Ledger(ROOT / "results" / "ledger.jsonl")
    ppo = job_seconds(ledger, "bimanual_pc", 10, 15_000_000)
    es = job_seconds(ledger, "bimanual_pc", 10, 15_000_000, "es")
    assert round(ppo) != round(es)
    assert skipped == {"bimanual_pc:vq_k4:main": str(round(ppo)),
                       "bimanual_pc:vq_k4:es_main": str(round(es))}  # fmt: skip

    checked = tmp_path / "check"
    checked.mkdir()
    proc = _run_queue(
        checked,
        jobs,
        2000,
        CHECK="1",
        SEEDS="10",
        STEPS="15000000",
        SEED_OFFSET="500",
        TRAIN_ARGS="",
    )  # unrecorded seeds: checked in full
    assert proc.returncode == 0, proc.stdout + proc.stderr
    passed = re.findall(r"^check passed: bimanual_pc/vq_k4 x 15,000,000 steps: (\S+)",
                        proc.stdout, re.M)  # fmt: skip
    assert passed == ["main", "es_main"]


def test_a_packed_job_is_assumed_the_time_of_its_larger_program(tmp_path):
    """SPEC1+SPEC2 is one program of 2 x 25 seeds: of an arena with no records (assumed a
    contact-rich job's 380 s alone) it is assumed 90 + 290 x (50 + 27) / 52 = 519 s."""
    proc = _run_queue(tmp_path, "toy:vq_k4:queue_a+queue_b", 100, SEEDS="25")
    assert proc.returncode == 0, proc.stderr
    skipped = re.findall(r"^skip (\S+): \d+ s left, needs ~(\d+)$", proc.stdout, re.M)
    assert skipped == [("toy:vq_k4:queue_a+queue_b", "519")]


@pytest.mark.slow  # one fresh JAX process that compiles a trainer: about 30 s on 2 cores
def test_queue_trains_a_packed_job_as_one_program(tmp_path):
    """toy:vq_k4:queue_a+queue_b trains both specs' seeds in one `ratebound train --pack`
    program: each spec gets its own records (2 seeds each, n_jobs_program 2) and its own kept
    finals."""
    proc = _run_queue(tmp_path, "toy:vq_k4:queue_a+queue_b", 100, NEED="20")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "r" / "logs" / "train_toy_vq_k4_queue_a_pack2.log").is_file()
    rows = [json.loads(x) for x in (tmp_path / "r" / "ledger.jsonl").read_text().splitlines()]
    ours = [r for r in rows if r["spec"] in ("queue_a", "queue_b")]
    assert sorted((r["spec"], r["seed"]) for r in ours) == [
        ("queue_a", 0), ("queue_a", 1), ("queue_b", 0), ("queue_b", 1)
    ]  # fmt: skip
    assert {r["n_jobs_program"] for r in ours} == {2}
    finals = sorted(p.name.split("_toy_")[0] for p in (tmp_path / "out").glob("f_*.tgz"))
    assert finals == ["f_queue_a", "f_queue_b"]


def test_check_mode_names_every_bad_job_and_trains_nothing(tmp_path):
    """CHECK=1 runs each job's `ratebound train --check`: a job under a spec that does not
    train its arena and an unknown flag are named, the good job passes, the call exits 2,
    and no job is trained (no training log, no records)."""
    jobs = "toy:vq_k4:queue_test uav_ugv:vq_k4:coupling_b0 toy:silence:queue_test:twice"
    proc = _run_queue(tmp_path, jobs, 2000, CHECK="1")
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "check passed: toy/vq_k4 x 256 steps: queue_test (free-form spec) seeds 0-1" in (
        proc.stdout
    )
    assert "spec 'coupling_b0' trains the arenas" in proc.stdout
    assert "  ^ uav_ugv:vq_k4:coupling_b0" in proc.stdout
    assert "unknown flag twice" in proc.stdout
    assert "some job of JOBS failed its checks" in proc.stderr
    assert not list((tmp_path / "r" / "logs").iterdir())
    rows = (tmp_path / "r" / "ledger.jsonl").read_text().splitlines()
    assert not [r for r in rows if '"queue_test"' in r]
