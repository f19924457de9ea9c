"""The rollout producer: self-play data against the trainer's own evaluation path, cross-play
identities (identity map = self-play; a planted relabeling undone exactly), per-context
delivery, the symbol -> message maps of every channel, checkpoint loading.

Parameters are freshly initialised on the toy arena (RIAL channel, 16 hidden units) with the
receiver's mean head amplified, so actions saturate, several symbols are used and some
episodes succeed; comparisons are made on whole trajectories (receiver actions, returns),
not only on success.
"""

from __future__ import annotations

import dataclasses
import doctest
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import empirics.analysis.producer as producer
from empirics.analysis.producer import (
    CheckpointProducer,
    FeatureConfig,
    default_edges,
    episode_keys,
    planar_features,
    run_and_save,
    stream_key,
    symbol_message,
    validate_perms,
)
from empirics.analysis.rollouts import crossplay_path, load_crossplay, load_selfplay, selfplay_dir
from empirics.analysis.semantics import CANDIDATES, decoders, semantics_table
from empirics.arenas.base import MESSAGE_SLOTS
from empirics.arenas.toy import SECTOR_ANGLES
from empirics.channels import registry
from empirics.channels.base import ChannelContext
from empirics.ppo import checkpoint
from empirics.ppo.train import TrainConfig, Trainer, seed_keys
from theory.protocol import time_contexts

E = 16
K = 4
SEEDS = (2, 0)  # 2: several symbols, some successes; 0: a partner
PLANTED = 99  # seed 2's agents with the receiver's message input permuted by PI
PI = np.array([2, 0, 3, 1])
CFG = TrainConfig(
    arena="toy",
    condition="rial",
    num_envs=8,
    rollout_len=4,
    update_epochs=1,
    num_minibatches=2,
    hidden=(16,),
    eval_episodes=E,
    total_steps=128,
)


def _params(trainer: Trainer, seed: int, gain: float = 100.0):
    p = trainer.init_params(jax.random.PRNGKey(seed))
    head = p["receiver"]["actor"]["params"]["Dense_0"]
    head["kernel"] = head["kernel"] * gain
    return p


def _planted(params, pi: np.ndarray):
    """The same agents, but the receiver reads message slot ``pi[k]`` where it read ``k``:
    its first-layer rows for the message slots satisfy ``W'[slot pi[k]] = W[slot k]``."""
    out = jax.tree.map(lambda x: x, params)
    dense = out["receiver"]["actor"]["params"]["MLP_0"]["Dense_0"]
    w = np.asarray(dense["kernel"]).copy()
    first = w.shape[0] - MESSAGE_SLOTS
    new = w.copy()
    for k, m in enumerate(pi):
        new[first + m] = w[first + k]
    dense["kernel"] = jnp.asarray(new)
    return out


@pytest.fixture(scope="module")
def setup():
    trainer = Trainer.for_config(CFG)
    params = {s: _params(trainer, s) for s in SEEDS}
    params[PLANTED] = _planted(params[2], PI)
    return trainer, params, CheckpointProducer(CFG, params)


#: float32 rounding allowed where a permutation reorders a sum (observed: 1.2e-7)
ROUNDING = 1e-5


