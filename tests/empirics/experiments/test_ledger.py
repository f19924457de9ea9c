"""Tests of the append-only results ledger."""

from __future__ import annotations

import json
import os
import threading

import numpy as np
import pytest

from empirics.experiments import ledger as L


def _rec(**over):
    base = dict(
        spec="main",
        arena="uav_ugv",
        condition="vq_k4",
        seed=0,
        steps=15_000_000,
        success=0.9,
        config_hash="deadbeef",
        code_version="v0",
        device="H100",
        wall_s=12.5,
    )
    base.update(over)
    return base


def test_append_and_read_back_round_trip(tmp_path):
    """Appended records read back equal, in order, with extra fields kept."""
    led = L.Ledger(tmp_path / "r" / "ledger.jsonl")
    assert led.records() == []
    led.append(_rec(seed=0, extra={"return": 1.5}))
    led.append(_rec(seed=1, success=np.float32(0.5), steps=np.int64(15_000_000)))
    recs = led.records()
    assert [r["seed"] for r in recs] == [0, 1]
    assert recs[0]["extra"] == {"return": 1.5}
    assert recs[1]["success"] == 0.5 and isinstance(recs[1]["steps"], int)
    assert led.has(("main", "uav_ugv", "vq_k4", 1, 15_000_000))
    assert not led.has(("main", "uav_ugv", "vq_k4", 2, 15_000_000))
    assert L.Ledger(led.path).records() == recs


def test_duplicate_refused(tmp_path):
    """An identical record with an existing key is refused as a duplicate."""
    led = L.Ledger(tmp_path / "l.jsonl")
    led.append(_rec())
    with pytest.raises(L.DuplicateRecordError, match="already in the ledger"):
        led.append(_rec())
    assert len(led.records()) == 1


def test_conflict_refused_and_names_fields(tmp_path):
    """A different record under an existing key is refused and names the differing field."""
    led = L.Ledger(tmp_path / "l.jsonl")
    led.append(_rec())
    before = led.path.read_bytes()
    with pytest.raises(L.ConflictingRecordError, match="success"):
        led.append(_rec(success=0.1))
    assert led.path.read_bytes() == before


def test_batch_with_conflict_writes_nothing(tmp_path):
    """extend() is all-or-nothing: one conflicting record aborts the whole batch."""
    led = L.Ledger(tmp_path / "l.jsonl")
    led.append(_rec(seed=0))
    with pytest.raises(L.ConflictingRecordError):
        led.extend([_rec(seed=1), _rec(seed=0, success=0.0)])
    assert [r["seed"] for r in led.records()] == [0]


def test_merge_skips_identical_refuses_conflicts(tmp_path):
    """merge() adds only new keys, is idempotent, and refuses a conflicting record."""
    a = L.Ledger(tmp_path / "a.jsonl")
    b = L.Ledger(tmp_path / "b.jsonl")
    a.append(_rec(seed=0))
    b.extend([_rec(seed=0), _rec(seed=1)])
    assert a.merge(b) == 1
    assert a.merge(b) == 0
    c = L.Ledger(tmp_path / "c.jsonl")
    c.append(_rec(seed=1, success=0.2))
    with pytest.raises(L.ConflictingRecordError):
        a.merge(c)


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"seed": -1}, "seed"),
        ({"seed": True}, "seed"),
        ({"seed": 1.0}, "seed"),
        ({"steps": 0}, "steps"),
        ({"success": 1.5}, "success"),
        ({"success": float("nan")}, "success"),
        ({"wall_s": -1.0}, "wall_s"),
        ({"arena": ""}, "arena"),
        ({"device": 3}, "device"),
        ({"extra": object()}, "JSON"),
    ],
)
def test_invalid_records_rejected(tmp_path, bad, match):
    """Each malformed field is rejected with an error naming it."""
    led = L.Ledger(tmp_path / "l.jsonl")
    with pytest.raises(L.InvalidRecordError, match=match):
        led.append(_rec(**bad))
    assert not led.path.exists()


