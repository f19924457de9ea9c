"""Bad input never costs a run or a report (issue 44): one test per item of the issue.

Each test runs the real command (``empirics.cli.main``, as the ``ratebound`` script does) in a
temporary folder and checks its exit status, which stream carries what, the message, and (the
autouse fixture) that no file under the repository's ``results/`` changed. Where the claim is
that a run is refused before any work, ``TrainSession.train`` and ``finish`` are replaced by
stand-ins that record the call, so nothing is compiled and a refusal that came too late shows
as a call.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from empirics.cli import main
from empirics.experiments.ledger import Ledger, default_ledger_path, exclusive_lock

RESULTS = default_ledger_path().parent
REPO = RESULTS.parent

#: a toy run of two seeds and four updates, recorded in ./l.jsonl under the free-form spec probe
TRAIN = [
    "train", "--arena", "toy", "--condition", "vq_k4", "--seeds", "2", "--steps", "128",
    "--num-envs", "8", "--rollout-len", "4", "--epochs", "1", "--minibatches", "2",
    "--hidden", "16", "--eval-episodes", "8", "--spec", "probe", "--checkpoint-dir", "ck",
    "--ledger", "l.jsonl",
]  # fmt: skip


def _snapshot(root: Path) -> dict[str, tuple[int, int]]:
    out = {}
    for folder, _, files in os.walk(root):
        for name in files:
            st = os.stat(os.path.join(folder, name))
            out[os.path.relpath(os.path.join(folder, name), root)] = (st.st_size, st.st_mtime_ns)
    return out


@pytest.fixture(autouse=True)
def in_a_temporary_folder_results_untouched(tmp_path, monkeypatch):
    """Every test runs in its own empty folder and leaves the repository's results/ as it
    found it (every file's size and modification time)."""
    before = _snapshot(RESULTS)
    monkeypatch.chdir(tmp_path)
    yield
    assert _snapshot(RESULTS) == before, "a file under results/ changed"


def _run(argv, capsys) -> tuple[int, str, str]:
    try:
        rc = main(argv)
    except SystemExit as stop:  # argparse's own usage errors
        rc = stop.code
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(err: str, command: str) -> str:
    """The single stderr line of a refused command (no traceback, no second line)."""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"ratebound {command}"), err
    assert "Traceback" not in err
    return lines[0]


def _record(**over):
    rec = dict(
        spec="main", arena="uav_ugv", condition="silence", seed=0, steps=15_000_000,
        success=0.25, config_hash="h", code_version="v", device="gpu:test x1", wall_s=1.0,
    )  # fmt: skip
    return {**rec, **over}


def _fake_training(monkeypatch, before_finish=None) -> list[list[int]]:
    """Replace training with a stand-in: ``train`` returns at once and records the seeds it
    was asked for, ``finish`` returns each seed's planned record with a success rate (after
    calling ``before_finish(session)``). Returns the list of calls."""
    from empirics.ppo import commands, session

    calls: list[list[int]] = []

    def train(self, max_wall_s=None, progress=None, max_updates=None):
        calls.append(list(self.seeds))
        return True

    def finish(self):
        if before_finish is not None:
            before_finish(self)
        return [
            {**commands.planned_record(self, s), "success": 0.5, "wall_s": 2.0} for s in self.seeds
        ]

    monkeypatch.setattr(session.TrainSession, "train", train)
    monkeypatch.setattr(session.TrainSession, "finish", finish)
    return calls


def _probe_session(argv=TRAIN):
    """The session ``ratebound train`` builds for ``argv`` (its run folder and hash)."""
    from empirics.ppo import commands
    from empirics.ppo.session import TrainSession

    parser = argparse.ArgumentParser()
    commands.configure_cli(parser)
    args = parser.parse_args(argv[1:])
    assert commands.apply_spec(args) is None
    config = commands.config_from_args(args)
    return TrainSession(config, [0, 1], spec="probe", label="vq_k4", checkpoint_dir=Path("ck"))


