"""Resumable sweeps: what is still to run, cut into chunks that fit one accelerator command.

:func:`pending` drops every job whose ledger key is already recorded, so a re-run of a sweep
only schedules what is missing. :func:`plan_chunks` groups the remaining jobs that differ
only by seed (one vmapped program trains them together) and cuts each group into chunks
whose estimated wall time fits the per-command budget:

.. math::

    t(\\text{chunk}) = t_0 + \\frac{(n_\\text{seeds} + h) \\cdot \\text{steps}}{R}

with ``t0`` the seconds a chunk spends outside its training chunks (start-up, building the
session, checkpoint writes, evaluation: the records' ``overhead_s``), ``R`` the aggregate
environment steps per second that one program approaches as its seeds grow and ``h`` the
seed count at which it runs at half that rate: a program of ``n`` seeds runs at
``r(n) = R n / (n + h)``, because few seeds leave the accelerator partly idle. ``h = 0`` is
the proportional model. :func:`fit_throughput` estimates ``R`` and ``h`` from rates measured
at several seed counts. A chunk is given as
many seeds as fit ``safety * budget``. When not even one seed fits, the chunk keeps up to
``max_seeds`` seeds and is run as several resumable *segments* (the trainer checkpoints and
resumes), each within the budget.

An arena with no throughput estimate of its own (no accelerator records, no training
benchmark) is planned at the estimate of its *twin* (:data:`THROUGHPUT_TWIN`), the registered
arena whose physics it runs, rather than at a guess; :func:`throughput_source` names the
arena whose estimate plans each one.

>>> from empirics.experiments.specs import SPECS
>>> tp = Throughput(steps_per_s=2_000_000.0, overhead_s=60.0, max_seeds=25)
>>> [c.n_seeds for c in plan_chunks(SPECS["warmstart"].jobs(), tp)]
[25]

:func:`pack_commands` then puts several single-segment chunks into one command where they
fit together (``empirics/experiments/gpu_queue.sh`` runs them in order). Only the part
``shared_s`` of the overhead that a command pays once (installing, packing results) is saved
by sharing; each chunk still compiles its own program:

.. math::

    t(\\text{command}) = \\sum_i t(\\text{chunk}_i) - (n - 1)\\, t_\\text{shared}
    \\le \\text{safety} \\cdot \\text{budget}.

Before that, :func:`pack_chunks` trains chunks of *different* jobs in one program where it
pays (``empirics.ppo.packing``): chunks of one arena, condition, step budget, trainer options
and seeds whose arena overrides differ only in packable fields (the coupling knob's values).
``k`` chunks of ``n`` seeds packed into one program take ``t_0 + (k n + h) steps / R``
instead of ``k`` programs' ``k (t_0 + (n + h) steps / R) - (k - 1) t_shared`` in one
command: packing saves ``(k - 1) (t_0 - t_shared + h steps / R)``, the compile overheads and
the idle share of a small program, whenever that is positive and the packed program still
fits one command.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from typing import Any

from empirics.experiments.ledger import Ledger
from empirics.experiments.specs import SPECS, Job

__all__ = [
    "Throughput",
    "THROUGHPUT_TWIN",
    "throughput_source",
    "fit_throughput",
    "curve_donor",
    "borrow_curve",
    "Chunk",
    "pending",
    "status_rows",
    "CHECKPOINT_GROWTH",
    "carry_limits",
    "seed_bytes",
    "plan_chunks",
    "pack_commands",
    "command_seconds",
    "pack_chunks",
    "jobs_pack",
    "PACKED_MAX_SEEDS",
    "COMMAND_BUDGET_S",
    "COMMAND_SAFETY",
    "SHARED_OVERHEAD_S",
    "DEFAULT_OVERHEAD_S",
    "PROCESS_START_S",
]

#: the longest one accelerator command may run, seconds
COMMAND_BUDGET_S = 600.0
#: the share of that budget a plan fills, leaving room for throughput below the estimate
COMMAND_SAFETY = 0.8
#: the part of a command's overhead paid once however many chunks it runs (installing the
#: wheels, packing results), seconds; compilation is paid per chunk
SHARED_OVERHEAD_S = 60.0

#: a command's overhead per chunk (``Throughput.overhead_s``, ``t_0``) where the ledger records
#: none for the arena (``overhead_s`` of the records, :data:`PROCESS_START_S` added)
DEFAULT_OVERHEAD_S = 90.0
#: seconds a training command spends before its session exists, which a record's
#: ``overhead_s`` leaves out: the imports (about 4 s on the 2-core CPU machine) and the
#: queue's own start (wheels, code version)
PROCESS_START_S = 10.0

#: the most seeds of one packed program (4 jobs x 25 seeds, the largest size
#: ``benchmarks/packing.py`` measures)
PACKED_MAX_SEEDS = 100

#: variant arena -> the registered arena whose physics it runs (its class's registered base):
#: the same MJX model and step, so the same steps/s up to what the variant adds.
#: ``bimanual_pc`` only changes how the bar's contact reaches the arms' joints (``backdrive``),
#: ``uav_ugv_balanced`` adds a heading mark and exact quarter-turn rotations of the UGV's frame
THROUGHPUT_TWIN: Mapping[str, str] = {"bimanual_pc": "bimanual", "uav_ugv_balanced": "uav_ugv"}


def throughput_source(
    arena: str, known: Collection[str], twins: Mapping[str, str] = THROUGHPUT_TWIN
) -> str | None:
    """The arena whose throughput estimate plans ``arena``: itself where ``known`` holds it,
    else its twin (``twins``) where ``known`` holds that, else None (nothing measured).

    >>> throughput_source("bimanual_pc", {"bimanual", "uav_ugv"})
    'bimanual'
    >>> throughput_source("bimanual_pc", {"bimanual", "bimanual_pc"})
    'bimanual_pc'
    >>> throughput_source("bihumanoid", {"bimanual"}) is None
    True
    """
    if arena in known:
        return arena
    twin = twins.get(arena)
    return twin if twin is not None and twin in known else None


@dataclasses.dataclass(frozen=True)
class Throughput:
    """How fast one vmapped training program runs on the accelerator.

    Parameters
    ----------
    steps_per_s
        Aggregate environment steps per second of one program, all its seeds together, as its
        seed count grows (``R`` of the module docstring); with ``half_seeds = 0`` the rate at
        every seed count.
    overhead_s
        Seconds a chunk's program spends outside its training chunks: start-up, building the
        session, checkpoint writes and evaluation (``t0``; the rate counts the chunks, the
        first one's compilation included).
    max_seeds
        The most seeds one program may vmap (memory).
    half_seeds
        The seed count at which one program runs at half of ``steps_per_s`` (``h``).
    measured_at
        For a proportional estimate (``half_seeds = 0``), the seed count whose rate it is
        (None: ``max_seeds``), which :func:`borrow_curve` keeps on a donor's curve. Where an
        estimate comes from, not what it predicts, so equality ignores it.
    """

    steps_per_s: float
    overhead_s: float = 90.0
    max_seeds: int = 25
    half_seeds: float = 0.0
    measured_at: int | None = dataclasses.field(default=None, compare=False)

    def __post_init__(self) -> None:
        if not (self.steps_per_s > 0 and math.isfinite(self.steps_per_s)):
            raise ValueError(f"steps_per_s must be positive and finite, got {self.steps_per_s}")
        if self.overhead_s < 0:
            raise ValueError(f"overhead_s must be >= 0, got {self.overhead_s}")
        if self.max_seeds < 1:
            raise ValueError(f"max_seeds must be >= 1, got {self.max_seeds}")
        if not (self.half_seeds >= 0 and math.isfinite(self.half_seeds)):
            raise ValueError(f"half_seeds must be >= 0 and finite, got {self.half_seeds}")

    def program_seconds(self, n_seeds: int, steps: int) -> float:
        """Seconds one program of ``n_seeds`` seeds takes for ``steps`` steps each, overhead
        excluded: ``(n + h) steps / R``.

        >>> Throughput(2e6, half_seeds=15.0).program_seconds(25, 2_000_000)
        40.0
        """
        return (n_seeds + self.half_seeds) * steps / self.steps_per_s

    def seeds_within(self, seconds: float, steps: int) -> int:
        """The most seeds ``n`` whose program of ``steps`` steps each ends within ``seconds``,
        ``(n + h) steps / R <= seconds`` (the inverse of :meth:`program_seconds`); 0 where not
        even one seed fits.

        >>> Throughput(2e6, half_seeds=15.0).seeds_within(40.0, 2_000_000)
        25
        """
        return max(0, math.floor(seconds * self.steps_per_s / steps - self.half_seeds + 1e-9))

    def rate(self, n_seeds: int) -> float:
        """Aggregate steps per second of a program of ``n_seeds`` seeds, ``R n / (n + h)``."""
        return self.steps_per_s * n_seeds / (n_seeds + self.half_seeds)


def fit_throughput(
    samples: Iterable[tuple[int, float]], overhead_s: float = 90.0, max_seeds: int = 25
) -> Throughput:
    """``R`` and ``h`` of the module docstring from measured ``(n_seeds, steps per s)`` pairs.

    The seconds per step of a program, ``n / r(n) = n / R + h / R``, are linear in ``n``. The
    median rate at each seed count gives one point (so many records at one count do not
    outweigh the others), and a least-squares line with both coefficients kept non-negative
    gives ``1 / R`` as its slope and ``h / R`` as its intercept. With one seed count measured,
    or a line of zero slope, the plan falls back on the proportional model at the median
    rate of the largest count.

    >>> tp = fit_throughput([(8, 1.6e6 * 8 / 24), (24, 1.6e6 * 24 / 40), (24, 9e5)])
    >>> round(tp.steps_per_s), round(tp.half_seeds, 6)
    (1600000, 16.0)

    Raises
    ------
    ValueError
        No samples, or a seed count below 1 or a rate that is not positive and finite.
    """
    from scipy.optimize import nnls

    by: dict[int, list[float]] = {}
    for n, rate in samples:
        if int(n) != n or n < 1:
            raise ValueError(f"seed count must be a positive integer, got {n!r}")
        if not (rate > 0 and math.isfinite(rate)):
            raise ValueError(f"rate must be positive and finite, got {rate!r}")
        by.setdefault(int(n), []).append(float(rate))
    if not by:
        raise ValueError("no throughput samples to fit")
    counts = sorted(by)
    medians = [statistics.median_high(by[n]) for n in counts]
    if len(counts) >= 2:
        design = [[n, 1.0] for n in counts]
        (slope, intercept), _ = nnls(design, [n / r for n, r in zip(counts, medians)])
        if slope > 0:
            return Throughput(float(1 / slope), overhead_s, max_seeds, float(intercept / slope))
    return Throughput(medians[-1], overhead_s, max_seeds, measured_at=counts[-1])


def curve_donor(
    arena: str, measured: Mapping[str, Throughput], twins: Mapping[str, str] = THROUGHPUT_TWIN
) -> str | None:
    """The arena whose saturation curve an arena measured at one seed count borrows
    (:func:`borrow_curve`): its physics twin where that has a curve, else, of the arenas
    with one, that of the largest ``h``, the most gradual; None where ``arena`` has a curve of
    its own or no arena has one.

    The largest ``h`` is the cautious choice for the chunks a plan shortens: at fewer seeds
    than were measured it predicts the lowest rate, so a chunk is planned long rather than
    cut off at its deadline with a checkpoint too large to carry.

    >>> m = {"a": Throughput(2e6, half_seeds=20.0), "b": Throughput(1e6, half_seeds=30.0),
    ...      "c": Throughput(1e6), "d": Throughput(1e6)}
    >>> curve_donor("c", m, {"c": "a"}), curve_donor("d", m, {}), curve_donor("a", m, {})
    ('a', 'b', None)
    """
    own = measured.get(arena)
    if own is not None and own.half_seeds > 0:
        return None
    twin = twins.get(arena)
    if twin in measured and measured[twin].half_seeds > 0:
        return twin
    curved = [(tp.half_seeds, a) for a, tp in measured.items() if tp.half_seeds > 0]
    return max(curved)[1] if curved else None


def borrow_curve(own: Throughput, twin: Throughput, n_seeds: int) -> Throughput:
    """``own``, a proportional estimate (``h = 0``: measured at one seed count,
    ``own.measured_at`` or else ``n_seeds``),
    put on the saturation curve of its physics twin (:data:`THROUGHPUT_TWIN`): the twin's
    ``h`` and the ``R`` at which the rate at ``n_seeds`` stays the measured ``r``,
    ``R' = r (n + h) / n``. The same physics leaves the accelerator idle at the same seed
    counts; without this an arena trained at 25 seeds only would be planned as if more seeds
    in one program ran no faster. Any other ``own`` (or a twin without a curve) is returned
    as it is.

    >>> tp = borrow_curve(Throughput(1.4e6), Throughput(3e6, half_seeds=25.0), 25)
    >>> round(tp.steps_per_s), tp.half_seeds, round(tp.rate(25))
    (2800000, 25.0, 1400000)
    >>> at10 = borrow_curve(Throughput(8e5, measured_at=10), Throughput(3e6, half_seeds=25.0), 25)
    >>> round(at10.rate(10))  # the rate stays where it was measured
    800000
    """
    if own.half_seeds > 0 or twin.half_seeds <= 0:
        return own
    h = twin.half_seeds
    n = own.measured_at or n_seeds
    rate = own.steps_per_s * (n + h) / n
    return dataclasses.replace(own, steps_per_s=rate, half_seeds=h)


@dataclasses.dataclass(frozen=True)
class Chunk:
    """Jobs of one group trained together, in ``segments`` resumable commands."""

    jobs: tuple[Job, ...]
    segments: int
    seconds_per_segment: float
    #: the estimate it was planned at (:func:`pack_chunks` prices a packed program with it)
    throughput: Throughput | None = None

    @property
    def n_seeds(self) -> int:
        """Seeds trained by the chunk's program (all its groups')."""
        return len(self.jobs)

    @property
    def groups(self) -> tuple[tuple, ...]:
        """The job groups the chunk trains, in order: one, or several packed into one
        program (:func:`pack_chunks`)."""
        return tuple(dict.fromkeys(j.group for j in self.jobs))

    @property
    def seeds(self) -> tuple[int, ...]:
        """The seeds of each group, in order (a packed chunk's groups share them)."""
        head = self.head.group
        return tuple(j.seed for j in self.jobs if j.group == head)

    @property
    def head(self) -> Job:
        """The first job (of the first group)."""
        return self.jobs[0]

    @property
    def specs(self) -> tuple[str, ...]:
        """The spec of each group, in order."""
        return tuple(g[0] for g in self.groups)

    def describe(self) -> str:
        """A one-line human summary."""
        j = self.head
        seeds = _ranges(self.seeds)
        seg = f", {self.segments} resumable segments" if self.segments > 1 else ""
        specs = "+".join(self.specs)
        packed = f" ({len(self.groups)} jobs in one program)" if len(self.groups) > 1 else ""
        return (
            f"{specs}/{j.arena}/{j.condition} seeds {seeds} x {j.steps:,} steps{packed}: "
            f"~{self.seconds_per_segment:.0f} s per command{seg}"
        )


def _ranges(seeds: Sequence[int]) -> str:
    """``[0, 1, 2, 5]`` -> ``'0-2,5'``."""
    out: list[str] = []
    s = sorted(seeds)
    i = 0
    while i < len(s):
        j = i
        while j + 1 < len(s) and s[j + 1] == s[j] + 1:
            j += 1
        out.append(str(s[i]) if i == j else f"{s[i]}-{s[j]}")
        i = j + 1
    return ",".join(out)


def pending(
    jobs: Iterable[Job], ledger: Ledger, record_spec: Callable[[str], str] | None = None
) -> list[Job]:
    """The jobs whose key is not yet in ``ledger``, in their given order; ``record_spec``
    maps a job's spec to the one its records carry where a learner files them under another
    (ES: ``es_<spec>``, :func:`empirics.es.config.es_spec`)."""
    done = ledger.keys()
    if record_spec is None:
        return [j for j in jobs if j.key not in done]
    return [j for j in jobs if j.key._replace(spec=record_spec(j.spec)) not in done]


def _check_safety(safety: float) -> None:
    if not 0 < safety <= 1:
        raise ValueError(f"safety must be in (0, 1], got {safety}")


#: how much larger a paused checkpoint comes back than ``benchmarks/checkpoint_sizes.py``
#: measures it (after one update; a trained state packs worse, and the archive holds the run's
#: metadata and history too), a bound on what was seen at 10 seeds on the GPU: 1.02 and 1.04
#: (``bimanual_pc`` ``vq_k4`` and silence, ``results/logs/gpu_20261225_session3``), 1.05
#: (``bihumanoid`` ``vq_k4``, ``results/logs/gpu_20261225_session4``)
CHECKPOINT_GROWTH = 1.1


def seed_bytes(
    sizes: Mapping[str, Mapping[str, Mapping[str, Any]]], growth: float = CHECKPOINT_GROWTH
) -> dict[str, float]:
    """Per arena of ``sizes`` (``results/benchmarks/checkpoint_sizes.json``'s ``arenas``),
    the packed bytes a plan reserves for one seed's paused checkpoint: its largest
    condition's measured size times ``growth`` (:data:`CHECKPOINT_GROWTH`).

    >>> sizes = {"a": {"x": {"gzip_bytes_per_seed": 3e6}, "y": {"gzip_bytes_per_seed": 4e6}}}
    >>> seed_bytes(sizes, growth=1.0)
    {'a': 4000000.0}
    >>> round(seed_bytes(sizes)["a"])
    4400000
    """
    return {
        arena: growth * max(float(c["gzip_bytes_per_seed"]) for c in conds.values())
        for arena, conds in sizes.items()
    }


def carry_limits(
    sizes: Mapping[str, Mapping[str, Mapping[str, Any]]],
    carry_bytes: float,
    twins: Mapping[str, str] = THROUGHPUT_TWIN,
) -> dict[str, int]:
    """Per arena, the most seeds whose paused checkpoint fits ``carry_bytes`` packed: the
    floor of ``carry_bytes`` over :func:`seed_bytes` of ``sizes``
    (``results/benchmarks/checkpoint_sizes.json``'s ``arenas``); an arena not measured takes
    its physics twin's limit; at least 1.

    >>> carry_limits({"a": {"x": {"gzip_bytes_per_seed": 3e6}, "y": {"gzip_bytes_per_seed": 4e6}}},
    ...              13.2e6, {"b": "a"})
    {'a': 3, 'b': 3}
    """
    out = {a: max(1, math.floor(carry_bytes / worst)) for a, worst in seed_bytes(sizes).items()}
    for arena, twin in twins.items():
        if arena not in out and twin in out:
            out[arena] = out[twin]
    return out


def plan_chunks(
    jobs: Iterable[Job],
    throughput: Throughput | Mapping[str, Throughput],
    *,
    budget_s: float = COMMAND_BUDGET_S,
    safety: float = COMMAND_SAFETY,
    carry_seeds: Mapping[str, int] | None = None,
) -> list[Chunk]:
    """Cut ``jobs`` into chunks that each fit one command of ``budget_s`` seconds.

    Parameters
    ----------
    jobs
        Jobs to schedule (usually :func:`pending`'s answer).
    throughput
        One :class:`Throughput`, or one per arena name.
    budget_s, safety
        Each segment is planned to take at most ``safety * budget_s`` seconds.
    carry_seeds
        Per arena, the most seeds a chunk of several segments may hold, so that its paused
        checkpoint travels between commands (:func:`carry_limits`); an arena not named is
        limited by ``max_seeds`` alone.

    Raises
    ------
    ValueError
        The overhead alone exceeds the usable budget, or an arena has no throughput.
    """
    _check_safety(safety)
    groups: dict[tuple, list[Job]] = {}
    for job in jobs:
        groups.setdefault(job.group, []).append(job)
    chunks: list[Chunk] = []
    for members in groups.values():
        arena = members[0].arena
        if isinstance(throughput, Throughput):
            tp = throughput
        else:
            if arena not in throughput:
                raise ValueError(f"no throughput estimate for arena {arena!r}")
            tp = throughput[arena]
        usable = safety * budget_s - tp.overhead_s
        if usable <= 0:
            raise ValueError(
                f"overhead {tp.overhead_s} s leaves no time in a {safety} x {budget_s} s command"
            )
        steps = members[0].steps
        fit = tp.seeds_within(usable, steps)
        members = sorted(members, key=lambda j: j.seed)
        if fit >= min(_unsplit_seeds(tp), len(members)):
            size = min(fit, tp.max_seeds)
            for i in range(0, len(members), size):
                part = tuple(members[i : i + size])
                seconds = tp.overhead_s + tp.program_seconds(len(part), steps)
                chunks.append(Chunk(part, 1, seconds, tp))
        else:
            size = max(1, min(tp.max_seeds, (carry_seeds or {}).get(arena, tp.max_seeds)))
            for i in range(0, len(members), size):
                part = tuple(members[i : i + size])
                total = tp.program_seconds(len(part), steps)
                segments = math.ceil(total / usable)
                chunks.append(Chunk(part, segments, tp.overhead_s + total / segments, tp))
    return chunks


def _unsplit_seeds(tp: Throughput) -> int:
    """The fewest seeds a chunk is split down to under ``tp``: a proportional estimate
    (``h = 0``) measured at ``n0`` seeds prices fewer seeds at the total rate of ``n0``, which
    a smaller program does not reach, so a job that does not fit one command at ``n0`` runs
    in resumable segments instead of being split below it; 1 for a fitted curve.

    >>> _unsplit_seeds(Throughput(6e5, measured_at=10)), _unsplit_seeds(Throughput(6e5))
    (10, 1)
    >>> _unsplit_seeds(Throughput(3e6, half_seeds=26.7, measured_at=10))
    1
    """
    return tp.measured_at if tp.half_seeds == 0 and tp.measured_at else 1


#: trainer options that set only a job's first state, which a packed program takes per job:
#: the parts of a warm start taken fresh and the channel's overrides (of which
#: ``empirics.ppo.packing.pack_problem`` lets through only those that set its initial
#: parameters)
_FIRST_STATE_OPTIONS = ("warm_fresh", "channel_overrides")


def _pack_key(chunk: Chunk) -> tuple | None:
    """Chunks with one key may share a program if their configurations pack (``jobs_pack``):
    one arena, condition, budget, seeds, warm-start source and trainer options but those of
    :data:`_FIRST_STATE_OPTIONS`; None: a chunk that packs with nothing (several segments,
    or already packed)."""
    j = chunk.head
    if chunk.segments != 1 or len(chunk.groups) != 1 or chunk.throughput is None:
        return None
    program = tuple((k, v) for k, v in j.trainer if k not in _FIRST_STATE_OPTIONS)
    return (j.arena, j.condition, j.steps, program, chunk.seeds)


def jobs_pack(jobs: Sequence[Job]) -> bool:
    """Whether one program can train ``jobs`` (one per group): their training
    configurations differ only in packable arena fields (``empirics.ppo.packing``; imports
    the trainer, so only called where chunks could pack)."""
    from empirics.experiments.runner import train_config
    from empirics.ppo.packing import pack_problem

    try:
        return pack_problem([train_config(j) for j in jobs]) is None
    except ValueError:  # an unknown arena field: the run itself will say so
        return False


def pack_chunks(
    chunks: Sequence[Chunk],
    *,
    budget_s: float = COMMAND_BUDGET_S,
    safety: float = COMMAND_SAFETY,
    shared_s: float = SHARED_OVERHEAD_S,
    max_seeds: int = PACKED_MAX_SEEDS,
    packs=jobs_pack,
) -> list[Chunk]:
    """``chunks`` with those that pay packed into one program each (module docstring).

    In the given order, each chunk joins the first earlier packed chunk of its key
    (:func:`_pack_key`) whose jobs it packs with (``packs``, on one job per group) where the
    packed program still fits ``safety * budget_s``, carries at most ``max_seeds`` seeds and
    takes less than the chunks run one after the other in one command
    (:func:`command_seconds`); else it stays as it is. The packed chunk takes the place of
    its first member.

    Raises
    ------
    ValueError
        ``safety`` outside (0, 1].
    """
    _check_safety(safety)
    limit = safety * budget_s
    out: list[list[Chunk]] = []
    for chunk in chunks:
        key = _pack_key(chunk)
        host = None
        for members in out if key is not None else ():
            if _pack_key(members[0]) != key:
                continue
            joined = [*members, chunk]
            n = sum(c.n_seeds for c in joined)
            tp = members[0].throughput
            packed_s = tp.overhead_s + tp.program_seconds(n, chunk.head.steps)
            if (
                n <= max_seeds
                and packed_s <= limit
                and packed_s < command_seconds(joined, shared_s)
                and packs([c.head for c in joined])
            ):
                host = members
                break
        if host is None:
            out.append([chunk])
        else:
            host.append(chunk)
    packed = []
    for members in out:
        if len(members) == 1:
            packed.append(members[0])
            continue
        tp = members[0].throughput
        jobs = tuple(j for c in members for j in c.jobs)
        seconds = tp.overhead_s + tp.program_seconds(len(jobs), members[0].head.steps)
        packed.append(Chunk(jobs, 1, seconds, tp))
    return packed


def command_seconds(chunks: Sequence[Chunk], shared_s: float = SHARED_OVERHEAD_S) -> float:
    """Planned wall time of one command running ``chunks`` in order (module docstring)."""
    if not chunks:
        return 0.0
    return sum(c.seconds_per_segment for c in chunks) - (len(chunks) - 1) * shared_s


def pack_commands(
    chunks: Sequence[Chunk],
    *,
    budget_s: float = COMMAND_BUDGET_S,
    safety: float = COMMAND_SAFETY,
    shared_s: float = SHARED_OVERHEAD_S,
) -> list[tuple[Chunk, ...]]:
    """Group ``chunks`` into accelerator commands, first fit in the given order.

    A chunk of several resumable segments keeps commands of its own (one per segment run, as
    :func:`plan_chunks` planned it); a single-segment chunk joins the first command it fits
    into under ``safety * budget_s`` (:func:`command_seconds`), else opens a new one. The
    given order is the order of priority, so the first commands hold the first chunks.

    Raises
    ------
    ValueError
        ``safety`` outside (0, 1] or a negative ``shared_s``.
    """
    _check_safety(safety)
    if shared_s < 0:
        raise ValueError(f"shared_s must be >= 0, got {shared_s}")
    limit = safety * budget_s
    commands: list[list[Chunk]] = []
    for chunk in chunks:
        # a command holding a segmented chunk is that chunk's alone
        host = next(
            (
                cmd
                for cmd in commands
                if chunk.segments == cmd[0].segments == 1
                and command_seconds([*cmd, chunk], shared_s) <= limit
            ),
            None,
        )
        if host is None:
            commands.append([chunk])
        else:
            host.append(chunk)
    return [tuple(c) for c in commands]


def status_rows(
    ledger: Ledger, spec_names: Sequence[str], record_spec: Callable[[str], str] | None = None
) -> list[tuple[str, str, str, int, int]]:
    """``(spec, arena, condition, recorded, planned)`` for every trained condition; with
    ``record_spec`` (as in :func:`pending`) the records counted are those filed under the
    mapped spec, which the row names."""
    done = ledger.keys()
    rows = []
    for name in spec_names:
        spec = SPECS[name]
        shown = name if record_spec is None else record_spec(name)
        for arena in spec.arenas:
            for condition in spec.conditions:
                keys = [
                    j.key._replace(spec=shown)
                    for j in spec.jobs()
                    if j.arena == arena and j.condition == condition
                ]
                rows.append((shown, arena, condition, sum(k in done for k in keys), len(keys)))
    return rows