def test_missing_field_rejected(tmp_path):
    """A record without a required field is rejected, naming the field."""
    rec = _rec()
    del rec["config_hash"]
    with pytest.raises(L.InvalidRecordError, match="config_hash"):
        L.Ledger(tmp_path / "l.jsonl").append(rec)


def test_torn_final_line_reported(tmp_path):
    """A final line without newline is reported as torn, and appends are refused."""
    path = tmp_path / "l.jsonl"
    led = L.Ledger(path)
    led.append(_rec(seed=0))
    with open(path, "a") as fh:
        fh.write(json.dumps(_rec(seed=1))[:40])
    with pytest.raises(L.TornRecordError, match="line 2"):
        led.records()
    with pytest.raises(L.TornRecordError):
        led.append(_rec(seed=2))
    assert path.read_text().count("\n") == 1


def test_validated_on_read(tmp_path):
    """Invalid or repeated lines written by hand are caught when reading."""
    path = tmp_path / "l.jsonl"
    path.write_text(json.dumps(_rec()) + "\n" + json.dumps(_rec(success=2.0, seed=3)) + "\n")
    with pytest.raises(L.InvalidRecordError, match="line 2"):
        L.Ledger(path).records()
    path.write_text(json.dumps(_rec()) + "\n" + json.dumps(_rec(success=0.3)) + "\n")
    with pytest.raises(L.ConflictingRecordError, match="line 2"):
        L.Ledger(path).records()
    path.write_text("not json\n")
    with pytest.raises(L.LedgerError, match="line 1 is not valid JSON"):
        L.Ledger(path).records()


