"""``ratebound train``: train one condition on one arena over seeds, as one program.

``ratebound train --arena A --condition C --seeds N --steps S`` trains seeds
``seed_offset .. seed_offset+N-1`` (those not yet in the ledger) for ``S`` environment steps
each, checkpointing the full training state every ``--checkpoint-every`` updates under
``--checkpoint-dir``; re-running the same command resumes from the last checkpoint and gives
the result an uninterrupted run would. With ``--max-wall-s`` the run stops after the chunk
that would overrun, leaving its checkpoint (exit status 3: resume later). When training ends
every seed is evaluated greedily on held-out episodes, its final parameters are written
(``final_seed<k>.npz``: agents; ``channel_seed<k>.npz``: channel) and one record per seed is
appended to the results ledger.

Under one of the paper's specs (``--spec main``, the default, or any of ``ratebound sweep
list``) the run takes that spec's arena overrides, critic and warm start, and a command line
that contradicts them is refused (:func:`apply_spec`); other spec names are free-form.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from empirics import host_cores

#: exit status of a run that stopped at ``--max-wall-s`` with its checkpoint on disk
EXIT_PAUSED = 3


def field_value(text: str) -> tuple[str, Any]:
    """``FIELD=VALUE`` as ``(field, value)``, the value read as JSON where it parses, else
    kept as a string; ValueError without an ``=``."""
    if "=" not in text:
        raise ValueError(f"expected FIELD=VALUE, got {text!r}")
    k, v = text.split("=", 1)
    try:
        value = json.loads(v)
    except json.JSONDecodeError:
        value = v
    return k, value


def _kv(text: str) -> tuple[str, Any]:
    try:
        return field_value(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _fold(given: Any, fixed: Any) -> tuple[list, tuple[str, Any, Any] | None]:
    """The command line's ``(field, value)`` pairs with a spec's ``fixed`` ones added,
    sorted, and None; or ``[]`` and the first field both set differently, as
    ``(field, spec's value, given value)``."""
    merged = dict(given)
    for field, value in fixed:
        if field in merged and merged[field] != value:
            return [], (field, value, merged[field])
        merged[field] = value
    return sorted(merged.items()), None


def layout_argument(text: str):
    """argparse type of ``--layout``: ``ProgramLayout.parse`` with its message kept."""
    from empirics.ppo.train import ProgramLayout

    try:
        return ProgramLayout.parse(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def warm_fresh_argument(text: str) -> tuple[str, ...]:
    """argparse type of ``--warm-fresh``: comma-separated part names, checked."""
    from empirics.ppo.warm_parts import check_warm_fresh

    try:
        return check_warm_fresh([t.strip() for t in text.split(",") if t.strip()])
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def configure_cli(parser: argparse.ArgumentParser) -> None:
    from empirics.ppo.train import TrainConfig

    d = TrainConfig.__dataclass_fields__
    p = parser
    p.add_argument("--arena", required=True, help="arena registry name ('toy' = test arena)")
    p.add_argument("--condition", required=True, help="channel condition (ratebound channels)")
    p.add_argument("--seeds", type=int, required=True, help="number of seeds")
    p.add_argument("--steps", type=int, required=True, help="environment steps per seed")
    p.add_argument("--seed-offset", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--spec", default="main", help="experiment spec of the ledger records")
    p.add_argument("--label", default=None, help="condition name in the ledger (default C)")
    p.add_argument(
        "--critic", choices=("ippo", "mappo"), default=None, help="default: the spec's, else ippo"
    )
    p.add_argument("--num-envs", type=int, default=d["num_envs"].default)
    p.add_argument("--rollout-len", type=int, default=d["rollout_len"].default)
    p.add_argument("--epochs", type=int, default=d["update_epochs"].default)
    p.add_argument("--minibatches", type=int, default=d["num_minibatches"].default)
    p.add_argument("--lr", type=float, default=d["lr"].default)
    p.add_argument("--hidden", default="128,128", help="trunk widths, comma separated")
    p.add_argument("--eval-episodes", type=int, default=d["eval_episodes"].default)
    p.add_argument("--arena-set", type=_kv, action="append", default=[], metavar="F=V")
    p.add_argument("--channel-set", type=_kv, action="append", default=[], metavar="F=V")
    p.add_argument("--checkpoint-dir", default="checkpoints")
    p.add_argument("--checkpoint-every", type=int, default=50, help="updates per chunk")
    p.add_argument("--max-wall-s", type=float, default=None, help="pause after this long")
    p.add_argument("--ledger", default=None, help="results ledger (default results/ledger.jsonl)")
    p.add_argument("--warm-start", default=None, help="run dir whose final params to load")
    p.add_argument(
        "--warm-fresh",
        type=warm_fresh_argument,
        default=None,
        metavar="PART[,PART]",
        help="parts of a warm start taken from the cold start instead: log_std, critics, "
        "sender, receiver (default: the spec's, else none)",
    )
    p.add_argument("--device-name", default=None, help="device label for the records")
    p.add_argument("--no-ledger", action="store_true", help="train and evaluate, record nothing")
    host_cores.add_all_cores_flag(p)
    p.add_argument(
        "--layout",
        type=layout_argument,
        default=None,
        metavar="R:M[:flat]",
        help="program layout: rollout / minibatch scan unroll, flat optimiser (default: the "
        "arena's, ProgramLayout.default_for)",
    )


def apply_spec(args: argparse.Namespace) -> str | None:
    """Fold the settings of a paper spec named by ``--spec`` into ``args``.

    A run recorded under one of the paper's specs (``ratebound sweep list``) must be the run
    that spec describes: its arena and a condition it trains, its arena overrides (for
    example ``partner_blind=false`` under ``open_channel``), its channel overrides, its
    critic, and a warm start
    exactly where the spec has one. Settings the command line leaves out are taken from the
    spec; one that contradicts it is refused. Returns the error message, or None. Other spec
    names (a CPU check, a test) are free-form and left alone.
    """
    from empirics.experiments.specs import SPECS

    spec = SPECS.get(args.spec)
    if spec is None:
        if args.critic is None:
            args.critic = "ippo"
        return None
    label = args.label or args.condition
    where = f"spec {spec.name!r}"
    if args.arena not in spec.arenas:
        return (
            f"{where} trains the arenas {list(spec.arenas)}, not {args.arena!r}; "
            "name another --spec to record a run outside the paper's specs"
        )
    if label not in spec.conditions:
        return (
            f"{where} trains the conditions {list(spec.conditions)}, not {label!r}"
            + (f" (it reads {label!r} from spec {spec.source(label)!r})"
               if label in spec.all_conditions else "")
        )  # fmt: skip
    arena_set, clash = _fold(args.arena_set, spec.arena_overrides.get(args.arena, ()))
    if clash:
        field, value, got = clash
        return f"{where} sets {field}={json.dumps(value)} on {args.arena}; got {got!r}"
    args.arena_set = arena_set
    trainer = dict(spec.trainer)
    channel_set, clash = _fold(args.channel_set, trainer.get("channel_overrides", ()))
    if clash:
        field, value, got = clash
        return f"{where} sets the channel's {field}={json.dumps(value)}; got {got!r}"
    args.channel_set = channel_set
    critic = trainer.get("critic", "ippo")
    if args.critic is not None and args.critic != critic:
        return f"{where} trains with the {critic} critic; got --critic {args.critic}"
    args.critic = critic
    source = trainer.get("warm_start")
    if source and not args.warm_start:
        return (
            f"{where} starts every seed from the final parameters of {source!r}: pass "
            "--warm-start with that run's directory (ratebound sweep run finds it)"
        )
    if args.warm_start and not source:
        return f"{where} is not a warm start; drop --warm-start or name another --spec"
    fresh = tuple(trainer.get("warm_fresh", ()))  # sorted: Spec checks it
    if args.warm_fresh is not None and tuple(args.warm_fresh) != fresh:
        return (
            f"{where} takes {list(fresh)} fresh in its warm start; "
            f"got --warm-fresh {','.join(args.warm_fresh)}"
        )
    args.warm_fresh = fresh
    return None


def config_from_args(args: argparse.Namespace):
    from empirics.ppo.train import TrainConfig

    return TrainConfig(
        arena=args.arena,
        condition=args.condition,
        arena_overrides=tuple(sorted(args.arena_set)),
        channel_overrides=tuple(sorted(args.channel_set)),
        critic=args.critic,
        total_steps=args.steps,
        num_envs=args.num_envs,
        rollout_len=args.rollout_len,
        update_epochs=args.epochs,
        num_minibatches=args.minibatches,
        lr=args.lr,
        hidden=tuple(int(w) for w in args.hidden.split(",") if w),
        eval_episodes=args.eval_episodes,
    )


def run_cli(args: argparse.Namespace) -> int:
    from empirics.experiments.ledger import Ledger, default_ledger_path
    from empirics.ppo.session import TrainSession

    if args.seeds < 1:
        print("--seeds must be >= 1", file=sys.stderr)
        return 2
    problem = apply_spec(args)
    if problem is None and args.warm_fresh and not args.warm_start:
        problem = "--warm-fresh names parts of a warm start; pass --warm-start too"
    if problem is not None:
        print(f"ratebound train: error: {problem}", file=sys.stderr)
        return 2
    config = config_from_args(args)
    label = args.label or args.condition
    ledger = None if args.no_ledger else Ledger(args.ledger or default_ledger_path())
    seeds = list(range(args.seed_offset, args.seed_offset + args.seeds))
    if ledger is not None:
        todo = [s for s in seeds if not ledger.has((args.spec, args.arena, label, s, args.steps))]
        if len(todo) < len(seeds):
            print(f"{len(seeds) - len(todo)} seed(s) already in {ledger.path}; skipping them")
        seeds = todo
    if not seeds:
        print("nothing to do: every seed is recorded")
        return 0
    envs_per_program = len(seeds) * max(config.num_envs, config.eval_episodes)
    host_cores.avoid_cpu_hang("train", args.arena, envs_per_program, args.all_cores)
    session = TrainSession(
        config,
        seeds,
        spec=args.spec,
        label=label,
        checkpoint_dir=Path(args.checkpoint_dir),
        chunk=args.checkpoint_every,
        warm_start=Path(args.warm_start) if args.warm_start else None,
        warm_fresh=args.warm_fresh or (),
        device_name=args.device_name,
        layout=args.layout,
    )
    t0 = time.perf_counter()
    done = session.train(max_wall_s=args.max_wall_s, progress=print)
    if not done:
        print(
            f"paused at update {session.updates_done}/{config.num_updates} after "
            f"{time.perf_counter() - t0:.0f} s; re-run the same command to resume"
        )
        return EXIT_PAUSED
    records = session.finish()
    for rec in records:
        line = {k: rec[k] for k in ("seed", "success", "return") if k in rec}
        if "perplexity_eval" in rec:
            line["perplexity"] = rec["perplexity_eval"]
        print(json.dumps(line))
    if ledger is not None:
        added = ledger.extend(records)
        print(f"appended {added} record(s) to {ledger.path}")
    return 0