# ------------------------------------------------------------------------------------ item 1
@pytest.mark.parametrize(
    "argv, command",
    [
        (["report", "--ledger", "typo.jsonl", "--no-figures", "--no-channel-rates"], "report"),
        (["report", "--ledger", "typo.jsonl", "--results", "res", "--no-channel-rates"], "report"),
        (["sweep", "status", "--ledger", "typo.jsonl"], "sweep"),
        (["sweep", "plan", "--ledger", "typo.jsonl", "--steps-per-s", "1e6"], "sweep"),
        (["sweep", "plan", "--ledger", "typo.jsonl", "--json"], "sweep"),
        (["sweep", "merge", "typo.jsonl", "--ledger", "l.jsonl"], "sweep"),
        (["sweep", "merge", "l.jsonl", "--ledger", "typo.jsonl"], "sweep"),
        (["sweep", "adopt", "run", "--ledger", "typo.jsonl"], "sweep"),
    ],
)
def test_item1_a_missing_ledger_is_an_error_in_every_reading_command(argv, command, capsys):
    """A ledger path that holds no file is refused (exit 2, one line on stderr naming the
    path, nothing on stdout) by report and by sweep status, plan, merge (either side) and
    adopt; no ledger is created and the existing report (here and in results/) is kept."""
    Path("l.jsonl").write_text(json.dumps(_record()) + "\n")
    Path("res").mkdir()
    kept = "<!-- generated by `ratebound report`; edits are overwritten -->\nold\n"
    Path("res/REPORT.md").write_text(kept)
    rc, out, err = _run(argv, capsys)
    assert rc == 2 and out == ""
    assert "no ledger at typo.jsonl" in _one_line_error(err, command)
    assert not Path("typo.jsonl").exists()
    assert Path("res/REPORT.md").read_text() == kept and not Path("res/figures").exists()
    assert Path("l.jsonl").read_text() == json.dumps(_record()) + "\n"


def test_item1_report_keeps_a_report_of_more_records_unless_forced(capsys):
    """A report built from 3 records is not replaced by one from a 1-record ledger (exit 2,
    the counts and --force named, no figure drawn); with --force it is."""
    big = Ledger("big.jsonl")
    big.extend([_record(seed=s) for s in range(3)])
    Ledger("small.jsonl").append(_record(seed=0))
    base = ["report", "--results", "res", "--no-channel-rates", "--n-boot", "50"]
    rc, out, _ = _run([*base, "--ledger", "big.jsonl", "--no-figures"], capsys)
    assert rc == 0 and "wrote res/REPORT.md" in out
    built = Path("res/REPORT.md").read_text()
    assert ": 3 records;" in built
    rc, out, err = _run([*base, "--ledger", "small.jsonl"], capsys)
    assert rc == 2 and out == ""
    line = _one_line_error(err, "report")
    assert "built from 3 records" in line and "holds 1" in line and "--force" in line
    assert Path("res/REPORT.md").read_text() == built and not Path("res/figures").exists()
    rc, out, _ = _run([*base, "--ledger", "small.jsonl", "--no-figures", "--force"], capsys)
    assert rc == 0 and ": 1 records;" in Path("res/REPORT.md").read_text()


