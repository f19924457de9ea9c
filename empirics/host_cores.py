"""Keeping a CPU run on one core where the XLA CPU runtime is known to hang.

On the CPU backend (jax / jaxlib 0.10.2, mujoco-mjx 3.17.0) a program that steps the rigidly
coupled arena for 256 or more environments at once (seeds times environments per seed, since
both are vmapped into one program) hangs at random once XLA's worker threads run on two or
more cores: it compiles, starts, and then waits forever with every worker parked. A vmapped
``mjx.step`` of that arena alone reproduces it (`results/logs/cpu_20261219_bihumanoid_hang/`):
on the 2-core host it finished 1 time in 6 at 256 environments, and 6 times in 6 with the
process pinned to one core. Pinning every thread of the process to one core is therefore the
default workaround for the configurations where the hang was seen; it costs that core's
share of throughput and changes no number (the same program runs, on fewer cores).
:func:`avoid_cpu_hang` applies it for the commands that step an arena in one large program
(``train``, ``crossplay``, ``transfer``); ``arena bench`` only warns.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from pathlib import Path

#: arena -> the fewest environments per program at which the CPU hang was seen
CPU_HANG_MIN_ENVS: Mapping[str, int] = {"bihumanoid": 256}

#: where the hang, its reproducer and the trials are written up
HANG_NOTES = "results/logs/cpu_20261219_bihumanoid_hang/"


def cpu_hang_likely(arena: str, envs_per_program: int, platform: str, cores: int) -> bool:
    """True where the known XLA CPU hang was seen: a listed arena, at least its threshold of
    environments in one program, the CPU backend, and more than one core to run on.

    >>> cpu_hang_likely("bihumanoid", 8 * 512, "cpu", 2)
    True
    >>> cpu_hang_likely("bihumanoid", 128, "cpu", 2), cpu_hang_likely("bihumanoid", 512, "gpu", 2)
    (False, False)
    >>> cpu_hang_likely("bimanual", 8 * 512, "cpu", 2), cpu_hang_likely("bihumanoid", 512, "cpu", 1)
    (False, False)
    """
    if envs_per_program < 1 or cores < 1:
        raise ValueError(
            f"envs_per_program and cores must be >= 1, got {envs_per_program}, {cores}"
        )
    threshold = CPU_HANG_MIN_ENVS.get(arena)
    return (
        platform == "cpu" and cores > 1 and threshold is not None and envs_per_program >= threshold
    )


def usable_cores() -> set[int]:
    """The cores this process may run on (its affinity mask)."""
    return set(os.sched_getaffinity(0))


def cores_at_risk(arena: str, envs_per_program: int) -> int:
    """How many cores this process may use where :func:`cpu_hang_likely` holds for it on its
    JAX backend (starting the backend if need be), else 0."""
    import jax

    cores = len(usable_cores())
    return cores if cpu_hang_likely(arena, envs_per_program, jax.default_backend(), cores) else 0


def pin_threads_to_one_core(tasks: Path = Path("/proc/self/task")) -> int:
    """Pin every thread of this process to its lowest usable core; return that core.

    ``os.sched_setaffinity`` sets one thread's mask, so the threads XLA has already started
    (its worker pools exist once the backend is up) are pinned one by one; threads started
    later inherit the mask of the thread that starts them. A thread that exits meanwhile is
    skipped.
    """
    core = min(usable_cores())
    for task in sorted(tasks.iterdir()):
        try:
            os.sched_setaffinity(int(task.name), {core})
        except ProcessLookupError:
            continue
    return core


def warn_of_cpu_hang(command: str, arena: str, envs_per_program: int, remedy: str) -> None:
    """Warn on stderr, naming ``remedy``, where :func:`cores_at_risk` says ``command`` may
    hang; ``arena bench`` stops there, since pinning would change what it measures."""
    if cores := cores_at_risk(arena, envs_per_program):
        print(
            f"ratebound {command}: warning: {arena} at {envs_per_program} environments per "
            f"program on {cores} CPU cores may hang (see {HANG_NOTES}); {remedy}",
            file=sys.stderr,
        )


def avoid_cpu_hang(command: str, arena: str, envs_per_program: int, all_cores: bool) -> None:
    """Pin this process to one core where :func:`cores_at_risk` says ``command`` may hang,
    unless ``all_cores`` (its ``--all-cores`` flag), which only warns. Either says so on
    stderr, so a command's stdout (``--json``) stays clean."""
    if all_cores:
        warn_of_cpu_hang(command, arena, envs_per_program, "--all-cores keeps every core")
        return
    cores = cores_at_risk(arena, envs_per_program)
    if not cores:
        return
    core = pin_threads_to_one_core()
    print(
        f"ratebound {command}: note: pinned to CPU core {core} of {cores}: {arena} at "
        f"{envs_per_program} environments per program hangs at random on several cores "
        f"(see {HANG_NOTES}); --all-cores keeps every core",
        file=sys.stderr,
    )


def add_all_cores_flag(parser) -> None:
    """Add ``--all-cores`` (the override of :func:`avoid_cpu_hang`) to an argparse parser."""
    parser.add_argument(
        "--all-cores",
        action="store_true",
        help="keep every CPU core even where the known XLA CPU hang was seen (default: such a "
        "CPU run is pinned to one core; empirics.host_cores)",
    )
