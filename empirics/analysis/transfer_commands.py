"""``ratebound transfer``: a finished run's agents under fresh channels, before training.

``ratebound transfer --run-dir D`` loads the final agents of every seed of run ``D`` and
evaluates them, without an update, with each ``--target`` channel freshly initialised from
the seed's own key -- the state a warm start from ``D`` begins in
(:mod:`empirics.analysis.transfer`). Targets default to the run's own condition, ``vq_k4``
with its Gaussian codebook, ``vq_k4`` with the codebook at the engineered letters, and
silence. ``--json`` prints the per-seed values instead of the table.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from empirics import host_cores

DEFAULT_TARGETS = (
    "vq_k4=vq_k4",
    "vq_k4_letters=vq_k4:init_codebook=letters",
    "silence=silence",
)


def configure_cli(parser: argparse.ArgumentParser) -> None:
    """Add the ``transfer`` options."""
    parser.add_argument("--run-dir", required=True, help="a finished training run directory")
    parser.add_argument(
        "--target",
        action="append",
        default=None,
        metavar="LABEL=CONDITION[:F=V,...]",
        help="a channel to evaluate with (repeatable; default: the run's own condition, "
        + ", ".join(DEFAULT_TARGETS)
        + ")",
    )
    parser.add_argument("--seeds", default=None, help="e.g. 0-7 or 0,3,5 (default: every seed)")
    parser.add_argument(
        "--eval-episodes", type=int, default=None, help="held-out episodes (default: the run's)"
    )
    parser.add_argument("--json", action="store_true", help="print per-seed values as JSON")
    host_cores.add_all_cores_flag(parser)


def parse_seeds(text: str) -> list[int]:
    """``"0-3,7"`` -> ``[0, 1, 2, 3, 7]``."""
    seeds: list[int] = []
    for part in filter(None, text.split(",")):
        lo, dash, hi = part.partition("-")
        try:
            seeds += list(range(int(lo), int(hi) + 1)) if dash else [int(lo)]
        except ValueError:
            raise ValueError(f"--seeds {text!r}: {part!r} is not N or N-M") from None
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds {text!r} must name distinct non-negative seeds")
    return seeds


def run_cli(args: argparse.Namespace) -> int:
    """Evaluate and print; returns the exit status."""
    from empirics.analysis.crossplay_commands import run_seeds
    from empirics.analysis.transfer import parse_target, summarise, transfer_success
    from empirics.arenas.commands import import_mjx_quietly
    from empirics.experiments.ledger import code_version
    from empirics.ppo import checkpoint

    import_mjx_quietly()  # keeps MJX's backend notices off a --json stdout
    run_dir = Path(args.run_dir)
    try:
        if not run_dir.is_dir():
            raise FileNotFoundError(f"no run directory {run_dir}")
        seeds = parse_seeds(args.seeds) if args.seeds else run_seeds(run_dir)
        meta = checkpoint.read_meta(run_dir / f"final_seed{seeds[0]}.npz")
        source = meta.get("config") or {}
        own = source.get("condition")
        texts = args.target or ([f"source={own}"] if own else []) + list(DEFAULT_TARGETS)
        targets = [parse_target(t) for t in texts]
        if args.eval_episodes is not None and args.eval_episodes < 1:
            raise ValueError(f"--eval-episodes must be >= 1, got {args.eval_episodes}")
        log = (lambda line: print(line, file=sys.stderr, flush=True)) if args.json else print
        if source:  # without one, transfer_success names the problem
            # every seed's held-out episodes run in one program
            episodes = args.eval_episodes or int(source["eval_episodes"])
            host_cores.avoid_cpu_hang(
                "transfer", source["arena"], len(seeds) * episodes, args.all_cores
            )
        values = transfer_success(
            run_dir, seeds, targets, eval_episodes=args.eval_episodes, progress=log
        )
    except (FileNotFoundError, ValueError, KeyError) as err:
        print(f"ratebound transfer: error: {err}", file=sys.stderr)
        return 2
    if args.json:
        doc = {
            "run_dir": run_dir.name,
            "source": {k: meta.get(k) for k in ("spec", "label", "config")},
            "code_version": code_version(),
            "targets": [
                {
                    "label": t.label,
                    "condition": t.condition,
                    "channel_overrides": [list(p) for p in t.channel_overrides],
                }
                for t in targets
            ],  # fmt: skip
            "per_seed": {lab: {str(s): v for s, v in per.items()} for lab, per in values.items()},
        }
        print(json.dumps(doc, indent=2, sort_keys=True))
        return 0
    print(f"{run_dir.name}: {len(seeds)} seeds, held-out success before any update")
    for t in targets:
        s = summarise(values[t.label])
        print(f"  {t.label:<16} {s['mean']:.3f} ± {s['hw']:.3f}  (n = {s['n']})")
    return 0
