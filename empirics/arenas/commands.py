"""``ratebound arena``: the arenas' specification, the scripted floor, a benchmark, pictures.

Subcommands::

    ratebound arena spec [--json]                  the values the code uses, per arena
    ratebound arena floor [--episodes 512] [--json]   the uncoupled arena's scripted floor
    ratebound arena informed [--episodes 512] [--json]  informed scripted team per arena
    ratebound arena follower [--gain G ...] [--json]  silent following receiver, contact arenas
    ratebound arena disclosure --arena A [--set F=V ...] [--episodes 512] [--json] [--out F]
                                                   bits about the target the physics discloses
    ratebound arena listening [--arena A] [--set F=V ...] [--json] [--out F]
                                                   silent team: decode one contact reading, act
    ratebound arena ceiling [--arena bimanual_pc] [--json]  a silent team's geometric ceiling
    ratebound arena pivot [--arena A] [--set F=V ...] [--json] [--out F]
                                                   the ceiling's silent strategy, in physics
    ratebound arena tour [--arena A] [--set F=V ...] [--json] [--out F]
                                                   a team that knows nothing passes every target
    ratebound arena bench --envs N [--arena NAME]  physics-only and full-step control steps/s
    ratebound arena render [--out DIR]             PNG frames of every arena

Rendering needs an OpenGL backend. On a GPU machine: ``MUJOCO_GL=egl``. On a CPU machine:
``apt-get install -y libosmesa6`` and then ``MUJOCO_GL=osmesa PYOPENGL_PLATFORM=osmesa``
(``render`` sets ``MUJOCO_GL=osmesa`` itself when ``MUJOCO_GL`` is unset).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from typing import Any

import numpy as np

from empirics.overrides import field_value_argument


def _spec(args) -> int:
    from empirics import arenas

    names = [args.arena] if args.arena else list(arenas.names())
    out = {name: arenas.load(name).spec() for name in names}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for name, spec in out.items():
            print(f"[{name}]")
            for key, value in spec.items():
                print(f"  {key:<22} {value}")
    return 0


def _floor(args) -> int:
    import jax

    from empirics import arenas, scripted

    env = arenas.load("uav_ugv")
    floor = scripted.FloorConfig(max_sectors=args.max_sectors)
    out = scripted.evaluate(
        env, scripted.floor_policy(env, floor), jax.random.key(args.seed), args.episodes
    )
    result = scripted.summarize(out)
    expected, k_max = scripted.expected_floor(env.config, args.max_sectors)
    result["expected"] = expected
    result["sectors_reachable"] = k_max
    result["paper"] = {"success": 0.242, "pm": 0.037, "second_sector": 0.0}
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        lo, hi = result["ci95"]
        print(
            f"scripted floor over {args.episodes} episodes: success {result['success']:.3f} "
            f"[{lo:.3f}, {hi:.3f}], second sector in {100 * result['second_sector']:.1f}%; "
            f"geometric expectation {expected:.3f} ({k_max} sectors reachable); "
            "paper: 0.242 +- 0.037, 0%"
        )
    return 0


def _informed(args) -> int:
    import jax

    from empirics import arenas, scripted

    names = [args.arena] if args.arena else list(arenas.names())
    result = {}
    for name in names:
        env = arenas.load(name)
        out = scripted.evaluate(
            env, scripted.informed_policy(env), jax.random.key(args.seed), args.episodes
        )
        result[name] = scripted.summarize(out)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for name, r in result.items():
            lo, hi = r["ci95"]
            print(f"{name:<12} informed success {r['success']:.3f} [{lo:.3f}, {hi:.3f}]")
    return 0


def _follower(args) -> int:
    import jax

    from empirics import arenas, scripted

    names = [args.arena] if args.arena else sorted(scripted.FOLLOWER_GAIN)
    result: dict[str, dict[str, dict]] = {}
    for name in names:
        env = arenas.load(name)
        gains = args.gain if args.gain else [scripted.FOLLOWER_GAIN[name]]
        result[name] = {}
        for gain in gains:
            policy = scripted.follower_policy(env, gain)
            out = scripted.evaluate(env, policy, jax.random.key(args.seed), args.episodes)
            r = scripted.summarize(out)
            r.pop("second_sector")
            r["drop"] = float(np.mean(np.asarray(out["drop"])))
            result[name][f"{gain:g}"] = r
            if not args.json:
                lo, hi = r["ci95"]
                print(
                    f"{name:<12} gain {gain:<5g} silent success {r['success']:.3f} "
                    f"[{lo:.3f}, {hi:.3f}], drops {r['drop']:.3f}",
                    flush=True,
                )
    if args.json:
        from empirics.experiments.ledger import code_version

        dev = jax.devices()[0]
        record = {
            "what": "success without a channel: informed sender, receiver following itself",
            "command": " ".join(
                ["ratebound arena follower", f"--episodes {args.episodes}", f"--seed {args.seed}"]
                + ([f"--arena {args.arena}"] if args.arena else [])
                + [f"--gain {g:g}" for g in args.gain or []]
                + ["--json"]
            ),
            "code_version": code_version(),
            "device": f"{dev.platform}:{dev.device_kind}",
            "seed": args.seed,
            "arenas": result,
        }
        print(json.dumps(record, indent=2))
    return 0


def _disclosure_key(arena: str, overrides) -> str:
    """The entry name of a measurement: the arena, then its sorted overrides.

    >>> _disclosure_key("bimanual", [("partner_blind", False), ("backdrive", 0.5)])
    'bimanual[backdrive=0.5,partner_blind=False]'
    """
    items = sorted(overrides)
    return arena + (f"[{','.join(f'{k}={v}' for k, v in items)}]" if items else "")


@dataclasses.dataclass(frozen=True)
class _Measurement:
    """What a measurement stored by key in a JSON file (``--out``) starts from: its arena, its
    entry name, the file as read, the code version and where progress goes."""

    env: Any
    overrides: list
    key: str
    existing: dict
    version: str
    stream: Any

    def say(self, line: str) -> None:
        print(line, file=self.stream, flush=True)


def _begin_measurement(args) -> _Measurement:
    """Refuse an entry already in ``--out`` (unless ``--replace``) and load the arena, before
    any work; read the code version now, before the tree can change under a long run."""
    from empirics import arenas
    from empirics.provenance import code_version

    overrides = sorted(dict(args.set).items())
    key = _disclosure_key(args.arena, overrides)
    existing = _read_json_object(args.out) if args.out else {}
    if key in existing.get("measurements", {}) and not args.replace:
        raise ValueError(f"{args.out} already holds {key!r}; pass --replace to measure it anew")
    env = arenas.load(args.arena, **dict(overrides))
    stream = sys.stderr if args.json else sys.stdout  # a --json stdout stays JSON
    return _Measurement(env, overrides, key, existing, code_version(), stream)


def _finish_measurement(args, m: _Measurement, record: dict, what: str) -> dict:
    """Add the version and device to ``record``, print it under ``--json`` and store it under
    its key in ``--out`` (atomically, every other entry kept)."""
    import jax

    dev = jax.devices()[0]
    record = {**record, "code_version": m.version, "device": f"{dev.platform}:{dev.device_kind}"}
    if args.json:
        print(json.dumps(record, indent=2))
    if args.out:
        from empirics.atomic import write_text_atomic

        m.existing.setdefault("measurements", {})[m.key] = record
        m.existing["what"] = what
        write_text_atomic(args.out, json.dumps(m.existing, indent=2, sort_keys=True) + "\n")
    return record


def _disclosure(args) -> int:
    from empirics.analysis import disclosure

    m = _begin_measurement(args)
    result = disclosure.measure(
        m.env,
        overrides=m.overrides,
        episodes=args.episodes,
        seed=args.seed,
        stride=args.stride,
        progress=m.say,
    )
    record = {
        **result.to_dict(),
        "episodes": args.episodes,
        "seed": args.seed,
        "stride": args.stride,
    }
    what = (
        "bits about the hidden variable reaching the blind agent through the physics: "
        "max over probes of H(T) - held-out cross-entropy (ratebound arena disclosure)"
    )
    record = _finish_measurement(args, m, record, what)
    if not args.json:
        lo, hi = record["ci95"]
        print(
            f"{m.key}: disclosure {record['bits']:.3f} bits [{lo:.3f}, {hi:.3f}] "
            f"(probe {record['probe']}); best probe team success {record['best_probe_success']:.3f}"
        )
    return 0


def _listening(args) -> int:
    from empirics.analysis import listening

    m = _begin_measurement(args)
    result = listening.measure(
        m.env,
        overrides=m.overrides,
        train_episodes=args.train_episodes,
        episodes=args.episodes,
        seed=args.seed,
        stride=args.stride,
        progress=m.say,
    )
    record = {**result.to_dict(), "seed": args.seed, "stride": args.stride}
    what = (
        "success of a team without a channel whose receiver decodes the target from one "
        "observation of the contact, then acts as if informed (ratebound arena listening)"
    )
    _finish_measurement(args, m, record, what)
    return 0


def _pivot(args) -> int:
    from empirics import scripted
    from empirics.analysis import pivot

    m = _begin_measurement(args)
    result = pivot.measure(
        m.env,
        overrides=m.overrides,
        train_episodes=args.train_episodes,
        episodes=args.episodes,
        seed=args.seed,
        swing_rate=scripted.PIVOT_SWING if args.swing is None else args.swing,
        progress=m.say,
    )
    record = {**result.to_dict(), "seed": args.seed}
    what = (
        "success of a team without a channel whose receiver parks at one point in every "
        "episode while the informed sender swings the bar about it (ratebound arena pivot)"
    )
    _finish_measurement(args, m, record, what)
    return 0


def _tour(args) -> int:
    from empirics.analysis import tour

    m = _begin_measurement(args)
    result = tour.measure(
        m.env,
        overrides=m.overrides,
        train_episodes=args.train_episodes,
        episodes=args.episodes,
        seed=args.seed,
        progress=m.say,
    )
    record = {**result.to_dict(), "seed": args.seed}
    what = (
        "success of a team that reads nothing of the target: both hands carry the bar along "
        "one fixed loop past every target in turn (ratebound arena tour)"
    )
    _finish_measurement(args, m, record, what)
    return 0


def _configuration_argument(p: argparse.ArgumentParser) -> None:
    """``--set F=V`` (repeatable): the arena configuration a measurement is made on."""
    p.add_argument(
        "--set",
        type=field_value_argument,
        action="append",
        default=[],
        metavar="F=V",
        help="arena configuration field (repeatable)",
    )


def _stored_arguments(p: argparse.ArgumentParser) -> None:
    """``--out F``, ``--replace`` and ``--json`` of a measurement stored by key
    (:func:`_begin_measurement`, :func:`_finish_measurement`)."""
    p.add_argument("--out", default=None, help="JSON file to add this measurement to")
    p.add_argument("--replace", action="store_true", help="replace an entry already in --out")
    p.add_argument("--json", action="store_true")


def _read_json_object(path: str) -> dict:
    from pathlib import Path

    p = Path(path)
    if not p.exists():
        return {}
    try:
        data = json.loads(p.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path} is not JSON ({err.msg} at line {err.lineno})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path} must hold a JSON object")
    return data


def _ceiling(args) -> int:
    import dataclasses

    from empirics import arenas
    from empirics.analysis import silent_ceiling

    env = arenas.load(args.arena)
    if not hasattr(env, "hand_start"):
        raise ValueError(f"the silent ceiling is defined for the bimanual arenas, not {args.arena}")
    result = {k: dataclasses.asdict(v) for k, v in silent_ceiling.for_arena(env).items()}
    record = {
        "what": "fraction of targets a silent team reaches at best, its receiver parked at one "
        "point every episode and the informed sender swinging the bar about it (geometry "
        "only: empirics/analysis/silent_ceiling.py)",
        "arena": args.arena,
        **result,
    }
    if args.json:
        print(json.dumps(record, indent=2))
    else:
        for name, r in result.items():
            point = tuple(round(v, 3) for v in r["receiver_xy"])
            print(
                f"{args.arena} {name} bar: {r['fraction']:.2f} of the targets "
                f"{list(r['reached'])} from receiver point {point}"
            )
    return 0


def _bench(args) -> int:
    from empirics import arenas, host_cores
    from empirics.arenas import bench as bench_arenas

    names = [args.arena] if args.arena else list(arenas.names())
    records = []
    for name in names:
        for n in args.envs:
            # warned, not pinned: pinning would change what the benchmark measures
            host_cores.warn_of_cpu_hang(
                "arena bench", name, n, "run under `taskset -c 0` to use one core"
            )
            rec = bench_arenas.measure(name, n, steps=args.steps, seed=args.seed)
            records.append(rec)
            if not args.json:
                print(
                    f"{name:<12} envs {n:>7}: physics {rec['physics_ctrl_steps_per_s']:.3e}, "
                    f"full {rec['full_ctrl_steps_per_s']:.3e} control steps/s "
                    f"({rec['device']})",
                    flush=True,
                )
    if args.json:
        print(json.dumps(records, indent=2))
    return 0


def _render(args) -> int:
    from empirics import render

    paths = render.render_all(args.out, names=[args.arena] if args.arena else None)
    for path in paths:
        print(path)
    return 0


def configure_cli(parser: argparse.ArgumentParser) -> None:
    from empirics import render

    # MuJoCo reads MUJOCO_GL once, when first imported, and building this parser imports it
    # (the follower choices come from empirics.scripted): choose the render backend first
    render._gl_default()
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = __doc__.split("\n\n", 1)[1]
    sub = parser.add_subparsers(dest="action", required=True)
    p = sub.add_parser("spec", help="the values the code uses, per arena")
    p.add_argument("--json", action="store_true")
    p.add_argument("--arena", default=None, help="one registry name (default: all)")
    p.set_defaults(func=_spec)
    p = sub.add_parser("floor", help="the uncoupled arena's scripted no-channel floor")
    p.add_argument("--episodes", type=int, default=512)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--max-sectors", type=int, default=None, help="sectors to try (default: while time lasts)"
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_floor)
    p = sub.add_parser("informed", help="informed scripted team's success per arena")
    p.add_argument("--episodes", type=int, default=512)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--arena", default=None)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_informed)
    p = sub.add_parser(
        "follower", help="success without a channel: informed sender, receiver following itself"
    )
    p.add_argument("--episodes", type=int, default=256)
    p.add_argument("--seed", type=int, default=0)
    from empirics.scripted import FOLLOWER_GAIN  # the arenas with a follower policy

    p.add_argument("--arena", default=None, choices=sorted(FOLLOWER_GAIN))
    p.add_argument(
        "--gain",
        type=float,
        action="append",
        default=None,
        help="follower gain (repeatable; default: the arena's, scripted.FOLLOWER_GAIN)",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_follower)
    p = sub.add_parser(
        "disclosure", help="bits about the hidden variable that reach the blind agent physically"
    )
    p.add_argument("--arena", required=True, help="registry name")
    _configuration_argument(p)
    p.add_argument("--episodes", type=int, default=512, help="half train the predictor, half score")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--stride", type=int, default=2, help="keep every stride-th observation")
    _stored_arguments(p)
    p.set_defaults(func=_disclosure)
    p = sub.add_parser(
        "listening", help="silent team that decodes the target from one contact observation"
    )
    p.add_argument("--arena", default="bimanual_pc", choices=("bimanual", "bimanual_pc"))
    _configuration_argument(p)
    p.add_argument("--train-episodes", type=int, default=256, help="episodes the decoders fit")
    p.add_argument("--episodes", type=int, default=256, help="held-out episodes of the team")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--stride", type=int, default=2, help="steps between candidate reads")
    _stored_arguments(p)
    p.set_defaults(func=_listening)
    p = sub.add_parser(
        "pivot", help="silent team: receiver parked at one point, the sender swings the bar"
    )
    p.add_argument("--arena", default="bimanual_pc", choices=("bimanual", "bimanual_pc"))
    _configuration_argument(p)
    p.add_argument("--train-episodes", type=int, default=64, help="episodes that pick the point")
    p.add_argument("--episodes", type=int, default=256, help="held-out episodes of the team")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--swing", type=float, default=None, help="turn per step, in step_len / span (1.4)"
    )
    _stored_arguments(p)
    p.set_defaults(func=_pivot)
    p = sub.add_parser("tour", help="team that knows nothing: the bar carried past every target")
    p.add_argument("--arena", default="bimanual_pc", choices=("bimanual", "bimanual_pc"))
    _configuration_argument(p)
    p.add_argument("--train-episodes", type=int, default=64, help="episodes that pick the radius")
    p.add_argument("--episodes", type=int, default=256, help="held-out episodes of the team")
    p.add_argument("--seed", type=int, default=0)
    _stored_arguments(p)
    p.set_defaults(func=_tour)
    p = sub.add_parser("ceiling", help="geometric ceiling of a silent team on a bimanual arena")
    p.add_argument("--arena", default="bimanual_pc")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_ceiling)
    p = sub.add_parser("bench", help="physics-only and full-step control steps per second")
    p.add_argument("--envs", type=int, nargs="+", required=True)
    p.add_argument("--arena", default=None)
    p.add_argument("--steps", type=int, default=100, help="control steps per timed scan")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_bench)
    p = sub.add_parser(
        "render",
        help="PNG frames of every arena (MUJOCO_GL=egl on GPU; osmesa on CPU, "
        "apt-get install -y libosmesa6)",
    )
    p.add_argument("--out", default="results/pictures")
    p.add_argument("--arena", default=None)
    p.set_defaults(func=_render)


def import_mjx_quietly() -> None:
    """Import MJX with its optional-backend notices ("Failed to import warp") sent to stderr,
    so that ``--json`` output on stdout stays parseable."""
    import contextlib

    with contextlib.redirect_stdout(sys.stderr):
        from mujoco import mjx  # noqa: F401


def run_cli(args) -> int:
    if getattr(args, "action", None) == "render":
        from empirics import render

        render._gl_default()  # must precede MuJoCo's first import
    import_mjx_quietly()
    try:
        return int(args.func(args) or 0)
    except ValueError as err:
        print(f"ratebound arena: {err}", file=sys.stderr)
        return 2
