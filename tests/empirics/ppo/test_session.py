"""The session's training checkpoint stores only what a bit-exact resume needs: per arena, the
leaves it leaves out are recomputed before they are read (an update from garbage there is the
same update), a run resumed from the small checkpoint is the uninterrupted run bit for bit,
and a full checkpoint of before still resumes."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import empirics.arenas as arenas
from empirics.ppo import checkpoint
from empirics.ppo.checkpoint import _key_names
from empirics.ppo.session import TrainSession, _chunk_size
from empirics.ppo.train import TrainConfig, Trainer, seed_keys

TINY = dict(
    num_envs=4,
    rollout_len=4,
    update_epochs=1,
    num_minibatches=2,
    hidden=(16,),
    eval_episodes=4,
    total_steps=4 * 4 * 3,
)
#: toy and two MuJoCo arenas in the default suite, every other registered arena slow
CHEAP = ("toy", "uav_ugv", "bimanual_pc")
ARENAS = [
    a if a in CHEAP else pytest.param(a, marks=pytest.mark.slow) for a in ("toy", *arenas.names())
]
#: the resume itself compiles a training program: toy alone in the default suite
RESUMED = ["toy", *(pytest.param(a, marks=pytest.mark.slow) for a in arenas.names())]


def tiny(arena: str) -> TrainConfig:
    """Three updates of a few environments; the toy's with 64 environments, since its
    unstored leaves are 20 of its 142 bytes per environment and only so many of them
    outweigh the list of kept leaves in the metadata."""
    n = 64 if arena == "toy" else 4
    return TrainConfig(arena=arena, **{**TINY, "num_envs": n, "total_steps": n * 4 * 3})


def leaves_equal(a, b) -> bool:
    la, lb = jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)
    return len(la) == len(lb) and all(
        np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(la, lb)
    )


def env_leaves(trainer: Trainer, state) -> dict[str, tuple[bool, int]]:
    """``pipeline_state/qpos``-style name -> (stored, bytes per environment) of every leaf of
    the environment state."""
    needed = trainer.resume_leaves(state)
    named = jax.tree_util.tree_flatten_with_path(state)[0]
    n_envs = state.env_state.done.shape[-1]
    out = {}
    for (path, x), keep in zip(named, needed, strict=True):
        names = _key_names(path)
        if names[0] == "env_state":
            nbytes = int(np.prod(x.shape)) * np.dtype(x.dtype).itemsize
            out["/".join(names[1:]).replace("_impl/", "")] = (keep, nbytes // n_envs)
    return out


@pytest.mark.parametrize("arena", ARENAS)
def test_the_checkpoint_keeps_the_integrated_state_and_drops_the_derived(arena):
    """Of the environment state, the checkpoint keeps what a step integrates or carries
    (positions, velocities, time, warm start, observations, the arena's bookkeeping) and
    leaves out what the next step's ``forward`` recomputes (kinematics, inertia, contacts,
    constraints) and the last step's reward and metrics; in a MuJoCo arena that is at least
    70% of the bytes per environment."""
    trainer = Trainer(tiny(arena))
    state = jax.eval_shape(jax.vmap(trainer.init_one), seed_keys([0]))
    leaves = env_leaves(trainer, state)
    stored = {name for name, (keep, _) in leaves.items() if keep}
    dropped = set(leaves) - stored
    assert {"done", "info/key", "info/step", "info/hidden"} <= stored
    assert {n for n in leaves if n.startswith("obs/")} <= stored
    assert {n for n in leaves if n.startswith(("reward/", "metrics/"))} <= dropped
    if arena == "toy":
        assert "pipeline_state" in stored
        return
    physics = {f"pipeline_state/{f}" for f in ("qpos", "qvel", "time")}
    derived = {
        f"pipeline_state/{f}"
        for f in ("xpos", "xquat", "xmat", "geom_xpos", "geom_xmat", "cdof", "cvel", "M", "qLD")
        + ("qfrc_bias", "actuator_force", "efc_J", "efc_force", "contact/dist", "contact/frame")
    }
    assert physics <= stored and derived <= dropped
    full = sum(b for _, b in leaves.values())
    kept = sum(b for keep, b in leaves.values() if keep)
    assert kept <= 0.3 * full, (arena, kept, full)


def _garbage(x, keep: bool):
    """``x`` where the leaf is stored, else something no resume would ever hold."""
    if keep:
        return x
    if jnp.issubdtype(x.dtype, jnp.floating):
        return jnp.full_like(x, jnp.nan)
    if x.dtype == jnp.bool_:
        return ~x
    return jnp.full_like(x, 12345)


@pytest.mark.parametrize("arena", RESUMED)
def test_a_run_resumed_from_the_small_checkpoint_is_the_uninterrupted_run(arena, tmp_path):
    """Pausing after one update writes a checkpoint smaller than the full state (in a MuJoCo
    arena by at least 70% of the environment state's bytes); a new session resumed from it
    ends in the uninterrupted run's state and history, bit for bit."""
    cfg = tiny(arena)
    straight = TrainSession(cfg, [0], checkpoint_dir=tmp_path / "a", chunk=1)
    assert straight.train()
    first = TrainSession(cfg, [0], checkpoint_dir=tmp_path / "b", chunk=1)
    assert first.train(max_updates=1) is False
    small = first.run_dir / "state.npz"
    meta = checkpoint.read_meta(small)
    del meta[checkpoint.KEPT], meta[checkpoint.TOTAL]  # else the same metadata
    full = checkpoint.save(tmp_path / "full.npz", first.state, meta)
    env_bytes = sum(b for _, b in env_leaves(first.trainer, first.state).values()) * cfg.num_envs
    saved = full.stat().st_size - small.stat().st_size
    assert saved > (0 if arena == "toy" else 0.7 * env_bytes), (saved, env_bytes)
    resumed = TrainSession(cfg, [0], checkpoint_dir=tmp_path / "b", chunk=1)
    assert resumed.train()
    assert leaves_equal(straight.state, resumed.state)
    assert set(straight.history) == set(resumed.history)
    for k in straight.history:
        np.testing.assert_array_equal(straight.history[k], resumed.history[k])


@pytest.mark.parametrize("arena", RESUMED)
def test_an_update_ignores_whatever_the_unstored_leaves_hold(arena):
    """From a state one update in (contacts active in a carrying arena), an update whose
    every unstored leaf holds garbage (NaN, flipped flags, out-of-range integers) returns
    the same state and metrics bit for bit: those leaves are recomputed before being read."""
    trainer = Trainer.for_config(tiny(arena))
    state, _ = trainer.run(trainer.init(seed_keys([0])), 1)
    data = state.env_state.pipeline_state
    efc = getattr(getattr(data, "_impl", None), "efc_force", None)
    if efc is not None and efc.size:
        assert np.any(np.asarray(efc) != 0), "no active constraint to recompute"
    needed = trainer.resume_leaves(state)
    leaves, treedef = jax.tree_util.tree_flatten(state)
    assert not all(needed)
    garbled = jax.tree_util.tree_unflatten(
        treedef, [_garbage(x, k) for x, k in zip(leaves, needed, strict=True)]
    )
    a, ma = trainer.run(state, 1)
    b, mb = trainer.run(garbled, 1)
    assert leaves_equal(a, b) and leaves_equal(ma, mb)


def test_a_full_checkpoint_of_before_still_resumes(tmp_path):
    """A ``state.npz`` holding every leaf (as sessions wrote before the small checkpoint)
    resumes to the uninterrupted run's state and history."""
    cfg = tiny("toy")
    straight = TrainSession(cfg, [0], checkpoint_dir=tmp_path / "a", chunk=1)
    assert straight.train()
    first = TrainSession(cfg, [0], checkpoint_dir=tmp_path / "b", chunk=1)
    assert first.train(max_updates=1) is False
    path = first.run_dir / "state.npz"
    meta = checkpoint.read_meta(path)
    del meta[checkpoint.KEPT], meta[checkpoint.TOTAL]
    checkpoint.save(path, first.state, meta)
    resumed = TrainSession(cfg, [0], checkpoint_dir=tmp_path / "b", chunk=1)
    assert resumed.train()
    assert leaves_equal(straight.state, resumed.state)
    for k in straight.history:
        np.testing.assert_array_equal(straight.history[k], resumed.history[k])


class _Killed(BaseException):
    """What a SIGKILL between two writes looks like to the test: nothing after it runs."""


@pytest.mark.parametrize("dies_in", ["history", "state"])
def test_a_run_killed_while_writing_its_checkpoint_resumes_to_the_uninterrupted_run(
    tmp_path, monkeypatch, dies_in
):
    """A process killed in the second checkpoint's history write or its state write (each
    file is atomic, the pair is not) leaves a directory that resumes to the uninterrupted
    run's state and history, bit for bit."""
    import empirics.ppo.session as session_module

    cfg = tiny("toy")
    straight = TrainSession(cfg, [0], checkpoint_dir=tmp_path / "a", chunk=1)
    assert straight.train()
    name = {"history": "replacing", "state": "save"}[dies_in]
    owner = session_module if dies_in == "history" else session_module.checkpoint
    real, calls = getattr(owner, name), []

    def dying(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise _Killed
        return real(*args, **kwargs)

    monkeypatch.setattr(owner, name, dying)
    first = TrainSession(cfg, [0], checkpoint_dir=tmp_path / "b", chunk=1)
    with pytest.raises(_Killed):
        first.train()
    monkeypatch.setattr(owner, name, real)
    resumed = TrainSession(cfg, [0], checkpoint_dir=tmp_path / "b", chunk=1)
    resumed.load_or_init()
    assert resumed.updates_done == 1
    assert resumed.train()
    assert leaves_equal(straight.state, resumed.state)
    assert set(straight.history) == set(resumed.history)
    for k in straight.history:
        np.testing.assert_array_equal(straight.history[k], resumed.history[k])


def test_a_history_behind_its_state_is_refused(tmp_path):
    """A ``history.npz`` holding fewer updates than the ``state.npz`` beside it (metrics no
    resume can recover) is refused at resume, naming both counts."""
    cfg = tiny("toy")
    first = TrainSession(cfg, [0], checkpoint_dir=tmp_path, chunk=1)
    assert first.train(max_updates=2) is False
    hist = first.run_dir / "history.npz"
    with np.load(hist) as h:
        one = {k: h[k][:, :1] for k in h.files}
    np.savez(hist, **one)
    with pytest.raises(ValueError, match="holds 1 update.*the state beside it 2"):
        TrainSession(cfg, [0], checkpoint_dir=tmp_path, chunk=1).load_or_init()


def test_a_state_missing_a_leaf_the_update_reads_is_refused(tmp_path):
    """A ``state.npz`` that leaves out a leaf the update reads (here the parameters) is
    refused at resume, naming the leaf, instead of training on a fresh one."""
    cfg = tiny("toy")
    first = TrainSession(cfg, [0], checkpoint_dir=tmp_path, chunk=1)
    assert first.train(max_updates=1) is False
    path = first.run_dir / "state.npz"
    meta = checkpoint.read_meta(path)
    del meta[checkpoint.KEPT], meta[checkpoint.TOTAL]
    named = jax.tree_util.tree_flatten_with_path(first.state)[0]
    keep = [_key_names(p)[0] != "params" for p, _ in named]
    checkpoint.save(path, first.state, meta, keep=keep)
    with pytest.raises(ValueError, match="cannot take from the template.*params"):
        TrainSession(cfg, [0], checkpoint_dir=tmp_path, chunk=1).load_or_init()


def test_a_resume_rule_that_fails_stores_every_leaf_and_training_goes_on(tmp_path, capsys):
    """Where the rule cannot be read (a JAX whose jaxprs it does not know, say), the session
    warns once on stderr and writes a full checkpoint instead of stopping the run."""
    cfg = tiny("toy")
    session = TrainSession(cfg, [0], checkpoint_dir=tmp_path, chunk=1)

    def broken(state):
        raise NotImplementedError("no such primitive")

    session.trainer = _Wrapped(session.trainer, broken)
    assert session.train(max_updates=2) is False
    meta = checkpoint.read_meta(session.run_dir / "state.npz")
    assert checkpoint.KEPT not in meta
    err = capsys.readouterr().err
    assert err.count("checkpoint stores every leaf") == 1 and "no such primitive" in err


class _Wrapped:
    """A trainer whose ``resume_leaves`` is replaced, everything else delegated."""

    def __init__(self, trainer, rule):
        self._trainer, self.resume_leaves = trainer, rule

    def __getattr__(self, name):
        return getattr(self._trainer, name)


def test_phase_seconds_charge_checkpoints_and_evaluation_outside_the_chunks(tmp_path, monkeypatch):
    """Time spent writing checkpoints and evaluating is reported by phase and kept out of
    ``train_wall_s`` (the records' ``wall_s``): with every checkpoint write and the evaluation
    slowed by a known sleep, each phase holds at least its sleeps, and the chunks, the first
    state and the checkpoints together fit within the time ``train`` took (counting a sleep
    in the chunks as well would exceed it by that sleep)."""
    import time

    cfg = tiny("toy")
    real_save, real_eval = TrainSession.save, TrainSession.evaluate

    def slow_save(self):
        time.sleep(0.25)
        return real_save(self)

    def slow_eval(self, *args, **kwargs):
        time.sleep(0.5)
        return real_eval(self, *args, **kwargs)

    monkeypatch.setattr(TrainSession, "save", slow_save)
    monkeypatch.setattr(TrainSession, "evaluate", slow_eval)
    s = TrainSession(cfg, [0], checkpoint_dir=tmp_path, chunk=1)
    assert s.phase_seconds() == {"setup": 0.0, "init": 0.0, "save": 0.0, "finish": 0.0}
    t0 = time.perf_counter()
    assert s.train()
    elapsed = time.perf_counter() - t0
    (record,) = s.finish()
    phases = s.phase_seconds()
    assert cfg.num_updates == 3 and phases["save"] >= 0.25 * 3 and phases["finish"] >= 0.5
    assert phases["init"] > 0.0 and phases["setup"] > 0.0
    assert record["wall_s"] == pytest.approx(s.train_wall_s, abs=1e-3)
    # the record's overhead: every phase up to its evaluation, the sleeps included
    assert 0.25 * 3 + 0.5 <= record["overhead_s"] <= sum(phases.values()) + 1e-3
    assert s.train_wall_s + phases["init"] + phases["save"] <= elapsed


@pytest.fixture(scope="module")
def one_and_three(tmp_path_factory):
    """The toy's three updates trained as three chunks of one and as one chunk of three."""
    d = tmp_path_factory.mktemp("chunks")
    one = TrainSession(tiny("toy"), [0, 1], checkpoint_dir=d / "a", chunk=1)
    three = TrainSession(tiny("toy"), [0, 1], checkpoint_dir=d / "b", chunk=3)
    assert one.train() and three.train()
    return one, three


def test_chunk_length_changes_nothing_but_how_often_the_state_is_written(one_and_three):
    """One chunk of three updates and three chunks of one end in the same state and history,
    bit for bit: so the chunk rule may pick any length (:func:`_chunk_size`). The session
    writes one checkpoint per chunk and counts them."""
    one, three = one_and_three
    assert leaves_equal(one.state, three.state)
    assert set(one.history) == set(three.history)
    for k in one.history:
        np.testing.assert_array_equal(one.history[k], three.history[k])
    assert one.checkpoint_seconds()["writes"] == 3 and three.checkpoint_seconds()["writes"] == 1


def test_the_evaluation_compiled_ahead_gives_the_records_compiled_at_the_end(one_and_three):
    """After the first chunk, the held-out evaluation program is compiled on a thread of its
    own while the remaining chunks train; the records it gives are those of a run that
    compiles it after its last chunk (a run of one chunk, where nothing trains beside a
    compile), value for value."""
    one, three = one_and_three
    thread, box = one._eval_ahead
    thread.join()
    assert "compiled" in box and "error" not in box and "_eval_ahead" not in three.__dict__
    keys = ("seed", "success", "return", "perplexity_eval")
    for a, b in zip(one.finish(), three.finish(), strict=True):
        assert [a[k] for k in keys] == [b[k] for k in keys]


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 5000), st.integers(1, 200))
def test_the_chunk_is_the_divisor_nearest_the_asked_length(num_updates, chunk):
    """The chunk divides the run's updates wherever a divisor lies within a factor of two of
    the asked length (then no divisor there is nearer to it); else it is the asked length,
    capped at the run's updates."""
    got = _chunk_size(num_updates, chunk)
    asked = min(chunk, num_updates)
    near = [d for d in range(1, 2 * asked + 1) if 2 * d >= asked and num_updates % d == 0]
    if not near:
        assert got == asked
        return
    assert num_updates % got == 0 and 2 * got >= asked and got <= 2 * asked
    assert all(abs(d - asked) >= abs(got - asked) for d in near)


