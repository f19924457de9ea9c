"""Training throughput against physics-only throughput, measured in one process.

For each arena: the physics-only rate (``vmap(arena.step)`` of zero actions over the same
number of environments the training program steps, ``lax.scan``-ned), then the training
rate of ``--seeds`` seeds of one condition (a warm-up chunk that compiles, then timed
chunks), their ratio, and the wall time of 25 seeds x 15 M steps extrapolated from the
measured training rate (compile time added as measured). The rollout alone (policy, channel
and physics, no PPO update) is timed too, so the cost of an update splits into acting and
learning. ``--layout R:M[:flat]`` (repeatable) times the same training program laid out
with its rollout scan unrolled R steps, its minibatch scan M steps and, with ``flat``, the
optimiser on one flattened parameter vector (``ProgramLayout``), against the same physics
figure. Prints the figures and writes them as JSON under ``results/benchmarks/`` (or
``--out``), one file per run; an existing file is never overwritten.

    python benchmarks/bench_train.py --arena uav_ugv --condition vq_k4 --seeds 25
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import jax
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from empirics.atomic import write_new_text  # noqa: E402
from empirics.ppo.commands import layout_argument  # noqa: E402
from empirics.ppo.session import device_label  # noqa: E402
from empirics.ppo.train import (  # noqa: E402
    ProgramLayout,
    TrainConfig,
    Trainer,
    physics_steps_per_second,
    seed_keys,
)


def rollout_steps_per_second(trainer: Trainer, state, repeats: int) -> float:
    """Environment steps/s of the training rollout alone (acting + physics, no update)."""
    roll = jax.jit(jax.vmap(lambda s: trainer._rollout(s.params, s.env_state, s.key)[0]))
    jax.block_until_ready(roll(state))
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(roll(state))
        best = min(best, time.perf_counter() - t0)
    n_seeds = state.key.shape[0]
    return n_seeds * trainer.config.steps_per_update / best


def bench(
    arena: str,
    condition: str,
    seeds: int,
    num_envs: int,
    rollout_len: int,
    chunk: int,
    repeats: int,
    target_seeds: int,
    target_steps: int,
    layout: ProgramLayout | None = None,
    physics: tuple[float, float] | None = None,
) -> dict:
    """One measurement; ``physics`` = ``(steps/s, seconds)`` already measured in this process."""
    cfg = TrainConfig(
        arena=arena,
        condition=condition,
        num_envs=num_envs,
        rollout_len=rollout_len,
        total_steps=target_steps,
    )
    trainer = Trainer(cfg, layout=layout)
    n_envs = seeds * num_envs
    if physics is None:
        t0 = time.perf_counter()
        phys = physics_steps_per_second(
            trainer.arena, n_envs, rollout_len * 4, jax.random.PRNGKey(1)
        )
        phys_s = time.perf_counter() - t0
    else:
        phys, phys_s = physics
    t0 = time.perf_counter()
    state = trainer.init(seed_keys(range(seeds)))
    state, _ = trainer.run(state, chunk)
    jax.block_until_ready(state)
    compile_s = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        state, metrics = trainer.run(state, chunk)
        jax.block_until_ready(state)
        times.append(time.perf_counter() - t0)
    best = min(times)
    rollout_sps = rollout_steps_per_second(trainer, state, repeats)
    train_sps = seeds * chunk * cfg.steps_per_update / best
    per_update_s = best / chunk
    # the trained program's cost per update scales with the number of seeds it carries;
    # the extrapolation uses the rate measured at `seeds` seeds
    target_total = target_seeds * cfg.num_updates * cfg.steps_per_update
    wall = target_total / train_sps + compile_s
    return {
        "bench": "train_vs_physics",
        "arena": arena,
        "condition": condition,
        "device": device_label(),
        "n_devices": len(jax.local_devices()),
        "n_seeds": seeds,
        "num_envs_per_seed": num_envs,
        "rollout_len": rollout_len,
        "n_envs_total": n_envs,
        "physics_steps_per_s": round(phys, 1),
        "physics_bench_s": round(phys_s, 2),
        "train_steps_per_s": round(train_sps, 1),
        "ratio_train_over_physics": round(train_sps / phys, 4),
        "rollout_steps_per_s": round(rollout_sps, 1),
        "ratio_rollout_over_physics": round(rollout_sps / phys, 4),
        "per_update_s": round(per_update_s, 5),
        "rollout_share_of_update": round(
            cfg.steps_per_update * seeds / rollout_sps / per_update_s, 4
        ),
        "layout": trainer.layout.label,
        "compile_and_first_chunk_s": round(compile_s, 2),
        "timed_chunks_s": [round(t, 4) for t in times],
        "updates_per_chunk": chunk,
        "target": f"{target_seeds} seeds x {target_steps:,} steps",
        "target_wall_s_extrapolated": round(wall, 1),
        "extrapolated_from": f"train_steps_per_s at {seeds} seeds, plus measured compile",
        "train_success_last": float(np.mean(metrics["train/success"][:, -1])),
        "jax": jax.__version__,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--arena", action="append", required=True)
    p.add_argument("--condition", default="vq_k4")
    p.add_argument("--seeds", type=int, default=25)
    p.add_argument("--num-envs", type=int, default=512)
    p.add_argument("--rollout-len", type=int, default=32)
    p.add_argument("--chunk", type=int, default=5, help="updates per timed chunk")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--target-seeds", type=int, default=25)
    p.add_argument("--target-steps", type=int, default=15_000_000)
    p.add_argument(
        "--layout",
        type=layout_argument,
        action="append",
        help="R:M[:flat] program layout of one timed variant (repeatable; default: the arena's)",
    )
    p.add_argument("--out", default=str(REPO / "results" / "benchmarks"))
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for arena in args.arena:
        physics = None
        for layout in args.layout or [None]:  # None: the arena's default layout
            rec = bench(
                arena,
                args.condition,
                args.seeds,
                args.num_envs,
                args.rollout_len,
                args.chunk,
                args.repeats,
                args.target_seeds,
                args.target_steps,
                layout,
                physics,
            )
            physics = (rec["physics_steps_per_s"], rec["physics_bench_s"])
            print(json.dumps(rec), flush=True)
            write_record(rec, out, arena, args.condition, args.seeds)
    return 0


def write_record(rec: dict, out: Path, arena: str, condition: str, seeds: int) -> Path:
    """Write ``rec`` as a new JSON file under ``out`` (an existing file is never replaced)."""
    dev = rec["device"].split(":")[-1].split(" x")[0].replace(" ", "-")
    plain = rec["layout"] == ProgramLayout().label
    suffix = "" if plain else "_layout" + rec["layout"].replace(":", "-")
    stem = f"train_{arena}_{condition}_{seeds}seeds_{dev}{suffix}"
    return write_new_text(out, stem, json.dumps(rec, indent=1) + "\n")


if __name__ == "__main__":
    sys.exit(main())
