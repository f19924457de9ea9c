"""Several jobs in one program: training steps/s of 1, 2 and 4 packed jobs against physics.

For each job count ``k`` of ``--jobs``: ``k`` jobs of ``--seeds`` seeds that differ only in
one packable arena field (``--field``, its first ``k`` values of ``--values``; by default the
paper's partial arena ``bimanual_pc`` at backdrive 0, 3e-4, 1e-3 and 1e-2, the coupling
sweep's values below 1 and one more) trained as one program (``TrainSession(...,
pack=...)``'s initial state, ``Trainer.run``), timed as a
compiling warm-up chunk and then ``--repeats`` timed chunks of the same compiled program (best
kept); beside it the physics-only rate (``vmap(arena.step)`` of zero actions, ``lax.scan``-ned)
of the same total number of environments, ``k x seeds x num_envs``. ``k = 1`` is today's
unpacked program of one job. Rates are environment steps per second summed over the program.

Reported per ``k``: ``ratio_train_over_physics`` (the issue's goal: >= 0.8 at the packed
size) and ``speedup_over_one_job``, the training rate over that of ``k = 1`` in the same run
(goal: >= 1.5). With ``--phases`` each row also splits an update's time into the physics
inside its rollout, the policy and channel of the rollout, and the PPO update
(:func:`bench_phases`), which says where the rest of the physics-only rate goes. Prints
progress and one JSON record, written under ``results/benchmarks/`` (or ``--out``) as a new
file named by arena, seeds and device; an existing file is never overwritten.

On the GPU machine (MuJoCo wheels carried as ``.whl``, ``../shared/device.md``); on one
H200 it took 165 s (``results/benchmarks/packing_bimanual_pc_vq_k4_25seeds_NVIDIA-H200.json``:
three programs compiled at 30-47 s each, three physics runs of 10-15 s) and, with
``--phases`` and a cold compilation cache, 384 s (``...-H200.1.json``: compiles of 62-82 s,
physics runs of 24-25 s)::

    python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade \\
        --target "$HOME/gpu-site" .whl/*.whl && export PYTHONPATH="$HOME/gpu-site:$PWD" && \\
    python3 benchmarks/packing.py --out "$OUT"

A CPU smoke run (seconds per program, numbers meaningless)::

    python benchmarks/packing.py --arena toy --field speed --values 0.15,0.2,0.25,0.3 \\
        --seeds 2 --num-envs 8 --rollout-len 4 --jobs 1,2 --chunk 1 --out /tmp/packing
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import tempfile
import time
from pathlib import Path

import jax

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from empirics.atomic import write_new_text  # noqa: E402
from empirics.overrides import field_value_argument  # noqa: E402
from empirics.ppo.session import PackedJob, TrainSession, device_label  # noqa: E402
from empirics.ppo.train import TrainConfig, physics_steps_per_second, seed_keys  # noqa: E402

T0 = time.perf_counter()


def say(text: str) -> None:
    print(f"[{time.perf_counter() - T0:6.1f} s] {text}", flush=True)


def job_configs(args, k: int) -> list[TrainConfig]:
    """The ``k`` jobs: the command's arena and condition at the first ``k`` field values."""
    base = dict(args.arena_set)
    return [
        TrainConfig(
            arena=args.arena,
            condition=args.condition,
            arena_overrides=tuple(sorted({**base, args.field: v}.items())),
            num_envs=args.num_envs,
            rollout_len=args.rollout_len,
            total_steps=args.target_steps,
        )
        for v in args.values[:k]
    ]


