"""Smoke tests of `ratebound sweep` (list, status, plan, and the run path's clear error)."""

from __future__ import annotations

import dataclasses
import json
import math
import re

import pytest

from empirics.cli import main
from empirics.experiments.commands import parse_throughput
from empirics.experiments.ledger import Ledger, code_version
from empirics.experiments.specs import LEGACY_PARTIAL, PARTIAL, SPECS
from empirics.experiments.sweep import Throughput


def _record(job):
    return dict(
        spec=job.spec,
        arena=job.arena,
        condition=job.condition,
        seed=job.seed,
        steps=job.steps,
        success=0.5,
        config_hash=job.config_hash(),
        code_version="t",
        device="gpu:test x1",
        wall_s=1.0,
    )


def test_list_and_status(tmp_path, capsys):
    """`sweep list` names every spec; `status` counts recorded seeds against planned."""
    assert main(["sweep", "list"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in SPECS)
    led = Ledger(tmp_path / "l.jsonl")
    led.extend([_record(j) for j in SPECS["warmstart"].jobs()[:7]])
    assert main(["sweep", "status", "--ledger", str(led.path), "--spec", "warmstart"]) == 0
    assert "7/25" in capsys.readouterr().out


def test_plan_json_skips_recorded(tmp_path, capsys):
    """`sweep plan --json` lists chunks covering exactly the unrecorded seeds."""
    led = Ledger(tmp_path / "l.jsonl")
    led.extend([_record(j) for j in SPECS["warmstart"].jobs()[:7]])
    rc = main(
        [
            "sweep",
            "plan",
            "--ledger",
            str(led.path),
            "--spec",
            "warmstart",
            "--steps-per-s",
            "1e6",
            "--json",
        ]
    )
    assert rc == 0
    chunks = json.loads(capsys.readouterr().out)
    assert sorted(s for c in chunks for s in c["seeds"]) == list(range(7, 25))
    assert all(c["seconds_per_segment"] <= 480 for c in chunks)


def test_run_hands_each_pending_chunk_to_the_runner(tmp_path, monkeypatch):
    """`sweep run` passes every pending chunk to runner.run_chunk; a re-run passes none."""
    from empirics.experiments import runner

    calls = []

    def fake(jobs, ledger, **kw):
        calls.append([j.seed for j in jobs])
        ledger.extend([_record(j) for j in jobs])
        return runner.EXIT_DONE

    monkeypatch.setattr(runner, "run_chunk", fake)
    path = tmp_path / "l.jsonl"
    args = ["sweep", "run", "--ledger", str(path), "--spec", "warmstart", "--steps-per-s", "2e5"]
    assert main(args) == 0
    assert sorted(s for c in calls for s in c) == list(range(25)) and len(calls) > 1
    calls.clear()
    assert main(args) == 0 and calls == []


def test_run_passes_the_checkpoint_clock_and_refuses_a_bad_one(tmp_path, monkeypatch, capsys):
    """`sweep run --save-every-s 60` hands 60 to every chunk's runner; a negative value is a
    one-line error naming the flag, before any chunk runs."""
    from empirics.experiments import runner

    seen = []

    def fake(jobs, ledger, **kw):
        seen.append(kw["save_every_s"])
        ledger.extend([_record(j) for j in jobs])
        return runner.EXIT_DONE

    monkeypatch.setattr(runner, "run_chunk", fake)
    argv = ["sweep", "run", "--ledger", str(tmp_path / "l.jsonl"), "--spec", "warmstart"]
    argv += ["--steps-per-s", "2e5"]
    assert main([*argv, "--save-every-s", "-1"]) == 2 and seen == []
    assert "--save-every-s must be a finite number of seconds >= 0" in capsys.readouterr().err
    assert main([*argv, "--save-every-s", "60"]) == 0
    assert seen and set(seen) == {60.0}


def test_run_stops_when_a_chunk_pauses(tmp_path, monkeypatch, capsys):
    """A paused chunk ends the command with exit status 3 and runs nothing after it."""
    from empirics.experiments import runner

    calls = []

    def fake(jobs, ledger, **kw):
        calls.append(kw["max_wall_s"])
        return runner.EXIT_PAUSED

    monkeypatch.setattr(runner, "run_chunk", fake)
    args = [
        "sweep",
        "run",
        "--ledger",
        str(tmp_path / "l.jsonl"),
        "--spec",
        "main",
        "--max-wall-s",
        "100",
        "--set",
        "num_envs=64",
    ]
    assert main(args) == 3
    assert len(calls) == 1 and 0 < calls[0] <= 100
    assert "resume" in capsys.readouterr().out


def test_parse_throughput_per_arena():
    """A bare rate is the default for arenas not named; an unknown arena is refused."""
    tp = parse_throughput(["bimanual=5e4", "2e5"], 60.0, 25)
    assert tp["bimanual"] == Throughput(5e4, 60.0, 25)
    assert tp["uav_ugv"] == Throughput(2e5, 60.0, 25)
    rc = main(["sweep", "plan", "--steps-per-s", "mars=1e5"])
    assert rc == 2


def test_merge_appends_new_and_refuses_conflicts(tmp_path, capsys):
    """`sweep merge` adds only new keys, is idempotent, and exits 2 on a conflict."""
    jobs = SPECS["warmstart"].jobs()
    src = Ledger(tmp_path / "gpu.jsonl")
    src.extend([_record(j) for j in jobs[:3]])
    dst = tmp_path / "l.jsonl"
    dst.touch()  # merge appends to a ledger that exists
    assert main(["sweep", "merge", str(src.path), "--ledger", str(dst)]) == 0
    assert main(["sweep", "merge", str(src.path), "--ledger", str(dst)]) == 0
    assert "merged 0 new" in capsys.readouterr().out
    bad = Ledger(tmp_path / "bad.jsonl")
    bad.append({**_record(jobs[0]), "success": 0.9})
    assert main(["sweep", "merge", str(bad.path), "--ledger", str(dst)]) == 2
    assert "different values in ['success']" in capsys.readouterr().err
    assert len(Ledger(dst)) == 3


def test_merge_names_a_paused_checkpoint_whose_run_it_completes(tmp_path, capsys):
    """Once a merge makes the ledger hold every seed of a paused run whose file sits in
    ``resume/`` beside it, the merge says to remove that file, and not before."""
    import tarfile

    import numpy as np

    from empirics.ppo import checkpoint

    jobs = SPECS["warmstart"].jobs()[:2]
    meta = {
        "config": {"arena": jobs[0].arena, "total_steps": jobs[0].steps},
        "spec": jobs[0].spec, "label": jobs[0].condition, "seeds": [j.seed for j in jobs],
    }  # fmt: skip
    run = tmp_path / "ck" / "run"
    run.mkdir(parents=True)
    checkpoint.save(run / "state.npz", {"w": np.zeros(2, np.float32)}, meta)
    (tmp_path / "results" / "resume").mkdir(parents=True)
    paused = tmp_path / "results" / "resume" / "ck_run.tgz"
    with tarfile.open(paused, "w:gz") as tar:
        tar.add(run, arcname="run")
    dst = tmp_path / "results" / "ledger.jsonl"
    dst.touch()
    for n in (1, 2):
        src = Ledger(tmp_path / f"gpu{n}.jsonl")
        src.extend([_record(j) for j in jobs[:n]])
        assert main(["sweep", "merge", str(src.path), "--ledger", str(dst)]) == 0
        out = capsys.readouterr().out
        assert ("git rm it" in out) == (n == 2) and (str(paused) in out) == (n == 2)


def test_plan_uses_measured_throughput(tmp_path, capsys):
    """Without --steps-per-s the plan uses the ledger's recorded throughput per arena, over
    records trained on an accelerator (CPU pilots, however many, do not count); records that
    do not name their program's seed count give the median rate at every count."""
    from empirics.experiments.commands import measured_throughput

    led = Ledger(tmp_path / "l.jsonl")
    jobs = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL][:3]
    led.extend([{**_record(j), "throughput_steps_per_s": v} for j, v in zip(jobs, (1e4, 3e4, 2e4))])
    pilots = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL][3:8]
    for j, device in zip(pilots, ("cpu:cpu x1", "cpu:2-core sandbox", "cpu", "cpu:x", "cpu")):
        pilot = {**_record(j), "spec": "cpu_pilot", "device": device}
        led.append({**pilot, "throughput_steps_per_s": 50.0})
    assert measured_throughput(led) == {PARTIAL: Throughput(2e4, 90.0, 25)}
    rc = main(["sweep", "plan", "--ledger", str(led.path), "--spec", "warmstart", "--json"])
    assert rc == 0
    captured = capsys.readouterr()
    assert f"{PARTIAL} 20,000 (ledger)" in captured.err
    chunks = json.loads(captured.out)
    assert chunks[0]["segments"] > 1


