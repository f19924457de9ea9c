"""The trainer on the toy signalling arena: end-to-end runs, determinism, checkpoint-resume
equality, warm start, the CLI."""

from __future__ import annotations

import argparse
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics.experiments.ledger import Ledger
from empirics.ppo import checkpoint
from empirics.ppo import commands as train_commands
from empirics.ppo.session import TrainSession
from empirics.ppo.train import ProgramLayout, TrainConfig, Trainer, make_train, seed_keys

TINY = dict(
    arena="toy",
    num_envs=8,
    rollout_len=4,
    update_epochs=1,
    num_minibatches=2,
    hidden=(16,),
    eval_episodes=8,
    total_steps=8 * 4 * 4,
)

FAST_CHANNELS = ["vq_k4", "rial"]
SLOW_CHANNELS = [
    "engineered",
    "silence",
    "oracle",
    "vq_k2",
    "vq_k8",
    "vq_k16",
    "cat_k4",
    "dru_b2",
    "stdru_b2",
    "eccles",
    "ae_grounding",
    "ib_vq",
]


def tiny(condition: str = "vq_k4", **kw) -> TrainConfig:
    return TrainConfig(condition=condition, **{**TINY, **kw})


def leaves_equal(a, b) -> bool:
    la, lb = jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)
    return len(la) == len(lb) and all(
        np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(la, lb)
    )


def _end_to_end(condition: str):
    cfg = tiny(condition)
    trainer = Trainer.for_config(cfg)
    state0 = trainer.init(seed_keys([0, 1]))
    state, metrics = trainer.run(state0, cfg.num_updates)
    ev = trainer.evaluate(state)
    assert int(state.update[0]) == cfg.num_updates
    for name, value in metrics.items():
        assert value.shape == (2, cfg.num_updates), name
        assert bool(jnp.all(jnp.isfinite(value))), name
    assert ev["success"].shape == (2,)
    assert bool(jnp.all((ev["success"] >= 0) & (ev["success"] <= 1)))
    assert float(ev["finished"].min()) == 1.0
    assert not leaves_equal(state0.params["receiver"], state.params["receiver"])
    if trainer.channel.alphabet is not None:
        ppl = metrics["channel/perplexity"]
        assert bool(jnp.all((ppl >= 1 - 1e-4) & (ppl <= trainer.channel.alphabet + 1e-4)))


@pytest.mark.parametrize("condition", FAST_CHANNELS)
def test_end_to_end_tiny_run(condition):
    """A tiny run trains, every metric is finite, evaluation finishes every held-out episode
    and reports success in [0, 1], perplexity lies in [1, K]."""
    _end_to_end(condition)


@pytest.mark.slow
@pytest.mark.parametrize("condition", SLOW_CHANNELS)
def test_end_to_end_tiny_run_other_channels(condition):
    """As above, for every remaining channel."""
    _end_to_end(condition)


@pytest.mark.slow
def test_mappo_centralised_critic_runs():
    """MAPPO: the critics read the joint observation and training runs end to end."""
    cfg = tiny("vq_k4", critic="mappo")
    trainer = Trainer.for_config(cfg)
    state = trainer.init(seed_keys([0]))
    kernel = jax.tree_util.tree_leaves(state.params["sender"]["critic"])
    assert any(x.shape[-2:] == (trainer.obs_size_s + trainer.obs_size_r, 16) for x in kernel)
    state, metrics = trainer.run(state, cfg.num_updates)
    assert bool(jnp.isfinite(metrics["loss/total"]).all())


def test_determinism_by_seed():
    """The same seed gives bit-identical training; another seed gives a different run."""
    cfg = tiny()
    trainer = Trainer.for_config(cfg)
    a, _ = trainer.run(trainer.init(seed_keys([3, 4])), 2)
    b, _ = trainer.run(trainer.init(seed_keys([3, 4])), 2)
    assert leaves_equal(a, b)
    p0 = jax.tree.map(lambda x: x[0], a.params)
    p1 = jax.tree.map(lambda x: x[1], a.params)
    assert not leaves_equal(p0, p1)


@pytest.mark.parametrize(
    "text",
    [
        "4:2:flat",
        pytest.param("4:2", marks=pytest.mark.slow),
        pytest.param("1:1:flat", marks=pytest.mark.slow),
    ],
)
def test_program_layouts_compute_the_same_update(text):
    """Unrolled scans (``4`` unrolls the whole tiny rollout) and a flattened optimiser change
    the program's layout, not its arithmetic: parameters, environment state, keys, update
    counter and losses after two updates match the plain layout's to float32 rounding (the
    optimiser state is not compared: its tree differs under a flat optimiser)."""
    cfg = tiny()
    keys = seed_keys([0, 1])
    plain = Trainer(cfg)
    other = Trainer(cfg, layout=ProgramLayout.parse(text))
    a, ma = plain.run(plain.init(keys), 2)
    b, mb = other.run(other.init(keys), 2)
    for part in ("params", "env_state", "key", "update"):
        for x, y in zip(
            jax.tree_util.tree_leaves(getattr(a, part)), jax.tree_util.tree_leaves(getattr(b, part))
        ):
            np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(ma["loss/total"], mb["loss/total"], rtol=1e-5, atol=1e-6)