def bench_packed(args, k: int, tmp: Path) -> dict:
    """One job count: physics at the packed size, then the packed training program."""
    configs = job_configs(args, k)
    seeds = tuple(range(args.seeds))
    session = TrainSession(
        configs[0],
        list(seeds),
        spec="bench0",
        checkpoint_dir=tmp,
        pack=[PackedJob(c, seeds, f"bench{i}") for i, c in enumerate(configs[1:], 1)],
    )
    trainer = session.trainer
    n_seeds = len(session.program_seeds)
    n_envs = n_seeds * args.num_envs
    say(f"{k} job(s): physics-only at {n_envs:,} environments")
    t0 = time.perf_counter()
    phys = physics_steps_per_second(
        trainer.arena, n_envs, args.physics_steps, jax.random.PRNGKey(1), repeats=args.repeats
    )
    phys_s = time.perf_counter() - t0
    say(f"{k} job(s): physics {phys:,.0f} steps/s ({phys_s:.1f} s); compiling the program")
    t0 = time.perf_counter()
    state = trainer.init(seed_keys(session.program_seeds), None, session.arena_params())
    state, _ = trainer.run(state, args.chunk)
    jax.block_until_ready(state)
    compile_s = time.perf_counter() - t0
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        state, _ = trainer.run(state, args.chunk)
        jax.block_until_ready(state)
        times.append(time.perf_counter() - t0)
    steps = n_seeds * args.chunk * configs[0].steps_per_update
    train = steps / min(times)
    say(
        f"{k} job(s): train {train:,.0f} steps/s = {train / phys:.3f} x physics "
        f"(compile + first chunk {compile_s:.1f} s, chunks {[round(t, 3) for t in times]})"
    )
    phases = bench_phases(args, trainer, state, min(times) / args.chunk, phys, n_envs)
    return {
        **({"phases": phases} if phases else {}),
        "n_jobs": k,
        "values": {args.field: list(args.values[:k])},
        "packed_fields": list(session.packed_fields),
        "n_seeds_program": n_seeds,
        "n_envs_total": n_envs,
        "physics_steps_per_s": round(phys, 1),
        "physics_bench_s": round(phys_s, 2),
        "train_steps_per_s": round(train, 1),
        "ratio_train_over_physics": round(train / phys, 4),
        "compile_and_first_chunk_s": round(compile_s, 2),
        "timed_chunks_s": [round(t, 4) for t in times],
        "updates_per_chunk": args.chunk,
    }


def rollout_program(trainer):
    """One rollout of every seed (``Trainer._rollout``, as an update starts), jitted and
    vmapped like ``Trainer.run``; it returns every trajectory leaf summed, so that nothing the
    update would read (critic values included) is eliminated as dead code."""

    def one(s):
        arena = trainer.arena_for(s.arena_params)
        env_state, key, traj = trainer._rollout(s.params, s.env_state, s.key, arena)
        return env_state, key, jax.tree.map(lambda x: x.sum(), traj)

    return jax.jit(jax.vmap(one))


def bench_phases(args, trainer, state, update_s: float, phys: float, n_envs: int) -> dict:
    r"""Where an update's time goes (``--phases``): the rollout alone timed as its own program,
    the rest of the update (GAE, the epochs of minibatch steps, the channel refresh) as the
    difference, and the physics inside the rollout from the physics-only rate:

    .. math::

        t_{update} = \underbrace{t_{physics}}_{n\,L / r_{phys}}
            + \underbrace{(t_{rollout} - t_{physics})}_{policy,\ channel}
            + \underbrace{(t_{update} - t_{rollout})}_{PPO\ update}

    with ``n`` environments and ``L`` steps per rollout. Empty without ``--phases``."""
    if not args.phases:
        return {}
    run = rollout_program(trainer)
    jax.block_until_ready(run(state))  # compile
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        for _ in range(args.chunk):
            jax.block_until_ready(run(state))
        times.append((time.perf_counter() - t0) / args.chunk)
    rollout_s = min(times)
    physics_s = n_envs * args.rollout_len / phys
    parts = {
        "physics_in_rollout_s": physics_s,
        "policy_and_channel_s": rollout_s - physics_s,
        "ppo_update_s": update_s - rollout_s,
    }
    out = {
        "update_s": round(update_s, 5),
        "rollout_s": round(rollout_s, 5),
        **{k: round(v, 5) for k, v in parts.items()},
        # from the unrounded parts: a short update's 5-place parts would not sum to it
        "shares": {k: round(v / update_s, 4) for k, v in parts.items()},
    }
    say(f"phases per update: {out}")
    return out


