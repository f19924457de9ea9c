"""Tests of sweep planning: skipping recorded seeds and chunking to the command budget."""

from __future__ import annotations

import pytest

from empirics.experiments import sweep as W
from empirics.experiments.ledger import Ledger
from empirics.experiments.specs import PARTIAL, SPECS


def _record(job, success=0.5):
    return dict(
        spec=job.spec,
        arena=job.arena,
        condition=job.condition,
        seed=job.seed,
        steps=job.steps,
        success=success,
        config_hash=job.config_hash(),
        code_version="t",
        device="cpu",
        wall_s=1.0,
    )


def test_rerun_skips_recorded(tmp_path):
    """pending() drops exactly the recorded keys and keeps order."""
    led = Ledger(tmp_path / "l.jsonl")
    jobs = SPECS["warmstart"].jobs()
    led.extend([_record(j) for j in jobs[:10]])
    left = W.pending(jobs, led)
    assert left == jobs[10:]
    led.extend([_record(j) for j in left])
    assert W.pending(jobs, led) == []


def test_chunks_fit_budget_and_cover_jobs():
    """Every pending job lands in exactly one chunk, each within safety x budget."""
    jobs = SPECS["main"].jobs()
    tp = W.Throughput(steps_per_s=400_000.0, overhead_s=60.0, max_seeds=25)
    chunks = W.plan_chunks(jobs, tp, budget_s=600.0, safety=0.8)
    covered = [j for c in chunks for j in c.jobs]
    assert sorted(covered, key=lambda j: j.key) == sorted(jobs, key=lambda j: j.key)
    # 15M / 4e5 = 37.5 s per seed; usable 480 - 60 = 420 s -> 11 seeds per chunk
    assert max(c.n_seeds for c in chunks) == 11
    assert all(c.segments == 1 and c.seconds_per_segment <= 480.0 for c in chunks)
    assert all(len({j.group for j in c.jobs}) == 1 for c in chunks)


