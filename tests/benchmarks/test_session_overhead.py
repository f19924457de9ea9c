"""benchmarks/session_overhead.py: bad arguments stop before any work; a CPU smoke run trains
the reference and the session's way in processes of their own and records both, with the
chunks each compiled and where the evaluation was compiled (its file is written by
``empirics.atomic.write_new_text``, which never replaces one)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "session_overhead.py"

TOY = ["--arena", "toy", "--seeds", "2", "--num-envs", "8", "--rollout-len", "4",
       "--eval-episodes", "8", "--updates", "6", "--chunk", "4"]  # fmt: skip


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--seeds", "0"], "--seeds must be >= 1"),
        (["--chunk", "7"], "--chunk 7 is more than the run's 6 updates"),
        (["--arena", "nowhere"], "unknown arena 'nowhere'"),
        (["--save-every-s", "-1"], "--save-every-s must be a finite number of seconds >= 0"),
    ],
)
def test_bad_arguments_exit_2_before_any_work(tmp_path, capsys, extra, message, bench):
    """Each is a usage error naming the problem; nothing is written."""
    with pytest.raises(SystemExit) as stop:
        bench.main([*TOY, "--out", str(tmp_path), *extra])
    assert stop.value.code == 2 and message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


@pytest.mark.slow  # three fresh processes that each compile a toy trainer: about 90 s on 2 cores
def test_cpu_smoke_run_records_both_variants(tmp_path, bench):
    """Six updates asked in chunks of 4: the reference trains chunks of 4 and 2 and compiles
    the evaluation at the end; the session trains two chunks of 3 (the divisor nearest 4) and
    compiles the evaluation while the second trains, writing one checkpoint (a minute apart)
    where the reference writes one per chunk. On the CPU both reach the same state bit for bit
    and the same held-out success, and so does the session's way run again (``--repeat``);
    the ratio is of their wall seconds."""
    assert bench.main([*TOY, "--out", str(tmp_path), "--repeat"]) == 0
    (path,) = tmp_path.glob("session_overhead_toy_vq_k4_2seeds_*.json")
    rec = json.loads(path.read_text())
    ref, new = rec["reference"], rec["session"]
    assert (ref["chunk"], ref["chunks"], new["chunk"], new["chunks"]) == (4, 2, 3, 2)
    assert ref["eval_compiled_ahead_s"] is None and new["eval_compiled_ahead_s"] > 0
    assert (ref["checkpoints"]["writes"], new["checkpoints"]["writes"]) == (2, 1)
    assert rec["same_success"] and ref["success"] == new["success"]
    assert rec["same_state"] and ref["state_sha256"] == new["state_sha256"]
    again = rec["session_repeat"]  # --repeat: the session's way once more, its own process
    assert rec["repeat_same_state"] and again["state_sha256"] == new["state_sha256"]
    assert (again["chunk"], again["chunks"]) == (3, 2)
    assert rec["ratio_session_over_reference"] == pytest.approx(
        new["wall_s"] / ref["wall_s"], abs=1e-3
    )


def test_child_env_puts_the_repository_first_and_keeps_the_path_there(bench):
    """A variant's process must import this checkout and still find the device machine's
    unpacked wheels: the repository goes first and whatever ``PYTHONPATH`` held stays."""
    repo = str(SCRIPT.parents[1])
    assert bench.child_env({"PYTHONPATH": "/tmp/site"})["PYTHONPATH"] == f"{repo}:/tmp/site"
    assert bench.child_env({"HOME": "/h"}) == {"HOME": "/h", "PYTHONPATH": repo}


def test_state_digest_tells_one_bit_apart(bench):
    """Equal trees digest equally; one flipped bit, another dtype or another shape of the
    same bytes digest otherwise."""
    import numpy as np

    a = {"w": np.arange(6, dtype=np.float32), "b": np.zeros(2, np.int32)}
    same = {"w": np.arange(6, dtype=np.float32), "b": np.zeros(2, np.int32)}
    flipped = {"w": a["w"].copy(), "b": a["b"]}
    flipped["w"].view(np.uint32)[3] ^= 1
    reshaped = {"w": a["w"].reshape(2, 3), "b": a["b"]}
    retyped = {"w": a["w"].view(np.int32), "b": a["b"]}
    d = bench.state_digest(a)
    assert d == bench.state_digest(same)
    assert len({d, *(bench.state_digest(t) for t in (flipped, reshaped, retyped))}) == 4
