"""Replicas: a second run of a recorded configuration, kept for its final parameters.

A warm start reads the final parameters of its source run (``runner.warm_start_dirs``), found
through the ``checkpoint`` path of the source's ledger records or under the same folder name
in ``results/checkpoints``. Where those parameters were never brought back (the run was
trained on a machine that has since been given back), the source configuration can be
trained once more, under a scratch ledger, and its folder installed under the recorded name.

Such a folder is *not* the recorded run: training on an accelerator is not bit-reproducible
in general (scatter-adds in the physics sum in an unspecified order), so its seeds' outcomes
may differ from the ledger's. :func:`install_replica` therefore checks that the replica is
the same configuration (spec, arena, condition, steps, configuration hash, folder name) for
every recorded seed, never overwrites a folder, and writes ``replica.json`` beside the
parameters: per seed the ledger's success and the replica's, how many are identical, and
both runs' code versions and devices, so whatever is trained from it can say what it started
from. The ledger is never changed.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from empirics.atomic import replacing
from empirics.experiments.ledger import Ledger

__all__ = ["REPLICA_FILE", "Replica", "check_replica", "install_replica", "read_replica"]

#: the file beside a replica's parameters that says what it replicates
REPLICA_FILE = "replica.json"


@dataclass(frozen=True)
class Replica:
    """What :func:`check_replica` found: one row per seed, ``(seed, ledger success, replica
    success)``, and both runs' code versions and devices."""

    run_dir: Path
    key: tuple[str, str, str, int]  # spec, arena, condition, steps
    config_hash: str
    rows: tuple[tuple[int, float | None, float | None], ...]
    ledger_code: tuple[str, ...]
    ledger_device: tuple[str, ...]
    replica_code: tuple[str, ...]
    replica_device: tuple[str, ...]

    @property
    def name(self) -> str:
        """The run folder's name, the recorded run's."""
        return self.run_dir.name

    @property
    def identical(self) -> int:
        """Seeds whose replica success equals the ledger's exactly."""
        return sum(1 for _, a, b in self.rows if a is not None and a == b)

    def means(self) -> tuple[float, float]:
        """Mean success over seeds, ``(ledger, replica)`` (NaN where a value is missing)."""

        def mean(vals):
            vals = [v for v in vals if v is not None]
            return sum(vals) / len(vals) if vals else math.nan

        return mean(r[1] for r in self.rows), mean(r[2] for r in self.rows)

    def summary(self) -> str:
        """One line: which run, how many seeds, identical count, the two means."""
        spec, arena, cond, steps = self.key
        led, rep = self.means()
        return (
            f"replica of {spec}/{arena}/{cond} at {steps:,} steps ({len(self.rows)} seeds, "
            f"hash {self.config_hash}): success {rep:.3f} against the ledger's {led:.3f}, "
            f"{self.identical} of {len(self.rows)} seeds identical"
        )

    def document(self) -> dict[str, Any]:
        """The JSON written as :data:`REPLICA_FILE`."""
        spec, arena, cond, steps = self.key
        led, rep = self.means()
        return {
            "what": "a second run of a recorded configuration, kept for its final parameters; "
            "its outcomes are its own, not the ledger's (empirics.experiments.replica)",
            "spec": spec,
            "arena": arena,
            "condition": cond,
            "steps": steps,
            "config_hash": self.config_hash,
            "folder": self.name,
            "seeds": [s for s, _, _ in self.rows],
            "success_ledger": [a for _, a, _ in self.rows],
            "success_replica": [b for _, _, b in self.rows],
            "mean_success_ledger": led,
            "mean_success_replica": rep,
            "identical_seeds": self.identical,
            "ledger_code_version": list(self.ledger_code),
            "ledger_device": list(self.ledger_device),
            "replica_code_version": list(self.replica_code),
            "replica_device": list(self.replica_device),
        }


def _success(rec: Mapping[str, Any]) -> float | None:
    v = rec.get("success")
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _distinct(values: Sequence[Any]) -> tuple[str, ...]:
    return tuple(sorted({str(v) for v in values if v is not None}))


