"""Training over several processes and hosts on JAX's own distributed runtime.

A run of ``N`` processes (one per host, or one per GPU) is one SPMD program: every process
runs the same command, :func:`initialize` joins them through ``jax.distributed`` (a
coordinator at ``HOST:PORT``, usually process 0's host), and the trainer's mesh is built over
the *global* devices (``jax.devices()``), so the seed axis is split across processes as it is
across the GPUs of one process (:func:`empirics.ppo.layout.seed_mesh`). Seeds never talk to
each other, so while every seed lies on one device the records equal a one-process run's.

Where the processes come from (:func:`process_group`, first match wins):

1. the command line, ``--coordinator HOST:PORT --num-processes N --process-id I``;
2. JAX's variables ``JAX_COORDINATOR_ADDRESS``, ``JAX_NUM_PROCESSES``, ``JAX_PROCESS_ID``;
3. a SLURM job step of several tasks (``srun``: ``SLURM_STEP_NUM_TASKS`` > 1 with
   ``SLURM_STEP_NODELIST``, ``SLURM_PROCID`` and ``SLURM_JOB_ID``), coordinated on the step's
   first node at the port JAX's own SLURM detection picks (:func:`slurm_coordinator`).

A batch script's own shell (no ``srun``) and an ``sbatch --array`` task are one process each.

Rules of a distributed run: only process 0 writes (ledger, checkpoints, final parameters:
:func:`is_writer`); every process gathers the host values it needs with :func:`fetch`; and
before training every process checks that all of them hold the same configuration hash,
seeds and resume point (:func:`check_agreement`), since processes that disagree would train
different programs in lock step and record nonsense, or wait on each other for ever.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = [
    "ProcessGroup",
    "DisagreementError",
    "process_group",
    "slurm_coordinator",
    "initialize",
    "is_distributed",
    "is_writer",
    "fetch",
    "first_local",
    "digest",
    "disagreement",
    "check_agreement",
    "writer_says",
    "stop",
]

_HOST_PORT = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


@dataclasses.dataclass(frozen=True)
class ProcessGroup:
    """The processes of one distributed run, as process ``process_id`` sees them.

    ``source`` says where they were read from: ``"flags"``, ``"jax-env"`` or ``"slurm"``.
    """

    coordinator: str
    num_processes: int
    process_id: int
    source: str = "flags"

    def __post_init__(self):
        m = _HOST_PORT.match(self.coordinator)
        if m is None or not 0 < int(m.group(2)) < 65536:
            raise ValueError(f"the coordinator must be HOST:PORT, got {self.coordinator!r}")
        if self.num_processes < 1:
            raise ValueError(f"the number of processes must be >= 1, got {self.num_processes}")
        if not 0 <= self.process_id < self.num_processes:
            raise ValueError(
                f"the process id must be in 0..{self.num_processes - 1}, got {self.process_id}"
            )


def _int(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"{what} must be an integer, got {text!r}") from None


def slurm_coordinator(nodelist: str, job_id: str) -> str:
    """The coordinator of a SLURM step: its first node at ``65535 - 4095 + job_id % 4096``,
    the rule of JAX's own SLURM detection (so both agree on one job).

    >>> slurm_coordinator("gpu[007-012,020],login1", "123456")
    'gpu007:62016'
    >>> slurm_coordinator("node3,node4", "7")
    'node3:61447'
    """
    port = _int(job_id, "SLURM_JOB_ID") % 2**12 + (65535 - 2**12 + 1)
    head = re.split(r"[,\[]", nodelist, maxsplit=1)[0]
    if "[" in nodelist and nodelist.index("[") == len(head):
        head += re.split(r"[,\-\]]", nodelist[len(head) + 1 :], maxsplit=1)[0]
    if not head:
        raise ValueError(f"SLURM_STEP_NODELIST names no node: {nodelist!r}")
    return f"{head}:{port}"


def process_group(
    coordinator: str | None = None,
    num_processes: int | None = None,
    process_id: int | None = None,
    env: Mapping[str, str] | None = None,
) -> ProcessGroup | None:
    """The distributed run this process belongs to, or None for a run of one process.

    The flags win; all three are given or none (ValueError names the missing ones). Then
    JAX's variables (all three, or ``JAX_COORDINATOR_ADDRESS`` alone is an error), then a
    SLURM step of more than one task. ``--num-processes 1`` is a run of one process.

    >>> process_group(env={})
    >>> process_group("10.0.0.1:1234", 2, 1, env={})
    ProcessGroup(coordinator='10.0.0.1:1234', num_processes=2, process_id=1, source='flags')
    >>> slurm = dict(SLURM_STEP_NUM_TASKS="4", SLURM_PROCID="3", SLURM_JOB_ID="99",
    ...              SLURM_STEP_NODELIST="n[01-04]")
    >>> process_group(env=slurm)
    ProcessGroup(coordinator='n01:61539', num_processes=4, process_id=3, source='slurm')
    """
    import os

    env = os.environ if env is None else env
    flags = {
        "--coordinator": coordinator,
        "--num-processes": num_processes,
        "--process-id": process_id,
    }
    given = [k for k, v in flags.items() if v is not None]
    if given:
        missing = [k for k, v in flags.items() if v is None]
        if missing:
            raise ValueError(f"{', '.join(given)} also needs {', '.join(missing)}")
        group = ProcessGroup(str(coordinator), int(num_processes), int(process_id), "flags")
        return group if group.num_processes > 1 else None
    names = ("JAX_COORDINATOR_ADDRESS", "JAX_NUM_PROCESSES", "JAX_PROCESS_ID")
    present = [n for n in names if env.get(n)]
    if present:
        missing = [n for n in names if not env.get(n)]
        if missing:
            raise ValueError(f"{', '.join(present)} is set but {', '.join(missing)} is not")
        group = ProcessGroup(
            env[names[0]],
            _int(env[names[1]], names[1]),
            _int(env[names[2]], names[2]),
            "jax-env",
        )
        return group if group.num_processes > 1 else None
    tasks = env.get("SLURM_STEP_NUM_TASKS")
    if tasks and _int(tasks, "SLURM_STEP_NUM_TASKS") > 1:
        needed = ("SLURM_STEP_NODELIST", "SLURM_PROCID", "SLURM_JOB_ID")
        missing = [n for n in needed if not env.get(n)]
        if missing:
            raise ValueError(f"a SLURM step of {tasks} tasks without {', '.join(missing)}")
        return ProcessGroup(
            slurm_coordinator(env["SLURM_STEP_NODELIST"], env["SLURM_JOB_ID"]),
            _int(tasks, "SLURM_STEP_NUM_TASKS"),
            _int(env["SLURM_PROCID"], "SLURM_PROCID"),
            "slurm",
        )
    return None


def initialize(group: ProcessGroup, *, timeout_s: int = 300, heartbeat_s: int = 100) -> None:
    """Join ``group`` through ``jax.distributed.initialize``, before any other JAX call.

    On CPUs the cross-process collectives go through gloo. A process that has not joined
    within ``timeout_s`` fails; one whose peer stops answering for ``heartbeat_s`` seconds
    is stopped by JAX's coordination service rather than waiting for ever.
    """
    import jax

    jax.config.update("jax_cpu_collectives_implementation", "gloo")
    jax.distributed.initialize(
        coordinator_address=group.coordinator,
        num_processes=group.num_processes,
        process_id=group.process_id,
        cluster_detection_method="deactivate",
        initialization_timeout=int(timeout_s),
        heartbeat_timeout_seconds=int(heartbeat_s),
    )


def is_distributed() -> bool:
    """Whether this process is one of several (``jax.process_count() > 1``)."""
    import jax

    return jax.process_count() > 1


def is_writer() -> bool:
    """Whether this process writes the run's files: process 0 only."""
    import jax

    return jax.process_index() == 0


