"""benchmarks/packing.py: its CPU smoke run writes one record of each job count, with the
ratios the issue's goal is read from; bad arguments stop before any work; a record never
replaces an earlier one."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "packing.py"


TOY = ["--arena", "toy", "--field", "speed", "--values", "0.15,0.2,0.25,0.3", "--seeds", "2",
       "--num-envs", "8", "--rollout-len", "4", "--chunk", "1", "--repeats", "1"]  # fmt: skip


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--jobs", "1,5"], "--jobs 5 needs as many --values"),
        (["--jobs", "0"], "counts must be >= 1"),
        (["--seeds", "0"], "--seeds must be >= 1"),
        (["--values", "a,b"], "comma-separated numbers"),
    ],
)
def test_bad_arguments_exit_2_before_any_work(tmp_path, capsys, extra, message, bench):
    """Each is a usage error naming the problem; nothing is written."""
    with pytest.raises(SystemExit) as stop:
        bench.main([*TOY, "--out", str(tmp_path), *extra])
    assert stop.value.code == 2 and message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_a_record_never_replaces_an_earlier_one(tmp_path, bench):
    """Two records of one name go to two files, the first kept as written."""
    rec = {"arena": "toy", "condition": "vq_k4", "seeds_per_job": 2, "device": "cpu:cpu x1"}
    first = bench.write_record({**rec, "n": 1}, tmp_path)
    second = bench.write_record({**rec, "n": 2}, tmp_path)
    assert first != second and json.loads(first.read_text())["n"] == 1


@pytest.mark.slow  # two toy programs compiled: about 90 s on 2 shared cores
def test_cpu_smoke_run_writes_one_row_per_job_count(tmp_path, bench):
    """1 and 2 packed toy jobs: each row has positive rates, the packed size (2 and 4 seeds of
    8 environments), its ratio to physics, the packed field, and the speed-up over one job
    (1 for one job itself); with --phases, the update's time splits into physics, policy and
    PPO parts that add up to it, the rollout timed on its own."""
    assert bench.main([*TOY, "--jobs", "1,2", "--phases", "--out", str(tmp_path)]) == 0
    (path,) = tmp_path.glob("packing_toy_vq_k4_2seeds_*.json")
    rec = json.loads(path.read_text())
    one, two = rec["rows"]
    assert (one["n_jobs"], two["n_jobs"]) == (1, 2)
    assert (one["n_envs_total"], two["n_envs_total"]) == (16, 32)
    assert one["packed_fields"] == [] and two["packed_fields"] == ["speed"]
    assert two["values"] == {"speed": [0.15, 0.2]}
    for row in rec["rows"]:
        assert row["train_steps_per_s"] > 0 and row["physics_steps_per_s"] > 0
        ratio = row["train_steps_per_s"] / row["physics_steps_per_s"]
        assert row["ratio_train_over_physics"] == pytest.approx(ratio, abs=1e-4)  # 4 places
        ph = row["phases"]
        assert 0 < ph["rollout_s"] and ph["shares"]["physics_in_rollout_s"] > 0
        parts = ph["physics_in_rollout_s"] + ph["policy_and_channel_s"] + ph["ppo_update_s"]
        assert parts == pytest.approx(ph["update_s"], abs=3e-5)
        assert sum(ph["shares"].values()) == pytest.approx(1.0, abs=1e-3)
    assert one["speedup_over_one_job"] == 1.0
    assert two["speedup_over_one_job"] == pytest.approx(
        two["train_steps_per_s"] / one["train_steps_per_s"], abs=1e-4
    )