def test_default_layout_is_chosen_per_arena():
    """The uncoupled arena (cheap physics) runs unrolled with a flat optimiser by default;
    every other arena, and a session that names no layout, runs the plain layout."""
    assert ProgramLayout.default_for("uav_ugv") == ProgramLayout.parse("4:4:flat")
    for arena in ("bimanual", "bihumanoid", "toy"):
        assert ProgramLayout.default_for(arena) == ProgramLayout()
    assert Trainer.for_config(tiny()).layout == ProgramLayout()


def test_program_layout_refuses_bad_text():
    """A malformed layout is refused with the text it was given."""
    for bad in ("4", "a:1", "1:1:fast", "0:1"):
        with pytest.raises(ValueError, match="layout|unroll"):
            ProgramLayout.parse(bad)
    assert ProgramLayout.parse("8:4:flat").label == "8:4:flat"


def test_checkpoint_resume_equals_uninterrupted(tmp_path):
    """Stopping after one chunk, writing the full state, and resuming in a new session
    gives exactly (bit for bit) the state, metrics and records of an uninterrupted run."""
    cfg = tiny()
    straight = TrainSession(cfg, [0, 1], checkpoint_dir=tmp_path / "a", chunk=2)
    assert straight.train()
    first = TrainSession(cfg, [0, 1], checkpoint_dir=tmp_path / "b", chunk=2)
    assert first.train(max_updates=2) is False
    assert first.updates_done == 2 and (first.run_dir / "state.npz").exists()
    resumed = TrainSession(cfg, [0, 1], checkpoint_dir=tmp_path / "b", chunk=2)
    resumed.load_or_init()
    assert resumed.updates_done == 2
    assert resumed.train()
    assert leaves_equal(straight.state, resumed.state)
    for k in straight.history:
        np.testing.assert_array_equal(straight.history[k], resumed.history[k])
    ra, rb = straight.finish(), resumed.finish()
    for x, y in zip(ra, rb):
        assert x["success"] == y["success"] and x["return"] == y["return"]
        assert x["perplexity_curve"] == y["perplexity_curve"]


@pytest.mark.slow  # ~20 s on the CI's CPU; the default suite keeps to ~10 min
def test_checkpoint_resumes_only_under_its_own_layout(tmp_path):
    """A paused run's checkpoint names its program layout; resuming it under another layout
    (whose optimiser state has another tree) is refused with the layout to use, and the
    records say which layout produced them."""
    cfg = tiny()
    first = TrainSession(cfg, [0], checkpoint_dir=tmp_path, chunk=2)
    assert first.train(max_updates=2) is False
    flat = ProgramLayout.parse("1:1:flat")
    other = TrainSession(cfg, [0], checkpoint_dir=tmp_path, chunk=2, layout=flat)
    with pytest.raises(ValueError, match="resume with --layout 1:1"):
        other.load_or_init()
    same = TrainSession(cfg, [0], checkpoint_dir=tmp_path, chunk=2)
    assert same.train()
    assert [r["layout"] for r in same.finish()] == ["1:1"]


def test_checkpoint_refuses_a_different_structure(tmp_path):
    """A checkpoint restored into a template of another shape is refused, naming the leaf."""
    path = checkpoint.save(tmp_path / "x.npz", {"a": jnp.zeros(3)}, {"n": 1})
    tree, meta = checkpoint.load(path, {"a": jnp.ones(3)})
    assert meta == {"n": 1} and np.array_equal(tree["a"], np.zeros(3))
    with pytest.raises(ValueError, match="leaf 0"):
        checkpoint.load(path, {"a": jnp.ones(4)})
    with pytest.raises(ValueError, match="leaves"):
        checkpoint.load(path, {"a": jnp.ones(3), "b": jnp.ones(1)})


