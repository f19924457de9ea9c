"""benchmarks/checkpoint_sizes.py: one record per arena and condition of a seed's stored
checkpoint bytes, raw and packed, the packed smaller; bad arguments stop before any work; an
existing file is never replaced."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "checkpoint_sizes.py"


@pytest.mark.parametrize(
    "extra, message",
    [(["--arenas", "nowhere"], "unknown arena"), (["--updates", "-1"], "--updates must be")],
)
def test_bad_arguments_exit_2_before_any_work(tmp_path, capsys, extra, message, bench):
    with pytest.raises(SystemExit) as exit_:
        bench.main([*extra, "--out", str(tmp_path / "s.json")])
    assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "s.json").exists()


def test_toy_sizes_are_written_once(tmp_path, capsys, bench):
    """The toy arena's stored state (no update: the initial state) has positive raw and
    packed sizes per seed; a second run to the same file is refused, the file unchanged."""
    out = tmp_path / "s.json"
    argv = ["--arenas", "toy", "--conditions", "silence", "--updates", "0", "--out", str(out)]
    assert bench.main(argv) == 0
    row = json.loads(out.read_text())["arenas"]["toy"]["silence"]
    assert row["num_envs"] == 512 and 0 < row["gzip_bytes_per_seed"] < row["bytes_per_seed"]
    assert row["bytes_per_env"] > 0 and set(row["measured"]) == {"32", "64"}
    before = out.read_bytes()
    with pytest.raises(SystemExit):
        bench.main(argv)
    assert out.read_bytes() == before and "never overwritten" in capsys.readouterr().err


def test_es_sizes_hold_no_environments(tmp_path, bench):
    """With --learner es one row per condition gives a seed's ES state, raw and packed, the
    packed smaller, with no environment count; it is written to the file named."""
    out = tmp_path / "es.json"
    argv = ["--learner", "es", "--arenas", "toy", "--conditions", "silence", "--out", str(out)]
    assert bench.main([*argv, "--updates", "0"]) == 0
    doc = json.loads(out.read_text())
    row = doc["arenas"]["toy"]["silence"]
    assert doc["learner"] == "es" and "num_envs" not in row
    assert 0 < row["gzip_bytes_per_seed"] < row["bytes_per_seed"]
