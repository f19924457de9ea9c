"""Run sweep chunks through the trainer (``empirics.ppo.session.TrainSession``).

A chunk (:class:`empirics.experiments.sweep.Chunk`) is one group of jobs differing only by
seed, or several such groups packed into one program by the planner
(:func:`empirics.experiments.sweep.pack_chunks`: jobs that differ only in packable arena
fields, :mod:`empirics.ppo.packing`). It becomes one
:class:`~empirics.ppo.session.TrainSession`, built as ``ratebound train --pack`` builds its
own (:func:`empirics.ppo.packing.packed_session`): one vmapped program, checkpointed every
``checkpoint_every`` updates under ``checkpoint_dir`` (a packed program in the pack's own
folder) and resumed from there by the next command. Every group keeps what it has alone: its
seeds' keys, configuration hash, run folder and ledger records (which add
``n_jobs_program``). When training completes, every seed's record is appended to the
ledger, except a seed another run recorded meanwhile, which is reported and left as the ledger
holds it (:meth:`~empirics.experiments.ledger.Ledger.extend_unrecorded`). The trainer is
imported only when a chunk runs, so planning never imports JAX.

Spec trainer options map to the session as follows: ``critic`` -> ``TrainConfig.critic``;
``warm_start = "<spec>/<condition>"`` -> the run directory holding that spec's final
parameters for the same arena and seeds, found through the ``checkpoint`` field of its
ledger records, or the folder of that name under ``results/checkpoints`` where the recorded
path is another machine's (a chunk whose seeds come from several source runs is split);
``reinit_codebook`` needs no action, because a session's warm start loads the agents'
parameters only and the channel (its codebook) is always freshly initialised;
``channel_overrides`` -> ``TrainConfig.channel_overrides``.

On the accelerator the ledger must come back through ``$OUT``::

    cp results/ledger.jsonl "$OUT/ledger.jsonl"
    ratebound sweep run --spec main --ledger "$OUT/ledger.jsonl" \\
        --checkpoint-dir "$OUT/checkpoints" --max-wall-s 480

and, back here, ``ratebound sweep merge <files_at>/ledger.jsonl``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from empirics.experiments.ledger import Ledger, default_ledger_path
from empirics.experiments.specs import SPECS, Job
from empirics.ppo import divergence  # pure numpy: no JAX at planning time

__all__ = [
    "EXIT_DONE",
    "EXIT_PAUSED",
    "FinalsNotHere",
    "default_finals_dirs",
    "warm_start_dirs",
    "warm_start_dir",
    "train_config",
    "job_groups",
    "pack_refusal",
    "run_chunk",
    "recorded_meanwhile",
    "meanwhile_lines",
    "finished_run_records",
    "adopt_run_records",
]

EXIT_DONE = 0
#: a chunk stopped at its wall-clock limit with its checkpoint on disk (resume later)
EXIT_PAUSED = 3


class FinalsNotHere(ValueError):
    """A warm start's source seeds are recorded, but their final parameters are on this
    machine nowhere (:func:`warm_start_dirs`): a replica can stand in for them
    (:mod:`empirics.experiments.replica`)."""


def default_finals_dirs() -> tuple[Path, ...]:
    """Where committed final parameters live: ``results/checkpoints`` of this repository."""
    return (default_ledger_path().parent / "checkpoints",)


def _final_params_dir(recorded: Path, seed: int, finals: Sequence[Path]) -> Path | None:
    """The first of ``recorded`` and ``<d>/<recorded.name>`` (d in ``finals``) that holds
    ``final_seed<seed>.npz``; None if none does.

    A record names the run directory on the machine that trained it (often a GPU machine's
    scratch disk); the final parameters travel back under the same folder name.
    """
    for where in (recorded, *(Path(d) / recorded.name for d in finals)):
        if (where / f"final_seed{seed}.npz").is_file():
            return where
    return None


def warm_start_dirs(
    jobs: Sequence[Job], ledger: Ledger, finals: Sequence[Path] | None = None
) -> dict[Path, list[Job]] | None:
    """Group ``jobs`` by the run directory of their warm-start source (None: no warm start).

    The source run of each seed is the ``checkpoint`` field of its ledger record; where that
    directory is not on this machine, a folder of the same name under one of ``finals``
    (default :func:`default_finals_dirs`) is used instead.

    Raises
    ------
    ValueError
        A source record is missing or carries no ``checkpoint`` path;
        :class:`FinalsNotHere` where the final parameters are in none of the places looked at.
    """
    opts = dict(jobs[0].trainer)
    source = opts.get("warm_start")
    if not source:
        return None
    if not isinstance(source, str) or source.count("/") != 1:
        raise ValueError(f"warm_start must be '<spec>/<condition>', got {source!r}")
    finals = default_finals_dirs() if finals is None else tuple(finals)
    spec, condition = source.split("/")
    groups: dict[Path, list[Job]] = {}
    missing, absent = [], []
    for job in jobs:
        rec = ledger.get((spec, job.arena, condition, job.seed, job.steps))
        if rec is None or not rec.get("checkpoint"):
            missing.append(job.seed)
            continue
        recorded = Path(str(rec["checkpoint"])).parent
        found = _final_params_dir(recorded, job.seed, finals)
        if found is None:
            absent.append((job.seed, recorded))
            continue
        groups.setdefault(found, []).append(job)
    if missing:
        raise ValueError(
            f"warm start from {source} on {jobs[0].arena}: no recorded checkpoint for seeds "
            f"{missing}; run that spec first"
        )
    if absent:
        seeds = [s for s, _ in absent]
        names = sorted({str(r) for _, r in absent})
        looked = ", ".join(str(d) for d in finals) or "nowhere else"
        raise FinalsNotHere(
            f"warm start from {source} on {jobs[0].arena}: the final parameters of seeds "
            f"{seeds} are not on this machine (recorded in {names}; also looked under "
            f"{looked}); copy that run's final_seed*.npz there or pass --finals-dir"
        )
    return groups


def warm_start_dir(
    spec_name: str, arena: str, ledger: Ledger, finals: Sequence[Path] | None = None
) -> Path | None:
    """The one run directory every seed of ``spec_name`` on ``arena`` warm-starts from
    (:func:`warm_start_dirs` over the spec's jobs); None for a spec without a warm start or
    one that is not a paper spec. For ``ratebound train --warm-start``, which takes one.

    Raises
    ------
    ValueError
        The sources cannot be found (:func:`warm_start_dirs`), or the seeds come from
        several source runs (``ratebound sweep run`` splits those).
    """
    spec = SPECS.get(spec_name)
    jobs = [] if spec is None else [j for j in spec.jobs() if j.arena == arena]
    groups = warm_start_dirs(jobs, ledger, finals) if jobs else None
    if groups is None:
        return None
    if len(groups) != 1:
        raise ValueError(
            f"{spec_name} on {arena} starts from {len(groups)} source runs "
            f"({', '.join(map(str, groups))}); ratebound sweep run trains each part"
        )
    return next(iter(groups))


def train_config(job: Job, overrides: Mapping[str, Any] | None = None):
    """The trainer's ``TrainConfig`` of a job (``overrides``: other TrainConfig fields)."""
    from empirics.ppo.train import TrainConfig

    opts = dict(job.trainer)
    return TrainConfig(
        arena=job.arena,
        condition=job.condition,
        arena_overrides=tuple(job.arena_overrides),
        channel_overrides=tuple(tuple(p) for p in opts.get("channel_overrides", ())),
        critic=str(opts.get("critic", "ippo")),
        total_steps=job.steps,
        **dict(overrides or {}),
    )


def job_groups(jobs: Sequence[Job]) -> list[list[Job]]:
    """``jobs`` by group (:attr:`Job.group`: jobs that differ only by seed), groups in the
    order of their first job, each group's jobs in their given order.

    >>> from empirics.experiments.specs import Job
    >>> jobs = [Job("a", "toy", "c", 0, 8), Job("b", "toy", "c", 0, 8), Job("a", "toy", "c", 1, 8)]
    >>> [[(j.spec, j.seed) for j in g] for g in job_groups(jobs)]
    [[('a', 0), ('a', 1)], [('b', 0)]]
    """
    groups: dict[tuple, list[Job]] = {}
    for job in jobs:
        groups.setdefault(job.group, []).append(job)
    return list(groups.values())


def pack_refusal(jobs: Sequence[Job], overrides: Mapping[str, Any] | None = None) -> str | None:
    """Why the groups of ``jobs`` cannot be trained as one program, as a one-line message;
    None where they can, or where the jobs are one group.

    A packed program has one rule for its first state, so the groups all start cold or all
    warm-start from one source (each taking fresh the parts its spec names); and the groups'
    training configurations (:func:`train_config` under ``overrides``) may differ only in
    packable arena fields and in channel fields that set only its initial parameters
    (:func:`empirics.ppo.packing.pack_problem`). Imports the trainer's configuration (not
    JAX's backend) where there are several groups.
    """
    groups = job_groups(jobs)
    if len(groups) < 2:
        return None
    names = "+".join(f"{g[0].spec}/{g[0].condition}" for g in groups)
    sources = {
        f"{g[0].spec}/{g[0].condition}": dict(g[0].trainer).get("warm_start") for g in groups
    }
    if len(set(sources.values())) > 1:
        starts = ", ".join(f"{k} from {v or 'a cold start'}" for k, v in sources.items())
        return (
            f"chunk {names} on {groups[0][0].arena}: the jobs of one program start cold or "
            f"from one warm-start source, and these start {starts}; give each a chunk of its own"
        )
    from empirics.ppo.packing import pack_problem

    try:
        problem = pack_problem([train_config(g[0], overrides) for g in groups])
    except (TypeError, ValueError) as err:  # an unknown arena or TrainConfig field
        problem = str(err)
    if problem is None:
        return None
    return f"chunk {names} on {groups[0][0].arena} cannot be one program: {problem}"


def run_chunk(
    jobs: Sequence[Job],
    ledger: Ledger,
    *,
    checkpoint_dir: Path = Path("checkpoints"),
    checkpoint_every: int = 50,
    max_wall_s: float | None = None,
    overrides: Mapping[str, Any] | None = None,
    device_name: str | None = None,
    progress: Callable[[str], None] | None = print,
    session_factory: Callable[..., Any] | None = None,
    finals: Sequence[Path] | None = None,
    save_every_s: float = 0.0,
) -> int:
    """Train one chunk and record it; returns :data:`EXIT_DONE` or :data:`EXIT_PAUSED`.

    Seeds already in the ledger are dropped first, job by job. A chunk of one group is one
    session (one per warm-start source run: :func:`warm_start_dirs`); a chunk of several
    groups is one session of them all, the first group the session's own and every other a
    :class:`~empirics.ppo.session.PackedJob` (:func:`empirics.ppo.packing.packed_session`), its
    groups refused first where they cannot share a program (:func:`pack_refusal`). A group
    whose seeds are all recorded is left out of the program. ``session_factory`` defaults to
    ``empirics.ppo.session.TrainSession`` (tests pass a stand-in); ``finals``: where else to
    look for a warm start's source parameters; ``save_every_s``: seconds of training between
    checkpoints (``TrainSession.save_every_s``; 0, after every chunk).

    Raises
    ------
    ValueError
        The groups cannot be one program, or a warm start's sources cannot be found.
    """
    jobs = [j for j in jobs if not ledger.has(j.key)]
    if not jobs:
        return EXIT_DONE
    problem = pack_refusal(jobs, overrides)
    if problem is not None:
        raise ValueError(problem)
    from empirics.ppo.packing import packed_session
    from empirics.ppo.session import PackedJob

    if session_factory is None:
        from empirics.ppo.session import TrainSession

        session_factory = TrainSession
    groups = job_groups(jobs)
    warm_parts = warm_start_dirs(jobs, ledger, finals)
    if warm_parts is not None and len(groups) > 1 and len(warm_parts) > 1:
        raise ValueError(
            f"a packed chunk on {jobs[0].arena} would warm-start from {len(warm_parts)} "
            f"source runs ({', '.join(map(str, warm_parts))}); plan it unpacked (--no-pack)"
        )
    # (warm start, the groups of one program): a group split over several source runs
    # trains each part as a program of its own
    if warm_parts is None:
        parts = [(None, groups)]
    elif len(groups) > 1:
        parts = [(next(iter(warm_parts)), groups)]
    else:
        parts = [(w, [p]) for w, p in warm_parts.items()]
    t0 = time.perf_counter()
    for warm, members in parts:
        left = None if max_wall_s is None else max_wall_s - (time.perf_counter() - t0)
        if left is not None and left <= 0:
            return EXIT_PAUSED
        program = [
            PackedJob(train_config(g[0], overrides), tuple(j.seed for j in g), g[0].spec,
                      g[0].condition, tuple(dict(g[0].trainer).get("warm_fresh", ())))
            for g in members
        ]  # fmt: skip
        session = packed_session(
            session_factory,
            program,
            checkpoint_dir=Path(checkpoint_dir),
            chunk=checkpoint_every,
            warm_start=warm,
            warm_fresh=program[0].warm_fresh,
            device_name=device_name,
        )
        session.save_every_s = save_every_s
        if not session.train(max_wall_s=left, progress=progress):
            return EXIT_PAUSED
        _, held = ledger.extend_unrecorded(session.finish())
        if held and progress is not None:
            for line in meanwhile_lines(held, session, ledger.path):
                progress(line)
    return EXIT_DONE


def meanwhile_lines(held: Sequence[Mapping[str, Any]], session: Any, ledger: Any) -> list[str]:
    """:func:`recorded_meanwhile` for each job of ``session`` (its ``jobs``, else the session
    itself) that ``held`` has records of, under that job's hash and run folder."""
    lines = []
    for job in getattr(session, "jobs", None) or (session,):
        mine = [r for r in held if (r["spec"], r["condition"]) == (job.spec, job.label)]
        if mine:
            lines.append(recorded_meanwhile(mine, job.config_hash, ledger, job.run_dir))
    return lines


def recorded_meanwhile(
    held: Sequence[Mapping[str, Any]], config_hash: str, ledger: Any, run_dir: Any
) -> str:
    """What to say of the records another run wrote under this run's keys while it trained
    (``held``: the ledger's records, from :meth:`Ledger.extend_unrecorded`).

    >>> held = [dict(spec="s", arena="toy", condition="c", seed=3, steps=64, config_hash="a")]
    >>> print(recorded_meanwhile(held, "a", "l.jsonl", "ck/run"))  # doctest: +NORMALIZE_WHITESPACE
    seed(s) [3] of ('s', 'toy', 'c', 64) were recorded in l.jsonl by another run while this
    one trained, under the same configuration hash; this run's records were not appended and
    stay in ck/run/records.json
    """
    seeds = sorted(int(r["seed"]) for r in held)
    r = held[0]
    hashes = sorted({str(h["config_hash"]) for h in held})
    same = hashes == [config_hash]
    how = (
        "under the same configuration hash"
        if same
        else f"under configuration hash {', '.join(hashes)} (this run's is {config_hash})"
    )
    return (
        f"seed(s) {seeds} of {(r['spec'], r['arena'], r['condition'], r['steps'])} were "
        f"recorded in {ledger} by another run while this one trained, {how}; this run's "
        f"records were not appended and stay in {Path(run_dir) / 'records.json'}"
    )


def finished_run_records(run_dir: str | Path) -> list[dict[str, Any]]:
    """The ``records.json`` of a finished run folder, checked: a non-empty list of records
    with an int ``seed`` each, every seed's ``final_seed<s>.npz`` and ``channel_seed<s>.npz``
    beside it (NaN is read as NaN).

    Raises
    ------
    ValueError
        Naming what is missing or malformed.
    """
    run_dir = Path(run_dir)
    source = run_dir / "records.json"
    if not source.is_file():
        raise ValueError(f"{run_dir} holds no records.json: it is not a finished run folder")
    with open(source, encoding="utf-8") as fh:
        records = json.load(fh)
    if not isinstance(records, list) or not records:
        raise ValueError(f"{source} must hold a non-empty list of records")
    for rec in records:
        seed = rec.get("seed") if isinstance(rec, Mapping) else None
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise ValueError(f"{source}: every record needs an int 'seed'; got {rec!r:.120}")
        files = [run_dir / f"final_seed{seed}.npz", run_dir / f"channel_seed{seed}.npz"]
        absent = [f.name for f in files if not f.is_file()]
        if absent:
            raise ValueError(f"{run_dir} lacks {', '.join(absent)} for the record of seed {seed}")
    return records


def adopt_run_records(run_dir: str | Path) -> list[dict[str, Any]]:
    """The per-seed records of a finished run folder, ready for the ledger.

    This is for a run that finished training but whose ledger write failed, for example a
    record the ledger refused. The folder must hold the ``records.json`` the session wrote
    (NaN is read as NaN) and each seed's ``final_seed<s>.npz`` and ``channel_seed<s>.npz``.
    Each record is re-annotated by :func:`empirics.ppo.divergence.annotate` from the
    finiteness of those files: ``diverged`` is set, non-finite metrics become None, and the
    record's own ``diverged_at_step`` is kept. ``adopted: true`` marks that the record
    reached the ledger this way.

    Raises
    ------
    ValueError
        ``records.json`` or a seed's parameter file is missing, or the file is not a list of
        records with an int ``seed`` each.
    """
    run_dir = Path(run_dir)
    out = []
    for rec in finished_run_records(run_dir):
        seed = rec["seed"]
        files = [run_dir / f"final_seed{seed}.npz", run_dir / f"channel_seed{seed}.npz"]
        finite = all(divergence.npz_all_finite(f) for f in files)
        annotated = divergence.annotate(
            rec, params_finite=finite, diverged_at_step=rec.get("diverged_at_step")
        )
        out.append({**annotated, "adopted": True})
    return out