def test_warm_start_loads_engineered_agents_and_reinitialises_codebook(tmp_path):
    """An engineered run's final agent parameters load into a vq_k4 run unchanged: the agent
    trees are identical by construction (same structure, shapes, dtypes) for every
    condition, the loaded leaves equal the source's, the codebook is the fresh one of the
    learned run's key and the optimiser state starts at zero."""
    eng = Trainer.for_config(tiny("engineered"))
    vq = Trainer.for_config(tiny("vq_k4"))
    key = jax.random.PRNGKey(11)
    pe, pv = eng.init_params(key), vq.init_params(key)
    agents_e = {"sender": pe["sender"], "receiver": pe["receiver"]}
    agents_v = {"sender": pv["sender"], "receiver": pv["receiver"]}
    assert jax.tree_util.tree_structure(agents_e) == jax.tree_util.tree_structure(agents_v)
    assert jax.tree.map(lambda x: (x.shape, x.dtype), agents_e) == jax.tree.map(
        lambda x: (x.shape, x.dtype), agents_v
    )
    src = tmp_path / "engineered_run"
    trained = jax.tree.map(lambda x: x + 0.5, agents_e)  # stands for trained parameters
    for seed in (0, 1):
        checkpoint.save(src / f"final_seed{seed}.npz", trained, {"seed": seed})
    warm = TrainSession(tiny("vq_k4"), [0, 1], checkpoint_dir=tmp_path / "w", warm_start=src)
    cold = TrainSession(tiny("vq_k4"), [0, 1], checkpoint_dir=tmp_path / "c")
    warm.load_or_init()
    cold.load_or_init()
    for i in (0, 1):
        got = jax.tree.map(lambda x, i=i: x[i], warm.state.params)
        assert leaves_equal({"sender": got["sender"], "receiver": got["receiver"]}, trained)
    assert leaves_equal(warm.state.params["channel"], cold.state.params["channel"])
    assert jax.tree_util.tree_structure(warm.state) == jax.tree_util.tree_structure(cold.state)
    assert all(
        float(jnp.abs(x).sum()) == 0.0
        for x in jax.tree_util.tree_leaves(warm.state.opt_state)
        if jnp.issubdtype(x.dtype, jnp.floating)
    )
    assert warm.config_hash != cold.config_hash
    nan = jax.tree.map(lambda x: x * jnp.nan, agents_e)
    checkpoint.save(src / "final_seed1.npz", nan, {"seed": 1})
    poisoned = TrainSession(tiny("vq_k4"), [0, 1], checkpoint_dir=tmp_path / "p", warm_start=src)
    with pytest.raises(ValueError, match="final_seed1.npz holds non-finite parameters"):
        poisoned.load_or_init()


def _paths(tree):
    return {
        tuple(str(getattr(k, "key", k)) for k in path): leaf
        for path, leaf in jax.tree_util.tree_leaves_with_path(tree)
    }


@pytest.mark.parametrize(
    "fresh, fresh_leaf",
    [
        (("log_std",), lambda path: path[-1] == "log_std"),
        (("critics",), lambda path: "critic" in path),
        (("sender",), lambda path: path[0] == "sender"),
        (("critics", "log_std"), lambda path: "critic" in path or path[-1] == "log_std"),
    ],
)
def test_warm_fresh_takes_the_named_parts_from_the_cold_start(tmp_path, fresh, fresh_leaf):
    """With ``warm_fresh`` a warm start's named parts equal the cold start of the same seed
    leaf for leaf and every other agent leaf equals the source; at least one leaf of each
    kind exists, so neither half of the claim is empty. The hash records the parts."""
    eng = Trainer.for_config(tiny("engineered"))
    base = eng.init_params(jax.random.PRNGKey(3))
    trained = jax.tree.map(
        lambda x: x + 0.5, {"sender": base["sender"], "receiver": base["receiver"]}
    )
    src = tmp_path / "engineered_run"
    for seed in (0, 1):
        checkpoint.save(src / f"final_seed{seed}.npz", trained, {"seed": seed})
    kw = dict(warm_start=src, checkpoint_dir=tmp_path)
    mixed = TrainSession(tiny("vq_k4"), [0, 1], warm_fresh=fresh, **kw)
    plain = TrainSession(tiny("vq_k4"), [0, 1], **kw)
    cold = TrainSession(tiny("vq_k4"), [0, 1], checkpoint_dir=tmp_path / "c")
    for s in (mixed, cold):
        s.load_or_init()
    kinds = set()
    for i in (0, 1):
        got = _paths(jax.tree.map(lambda x, i=i: x[i], mixed.state.params))
        ref_cold = _paths(jax.tree.map(lambda x, i=i: x[i], cold.state.params))
        ref_warm = _paths({"sender": trained["sender"], "receiver": trained["receiver"]})
        for path, leaf in got.items():
            if path[0] == "channel":
                continue
            want = ref_cold[path] if fresh_leaf(path) else ref_warm[path]
            kinds.add(fresh_leaf(path))
            np.testing.assert_array_equal(np.asarray(leaf), np.asarray(want), err_msg=str(path))
    assert kinds == {True, False}
    assert mixed.config_hash != plain.config_hash
    assert mixed._meta()["warm_fresh"] == list(fresh)