def test_a_checkpoint_copies_only_the_leaves_it_stores_off_the_device(tmp_path, monkeypatch):
    """Saving fetches exactly the leaves the resume rule keeps, fewer than the state's, so
    the environment state that the next update recomputes is never copied to the host; the
    file lists those leaves, and the session counts the write."""
    import empirics.ppo.session as session_module

    s = TrainSession(tiny("uav_ugv"), [0], checkpoint_dir=tmp_path, chunk=1)
    s.load_or_init()
    fetched, real = [], session_module.distributed.fetch

    def counting(tree):
        fetched.append(len(jax.tree_util.tree_leaves(tree)))
        return real(tree)

    monkeypatch.setattr(session_module.distributed, "fetch", counting)
    s.save()
    keep = s.trainer.resume_leaves(s.state)
    assert fetched == [sum(keep)] and sum(keep) < len(keep)
    meta = checkpoint.read_meta(s.run_dir / "state.npz")
    assert meta[checkpoint.KEPT] == [i for i, k in enumerate(keep) if k]
    assert s.checkpoint_seconds()["writes"] == 1


def test_a_paused_run_leaves_no_evaluation_compiling(tmp_path):
    """A run paused after two of its three updates started compiling its evaluation at the
    first chunk boundary (the run was to end in this process); it returns only once that
    compilation has finished, so the process exits with no thread inside the compiler."""
    s = TrainSession(tiny("toy"), [0, 1], checkpoint_dir=tmp_path, chunk=1)
    assert s.train(max_updates=2) is False
    thread, box = s._eval_ahead
    assert not thread.is_alive() and "seconds" in box


def test_checkpoints_follow_the_clock_and_a_pause_writes_what_is_unsaved(tmp_path, one_and_three):
    """With a day between checkpoints, three chunks write one, after the last; paused after
    two, the run writes one at the pause, and a new session resumed from it ends in the
    uninterrupted run's state and history, bit for bit."""
    straight, _ = one_and_three
    whole = TrainSession(tiny("toy"), [0, 1], checkpoint_dir=tmp_path / "a", chunk=1)
    whole.save_every_s = 86_400.0
    assert whole.train() and whole.checkpoint_seconds()["writes"] == 1
    first = TrainSession(tiny("toy"), [0, 1], checkpoint_dir=tmp_path / "b", chunk=1)
    first.save_every_s = 86_400.0
    assert first.train(max_updates=2) is False and first.checkpoint_seconds()["writes"] == 1
    assert checkpoint.read_meta(first.run_dir / "state.npz")["updates_done"] == 2
    resumed = TrainSession(tiny("toy"), [0, 1], checkpoint_dir=tmp_path / "b", chunk=1)
    assert resumed.train()
    assert leaves_equal(straight.state, resumed.state)
    for k in straight.history:
        np.testing.assert_array_equal(straight.history[k], resumed.history[k])
