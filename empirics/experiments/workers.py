"""A sweep over the GPUs of one host, one job per GPU; and a sweep cut across SLURM array tasks.

A sweep is embarrassingly parallel over its chunks (one chunk: the seeds of one condition,
or of several packed jobs, in one vmapped program), and one chunk per GPU beats one chunk
sharded over GPUs: no communication, and every program keeps the batch it was tuned for.
:func:`run_workers` is the dispatcher of ``ratebound sweep run --devices all``: it starts
one worker process per device, pinned to it with ``CUDA_VISIBLE_DEVICES``, hands each the
next pending chunk of the plan, and hands a device whose worker finished the chunk after. A
worker trains its chunk through :func:`empirics.experiments.runner.run_chunk` and appends
its records to the one ledger under the ledger's lock
(:meth:`~empirics.experiments.ledger.Ledger.extend_unrecorded`), so the ledger is valid
whatever happens to any worker. A worker that dies (a signal, a crash) leaves its chunk to
be picked up again, by the next free worker, from the chunk's last checkpoint; a worker that
refuses its chunk (exit 2: bad input) or pauses at the wall-clock limit (exit 3) does not.

``--shard I/N`` (:func:`shard_jobs`) keeps every ``N``-th job of the specs' full job list,
starting at ``I``, before the ledger is consulted, so the ``N`` tasks of an ``sbatch --array``
job split the sweep alike however their starts and ledgers differ, and together train it all.

Workers are subprocesses (``python -m empirics.experiments.workers JOBFILE``), each with a
JSON job file naming its chunk's jobs and the run's settings (:func:`write_job_file`); the
dispatcher itself never imports JAX.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from empirics.experiments.specs import Job

__all__ = [
    "WorkerSettings",
    "Outcome",
    "parse_shard",
    "shard_jobs",
    "parse_devices",
    "job_to_json",
    "job_from_json",
    "write_job_file",
    "read_job_file",
    "retried",
    "run_workers",
    "main",
]

#: a worker's exit status: its chunk is recorded / it refused it / it paused at the limit
DONE, REFUSED, PAUSED = 0, 2, 3


def parse_shard(text: str) -> tuple[int, int]:
    """``"I/N"`` -> ``(I, N)`` with ``0 <= I < N``; ValueError otherwise.

    >>> parse_shard("3/8")
    (3, 8)
    """
    parts = text.split("/")
    try:
        index, count = (int(p) for p in parts) if len(parts) == 2 else (None, None)
    except ValueError:
        index = count = None
    if index is None or count is None or count < 1 or not 0 <= index < count:
        raise ValueError(f"--shard takes I/N with 0 <= I < N, got {text!r}")
    return index, count


def shard_jobs(jobs: Sequence[Job], index: int, count: int) -> list[Job]:
    """Every ``count``-th of ``jobs`` from ``index`` on: ``jobs[index::count]``.

    The ``count`` shards partition ``jobs``; taken from the specs' full list (not only the
    pending jobs) a shard is the same in every task, and since a spec lists a condition's
    seeds one after another each shard holds about ``1/count`` of every condition's seeds.

    >>> shard_jobs(list("abcdefg"), 1, 3)
    ['b', 'e']
    """
    return list(jobs[index::count])


def _nvidia_smi_gpus() -> list[str]:
    try:
        out = subprocess.run(
            ["nvidia-smi", "--query-gpu=index", "--format=csv,noheader"],
            capture_output=True,
            text=True,
            timeout=30,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return []
    return [line.strip() for line in out.splitlines() if line.strip()]


def parse_devices(
    text: str,
    env: Mapping[str, str] | None = None,
    probe: Callable[[], list[str]] = _nvidia_smi_gpus,
) -> list[str]:
    """The devices ``--devices`` names, one worker each, as ``CUDA_VISIBLE_DEVICES`` values.

    ``all``: the entries of ``CUDA_VISIBLE_DEVICES`` where it is set (a scheduler's
    allocation), else every GPU ``nvidia-smi`` lists; otherwise a comma-separated list of
    device indices or UUIDs, each once. ValueError where none is found or one repeats.

    >>> parse_devices("all", env={"CUDA_VISIBLE_DEVICES": "2,3"})
    ['2', '3']
    >>> parse_devices("0, 1", env={})
    ['0', '1']
    """
    env = os.environ if env is None else env
    if text.strip() == "all":
        visible = env.get("CUDA_VISIBLE_DEVICES")
        found = (
            [d.strip() for d in visible.split(",") if d.strip()] if visible is not None else probe()
        )
        if not found:
            raise ValueError(
                "--devices all: no GPU found (CUDA_VISIBLE_DEVICES is empty or nvidia-smi "
                "lists none); name the devices, e.g. --devices 0,1"
            )
        return found
    found = [d.strip() for d in text.split(",") if d.strip()]
    if not found:
        raise ValueError(f"--devices takes 'all' or a comma-separated list, got {text!r}")
    twice = sorted({d for d in found if found.count(d) > 1})
    if twice:
        raise ValueError(f"--devices names {', '.join(twice)} more than once")
    return found


# ------------------------------------------------------------------ the job file


def _tuples(value: Any) -> Any:
    """JSON's lists back into the tuples a :class:`Job` holds (its fields are hashable)."""
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    return value