def test_slow_arena_gets_resumable_segments():
    """When one seed cannot fit a command, the chunk is split into resumable segments."""
    jobs = SPECS["warmstart"].jobs()
    tp = {PARTIAL: W.Throughput(steps_per_s=20_000.0, overhead_s=60.0, max_seeds=25)}
    (chunk,) = W.plan_chunks(jobs, tp)
    total = 25 * 15_000_000 / 20_000.0
    assert chunk.segments == -(-int(total) // 420)
    assert chunk.seconds_per_segment <= 480.0 + 1e-9
    assert "resumable" in chunk.describe()


def test_bad_throughput_rejected():
    """An overhead that fills the budget or a missing arena estimate is an error."""
    jobs = SPECS["main"].jobs()
    with pytest.raises(ValueError, match="no time"):
        W.plan_chunks(jobs, W.Throughput(1e6, overhead_s=500.0))
    with pytest.raises(ValueError, match="no throughput"):
        W.plan_chunks(jobs, {"uav_ugv": W.Throughput(1e6)})
    with pytest.raises(ValueError):
        W.Throughput(0.0)


def test_fit_throughput_recovers_the_saturation_curve():
    """Noiseless rates r(n) = R n / (n + h) at three seed counts give back R and h; with one
    count, or rates that rise faster than the seed count (no non-negative line), the model
    falls back on the median rate of the largest count; bad samples are refused."""
    samples = [(n, 3e6 * n / (n + 20)) for n in (5, 12, 25)]
    tp = W.fit_throughput(samples, overhead_s=30.0, max_seeds=25)
    assert tp.steps_per_s == pytest.approx(3e6) and tp.half_seeds == pytest.approx(20.0)
    assert (tp.overhead_s, tp.max_seeds) == (30.0, 25)
    assert tp.rate(12) == pytest.approx(samples[1][1])
    assert W.fit_throughput([(25, 1e6), (25, 3e6), (25, 2e6)]) == W.Throughput(2e6)
    # per-seed time falls as seeds grow: no line with slope and intercept >= 0 beats a flat
    # one, and a flat line has no rate
    assert W.fit_throughput([(5, 1e6), (25, 9e6)]) == W.Throughput(9e6)
    for bad in ([], [(0, 1e6)], [(2.5, 1e6)], [(5, -1.0)], [(5, float("nan"))]):
        with pytest.raises(ValueError):
            W.fit_throughput(bad)
    with pytest.raises(ValueError, match="half_seeds"):
        W.Throughput(1e6, half_seeds=-1.0)


def test_throughput_source_prefers_the_arena_then_its_twin():
    """An arena's own estimate plans it; without one its twin's does; without either, or for
    an arena with no twin, there is no source (the plan's guess applies)."""
    assert W.throughput_source(PARTIAL, {PARTIAL, "bimanual"}) == PARTIAL
    assert W.throughput_source(PARTIAL, {"bimanual", "uav_ugv"}) == "bimanual"
    assert W.throughput_source("uav_ugv_balanced", {"uav_ugv"}) == "uav_ugv"
    assert W.throughput_source(PARTIAL, {"uav_ugv"}) is None
    assert W.throughput_source("bihumanoid", {"bimanual", "uav_ugv"}) is None
    assert W.throughput_source("bimanual", {PARTIAL}) is None  # twins do not run backwards
    assert W.throughput_source("x", {"y"}, twins={"x": "y"}) == "y"


def test_throughput_twins_are_the_registered_base_arenas():
    """THROUGHPUT_TWIN is exactly the registry's class hierarchy: an arena is twinned with the
    registered arena whose class its class extends (it runs that arena's physics), and every
    such variant has its twin, so a new variant cannot be planned at the guess unnoticed."""
    from empirics import arenas

    for name in arenas.names():
        arenas.default_config(name)  # imports the arena's module, builds nothing

    def registered(cls):
        for sub in cls.__subclasses__():
            if "registry_name" in vars(sub):
                yield sub.registry_name, sub
            yield from registered(sub)

    classes = dict(registered(arenas.MultiAgentArena))
    assert set(classes) == set(arenas.names())
    derived = {}
    for name, cls in classes.items():
        bases = [b for b, base in classes.items() if b != name and issubclass(cls, base)]
        if bases:
            (derived[name],) = bases
    assert derived == dict(W.THROUGHPUT_TWIN)
    assert derived[PARTIAL] == "bimanual"


def test_half_seeds_prices_a_program_and_shrinks_what_fits():
    """With h > 0 a chunk of n seeds costs t0 + (n + h) steps / R: at R = 2e6 steps/s and
    15 M steps the 25 seeds of a condition fit one chunk, priced at 41 seeds of work; at
    R = 1e6, 420 s of room hold 28 seeds of work, so with h = 13 a chunk takes 15 seeds (the
    proportional model would take all 25), and the 10 left over are priced at 23."""
    jobs = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL and j.condition == "vq_k4"]
    tp = W.Throughput(2e6, overhead_s=60.0, max_seeds=25, half_seeds=16.0)
    (chunk,) = W.plan_chunks(jobs, tp, budget_s=600.0, safety=0.8)
    assert chunk.n_seeds == 25
    assert chunk.seconds_per_segment == pytest.approx(60.0 + 41 * 15e6 / 2e6)
    tight = W.Throughput(1e6, overhead_s=60.0, max_seeds=25, half_seeds=13.0)
    # 420 s at 1e6 steps/s is 28 seeds of work: 28 - 13 = 15 seeds per chunk, then 10
    parts = W.plan_chunks(jobs, tight, budget_s=600.0, safety=0.8)
    assert [c.n_seeds for c in parts] == [15, 10]
    assert parts[1].seconds_per_segment == pytest.approx(60.0 + 23 * 15e6 / 1e6)


def _chunk(seconds: float, segments: int = 1, spec: str = "main") -> W.Chunk:
    return W.Chunk(tuple(SPECS[spec].jobs()[:1]), segments, seconds)


def test_packing_shares_a_command_only_where_the_sum_fits():
    """A contact-rich chunk and an uncoupled one share a command (348 + 175 - 60 = 463 s
    <= 480 s); two contact-rich chunks do not (636 s); the planned time is the docstring's
    sum less the shared overhead once per extra chunk."""
    a, b, c, d = _chunk(348.0), _chunk(348.0), _chunk(175.0), _chunk(175.0)
    packed = W.pack_commands([a, b, c, d])
    assert packed == [(a, c), (b, d)]
    assert W.command_seconds(packed[0]) == pytest.approx(463.0)
    assert W.command_seconds(()) == 0.0
    # with no saving from sharing, 348 + 175 = 523 s > 480 s: nothing shares
    assert W.pack_commands([a, c], shared_s=0.0) == [(a,), (c,)]