def test_warm_fresh_is_checked():
    """Unknown or repeated parts and a fresh part without a warm start are refused by name;
    an empty ``warm_fresh`` leaves the run's hash as it was before the option existed."""
    with pytest.raises(ValueError, match=r"unknown part\(s\) \['motor'\]"):
        TrainSession(tiny("vq_k4"), [0], warm_start="x", warm_fresh=("motor",))
    with pytest.raises(ValueError, match="names a part twice"):
        TrainSession(tiny("vq_k4"), [0], warm_start="x", warm_fresh=("sender", "sender"))
    with pytest.raises(ValueError, match="needs a warm start"):
        TrainSession(tiny("vq_k4"), [0], warm_fresh=("log_std",))
    from empirics.experiments.ledger import config_hash

    session = TrainSession(tiny("vq_k4"), [0], warm_start="x")
    assert session.config_hash == config_hash({"train": tiny("vq_k4").to_dict(), "warm_start": "x"})


@pytest.mark.slow
def test_make_train_equals_the_chunked_trainer():
    """``make_train(cfg)`` vmapped over seeds gives the same final state as the chunked
    trainer run for all updates."""
    cfg = tiny()
    keys = seed_keys([0, 1])
    out = jax.jit(jax.vmap(make_train(cfg)))(keys)
    trainer = Trainer.for_config(cfg)
    state, _ = trainer.run(trainer.init(keys), cfg.num_updates)
    for x, y in zip(jax.tree_util.tree_leaves(out["state"]), jax.tree_util.tree_leaves(state)):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-5, atol=1e-6)


def test_train_cli_appends_records_and_skips_recorded_seeds(tmp_path, capsys):
    """`ratebound train` on the toy arena appends one valid record per seed, writes final
    parameters, and a re-run skips the recorded seeds."""
    parser = argparse.ArgumentParser()
    train_commands.configure_cli(parser)
    ledger = tmp_path / "ledger.jsonl"
    argv = [
        "--arena", "toy", "--condition", "vq_k4", "--seeds", "2", "--steps", "128",
        "--num-envs", "8", "--rollout-len", "4", "--epochs", "1", "--minibatches", "2",
        "--hidden", "16", "--eval-episodes", "8", "--checkpoint-every", "2",
        "--checkpoint-dir", str(tmp_path / "ck"), "--ledger", str(ledger), "--spec", "test",
    ]  # fmt: skip
    assert train_commands.run_cli(parser.parse_args(argv)) == 0
    records = Ledger(ledger).records()
    assert [r["seed"] for r in records] == [0, 1]
    rec = records[0]
    assert rec["arena"] == "toy" and rec["condition"] == "vq_k4" and rec["steps"] == 128
    assert rec["rate_bits"] == 2.0 and 0.0 <= rec["success"] <= 1.0
    assert len(rec["perplexity_curve"]) >= 2
    assert (tmp_path / "ck").is_dir() and list((tmp_path / "ck").glob("*/final_seed1.npz"))
    out = capsys.readouterr().out
    assert "update 4/4" in out and json.loads(out.strip().splitlines()[-3])["seed"] == 0
    assert train_commands.run_cli(parser.parse_args(argv)) == 0
    assert "nothing to do" in capsys.readouterr().out
    assert len(Ledger(ledger).records()) == 2


def test_finish_records_a_diverged_seed_instead_of_failing(tmp_path):
    """When one seed's parameters are NaN at the end of training (as PPO sometimes does),
    finish() still returns one storable record per seed: the healthy seed is marked
    ``diverged: false``, the NaN seed ``diverged: true`` with the step after its first
    non-finite loss, and records.json is strict JSON. The ledger takes both records."""
    from empirics.experiments.ledger import Ledger

    cfg = tiny()
    session = TrainSession(cfg, [0, 1], checkpoint_dir=tmp_path, chunk=4)
    assert session.train()

    def poison(x):
        x = jnp.asarray(x)
        return x.at[1].set(jnp.nan) if jnp.issubdtype(x.dtype, jnp.floating) else x

    session.state = session.state.replace(params=jax.tree.map(poison, session.state.params))
    session.history["loss/total"] = session.history["loss/total"].copy()
    session.history["loss/total"][1, 2:] = np.nan
    records = session.finish()
    assert [r["diverged"] for r in records] == [False, True]
    assert "diverged_at_step" not in records[0] and "nonfinite" not in records[0]
    assert records[1]["diverged_at_step"] == 3 * cfg.steps_per_update
    assert 0.0 <= records[1]["success"] <= 1.0
    for field in records[1].get("nonfinite", []):
        assert records[1][field] is None or None in records[1][field]
    on_disk = json.loads(
        (session.run_dir / "records.json").read_text(),
        parse_constant=lambda c: pytest.fail(f"records.json holds {c}"),
    )
    assert on_disk == records
    assert Ledger(tmp_path / "ledger.jsonl").extend(records) == 2