def fetch(tree: Any) -> Any:
    """``tree`` as host numpy arrays holding the *global* values of its leaves.

    A leaf spread over other processes' devices is gathered from all of them
    (``multihost_utils.process_allgather``, a collective: every process must call this
    at the same point); a leaf this process holds whole is copied as ``jax.device_get``.
    A typed PRNG key comes back as a key array over its gathered key data.
    """
    import jax
    import numpy as np
    from jax.experimental import multihost_utils

    def one(x: Any) -> Any:
        if isinstance(x, jax.Array) and jax.numpy.issubdtype(x.dtype, jax.dtypes.prng_key):
            data = one(jax.random.key_data(x))  # typed keys travel as their raw data
            return jax.random.wrap_key_data(data, impl=jax.random.key_impl(x))
        if isinstance(x, jax.Array) and not x.is_fully_addressable:
            return np.asarray(multihost_utils.process_allgather(x, tiled=True))
        return np.asarray(jax.device_get(x))

    return jax.tree.map(one, tree)


def first_local(x: Any) -> Any:
    """The first element of ``x`` that this process holds, without any collective (for
    values every seed shares, such as the update counter)."""
    import jax
    import numpy as np

    if isinstance(x, jax.Array):
        x = x.addressable_shards[0].data
    return np.asarray(x).reshape(-1)[0]


