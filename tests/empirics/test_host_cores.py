"""The CPU-hang guard: which runs it pins, that pinning reaches every thread, and that the
commands which step an arena (train, crossplay, transfer) pin only those runs unless told to
keep every core."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from empirics import host_cores


@pytest.mark.parametrize(
    ("arena", "envs", "platform", "cores", "likely"),
    [
        ("bihumanoid", 256, "cpu", 2, True),  # the smallest program the hang was seen at
        ("bihumanoid", 8 * 512, "cpu", 16, True),
        ("bihumanoid", 255, "cpu", 2, False),
        ("bihumanoid", 4096, "cpu", 1, False),  # one core: the configuration that finishes
        ("bihumanoid", 4096, "gpu", 2, False),
        ("bimanual", 4096, "cpu", 2, False),  # the CPU pilots ran it at 8 x 512
        ("toy", 4096, "cpu", 2, False),
    ],
)
def test_hang_is_likely_only_where_it_was_seen(arena, envs, platform, cores, likely):
    assert host_cores.cpu_hang_likely(arena, envs, platform, cores) is likely


def test_nonpositive_sizes_are_refused():
    with pytest.raises(ValueError, match="envs_per_program and cores"):
        host_cores.cpu_hang_likely("bihumanoid", 0, "cpu", 2)


def test_pinning_reaches_threads_started_before_and_after():
    """Run in a child process so the test process keeps its cores: threads already running
    get the one-core mask, and a thread started later inherits it."""
    script = textwrap.dedent(
        """
        import os, threading
        from pathlib import Path
        from empirics.host_cores import pin_threads_to_one_core
        stop = threading.Event()
        workers = [threading.Thread(target=stop.wait) for _ in range(3)]
        for w in workers:
            w.start()
        core = pin_threads_to_one_core()
        late = threading.Thread(target=stop.wait)
        late.start()
        masks = {int(t.name): os.sched_getaffinity(int(t.name))
                 for t in Path("/proc/self/task").iterdir()}
        stop.set()
        assert len(masks) >= 5, masks
        assert all(m == {core} for m in masks.values()), masks
        print(core)
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) == min(host_cores.usable_cores())


@pytest.fixture
def two_cpu_cores(monkeypatch):
    """A CPU backend with two cores, and a pin that records instead of pinning."""
    import jax

    pinned = []
    monkeypatch.setattr(jax, "default_backend", lambda: "cpu")
    monkeypatch.setattr(host_cores, "usable_cores", lambda: {0, 1})
    monkeypatch.setattr(host_cores, "pin_threads_to_one_core", lambda: pinned.append(0) or 0)
    return pinned


def test_a_run_that_would_hang_is_pinned(two_cpu_cores, capsys):
    host_cores.avoid_cpu_hang("train", "bihumanoid", 512, all_cores=False)
    assert two_cpu_cores == [0]
    err = capsys.readouterr().err
    assert "ratebound train: note: pinned to CPU core 0 of 2" in err and "512" in err


def test_all_cores_keeps_them_and_warns(two_cpu_cores, capsys):
    host_cores.avoid_cpu_hang("crossplay", "bihumanoid", 512, all_cores=True)
    assert two_cpu_cores == []
    assert "ratebound crossplay: warning" in capsys.readouterr().err


def test_other_runs_are_left_alone(two_cpu_cores, capsys):
    host_cores.avoid_cpu_hang("train", "bimanual", 8 * 512, all_cores=False)
    host_cores.avoid_cpu_hang("train", "bihumanoid", 128, all_cores=False)
    out = capsys.readouterr()
    assert two_cpu_cores == [] and out.out == "" and out.err == ""


def test_arena_bench_warns_before_a_run_that_may_hang(two_cpu_cores, capsys, monkeypatch):
    """`ratebound arena bench` warns but does not pin: pinning would change what it measures."""
    import argparse

    from empirics.arenas import bench as bench_arenas
    from empirics.arenas import commands as arena_commands

    monkeypatch.setattr(bench_arenas, "measure", lambda name, n, **_: {"arena": name})
    for arena, envs in (("bihumanoid", 256), ("bimanual", 4096)):
        args = argparse.Namespace(arena=arena, envs=[envs], steps=1, seed=0, json=True)
        assert arena_commands._bench(args) == 0
    err = capsys.readouterr().err
    assert two_cpu_cores == [] and err.count("may hang") == 1 and "bihumanoid" in err
