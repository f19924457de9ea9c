r"""Measured properties of ``uav_ugv_balanced`` before any learning (CPU, scripted teams).

* the informed scripted team's success (:func:`empirics.scripted.informed_policy`), with a
  Wilson interval, and the occupancy of its episodes per context cell: steps
  :math:`N_c = \sum_{e: c_e = c} L_e` (``L_e`` the episode's length in control steps, every
  step of it a sender decision step) and shares :math:`N_c / \sum_{c'} N_{c'}`;
* the scripted no-channel floor (:func:`empirics.scripted.floor_policy`, the machinery of
  ``ratebound arena floor``) beside its geometric expectation
  (:func:`empirics.scripted.expected_floor`);
* the context draw of the held-out episode streams the rollout producer uses
  (:mod:`empirics.analysis.producer`: ``fit`` for self-play, ``eval`` for pairs): episodes
  per cell at the given counts. Those episodes are the same for every seed, so these counts
  are what cross-play's cells hold before any policy changes episode lengths.

``python -m empirics.arenas.balanced_properties --episodes 512 --out results/balanced_arena.json``
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ARENA = "uav_ugv_balanced"


def cell_occupancy(context: np.ndarray, length: np.ndarray, n_cells: int) -> dict[str, list]:
    """Episodes, steps and step shares per context cell.

    >>> cell_occupancy(np.array([0, 1, 1, 3]), np.array([10, 20, 30, 40]), 4)["steps"]
    [10, 50, 0, 40]
    """
    context = np.asarray(context, np.int64)
    length = np.asarray(length, np.int64)
    if context.shape != length.shape or context.ndim != 1:
        raise ValueError("context and length must be 1-d arrays of one length")
    if context.size and (context.min() < 0 or context.max() >= n_cells):
        raise ValueError(f"context outside 0..{n_cells - 1}")
    steps = np.bincount(context, weights=length, minlength=n_cells).astype(np.int64)
    total = int(steps.sum())
    return {
        "episodes": np.bincount(context, minlength=n_cells).astype(int).tolist(),
        "steps": steps.astype(int).tolist(),
        "share": [float(s / total) if total else float("nan") for s in steps],
    }


def episode_contexts(arena, key, episodes: int) -> np.ndarray:
    """The heading of each episode :func:`empirics.scripted.evaluate` runs from ``key``
    (its layout: episode ``e`` resets from ``split(split(key, episodes)[e])[0]``)."""
    import jax

    keys = jax.random.split(key, episodes)
    reset = jax.jit(jax.vmap(lambda k: arena.reset(jax.random.split(k)[0]).info["context"]))
    return np.asarray(reset(keys), np.int64)


def stream_contexts(arena, stream: str, episodes: int) -> np.ndarray:
    """The heading of each held-out episode of the producer's ``stream``."""
    import jax

    from empirics.analysis.producer import EPISODE_SEED, episode_keys, stream_key

    reset, _ = episode_keys(stream_key(EPISODE_SEED, stream), episodes, arena.horizon)
    return np.asarray(jax.jit(jax.vmap(lambda k: arena.reset(k).info["context"]))(reset))


def measure(episodes: int = 512, seed: int = 0, streams=(48, 256)) -> dict[str, Any]:
    """Every property in the module docstring, as JSON-able data."""
    import jax

    from empirics import arenas, scripted

    env = arenas.load(ARENA)
    key = jax.random.key(seed)
    contexts = episode_contexts(env, key, episodes)
    out: dict[str, Any] = {"arena": ARENA, "episodes": episodes, "seed": seed}
    informed = scripted.evaluate(env, scripted.informed_policy(env), key, episodes)
    res = scripted.summarize(informed)
    res.pop("second_sector")
    length = np.asarray(informed["length"])
    res["occupancy"] = cell_occupancy(contexts, length, env.n_contexts)
    res["success_per_cell"] = [
        float(np.mean(np.asarray(informed["success"])[contexts == c])) for c in range(4)
    ]
    out["informed"] = res
    floor = scripted.evaluate(env, scripted.floor_policy(env), key, episodes)
    res = scripted.summarize(floor)
    res["expected"], res["sectors_reachable"] = scripted.expected_floor(env.config)
    res["occupancy"] = cell_occupancy(contexts, np.asarray(floor["length"]), env.n_contexts)
    out["floor"] = res
    out["held_out_streams"] = {
        stream: {
            str(n): np.bincount(stream_contexts(env, stream, n), minlength=4).tolist()
            for n in streams
        }
        for stream in ("fit", "eval")
    }
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m empirics.arenas.balanced_properties")
    parser.add_argument("--episodes", type=int, default=512)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="JSON file (default: stdout)")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        print("balanced_properties: --episodes must be >= 1", file=sys.stderr)
        return 2
    from empirics.arenas.commands import import_mjx_quietly

    import_mjx_quietly()
    import jax

    from empirics.experiments.ledger import code_version

    record = {
        "what": "uav_ugv_balanced before learning: informed team, occupancy, scripted floor",
        "command": "python -m empirics.arenas.balanced_properties "
        f"--episodes {args.episodes} --seed {args.seed}",
        "code_version": code_version(),
        "device": f"{jax.devices()[0].platform}:{jax.devices()[0].device_kind}",
        **measure(args.episodes, args.seed),
    }
    text = json.dumps(record, indent=2)
    if args.out:
        Path(args.out).write_text(text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
