"""Benchmark the arenas' throughput and write one JSON record per (arena, envs).

    python benchmarks/bench_arenas.py --envs 4096 16384 65536 --out results/arena_bench
    python benchmarks/bench_arenas.py --summary --out results/arena_bench   # the table

Prints physics-only and full-step control steps per second (see empirics/arenas/bench.py)
and writes ``<out>/<arena>_<envs>_<device>_<date>.json`` atomically, refusing to overwrite an
existing file. ``CODE_VERSION`` in the environment (the tree's ``git describe``) is recorded,
since the GPU machine's copy of the tree has no git metadata.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from empirics.arenas import bench  # noqa: E402
from empirics.atomic import write_text_atomic  # noqa: E402


def write_record(out_dir: Path, record: dict) -> Path:
    device = re.sub(r"[^A-Za-z0-9]+", "-", record["device"]).strip("-")
    stamp = record["date"].replace(":", "").replace("-", "")
    path = out_dir / f"{record['arena']}_{record['envs']}_{device}_{stamp}.json"
    if path.exists():
        raise FileExistsError(f"{path} exists; refusing to overwrite a benchmark record")
    return write_text_atomic(path, json.dumps(record, indent=2, sort_keys=True) + "\n")


def scripted_record(episodes: int, seed: int = 0) -> dict:
    """The scripted floor (both variants) and every arena's informed team, one record."""
    import jax

    from empirics import arenas, scripted

    env = arenas.load("uav_ugv")
    key = jax.random.key(seed)
    out = {"episodes": episodes, "seed": seed, "floor": {}, "informed": {}}
    for label, limit in (("search", None), ("one_sector", 1)):
        pol = scripted.floor_policy(env, scripted.FloorConfig(max_sectors=limit))
        summary = scripted.summarize(scripted.evaluate(env, pol, key, episodes))
        expected, k_max = scripted.expected_floor(env.config, limit)
        out["floor"][label] = {**summary, "expected": expected, "sectors_reachable": k_max}
    out["floor"]["paper"] = {"success": 0.242, "pm": 0.037, "second_sector": 0.0}
    for name in arenas.names():
        arena = arenas.load(name)
        res = scripted.evaluate(arena, scripted.informed_policy(arena), key, episodes)
        summary = scripted.summarize(res)
        summary["drop"] = float(np.mean(np.asarray(res["drop"])))
        summary["mean_length"] = float(np.mean(np.asarray(res["length"])))
        out["informed"][name] = summary
    device = jax.devices()[0]
    out["device"] = f"{device.platform}:{getattr(device, 'device_kind', '?')}"
    out["date"] = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    out["arena"] = "scripted"
    out["envs"] = episodes
    return out


#: the issue's throughput goals on one H100/H200, full-step control steps per second
GOALS = {"uav_ugv": 5e6, "bimanual": 0.5e6, "bihumanoid": 0.25e6}


def summarise(out_dir: Path) -> str:
    """A table of every timing record under ``out_dir``: full-step and physics-only rates,
    their ratio (measured in the same run), and the goal for the arena."""
    rows = []
    for path in sorted(out_dir.glob("*.json")):
        rec = json.loads(path.read_text())
        if "full_ctrl_steps_per_s" not in rec:
            continue  # the scripted-controller records
        full, phys = rec["full_ctrl_steps_per_s"], rec["physics_ctrl_steps_per_s"]
        goal = GOALS.get(rec["arena"])
        rows.append(
            (rec["arena"], rec["envs"], rec["device"], phys, full, full / phys, goal,
             rec.get("code_version", "?"))
        )  # fmt: skip
    head = (
        f"{'arena':<11} {'envs':>6}  {'physics ctrl/s':>14} {'full ctrl/s':>12} "
        f"{'full/phys':>9} {'goal':>8} {'met':>4}  device, code"
    )
    lines = [head]
    for arena, envs, dev, phys, full, ratio, goal, ver in sorted(rows):
        met = "-" if goal is None else ("yes" if full >= goal else "no")
        goal_txt = "-" if goal is None else f"{goal:.2e}"
        lines.append(
            f"{arena:<11} {envs:>6}  {phys:>14.3e} {full:>12.3e} {ratio:>9.3f} {goal_txt:>8} "
            f"{met:>4}  {dev}, {ver}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", type=int, nargs="+", default=[4096, 16384, 65536])
    p.add_argument("--arenas", nargs="+", default=["uav_ugv", "bimanual", "bihumanoid"])
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--out", type=Path, default=Path("results/arena_bench"))
    p.add_argument(
        "--scripted",
        type=int,
        default=0,
        metavar="EPISODES",
        help="instead of timing, record the scripted floor and informed teams over EPISODES",
    )
    p.add_argument(
        "--summary", action="store_true", help="print a table of the records in --out and stop"
    )
    args = p.parse_args(argv)
    if args.summary:
        print(summarise(args.out))
        return 0
    if args.scripted:
        rec = scripted_record(args.scripted)
        rec["code_version"] = os.environ.get("CODE_VERSION", "unknown")
        print(json.dumps(rec, indent=2), flush=True)
        print(write_record(args.out, rec))
        return 0
    for name in args.arenas:
        for n in args.envs:
            rec = bench.measure(name, n, steps=args.steps)
            rec["code_version"] = os.environ.get("CODE_VERSION", "unknown")
            path = write_record(args.out, rec)
            print(
                f"{name:<11} envs {n:>6}: physics {rec['physics_ctrl_steps_per_s']:.3e} "
                f"full {rec['full_ctrl_steps_per_s']:.3e} control steps/s "
                f"(compile {rec['compile_s']['physics']:.0f}+{rec['compile_s']['full']:.0f} s, "
                f"{rec['device']}) -> {path}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