def digest(value: Any) -> str:
    """The SHA-256 of ``value``'s canonical JSON, in hex.

    >>> digest({"b": 1, "a": [2]}) == digest({"a": [2], "b": 1})
    True
    """
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def disagreement(per_process: Sequence[Mapping[str, str]]) -> str | None:
    """Which fields differ between processes, as a one-line message; None where all agree.

    ``per_process[i]`` holds process ``i``'s digest of each field. Every process is compared
    with process 0, the writer.

    >>> same = {"config_hash": "aa", "seeds": "11"}
    >>> disagreement([same, same]) is None
    True
    >>> disagreement([same, {"config_hash": "bb", "seeds": "11"}, same])
    'the processes of this run disagree: config_hash differs from process 0 on process(es) [1]'
    """
    if not per_process:
        return None
    ref = per_process[0]
    parts = []
    for field in sorted(set().union(*per_process)):
        differ = [i for i, p in enumerate(per_process) if p.get(field) != ref.get(field)]
        if differ:
            parts.append(f"{field} differs from process 0 on process(es) {differ}")
    if not parts:
        return None
    return "the processes of this run disagree: " + "; ".join(parts)


class DisagreementError(RuntimeError):
    """The processes of one run would train different programs."""


def check_agreement(fields: Mapping[str, Any]) -> None:
    """Every process's ``fields`` equal process 0's, or :class:`DisagreementError` on all.

    Each field is reduced to its :func:`digest` and the digests of all processes are
    gathered (a collective), so every process sees the same verdict and all stop together.
    One process: nothing to compare.
    """
    import jax
    import numpy as np
    from jax.experimental import multihost_utils

    if jax.process_count() == 1:
        return
    names = sorted(fields)
    mine = np.array([list(bytes.fromhex(digest(fields[n]))) for n in names], dtype=np.uint8)
    allp = np.asarray(multihost_utils.process_allgather(mine))  # [process, field, 32]
    per_process = [
        {n: bytes(allp[p, i].tolist()).hex() for i, n in enumerate(names)}
        for p in range(allp.shape[0])
    ]
    problem = disagreement(per_process)
    if problem is not None:
        raise DisagreementError(problem)


def writer_says(value: bool) -> bool:
    """Process 0's ``value`` on every process (a broadcast; one process: ``value``), so a
    decision only the writer can take, such as finding its seeds recorded under the run
    folder's lock, is taken by all processes alike."""
    import jax
    import numpy as np
    from jax.experimental import multihost_utils

    if jax.process_count() == 1:
        return bool(value)
    return bool(np.asarray(multihost_utils.broadcast_one_to_all(np.int32(bool(value)))))


def stop(message: str, status: int = 1) -> None:
    """Print ``message`` on stderr and end this process at once.

    For a process whose peer died: JAX's exit handler would wait at the shutdown barrier
    for the dead process and then abort with a stack trace, so it is skipped
    (``os._exit``); the other processes see their next collective fail and stop alike.
    """
    import os
    import sys

    print(message, file=sys.stderr, flush=True)
    sys.stdout.flush()
    os._exit(status)