def test_plan_prices_each_chunk_at_the_overhead_its_arena_records(tmp_path, capsys):
    """Where records carry ``overhead_s`` (what their run spent outside its update chunks),
    a chunk of that arena is priced at their median over programs plus the start-up before
    a session exists; an arena without it keeps the default, and ``--overhead-s`` overrides
    both."""
    from empirics.experiments.sweep import DEFAULT_OVERHEAD_S, PROCESS_START_S

    led = Ledger(tmp_path / "l.jsonl")
    jobs = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL][:3]
    for j, (wall, t0) in zip(jobs, ((300.0, 120.0), (301.0, 150.0), (302.0, 140.0))):
        rec = {**_record(j), "wall_s": wall, "overhead_s": t0, "n_seeds_program": 25}
        led.append({**rec, "throughput_steps_per_s": 2e6})
    other = next(j for j in SPECS["main"].jobs() if j.arena == "uav_ugv")
    led.append({**_record(other), "throughput_steps_per_s": 8e6, "n_seeds_program": 25})
    argv = ["sweep", "plan", "--ledger", str(led.path), "--spec", "main", "--json"]

    def seconds(extra=()):
        assert main([*argv, "--no-pack", *extra]) == 0
        captured = capsys.readouterr()
        plan = json.loads(captured.out)
        full = [c for c in plan if len(c["seeds"]) == 25]  # not the recorded seeds' condition
        return captured.err, {c["arena"]: c["seconds_per_segment"] for c in full}

    err, got = seconds()
    t0 = 140.0 + PROCESS_START_S
    assert f"{PARTIAL} 2,000,000 (ledger, {t0:.0f} s per chunk recorded)" in err
    assert got[PARTIAL] == pytest.approx(t0 + 25 * 15e6 / 2e6, abs=0.1)
    assert got["uav_ugv"] == pytest.approx(DEFAULT_OVERHEAD_S + 25 * 15e6 / 8e6, abs=0.1)
    _, forced = seconds(["--overhead-s", "30"])
    assert forced[PARTIAL] == pytest.approx(30 + 25 * 15e6 / 2e6, abs=0.1)