def test_packing_keeps_order_segments_and_every_chunk():
    """Every chunk is in exactly one command; first chunks come first; a chunk of several
    resumable segments keeps a command of its own and takes no company."""
    long = _chunk(470.0, segments=3)
    small = [_chunk(100.0 + i) for i in range(5)]
    packed = W.pack_commands([long, *small])
    assert packed[0] == (long,)
    flat = [c for cmd in packed for c in cmd]
    assert sorted(map(id, flat)) == sorted(map(id, [long, *small]))
    assert all(W.command_seconds(cmd) <= 480.0 for cmd in packed[1:])
    assert packed[1][0] is small[0]
    with pytest.raises(ValueError, match="safety"):
        W.pack_commands(small, safety=0.0)
    with pytest.raises(ValueError, match="shared_s"):
        W.pack_commands(small, shared_s=-1.0)


# ------------------------------------------------------------------- several jobs, one program
def _knob_specs(*values, field="backdrive", arena=PARTIAL, **kw):
    """One spec per value of an arena field: the jobs a coupling sweep plans."""
    from empirics.experiments.specs import Spec

    return [
        Spec(
            name=f"knob{i}",
            paper="test",
            arenas=(arena,),
            conditions=("vq_k4",),
            arena_overrides={arena: (("partner_blind", True), (field, v))},
            **kw,
        )
        for i, v in enumerate(values)
    ]


#: the fitted curve on the partial arena: R = 2.99 M steps/s, h = 26.7 (issue 47)
PARTIAL_TP = W.Throughput(2.99e6, overhead_s=90.0, max_seeds=25, half_seeds=26.7)


def test_knob_values_are_packed_two_to_a_program_where_they_fit():
    """Four backdrive values x 25 seeds x 15 M on the partial arena: one value's program takes
    90 + 51.7 x 15e6 / 2.99e6 = 349 s, two values packed 90 + 76.7 x 5.02 = 475 s <= 480 s
    (less than the 638 s of both run in one command), three would take 600 s: so two programs
    of two jobs each, every job's 25 seeds in its own group, the JOBS line joining the specs."""
    from empirics.experiments.commands import queue_jobs

    jobs = [j for s in _knob_specs(0.0, 0.05, 0.2, 0.5) for j in s.jobs()]
    chunks = W.plan_chunks(jobs, PARTIAL_TP)
    assert [c.n_seeds for c in chunks] == [25] * 4
    packed = W.pack_chunks(chunks)
    assert [c.specs for c in packed] == [("knob0", "knob1"), ("knob2", "knob3")]
    assert [c.n_seeds for c in packed] == [50, 50] and packed[0].seeds == tuple(range(25))
    assert packed[0].seconds_per_segment == pytest.approx(90 + 76.7 * 15e6 / 2.99e6)
    assert sorted(j.key for c in packed for j in c.jobs) == sorted(j.key for j in jobs)
    assert "2 jobs in one program" in packed[0].describe()
    assert queue_jobs([packed[0]]) == f"{PARTIAL}:vq_k4:knob0+knob1"
    # where packing saves nothing (no idle share; a command pays more overhead once than a
    # program compiles) nothing is packed
    flat = W.Throughput(2.99e6, overhead_s=90.0, max_seeds=25)
    chunks = W.plan_chunks(jobs, flat)
    assert W.pack_chunks(chunks, shared_s=100.0) == chunks


def test_only_jobs_that_can_share_a_program_are_packed():
    """Values of a non-packable field (the episode horizon) stay in programs of their own, as
    do backdrive 1 (MJX's own step) beside 0, a warm start beside a cold start, and chunks
    of other seeds; warm starts from one source pack as cold starts do."""
    tp = W.Throughput(2.99e6, overhead_s=90.0, max_seeds=25, half_seeds=26.7)

    def packed_specs(specs, seeds=None):
        jobs = [j for s in specs for j in s.jobs(seeds)]
        return [c.specs for c in W.pack_chunks(W.plan_chunks(jobs, tp))]

    assert packed_specs(_knob_specs(120, 60, field="horizon")) == [("knob0",), ("knob1",)]
    assert packed_specs(_knob_specs(0.0, 1.0)) == [("knob0",), ("knob1",)]
    warm = _knob_specs(0.0, 0.2, trainer=(("warm_start", "main/engineered"),))
    assert packed_specs(warm) == [("knob0", "knob1")]
    (cold,) = _knob_specs(0.2)
    assert packed_specs([warm[0], cold]) == [("knob0",), ("knob0",)]
    a, b = _knob_specs(0.0, 0.2)
    jobs = a.jobs(tuple(range(10))) + b.jobs(tuple(range(10, 20)))
    assert [c.specs for c in W.pack_chunks(W.plan_chunks(jobs, tp))] == [("knob0",), ("knob1",)]


