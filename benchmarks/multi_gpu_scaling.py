"""How a sweep scales over the GPUs of one host: one job per GPU, against 1 GPU in the same run.

A fixed sweep of ``--chunks`` chunks (each ``--seeds`` seeds of one condition, ``--steps``
environment steps per seed, its own seeds so no two chunks share a ledger key) is trained by
``empirics.experiments.workers.run_workers`` on the first ``k`` GPUs, for every ``k`` of
``--gpus`` that the machine has (default 1, 2, 4, 8). Each ``k`` is timed from the first
worker's start to the last one's end, compilation included, as a sweep pays it (JAX's
persistent compilation cache is off, so no measurement inherits another's programs). The
reference is ``k = 1`` in the same run; the speedup is ``T_1 / T_k`` and the efficiency
``T_1 / (k T_k)``, against the target of 0.9 (issue 9).

With ``--modes job-per-gpu,sharded`` the same sweep is also trained by one worker that sees
all ``k`` GPUs, whose trainer spreads each chunk's seeds over them (``jax.sharding``): the
alternative that job-per-GPU is meant to beat.

One command on a machine with several GPUs (``status`` lists a kind such as
``nvidia-h100-x8``)::

    python benchmarks/multi_gpu_scaling.py --out "$OUT/multi_gpu_scaling.json"

Runs in scratch folders (``--work-dir``, default a temporary one); prints one line per ``k``
and writes the JSON record. A CPU smoke run names fake devices and a tiny toy program::

    JAX_PLATFORMS=cpu python benchmarks/multi_gpu_scaling.py --devices a,b --gpus 1,2 \
        --arena toy --chunks 2 --seeds 1 --steps 256 --set num_envs=8 --set rollout_len=8 \
        --set update_epochs=1 --set num_minibatches=2 --set 'hidden=[16]' --set eval_episodes=4

(about 80 s on a busy 2-core machine; its numbers say only that the script runs).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
# the workers import the same tree, wherever the command runs from
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))
# every chunk compiles its own program, as the chunks of a sweep of distinct conditions do:
# a persistent cache filled by one measurement would speed up the next ones
os.environ.pop("JAX_COMPILATION_CACHE_DIR", None)
os.environ["JAX_ENABLE_COMPILATION_CACHE"] = "false"

from empirics.experiments.specs import Job  # noqa: E402
from empirics.experiments.workers import WorkerSettings, parse_devices, run_workers  # noqa: E402
from empirics.overrides import field_value_argument  # noqa: E402


def sweep(tag: str, arena: str, condition: str, chunks: int, seeds: int, steps: int):
    """The benchmark's chunks: ``chunks`` groups of ``seeds`` consecutive seeds, under a
    spec named by ``tag`` (one per measurement, so no record of one is skipped in another)."""
    return [
        [Job(f"bench_{tag}", arena, condition, c * seeds + s, steps) for s in range(seeds)]
        for c in range(chunks)
    ]


def measure(args, devices: list[str], k: int, mode: str, work: Path) -> dict:
    """Wall-clock seconds of the sweep on the first ``k`` devices in ``mode``."""
    tag = f"{mode.replace('-', '_')}_k{k}"
    folder = work / tag
    settings = WorkerSettings(
        ledger=str(folder / "ledger.jsonl"),
        checkpoint_dir=str(folder / "ck"),
        checkpoint_every=args.checkpoint_every,
        overrides=tuple(args.set),
    )
    folder.mkdir(parents=True, exist_ok=True)
    chunks = sweep(tag, args.arena, args.condition, args.chunks, args.seeds, args.steps)
    slots = devices[:k] if mode == "job-per-gpu" else [",".join(devices[:k])]
    t0 = time.perf_counter()
    status, outcomes = run_workers(chunks, slots, settings, max_attempts=1, progress=None)
    wall = time.perf_counter() - t0
    if status != 0:
        raise SystemExit(f"{tag}: the sweep failed ({outcomes}); logs under {folder}/ck/workers")
    return {
        "mode": mode,
        "gpus": k,
        "wall_s": round(wall, 2),
        "chunk_s": [round(o.seconds, 2) for o in outcomes],
        "env_steps_per_s": round(args.chunks * args.seeds * args.steps / wall, 1),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--devices", default="all", help="GPUs to use ('all' or a list)")
    p.add_argument("--gpus", default="1,2,4,8", help="GPU counts to time (those present)")
    p.add_argument("--modes", default="job-per-gpu", help="job-per-gpu and/or sharded")
    p.add_argument("--arena", default="uav_ugv")
    p.add_argument("--condition", default="vq_k4")
    p.add_argument("--chunks", type=int, default=8, help="chunks of the sweep (divisible by k)")
    p.add_argument("--seeds", type=int, default=25, help="seeds per chunk")
    p.add_argument("--steps", type=int, default=2_000_000, help="environment steps per seed")
    p.add_argument("--checkpoint-every", type=int, default=50)
    p.add_argument("--set", type=field_value_argument, action="append", default=[], metavar="F=V")
    p.add_argument("--work-dir", default=None, help="scratch folder (default: a temporary one)")
    p.add_argument("--out", default=None, help="write the JSON record here")
    args = p.parse_args(argv)
    devices = parse_devices(args.devices)
    counts = [int(c) for c in args.gpus.split(",") if int(c) <= len(devices)]
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    if not counts or counts[0] != 1 or any(m not in ("job-per-gpu", "sharded") for m in modes):
        p.error("--gpus must start at 1 (the reference); --modes: job-per-gpu, sharded")
    work = Path(args.work_dir or tempfile.mkdtemp(prefix="multi_gpu_scaling_"))
    rows = []
    for mode in modes:
        for k in counts:
            row = measure(args, devices, k, mode, work)
            ref = next(r for r in rows + [row] if r["mode"] == mode and r["gpus"] == 1)
            row["speedup"] = round(ref["wall_s"] / row["wall_s"], 3)
            row["efficiency"] = round(row["speedup"] / k, 3)
            rows.append(row)
            print(
                f"{mode:<12} {k} GPU(s): {row['wall_s']:8.1f} s, "
                f"{row['env_steps_per_s']:>12,.0f} env steps/s, speedup {row['speedup']:.2f}, "
                f"efficiency {row['efficiency']:.2f}",
                flush=True,
            )
    record = {
        "bench": "multi_gpu_scaling",
        "reference": "1 GPU, same sweep, same run",
        "target_efficiency": 0.9,
        "arena": args.arena,
        "condition": args.condition,
        "chunks": args.chunks,
        "seeds_per_chunk": args.seeds,
        "steps_per_seed": args.steps,
        "overrides": dict(args.set),
        "devices": devices,
        "host": platform.node(),
        "python": sys.version.split()[0],
        "rows": rows,
    }
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