# ------------------------------------------------------------------------------------ item 2
@pytest.mark.parametrize(
    "extra, message",
    [
        (["--seed-offset", "-1"], "--seed-offset must be >= 0, got -1"),
        (["--eval-episodes", "0"], "--eval-episodes must be >= 1, got 0"),
        (["--lr", "-1"], "lr must be a finite number > 0, got -1.0"),
        (["--lr", "nan"], "lr must be a finite number > 0, got nan"),
        (["--lr", "inf"], "lr must be a finite number > 0, got inf"),
        (["--steps", "16"], "less than one update"),
        (["--num-envs", "0"], "--num-envs must be >= 1, got 0"),
        (["--minibatches", "0"], "--minibatches must be >= 1, got 0"),
        (["--minibatches", "3"], "not divisible by num_minibatches = 3"),
        (["--hidden", "0"], "--hidden widths must be ints >= 1"),
        (["--hidden", "abc"], "--hidden takes comma-separated widths, got 'abc'"),
        (["--max-wall-s", "0"], "--max-wall-s must be a finite number of seconds > 0"),
        (["--save-every-s", "-1"], "--save-every-s must be a finite number of seconds >= 0"),
        (["--save-every-s", "nan"], "--save-every-s must be a finite number of seconds >= 0"),
        (["--arena", "nosuch"], "unknown arena 'nosuch'"),
        (["--condition", "nosuch"], "unknown channel condition 'nosuch'"),
        (["--arena-set", "nofield=1"], "unknown config field(s) ['nofield']"),
        (["--channel-set", "nofield=1"], "cannot override ['nofield']"),
        (["--arena-set", "horizon=ten"], "field 'horizon' takes an integer, got the string 'ten'"),
        (["--arena-set", "radius=true"], "field 'radius' takes a number, got True"),
        (["--channel-set", "codes=4.5"], "field 'codes' takes an integer, got 4.5"),
        (["--warm-start", "missing"], "--warm-start missing: no such folder"),
        (["--spec", ""], "the ledger would refuse this run's records: field 'spec'"),
    ],
)
def test_item2_train_refuses_a_bad_configuration_before_any_work(
    extra, message, capsys, monkeypatch
):
    """Every bad value of the issue's list (and a few more) is one line on stderr, exit 2,
    before training starts: the stand-in trainer is never called, and neither the ledger nor
    the checkpoint folder is created."""
    calls = _fake_training(monkeypatch)
    rc, out, err = _run([*TRAIN, *extra], capsys)
    assert rc == 2 and out == ""
    assert message in _one_line_error(err, "train")
    assert calls == [] and not Path("l.jsonl").exists() and not Path("ck").exists()


def test_item2_a_warm_start_without_a_seed_s_parameters_is_refused(capsys, monkeypatch):
    """A --warm-start folder that lacks final_seed1.npz is refused before training."""
    calls = _fake_training(monkeypatch)
    Path("warm").mkdir()
    (Path("warm") / "final_seed0.npz").write_bytes(b"")
    rc, out, err = _run([*TRAIN, "--warm-start", "warm"], capsys)
    assert rc == 2 and calls == []
    assert "holds no final_seed<s>.npz for seeds [1]" in _one_line_error(err, "train")


# ------------------------------------------------------------------------------------ item 3
def test_item3_a_recorded_key_under_another_configuration_is_refused(capsys, monkeypatch):
    """The same command again skips its recorded seeds (exit 0, nothing trained); with
    another --lr, --hidden or --num-envs it is refused (exit 2, the hashes and --spec named,
    the ledger unchanged); under a new spec the other configuration is recorded."""
    calls = _fake_training(monkeypatch)
    assert _run(TRAIN, capsys)[0] == 0 and calls == [[0, 1]]
    recorded = Path("l.jsonl").read_bytes()
    rc, out, _ = _run(TRAIN, capsys)
    assert rc == 0 and "2 seed(s) already in l.jsonl" in out and "nothing to do" in out
    ours = _probe_session().config_hash
    for extra in (["--lr", "1e-3"], ["--hidden", "32"], ["--num-envs", "16"]):
        rc, out, err = _run([*TRAIN, *extra], capsys)
        assert rc == 2 and out == ""
        line = _one_line_error(err, "train")
        assert "recorded with another configuration" in line
        assert f"seeds [0, 1] under {ours}" in line and "name a new --spec" in line
    assert Path("l.jsonl").read_bytes() == recorded and len(calls) == 1
    rc, out, _ = _run([*TRAIN, "--lr", "1e-3", "--spec", "probe_lr"], capsys)
    assert rc == 0 and len(Ledger("l.jsonl")) == 4


def test_item3_a_warm_start_recorded_at_another_path_is_the_same_configuration(capsys, monkeypatch):
    """Records of a warm start from the same source folder at another machine's path (the
    path enters the hash) are this run's configuration: skipped, not refused. A source folder
    of another name is another configuration and is refused."""
    from empirics.ppo.session import TrainSession

    calls = _fake_training(monkeypatch)
    Path("warm/src").mkdir(parents=True)
    probe = _probe_session()

    def recorded_from(source: str) -> list[dict]:
        there = TrainSession(
            probe.config, [0, 1], spec="probe", label="vq_k4", warm_start=Path(source)
        )
        return [{**r, "success": 0.5, "warm_start": source} for r in _planned(there)]

    Ledger("l.jsonl").extend(recorded_from("/gpu/scratch/ck/src"))
    rc, out, err = _run([*TRAIN, "--warm-start", "warm/src"], capsys)
    assert rc == 0 and "nothing to do" in out and calls == [], err
    Ledger("other.jsonl").extend(recorded_from("/gpu/scratch/ck/another"))
    argv = [*TRAIN, "--warm-start", "warm/src", "--ledger", "other.jsonl"]
    rc, out, err = _run(argv, capsys)
    assert rc == 2 and "recorded with another configuration" in _one_line_error(err, "train")


