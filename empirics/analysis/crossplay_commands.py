"""``ratebound crossplay``: cross-play and self-play rollouts from a finished training run.

``ratebound crossplay --run-dir D`` reads the per-seed final parameters a ``ratebound
train`` run wrote (``final_seed<N>.npz`` and ``channel_seed<N>.npz``; the training
configuration, spec and condition label travel in their metadata), rolls out every seed's
greedy self-play on ``--fit-episodes`` held-out episodes, fits the alignment maps, scores
every ordered pair of seeds under every map on ``--eval-episodes`` other episodes, and saves
the self-play rollouts (``<results>/rollouts/<spec>/<arena>/<condition>/``) and the outcomes
(``<results>/crossplay/<spec>_<arena>_<condition>.npz``), which ``ratebound report`` reads.
Existing files are never overwritten with different contents.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from empirics import host_cores

_FINAL = re.compile(r"final_seed(\d+)\.npz$")


def configure_cli(parser: argparse.ArgumentParser) -> None:
    """Add the ``crossplay`` options."""
    from empirics.experiments.specs import EVAL_SPECS

    # the paper's counts: its semantics reads the self-play rollouts, its cross-play the pairs
    fit, pair = EVAL_SPECS["semantics"].episodes, EVAL_SPECS["crossplay"].episodes
    parser.add_argument("--run-dir", required=True, help="a finished training run directory")
    parser.add_argument(
        "--fit-episodes", type=int, default=fit, help=f"self-play episodes/seed ({fit})"
    )
    parser.add_argument("--eval-episodes", type=int, default=pair, help=f"episodes/pair ({pair})")
    parser.add_argument("--pair-chunk", type=int, default=64, help="pairs per compiled batch")
    parser.add_argument("--results", default=None, help="results directory (default results/)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the shuffled control")
    host_cores.add_all_cores_flag(parser)


def run_seeds(run_dir: Path) -> list[int]:
    """Seeds with a final checkpoint in ``run_dir``, ascending."""
    seeds = sorted(int(m.group(1)) for p in run_dir.iterdir() if (m := _FINAL.search(p.name)))
    if not seeds:
        raise FileNotFoundError(f"{run_dir} holds no final_seed<N>.npz: is the run finished?")
    return seeds


def run_cli(args: argparse.Namespace) -> int:
    """Run the experiment; returns the exit status."""
    from empirics.analysis.producer import CheckpointProducer, run_and_save
    from empirics.ppo import checkpoint
    from empirics.ppo.train import TrainConfig

    run_dir = Path(args.run_dir)
    if not run_dir.is_dir():
        print(f"ratebound crossplay: error: no run directory {run_dir}", file=sys.stderr)
        return 2
    try:
        seeds = run_seeds(run_dir)
        if len(seeds) < 2:
            raise ValueError(f"cross-play needs at least two seeds; {run_dir} has {seeds}")
        meta = checkpoint.read_meta(run_dir / f"final_seed{seeds[0]}.npz")
        if "config" not in meta:
            raise ValueError(f"{run_dir} checkpoints carry no training configuration")
        config = TrainConfig.from_dict(meta["config"])
        # the largest program: a seed's self-play, or a chunk of pairs (padded to full size)
        envs = max(args.fit_episodes, args.pair_chunk * args.eval_episodes)
        host_cores.avoid_cpu_hang("crossplay", config.arena, envs, args.all_cores)
        producer = CheckpointProducer.from_run_dir(config, run_dir, seeds)
        print(
            f"cross-play {config.arena}/{meta.get('label', config.condition)}: {len(seeds)} seeds, "
            f"{len(seeds) * (len(seeds) - 1)} ordered pairs, {args.eval_episodes} episodes each",
            flush=True,
        )
        paths, xpath = run_and_save(
            producer,
            seeds,
            spec=meta.get("spec", "main"),
            condition=meta.get("label", config.condition),
            fit_episodes=args.fit_episodes,
            eval_episodes=args.eval_episodes,
            root=None if args.results is None else Path(args.results),
            seed=args.seed,
            pair_chunk=args.pair_chunk,
            progress=lambda line: print(line, flush=True),
        )
    except (FileNotFoundError, FileExistsError, ValueError, KeyError) as err:
        print(f"ratebound crossplay: error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {len(paths)} self-play rollouts beside {paths[0].parent} and {xpath}")
    print(occupancy_line(paths[0].parent))
    return 0


def occupancy_line(rollout_dir: Path) -> str:
    """One line: the saved self-play rollouts' steps per context cell (mean over ordered
    pairs) and their shares (:func:`empirics.analysis.crossplay.occupancy`)."""
    from empirics.analysis.crossplay import occupancy
    from empirics.analysis.rollouts import load_selfplay

    occ = occupancy(load_selfplay(rollout_dir))
    steps = ", ".join(f"{v:.1f}" for v in occ.per_pair)
    shares = ", ".join(f"{v:.3f}" for v in occ.share)
    return f"context-cell occupancy: steps [{steps}], shares [{shares}]"
