"""Replicas (:mod:`empirics.experiments.replica`): a second run of a recorded configuration is
kept under the recorded folder name only when it is that configuration seed by seed, never
over an existing folder, and with a ``replica.json`` that compares its outcomes with the
ledger's; the ledger is never touched, and a warm start then finds it."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from empirics.experiments.ledger import Ledger
from empirics.experiments.replica import REPLICA_FILE, check_replica, install_replica
from empirics.experiments.runner import warm_start_dir
from empirics.experiments.specs import PARTIAL, SPECS

SPEC, COND = "main", "engineered"
SEEDS = tuple(SPECS[SPEC].seeds)
STEPS = SPECS[SPEC].steps
NAME = f"{SPEC}_{PARTIAL}_{COND}_seeds0-{SEEDS[-1]}_{STEPS}_abcd1234"


def _record(seed: int, success: float, **more) -> dict:
    return dict(
        spec=SPEC,
        arena=PARTIAL,
        condition=COND,
        seed=seed,
        steps=STEPS,
        success=success,
        config_hash="abcd1234ffff",
        code_version="old",
        device="gpu:A",
        wall_s=1.0,
        checkpoint=f"/tmp/ck/{NAME}/final_seed{seed}.npz",
        **more,
    )


def _ledger(tmp_path: Path, success=lambda s: 1.0) -> Ledger:
    path = tmp_path / "ledger.jsonl"
    path.write_text("".join(json.dumps(_record(s, success(s))) + "\n" for s in SEEDS))
    return Ledger(path, must_exist=True)


def _replica_folder(tmp_path: Path, success=lambda s: 1.0, name: str = NAME, **more) -> Path:
    run = tmp_path / "back" / name
    run.mkdir(parents=True)
    recs = [
        {**_record(s, success(s)), "code_version": "new", "device": "gpu:B", **more} for s in SEEDS
    ]
    (run / "records.json").write_text(json.dumps(recs))
    for s in SEEDS:
        for kind in ("final", "channel"):
            np.savez(run / f"{kind}_seed{s}.npz", arr_0=np.ones(3), __meta__=np.array("{}"))
    return run


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_replica_is_kept_with_its_comparison_and_a_warm_start_finds_it(tmp_path):
    """Installed under the recorded folder name; replica.json holds both runs' per-seed
    success (here one seed differs), the identical count and both code versions; the ledger
    is byte-unchanged; the warm start of the paper's partial arena now resolves to it."""
    ledger = _ledger(tmp_path)
    before = _digest(ledger.path)
    run = _replica_folder(tmp_path, success=lambda s: 0.5 if s == 3 else 1.0)
    finals = tmp_path / "checkpoints"
    rep = install_replica(run, ledger, finals)
    dest = finals / NAME
    doc = json.loads((dest / REPLICA_FILE).read_text())
    assert doc["identical_seeds"] == len(SEEDS) - 1 == rep.identical
    assert doc["success_replica"][3] == 0.5 and doc["success_ledger"][3] == 1.0
    assert doc["mean_success_replica"] == pytest.approx(1.0 - 0.5 / len(SEEDS))
    assert doc["ledger_code_version"] == ["old"] and doc["replica_code_version"] == ["new"]
    assert {f.name for f in dest.iterdir()} >= {"records.json", "final_seed0.npz", REPLICA_FILE}
    assert _digest(ledger.path) == before
    assert "24 of 25 seeds identical" in rep.summary()
    assert warm_start_dir("warmstart", PARTIAL, ledger, (finals,)) == dest


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(config_hash="other"), "config_hash"),
        (dict(steps=STEPS // 2), "not in"),
        (dict(name="main_bimanual_pc_engineered_seeds0-24_15000000_deadbeef"), "run folder"),
    ],
)
def test_a_folder_of_another_configuration_is_refused(tmp_path, change, message):
    """Another hash, another key (not in the ledger) or another folder name is not a
    replica of the recorded run; nothing is written."""
    ledger = _ledger(tmp_path)
    name = change.pop("name", NAME)
    run = _replica_folder(tmp_path, name=name, **change)
    with pytest.raises(ValueError, match=message):
        install_replica(run, ledger, tmp_path / "checkpoints")
    assert not (tmp_path / "checkpoints").exists()


def test_a_kept_folder_is_never_replaced_and_missing_finals_are_named(tmp_path):
    """An existing destination is refused (the kept run stays byte-identical); a seed
    without its parameters is named."""
    ledger = _ledger(tmp_path)
    run = _replica_folder(tmp_path)
    finals = tmp_path / "checkpoints"
    (finals / NAME).mkdir(parents=True)
    (finals / NAME / "final_seed0.npz").write_bytes(b"kept")
    with pytest.raises(ValueError, match="never replaces"):
        install_replica(run, ledger, finals)
    assert (finals / NAME / "final_seed0.npz").read_bytes() == b"kept"
    (run / "channel_seed7.npz").unlink()
    with pytest.raises(ValueError, match="channel_seed7"):
        check_replica(run, ledger)


def test_sweep_replica_command(tmp_path, capsys):
    """`ratebound sweep replica` keeps the folder and prints the comparison; a folder that is
    not a finished run is a one-line error with exit 2."""
    from empirics.cli import main

    ledger = _ledger(tmp_path)
    run = _replica_folder(tmp_path)
    finals = tmp_path / "checkpoints"
    args = ["sweep", "replica", str(run), "--ledger", str(ledger.path), "--finals-dir"]
    assert main([*args, str(finals)]) == 0
    out = capsys.readouterr().out
    assert "25 of 25 seeds identical" in out and str(finals / NAME) in out
    assert main(["sweep", "replica", str(tmp_path), "--ledger", str(ledger.path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "records.json" in err[0]
