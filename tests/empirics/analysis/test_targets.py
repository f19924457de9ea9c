"""Held-out success decomposed by target: planted target sets are recovered from a synthetic
ledger, a success no set explains is flagged, and on the partial arena held-out episodes of
one target are copies of one episode (while the uncoupled arena's jittered goals are refused)."""

from __future__ import annotations

import argparse
import json

import jax
import numpy as np
import pytest

from empirics.analysis import targets as T
from empirics.analysis import targets_commands as TC
from empirics.experiments.specs import PARTIAL

COUNTS = {0: [31, 46, 25, 26], 1: [40, 18, 43, 27], 2: [25, 36, 31, 36]}


def _rec(seed, success, cond="vq_k4", **extra):
    return dict(
        spec="main", arena="bimanual", condition=cond, seed=seed, steps=15_000_000,
        success=success, eval_episodes=128, **extra,
    )  # fmt: skip


def test_planted_target_sets_are_recovered():
    """A team that solves a planted set of targets scores that set's episode share; the
    decomposition names the set (or every set of the same sum) and counts |S|."""
    planted = {0: (1, 3), 1: (0, 1, 2, 3), 2: (0, 1)}
    records = [_rec(s, sum(COUNTS[s][k] for k in ks) / 128) for s, ks in planted.items()]
    doc = {"bimanual": {"128": {str(s): c for s, c in COUNTS.items()}}}
    sm = T.summarise_conditions(doc, records)[("main", "bimanual", "vq_k4")]
    for s, ks in planted.items():
        assert list(ks) in sm["per_seed"][s]
    assert sm["per_seed"][2] == [[0, 1], [0, 3]]  # 25 + 36 twice: both named
    # target 0 in every seed's sets; 1 surely on seeds 0, 1 and maybe on 2; 3 likewise
    assert sm["per_target_low"] == [2, 2, 1, 2] and sm["per_target_high"] == [2, 3, 1, 3]
    assert sm["histogram"] == {"0": 0, "1": 0, "2": 2, "3": 0, "4": 1,
                               "ambiguous": 0, "unexplained": 0}  # fmt: skip
    assert sm["solved_share_low"] == sm["solved_share_high"] == pytest.approx((2 + 4 + 2) / 12)


def test_unexplained_ambiguous_and_diverged_records_are_counted_apart():
    counts = {0: [30, 30, 30, 38], 1: [30, 30, 60, 8]}
    doc = {"bimanual": {"128": {str(s): c for s, c in counts.items()}}}
    records = [
        _rec(0, 31 / 128),  # no set of targets sums to 31 episodes
        _rec(1, 60 / 128),  # {0, 1} and {2}: two sizes
        _rec(2, 0.0, diverged=True),
        _rec(3, 0.5),  # no counts stored for seed 3: left out
    ]
    doc["bimanual"]["128"]["2"] = [32, 32, 32, 32]
    sm = T.summarise_conditions(doc, records)[("main", "bimanual", "vq_k4")]
    assert (sm["n"], sm["diverged"]) == (2, 1)
    assert sm["histogram"]["unexplained"] == 1 and sm["histogram"]["ambiguous"] == 1
    assert (sm["solved_share_low"], sm["solved_share_high"]) == (0.25, 0.5)


def test_records_that_do_not_fit_the_counts_are_refused():
    with pytest.raises(ValueError, match="evaluated on 64 episodes"):
        T.solved_targets({**_rec(0, 0.5), "eval_episodes": 64}, COUNTS[0])
    with pytest.raises(ValueError, match="not a whole number of 128"):
        T.solved_targets(_rec(0, 0.3), COUNTS[0])


def _spread(states, rows) -> float:
    """The largest difference between episodes ``rows`` over float leaves of the physics."""
    worst = 0.0
    for leaf in jax.tree_util.tree_leaves(states.pipeline_state):
        x = np.asarray(leaf)[rows]
        if x.dtype.kind == "f":
            worst = max(worst, float(np.max(np.abs(x - x[:1]), initial=0.0)))
    return worst


def _held_out(seeds=(0, 1), episodes=16):
    """The trainer and the first held-out states of each seed, from the evaluation key the
    trainer's own initial state holds (not a re-derivation of it)."""
    from empirics.ppo.train import TrainConfig, Trainer, seed_keys

    config = TrainConfig(arena=PARTIAL, condition="silence", num_envs=2, eval_episodes=episodes)
    trainer = Trainer(config)
    eval_keys = trainer.init(seed_keys(list(seeds))).eval_key
    return trainer, [trainer.held_out_start(k)[0] for k in eval_keys]