def job_to_json(job: Job) -> dict[str, Any]:
    """A :class:`Job` as JSON (its fields; tuples become lists)."""
    return dataclasses.asdict(job)


def job_from_json(data: Mapping[str, Any]) -> Job:
    """The :class:`Job` of :func:`job_to_json`'s output.

    >>> j = Job("s", "toy", "vq_k4", 3, 256, trainer=(("channel_overrides", (("k", 4),)),))
    >>> job_from_json(json.loads(json.dumps(job_to_json(j)))) == j
    True
    """
    fields = {f.name for f in dataclasses.fields(Job)}
    return Job(**{k: _tuples(v) for k, v in data.items() if k in fields})


@dataclasses.dataclass(frozen=True)
class WorkerSettings:
    """What every worker of one sweep shares (``sweep run``'s options)."""

    ledger: str
    checkpoint_dir: str = "checkpoints"
    checkpoint_every: int = 50
    save_every_s: float = 0.0
    overrides: tuple[tuple[str, Any], ...] = ()
    device_name: str | None = None
    finals: tuple[str, ...] | None = None


def write_job_file(
    path: Path, jobs: Sequence[Job], settings: WorkerSettings, max_wall_s: float | None
) -> Path:
    """Write the job file of one worker: its chunk's jobs, the settings and its time limit."""
    data = {
        "jobs": [job_to_json(j) for j in jobs],
        "settings": dataclasses.asdict(settings),
        "max_wall_s": max_wall_s,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")
    return path


def read_job_file(path: Path) -> tuple[list[Job], WorkerSettings, float | None]:
    """The jobs, settings and time limit of :func:`write_job_file`."""
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    s = dict(data["settings"])
    s["overrides"] = tuple((str(k), v) for k, v in s.get("overrides") or ())
    s["finals"] = None if s.get("finals") is None else tuple(s["finals"])
    return [job_from_json(j) for j in data["jobs"]], WorkerSettings(**s), data["max_wall_s"]


# ------------------------------------------------------------------ the dispatcher


@dataclasses.dataclass(frozen=True)
class Outcome:
    """How one attempt at one chunk ended: the worker's exit status (negative: the signal
    that killed it), on which device, after how long."""

    chunk: int
    attempt: int
    device: str
    status: int
    seconds: float


def retried(status: int) -> bool:
    """Whether a chunk whose worker ended with ``status`` is handed out again: a worker
    killed by a signal or crashed, not one that recorded, refused or paused its chunk.

    >>> [retried(s) for s in (0, 2, 3, 1, -9)]
    [False, False, False, True, True]
    """
    return status not in (DONE, REFUSED, PAUSED)


def _tail(path: Path, lines: int = 5) -> str:
    try:
        text = path.read_text(encoding="utf-8", errors="replace").strip().splitlines()
    except OSError:
        return ""
    return "\n".join("      " + t for t in text[-lines:])


def run_workers(
    chunks: Sequence[Sequence[Job]],
    devices: Sequence[str],
    settings: WorkerSettings,
    *,
    max_wall_s: float | None = None,
    max_attempts: int = 3,
    work_dir: Path | None = None,
    progress: Callable[[str], None] | None = print,
    on_start: Callable[[int, str, subprocess.Popen, Path], None] | None = None,
    command: Sequence[str] | None = None,
    poll_s: float = 0.2,
) -> tuple[int, list[Outcome]]:
    """Train ``chunks`` with one worker process per device; returns ``(status, outcomes)``.

    Each free device takes the next pending chunk; a chunk whose worker died is put first
    in line again, up to ``max_attempts`` attempts in all. ``status`` is 0 when every chunk
    is recorded, 3 (paused) when time ran out or a worker paused and none failed, else 1.
    ``command`` is the worker's argv before the job file (default: this Python running
    this module); ``on_start(chunk, device, process, log)`` is told of every worker started.
    """
    if not devices:
        raise ValueError("run_workers needs at least one device")
    work_dir = Path(work_dir or Path(settings.checkpoint_dir) / "workers")
    work_dir.mkdir(parents=True, exist_ok=True)
    command = list(command or [sys.executable, "-m", "empirics.experiments.workers"])
    say = progress or (lambda _line: None)
    queue: collections.deque[tuple[int, int]] = collections.deque(
        (i, 1) for i in range(len(chunks))
    )
    free = list(devices)
    running: dict[str, tuple[subprocess.Popen, int, int, float, Path]] = {}
    outcomes: list[Outcome] = []
    paused = failed = False
    t0 = time.monotonic()
    try:
        while queue or running:
            while queue and free:
                left = None if max_wall_s is None else max_wall_s - (time.monotonic() - t0)
                if left is not None and left <= 0:
                    say(f"wall-clock budget spent; {len(queue)} chunk(s) left for a re-run")
                    queue.clear()
                    paused = True
                    break
                index, attempt = queue.popleft()
                device = free.pop(0)
                stem = f"chunk{index}_try{attempt}"
                jobfile = write_job_file(work_dir / f"{stem}.json", chunks[index], settings, left)
                log = work_dir / f"{stem}.log"
                # pinned to its device; its log written as it goes
                env = {**os.environ, "CUDA_VISIBLE_DEVICES": device, "PYTHONUNBUFFERED": "1"}
                with open(log, "w", encoding="utf-8") as out:
                    proc = subprocess.Popen(
                        [*command, str(jobfile)], env=env, stdout=out, stderr=subprocess.STDOUT
                    )
                running[device] = (proc, index, attempt, time.monotonic(), log)
                head = chunks[index][0]
                say(
                    f"[device {device}] chunk {index + 1}/{len(chunks)} "
                    f"{head.spec}/{head.arena}/{head.condition} seeds "
                    f"{[j.seed for j in chunks[index]]} (attempt {attempt}, pid {proc.pid}, "
                    f"log {log})"
                )
                if on_start is not None:
                    on_start(index, device, proc, log)
            for device, (proc, index, attempt, started, log) in list(running.items()):
                status = proc.poll()
                if status is None:
                    continue
                del running[device]
                free.append(device)
                secs = time.monotonic() - started
                outcomes.append(Outcome(index, attempt, device, status, secs))
                how = f"signal {-status}" if status < 0 else f"status {status}"
                if status == DONE:
                    say(f"[device {device}] chunk {index + 1} recorded ({secs:.0f} s)")
                elif status == PAUSED:
                    paused = True
                    say(f"[device {device}] chunk {index + 1} paused with its checkpoint")
                elif retried(status) and attempt < max_attempts:
                    queue.appendleft((index, attempt + 1))
                    say(
                        f"[device {device}] chunk {index + 1}: worker ended with {how}; "
                        f"handing the chunk out again\n{_tail(log)}"
                    )
                else:
                    failed = True
                    say(
                        f"[device {device}] chunk {index + 1} failed ({how}, attempt "
                        f"{attempt} of {max_attempts}); see {log}\n{_tail(log)}"
                    )
            if running:
                time.sleep(poll_s)
    finally:
        for proc, *_ in running.values():  # interrupted: the workers go too
            proc.terminate()
        for proc, *_ in running.values():
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
    return (1 if failed else PAUSED if paused else DONE), outcomes


# ------------------------------------------------------------------ the worker


def main(argv: Sequence[str] | None = None) -> int:
    """Worker entry point: train the chunk of one job file; exit 0, 2 (refused) or 3."""
    from empirics.experiments.ledger import Ledger, LedgerError
    from empirics.experiments.runner import run_chunk

    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 1:
        print("usage: python -m empirics.experiments.workers JOBFILE", file=sys.stderr)
        return REFUSED
    try:
        jobs, s, max_wall_s = read_job_file(Path(argv[0]))
        return run_chunk(
            jobs,
            Ledger(s.ledger),
            checkpoint_dir=Path(s.checkpoint_dir),
            checkpoint_every=s.checkpoint_every,
            save_every_s=s.save_every_s,
            max_wall_s=max_wall_s,
            overrides=dict(s.overrides),
            device_name=s.device_name,
            finals=None if s.finals is None else [Path(d) for d in s.finals],
        )
    except (ValueError, LedgerError, OSError, KeyError) as err:
        print(f"ratebound sweep worker: error: {err}", file=sys.stderr)
        return REFUSED


if __name__ == "__main__":
    sys.exit(main())
