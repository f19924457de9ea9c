"""Seconds a training run spends beyond its steady chunks, with and without the session's
cuts to them, measured in one run on one device.

One short run (arena, condition, seeds, ``--updates`` updates) is trained twice, each time in
a fresh process so that neither finds the other's compiled programs:

* ``reference``: chunks of exactly ``--chunk`` updates, so that where ``--chunk`` does not
  divide the updates a shorter last chunk compiles a program of its own, a checkpoint after
  every chunk and the held-out evaluation compiled after the last chunk;
* ``session``: what ``TrainSession`` does now as the device queue runs it, the chunk its rule
  picks (the divisor of the updates nearest ``--chunk``, ``empirics.ppo.session._chunk_size``),
  a checkpoint after ``--save-every-s`` seconds of training (and at the end) and the
  evaluation compiled on a thread of its own while the chunks train.

Both copy only the stored leaves off the device at a checkpoint; each reports per write the
seconds of that copy and of the files. Per variant: the wall seconds from building the
session to the end of ``finish()``, the chunks' seconds (``train_wall_s``) and their steady
part (``compute_s``, the first chunk left out), every phase outside the chunks and the
checkpoints' parts and a SHA-256 of the trained state (:func:`state_digest`); then
``ratio_session_over_reference`` of the wall seconds and whether the two states agree bit for
bit (``same_state``: the CPU tests show chunk length changes nothing there; on a GPU two scan
lengths are two programs). ``--repeat`` trains the session's way once more in a third
process: ``repeat_same_state`` says whether one program on one device reproduces its own
state, the premise of comparing GPU records bit for bit. The defaults (30 updates in chunks of
8: a last chunk of 6 for the reference, chunks of 6 for the session) cost about three minutes
on one GPU for 25 seeds of ``bimanual_pc``, and ``--repeat`` about one more.

Prints one JSON record and writes it under ``results/benchmarks/`` (or ``--out``) as a new
file named by arena, condition, seeds and device; an existing file is never overwritten.

    python benchmarks/session_overhead.py --arena bimanual_pc --condition vq_k4 --seeds 25
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from empirics.atomic import write_new_text  # noqa: E402

VARIANTS = ("reference", "session")
#: the session's way again, in a process of its own (``--repeat``): the same program twice
REPEAT = "session_repeat"


def state_digest(state) -> str:
    """SHA-256 over every leaf of a training state, its dtype, shape and bytes in tree
    order: equal digests are the same state bit for bit."""
    import hashlib

    import jax
    import numpy as np

    h = hashlib.sha256()
    for leaf in jax.tree_util.tree_leaves(state):
        a = np.asarray(leaf)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def measure(args: argparse.Namespace, variant: str) -> dict:
    """Train and finish the run as ``variant`` in this process; its seconds and phases."""
    from empirics.ppo.session import TrainSession
    from empirics.ppo.train import TrainConfig

    probe = TrainConfig(arena=args.arena, condition=args.condition, num_envs=args.num_envs,
                        rollout_len=args.rollout_len)  # fmt: skip
    cfg = TrainConfig(
        arena=args.arena,
        condition=args.condition,
        num_envs=args.num_envs,
        rollout_len=args.rollout_len,
        total_steps=args.updates * probe.steps_per_update,
        **({} if args.eval_episodes is None else {"eval_episodes": args.eval_episodes}),
    )
    with tempfile.TemporaryDirectory() as ck:
        t0 = time.perf_counter()
        s = TrainSession(cfg, list(range(args.seeds)), checkpoint_dir=Path(ck), chunk=args.chunk)
        if variant == "reference":
            s.chunk, s.compile_eval_ahead = min(args.chunk, cfg.num_updates), False
        else:
            s.save_every_s = args.save_every_s
        assert s.train()
        t_train = time.perf_counter()
        digest = state_digest(s.state)
        records = s.finish()
        t1 = time.perf_counter()
    ahead = s.__dict__.get("_eval_ahead")
    return {
        "variant": variant,
        "device": s.device_name,
        "updates": cfg.num_updates,
        "chunk": s.chunk,
        "chunks": -(-cfg.num_updates // s.chunk),
        "wall_s": round(t1 - t0, 3),
        "to_end_of_training_s": round(t_train - t0, 3),
        "finish_s": round(t1 - t_train, 3),
        "train_wall_s": round(s.train_wall_s, 3),
        "compute_s": round(s.compute_s, 3),
        "phases_s": {k: round(v, 3) for k, v in s.phase_seconds().items()},
        "checkpoints": {k: round(v, 3) for k, v in s.checkpoint_seconds().items()},
        "eval_compiled_ahead_s": None if ahead is None else round(ahead[1].get("seconds", 0), 3),
        "success": [r["success"] for r in records],
        "state_sha256": digest,
    }


def child_env(env: dict[str, str]) -> dict[str, str]:
    """``env`` with the repository first on ``PYTHONPATH``, keeping what was there (on the
    device machine, the unpacked wheels' folder)."""
    path = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH", "")) if p)
    return {**env, "PYTHONPATH": path}


def bench(args: argparse.Namespace) -> dict:
    """Both variants, each in a process of its own, and the ratio of their wall seconds."""
    out = {}
    for variant in (*VARIANTS, *((REPEAT,) if args.repeat else ())):
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "r.json"
            run_as = "session" if variant == REPEAT else variant
            cmd = [sys.executable, __file__, *args.argv, "--variant", run_as, "--to", str(path)]
            subprocess.run(cmd, check=True, env=child_env(os.environ))
            out[variant] = json.loads(path.read_text())
            print(f"{variant}: {out[variant]['wall_s']:.1f} s", file=sys.stderr)
    ref, new = out["reference"], out["session"]
    return {
        "benchmark": "session_overhead",
        "arena": args.arena,
        "condition": args.condition,
        "seeds": args.seeds,
        "num_envs": args.num_envs,
        "device": new["device"],
        "same_success": ref["success"] == new["success"],
        "same_state": ref["state_sha256"] == new["state_sha256"],
        **(
            {"repeat_same_state": out[REPEAT]["state_sha256"] == new["state_sha256"]}
            if REPEAT in out
            else {}
        ),
        "ratio_session_over_reference": round(new["wall_s"] / ref["wall_s"], 4),
        **out,
    }


def write_record(rec: dict, out: Path) -> Path:
    """Write ``rec`` as a new JSON file under ``out`` (an existing file is never replaced)."""
    device = rec["device"].split(":", 1)[-1].split(" x")[0].replace(" ", "-")
    stem = f"session_overhead_{rec['arena']}_{rec['condition']}_{rec['seeds']}seeds_{device}"
    return write_new_text(out, stem, json.dumps(rec, indent=1) + "\n")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--arena", default="bimanual_pc")
    p.add_argument("--condition", default="vq_k4")
    p.add_argument("--seeds", type=int, default=25)
    p.add_argument("--num-envs", type=int, default=512)
    p.add_argument("--rollout-len", type=int, default=32)
    p.add_argument("--eval-episodes", type=int, default=None)
    p.add_argument("--updates", type=int, default=30, help="updates of the run")
    p.add_argument("--chunk", type=int, default=8, help="the reference's updates per chunk")
    p.add_argument("--save-every-s", type=float, default=60.0, help="the session's checkpoints")
    p.add_argument(
        "--repeat",
        action="store_true",
        help="train the session's way a second time, in a fresh process, and say whether the "
        "two final states agree bit for bit",
    )
    p.add_argument("--out", type=Path, default=REPO / "results" / "benchmarks")
    p.add_argument("--variant", choices=VARIANTS, help=argparse.SUPPRESS)
    p.add_argument("--to", type=Path, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    for name in ("seeds", "num_envs", "rollout_len", "updates", "chunk"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    from empirics.ppo.commands import save_every_problem

    if (problem := save_every_problem(args.save_every_s)) is not None:
        p.error(problem)
    if args.chunk > args.updates:
        p.error(f"--chunk {args.chunk} is more than the run's {args.updates} updates")
    from empirics.arenas import names

    if args.arena not in (*names(), "toy"):
        p.error(f"unknown arena {args.arena!r}")
    if args.variant is not None:
        args.to.write_text(json.dumps(measure(args, args.variant)))
        return 0
    # a variant's process reads the same arguments and writes no record
    args.argv = [a for a in argv if a != "--repeat"]
    rec = bench(args)
    print(json.dumps(rec, indent=1))
    print(f"wrote {write_record(rec, args.out)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
