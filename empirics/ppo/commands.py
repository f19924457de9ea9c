"""``ratebound train``: train one condition on one arena over seeds, as one program.

``ratebound train --arena A --condition C --seeds N --steps S`` trains seeds
``seed_offset .. seed_offset+N-1`` (those not yet in the ledger) for ``S`` environment steps
each, checkpointing the full training state every ``--checkpoint-every`` updates under
``--checkpoint-dir``; re-running the same command resumes from the last checkpoint and gives
the result an uninterrupted run would. With ``--max-wall-s`` the run stops after the chunk
that would overrun, leaving its checkpoint (exit status 3: resume later). When training ends
every seed is evaluated greedily on held-out episodes, its final parameters are written
(``final_seed<k>.npz``: agents; ``channel_seed<k>.npz``: channel) and one record per seed is
appended to the results ledger. The records' ``wall_s`` counts the update chunks alone;
before its per-seed lines the run prints what it spent beyond them, by phase
(:func:`outside_chunks_line`), which a command on the device must budget as well.

Under one of the paper's specs (``--spec main``, the default, or any of ``ratebound sweep
list``) the run takes that spec's arena overrides, critic and warm start, and a command line
that contradicts them is refused (:func:`apply_spec`); other spec names are free-form.

Nothing is compiled before the whole run is known to be recordable: every value of the command
line (:func:`argument_problem`, :func:`config_problem`), the arena, channel and their
overrides (the session is built), the record each seed would get (:func:`planned_record`,
checked by the ledger's own rules), the warm start's files, and the ledger itself. A seed the
ledger holds is skipped only where its record has this run's configuration hash; under
another hash the command is refused, since a different configuration is a new experiment and
needs a spec of its own. ``--ledger`` names the ledger; without it the repository's own
``results/ledger.jsonl`` is used only from the repository's root folder
(:func:`empirics.experiments.ledger.ledger_for_writing`).

``--pack SPEC[:F=V[,F=V]]`` (repeatable) trains more *jobs* in the same program: each is this
command under spec ``SPEC`` (a paper spec brings its own arena overrides, as under ``--spec``)
with the arena fields ``F=V`` set on top of ``--arena-set``. Packed jobs may differ only in
packable arena fields (:mod:`empirics.ppo.packing`; for example the bimanual arenas'
``backdrive`` below 1), in channel fields that set only its first parameters (``vq``'s
``init_codebook``) and, all starting from the one ``--warm-start``, in the parts each spec
takes fresh (the warm-start controls); each keeps its seeds' keys, first state,
configuration hash, run folder and ledger records as if run alone; the records add
``n_jobs_program``. Every job is checked as the command's own is, before anything is
compiled.

Two identical commands on one machine share a run folder: the second waits for the first
(an exclusive lock on the folder) and then finds its seeds recorded. A run whose keys another
run recorded while it trained (say, on another machine into a merged ledger) appends the rest
and says so; its own records stay in the run folder's ``records.json``. Errors are one line on
stderr; a usage error exits 2.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import json
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from empirics import host_cores
from empirics.overrides import field_value_argument

#: exit status of a run that stopped at ``--max-wall-s`` with its checkpoint on disk
EXIT_PAUSED = 3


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


def pack_argument(text: str) -> tuple[str, tuple[tuple[str, Any], ...]]:
    """argparse type of ``--pack``: ``SPEC[:F=V[,F=V]]`` -> ``(spec, ((F, V), ...))``, each
    value read as :func:`~empirics.overrides.field_value` reads it.

    >>> pack_argument("coupling:backdrive=0.05,proprio_noise=1e-4")
    ('coupling', (('backdrive', 0.05), ('proprio_noise', 0.0001)))
    >>> pack_argument("pilot_b")
    ('pilot_b', ())
    """
    spec, _, rest = text.partition(":")
    if not spec.strip():
        raise argparse.ArgumentTypeError(f"--pack takes SPEC[:F=V[,F=V]], got {text!r}")
    sets = []
    for item in rest.split(",") if rest else ():
        sets.append(field_value_argument(item.strip()))
    return spec.strip(), tuple(sets)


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
    p.add_argument("--hidden", default="128,128", help="trunk widths, comma separated (>= 1)")
    p.add_argument("--eval-episodes", type=int, default=d["eval_episodes"].default)
    p.add_argument(
        "--arena-set", type=field_value_argument, action="append", default=[], metavar="F=V"
    )
    p.add_argument(
        "--channel-set", type=field_value_argument, action="append", default=[], metavar="F=V"
    )
    p.add_argument(
        "--pack",
        type=pack_argument,
        action="append",
        default=[],
        metavar="SPEC[:F=V[,F=V]]",
        help="one more job in the same program: this command under spec SPEC with the arena "
        "fields F=V (repeatable; jobs may differ only in packable arena fields)",
    )
    p.add_argument("--checkpoint-dir", default="checkpoints")
    p.add_argument(
        "--checkpoint-every",
        type=int,
        default=50,
        help="updates per chunk (the divisor of the run's updates nearest it, within 2x)",
    )
    p.add_argument("--max-wall-s", type=float, default=None, help="pause after this long")
    p.add_argument(
        "--save-every-s",
        type=float,
        default=0.0,
        help="seconds of training between checkpoints (0: after every chunk; a pause and the "
        "end always write one)",
    )
    p.add_argument(
        "--ledger",
        default=None,
        help="ledger to append to, created if missing (default results/ledger.jsonl, only "
        "from the repository's root)",
    )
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
    p.add_argument(
        "--check",
        action="store_true",
        help="run every check (arguments, spec, packing, arena, channel, records, ledger, "
        "warm start), say what would train, and stop before anything is compiled",
    )
    host_cores.add_all_cores_flag(p)
    from empirics.es.commands import add_es_flags

    add_es_flags(p)  # --learner {ppo,es} and the ES hyperparameters
    add_distributed_flags(p)
    p.add_argument(
        "--layout",
        type=layout_argument,
        default=None,
        metavar="R:M[:flat]",
        help="program layout: rollout / minibatch scan unroll, flat optimiser (default: the "
        "arena's, ProgramLayout.default_for)",
    )


def add_distributed_flags(p: argparse.ArgumentParser) -> None:
    """``--coordinator HOST:PORT --num-processes N --process-id I`` and the heartbeat
    timeout of a run over several processes (:mod:`empirics.ppo.distributed`)."""
    g = p.add_argument_group(
        "several processes (jax.distributed; else JAX_COORDINATOR_ADDRESS, JAX_NUM_PROCESSES, "
        "JAX_PROCESS_ID, or an srun step of several tasks)"
    )
    g.add_argument("--coordinator", default=None, metavar="HOST:PORT", help="process 0's address")
    g.add_argument("--num-processes", type=int, default=None, metavar="N")
    g.add_argument("--process-id", type=int, default=None, metavar="I")
    g.add_argument(
        "--heartbeat-timeout-s",
        type=int,
        default=100,
        help="a process silent this long is taken for dead and the run stops (default 100)",
    )


def join_processes(args: argparse.Namespace):
    """The :class:`~empirics.ppo.distributed.ProcessGroup` of the command line or the
    environment, joined (``jax.distributed.initialize``); None for one process.

    Raises ValueError for flags or variables that name no run of several processes, and
    RuntimeError where the processes cannot join.
    """
    from empirics.ppo import distributed

    group = distributed.process_group(args.coordinator, args.num_processes, args.process_id)
    if group is None:
        return None
    if args.heartbeat_timeout_s < 1:
        raise ValueError(f"--heartbeat-timeout-s must be >= 1, got {args.heartbeat_timeout_s}")
    try:
        distributed.initialize(group, heartbeat_s=args.heartbeat_timeout_s)
    except Exception as err:  # JAX raises several types for an unreachable coordinator
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise RuntimeError(
            f"process {group.process_id} of {group.num_processes} could not join the "
            f"coordinator {group.coordinator} ({group.source}): {first}"
        ) from None
    return group


def apply_spec(args: argparse.Namespace) -> str | None:
    """Fold the settings of a paper spec named by ``--spec`` into ``args``.

    A run recorded under one of the paper's specs (``ratebound sweep list``) must be the run
    that spec describes: its arena and a condition it trains, its arena overrides (for
    example ``partner_blind=false`` under ``open_channel``), its channel overrides, its
    critic, and a warm start
    exactly where the spec has one. Settings the command line leaves out are taken from the
    spec; one that contradicts it is refused. Returns the error message, or None. Other spec
    names (a CPU check, a test) are free-form and left alone, except those beginning
    ``es_``: they are the ledger specs of ES runs (:func:`empirics.es.config.es_spec`), and a
    run named so by hand would share their ledger keys.
    """
    from empirics.es.config import SPEC_PREFIX
    from empirics.experiments.specs import SPECS

    if args.spec.startswith(SPEC_PREFIX):
        return (
            f"spec {args.spec!r}: names beginning {SPEC_PREFIX} are the ledger specs of ES "
            f"runs; train spec {args.spec.removeprefix(SPEC_PREFIX)!r} with --learner es"
        )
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


def hidden_widths(text: str) -> tuple[int, ...]:
    """``--hidden`` as widths: ``"64, 32"`` is ``(64, 32)``; ValueError unless every
    comma-separated entry is an int >= 1 and there is at least one.

    >>> hidden_widths("64, 32")
    (64, 32)
    """
    try:
        widths = tuple(int(w) for w in text.split(",") if w.strip())
    except ValueError:
        raise ValueError(f"--hidden takes comma-separated widths, got {text!r}") from None
    if not widths or min(widths) < 1:
        raise ValueError(f"--hidden widths must be ints >= 1, got {text!r}")
    return widths


def save_every_problem(seconds: float) -> str | None:
    """Why ``--save-every-s`` cannot take ``seconds``, as a one-line message; or None.

    >>> save_every_problem(60.0) is None, save_every_problem(0.0) is None
    (True, True)
    >>> save_every_problem(-1.0)
    '--save-every-s must be a finite number of seconds >= 0, got -1.0'
    """
    if math.isfinite(seconds) and seconds >= 0:
        return None
    return f"--save-every-s must be a finite number of seconds >= 0, got {seconds}"


def argument_problem(args: argparse.Namespace) -> str | None:
    """The first value of the command line no run can take, as a one-line message; or None.

    Every count is at least one, the first seed is not negative, ``--hidden`` names widths,
    ``--max-wall-s`` is a positive number and ``--save-every-s`` one not negative. Checked
    before anything is built or compiled, since a run that trains and then cannot be
    recorded costs its whole budget.
    """
    counts = {
        "--seeds": args.seeds,
        "--steps": args.steps,
        "--num-envs": args.num_envs,
        "--rollout-len": args.rollout_len,
        "--epochs": args.epochs,
        "--minibatches": args.minibatches,
        "--eval-episodes": args.eval_episodes,
        "--checkpoint-every": args.checkpoint_every,
    }
    for flag, value in counts.items():
        if value < 1:
            return f"{flag} must be >= 1, got {value}"
    if args.seed_offset < 0:
        return f"--seed-offset must be >= 0, got {args.seed_offset}"
    if args.max_wall_s is not None and not (math.isfinite(args.max_wall_s) and args.max_wall_s > 0):
        return f"--max-wall-s must be a finite number of seconds > 0, got {args.max_wall_s}"
    problem = save_every_problem(args.save_every_s)
    if problem is not None:
        return problem
    try:
        hidden_widths(args.hidden)
    except ValueError as err:
        return str(err)
    if args.warm_fresh and not args.warm_start:
        return "--warm-fresh names parts of a warm start; pass --warm-start too"
    if getattr(args, "pack", None) and getattr(args, "learner", "ppo") != "ppo":
        return "--pack packs jobs of the PPO trainer; drop --pack or --learner"
    return None


def pack_job_args(args: argparse.Namespace) -> tuple[list[argparse.Namespace], str | None]:
    """The command line of every job of the program, the command's own first, each with its
    spec's settings folded in (:func:`apply_spec`): ``--pack SPEC:F=V`` is the command under
    ``--spec SPEC`` with ``F=V`` added to ``--arena-set`` (replacing a value set there).
    Every job starts from ``--warm-start`` where one is given (each takes fresh the parts its
    spec names; a spec without a warm start is refused by :func:`apply_spec`). Returns
    ``(jobs, None)`` or ``([], the first job's problem)``. Call it before :func:`apply_spec`
    has changed ``args``."""
    jobs = []
    for spec, sets in [(args.spec, ())] + list(args.pack):
        job = copy.copy(args)
        job.spec = spec
        job.arena_set = sorted({**dict(args.arena_set), **dict(sets)}.items())
        problem = apply_spec(job)
        if problem is not None:
            where = "" if not jobs else f"--pack {spec}: "
            return [], where + problem
        jobs.append(job)
    return jobs, None


#: TrainConfig's real-valued fields and the range each must lie in (beyond being finite)
_RANGES: Mapping[str, tuple[str, Callable[[float], bool]]] = {
    "lr": ("> 0", lambda v: v > 0),
    "max_grad_norm": ("> 0", lambda v: v > 0),
    "clip_eps": ("> 0", lambda v: v > 0),
    "gamma": ("in [0, 1]", lambda v: 0 <= v <= 1),
    "gae_lambda": ("in [0, 1]", lambda v: 0 <= v <= 1),
    "vf_coef": (">= 0", lambda v: v >= 0),
    "ent_coef": (">= 0", lambda v: v >= 0),
    "msg_ent_coef": (">= 0", lambda v: v >= 0),
}


def config_problem(config: Any) -> str | None:
    """What a ``TrainConfig`` holds that no run can train with, as a one-line message; or None.

    The checks ``TrainConfig`` itself leaves out: every real-valued coefficient finite and in
    its range (:data:`_RANGES`: a learning rate of -1 would train, diverge and be recorded),
    every trunk width and the evaluation episodes at least one (none would leave the success
    rate a NaN that the ledger refuses after training).

    >>> from empirics.ppo.train import TrainConfig
    >>> config_problem(TrainConfig(lr=float("nan")))
    'lr must be a finite number > 0, got nan'
    >>> config_problem(TrainConfig()) is None
    True
    """
    for name, (where, ok) in _RANGES.items():
        value = getattr(config, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and ok(value)):
            return f"{name} must be a finite number {where}, got {value!r}"
    if not config.hidden or min(config.hidden) < 1:
        return f"hidden widths must be >= 1, got {list(config.hidden)}"
    if config.eval_episodes < 1:
        return f"eval_episodes must be >= 1, got {config.eval_episodes}"
    return None


def config_from_args(args: argparse.Namespace):
    """The ``TrainConfig`` of the command line; ValueError names a bad setting."""
    from empirics.ppo.train import TrainConfig

    if args.minibatches < 1:  # TrainConfig would divide by it
        raise ValueError(f"num_minibatches must be >= 1, got {args.minibatches}")
    config = TrainConfig(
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
        hidden=hidden_widths(args.hidden),
        eval_episodes=args.eval_episodes,
    )
    problem = config_problem(config)
    if problem is not None:
        raise ValueError(problem)
    return config


def planned_record(session: Any, seed: int, job: Any = None) -> dict[str, Any]:
    """The ledger's required fields of the record ``session.finish()`` writes for ``seed``
    (of ``job``, one of a packed session's ``jobs``; default the session's own), its metrics
    (success, wall time) at placeholder values.

    The ledger's rules (:func:`empirics.experiments.ledger.validate_record`) are applied to it
    before training, so a run whose records the ledger would refuse (a negative seed, an empty
    spec, label or device name) is refused before it costs its budget.
    """
    job = session if job is None else job
    return {
        "spec": job.spec,
        "arena": job.config.arena,
        "condition": job.label,
        "seed": int(seed),
        "steps": job.config.total_steps,
        "success": 0.0,
        "config_hash": job.config_hash,
        "code_version": session.code_version,
        "device": session.device_name,
        "wall_s": 0.0,
    }


def configuration_clash(
    recorded: Mapping[int, Mapping[str, Any]],
    session: Any,
    rehash: Callable[[Path], str],
) -> str | None:
    """Why the ledger's records of some of this run's seeds are not records of this run's
    configuration, as a one-line message; None where every one carries its hash.

    A record whose warm start is the same source folder at another path (the run folder as
    another machine named it) is compared with this configuration's hash under that path,
    ``rehash(path)``, since the path enters the hash but not what is trained.
    """
    ours = session.config_hash
    warm = getattr(session, "warm_start", None)
    under: dict[str, str] = {}
    differ: dict[str, list[int]] = {}
    for seed, rec in sorted(recorded.items()):
        theirs, want = str(rec["config_hash"]), ours
        source = rec.get("warm_start")
        if theirs != ours and warm is not None and source and Path(source).name == warm.name:
            if source not in under:
                under[source] = rehash(Path(source))
            want = under[source]
        if theirs != want:
            differ.setdefault(theirs, []).append(seed)
    if not differ:
        return None
    rec = next(iter(recorded.values()))
    key = (rec["spec"], rec["arena"], rec["condition"], rec["steps"])
    which = "; ".join(f"seeds {seeds} under {h}" for h, seeds in differ.items())
    return (
        f"{key} is recorded with another configuration ({which}); this command's hashes "
        f"{ours}. A different configuration is a new experiment: name a new --spec to record "
        "it, or rerun with the recorded settings"
    )


def warm_start_problem(warm_start: str | None, seeds: Sequence[int]) -> str | None:
    """Why ``--warm-start`` cannot start ``seeds`` (no such folder, or a seed's
    ``final_seed<s>.npz`` missing), as a one-line message; or None."""
    if not warm_start:
        return None
    folder = Path(warm_start)
    if not folder.is_dir():
        return f"--warm-start {folder}: no such folder"
    missing = [s for s in seeds if not (folder / f"final_seed{s}.npz").is_file()]
    if missing:
        return f"--warm-start {folder} holds no final_seed<s>.npz for seeds {missing}"
    return None


def _refuse(problem: str, status: int = 2) -> int:
    print(f"ratebound train: error: {problem}", file=sys.stderr)
    return status


def run_cli(args: argparse.Namespace) -> int:
    """Check everything, then train, evaluate and record; returns the exit status."""
    started = time.perf_counter()
    from empirics.experiments.ledger import (
        InvalidRecordError,
        Ledger,
        exclusive_lock,
        ledger_for_writing,
        record_key,
        validate_record,
    )

    problem = argument_problem(args)
    if problem is not None:
        return _refuse(problem)
    job_args, problem = pack_job_args(args)
    if problem is not None:
        return _refuse(problem)
    args = job_args[0]
    try:  # before anything starts JAX's backend
        group = join_processes(args)
    except ValueError as err:
        return _refuse(str(err))
    except RuntimeError as err:
        return _refuse(str(err), status=1)
    es = getattr(args, "learner", "ppo") == "es"
    try:
        if es:  # OpenAI-ES on the same networks; records under spec es_<spec>
            from empirics.es.commands import prepare
            from empirics.es.session import ESSession as session_class

            problem, config = prepare(args)
            if problem is not None:
                return _refuse(problem)
        else:
            from empirics.ppo.session import TrainSession as session_class

            config = config_from_args(args)
        # every job's (spec, configuration, parts of the warm start taken fresh); its own first
        jobs = [(args.spec, config, tuple(args.warm_fresh or ()))] + [
            (j.spec, config_from_args(j), tuple(j.warm_fresh or ())) for j in job_args[1:]
        ]
        ledger = None if args.no_ledger else Ledger(ledger_for_writing(args.ledger))
    except (ValueError, TypeError) as err:  # a bad setting, or no ledger named (LedgerError)
        return _refuse(str(err))
    label = args.label or args.condition

    def session_for(todo: Sequence[Sequence[int]], warm_start: Path | None = None):
        """The session training seeds ``todo[j]`` of job ``j`` (jobs with none left out)."""
        from empirics.ppo.packing import packed_session
        from empirics.ppo.session import PackedJob

        warm = warm_start or (Path(args.warm_start) if args.warm_start else None)
        program = [
            PackedJob(c, tuple(s), sp, label, fresh)
            for (sp, c, fresh), s in zip(jobs, todo, strict=True)
        ]
        session = packed_session(
            session_class,
            program,
            checkpoint_dir=Path(args.checkpoint_dir),
            chunk=args.checkpoint_every,
            warm_start=warm,
            warm_fresh=args.warm_fresh or (),
            device_name=args.device_name,
            layout=args.layout,
        )
        session.save_every_s = args.save_every_s
        return session

    def job_runs(session: Any) -> list[Any]:
        return list(getattr(session, "jobs", [session]))

    seeds = list(range(args.seed_offset, args.seed_offset + args.seeds))
    try:  # builds the arena and channel (unknown names and fields), compiles nothing
        session = session_for([seeds] * len(jobs))
        for job in job_runs(session):
            for s in seeds:
                try:
                    validate_record(planned_record(session, s, job))
                except InvalidRecordError as err:
                    return _refuse(f"the ledger would refuse this run's records: {err}")
        held = {} if ledger is None else {record_key(r): r for r in ledger.records()}
    except (ValueError, TypeError) as err:  # an unknown name or field, a record refused
        return _refuse(str(err))
    keys, todo, n_recorded = {}, [], 0
    for j, job in enumerate(job_runs(session)):
        job_keys = {s: record_key(planned_record(session, s, job)) for s in seeds}
        recorded = {s: held[k] for s, k in job_keys.items() if k in held}
        clash = configuration_clash(
            recorded,
            job,
            lambda path, j=j: session_for([seeds[:1]] * len(jobs), path).jobs[j].config_hash,
        )
        if clash is not None:
            return _refuse(clash)
        todo.append([s for s in seeds if s not in recorded])
        keys.update({(j, s): job_keys[s] for s in todo[-1]})
        n_recorded += len(recorded)
    if n_recorded:
        print(f"{n_recorded} seed(s) already in {ledger.path}; skipping them")
    if not keys:
        print("nothing to do: every seed is recorded")
        return 0
    problem = warm_start_problem(args.warm_start, sorted({s for t in todo for s in t}))
    if problem is not None:
        return _refuse(problem)
    if args.check:
        print(check_line(args, [(sp, t) for (sp, _, _), t in zip(jobs, todo, strict=True)]))
        return 0
    if todo != [seeds] * len(jobs):
        try:
            session = session_for(todo)
        except (ValueError, TypeError) as err:
            return _refuse(str(err))
    envs_per_program = len(keys) * max(config.num_envs, config.eval_episodes)
    host_cores.avoid_cpu_hang("train", args.arena, envs_per_program, args.all_cores)
    session.run_dir.mkdir(parents=True, exist_ok=True)

    def waiting() -> None:
        print(
            f"ratebound train: another process is training {session.run_dir}; waiting for it",
            file=sys.stderr,
            flush=True,
        )

    from empirics.ppo import distributed

    # a run of several processes: process 0 alone locks, decides and writes
    writer = group is None or distributed.is_writer()
    lock = exclusive_lock(session.run_dir, on_wait=waiting) if writer else contextlib.nullcontext()
    with lock:
        try:  # the run waited for, if any, may have recorded them
            done = writer and ledger is not None and all(ledger.has(k) for k in keys.values())
        except ValueError as err:  # the ledger no longer reads cleanly (LedgerError)
            return _refuse(str(err))
        if distributed.writer_says(done) if group is not None else done:
            print(f"nothing to do: every seed was recorded in {ledger.path} meanwhile")
            return 0
        if group is None:
            return _train_and_record(session, ledger, args.max_wall_s, started)
        try:
            return _train_and_record(session, ledger if writer else None, args.max_wall_s, started)
        except distributed.DisagreementError as err:
            return _refuse(str(err))
        except Exception as err:  # a peer died: the next collective fails (gloo, NCCL)
            text = str(err).strip()
            first = text.splitlines()[0] if text else ""
            distributed.stop(
                f"ratebound train: error: process {group.process_id} of {group.num_processes} "
                f"stops: the distributed run failed ({type(err).__name__}: {first:.300}); "
                "another process has probably died, see its log; re-run every process to "
                "resume from the last checkpoint"
            )
            raise  # not reached


def check_line(args: argparse.Namespace, todo: Sequence[tuple[str, Sequence[int]]]) -> str:
    """What ``ratebound train --check`` found: the program's jobs (spec, seeds still to train)
    that every check passed, before anything was compiled. A spec outside the paper's
    (``ratebound sweep list``; an ES run's ``es_<spec>`` counts as its spec) is marked
    free-form, since a misspelt spec name would otherwise record a run under a new one.

    >>> ns = argparse.Namespace(arena="toy", condition="vq_k4", steps=64)
    >>> check_line(ns, [("main", [0, 1, 2]), ("x", [3, 5])])
    'check passed: toy/vq_k4 x 64 steps: main seeds 0-2, x (free-form spec) seeds 3,5'
    >>> check_line(ns, [("es_main", [])])
    'check passed: toy/vq_k4 x 64 steps: es_main recorded'
    """

    def seeds(s: Sequence[int]) -> str:
        if not s:
            return "recorded"
        run = list(s) == list(range(s[0], s[0] + len(s)))
        text = f"{s[0]}-{s[-1]}" if run and len(s) > 1 else ",".join(map(str, s))
        return f"seed{'s' if len(s) > 1 else ''} {text}"

    from empirics.es.config import SPEC_PREFIX
    from empirics.experiments.specs import SPECS

    def name(spec: str) -> str:
        known = spec in SPECS or spec.removeprefix(SPEC_PREFIX) in SPECS
        return spec if known else f"{spec} (free-form spec)"

    jobs = ", ".join(f"{name(spec)} {seeds(s)}" for spec, s in todo)
    return f"check passed: {args.arena}/{args.condition} x {args.steps:,} steps: {jobs}"


def outside_chunks_line(
    setup_s: float, phases: Mapping[str, float], saves: Mapping[str, float] | None = None
) -> str:
    """The line ``ratebound train`` prints of the seconds a run spent outside its update
    chunks, which the records' ``wall_s`` leaves out: what a device command must budget
    beyond ``wall_s``, phase by phase (``TrainSession.phase_seconds``; evaluation only once
    the run has finished), with the checkpoints' count and parts where ``saves``
    (``TrainSession.checkpoint_seconds``) has any.

    >>> outside_chunks_line(21.4, {"init": 9.6, "save": 12.0, "finish": 48.2})
    'outside the update chunks 91 s: setup 21, first state 10, checkpoints 12, evaluation 48'
    >>> outside_chunks_line(2, {"save": 12.0}, {"writes": 15, "fetch": 9.2, "write": 2.7})[26:]
    '14 s: setup 2, first state 0, checkpoints 12 (15 writes: fetch 9, write 3)'
    """
    parts = {"setup": setup_s, "first state": phases.get("init", 0.0)}
    parts["checkpoints"] = phases.get("save", 0.0)
    if phases.get("finish", 0.0):
        parts["evaluation"] = phases["finish"]
    after = {}
    if saves and saves.get("writes"):
        after["checkpoints"] = (
            f" ({saves['writes']:.0f} writes: fetch {saves['fetch']:.0f}, "
            f"write {saves['write']:.0f})"
        )
    text = ", ".join(f"{k} {v:.0f}{after.get(k, '')}" for k, v in parts.items())
    return f"outside the update chunks {sum(parts.values()):.0f} s: {text}"


def _train_and_record(
    session: Any, ledger: Any, max_wall_s: float | None, started: float | None = None
) -> int:
    """Train ``session`` to the end (or pause), evaluate, and append its records.

    ``started`` (``time.perf_counter()`` when the command began checking its arguments)
    dates the setup that :func:`outside_chunks_line` reports."""
    from empirics.experiments.ledger import LedgerError
    from empirics.experiments.runner import meanwhile_lines

    t0 = time.perf_counter()
    setup_s = 0.0 if started is None else t0 - started
    done = session.train(max_wall_s=max_wall_s, progress=print)
    if not done:
        print(outside_chunks_line(setup_s, session.phase_seconds(), session.checkpoint_seconds()))
        print(
            f"paused at update {session.updates_done}/{session.config.num_updates} after "
            f"{time.perf_counter() - t0:.0f} s; re-run the same command to resume"
        )
        return EXIT_PAUSED
    records = session.finish()
    print(outside_chunks_line(setup_s, session.phase_seconds(), session.checkpoint_seconds()))
    for rec in records:
        line = {k: rec[k] for k in ("seed", "success", "return") if k in rec}
        if "perplexity_eval" in rec:
            line["perplexity"] = rec["perplexity_eval"]
        print(json.dumps(line))
    if ledger is None:
        return 0
    try:
        added, held = ledger.extend_unrecorded(records)
    except LedgerError as err:
        dirs = getattr(session, "record_dirs", lambda: [session.run_dir])()
        where = str(dirs[0]) if len(dirs) == 1 else "<each folder>"
        return _refuse(
            f"{err}; this run's records stay in "
            f"{', '.join(str(Path(d) / 'records.json') for d in dirs)} "
            f"(ratebound sweep adopt {where}, once the ledger reads cleanly)",
            status=1,
        )
    print(f"appended {added} record(s) to {ledger.path}")
    if held:
        ours = {str(r["config_hash"]) for r in records}
        same = all(r["config_hash"] in ours for r in held)
        for message in meanwhile_lines(held, session, ledger.path):  # each job's hash and folder
            print(f"ratebound train: {'note' if same else 'error'}: {message}", file=sys.stderr)
        return 0 if same else 1
    return 0
