"""A resumable ES run of several seeds: the PPO session's chunks, checkpoints and records.

:class:`ESSession` is :class:`empirics.ppo.session.TrainSession` with the ES program in place
of the PPO trainer: generations run in chunks of one compiled program, the full state
(search mean, Adam state, keys, generation counter) is written after each chunk and a new
session on the same run directory resumes from it, bit for bit. ``finish()`` evaluates every
seed on the PPO trainer's held-out episodes, writes final parameters of the PPO structure and
returns ledger records that carry ``learner: "es"`` and the ES hyperparameters.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from empirics.es.config import LEARNER, ESConfig, es_spec
from empirics.es.train import ESTrainer
from empirics.ppo.session import TrainSession, _chunk_size, device_label

#: the record fields naming the ES hyperparameters (all of them also in ``config_hash``)
HYPERPARAMETERS: tuple[str, ...] = ("population", "episodes", "sigma", "lr", "weight_decay")


class ESSession(TrainSession):
    """One resumable ES run of ``config`` over ``seeds`` (no warm starts)."""

    def __init__(
        self,
        config: ESConfig,
        seeds: list[int],
        *,
        spec: str = es_spec("main"),
        label: str | None = None,
        checkpoint_dir: Path = Path("checkpoints"),
        chunk: int = 50,
        warm_start: Path | None = None,
        warm_fresh: tuple[str, ...] = (),
        device_name: str | None = None,
        layout: Any = None,
    ):
        """As :class:`TrainSession`; ``warm_start``, ``warm_fresh`` and ``layout`` exist so
        that one call builds either session, and must be left unset."""
        from empirics.provenance import code_version, config_hash

        if warm_start or warm_fresh or layout is not None:
            raise ValueError("an ES session has no warm start, fresh parts or program layout")
        self._built_at = time.perf_counter()  # TrainSession.phase_seconds' setup

        self.code_version = code_version()
        self.config = config
        self.seeds = [int(s) for s in seeds]
        self.spec = spec
        self.label = label or config.condition
        self.warm_start = None
        self.warm_fresh = ()
        self.device_name = device_name or device_label()
        self.trainer = ESTrainer.for_config(config)
        self.layout = self.trainer.layout
        self.config_hash = config_hash({"train": config.to_dict(), "warm_start": ""})
        first, last = self.seeds[0], self.seeds[-1]
        seeds_txt = f"{first}-{last}" if len(self.seeds) > 1 else f"{first}"
        name = (
            f"{spec}_{config.arena}_{self.label}_seeds{seeds_txt}_{config.total_steps}"
            f"_{self.config_hash[:8]}"
        )
        self.run_dir = Path(checkpoint_dir) / name
        self.chunk = _chunk_size(config.num_updates, chunk)
        self.state = None
        self.history = {}
        self.train_wall_s = 0.0
        self.compute_s = 0.0
        self.compute_updates = 0

    def finish(self) -> list[dict[str, Any]]:
        """The PPO session's records, each with the learner, its hyperparameters and its
        budget in generations; the program's rate is ``es_throughput_steps_per_s`` (the
        PPO rate's field feeds the sweep planner's PPO throughput fit)."""
        records = super().finish()
        cfg = self.config
        for rec in records:
            rec["learner"] = LEARNER
            rec["algorithm"] = "open_es"
            rec.update({name: getattr(cfg, name) for name in HYPERPARAMETERS})
            rec["generations"] = cfg.generations
            rec["steps_per_generation"] = cfg.steps_per_generation
            rec["searched_dims"] = self.trainer.num_dims
            rate = rec.pop("throughput_steps_per_s", None)
            if rate is not None:
                rec["es_throughput_steps_per_s"] = rate
        with open(self.run_dir / "records.json", "w") as fh:
            json.dump(records, fh, indent=1, allow_nan=False)
        return records


__all__ = ["HYPERPARAMETERS", "ESSession", "es_spec"]
