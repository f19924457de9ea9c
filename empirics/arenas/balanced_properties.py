r"""Measured properties of ``uav_ugv_balanced`` before any learning (CPU, scripted teams).

* the informed scripted team's success (:func:`empirics.scripted.informed_policy`), with a
  Wilson interval, and the occupancy of its episodes per context cell: steps
  :math:`N_c = \#\{(e, t) : t < L_e,\ c_{e,t} = c\}` (``L_e`` the episode's length in
  control steps, every step of it a sender decision step; :math:`c_{e,t}` the heading at
  step ``t``), shares :math:`N_c / \sum_{c'} N_{c'}`, and the smallest share of any cell
  within any one episode;
* the scripted no-channel floor (:func:`empirics.scripted.floor_policy`, the machinery of
  ``ratebound arena floor``) beside its geometric expectation
  (:func:`empirics.scripted.expected_floor`);
* the start headings of the held-out episode streams the rollout producer uses
  (:mod:`empirics.analysis.producer`: ``fit`` for self-play, ``eval`` for pairs), episodes
  per start heading at the given counts (the same episodes for every seed); with the heading
  turning every step the cells' steps do not depend on them, with a start heading held all
  episode (``turn_every = 0``) they are the cells' episodes.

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


def episode_cells(start: np.ndarray, length: np.ndarray, turn_every: int) -> np.ndarray:
    r"""The context cell of every decision step of every episode, concatenated:
    :math:`c_t = (c_0 + \lfloor t / \tau \rfloor) \bmod 4` for :math:`t < L_e`
    (``turn_every = 0``: :math:`c_0` throughout), as ``uav_ugv_balanced`` turns its heading.

    >>> episode_cells(np.array([3, 1]), np.array([5, 2]), 1).tolist()
    [3, 0, 1, 2, 3, 1, 2]
    """
    start = np.asarray(start, np.int64)
    length = np.asarray(length, np.int64)
    if start.shape != length.shape or start.ndim != 1:
        raise ValueError("start and length must be 1-d arrays of one length")
    if np.any(length < 0) or int(turn_every) < 0:
        raise ValueError("lengths and turn_every must be >= 0")
    parts = []
    for c0, n in zip(start, length):
        t = np.arange(n)
        parts.append((c0 + (t // turn_every if turn_every else np.zeros_like(t))) % 4)
    return np.concatenate(parts) if parts else np.zeros(0, np.int64)


def cell_occupancy(
    start: np.ndarray, length: np.ndarray, turn_every: int, n_cells: int = 4
) -> dict[str, Any]:
    """Steps and step shares per context cell over all episodes, and the smallest share any
    cell has within any one episode (the per-episode balance the turning heading builds in).

    >>> occ = cell_occupancy(np.array([0, 2]), np.array([8, 5]), 1)
    >>> occ["steps"], occ["min_episode_share"]
    ([3, 3, 4, 3], 0.2)
    """
    cells = episode_cells(start, length, turn_every)
    steps = np.bincount(cells, minlength=n_cells)
    total = int(steps.sum())
    per_episode = [
        np.bincount(episode_cells(start[i : i + 1], length[i : i + 1], turn_every), minlength=4)
        for i in range(len(start))
        if length[i] > 0
    ]
    return {
        "steps": steps.astype(int).tolist(),
        "share": [float(v / total) if total else float("nan") for v in steps],
        "min_episode_share": float(min((c.min() / c.sum() for c in per_episode), default=np.nan)),
        "start_heading_episodes": np.bincount(start, minlength=n_cells).astype(int).tolist(),
    }


def episode_contexts(arena, key, episodes: int) -> np.ndarray:
    """The start heading of each episode :func:`empirics.scripted.evaluate` runs from ``key``
    (its layout: episode ``e`` resets from ``split(split(key, episodes)[e])[0]``)."""
    import jax

    keys = jax.random.split(key, episodes)
    reset = jax.jit(jax.vmap(lambda k: arena.reset(jax.random.split(k)[0]).info["context"]))
    return np.asarray(reset(keys), np.int64)


def stream_contexts(arena, stream: str, episodes: int) -> np.ndarray:
    """The start heading of each held-out episode of the producer's ``stream``."""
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
    tau = int(env.config.turn_every)
    res["occupancy"] = cell_occupancy(contexts, length, tau)
    res["success_per_start_heading"] = [
        float(np.mean(np.asarray(informed["success"])[contexts == c])) for c in range(4)
    ]
    out["informed"] = res
    floor = scripted.evaluate(env, scripted.floor_policy(env), key, episodes)
    res = scripted.summarize(floor)
    res["expected"], res["sectors_reachable"] = scripted.expected_floor(env.config)
    res["occupancy"] = cell_occupancy(contexts, np.asarray(floor["length"]), tau)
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