def test_a_chunk_is_priced_with_the_compilation_the_recorded_rate_leaves_out(tmp_path, capsys):
    """The recorded rate leaves out the first chunk, which compiles the program, so a record's
    ``wall_s`` exceeds its steps at that rate by the compilation: a chunk is priced at the
    recorded overhead plus that, and the queue's ``job_seconds`` of the arena is the plan's
    price of the same program (None for an arena with nothing recorded)."""
    from empirics.experiments.commands import job_seconds
    from empirics.experiments.sweep import PROCESS_START_S

    led = Ledger(tmp_path / "l.jsonl")
    jobs = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL][:2]
    for j, wall in zip(jobs, (290.0, 310.0)):
        rec = {**_record(j), "wall_s": wall, "overhead_s": 90.0, "n_seeds_program": 25}
        led.append({**rec, "steps_trained": 15_000_000, "throughput_steps_per_s": 1.5e6})
    assert main(["sweep", "plan", "--ledger", str(led.path), "--spec", "main", "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)
    (price,) = {
        c["seconds_per_segment"] for c in plan if c["arena"] == PARTIAL and len(c["seeds"]) == 25
    }
    compile_s = (40.0 + 60.0) / 2  # wall_s beyond 25 x 15 M steps at 1.5 M/s: 40 and 60
    t0 = 90.0 + compile_s + PROCESS_START_S
    assert price == pytest.approx(t0 + 25 * 15e6 / 1.5e6, abs=0.1)
    assert job_seconds(led, PARTIAL, 25, 15_000_000) == pytest.approx(price, abs=0.1)
    assert job_seconds(led, "toy", 25, 15_000_000) is None


def test_an_arena_without_a_twin_takes_the_most_gradual_curve(tmp_path, capsys):
    """bihumanoid, measured at 25 seeds only and with no physics twin, is planned on the
    curve of largest h among the fitted arenas (here bimanual's h = 16), through its own
    rate: R = 1.0e6 x (25 + 16) / 25 = 1,640,000, so a 10-seed chunk is priced at the lower
    rate r(10) rather than the 25-seed one."""
    led = Ledger(tmp_path / "l.jsonl")
    twin = [dataclasses.replace(j, arena=LEGACY_PARTIAL) for j in SPECS["warmstart"].jobs()]
    for job, n in zip(twin[:10], [8] * 5 + [24] * 5):
        led.append(
            {**_record(job), "throughput_steps_per_s": 2.4e6 * n / (n + 16), "n_seeds_program": n}
        )
    rigid = [j for j in SPECS["main"].jobs() if j.arena == "bihumanoid"][0]
    led.append({**_record(rigid), "throughput_steps_per_s": 1.0e6, "n_seeds_program": 25})
    assert main(["sweep", "plan", "--ledger", str(led.path), "--spec", "long", "--json"]) == 0
    captured = capsys.readouterr()
    assert f"bihumanoid 1,640,000 x n / (n + 16.0) (ledger, curve of {LEGACY_PARTIAL})" in (
        captured.err
    )
    chunk = next(c for c in json.loads(captured.out) if c["arena"] == "bihumanoid")
    total = (len(chunk["seeds"]) + 16) * 60e6 / 1.64e6
    assert chunk["seconds_per_segment"] == pytest.approx(90 + total / chunk["segments"], abs=0.1)


def test_plan_fits_the_rate_to_the_program_seed_count(tmp_path, capsys):
    """Rates recorded at several seed counts are fitted to r(n) = R n / (n + h): planted
    R = 2.4e6 and h = 16 are recovered, a short smoke run at its own count does not enter, and
    the plan prices a 5-seed remainder at (5 + h) seeds of work, not 5."""
    from empirics.experiments.commands import measured_throughput

    def rate(n):
        return 2.4e6 * n / (n + 16)

    jobs = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL]
    led = Ledger(tmp_path / "l.jsonl")
    # the first condition's 25 seeds and seeds 0-19 of the second: seeds 20-24 are left
    for job, n in zip(jobs[:45], [8] * 5 + [24] * 40):
        led.append({**_record(job), "throughput_steps_per_s": rate(n), "n_seeds_program": n})
    smoke = {**_record(jobs[45]), "spec": "gpu_smoke", "steps": 3_000_000}
    led.append({**smoke, "throughput_steps_per_s": 1e3, "n_seeds_program": 2})
    (tp,) = measured_throughput(led).values()
    assert tp.steps_per_s == pytest.approx(2.4e6) and tp.half_seeds == pytest.approx(16.0)
    rc = main(["sweep", "plan", "--ledger", str(led.path), "--spec", "main", "--json"])
    assert rc == 0
    captured = capsys.readouterr()
    assert f"{PARTIAL} 2,400,000 x n / (n + 16.0) (ledger)" in captured.err
    chunks = json.loads(captured.out)
    (rest,) = [c for c in chunks if c["arena"] == PARTIAL and len(c["seeds"]) == 5]
    assert rest["seeds"] == [20, 21, 22, 23, 24]
    assert rest["seconds_per_segment"] == pytest.approx(90.0 + (5 + 16) * 15e6 / 2.4e6, abs=0.1)


def test_plan_falls_back_on_training_benchmarks(tmp_path, capsys):
    """An arena with no ledger throughput is planned from the training benchmark records
    beside the ledger (median per arena); other files there are ignored; the ledger wins."""
    from empirics.experiments.commands import benchmarked_throughput

    bench = tmp_path / "benchmarks"
    bench.mkdir()
    for i, (arena, rate) in enumerate(
        [("bihumanoid", 1e6), ("bihumanoid", 3e6), ("bihumanoid", 2e6), (PARTIAL, 9e9)]
    ):
        rec = {"bench": "train_vs_physics", "arena": arena, "train_steps_per_s": rate}
        (bench / f"train_{i}.json").write_text(json.dumps(rec))
    (bench / "other.json").write_text(json.dumps({"arena": "bihumanoid", "rows": []}))
    (bench / "broken.json").write_text("{")
    assert benchmarked_throughput(bench) == {"bihumanoid": 2e6, PARTIAL: 9e9}
    led = Ledger(tmp_path / "l.jsonl")
    job = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL][0]
    led.append({**_record(job), "throughput_steps_per_s": 2e4})
    rc = main(["sweep", "plan", "--ledger", str(led.path), "--spec", "main", "--json"])
    assert rc == 0
    captured = capsys.readouterr()
    assert f"{PARTIAL} 20,000 (ledger)" in captured.err
    assert "bihumanoid 2,000,000 (benchmark)" in captured.err
    chunks = json.loads(captured.out)
    humanoid = [c for c in chunks if c["arena"] == "bihumanoid"]
    # 25 seeds x 15M steps at 2M steps/s fit one command per condition
    assert humanoid and all(len(c["seeds"]) == 25 and c["segments"] == 1 for c in humanoid)


