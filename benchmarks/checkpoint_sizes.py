r"""Bytes per seed of a paused run's training checkpoint, per arena, raw and packed.

A run longer than one accelerator command pauses and its ``state.npz`` travels back
(``$OUT/ck_<run>.tgz``, at most 16 MiB a file) and into the next command (inside the 64 MiB
tree that travels). ``ratebound sweep plan`` sizes the chunks of such runs from this file
(``results/benchmarks/checkpoint_sizes.json``), so that their checkpoints fit.

For each registered arena and each condition of ``--conditions``: one seed's training state
after ``--updates`` updates, written as the session writes it
(:meth:`empirics.ppo.train.Trainer.resume_leaves`: the environment state an update recomputes
is left out), then its bytes and those of the file gzip-compressed as the queue packs it. A
seed's checkpoint is its parameters and optimiser moments plus ``n`` environments, so its size
is linear in ``n``: it is measured at the two small counts of ``--measure-envs`` and read off
that line at the trainer's default ``n`` (512),

.. math::

    b(n) = b(n_1) + (n - n_1) \frac{b(n_2) - b(n_1)}{n_2 - n_1},

for the raw and the packed bytes alike. Small counts keep the CPU run short, and they avoid
the rigid arena's hang on the CPU backend at 256 or more environments per program
(``results/logs/cpu_20261219_bihumanoid_hang``). Sizes do not depend on the device; this runs
on the CPU in a few minutes::

    python benchmarks/checkpoint_sizes.py

With ``--learner es`` the same is measured for the ES learner (:mod:`empirics.es`), into
``results/benchmarks/checkpoint_sizes_es.json``. An ES seed's state is its search mean, Adam
moments and best solution beside the parameters, and holds no environments (each generation
starts fresh episodes), so it is measured once per condition at ``--updates`` generations,
with a population of 2: the state's shapes do not depend on the population, only the time a
generation takes does. The planner reads that file for ``sweep plan --learner es``.

An existing output file is never overwritten (``--out`` names another).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import gzip
import json
import sys
import tempfile
import time
from pathlib import Path

import jax

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from empirics import arenas  # noqa: E402
from empirics.atomic import write_text_atomic  # noqa: E402
from empirics.ppo import checkpoint  # noqa: E402
from empirics.ppo.train import TrainConfig, Trainer, seed_keys  # noqa: E402

DEFAULT_OUT = {
    "ppo": REPO / "results" / "benchmarks" / "checkpoint_sizes.json",
    "es": REPO / "results" / "benchmarks" / "checkpoint_sizes_es.json",
}
#: ES: the population the state is measured at (its shapes do not depend on it)
ES_POPULATION = 2


WHAT = {
    "ppo": "bytes of one seed's paused training checkpoint (state.npz as the session writes "
    "it), raw and gzip-compressed, at the trainer's default number of environments, on the "
    "line through two measured counts",
    "es": "bytes of one seed's paused ES checkpoint (state.npz as the ES session writes it: "
    "search mean, Adam moments, best solution, parameters, keys), raw and gzip-compressed; "
    "it holds no environments",
}


def stored_bytes(path: Path) -> tuple[int, int]:
    """The bytes of the checkpoint file ``path``, raw and gzip-compressed as the queue packs
    it (level 6)."""
    raw = path.read_bytes()
    return len(raw), len(gzip.compress(raw, compresslevel=6))


def state_bytes(arena: str, condition: str, updates: int, num_envs: int, tmp: Path) -> dict:
    """One seed's stored checkpoint bytes, raw and gzip-compressed, after ``updates``."""
    cfg = TrainConfig(arena=arena, condition=condition, num_envs=num_envs)
    trainer = Trainer.for_config(cfg)
    state = trainer.init(seed_keys([0]), None, None)
    if updates:
        state, _ = trainer.run(state, updates)
    jax.block_until_ready(state)
    path = tmp / f"{arena}_{condition}_{num_envs}.npz"
    checkpoint.save(path, state, {}, keep=trainer.resume_leaves(state))
    raw, packed = stored_bytes(path)
    return {"bytes": raw, "gzip_bytes": packed}