# ------------------------------------------------------------------------------------ item 4
def test_item4_a_key_recorded_meanwhile_is_named_and_nothing_is_lost(capsys, monkeypatch):
    """Where another run records seed 0 while this one trains, this run appends seed 1, keeps
    the other run's seed 0, says so on stderr and exits 0 (same configuration)."""
    from empirics.ppo.commands import planned_record

    def other_run(session):
        Ledger("l.jsonl").append({**planned_record(session, 0), "success": 0.75, "wall_s": 9.0})

    _fake_training(monkeypatch, before_finish=other_run)
    rc, out, err = _run(TRAIN, capsys)
    assert rc == 0 and "appended 1 record(s) to l.jsonl" in out
    note = _one_line_error(err, "train")
    assert "seed(s) [0] of ('probe', 'toy', 'vq_k4', 128) were recorded in l.jsonl" in note
    assert "by another run while this one trained" in note
    assert "under the same configuration hash" in note and "records.json" in note
    records = Ledger("l.jsonl").records()
    assert [(r["seed"], r["success"]) for r in records] == [(0, 0.75), (1, 0.5)]


def _waiting_on(path: Path) -> bool:
    """Whether /proc/locks shows a process blocked on a lock of ``path``'s inode."""
    inode = os.stat(path).st_ino
    with open("/proc/locks") as fh:
        return any("->" in line and f":{inode} " in line for line in fh)


def test_item4_an_identical_second_command_waits_for_the_first(capsys, monkeypatch):
    """While a first run holds its run folder's lock, the same command says it waits and
    blocks (seen in /proc/locks); once the first has recorded both seeds and let go, the
    second finds them recorded and trains nothing."""
    calls = _fake_training(monkeypatch)
    first = _probe_session()
    first.run_dir.mkdir(parents=True)
    holding = exclusive_lock(first.run_dir)
    holding.__enter__()

    def first_run():
        deadline = time.monotonic() + 60
        while not _waiting_on(first.run_dir) and time.monotonic() < deadline:
            time.sleep(0.02)
        Ledger("l.jsonl").extend([{**r, "success": 0.5} for r in _planned(first)])
        holding.__exit__(None, None, None)

    thread = threading.Thread(target=first_run)
    thread.start()
    rc, out, err = _run(TRAIN, capsys)
    thread.join()
    assert rc == 0 and calls == []
    assert f"another process is training {first.run_dir}; waiting for it" in err
    assert "every seed was recorded in l.jsonl meanwhile" in out
    assert len(Ledger("l.jsonl")) == 2


def _planned(session):
    from empirics.ppo.commands import planned_record

    return [planned_record(session, s) for s in session.seeds]


