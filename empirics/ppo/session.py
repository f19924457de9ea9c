"""A resumable training run of several seeds: chunks, checkpoints, final records.

``TrainSession(config, seeds, ...)`` owns one run directory under ``checkpoint_dir``, named
by spec, arena, label, seeds, steps and the configuration hash. ``train()`` runs the
updates in chunks of about ``chunk`` updates (one compiled program, reused: the length
divides the run's updates where one near ``chunk`` does, :func:`_chunk_size`), writing
after each chunk (or after ``save_every_s`` seconds of them) the metric history
(``history.npz``) and then the training state (``state.npz``: parameters, optimiser state,
environment state, keys, update counter). A new session on the
same directory resumes from ``state.npz``, with the history as it was at that update;
since a chunk is a pure function of the state, the resumed run is bit-for-bit the
uninterrupted one. The state is stored without the leaves of the environment state that
the next update recomputes before reading them (:meth:`Trainer.resume_leaves`: most of
MJX's ``Data``; a fifth to a quarter of its bytes stay); a resume takes those from the
fresh state, and reads a full ``state.npz`` as well.
``finish()`` evaluates every seed, writes its final parameters and returns the ledger
records.

A session may train several *jobs* in its one program (``pack``: :class:`PackedJob`), jobs
that differ only in packable arena fields and in channel fields that set only its initial
parameters (:mod:`empirics.ppo.packing`), and, under one warm-start source, in the parts each
takes fresh. Each job keeps what it has alone: its seeds' keys, its first state, its
configuration hash, its run directory (final parameters and ``records.json`` go there) and
its records, which add ``n_jobs_program``. The program's own state and history are
checkpointed in a directory of the pack.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from empirics.atomic import replacing
from empirics.ppo import checkpoint, distributed, divergence, packing
from empirics.ppo.train import ProgramLayout, TrainConfig, Trainer, load_arena, seed_keys
from empirics.ppo.warm_parts import check_warm_fresh, is_fresh_leaf

#: the phases of a run outside its update chunks (:meth:`TrainSession.phase_seconds`)
PHASES: tuple[str, ...] = ("setup", "init", "save", "finish")


def device_label() -> str:
    """``"<platform>:<device kind> x<count>"`` of the devices a run trains on, with
    ``" over <n> processes"`` for a distributed run (its devices are all processes')."""
    devs = jax.devices()
    label = f"{devs[0].platform}:{devs[0].device_kind} x{len(devs)}"
    n = jax.process_count()
    return label if n == 1 else f"{label} over {n} processes"


def _abstract(x: Any) -> Any:
    """A device array's shape, dtype and placement (what lowering a program reads of it);
    anything else as it is."""
    if isinstance(x, jax.Array):
        return jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=x.sharding)
    return x


def _fetch_kept(tree: Any, keep: Sequence[bool] | None) -> Any:
    """``tree`` with the flagged leaves as host arrays (:func:`distributed.fetch`, a
    collective in a distributed run) and an empty placeholder for every other leaf, which
    :func:`checkpoint.save` with the same ``keep`` never reads; None keeps every leaf."""
    if keep is None:
        return distributed.fetch(tree)
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    kept = distributed.fetch([x for x, k in zip(leaves, keep, strict=True) if k])
    it = iter(kept)
    out = [next(it) if k else np.empty(0, np.uint8) for k in keep]
    return jax.tree_util.tree_unflatten(treedef, out)