def es_state_bytes(arena: str, condition: str, generations: int, tmp: Path) -> dict:
    """One ES seed's stored checkpoint bytes, raw and gzip-compressed, after ``generations``
    (the state the ES session writes after a chunk, every leaf kept)."""
    from empirics.es.config import ESConfig
    from empirics.es.train import ESTrainer

    probe = ESConfig(arena=arena, condition=condition, population=ES_POPULATION, episodes=1)
    cfg = dataclasses.replace(probe, total_steps=probe.steps_per_generation * max(1, generations))
    trainer = ESTrainer.for_config(cfg)
    state = trainer.init(seed_keys([0]))
    if generations:
        state, _ = trainer.run(state, generations)
    jax.block_until_ready(state)
    path = tmp / f"es_{arena}_{condition}.npz"
    checkpoint.save(path, state, {})
    raw, packed = stored_bytes(path)
    return {"bytes_per_seed": raw, "gzip_bytes_per_seed": packed}


def at_default(points: dict[int, dict], n: int) -> dict:
    """The row of one arena and condition: the measured points and, on the line through
    them (module docstring), the bytes per seed at ``n`` environments."""
    (n1, a), (n2, b) = sorted(points.items())
    row = {"num_envs": n, "measured": {str(k): v for k, v in sorted(points.items())}}
    for key, out in (("bytes", "bytes_per_seed"), ("gzip_bytes", "gzip_bytes_per_seed")):
        slope = (b[key] - a[key]) / (n2 - n1)
        row[out] = round(a[key] + (n - n1) * slope)
        row[out.replace("_per_seed", "_per_env")] = round(slope, 1)
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--arenas", default=",".join(arenas.names()), help="comma-separated")
    p.add_argument("--conditions", default="vq_k4,silence", help="comma-separated")
    p.add_argument(
        "--learner", choices=tuple(DEFAULT_OUT), default="ppo", help="whose checkpoint (ppo)"
    )
    p.add_argument(
        "--updates", type=int, default=1, help="updates (ES: generations) before the save"
    )
    p.add_argument(
        "--measure-envs",
        default="32,64",
        help="the two environment counts measured (comma-separated)",
    )
    p.add_argument("--out", default=None, help="default: the learner's file in results/benchmarks")
    args = p.parse_args(argv)
    names = [a for a in args.arenas.split(",") if a]
    unknown = sorted(set(names) - set(arenas.names()) - {"toy"})
    if unknown:
        p.error(f"unknown arena(s) {unknown}; registered: {', '.join(arenas.names())}")
    if args.updates < 0:
        p.error(f"--updates must be >= 0, got {args.updates}")
    try:
        counts = sorted({int(v) for v in args.measure_envs.split(",") if v.strip()})
    except ValueError:
        counts = []
    if len(counts) != 2 or counts[0] < 1:
        p.error(f"--measure-envs takes two distinct counts >= 1, got {args.measure_envs!r}")
    default_envs = TrainConfig(arena="toy").num_envs
    out = Path(args.out) if args.out else DEFAULT_OUT[args.learner]
    if out.exists():
        p.error(f"{out} exists: it is never overwritten; pass --out to write another file")
    t0 = time.perf_counter()
    rows: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for arena in names:
            for cond in (c for c in args.conditions.split(",") if c):
                if args.learner == "es":
                    row = es_state_bytes(arena, cond, args.updates, Path(tmp))
                    row["population_measured"] = ES_POPULATION
                else:
                    points = {
                        n: state_bytes(arena, cond, args.updates, n, Path(tmp)) for n in counts
                    }
                    row = at_default(points, default_envs)
                rows.setdefault(arena, {})[cond] = row
                print(
                    f"[{time.perf_counter() - t0:6.1f} s] {arena}/{cond}: "
                    f"{row['bytes_per_seed']:,} bytes per seed, {row['gzip_bytes_per_seed']:,} "
                    "gzip",
                    flush=True,
                )
    doc = {
        "bench": "checkpoint_sizes",
        "what": WHAT[args.learner],
        "learner": args.learner,
        "updates_before_save": args.updates,
        "arenas": rows,
        "command": " ".join(["python", "benchmarks/checkpoint_sizes.py", *(argv or sys.argv[1:])]),
        "jax": jax.__version__,
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "wall_s": round(time.perf_counter() - t0, 1),
    }
    write_text_atomic(out, json.dumps(doc, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