@pytest.mark.slow  # two fresh processes that each compile the toy trainer
def test_item4_two_identical_train_processes_record_each_seed_once(tmp_path):
    """Two real `ratebound train` processes started together on one ledger both exit 0 and
    the ledger holds each seed once: the later one waited for the earlier one's run folder,
    or found the keys recorded meanwhile."""
    cmd = [sys.executable, "-c", "import sys; from empirics.cli import main; sys.exit(main())"]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    procs = [
        subprocess.Popen(
            [*cmd, *TRAIN],
            cwd=tmp_path,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=900) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    assert sorted(r["seed"] for r in Ledger(tmp_path / "l.jsonl").records()) == [0, 1]
    said = "".join(o + e for o, e in outs)
    assert "waiting for it" in said or "meanwhile" in said
    assert "Traceback" not in said


# ------------------------------------------------------------------------------------ item 5
@pytest.mark.parametrize(
    "argv, command",
    [
        (["sweep", "status", "--ledger", "l.jsonl"], "sweep"),
        (["report", "--ledger", "l.jsonl", "--results", "res", "--no-channel-rates"], "report"),
        ([*TRAIN], "train"),
    ],
)
def test_item5_a_field_named_twice_is_refused_where_the_ledger_is_read(
    argv, command, capsys, monkeypatch
):
    """A ledger line naming "success" twice is refused with its line number (exit 2) by
    sweep status, report and train (before training), instead of read as the last value."""
    calls = _fake_training(monkeypatch)
    twice = json.dumps(_record())[:-1] + ', "success": 1.0}'
    Path("l.jsonl").write_text(twice + "\n")
    rc, out, err = _run(argv, capsys)
    assert rc == 2 and out == "" and calls == []
    assert "l.jsonl: line 1: field 'success' appears twice" in _one_line_error(err, command)
    assert not Path("res").exists()


# ------------------------------------------------------------------------------------ item 6
@pytest.mark.parametrize(
    "argv, message",
    [
        (["theory", "t1", "--class-prior", "1.5", "--json"], "class_prior must lie in (0, 1)"),
        (["theory", "t2", "--h-min", "5", "--h-max", "2"], "need 2 <= --h-min < --h-max"),
        (["sweep", "plan", "--steps-per-s", "mars=1e5"], "unknown arena 'mars'"),
        (["train", "--arena", "toy"], "the following arguments are required"),
    ],
)
def test_item6_usage_errors_go_to_stderr_with_exit_2(argv, message, capsys):
    """A usage error prints nothing on stdout (a --json stdout stays JSON), one line on
    stderr naming the problem (argparse's may add its usage line), and exits 2."""
    rc, out, err = _run(argv, capsys)
    assert rc == 2 and out == ""
    assert message in err and "Traceback" not in err


def test_item6_json_stdout_is_only_json(capsys):
    """`sweep plan --json` writes the plan as JSON on stdout; its throughput note goes to
    stderr."""
    Path("l.jsonl").touch()
    argv = ["sweep", "plan", "--ledger", "l.jsonl", "--spec", "warmstart", "--json"]
    rc, out, err = _run(argv, capsys)
    assert rc == 0 and isinstance(json.loads(out), list)
    assert "throughput" in err


def test_item6_importing_mjx_prints_nothing_on_stdout():
    """Importing the arenas' MJX helpers (the first import of mujoco.mjx) in a fresh process
    leaves stdout empty: MJX's "Failed to import warp" lines are held back."""
    proc = subprocess.run(
        [sys.executable, "-c", "import empirics.arenas._mjx"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""


# ------------------------------------------------------------------------------------ item 7
def test_item7_train_outside_the_repository_must_name_its_ledger(capsys, monkeypatch):
    """Without --ledger, train and sweep run refuse to record from a folder that is not the
    repository's root (exit 2, --ledger named), before any work; --no-ledger trains and
    records nothing."""
    calls = _fake_training(monkeypatch)
    argv = [a for a in TRAIN if a not in ("--ledger", "l.jsonl")]
    rc, out, err = _run(argv, capsys)
    assert rc == 2 and out == "" and calls == [] and not Path("ck").exists()
    line = _one_line_error(err, "train")
    assert "no ledger named" in line and "--ledger" in line
    rc, out, err = _run(["sweep", "run", "--spec", "warmstart", "--steps-per-s", "1e6"], capsys)
    assert rc == 2 and out == "" and "no ledger named" in _one_line_error(err, "sweep")
    rc, out, err = _run([*argv, "--no-ledger"], capsys)
    assert rc == 0 and calls == [[0, 1]] and "appended" not in out
    assert not Path("results").exists()


# ------------------------------------------------------------------------------------ item 8
def test_item8_report_names_the_ledger_by_its_repository_path(capsys):
    """A report of the repository's ledger names it `results/ledger.jsonl`, and one of a
    ledger elsewhere by its file name; neither holds this machine's absolute paths."""
    base = ["report", "--results", "res", "--no-figures", "--no-channel-rates", "--n-boot", "20"]
    rc, _, err = _run([*base, "--ledger", str(default_ledger_path())], capsys)
    assert rc == 0, err
    text = Path("res/REPORT.md").read_text()
    assert "Generated from `results/ledger.jsonl`: " in text and str(REPO) not in text
    Ledger("l.jsonl").append(_record())
    rc, _, err = _run([*base, "--ledger", "l.jsonl", "--out", "other.md"], capsys)
    assert rc == 0, err
    text = Path("other.md").read_text()
    assert "Generated from `l.jsonl` (outside the repository): 1 records" in text
    assert str(Path.cwd()) not in text


def test_item2_a_string_for_a_bool_field_is_refused_not_read_as_true(capsys):
    """`--set partner_blind=yes` once stored the string, which reads as true, so an
    "open channel" measurement ran blind; now it is one line on stderr and exit 2, while
    Python's spelling `False` is the bool."""
    from empirics import arenas

    rc, out, err = _run(
        ["arena", "disclosure", "--arena", "bimanual_pc", "--set", "partner_blind=yes"], capsys
    )
    assert rc == 2 and out == ""
    assert "field 'partner_blind' takes a bool (true or false), got the string 'yes'" in (
        _one_line_error(err, "arena")
    )
    assert arenas.load("bimanual_pc", partner_blind=False).config.partner_blind is False


def test_listening_refuses_a_measurement_already_stored_and_too_few_episodes(tmp_path, capsys):
    """`arena listening --out F` never overwrites an entry of F without --replace, and too few
    training episodes are one line on stderr (exit 2), both before any rollout."""
    out = tmp_path / "listening.json"
    out.write_text(json.dumps({"measurements": {"bimanual_pc[backdrive=0.3]": {"success": 1}}}))
    rc, _, err = _run(["arena", "listening", "--set", "backdrive=0.3", "--out", str(out)], capsys)
    assert rc == 2 and "already holds 'bimanual_pc[backdrive=0.3]'" in _one_line_error(err, "arena")
    assert json.loads(out.read_text())["measurements"]["bimanual_pc[backdrive=0.3]"] == {
        "success": 1
    }
    rc, _, err = _run(["arena", "listening", "--train-episodes", "4"], capsys)
    assert rc == 2 and ">= 16 training episodes" in _one_line_error(err, "arena")


def test_tour_refuses_a_stored_measurement_and_no_episodes(tmp_path, capsys):
    """`arena tour --out F` never overwrites an entry of F without --replace, and zero
    episodes is one line on stderr (exit 2), both before any rollout."""
    out = tmp_path / "tour.json"
    out.write_text(json.dumps({"measurements": {"bimanual": {"success": 1}}}))
    rc, _, err = _run(["arena", "tour", "--arena", "bimanual", "--out", str(out)], capsys)
    assert rc == 2 and "already holds 'bimanual'" in _one_line_error(err, "arena")
    assert json.loads(out.read_text())["measurements"]["bimanual"] == {"success": 1}
    rc, _, err = _run(["arena", "tour", "--train-episodes", "0"], capsys)
    assert rc == 2 and ">= 1 training episode" in _one_line_error(err, "arena")


def test_pivot_refuses_a_stored_measurement_a_bad_swing_and_no_episodes(tmp_path, capsys):
    """`arena pivot --out F` never overwrites an entry of F without --replace; a swing rate
    that is not a positive number and zero episodes are one line on stderr (exit 2), all
    before any rollout."""
    out = tmp_path / "pivot.json"
    out.write_text(json.dumps({"measurements": {"bimanual_pc": {"success": 1}}}))
    rc, _, err = _run(["arena", "pivot", "--out", str(out)], capsys)
    assert rc == 2 and "already holds 'bimanual_pc'" in _one_line_error(err, "arena")
    assert json.loads(out.read_text())["measurements"]["bimanual_pc"] == {"success": 1}
    rc, _, err = _run(["arena", "pivot", "--swing", "-1"], capsys)
    assert rc == 2 and "swing rate must be finite and > 0, got -1.0" in _one_line_error(
        err, "arena"
    )
    rc, _, err = _run(["arena", "pivot", "--episodes", "0"], capsys)
    assert rc == 2 and ">= 1 episode" in _one_line_error(err, "arena")
