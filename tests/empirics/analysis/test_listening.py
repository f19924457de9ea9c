"""Tests of the listening team (empirics/analysis/listening.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from empirics import arenas
from empirics.analysis import disclosure, listening


def _follower3():
    return (disclosure.Probe("follower_3", lambda a: disclosure.scripted.follower_policy(a, 3.0)),)


@pytest.mark.slow
def test_a_contact_that_discloses_lets_a_silent_team_beat_one_that_does_not():
    """With backdrive 0.3 under 1e-4 m encoder noise (about 1.3 bits disclosed) the listening
    team reads the contact, decodes well above chance and solves more episodes than on the
    same arena with the arms non-backdrivable (nothing disclosed), where no read decodes
    better than chance; every rate is a share of its episodes, and the record names the
    candidate and step it kept, beside the fixed guess it was weighed against."""
    probes = _follower3()
    got = {}
    for b in (0.3, 0.0):
        env = arenas.load("bimanual_pc", backdrive=b, proprio_noise=1e-4)
        got[b] = listening.measure(env, train_episodes=48, episodes=32, probes=probes)
    open_, shut = got[0.3], got[0.0]
    assert open_.probe == "follower_3" and open_.step > 0 and not open_.to_dict()["fixed_guess"]
    assert open_.accuracy > 0.5 and shut.accuracy < 0.5
    assert open_.success > shut.success + 0.2
    for r in got.values():
        assert r.step % 2 == 0
        for v in (r.success, r.accuracy, r.schedule_success):
            assert (v * 32) == pytest.approx(round(v * 32))
        d = r.to_dict()
        assert set(d["candidates"]) == {"follower_3", listening.NO_PROBE} and json.dumps(d)
        fixed = d["candidates"][listening.NO_PROBE]
        assert fixed["step"] == 0 and fixed["train_schedule_success"] == 1.0


@pytest.mark.slow
def test_a_read_whose_schedule_breaks_the_grip_loses_to_the_fixed_guess():
    """On the stiff arm (backdrive 0.003, under noise) the follower's read decodes the target
    better than a guess does, but probing long enough to read it costs the schedule most of
    its episodes even with the true target: its predicted success is below the fixed guess's,
    so the team keeps the candidate that reads nothing (the informed team on the most frequent
    training target from step 0) and is right exactly where that guess is."""
    env = arenas.load("bimanual_pc", backdrive=0.003, proprio_noise=1e-4)
    r = listening.measure(env, train_episodes=32, episodes=32, probes=_follower3())
    c = r.to_dict()["candidates"]
    read, fixed = c["follower_3"], c[listening.NO_PROBE]
    assert read["cv_accuracy"] > fixed["cv_accuracy"]
    assert read["cv_accuracy"] * read["train_schedule_success"] < fixed["cv_accuracy"]
    assert r.probe == listening.NO_PROBE and r.step == 0 and r.to_dict()["fixed_guess"]
    assert r.schedule_success == 1.0 and r.success == r.accuracy


def test_measure_refuses_too_few_episodes_before_any_rollout():
    """Fewer than 16 training episodes cannot fit the decoder's four folds: refused at once."""
    env = arenas.load("bimanual_pc")
    with pytest.raises(ValueError, match=">= 16 training episodes"):
        listening.measure(env, train_episodes=8)
    with pytest.raises(ValueError, match=">= 1 episode"):
        listening.measure(env, episodes=0)


def test_the_oracle_guess_is_the_symbol():
    """The diagnostic schedule's guess is the engineered symbol, whatever the observation."""
    assert int(listening.oracle_guess(np.zeros(3), np.int32(2))) == 2


@pytest.mark.slow
def test_on_the_papers_arena_the_team_can_only_guess_one_target():
    """The noise-free paper arena shows the receiver nothing that varies with the target, so
    every decoder is the training frequencies read at step 0, tied with the candidate that
    reads nothing, which is kept: the team is the informed team on one fixed guess, and it
    succeeds exactly on the episodes whose target that guess is."""
    env = arenas.load("bimanual_pc")
    r = listening.measure(env, train_episodes=32, episodes=32, probes=_follower3())
    assert r.probe == listening.NO_PROBE and r.to_dict()["fixed_guess"]
    assert r.step == 0 and np.isnan(r.c) and r.schedule_success == 1.0
    assert r.success == r.accuracy < 0.5


def test_the_record_names_the_code_version_read_before_the_measurement(
    tmp_path, monkeypatch, capsys
):
    """The tree may change while a measurement runs (a commit, an edit): the record names the
    code version read when the command started, not one read after the work."""
    from empirics import provenance
    from empirics.cli import main

    versions = iter(["abc1234", "def5678+dirty"])
    monkeypatch.setattr(provenance, "code_version", lambda *a, **k: next(versions))
    canned = listening.Listening(
        "bimanual_pc", (), "follower_3", 2, 10.0, 0.5, (0.4, 0.6), 0.6, (0.5, 0.7), 0.9,
        (0.8, 0.95), 16, 8, (("follower_3", 2, 1.0, 0.6, 0.9),),
    )  # fmt: skip

    def fake_measure(*a, **k):
        next(versions)  # the tree moves on while the work runs
        return canned

    monkeypatch.setattr(listening, "measure", fake_measure)
    out = tmp_path / "l.json"
    assert main(["arena", "listening", "--out", str(out)]) == 0
    (entry,) = json.loads(out.read_text())["measurements"].values()
    assert entry["code_version"] == "abc1234" and entry["success"] == 0.5
    capsys.readouterr()