def test_interrupted_write_leaves_old_ledger(tmp_path, monkeypatch):
    """A write that dies before the rename leaves the old file intact and no temp file."""
    led = L.Ledger(tmp_path / "l.jsonl")
    led.append(_rec(seed=0))
    before = led.path.read_bytes()

    def boom(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        led.append(_rec(seed=1))
    monkeypatch.undo()
    assert led.path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["l.jsonl"]


def test_concurrent_appends_lose_nothing(tmp_path):
    """Appends from several threads (separate Ledger objects) all land exactly once."""
    path = tmp_path / "l.jsonl"

    def work(offset):
        led = L.Ledger(path)
        for s in range(offset, offset + 5):
            led.append(_rec(seed=s))

    threads = [threading.Thread(target=work, args=(10 * i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    seeds = sorted(r["seed"] for r in L.Ledger(path).records())
    assert seeds == sorted(10 * i + j for i in range(4) for j in range(5))


def test_provenance_is_reexported():
    """The ledger's provenance names are empirics.provenance's own (one home)."""
    from empirics import provenance

    for name in ("code_version", "config_hash", "names_a_commit"):
        assert getattr(L, name) is getattr(provenance, name)


def test_field_named_twice_refused_on_read(tmp_path):
    """A line that names ``success`` twice is refused with its line number, instead of JSON's
    silent last-value-wins reading it as the second value."""
    path = tmp_path / "l.jsonl"
    good = json.dumps(_rec(seed=0))
    twice = json.dumps(_rec(seed=1))[:-1] + ', "success": 0.1}'
    path.write_text(good + "\n" + twice + "\n")
    with pytest.raises(L.LedgerError, match="line 2: field 'success' appears twice"):
        L.Ledger(path).records()


def test_missing_ledger_is_an_error_where_it_must_exist(tmp_path):
    """A reader's path that holds no ledger is refused (MissingLedgerError), as is merging
    from one; a writer's missing path is still an empty ledger it may create."""
    with pytest.raises(L.MissingLedgerError, match="no ledger at"):
        L.Ledger(tmp_path / "typo.jsonl", must_exist=True)
    led = L.Ledger(tmp_path / "l.jsonl")
    with pytest.raises(L.MissingLedgerError, match="typo.jsonl"):
        led.merge(tmp_path / "typo.jsonl")
    assert not led.path.exists()
    led.append(_rec())
    assert len(L.Ledger(led.path, must_exist=True)) == 1


def test_extend_unrecorded_leaves_out_keys_recorded_meanwhile(tmp_path):
    """extend_unrecorded writes the records whose keys are new and hands back, for each one
    left out, the record the ledger already held (not the caller's); a key repeated within
    the batch is still refused."""
    led = L.Ledger(tmp_path / "l.jsonl")
    led.append(_rec(seed=1, success=0.2, wall_s=3.0))
    added, held = led.extend_unrecorded([_rec(seed=0), _rec(seed=1), _rec(seed=2)])
    assert added == 2 and held == [_rec(seed=1, success=0.2, wall_s=3.0)]
    assert [r["seed"] for r in led.records()] == [1, 0, 2]
    with pytest.raises(L.ConflictingRecordError):
        led.extend_unrecorded([_rec(seed=5), _rec(seed=5, success=0.1)])
    assert len(led) == 3


_HOLD_LOCK = """
import sys
from empirics.experiments.ledger import exclusive_lock
with exclusive_lock(sys.argv[1]):
    print("locked", flush=True)
    sys.stdin.read()
"""


def test_exclusive_lock_waits_for_another_process(tmp_path):
    """While another process holds exclusive_lock on a folder, taking it calls on_wait and
    blocks until that process lets go: the child holds it until its stdin closes, and only
    on_wait closes it, so an acquisition that did not wait would fail the test."""
    import subprocess
    import sys

    child = subprocess.Popen(
        [sys.executable, "-c", _HOLD_LOCK, str(tmp_path)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=os.path.dirname(os.path.dirname(os.path.dirname(L.__file__))),
    )
    assert child.stdout.readline().strip() == "locked"
    waited = []

    def release():
        waited.append(True)
        child.stdin.close()

    with L.exclusive_lock(tmp_path, on_wait=release):
        assert waited == [True]
    assert child.wait(timeout=30) == 0


_APPEND = """
import sys
from empirics.experiments.ledger import Ledger
led = Ledger(sys.argv[1])
for s in range(int(sys.argv[2]), int(sys.argv[2]) + 5):
    led.append(dict(spec="main", arena="uav_ugv", condition="vq_k4", seed=s, steps=100,
                    success=0.5, config_hash="h", code_version="v", device="d", wall_s=1.0))
"""


def test_worker_processes_appending_to_one_ledger_lose_nothing(tmp_path):
    """Three processes appending five records each to one ledger leave all fifteen, once."""
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.dirname(L.__file__)))
    path = tmp_path / "l.jsonl"
    procs = [
        subprocess.Popen([sys.executable, "-c", _APPEND, str(path), str(10 * i)], cwd=root)
        for i in range(3)
    ]
    assert [p.wait(timeout=60) for p in procs] == [0, 0, 0]
    seeds = sorted(r["seed"] for r in L.Ledger(path).records())
    assert seeds == sorted(10 * i + j for i in range(3) for j in range(5))


def test_ledger_for_writing_is_named_or_the_repository_s_own(tmp_path):
    """A named ledger is taken as named; without one, the repository's ledger only from the
    repository's root, and from any other folder the call is refused."""
    assert L.ledger_for_writing("x/l.jsonl", cwd=tmp_path) == L.Path("x/l.jsonl")
    root = L.default_ledger_path().parents[1]
    assert L.ledger_for_writing(None, cwd=root) == L.default_ledger_path()
    with pytest.raises(L.MissingLedgerError, match="--ledger"):
        L.ledger_for_writing(None, cwd=tmp_path)
    with pytest.raises(L.MissingLedgerError):
        L.ledger_for_writing(None, cwd=root / "results")