def values_argument(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--values takes comma-separated numbers, got {text!r}"
        ) from None
    if not values:
        raise argparse.ArgumentTypeError("--values names no value")
    return values


def jobs_argument(text: str) -> list[int]:
    try:
        ks = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--jobs takes comma-separated counts, got {text!r}"
        ) from None
    if not ks or min(ks) < 1:
        raise argparse.ArgumentTypeError(f"--jobs counts must be >= 1, got {text!r}")
    return ks


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--arena", default="bimanual_pc")
    p.add_argument("--condition", default="vq_k4")
    p.add_argument("--field", default="backdrive", help="the packable arena field jobs differ in")
    p.add_argument("--values", type=values_argument, default=[0.0, 0.0003, 0.001, 0.01])
    p.add_argument("--arena-set", type=field_value_argument, action="append", default=[])
    p.add_argument("--jobs", type=jobs_argument, default=[1, 2, 4], help="job counts, e.g. 1,2,4")
    p.add_argument("--seeds", type=int, default=25, help="seeds per job")
    p.add_argument("--num-envs", type=int, default=512)
    p.add_argument("--rollout-len", type=int, default=32)
    p.add_argument("--chunk", type=int, default=2, help="updates per timed chunk")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--physics-steps", type=int, default=64, help="control steps per physics run")
    p.add_argument("--target-steps", type=int, default=15_000_000, help="the jobs' budget")
    p.add_argument(
        "--phases",
        action="store_true",
        help="also time the rollout alone, splitting an update into physics, policy and PPO",
    )
    p.add_argument("--out", default=str(REPO / "results" / "benchmarks"))
    args = p.parse_args(argv)
    for name in ("seeds", "num_envs", "rollout_len", "chunk", "repeats", "physics_steps"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if max(args.jobs) > len(args.values):
        p.error(f"--jobs {max(args.jobs)} needs as many --values, got {len(args.values)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.gettempdir()) / "packing_bench"  # run folders named, never written
    say(f"{device_label()}: {args.arena}/{args.condition}, {args.field} in {args.values}")
    rows = [bench_packed(args, k, tmp) for k in args.jobs]
    one = next((r for r in rows if r["n_jobs"] == 1), None)
    for r in rows:
        if one is not None:
            r["speedup_over_one_job"] = round(r["train_steps_per_s"] / one["train_steps_per_s"], 4)
    rec = {
        "bench": "packing",
        "arena": args.arena,
        "condition": args.condition,
        "field": args.field,
        "device": device_label(),
        "seeds_per_job": args.seeds,
        "num_envs_per_seed": args.num_envs,
        "rollout_len": args.rollout_len,
        "rows": rows,
        "goal": "ratio_train_over_physics >= 0.8 at the packed size, speedup_over_one_job >= 1.5",
        "command": " ".join(["python3", "benchmarks/packing.py", *(argv or sys.argv[1:])]),
        "wall_s": round(time.perf_counter() - T0, 1),
        "jax": jax.__version__,
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    print(json.dumps(rec), flush=True)
    path = write_record(rec, out)
    say(f"wrote {path}")
    return 0


def write_record(rec: dict, out: Path) -> Path:
    """Write ``rec`` as a new JSON file under ``out`` (an existing file is never replaced)."""
    dev = rec["device"].split(":")[-1].split(" x")[0].replace(" ", "-")
    stem = f"packing_{rec['arena']}_{rec['condition']}_{rec['seeds_per_job']}seeds_{dev}"
    return write_new_text(out, stem, json.dumps(rec, indent=1) + "\n")


if __name__ == "__main__":
    sys.exit(main())