def test_the_warm_start_controls_are_planned_two_to_a_program():
    """On the partial arena's fitted curve the four warm-start specs (one source; they differ
    in the parts taken fresh and the codebook's start) pack in pairs, each pair a program of
    50 seeds that takes less than its two jobs one after the other."""
    jobs = [
        j
        for name in ("warmstart", "warmstart_letters", "warmstart_fresh_receiver",
                     "warmstart_fresh_sender")
        for j in SPECS[name].jobs()
        if j.arena == PARTIAL
    ]  # fmt: skip
    alone = W.plan_chunks(jobs, PARTIAL_TP)
    chunks = W.pack_chunks(alone)
    assert [c.specs for c in chunks] == [
        ("warmstart", "warmstart_letters"),
        ("warmstart_fresh_receiver", "warmstart_fresh_sender"),
    ]
    one = alone[0].seconds_per_segment
    assert all(c.n_seeds == 50 and one < c.seconds_per_segment < 2 * one for c in chunks)


def test_a_chunk_of_several_segments_holds_no_more_seeds_than_its_checkpoint_carries():
    """At 1e5 steps/s no seed of a 60 M-step job fits one command, so its seeds train in
    chunks of several segments; with a carry limit of 4 seeds the 10 seeds come as 4 + 4 + 2,
    without one as a single chunk; a chunk that fits one command is not limited."""
    jobs = [j for j in SPECS["long"].jobs() if (j.arena, j.condition) == (PARTIAL, "silence")]
    tp = W.Throughput(1e5, overhead_s=90.0)
    limited = W.plan_chunks(jobs, tp, carry_seeds={PARTIAL: 4})
    assert [c.n_seeds for c in limited] == [4, 4, 2] and all(c.segments > 1 for c in limited)
    assert [c.n_seeds for c in W.plan_chunks(jobs, tp)] == [10]
    fast = W.plan_chunks(jobs, W.Throughput(1e8, overhead_s=90.0), carry_seeds={PARTIAL: 1})
    assert [c.n_seeds for c in fast] == [10] and fast[0].segments == 1
    sizes = {"bimanual": {"vq_k4": {"gzip_bytes_per_seed": 2**20}}}
    assert W.carry_limits(sizes, 4.5 * 2**20) == {"bimanual": 4, PARTIAL: 4}


def test_a_rate_measured_at_ten_seeds_is_not_split_below_ten():
    """A proportional estimate measured at 10 seeds prices fewer seeds at the 10-seed total
    rate, which a smaller program does not reach: a 10-seed job that does not fit one command
    runs whole in resumable segments; the same rate without a measured count (a guess) splits
    the job into chunks that each fit."""
    jobs = [j for j in SPECS["long"].jobs() if j.arena == PARTIAL and j.condition == "vq_k4"]
    jobs = jobs[:10]
    measured = W.Throughput(6e5, overhead_s=60.0, measured_at=10)
    (chunk,) = W.plan_chunks(jobs, measured)
    assert chunk.n_seeds == 10 and chunk.segments == 3  # 10 x 60 M at 600 k/s in ~420 s each
    guessed = W.plan_chunks(jobs, W.Throughput(6e5, overhead_s=60.0))
    assert len(guessed) > 1 and all(c.segments == 1 for c in guessed)
    assert sum(c.n_seeds for c in guessed) == 10


def test_pending_reads_a_learners_own_records():
    """With ``record_spec`` a job is pending until a record under the mapped spec exists (ES
    files ``long`` as ``es_long``); the PPO records of the same key do not count for it."""
    from empirics.es.config import es_spec

    jobs = [j for j in SPECS["long"].jobs() if j.arena == PARTIAL][:2]
    ledger_rows = [
        {"spec": "es_long", "arena": j.arena, "condition": j.condition, "seed": j.seed,
         "steps": j.steps}
        for j in jobs[:1]
    ]  # fmt: skip

    class _Ledger:
        def keys(self):
            from empirics.experiments.ledger import record_key

            return {record_key(r) for r in ledger_rows}

    assert W.pending(jobs, _Ledger(), record_spec=es_spec) == jobs[1:]
    assert W.pending(jobs, _Ledger()) == jobs