def _max_gap(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def _ident() -> np.ndarray:
    return np.tile(np.arange(K), (4, 1))


def _reference(trainer: Trainer, params, key):
    """Greedy evaluation through the trainer's own batched code path (``Trainer._act``):
    per-episode lists of transmitted symbols on live steps, and per-episode success."""
    a = trainer.arena
    k_reset, k_loop = jax.random.split(key)
    st = jax.vmap(a.reset)(jax.random.split(k_reset, E))
    finished = np.zeros(E, bool)
    success = np.zeros(E, bool)
    symbols = [[] for _ in range(E)]
    hidden = np.asarray(st.info["hidden"])

    @jax.jit
    def one(st, k):
        act = trainer._act(params, st, k, False)
        return act.out.symbol, jax.vmap(a.step)(st, {a.sender: act.act_s, a.receiver: act.act_r})

    for k in jax.random.split(k_loop, a.horizon + 1):
        symbol, nxt = one(st, k)
        live = ~finished
        for e in np.flatnonzero(live):
            symbols[e].append(int(symbol[e]))
        done = np.asarray(nxt.done)
        success |= live & done & (np.asarray(nxt.metrics["success"]) > 0.5)
        finished |= done
        st = nxt
    return symbols, success.astype(float), hidden


def test_run_crossplay_drives_the_producer(setup, tmp_path):
    """run_crossplay (the analysis side) runs end to end against the producer and the results
    are saved where the report reads them: every run pair has eval-episode success, and the
    diagonal of map 'none' is self-play on the eval stream."""
    _, _, prod = setup
    assert (prod.n_contexts, prod.n_messages, prod.horizon, prod.edges) == (4, K, 16, (4, 8, 12))
    assert prod.seeds == (0, 2, PLANTED)
    paths, xpath = run_and_save(
        prod, [2, 0], spec="t", condition="rial", fit_episodes=E, eval_episodes=E, root=tmp_path
    )
    rollouts = load_selfplay(selfplay_dir("t", "toy", "rial", tmp_path))
    out = load_crossplay(xpath)
    assert len(paths) == 2 and [r.seed for r in rollouts] == [0, 2] and out.seeds == (0, 2)
    np.testing.assert_array_equal(rollouts[1].message, prod.selfplay(2, E).message)
    none = out.panel("none")
    assert none[1, 1] == pytest.approx(prod.selfplay(2, E, stream="eval").success.mean())
    assert np.all(out.episodes[:, 0, 1] == E) and np.all(out.episodes[1:, 0, 0] == 0)
    assert np.all(np.isfinite(out.success[:, 0, 1]))


def test_selfplay_shapes_and_codes_match_the_trainer(setup):
    """Self-play rows are the live steps of every episode in order; the codes, hidden values
    and successes equal those of the trainer's own greedy evaluation on the same keys (its
    Trainer.evaluate_one success too); contexts are theory.protocol.time_contexts cells;
    the features are shaped per row and exact where the toy geometry fixes them."""
    trainer, params, prod = setup
    eval_key = jax.random.PRNGKey(123)
    r = prod.selfplay(2, E, key=eval_key)
    symbols, success, hidden = _reference(trainer, params[2], eval_key)
    assert r.success.shape == (E,)
    np.testing.assert_array_equal(r.success, success)
    assert 0 < r.success.mean() < 1
    ev = trainer.evaluate_one(params[2], eval_key)
    assert float(ev["success"]) == pytest.approx(r.success.mean())
    lengths = np.array([len(s) for s in symbols])
    assert r.n_steps == lengths.sum()
    np.testing.assert_array_equal(r.episode, np.repeat(np.arange(E), lengths))
    np.testing.assert_array_equal(r.step, np.concatenate([np.arange(n) for n in lengths]))
    np.testing.assert_array_equal(r.message, np.concatenate(symbols))
    assert len(np.unique(r.message)) >= 3
    np.testing.assert_array_equal(r.private, np.repeat(hidden, lengths))
    np.testing.assert_array_equal(r.context, time_contexts(r.step, (4, 8, 12)))
    assert set(r.features) == {"bearing", "range", "aligned"}
    for v in r.features.values():
        assert v.shape == (r.n_steps,)
    first = r.step == 0
    np.testing.assert_allclose(r.features["range"][first], 1.0, atol=1e-6)
    want = (SECTOR_ANGLES[r.private[first]] + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(r.features["bearing"][first], want, atol=1e-5)


def test_semantics_consumes_the_rollouts(setup):
    """The code-semantics table and decoders run on the producer's rollouts and report every
    candidate with a lift in [0, 1]."""
    _, _, prod = setup
    rollouts = [prod.selfplay(s, E) for s in (2, 0, PLANTED)]
    rows = semantics_table(rollouts, n_boot=50, n_perm=20)
    assert [row.candidate for row in rows] == list(CANDIDATES)
    assert all(0.0 <= row.lift <= 1.0 for row in rows)
    decoders(rollouts)


def test_docstring_examples():
    """The module's docstring examples give the stated output."""
    result = doctest.testmod(producer, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_streams_are_distinct_and_reproducible(setup):
    """The fit and eval streams are different episodes; a stream is deterministic."""
    _, _, prod = setup
    a, b = prod.selfplay(2, E), prod.selfplay(2, E, stream="eval")
    assert not np.array_equal(a.private[a.step == 0], b.private[b.step == 0])
    again = prod.selfplay(2, E)
    np.testing.assert_array_equal(a.message, again.message)
    np.testing.assert_array_equal(a.features["bearing"], again.features["bearing"])
    with pytest.raises(ValueError, match="stream"):
        prod.selfplay(2, E, stream="train")


def test_crossplay_of_a_seed_with_itself_is_selfplay(setup):
    """Sender and receiver of one seed under the identity: the per-episode success equals
    self-play's on the same (eval) episodes, and so do the receiver's actions and returns
    (the receiver reads the message its own channel maps the symbol to)."""
    _, _, prod = setup
    s = prod.crossplay(2, 2, _ident(), E)
    np.testing.assert_array_equal(s, prod.selfplay(2, E, stream="eval").success)
    t_self = prod.trace([2], [2], None, E)
    t_x = prod.trace([2], [2], _ident()[None], E)
    np.testing.assert_array_equal(t_x.action_r, t_self.action_r)
    np.testing.assert_array_equal(t_x.ret, t_self.ret)
    other = prod.crossplay(2, 0, _ident(), E)
    assert other.shape == (E,)


def test_planted_relabeling_is_undone_exactly(setup):
    """A receiver whose message input is permuted (it reads slot PI[k] where seed 2's read k),
    paired with seed 2's sender under perms = PI in every context, reproduces seed 2's
    self-play: the same successes, and actions and returns equal up to float rounding (the
    permuted weight rows are summed in another order, which moves the last bit of float32 on
    some CPUs); under the identity the actions differ by far more (the test can fail)."""
    _, _, prod = setup
    perms = np.tile(PI, (4, 1))
    t_self = prod.trace([2], [2], None, E)
    t_planted = prod.trace([2], [PLANTED], perms[None], E)
    np.testing.assert_allclose(t_planted.action_r, t_self.action_r, rtol=0, atol=ROUNDING)
    np.testing.assert_array_equal(t_planted.success, t_self.success)
    np.testing.assert_allclose(t_planted.ret, t_self.ret, rtol=0, atol=ROUNDING)
    np.testing.assert_array_equal(prod.crossplay(2, PLANTED, perms, E), t_self.success[0])
    t_wrong = prod.trace([2], [PLANTED], _ident()[None], E)
    assert _max_gap(t_wrong.action_r, t_self.action_r) > 1000 * ROUNDING
    inv = np.argsort(PI)
    t_back = prod.trace([PLANTED], [2], np.tile(inv, (4, 1))[None], E)
    # the sender is unchanged, so relabeling on its side cannot undo the receiver's permutation
    assert _max_gap(t_back.action_r, t_self.action_r) > 1000 * ROUNDING


def test_per_context_relabeling_is_indexed_by_the_step_cell(setup):
    """With a different permutation in every cell, the receiver reads perms[cell, symbol]
    at every live step, the cell being the step's time cell."""
    _, _, prod = setup
    rng = np.random.default_rng(0)
    perms = np.stack([rng.permutation(K) for _ in range(4)])
    perms[1] = (perms[0] + 1) % K  # rows certainly differ
    tr = jax.tree.map(lambda x: np.asarray(x)[0], prod.trace([2], [0], perms[None], E))
    live = tr.live
    cells = time_contexts(tr.step[live], prod.edges)
    np.testing.assert_array_equal(tr.context[live], cells)
    np.testing.assert_array_equal(tr.delivered[live], perms[cells, tr.symbol[live]])
    assert len(np.unique(cells)) >= 2


def test_crossplay_pairs_matches_single_pairs(setup):
    """The pair-batched program, whole or in padded chunks, gives each pair the success its
    own call gives."""
    _, _, prod = setup
    perms = np.stack([_ident(), np.tile(PI, (4, 1))])
    batch = prod.crossplay_pairs([(2, 0), (2, PLANTED)], perms, E)
    np.testing.assert_array_equal(batch[0], prod.crossplay(2, 0, perms[0], E))
    np.testing.assert_array_equal(batch[1], prod.crossplay(2, PLANTED, perms[1], E))
    three = prod.crossplay_pairs(
        [(2, 0), (2, PLANTED), (0, 2)], np.stack([*perms, _ident()]), E, chunk=2
    )
    np.testing.assert_array_equal(three[:2], batch)
    np.testing.assert_array_equal(three[2], prod.crossplay(0, 2, _ident(), E))


def test_bad_input_is_refused(setup):
    """Malformed perms, unknown seeds, no episodes and symbol-less channels raise."""
    _, params, prod = setup
    with pytest.raises(ValueError, match="shape"):
        prod.crossplay(2, 0, np.arange(K), E)
    bad = _ident()
    bad[2] = [0, 0, 1, 2]
    with pytest.raises(ValueError, match="row 2"):
        prod.crossplay(2, 0, bad, E)
    with pytest.raises(TypeError, match="integers"):
        validate_perms(_ident().astype(float), 4, K)
    with pytest.raises(KeyError, match="seed 5"):
        prod.crossplay(2, 5, _ident(), E)
    with pytest.raises(ValueError, match="episodes"):
        prod.selfplay(2, 0)
    with pytest.raises(ValueError, match="no discrete symbols"):
        CheckpointProducer(dataclasses.replace(CFG, condition="oracle"), params)
    with pytest.raises(ValueError, match="time cells"):
        default_edges(3, 4)


def test_from_run_dir_loads_session_checkpoints(setup, tmp_path):
    """Per-seed files in TrainSession.finish's layout load into the same rollouts."""
    _, params, prod = setup
    for s in SEEDS:
        agents = {"sender": params[s]["sender"], "receiver": params[s]["receiver"]}
        checkpoint.save(tmp_path / f"final_seed{s}.npz", agents, {"seed": s})
        checkpoint.save(tmp_path / f"channel_seed{s}.npz", params[s]["channel"], {"seed": s})
    loaded = CheckpointProducer.from_run_dir(CFG, tmp_path, SEEDS)
    a, b = loaded.selfplay(2, E), prod.selfplay(2, E)
    np.testing.assert_array_equal(a.message, b.message)
    np.testing.assert_array_equal(a.success, b.success)
    with pytest.raises(FileNotFoundError):
        CheckpointProducer.from_run_dir(CFG, tmp_path, [7])


#: one channel per branch of symbol_message in the default suite; the rest behind `slow`
FAST_CHANNELS = ("vq_k4", "dru_b2", "silence", "rial", "cat_k4", "engineered", "ae_grounding")
ALL_CHANNELS = [
    n if n in FAST_CHANNELS else pytest.param(n, marks=pytest.mark.slow)
    for n in registry.names()
    if n != "oracle"
]


@pytest.mark.parametrize("name", ALL_CHANNELS)
def test_symbol_message_is_what_the_channel_sends(name):
    """For every channel with symbols, the message symbol_message gives for the symbol a
    channel emitted (evaluation mode) equals the message it emitted."""
    ch = registry.load(name)
    key = jax.random.PRNGKey(1)
    params = ch.init(key, 13)
    heads = 3.0 * jax.random.normal(jax.random.PRNGKey(2), (32, MESSAGE_SLOTS))
    ctx = ChannelContext(
        scripted_symbol=jnp.arange(32, dtype=jnp.int32) % 4,
        oracle=jnp.zeros((32, MESSAGE_SLOTS)),
        sender_obs=jnp.zeros((32, 13)),
    )
    keys = jax.random.split(key, 32)
    out = jax.vmap(lambda h, c, k: ch.encode(params, h, c, k, False))(heads, ctx, keys)
    msg = jax.vmap(lambda s: symbol_message(ch, params, s))(out.symbol)
    np.testing.assert_array_equal(np.asarray(msg), np.asarray(out.message))


def test_planar_features_geometry():
    """Bearing is signed counter-clockwise from the heading and wrapped to [-pi, pi); at rest
    the heading is the world x axis and the vehicle is never aligned."""
    cfg = FeatureConfig()
    z = jnp.zeros(2)
    right = planar_features(z, jnp.array([0.0, 1.0]), jnp.array([1.0, 0.0]), cfg)
    assert float(right["bearing"]) == pytest.approx(-math.pi / 2, abs=1e-6)
    behind = planar_features(z, jnp.array([1.0, 0.0]), jnp.array([-1.0, -1e-4]), cfg)
    assert -math.pi <= float(behind["bearing"]) < math.pi
    ahead = planar_features(z, jnp.array([1.0, 0.1]), jnp.array([3.0, 0.0]), cfg)
    assert float(ahead["aligned"]) == 1.0 and float(ahead["range"]) == pytest.approx(3.0)
    rest = planar_features(z, jnp.zeros(2), jnp.array([3.0, 0.0]), cfg)
    assert float(rest["aligned"]) == 0.0 and float(rest["bearing"]) == 0.0


def test_episode_keys_layout():
    """Reset keys and channel keys have the evaluation's shapes and differ by stream."""
    reset, chan = episode_keys(stream_key(0, "fit"), 5, 7)
    assert reset.shape == (5, 2) and chan.shape == (7, 5, 2)
    other, _ = episode_keys(stream_key(0, "eval"), 5, 7)
    assert not np.array_equal(np.asarray(reset), np.asarray(other))


@pytest.mark.slow
def test_uav_ugv_rollouts_and_crossplay():
    """On the paper's cross-play arena (MJX, CPU; 2 episodes, tiny nets): self-play rows,
    finite features with range = |goal| at step 0, and crossplay(identity) = self-play."""
    cfg = TrainConfig(
        arena="uav_ugv",
        condition="vq_k4",
        num_envs=2,
        rollout_len=2,
        update_epochs=1,
        num_minibatches=1,
        hidden=(8,),
        eval_episodes=2,
        total_steps=4,
    )
    trainer = Trainer.for_config(cfg)
    params = {s: trainer.init_params(jax.random.PRNGKey(s)) for s in (0, 1)}
    prod = CheckpointProducer(cfg, params)
    assert prod.edges == (40, 80, 120)
    r = prod.selfplay(0, 2)
    assert r.n_steps == 2 * 160  # fresh nets do not reach the goal
    assert set(r.features) == {"bearing", "range", "aligned"}
    for v in r.features.values():
        assert np.all(np.isfinite(v))
    reset, _ = episode_keys(stream_key(prod.episode_seed, "fit"), 2, 160)
    goals = np.stack([np.asarray(trainer.arena.reset(k).info["goal"]) for k in reset])
    np.testing.assert_allclose(
        r.features["range"][r.step == 0], np.linalg.norm(goals, axis=1), rtol=1e-5
    )
    np.testing.assert_array_equal(
        prod.crossplay(0, 0, np.tile(np.arange(4), (4, 1)), 2),
        prod.selfplay(0, 2, stream="eval").success,
    )


@pytest.mark.slow
def test_from_state_reproduces_trainer_evaluate():
    """A producer built from a batched training state, rolled out on each seed's own
    eval_key, gives exactly the success Trainer.evaluate reports for that seed."""
    trainer = Trainer.for_config(CFG)
    state = trainer.init(seed_keys([3, 4]))
    state, _ = trainer.run(state, 2)
    ev = trainer.evaluate(state)
    prod = CheckpointProducer.from_state(CFG, state, [3, 4])
    for i, s in enumerate((3, 4)):
        r = prod.selfplay(s, E, key=state.eval_key[i])
        assert r.success.mean() == pytest.approx(float(ev["success"][i]))
    with pytest.raises(ValueError, match="seeds"):
        CheckpointProducer.from_state(CFG, state, [3])


class _PairByPair:
    """The producer without ``crossplay_pairs``: run_crossplay must fall back to the loop."""

    def __init__(self, producer):
        self._p = producer

    def selfplay(self, seed, episodes):
        return self._p.selfplay(seed, episodes)

    def crossplay(self, i, j, perms, episodes):
        return self._p.crossplay(i, j, perms, episodes)


def test_batched_crossplay_equals_the_pair_by_pair_loop(setup):
    """run_crossplay's batched path (pairs in chunks of 2, the last one padded) gives the
    very outcomes of one crossplay call per pair, under every map; progress is reported after
    the self-play and after every batch."""
    from empirics.analysis.crossplay import MAPS, run_crossplay

    _, _, prod = setup
    seeds = [2, 0, PLANTED]
    lines: list[str] = []
    _, _, batched = run_crossplay(
        prod, seeds, fit_episodes=E, eval_episodes=E, pair_chunk=4, progress=lines.append
    )
    # "none" scores 9 cells (self-play included) in batches of 4, 4, 1; the others 6 in 4, 2
    assert lines[0].startswith("self-play: 3 seeds")
    assert len(lines) == 1 + 3 + 2 * (len(MAPS) - 1)
    assert lines[3].startswith("map none: 9/9 pairs") and lines[-1].endswith(" s)")
    _, _, looped = run_crossplay(_PairByPair(prod), seeds, fit_episodes=E, eval_episodes=E)
    np.testing.assert_array_equal(batched.episodes, looped.episodes)
    np.testing.assert_array_equal(batched.success, looped.success)
    assert np.isfinite(batched.success[0]).all() and np.isnan(batched.success[1, 0, 0])


def test_crossplay_cli_refuses_a_run_without_final_checkpoints(tmp_path, capsys):
    """`ratebound crossplay --run-dir` on a directory without final checkpoints exits 2 and
    names the missing file, before any program is built."""
    import argparse

    from empirics.analysis import crossplay_commands

    xp = argparse.ArgumentParser()
    crossplay_commands.configure_cli(xp)
    (tmp_path / "empty").mkdir()
    assert crossplay_commands.run_cli(xp.parse_args(["--run-dir", str(tmp_path / "empty")])) == 2
    assert "final_seed" in capsys.readouterr().err


@pytest.mark.slow  # trains and cross-plays a toy run (about 30 s on 2 cores); the producer's
# parts are in the default suite (run_crossplay, from_run_dir and the refusal above)
def test_crossplay_cli_writes_what_the_report_reads(tmp_path, capsys, monkeypatch):
    """`ratebound crossplay --run-dir` on a finished toy run reads the configuration from the
    checkpoints and writes one self-play file per seed and the cross-play outcomes; a run
    directory without final checkpoints is a clear error. Training and cross-play each pass
    their largest program (seeds x environments; a padded chunk of pairs x episodes) to the
    CPU-hang guard."""
    import argparse

    from empirics import host_cores
    from empirics.analysis import crossplay_commands
    from empirics.ppo import commands as train_commands

    guarded = []
    monkeypatch.setattr(host_cores, "avoid_cpu_hang", lambda *a: guarded.append(a))

    parser = argparse.ArgumentParser()
    train_commands.configure_cli(parser)
    argv = [
        "--arena", "toy", "--condition", "vq_k4", "--seeds", "2", "--steps", "128",
        "--num-envs", "8", "--rollout-len", "4", "--epochs", "1", "--minibatches", "2",
        "--hidden", "16", "--eval-episodes", "8", "--checkpoint-every", "4",
        "--checkpoint-dir", str(tmp_path / "ck"), "--no-ledger", "--spec", "cli",
    ]  # fmt: skip
    assert train_commands.run_cli(parser.parse_args(argv)) == 0
    (run_dir,) = list((tmp_path / "ck").iterdir())
    xp = argparse.ArgumentParser()
    crossplay_commands.configure_cli(xp)
    results = tmp_path / "results"
    args = ["--run-dir", str(run_dir), "--fit-episodes", "8", "--eval-episodes", "8"]
    assert crossplay_commands.run_cli(xp.parse_args(args + ["--results", str(results)])) == 0
    rollouts = load_selfplay(selfplay_dir("cli", "toy", "vq_k4", results))
    out = load_crossplay(crossplay_path("cli", "toy", "vq_k4", results))
    assert [r.seed for r in rollouts] == [0, 1] and out.seeds == (0, 1)
    assert np.all(out.episodes[:, 0, 1] == 8)
    assert guarded == [("train", "toy", 2 * 8, False), ("crossplay", "toy", 64 * 8, False)]
    (tmp_path / "empty").mkdir()
    assert crossplay_commands.run_cli(xp.parse_args(["--run-dir", str(tmp_path / "empty")])) == 2
    assert "final_seed" in capsys.readouterr().err