def _chunk_size(num_updates: int, chunk: int) -> int:
    """The divisor of ``num_updates`` nearest ``chunk`` within a factor of two of it (the
    smaller on a tie), so that every chunk has one length and one program is compiled;
    ``chunk`` itself where no divisor is that near.

    A chunk's length changes neither the updates nor their order (a run resumed at any
    chunk boundary is the uninterrupted run), only how often the state is written; a last,
    shorter chunk costs a compilation of its own, on an accelerator as long as the first
    chunk's, which is what the rule avoids. A 15 M-step run of 915 updates in chunks of 50
    compiled a second program of 15 updates (24-31 s on an H100, 2026-12-24); 61 divides it:

    >>> _chunk_size(915, 50), _chunk_size(484, 50), _chunk_size(100, 50), _chunk_size(3662, 50)
    (61, 44, 50, 50)
    >>> _chunk_size(3, 1), _chunk_size(3, 50), _chunk_size(7, 4)
    (1, 3, 7)
    """
    chunk = max(1, min(chunk, num_updates))
    near = [d for d in range(max(1, -(-chunk // 2)), 2 * chunk + 1) if num_updates % d == 0]
    return min(near, key=lambda d: (abs(d - chunk), d)) if near else chunk


def mix_agents(warm: Any, fresh: Any, parts: tuple[str, ...]) -> Any:
    """``warm`` with every leaf that belongs to one of ``parts`` taken from ``fresh``.

    Both are agent trees ``{"sender": ..., "receiver": ...}`` of one structure. A part names
    a whole agent (``"sender"``, ``"receiver"``), both critics (``"critics"``) or both
    actors' state-independent log standard deviations (``"log_std"``).
    """
    parts = check_warm_fresh(parts)

    def pick(path, w, f):
        names = tuple(str(getattr(k, "key", k)) for k in path)
        return f if is_fresh_leaf(names, parts) else w

    return jax.tree_util.tree_map_with_path(pick, warm, fresh)


def warm_start_state(
    trainer: Trainer,
    source: Path,
    seeds: list[int],
    fresh: tuple[str, ...] = (),
    arena_params: Any = None,
):
    """The initial state of a warm start: every seed's agents from ``source``'s
    ``final_seed<s>.npz``, the channel fresh from the seed's own key (``Trainer.init_one``).

    ``fresh`` names parts of the agents (:data:`WARM_FRESH_PARTS`) taken instead from the
    cold start of the same seed, so that a part can be left out of the transfer: with
    ``fresh=("log_std",)`` the inherited policies explore as widely as a cold start does.

    This is exactly the state a :class:`TrainSession` with ``warm_start=source`` (and
    ``warm_fresh=fresh``) begins from (same keys, codebook and held-out episodes), so
    evaluating it reads the first point of that run's learning curve. ``arena_params``: the
    seeds' packed arena parameters (:func:`packing.stack_params`), where a packed program's
    jobs differ in arena fields.

    Raises
    ------
    ValueError
        A source seed's parameters are not finite (that seed diverged), or ``fresh`` names
        an unknown part.
    """
    fresh = check_warm_fresh(fresh)
    keys = seed_keys(seeds)
    cold = jax.vmap(trainer.seed_params)(keys)  # the template, and the source of fresh parts
    agents_t = {"sender": cold["sender"], "receiver": cold["receiver"]}
    per_seed = []
    for i, s in enumerate(seeds):
        one = jax.tree.map(lambda x, i=i: x[i], agents_t)
        path = Path(source) / f"final_seed{s}.npz"
        tree, _ = checkpoint.load(path, one)
        if not divergence.all_finite(jax.tree_util.tree_leaves(tree)):
            raise ValueError(f"warm start {path} holds non-finite parameters (seed {s} diverged)")
        per_seed.append(tree)
    warm = jax.tree.map(lambda *xs: jnp.stack(xs), *per_seed)
    if fresh:
        warm = mix_agents(warm, agents_t, fresh)
    return trainer.init(keys, warm_agents=warm, arena_params=arena_params)


@dataclasses.dataclass(frozen=True)
class PackedJob:
    """One more job a :class:`TrainSession` trains in its program: a configuration that
    differs from the session's only in packable arena fields and in channel fields that set
    only its initial parameters, its seeds, the ``spec`` and ``label`` (ledger condition;
    default the channel condition) it is recorded under, and the parts of the session's warm
    start it takes fresh (``warm_fresh``; a packed program has one warm-start source)."""

    config: TrainConfig
    seeds: tuple[int, ...]
    spec: str = "main"
    label: str | None = None
    warm_fresh: tuple[str, ...] = ()


@dataclasses.dataclass(frozen=True)
class JobRun:
    """What one job of a session is recorded under: what it would be alone."""

    config: TrainConfig
    seeds: tuple[int, ...]
    spec: str
    label: str
    config_hash: str
    run_dir: Path
    warm_start: Path | None = None
    warm_fresh: tuple[str, ...] = ()


def job_run(
    config: TrainConfig,
    seeds: Sequence[int],
    spec: str,
    label: str | None,
    checkpoint_dir: Path,
    warm_start: Path | None = None,
    warm_fresh: tuple[str, ...] = (),
) -> JobRun:
    """The configuration hash and run directory of a job, as its session alone names them:
    the hash of ``{"train": config, "warm_start": path}`` (``warm_fresh`` only when set, so
    every earlier run keeps its hash), the folder
    ``<spec>_<arena>_<label>_seeds<first>-<last>_<steps>_<hash[:8]>``."""
    from empirics.provenance import config_hash

    seeds = tuple(int(s) for s in seeds)
    label = label or config.condition
    hashed = {"train": config.to_dict(), "warm_start": str(warm_start or "")}
    if warm_fresh:
        hashed["warm_fresh"] = list(warm_fresh)
    digest = config_hash(hashed)
    seeds_txt = f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else f"{seeds[0]}"
    name = f"{spec}_{config.arena}_{label}_seeds{seeds_txt}_{config.total_steps}_{digest[:8]}"
    run_dir = Path(checkpoint_dir) / name
    warm = Path(warm_start) if warm_start else None
    return JobRun(config, seeds, spec, label, digest, run_dir, warm, tuple(warm_fresh))


def pack_jobs_problem(jobs: Sequence[JobRun]) -> str | None:
    """Why ``jobs`` cannot share one program, as a one-line message; or None: their
    configurations must pack (:func:`empirics.ppo.packing.pack_problem`) and no two of
    their seeds may have one ledger key (spec, arena, label, seed, steps)."""
    problem = packing.pack_problem([j.config for j in jobs])
    if problem is not None:
        return problem
    seen: set[tuple] = set()
    for j in jobs:
        for s in j.seeds:
            key = (j.spec, j.config.arena, j.label, s, j.config.total_steps)
            if key in seen:
                return (
                    f"two packed jobs would record seed {s} under one ledger key "
                    f"{key[:3]}: give each job its own spec or label"
                )
            seen.add(key)
    return None


def _history_at(path: Path, updates: int) -> dict[str, np.ndarray]:
    """The metric history of ``path`` (arrays of shape ``(seeds, updates, ...)``) as it was
    after ``updates`` updates: a history written ahead of its state (:meth:`TrainSession.save`
    was stopped between the two files) is cut back to the state's update count.

    Raises
    ------
    ValueError
        The history holds fewer updates than the state: the checkpoint cannot be resumed.
    """
    if not path.exists():
        if updates:
            raise ValueError(f"{path} is missing: the checkpoint holds {updates} update(s)")
        return {}
    with np.load(path, allow_pickle=False) as h:
        history = {k: h[k] for k in h.files}
    short = {k: v.shape[1] for k, v in history.items() if v.shape[1] < updates}
    if short:
        raise ValueError(
            f"{path} holds {min(short.values())} update(s) of metrics, the state beside it "
            f"{updates}: delete the run directory to start the job again"
        )
    return {k: v[:, :updates] for k, v in history.items()}


class TrainSession:
    """One resumable run of ``config`` over ``seeds`` (and of the ``pack``'s jobs with it)."""

    #: compile the held-out evaluation while the last chunks train (:meth:`_compile_eval_ahead`)
    compile_eval_ahead: bool = True
    #: seconds of training between checkpoints, 0 for one after every chunk; a pause and the
    #: last chunk always write one, so only a killed process loses the chunks since the last
    save_every_s: float = 0.0

    def __init__(
        self,
        config: TrainConfig,
        seeds: list[int],
        *,
        spec: str = "main",
        label: str | None = None,
        checkpoint_dir: Path = Path("checkpoints"),
        chunk: int = 50,
        warm_start: Path | None = None,
        warm_fresh: tuple[str, ...] = (),
        device_name: str | None = None,
        devices: list | None = None,
        layout: ProgramLayout | None = None,
        pack: Sequence[PackedJob] = (),
    ):
        from empirics.provenance import code_version, config_hash

        self._built_at = time.perf_counter()  # the setup phase starts here (phase_seconds)
        # the tree this process imported its code from: read now, not when training ends,
        # since a long run may outlive several commits
        self.code_version = code_version()
        self.config = config
        self.seeds = [int(s) for s in seeds]
        self.spec = spec
        self.label = label or config.condition
        self.warm_start = Path(warm_start) if warm_start else None
        self.warm_fresh = check_warm_fresh(warm_fresh)
        self._warned_resume_rule = False
        if self.warm_fresh and self.warm_start is None:
            raise ValueError(f"warm_fresh {list(self.warm_fresh)} needs a warm start")
        for j in pack:
            if j.warm_fresh and self.warm_start is None:
                raise ValueError(f"warm_fresh {list(j.warm_fresh)} needs a warm start")
        checkpoint_dir = Path(checkpoint_dir)
        #: every job of the program, this session's own first
        own = job_run(
            config, self.seeds, spec, label, checkpoint_dir, self.warm_start, self.warm_fresh
        )
        self._jobs: tuple[JobRun, ...] = (
            own,
            *(
                job_run(
                    j.config,
                    j.seeds,
                    j.spec,
                    j.label,
                    checkpoint_dir,
                    self.warm_start,
                    check_warm_fresh(j.warm_fresh),
                )
                for j in pack
            ),
        )
        problem = pack_jobs_problem(self.jobs)
        if problem is not None:
            raise ValueError(problem)
        self._packed_fields = packing.varying_fields(
            [packing.arena_config(j.config.arena, j.config.arena_overrides) for j in self.jobs]
        )
        self.device_name = device_name or device_label()
        if devices is None and distributed.is_distributed():
            devices = jax.devices()  # the global mesh: every process's devices
        if devices is None:
            self.trainer = Trainer.for_config(config, layout)
        else:
            self.trainer = Trainer(config, devices=devices, layout=layout)
        self.layout = self.trainer.layout
        self.config_hash = self.jobs[0].config_hash
        if len(self.jobs) == 1:
            self.run_dir = self.jobs[0].run_dir
        else:  # the program's state lives in a folder of the pack, the finals in each job's
            self._program_hash = config_hash(
                {"pack": [[j.config_hash, list(j.seeds)] for j in self.jobs]}
            )
            seeds_txt = f"{min(self.program_seeds)}-{max(self.program_seeds)}"
            self.run_dir = checkpoint_dir / (
                f"pack{len(self.jobs)}_{config.arena}_{self.label}_seeds{seeds_txt}_"
                f"{config.total_steps}_{self.program_hash[:8]}"
            )
        self.chunk = _chunk_size(config.num_updates, chunk)
        self.state = None
        self.history: dict[str, np.ndarray] = {}
        self.train_wall_s = 0.0
        self.compute_s = 0.0
        self.compute_updates = 0

    # ----------------------------------------------------------------------- jobs
    @property
    def jobs(self) -> tuple[JobRun, ...]:
        """Every job of the program, this session's own first (a subclass that sets the
        single job's attributes itself, as ``ESSession`` does, has that job alone)."""
        jobs = self.__dict__.get("_jobs")
        if jobs is None:
            seeds = tuple(self.seeds)
            warm = getattr(self, "warm_start", None)
            fresh = tuple(getattr(self, "warm_fresh", ()))
            job = JobRun(
                self.config, seeds, self.spec, self.label, self.config_hash, self.run_dir,
                warm, fresh,
            )  # fmt: skip
            return (job,)
        return jobs

    @property
    def packed_fields(self) -> tuple[str, ...]:
        """The arena fields the program carries per seed (those the jobs differ in)."""
        return self.__dict__.get("_packed_fields", ())

    @property
    def program_seeds(self) -> list[int]:
        """The program's seeds, job by job (a seed of two jobs appears twice)."""
        return [s for j in self.jobs for s in j.seeds]

    @property
    def program_hash(self) -> str:
        """The hash the program's checkpoint is kept under: the job's own alone, else the
        hash of every job's hash and seeds."""
        return self.__dict__.get("_program_hash", self.config_hash)

    # ----------------------------------------------------------------------- state
    @property
    def updates_done(self) -> int:
        return 0 if self.state is None else int(distributed.first_local(self.state.update))

    def arena_params(self) -> dict[str, Any]:
        """Per-seed arena parameters of the program (:func:`packing.stack_params`): each
        job's values of :attr:`packed_fields`, read from the arena that job builds alone."""
        if not self.packed_fields:
            return {}
        per_job = [
            packing.arena_params(
                self.trainer.arena
                if j.config == self.config
                else load_arena(j.config.arena, **dict(j.config.arena_overrides)),
                self.packed_fields,
            )
            for j in self.jobs
        ]
        return packing.stack_params(per_job, [len(j.seeds) for j in self.jobs])

    def _fresh_state(self):
        if len(self.jobs) > 1 and (self.warm_start is not None or self._first_states_differ()):
            return self._packed_first_state()
        if self.warm_start is None:
            keys, params = seed_keys(self.program_seeds), self.arena_params()
            return self.trainer.init(keys, None, params) if params else self.trainer.init(keys)
        return warm_start_state(self.trainer, self.warm_start, self.seeds, self.warm_fresh)

    def _first_states_differ(self) -> bool:
        """Whether some packed job's channel overrides differ from the session's own (by
        :func:`packing.pack_problem`, only in fields that set the channel's initial
        parameters), so that its seeds cannot start from the session's trainer."""
        return any(j.config.channel_overrides != self.config.channel_overrides for j in self.jobs)

    def _packed_first_state(self):
        """The first state of a packed program whose jobs start differently (a warm start,
        or channel fields that set only its initial parameters): job by job, the state that
        job's session alone begins from, under the job's own trainer (so its channel starts
        from its own ``init``), with its fresh parts and its packed arena values,
        concatenated on the seed axis in job order."""
        params = self.arena_params()
        states, at = [], 0
        for job in self.jobs:
            n = len(job.seeds)
            trainer = (
                self.trainer
                if job.config == self.config
                else Trainer.for_config(job.config, self.layout)
            )
            mine = jax.tree.map(lambda x, at=at, n=n: x[at : at + n], params) if params else None
            if self.warm_start is None:
                state = trainer.init(seed_keys(list(job.seeds)), None, mine)
            else:
                state = warm_start_state(
                    trainer, self.warm_start, list(job.seeds), job.warm_fresh, mine
                )
            states.append(state)
            at += n
        state = jax.tree.map(lambda *xs: jnp.concatenate(xs), *states)
        return self.trainer.shard_state(state, len(self.program_seeds))

    def _meta(self, job: JobRun | None = None) -> dict[str, Any]:
        """The metadata of the program's checkpoint, or with ``job`` of that job's files
        (what its session alone writes)."""
        alone = job is not None or len(self.jobs) == 1
        job = self.jobs[0] if job is None else job
        meta = {
            "config": job.config.to_dict(),
            "config_hash": job.config_hash if alone else self.program_hash,
            "seeds": list(job.seeds) if alone else self.program_seeds,
            "spec": job.spec,
            "label": job.label,
            "warm_start": str(self.warm_start or ""),
            "warm_fresh": list(job.warm_fresh if alone else self.warm_fresh),  # alone: its own
            "layout": self.layout.label,
            "updates_done": self.updates_done,
            "train_wall_s": self.train_wall_s,
            "compute_s": self.compute_s,
            "compute_updates": self.compute_updates,
        }
        if len(self.jobs) > 1:
            meta["pack"] = [
                {"spec": j.spec, "label": j.label, "hash": j.config_hash, "seeds": list(j.seeds)}
                | ({"warm_fresh": list(j.warm_fresh)} if j.warm_fresh else {})
                for j in self.jobs
            ]
        return meta

    def load_or_init(self) -> None:
        """Resume from ``run_dir/state.npz`` if present, else initialise.

        A checkpoint of another configuration, seeds or program layout is refused before
        anything is compiled.
        """
        path = self.run_dir / "state.npz"
        if path.exists():
            meta = checkpoint.read_meta(path)
            if (
                meta.get("config_hash") != self.program_hash
                or meta.get("seeds") != self.program_seeds
            ):
                raise ValueError(f"checkpoint {path} belongs to another configuration or seeds")
            written = meta.get("layout", ProgramLayout().label)  # before layouts: 1:1
            if written != self.layout.label:
                raise ValueError(
                    f"checkpoint {path} was written under program layout {written}, this "
                    f"session runs {self.layout.label}: resume with --layout {written}"
                )
            template = self._fresh_state()
            needed = self._resume_leaves(template)
            fill = True if needed is None else [not k for k in needed]
            self.state, meta = checkpoint.load(path, template, fill_missing=fill)
            self.train_wall_s = float(meta.get("train_wall_s", 0.0))
            self.compute_s = float(meta.get("compute_s", 0.0))
            self.compute_updates = int(meta.get("compute_updates", 0))
            self.history = _history_at(self.run_dir / "history.npz", self.updates_done)
        else:
            self.state = self._fresh_state()

    def save(self) -> None:
        """Write the history, then the state (process 0 of a distributed run; every process
        takes part in gathering the state). Only the leaves a resume reads are copied off the
        device (:meth:`_resume_leaves`), about two fifths of a MuJoCo arena's state.

        Each file is replaced atomically, but the pair is not: a process killed between the
        two leaves a history one chunk ahead of the state, which :func:`_history_at` cuts
        back on resume. The other order would leave a history behind the state, metrics no
        resume can recover."""
        t0 = time.perf_counter()
        keep = self._resume_leaves(self.state)
        state = _fetch_kept(self.state, keep)
        t1 = time.perf_counter()
        self._add_phase("save_fetch", t1 - t0)
        if distributed.is_writer():
            with replacing(self.run_dir / "history.npz", "wb") as fh:
                np.savez(fh, **self.history)
            checkpoint.save(self.run_dir / "state.npz", state, self._meta(), keep=keep)
        self._add_phase("save_write", time.perf_counter() - t1)
        self.__dict__["_saves"] = self.__dict__.get("_saves", 0) + 1

    def _resume_leaves(self, state: Any) -> tuple[bool, ...] | None:
        """Per leaf of ``state``, whether the checkpoint stores it
        (:meth:`Trainer.resume_leaves`); None, every leaf, for a trainer without that rule
        (the ES program, whose state holds no environments)."""
        rule = getattr(self.trainer, "resume_leaves", None)
        if rule is None:
            return None
        try:
            return rule(state)
        except Exception as err:  # noqa: BLE001 -- a JAX whose jaxprs the rule cannot read
            # the rule only shrinks the file: without it every leaf is stored, and the run goes on
            if not self._warned_resume_rule:
                print(
                    f"warning: checkpoint stores every leaf: the resume rule failed ({err!r:.400})",
                    file=sys.stderr,
                )
                self._warned_resume_rule = True
            return None

    def _agreed(self) -> dict[str, Any]:
        """What every process of a distributed run must share before training."""
        return {
            "config_hash": self.program_hash,
            "seeds": self.program_seeds,
            "spec": self.spec,
            "label": self.label,
            "code_version": self.code_version,
            "layout": self.layout.label,
            "updates_done": self.updates_done,
        }

    # ----------------------------------------------------------------------- training
    def train(
        self,
        max_wall_s: float | None = None,
        progress: Callable[[str], None] | None = None,
        max_updates: int | None = None,
    ) -> bool:
        """Run chunks until done (True) or until ``max_wall_s`` / ``max_updates`` (False),
        writing the checkpoint after every chunk or, with :attr:`save_every_s`, after that
        many seconds of training, and always after the last chunk and at a pause."""
        if self.state is None:
            t0 = time.perf_counter()
            if "setup" not in self.__dict__.get("_phase_s", {}):
                self._add_phase("setup", t0 - self.__dict__.get("_built_at", t0))
            self.load_or_init()
            # processes that would train different programs stop here, all of them
            distributed.check_agreement(self._agreed())
            self._add_phase("init", time.perf_counter() - t0)
        cfg = self.config
        t_start = last_save = time.perf_counter()
        last_chunk_s = 0.0
        ran = 0
        while self.updates_done < cfg.num_updates:
            n = min(self.chunk, cfg.num_updates - self.updates_done)
            if max_updates is not None and ran + n > max_updates:
                return self._paused()
            elapsed = time.perf_counter() - t_start
            # one clock decides for every process of a distributed run (process 0's)
            over = max_wall_s is not None and ran and elapsed + last_chunk_s > max_wall_s
            if max_wall_s is not None and ran and distributed.writer_says(over):
                return self._paused()
            t0 = time.perf_counter()
            self.state, metrics = self.trainer.run(self.state, n)
            metrics = distributed.fetch(metrics)
            last_chunk_s = time.perf_counter() - t0
            self.train_wall_s += last_chunk_s
            if ran:  # the first chunk of a process includes compilation
                self.compute_s += last_chunk_s
                self.compute_updates += n
            ran += n
            for k, v in metrics.items():
                v = np.asarray(v)
                self.history[k] = (
                    v if k not in self.history else np.concatenate([self.history[k], v], axis=1)
                )
            t0 = time.perf_counter()
            due = self.save_every_s <= 0 or self.updates_done >= cfg.num_updates
            # one clock decides for every process of a distributed run (process 0's)
            if distributed.writer_says(due or t0 - last_save >= self.save_every_s):
                self._save_timed()
                last_save = time.perf_counter()
            else:
                self.__dict__["_unsaved"] = True
            left = -(-(cfg.num_updates - self.updates_done) // self.chunk)  # chunks to go
            elapsed = time.perf_counter() - t_start
            if left and (max_wall_s is None or elapsed + left * last_chunk_s <= max_wall_s):
                self._compile_eval_ahead()  # the run ends in this process: compile beside it
            if progress is not None:
                progress(self._progress_line(metrics, n, last_chunk_s))
        return True

    def _progress_line(self, metrics: dict[str, np.ndarray], n: int, secs: float) -> str:
        cfg = self.config
        u = self.updates_done
        sps = len(self.program_seeds) * n * cfg.steps_per_update / max(secs, 1e-9)
        jobs = f" x {len(self.jobs)} jobs" if len(self.jobs) > 1 else ""
        line = (
            f"[{cfg.arena}/{self.label}{jobs}] update {u}/{cfg.num_updates} "
            f"steps {u * cfg.steps_per_update:,}/{cfg.steps_trained:,} "
            f"train-success {float(np.mean(metrics['train/success'][:, -1])):.3f}"
        )
        if "channel/perplexity" in metrics:
            line += f" perplexity {float(np.mean(metrics['channel/perplexity'][:, -1])):.2f}"
        return line + f" {sps:,.0f} steps/s ({secs:.1f} s)"

    def throughput(self) -> float | None:
        """Training environment steps per second of the program (all seeds), compile excluded."""
        if self.compute_s <= 0 or self.compute_updates <= 0:
            return None
        n = len(self.program_seeds)
        return n * self.compute_updates * self.config.steps_per_update / self.compute_s

    # ----------------------------------------------------------------------- the end
    def evaluate(self) -> dict[str, np.ndarray]:
        """Per-seed held-out results, by the program compiled ahead where that succeeded
        (:meth:`_compile_eval_ahead`), else compiled now; the same program either way."""
        ahead = self.__dict__.get("_eval_ahead")
        if ahead is not None:
            thread, box = ahead
            thread.join()
            if "compiled" in box:
                try:
                    out = box["compiled"](*self.trainer.eval_args(self.state))
                except (TypeError, ValueError) as err:  # arguments placed otherwise than compiled
                    box["error"] = err
                else:
                    return distributed.fetch(out)
            print(
                f"note: the evaluation compiled ahead is not used ({box['error']!r:.200}); "
                "compiling it now",
                file=sys.stderr,
            )
        return distributed.fetch(self.trainer.evaluate(self.state))

    def _save_timed(self) -> None:
        """:meth:`save`, its seconds charged to the ``save`` phase."""
        t0 = time.perf_counter()
        self.save()
        self._add_phase("save", time.perf_counter() - t0)
        self.__dict__["_unsaved"] = False

    def _paused(self) -> bool:
        """False, once the chunks since the last checkpoint are written (:attr:`save_every_s`)
        and an evaluation compiling ahead has finished: a process that pauses exits with its
        state on disk and no thread left inside the compiler."""
        if self.__dict__.get("_unsaved"):
            self._save_timed()
        ahead = self.__dict__.get("_eval_ahead")
        if ahead is not None:
            ahead[0].join()
        return False

    def _compile_eval_ahead(self) -> None:
        """Compile the held-out evaluation program on a thread of its own, once, while the
        accelerator trains the remaining chunks (started at the first chunk boundary from
        which the run is expected to end in this process, at the last chunk's pace within
        ``max_wall_s``); :meth:`evaluate` then only runs it. On an
        accelerator the compilation is host work of tens of seconds that would otherwise
        fall after the last chunk (the ``finish`` phase); the program is the one
        :meth:`evaluate` would compile, lowered from the shapes, dtypes and placements of
        the state's arguments to it, so its results are the same. Off where
        :attr:`compile_eval_ahead` is False."""
        if not self.compile_eval_ahead or "_eval_ahead" in self.__dict__:
            return
        program = self.trainer.eval_program()
        specs = jax.tree.map(_abstract, self.trainer.eval_args(self.state))
        box: dict[str, Any] = {}

        def work() -> None:
            t0 = time.perf_counter()
            try:
                box["compiled"] = program.lower(*specs).compile()
            except Exception as err:  # noqa: BLE001 -- evaluate() then compiles as it always did
                box["error"] = err
            box["seconds"] = time.perf_counter() - t0

        thread = threading.Thread(target=work, name="compile-evaluation", daemon=True)
        thread.start()
        self.__dict__["_eval_ahead"] = (thread, box)

    def record_dirs(self) -> list[Path]:
        """Where :meth:`finish` writes ``records.json`` and the final parameters: each job's
        own run directory."""
        return [j.run_dir for j in self.jobs]

    def finish(self) -> list[dict[str, Any]]:
        """Evaluate, write per-seed final parameters, and return one record per seed of
        every job, job by job (each into the job's own run directory)."""
        if self.state is None or self.updates_done < self.config.num_updates:
            raise RuntimeError("finish() before training is complete")
        t0 = time.perf_counter()
        try:
            return self._finish()
        finally:
            self._add_phase("finish", time.perf_counter() - t0)

    def phase_seconds(self) -> dict[str, float]:
        """Seconds this process spent outside the update chunks, by phase: ``setup`` (from
        building the session, arena and trainer to the start of training: the command's
        checks of the ledger fall in it), ``init`` (building or loading the first state),
        ``save`` (fetching and writing the checkpoint after every chunk) and ``finish``
        (evaluation, final parameters and records). ``train_wall_s``, the records'
        ``wall_s``, counts the chunks alone, so these and the process's imports before the
        session existed are what a device command spends beyond it. A record's
        ``overhead_s`` is their sum up to its evaluation (:meth:`finish`)."""
        return {k: self.__dict__.get("_phase_s", {}).get(k, 0.0) for k in PHASES}

    def checkpoint_seconds(self) -> dict[str, float]:
        """The ``save`` phase of :meth:`phase_seconds` in its parts: ``writes`` (how many
        checkpoints were written), ``fetch`` (deciding which leaves to keep and copying them
        off the device) and ``write`` (the history and state files, synced to disk)."""
        phases = self.__dict__.get("_phase_s", {})
        return {
            "writes": float(self.__dict__.get("_saves", 0)),
            "fetch": phases.get("save_fetch", 0.0),
            "write": phases.get("save_write", 0.0),
        }

    def _add_phase(self, name: str, seconds: float) -> None:
        # kept in the instance's dict, so a subclass that builds its own (ESSession) has it too
        phases = self.__dict__.setdefault("_phase_s", {})
        phases[name] = phases.get(name, 0.0) + seconds

    def _finish(self) -> list[dict[str, Any]]:
        t0 = time.perf_counter()
        ev = self.evaluate()
        phases = self.phase_seconds()
        self._overhead_s = sum(phases.values()) + time.perf_counter() - t0
        params = distributed.fetch(self.state.params)
        writes = distributed.is_writer()
        curve_idx = np.unique(np.linspace(0, self.config.num_updates - 1, 16).astype(int))
        spu = self.config.steps_per_update
        rate = self.trainer.channel.rate_bits
        tput = self.throughput()
        records = []
        i = 0  # the program's seed index
        for job in self.jobs:
            job_records = []
            for seed in job.seeds:
                rec = self._record(job, seed, i, ev, params, curve_idx, spu, rate, tput, writes)
                job_records.append(rec)
                i += 1
            if writes:
                job.run_dir.mkdir(parents=True, exist_ok=True)
                with open(job.run_dir / "records.json", "w") as fh:
                    json.dump(job_records, fh, indent=1, allow_nan=False)
            records.extend(job_records)
        return records

    def _record(self, job, seed, i, ev, params, curve_idx, spu, rate, tput, writes):
        """The record of program seed ``i`` (``seed`` of ``job``); writes its finals."""
        agents = {"sender": params["sender"], "receiver": params["receiver"]}
        agents = jax.tree.map(lambda x: x[i], agents)
        chan = jax.tree.map(lambda x: x[i], params["channel"])
        final = job.run_dir / f"final_seed{seed}.npz"
        if writes:
            checkpoint.save(final, agents, {"seed": seed, **self._meta(job)})
            checkpoint.save(job.run_dir / f"channel_seed{seed}.npz", chan, {"seed": seed})
        cfg = job.config
        rec: dict[str, Any] = {
            "spec": job.spec,
            "arena": cfg.arena,
            "condition": job.label,
            "seed": seed,
            "steps": cfg.total_steps,
            "success": float(ev["success"][i]),
            "return": float(ev["return"][i]),
            "config_hash": job.config_hash,
            "code_version": self.code_version,
            "device": self.device_name,
            "wall_s": round(self.train_wall_s, 3),
            "overhead_s": round(self._overhead_s, 3),
            "channel": cfg.condition,
            "rate_bits": rate,
            "critic": cfg.critic,
            "steps_trained": cfg.steps_trained,
            "eval_episodes": cfg.eval_episodes,
            "n_seeds_program": len(self.program_seeds),
            "layout": self.layout.label,
            "warm_start": str(self.warm_start) if self.warm_start else None,
            "checkpoint": str(final),
            "train_success_curve": [
                [int((j + 1) * spu), float(self.history["train/success"][i, j])] for j in curve_idx
            ],
        }
        if len(self.jobs) > 1:
            rec["n_jobs_program"] = len(self.jobs)
        if job.warm_fresh:
            rec["warm_fresh"] = list(job.warm_fresh)
        if tput is not None:
            rec["throughput_steps_per_s"] = round(tput, 1)
        if "perplexity" in ev:
            rec["perplexity_eval"] = float(ev["perplexity"][i])
            rec["perplexity_curve"] = [
                [int((j + 1) * spu), float(self.history["channel/perplexity"][i, j])]
                for j in curve_idx
            ]
        losses = self.history.get("loss/total")
        bad_update = None if losses is None else divergence.first_nonfinite_update(losses[i])
        return divergence.annotate(
            rec,
            params_finite=divergence.all_finite(jax.tree_util.tree_leaves((agents, chan))),
            diverged_at_step=None if bad_update is None else (bad_update + 1) * spu,
        )