def test_plan_borrows_the_twin_arenas_throughput(tmp_path, capsys, monkeypatch):
    """An arena without records of its own is planned at its twin's fitted rate: with only
    bimanual and uav_ugv measured (1.45 M and 4.4 M steps/s), each 25-seed condition of
    bimanual_pc and uav_ugv_balanced fits one command (90 + 25 x 15 M / 1.45 M = 349 s), not
    the 13 two-seed chunks of the 100,000 steps/s guess; the arena's own records win."""
    from empirics.experiments import commands

    monkeypatch.setattr(commands, "default_ledger_path", lambda: tmp_path / "l.jsonl")
    led = Ledger(tmp_path / "l.jsonl")  # no benchmarks beside it, none read from the project
    old = [j for j in SPECS["main"].jobs() if j.arena == "uav_ugv"][:2]
    old += [dataclasses.replace(j, arena=LEGACY_PARTIAL) for j in SPECS["warmstart"].jobs()[:2]]
    for job in old:
        rate = 4.4e6 if job.arena == "uav_ugv" else 1.45e6
        led.append({**_record(job), "throughput_steps_per_s": rate, "n_seeds_program": 25})
    argv = ["sweep", "plan", "--ledger", str(led.path), "--spec", "main", "--spec", "balanced"]
    assert main([*argv, "--json"]) == 0
    captured = capsys.readouterr()
    assert f"{PARTIAL} as {LEGACY_PARTIAL} (no records of its own)" in captured.err
    assert "uav_ugv_balanced as uav_ugv (no records of its own)" in captured.err
    chunks = json.loads(captured.out)
    for arena in (PARTIAL, "uav_ugv_balanced"):
        mine = [c for c in chunks if c["arena"] == arena]
        assert len(mine) == (4 if arena == PARTIAL else 3)  # main's and balanced's conditions
        assert all(c["seeds"] == list(range(25)) and c["segments"] == 1 for c in mine)
    (partial, *_) = [c for c in chunks if c["arena"] == PARTIAL]
    assert partial["seconds_per_segment"] == pytest.approx(90.0 + 25 * 15e6 / 1.45e6, abs=0.1)
    # one record of its own, at a tenth of the twin's rate, plans the arena instead
    own = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL and j.condition == "oracle"]
    led.append({**_record(own[0]), "throughput_steps_per_s": 1.45e5, "n_seeds_program": 25})
    assert main([*argv, "--json"]) == 0
    captured = capsys.readouterr()
    assert f"{PARTIAL} 145,000 (ledger)" in captured.err and f"{PARTIAL} as" not in captured.err
    mine = [c for c in json.loads(captured.out) if c["arena"] == PARTIAL]
    # measured at 25 seeds only, the rate says nothing of a smaller program: no split below
    # 25 seeds, but resumable segments, 25 x 15 M steps at 145 k/s in (480 - 90) s each
    assert len(mine) == 4  # one chunk per condition: oracle's 24 pending seeds, the others' 25
    full = [c for c in mine if len(c["seeds"]) == 25]
    assert len(full) == 3 and all(c["segments"] > 1 for c in mine)
    assert {c["segments"] for c in full} == {math.ceil(25 * 15e6 / 1.45e5 / 390)}


def test_an_arena_measured_at_one_seed_count_takes_its_twins_curve(tmp_path, capsys):
    """bimanual measured at 8 and 24 seeds fits h = 16; bimanual_pc, measured at 25 seeds only,
    is planned on that curve through its own rate: R = 1.2e6 x (25 + 16) / 25 = 1,968,000, so
    its 25-seed rate stays the measured 1.2 M while more seeds in one program run faster."""
    led = Ledger(tmp_path / "l.jsonl")
    twin = [dataclasses.replace(j, arena=LEGACY_PARTIAL) for j in SPECS["warmstart"].jobs()]
    for job, n in zip(twin[:10], [8] * 5 + [24] * 5):
        rate = 2.4e6 * n / (n + 16)
        led.append({**_record(job), "throughput_steps_per_s": rate, "n_seeds_program": n})
    own = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL][0]
    led.append({**_record(own), "throughput_steps_per_s": 1.2e6, "n_seeds_program": 25})
    assert main(["sweep", "plan", "--ledger", str(led.path), "--spec", "main", "--json"]) == 0
    err = capsys.readouterr().err
    assert f"{PARTIAL} 1,968,000 x n / (n + 16.0) (ledger, curve of {LEGACY_PARTIAL})" in err


def test_a_longer_budget_at_one_seed_count_does_not_replace_the_fitted_curve(tmp_path):
    """Records at the paper's budget at 8 and 24 seeds fit R = 2.4e6 and h = 16; records of a
    4 x longer run at 10 seeds, on the same curve, are pooled with them rather than standing
    alone (which would leave one seed count and a proportional estimate): R and h stay."""
    from empirics.experiments.commands import measured_throughput

    def rate(n):
        return 2.4e6 * n / (n + 16)

    jobs = [j for j in SPECS["main"].jobs() if j.arena == PARTIAL]
    longer = [j for j in SPECS["long"].jobs() if j.arena == PARTIAL][:10]
    assert {j.steps for j in longer} == {60_000_000}
    led = Ledger(tmp_path / "l.jsonl")
    for job, n in zip(jobs[:10], [8] * 5 + [24] * 5):
        led.append({**_record(job), "throughput_steps_per_s": rate(n), "n_seeds_program": n})
    for job in longer:
        led.append({**_record(job), "throughput_steps_per_s": rate(10), "n_seeds_program": 10})
    (tp,) = measured_throughput(led).values()
    assert tp.steps_per_s == pytest.approx(2.4e6) and tp.half_seeds == pytest.approx(16.0)


