"""Training throughput of ES against PPO on one arena and device, measured in one process.

For one arena and condition: the physics-only rate (``vmap(arena.step)`` of zero actions,
``lax.scan``-ned) at each learner's number of simultaneous environments, then each learner's
training rate over the same seeds -- PPO (``empirics.ppo.train.Trainer``, ``--num-envs``
environments per seed, the arena's default program layout) and OpenAI-ES
(``empirics.es.train.ESTrainer``, ``--population`` x ``--es-episodes`` environments per seed)
-- each as a compiling warm-up chunk and then ``--repeats`` timed chunks of the same compiled
program (best kept). A rate is environment steps per second summed over seeds, the unit both
learners' budgets are counted in, so ``ratio_es_over_ppo`` says how much faster ES spends an
equal step budget on this device; each learner's ratio to physics says how much of its time
goes to acting and learning. The wall time of ``--target-seeds`` x ``--target-steps`` is
extrapolated per learner from its measured rate plus its measured compile time.

Prints one JSON record and writes it under ``results/benchmarks/`` (or ``--out``) as a new
file named by arena, condition, seeds and device; an existing file is never overwritten.

    python benchmarks/es_vs_ppo_throughput.py --arena bimanual --condition vq_k4 --seeds 10
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import jax
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from empirics.atomic import write_new_text  # noqa: E402
from empirics.es.config import ESConfig  # noqa: E402
from empirics.es.train import ESTrainer  # noqa: E402
from empirics.overrides import field_value_argument  # noqa: E402
from empirics.ppo.session import device_label  # noqa: E402
from empirics.ppo.train import (  # noqa: E402
    TrainConfig,
    Trainer,
    physics_steps_per_second,
    seed_keys,
)


def timed_chunks(
    init: Callable, run: Callable, steps_per_chunk: int, repeats: int
) -> dict[str, object]:
    """Compile-and-first-chunk seconds, the timed chunks' seconds and the best chunk's rate
    (``steps_per_chunk`` environment steps over all seeds per chunk)."""
    t0 = time.perf_counter()
    state, _ = run(init())
    jax.block_until_ready(state)
    compile_s = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        state, metrics = run(state)
        jax.block_until_ready(state)
        times.append(time.perf_counter() - t0)
    return {
        "steps_per_s": steps_per_chunk / min(times),
        "compile_and_first_chunk_s": compile_s,
        "timed_chunks_s": times,
        "train_success_last": float(np.mean(np.asarray(metrics["train/success"])[:, -1])),
    }


def physics(arena, n_envs: int, n_steps: int) -> float:
    """Physics-only control steps per second of ``n_envs`` environments."""
    return physics_steps_per_second(arena, n_envs, n_steps, jax.random.PRNGKey(1))


def bench(args: argparse.Namespace) -> dict:
    hidden = tuple(int(w) for w in args.hidden.split(",") if w)
    overrides = tuple(sorted(args.arena_set))
    keys = seed_keys(range(args.seeds))
    big = args.target_steps
    ppo_cfg = TrainConfig(
        arena=args.arena,
        condition=args.condition,
        arena_overrides=overrides,
        num_envs=args.num_envs,
        rollout_len=args.rollout_len,
        hidden=hidden,
        total_steps=big,
    )
    es_cfg = ESConfig(
        arena=args.arena,
        condition=args.condition,
        arena_overrides=overrides,
        population=args.population,
        episodes=args.es_episodes,
        hidden=hidden,
        total_steps=big,
    )
    ppo = Trainer(ppo_cfg)
    es = ESTrainer(es_cfg)
    n_ppo = args.seeds * ppo_cfg.num_envs
    n_es = args.seeds * es_cfg.num_envs
    phys_ppo = physics(ppo.arena, n_ppo, args.rollout_len)
    phys_es = physics(es.arena, n_es, es_cfg.horizon + 1)
    r_ppo = timed_chunks(
        lambda: ppo.init(keys),
        lambda s: ppo.run(s, args.updates),
        args.seeds * args.updates * ppo_cfg.steps_per_update,
        args.repeats,
    )
    r_es = timed_chunks(
        lambda: es.init(keys),
        lambda s: es.run(s, args.generations),
        args.seeds * args.generations * es_cfg.steps_per_generation,
        args.repeats,
    )

    def wall(r: dict, cfg) -> float:
        total = args.target_seeds * cfg.steps_trained
        return total / r["steps_per_s"] + r["compile_and_first_chunk_s"]

    def rounded(r: dict) -> dict:
        return {
            "steps_per_s": round(r["steps_per_s"], 1),
            "compile_and_first_chunk_s": round(r["compile_and_first_chunk_s"], 2),
            "timed_chunks_s": [round(t, 4) for t in r["timed_chunks_s"]],
            "train_success_last": r["train_success_last"],
        }

    return {
        "bench": "es_vs_ppo_throughput",
        "arena": args.arena,
        "arena_overrides": [list(p) for p in overrides],
        "condition": args.condition,
        "device": device_label(),
        "n_seeds": args.seeds,
        "hidden": list(hidden),
        "ppo": {
            "num_envs_per_seed": ppo_cfg.num_envs,
            "rollout_len": ppo_cfg.rollout_len,
            "layout": ppo.layout.label,
            "updates_per_chunk": args.updates,
            "steps_per_update": ppo_cfg.steps_per_update,
            "n_envs_total": n_ppo,
            "physics_steps_per_s": round(phys_ppo, 1),
            **rounded(r_ppo),
            "ratio_over_physics": round(r_ppo["steps_per_s"] / phys_ppo, 4),
            "target_wall_s_extrapolated": round(wall(r_ppo, ppo_cfg), 1),
        },
        "es": {
            "population": es_cfg.population,
            "episodes": es_cfg.episodes,
            "horizon": es_cfg.horizon,
            "searched_dims": es.num_dims,
            "generations_per_chunk": args.generations,
            "steps_per_generation": es_cfg.steps_per_generation,
            "n_envs_total": n_es,
            "physics_steps_per_s": round(phys_es, 1),
            **rounded(r_es),
            "ratio_over_physics": round(r_es["steps_per_s"] / phys_es, 4),
            "target_wall_s_extrapolated": round(wall(r_es, es_cfg), 1),
        },
        "ratio_es_over_ppo": round(r_es["steps_per_s"] / r_ppo["steps_per_s"], 4),
        "target": f"{args.target_seeds} seeds x {args.target_steps:,} steps",
        "jax": jax.__version__,
    }


def write_record(rec: dict, out: Path) -> Path:
    """Write ``rec`` as a new JSON file under ``out`` (an existing file is never replaced)."""
    dev = rec["device"].split(":")[-1].split(" x")[0].replace(" ", "-")
    stem = f"es_vs_ppo_{rec['arena']}_{rec['condition']}_{rec['n_seeds']}seeds_{dev}"
    return write_new_text(out, stem, json.dumps(rec, indent=1) + "\n")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--arena", required=True)
    p.add_argument("--condition", default="vq_k4")
    p.add_argument(
        "--arena-set", type=field_value_argument, action="append", default=[], metavar="F=V"
    )
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--hidden", default="128,128")
    p.add_argument("--num-envs", type=int, default=512, help="PPO environments per seed")
    p.add_argument("--rollout-len", type=int, default=32)
    p.add_argument("--updates", type=int, default=5, help="PPO updates per timed chunk")
    p.add_argument("--population", type=int, default=256, help="ES members per generation")
    p.add_argument("--es-episodes", type=int, default=1)
    p.add_argument("--generations", type=int, default=5, help="ES generations per timed chunk")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--target-seeds", type=int, default=10)
    p.add_argument("--target-steps", type=int, default=15_000_000)
    p.add_argument("--out", default=str(REPO / "results" / "benchmarks"))
    args = p.parse_args(argv)
    if args.seeds < 1 or args.updates < 1 or args.generations < 1 or args.repeats < 1:
        p.error("--seeds, --updates, --generations and --repeats must be >= 1")
    rec = bench(args)
    print(json.dumps(rec), flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"wrote {write_record(rec, out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