def test_bimanual_counts_are_the_trainers_held_out_draw():
    """On the paper's partial arena the counts are those of the trainer's own held-out
    episodes, and episodes of one target begin in identical states (every leaf but the PRNG
    key)."""
    counts = T.held_out_counts(PARTIAL, [0, 1], episodes=16)
    _, starts = _held_out()
    for seed, states in zip((0, 1), starts):
        hidden = np.asarray(states.info["hidden"])
        assert counts[seed] == np.bincount(hidden, minlength=4).tolist()
        groups = [g for k in range(4) if len(g := np.flatnonzero(hidden == k)) > 1]
        assert groups and all(T._same_except_keys(states, g) for g in groups)
        assert not T._same_except_keys(states, np.arange(16))


@pytest.mark.slow
def test_bimanual_copies_of_one_target_stay_together():
    """Under the same actions, episodes of one target stay together to rounding (batch lanes
    round differently, about 1e-5 after a few contact steps) while targets move apart."""
    trainer, (states,) = _held_out(seeds=(0,))
    hidden = np.asarray(states.info["hidden"])
    groups = [g for k in range(4) if len(g := np.flatnonzero(hidden == k)) > 1]
    arena = trainer.arena
    actions = {a: np.full((16, arena.action_size[a]), 0.3, np.float32) for a in arena.agents}
    step = jax.jit(jax.vmap(arena.step))
    for _ in range(8):
        states = step(states, actions)
    assert max(_spread(states, g) for g in groups) < 1e-3
    assert _spread(states, np.arange(16)) > 1e-2


def test_jittered_goals_are_refused():
    """On the uncoupled arena the goal is jittered within its sector, so success does not
    decompose by target and the counts are refused by name."""
    with pytest.raises(ValueError, match="uav_ugv: held-out episodes of seed 0 with target"):
        T.held_out_counts("uav_ugv", [0], episodes=32)


def test_counts_file_is_merged_never_overwritten(tmp_path, capsys):
    """Stored counts are kept and a seed's differing counts refused, leaving the file as it
    was; a missing ledger is an error before any drawing; new counts are added."""
    out = tmp_path / "counts.json"
    stored = TC.merge_counts({}, "bimanual", 128, {0: [1, 2, 3, 122]})
    assert TC.merge_counts(stored, "bimanual", 128, {0: [1, 2, 3, 122], 1: [32] * 4}) == {
        "bimanual": {"128": {"0": [1, 2, 3, 122], "1": [32, 32, 32, 32]}}}  # fmt: skip
    with pytest.raises(ValueError, match="stored counts .* differ"):
        TC.merge_counts(stored, "bimanual", 128, {0: [32] * 4})
    out.write_text(json.dumps({"bimanual": {"16": {"0": [16, 0, 0, 0]}}}))
    ledger = tmp_path / "l.jsonl"
    args = argparse.Namespace(arena=["bimanual"], seeds="0", episodes=16, out=str(out),
                              ledger=str(ledger))  # fmt: skip
    before = out.read_text()
    # a ledger path that holds nothing is refused before any episode is drawn
    assert TC.run_cli(args) == 2
    assert f"no ledger at {ledger}" in capsys.readouterr().err
    assert out.read_text() == before
    ledger.touch()
    assert TC.run_cli(args) == 2
    assert "differ from the ones drawn now" in capsys.readouterr().err
    assert out.read_text() == before
    out.unlink()
    assert TC.run_cli(args) == 0
    assert sum(json.loads(out.read_text())["bimanual"]["16"]["0"]) == 16


def test_default_arenas_are_the_papers_contact_arenas(tmp_path, monkeypatch, capsys):
    """Without --arena the counts are drawn on the paper's partial (non-backdrivable) and
    rigid arenas, in that order, and stored under their registry names; with the ledger
    missing nothing is drawn."""
    drawn = []

    def fake_counts(arena, seeds, episodes):
        drawn.append(arena)
        return {s: [episodes, 0, 0, 0] for s in seeds}

    monkeypatch.setattr(T, "held_out_counts", fake_counts)
    ledger, out = tmp_path / "l.jsonl", tmp_path / "counts.json"
    args = argparse.Namespace(arena=None, seeds="0-1", episodes=8, out=str(out),
                              ledger=str(ledger))  # fmt: skip
    assert TC.run_cli(args) == 2 and drawn == [] and not out.exists()  # no ledger: no drawing
    assert "no ledger at" in capsys.readouterr().err
    ledger.touch()
    assert TC.run_cli(args) == 0
    assert drawn == list(TC.DEFAULT_ARENAS) == [PARTIAL, "bihumanoid"]
    assert sorted(json.loads(out.read_text())) == sorted(drawn)