def test_an_arena_measured_at_ten_seeds_keeps_its_rate_there_on_a_borrowed_curve(tmp_path, capsys):
    """bimanual_pc measured at 10 seeds only (not the plan's 25) is put on its twin's curve
    through the rate at 10: R = 8e5 x (10 + 16) / 10 = 2,080,000, so r(10) stays 800,000."""
    led = Ledger(tmp_path / "l.jsonl")
    twin = [dataclasses.replace(j, arena=LEGACY_PARTIAL) for j in SPECS["warmstart"].jobs()]
    for job, n in zip(twin[:10], [8] * 5 + [24] * 5):
        rate = 2.4e6 * n / (n + 16)
        led.append({**_record(job), "throughput_steps_per_s": rate, "n_seeds_program": n})
    own = [j for j in SPECS["long"].jobs() if j.arena == PARTIAL][0]
    led.append({**_record(own), "throughput_steps_per_s": 8e5, "n_seeds_program": 10})
    assert main(["sweep", "plan", "--ledger", str(led.path), "--spec", "main", "--json"]) == 0
    err = capsys.readouterr().err
    assert f"{PARTIAL} 2,080,000 x n / (n + 16.0) (ledger, curve of {LEGACY_PARTIAL})" in err


def test_plan_commands_prints_queue_jobs(tmp_path, capsys):
    """`sweep plan --commands` packs an uncoupled chunk beside a contact-rich one and prints
    the JOBS line gpu_queue.sh takes; the jobs cover exactly the pending conditions."""
    led = Ledger(tmp_path / "l.jsonl")
    led.path.touch()  # an empty ledger: a reading command refuses a missing one
    argv = [
        "sweep",
        "plan",
        "--ledger",
        str(led.path),
        "--spec",
        "main",
        "--commands",
        "--steps-per-s",
        "uav_ugv=4.4e6",
        "--steps-per-s",
        "1.45e6",
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out
    job_lines = [line for line in out.splitlines() if "JOBS=" in line]
    # each line pins the checkout's version, since the machine's git view can lag
    assert all(f"RATEBOUND_CODE_VERSION={code_version()} " in line for line in job_lines)
    jobs = [line.split('"')[1] for line in job_lines]
    words = [w for line in jobs for w in line.split()]
    want = {f"{a}:{c}:main" for a in SPECS["main"].arenas for c in SPECS["main"].conditions}
    assert sorted(words) == sorted(want)
    assert any(
        "uav_ugv:" in line and (f"{PARTIAL}:" in line or "bihumanoid:" in line) for line in jobs
    )
    assert f"{len(want)} chunks in {len(jobs)} accelerator commands" in out


def test_plan_commands_name_the_seeds_left_over(tmp_path, capsys):
    """With seeds 0-6 recorded, the JOBS line of the rest says SEED_OFFSET=7 SEEDS=18, so the
    queue trains (and names the run folder of) exactly the seeds still missing, and NEED is
    the planned time (90 + 18 x 15 M / 2 M = 225 s, rounded up to 230), not the queue's
    assumed time for 25 seeds."""
    led = Ledger(tmp_path / "l.jsonl")
    led.extend([_record(j) for j in SPECS["warmstart"].jobs()[:7]])
    argv = ["sweep", "plan", "--ledger", str(led.path), "--spec", "warmstart", "--commands"]
    assert main([*argv, "--steps-per-s", "2e6"]) == 0
    job_lines = [line for line in capsys.readouterr().out.splitlines() if "JOBS=" in line]
    assert len(job_lines) == 1 and " SEED_OFFSET=7 SEEDS=18 NEED=230 JOBS=" in job_lines[0]


def test_queue_jobs_refuses_what_the_queue_cannot_run():
    """One queue call has one step budget: a command mixing two has no JOBS line; a chunk of
    several segments (run once per segment) and seeds past 24 (SEED_OFFSET) have one."""
    import dataclasses

    from empirics.experiments.commands import queue_jobs
    from empirics.experiments.sweep import Chunk

    job = SPECS["main"].jobs()[0]
    line = f"{job.arena}:{job.condition}:main"
    assert queue_jobs([Chunk((job,), 1, 100.0)]) == line
    assert queue_jobs([Chunk((job,), 2, 100.0)]) == line
    late = dataclasses.replace(job, seed=30)
    assert queue_jobs([Chunk((late,), 1, 100.0)]) == line
    longer = dataclasses.replace(job, steps=4 * job.steps)
    assert queue_jobs([Chunk((job,), 1, 100.0), Chunk((longer,), 1, 100.0)]) is None


def test_plan_commands_of_a_longer_budget_say_steps_need_and_segments(tmp_path, capsys):
    """The `long` spec's chunks (60 M steps, 10 seeds) print SEEDS, STEPS and NEED (the
    planned seconds of one segment) on their JOBS line, and a chunk of several segments says
    to run that line once per segment, carrying the paused checkpoint with CK_IN."""
    led = Ledger(tmp_path / "l.jsonl")
    led.path.touch()
    argv = ["sweep", "plan", "--ledger", str(led.path), "--spec", "long", "--commands"]
    # a carry that holds 10 seeds of every arena, whatever room this checkout leaves
    assert main([*argv, "--steps-per-s", "1e5", "--carry-mib", "16"]) == 0
    out = capsys.readouterr().out
    lines = [x for x in out.splitlines() if "JOBS=" in x]
    assert len(lines) == 4 and all("SEEDS=10 STEPS=60000000 NEED=" in x for x in lines)
    # one seed alone (600 s at 1e5 steps/s) outlasts a command's 0.8 x 600 - 90 = 390 s, so
    # all 10 seeds train as one chunk: 6000 s in ceil(6000 / 390) = 16 segments of 90 + 375 s
    assert all("NEED=470 " in x for x in lines)
    assert out.count("run this line 16 times") == 4 and "CK_IN=../results/resume" in out


def test_adopt_appends_a_run_folder_once(tmp_path, capsys, finished_run):
    """`sweep adopt` appends a finished folder's records, names the diverged seeds, adds
    nothing the second time, and reports a bad folder as an error (exit 2)."""
    run = finished_run(tmp_path)
    ledger = tmp_path / "l.jsonl"
    ledger.touch()  # adopt appends to a ledger that exists
    assert main(["sweep", "adopt", str(run), "--ledger", str(ledger)]) == 0
    assert "adopted 2 new of 2 records" in capsys.readouterr().out
    assert main(["sweep", "adopt", str(run), "--ledger", str(ledger)]) == 0
    out = capsys.readouterr().out
    assert "adopted 0 new of 2" in out and "diverged seeds: [1]" in out
    assert len(Ledger(ledger)) == 2
    assert main(["sweep", "adopt", str(tmp_path / "nowhere"), "--ledger", str(ledger)]) == 2
    assert "no records.json" in capsys.readouterr().err


@pytest.mark.parametrize(
    "setting, message",
    [
        ("lr=-1", "--set: lr must be a finite number > 0, got -1"),
        ("gamma=2", "--set: gamma must be a finite number in [0, 1], got 2"),
        ("no_such_field=1", "no_such_field"),
    ],
)
def test_run_checks_every_chunk_s_configuration_before_training(
    tmp_path, monkeypatch, capsys, setting, message
):
    """`sweep run --set` with a value no run can take, or a field TrainConfig lacks, is a
    one-line error (exit 2) before the first chunk reaches the runner."""
    from empirics.experiments import runner

    calls = []
    monkeypatch.setattr(runner, "run_chunk", lambda jobs, ledger, **kw: calls.append(jobs))
    argv = ["sweep", "run", "--ledger", str(tmp_path / "l.jsonl"), "--spec", "warmstart"]
    assert main([*argv, "--steps-per-s", "2e5", "--set", setting]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ratebound sweep: error: ") and message in err and calls == []


def _coupling_run(tmp_path, monkeypatch, *extra):
    """`sweep run --spec coupling` at 4 M steps/s with a stand-in run_chunk; the specs of
    every chunk it was handed, and the output."""
    from empirics.experiments import runner

    calls = []

    def fake(jobs, ledger, **kw):
        calls.append(tuple(dict.fromkeys(j.spec for j in jobs)))
        ledger.extend([_record(j) for j in jobs])
        return runner.EXIT_DONE

    monkeypatch.setattr(runner, "run_chunk", fake)
    argv = ["sweep", "run", "--ledger", str(tmp_path / "l.jsonl"), "--spec", "coupling"]
    assert main([*argv, "--steps-per-s", "4e6", *extra]) == 0
    return calls


def test_run_trains_packed_chunks_as_one_program_unless_no_pack(tmp_path, monkeypatch, capsys):
    """At 4 M steps/s the coupling sweep's knob values below 1 pack three to a program per
    condition (90 + 75 x 15 M / 4 M = 371 s, against 431 s in turn) and `sweep run` hands each
    packed chunk to the runner whole; backdrive 1 (another program) runs alone. With
    --no-pack every spec's condition is a chunk of its own. Both cover the same 300 jobs."""
    below = ("coupling_b0", "coupling_b0p003", "coupling_b0p3")
    calls = _coupling_run(tmp_path / "packed", monkeypatch)
    assert calls == [below] * 3 + [("coupling_b1",)] * 3
    assert "(3 jobs in one program)" in capsys.readouterr().out
    calls = _coupling_run(tmp_path / "alone", monkeypatch, "--no-pack")
    assert sorted(calls) == sorted([(s,) for s in (*below, "coupling_b1")] * 3)
    assert "jobs in one program" not in capsys.readouterr().out
    packed, alone = (Ledger(tmp_path / d / "l.jsonl") for d in ("packed", "alone"))
    assert packed.keys() == alone.keys() and len(packed) == 300


def test_plan_lists_the_packed_chunks_run_trains(tmp_path, capsys):
    """`sweep plan --json` lists a packed chunk with every spec of its program and each one's
    arena overrides; --no-pack lists the groups alone."""
    led = tmp_path / "l.jsonl"
    led.touch()
    argv = ["sweep", "plan", "--ledger", str(led), "--spec", "coupling", "--steps-per-s", "4e6"]
    assert main([*argv, "--json"]) == 0
    chunks = json.loads(capsys.readouterr().out)
    assert [c["specs"] for c in chunks][:1] == [["coupling_b0", "coupling_b0p003", "coupling_b0p3"]]
    by_spec = chunks[0]["arena_overrides_by_spec"]
    assert [by_spec[s]["backdrive"] for s in chunks[0]["specs"]] == [0.0, 0.003, 0.3]
    assert chunks[-1]["specs"] == ["coupling_b1"] and "arena_overrides_by_spec" not in chunks[-1]
    assert main([*argv, "--json", "--no-pack"]) == 0
    alone = json.loads(capsys.readouterr().out)
    assert len(alone) == 12 and all(len(c["specs"]) == 1 for c in alone)


def test_run_refuses_a_chunk_that_cannot_be_one_program(tmp_path, monkeypatch, capsys):
    """A packed chunk whose jobs cannot share a program (here backdrive 1 beside 0, as a
    planner out of step with the arenas' declarations would pack them) is a one-line error,
    exit 2, before any chunk reaches the runner."""
    from empirics.experiments import commands, runner
    from empirics.experiments.sweep import Chunk

    def pack_everything(chunks, **kw):
        jobs = tuple(j for c in chunks for j in c.jobs if c.head.condition == "vq_k4")
        return [Chunk(jobs, 1, 100.0)]

    calls = []
    monkeypatch.setattr(commands, "pack_chunks", pack_everything)
    monkeypatch.setattr(runner, "run_chunk", lambda jobs, ledger, **kw: calls.append(jobs))
    argv = ["sweep", "run", "--ledger", str(tmp_path / "l.jsonl"), "--spec", "coupling"]
    assert main([*argv, "--steps-per-s", "4e6"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ratebound sweep: error: chunk coupling_b0/vq_k4")
    assert "cannot be one program" in err[0] and "differ in backdrive" in err[0] and calls == []


def test_plan_commands_name_the_replica_a_warm_start_waits_for(tmp_path, capsys):
    """With main's engineered seeds recorded but their finals nowhere here, the plan says that
    the warm start cannot start and prints the replica job that trains its source again;
    once a folder of that name holds the finals, the note is gone."""
    led = Ledger(tmp_path / "l.jsonl")
    source = [j for j in SPECS["main"].jobs() if (j.arena, j.condition) == (PARTIAL, "engineered")]
    folder = tmp_path / "ck" / f"main_{PARTIAL}_engineered_seeds0-24_15000000_h"
    led.extend([{**_record(j), "checkpoint": str(folder / f"final_seed{j.seed}.npz")}
                for j in source])  # fmt: skip
    args = ["sweep", "plan", "--ledger", str(led.path), "--spec", "warmstart", "--commands"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert f'JOBS="{PARTIAL}:engineered:main:replica"' in out
    assert f"note: warmstart/{PARTIAL} cannot start yet" in out
    folder.mkdir(parents=True)
    for j in source:
        (folder / f"final_seed{j.seed}.npz").write_bytes(b"")
    assert main(args) == 0
    assert "cannot start yet" not in capsys.readouterr().out


def test_es_plan_sizes_its_chunks_from_the_es_checkpoint_sizes(tmp_path, capsys):
    """`sweep plan --learner es` reads checkpoint_sizes_es.json where it is committed (a
    2 MiB ES seed, 2.2 MiB reserved: 5 seeds in 12 MiB, against PPO's 2.5 MiB: 4) and says
    so; without it, it borrows PPO's file and says that it did."""
    led = Ledger(tmp_path / "l.jsonl")
    led.path.touch()
    (tmp_path / "benchmarks").mkdir()
    for name, mib in (("checkpoint_sizes.json", 2.5), ("checkpoint_sizes_es.json", 2)):
        sizes = {"arenas": {LEGACY_PARTIAL: {"vq_k4": {"gzip_bytes_per_seed": mib * 2**20}}}}
        (tmp_path / "benchmarks" / name).write_text(json.dumps(sizes))
    argv = ["sweep", "plan", "--ledger", str(led.path), "--spec", "long", "--learner", "es"]
    argv += ["--json", "--steps-per-s", "1e5", "--carry-mib", "12"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert f"{PARTIAL} 5 seeds" in err and "(checkpoint_sizes_es.json)" in err
    (tmp_path / "benchmarks" / "checkpoint_sizes_es.json").unlink()
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert f"{PARTIAL} 4 seeds" in err and "PPO's sizes: no ES sizes measured" in err


def test_plan_sizes_long_chunks_from_the_committed_checkpoint_sizes(tmp_path, capsys):
    """With checkpoint_sizes.json beside the ledger putting a seed of the partial arena at
    2.5 MiB packed (2.75 MiB reserved, the growth of a trained state), a 12 MiB carry holds 4
    seeds: the long spec's 10 seeds there come in chunks of at most 4, and stderr names the
    limit and its file."""
    led = Ledger(tmp_path / "l.jsonl")
    led.path.touch()
    (tmp_path / "benchmarks").mkdir()
    sizes = {"arenas": {LEGACY_PARTIAL: {"vq_k4": {"gzip_bytes_per_seed": 2.5 * 2**20}}}}
    (tmp_path / "benchmarks" / "checkpoint_sizes.json").write_text(json.dumps(sizes))
    argv = ["sweep", "plan", "--ledger", str(led.path), "--spec", "long", "--json"]
    assert main([*argv, "--steps-per-s", "1e5", "--carry-mib", "12"]) == 0
    captured = capsys.readouterr()
    assert f"{PARTIAL} 4 seeds" in captured.err and "checkpoint_sizes.json" in captured.err
    partial = [c for c in json.loads(captured.out) if c["arena"] == PARTIAL]
    assert max(len(c["seeds"]) for c in partial) == 4
    # 2 MiB of room holds no seed: the plan still cuts chunks of one, and says so
    assert main([*argv, "--steps-per-s", "1e5", "--carry-mib", "2"]) == 0
    captured = capsys.readouterr()
    assert "holds not one seed's checkpoint of " + LEGACY_PARTIAL in captured.err
    partial = [c for c in json.loads(captured.out) if c["arena"] == PARTIAL]
    assert max(len(c["seeds"]) for c in partial) == 1


def test_the_default_carry_is_the_room_the_travelling_tree_leaves(tmp_path):
    """Without --carry-mib the plan's carry is what the checkout's tree leaves of the 64 MiB,
    capped at a returned file's 16 MiB; where no git checkout is found it is the assumed
    12 MiB, and says so."""
    import subprocess

    from empirics.experiments.commands import CARRY_MIB, RETURN_FILE_MIB, carry_mib

    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    (tmp_path / "a.bin").write_bytes(bytes(40 * 2**20))
    assert carry_mib(tmp_path)[0] == RETURN_FILE_MIB  # 24 MiB of room, one file's worth
    (tmp_path / "b.bin").write_bytes(bytes(13 * 2**20))
    mib, line = carry_mib(tmp_path)
    # 11 MiB less three 512-byte headers: the two files' and the snapshot folder's, priced
    # before it is made (it would hold no tracked code here; no .whl)
    assert mib == 11.0 - 3 * 512 / 2**20 and "11.0 MiB left" in line
    mib, line = carry_mib(tmp_path / "nowhere")
    assert mib == CARRY_MIB and "assumed" in line


def test_a_commands_overhead_is_priced_from_the_latest_programs():
    """The time outside the chunks follows the code's session mechanics, so the price reads
    the arena's latest programs in ledger order: three cheap programs recorded after twenty
    expensive ones set it (their median plus the process start), whatever came before, and
    a program's 25 records count once."""
    from empirics.experiments.commands import RECENT_PROGRAMS, measured_overhead
    from empirics.experiments.sweep import PROCESS_START_S

    def program(overhead, wall):
        return [{"overhead_s": overhead, "wall_s": wall, "seed": s} for s in range(25)]

    old = [r for i in range(20) for r in program(130.0 + i, 400.0 + i)]
    new = [r for o in (18.0, 25.0, 15.0) for r in program(o, 300.0 + o)]
    assert RECENT_PROGRAMS == 3
    assert measured_overhead(old + new) == 18.0 + PROCESS_START_S
    assert measured_overhead(new + old) == 148.0 + PROCESS_START_S


def _es_record(job, rate=6e5):
    from empirics.es.config import es_spec

    return {**_record(job), "spec": es_spec(job.spec), "learner": "es",
            "es_throughput_steps_per_s": rate, "n_seeds_program": 10}  # fmt: skip


def test_plan_for_es_reads_es_records_rates_and_sets_the_learner(tmp_path, capsys):
    """`sweep plan --learner es` counts a job done only where an ES record (es_<spec>) holds
    it, prices the rest at the ES records' rate, keeps a 10-seed job whole in segments, and
    each queue line names its jobs' spec as es_<spec> (the queue's ES jobs); the PPO plan of
    the same ledger still lists the job ES has done, under its own spec."""
    led = Ledger(tmp_path / "l.jsonl")
    long_jobs = [j for j in SPECS["long"].jobs() if j.arena == PARTIAL]
    led.extend([_es_record(j) for j in long_jobs if j.condition == "vq_k4"])
    argv = ["sweep", "plan", "--ledger", str(led.path), "--spec", "long", "--commands"]
    assert main([*argv, "--learner", "es"]) == 0
    captured = capsys.readouterr()
    assert f"ES throughput (steps/s of an n-seed program): {PARTIAL} 600,000 (ledger" in (
        captured.err
    )
    assert f"long/{PARTIAL}/vq_k4" not in captured.out
    assert f"long/{PARTIAL}/silence seeds 0-9 x 60,000,000 steps" in captured.out
    lines = [line for line in captured.out.splitlines() if "JOBS=" in line]
    assert lines and all(re.search(r'JOBS="\w+:\w+:es_long"$', line) for line in lines)
    assert any(f'JOBS="{PARTIAL}:silence:es_long"' in line for line in lines)
    assert not [line for line in lines if "TRAIN_ARGS" in line]
    assert main(argv) == 0
    ppo = capsys.readouterr().out
    assert f"long/{PARTIAL}/vq_k4" in ppo and "TRAIN_ARGS" not in ppo
    status = ["sweep", "status", "--ledger", str(led.path), "--spec", "long"]
    assert main([*status, "--learner", "es"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    assert ["es_long", PARTIAL, "vq_k4", "10/10", "done"] in rows
    assert ["es_long", PARTIAL, "silence", "0/10", "-"] in rows
    assert main(status) == 0
    assert ["long", PARTIAL, "vq_k4", "0/10", "-"] in [
        line.split() for line in capsys.readouterr().out.splitlines()[1:]
    ]


def test_plan_for_es_refuses_what_es_cannot_train(tmp_path, capsys):
    """A spec whose jobs need a critic or a warm start is refused in one line that names it,
    before anything is planned."""
    led = Ledger(tmp_path / "l.jsonl")
    led.path.touch()
    for spec, why in (("mappo", "a critic (mappo)"), ("warmstart", "a warm start")):
        argv = ["sweep", "plan", "--ledger", str(led.path), "--spec", spec, "--learner", "es"]
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0] == (
            f"ratebound sweep: error: --learner es cannot train these specs' jobs: {spec} "
            f"({why}); plan them without --learner es"
        )


def test_arena_restricts_plan_and_status_and_an_unknown_one_is_refused_first(tmp_path, capsys):
    """`--arena` keeps only that arena's jobs in a plan and its rows in the status; an
    unknown arena is refused in one stderr line naming it, exit 2, before a ledger that
    `sweep run` would create exists."""
    led = Ledger(tmp_path / "l.jsonl")
    led.path.touch()
    argv = ["sweep", "plan", "--ledger", str(led.path), "--spec", "long", "--json"]
    assert main([*argv, "--steps-per-s", "1e5", "--arena", "bihumanoid"]) == 0
    chunks = json.loads(capsys.readouterr().out)
    assert chunks and {c["arena"] for c in chunks} == {"bihumanoid"}
    status = ["sweep", "status", "--ledger", str(led.path), "--spec", "long"]
    assert main([*status, "--arena", PARTIAL]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    assert rows and {r[1] for r in rows} == {PARTIAL}
    fresh = tmp_path / "new.jsonl"
    assert main(["sweep", "run", "--ledger", str(fresh), "--arena", "nowhere"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown arena 'nowhere'" in err[0] and not fresh.exists()


def test_travel_check_passes_a_tree_that_fits_and_fails_one_over_the_limit(tmp_path, capsys):
    """`sweep travel` prints the tree's line and exits 0 where it fits; over 64 MiB it exits
    1 with one stderr line saying by how much."""
    import subprocess

    from empirics.experiments.commands import _travel_check

    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    (tmp_path / "a.bin").write_bytes(bytes(40 * 2**20))
    assert _travel_check(tmp_path) == 0
    assert "of 64 MiB" in capsys.readouterr().out
    (tmp_path / "b.bin").write_bytes(bytes(25 * 2**20))
    assert _travel_check(tmp_path) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "1.0 MiB over 64 MiB" in err[0]