def check_replica(run_dir: str | Path, ledger: Ledger) -> Replica:
    """Check that ``run_dir`` replicates recorded runs of one configuration, seed by seed.

    The folder must be a finished run (:func:`empirics.experiments.runner.finished_run_records`:
    records and each seed's parameters) and not a compacted one; every record must have a
    ledger record of the same key (spec, arena, condition, seed, steps) and configuration
    hash, whose ``checkpoint`` lies in a folder of the same name as ``run_dir``.

    Raises
    ------
    ValueError
        Naming the first thing that does not hold.
    """
    from empirics.experiments.runner import finished_run_records

    run_dir = Path(run_dir)
    recs = finished_run_records(run_dir)
    keys = {(r.get("spec"), r.get("arena"), r.get("condition"), r.get("steps")) for r in recs}
    hashes = {r.get("config_hash") for r in recs}
    if len(keys) != 1 or len(hashes) != 1:
        raise ValueError(f"{run_dir}/records.json holds more than one configuration")
    (spec, arena, cond, steps), (chash,) = next(iter(keys)), hashes
    rows, theirs = [], []
    for rec in sorted(recs, key=lambda r: r.get("seed", -1)):
        seed = rec["seed"]
        led = ledger.get((spec, arena, cond, seed, steps))
        if led is None:
            raise ValueError(
                f"{spec}/{arena}/{cond} seed {seed} at {steps} steps is not in {ledger.path}: "
                "a replica stands in for a recorded run only"
            )
        if led.get("config_hash") != rec.get("config_hash"):
            raise ValueError(
                f"seed {seed}: config_hash {rec.get('config_hash')!r} differs from the ledger's "
                f"{led.get('config_hash')!r}: not the recorded configuration"
            )
        recorded = Path(str(led.get("checkpoint") or "")).parent.name
        if recorded != run_dir.name:
            raise ValueError(
                f"seed {seed}: the ledger's run folder is {recorded!r}, this one is "
                f"{run_dir.name!r}"
            )
        rows.append((seed, _success(led), _success(rec)))
        theirs.append(led)
    _refuse_compact(run_dir / f"final_seed{rows[0][0]}.npz")
    return Replica(
        run_dir=run_dir,
        key=(str(spec), str(arena), str(cond), int(steps)),
        config_hash=str(chash),
        rows=tuple(rows),
        ledger_code=_distinct(r.get("code_version") for r in theirs),
        ledger_device=_distinct(r.get("device") for r in theirs),
        replica_code=_distinct(r.get("code_version") for r in recs),
        replica_device=_distinct(r.get("device") for r in recs),
    )


def _refuse_compact(final: Path) -> None:
    from empirics.ppo import checkpoint

    if checkpoint.KEPT in checkpoint.read_meta(final):
        raise ValueError(f"{final} is compacted: a warm start needs the critics, keep the full run")


def install_replica(run_dir: str | Path, ledger: Ledger, finals_dir: str | Path) -> Replica:
    """:func:`check_replica`, then copy the folder to ``finals_dir/<name>`` with
    :data:`REPLICA_FILE` beside it; returns what was checked.

    Raises
    ------
    ValueError
        The check fails, or ``finals_dir/<name>`` exists (nothing is overwritten).
    """
    rep = check_replica(run_dir, ledger)
    dest = Path(finals_dir) / rep.name
    if dest.exists():
        raise ValueError(f"{dest} exists: a replica never replaces a kept run folder")
    tmp = dest.with_name(dest.name + ".partial")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    for f in sorted(Path(run_dir).iterdir()):
        if f.is_file() and (f.suffix in (".npz", ".json")) and f.name != REPLICA_FILE:
            shutil.copy2(f, tmp / f.name)
    with replacing(tmp / REPLICA_FILE, "w") as fh:
        json.dump(rep.document(), fh, indent=1, sort_keys=True)
        fh.write("\n")
    tmp.rename(dest)
    return rep


def read_replica(run_dir: str | Path) -> dict[str, Any] | None:
    """The :data:`REPLICA_FILE` of a run folder, or None where it is the recorded run."""
    path = Path(run_dir) / REPLICA_FILE
    if not path.is_file():
        return None
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)
