"""Tests of the disclosure meter (empirics/analysis/disclosure.py)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from empirics.analysis import disclosure as D


def _symmetric_channel(rng, n, eps):
    """Target uniform on four values; the history shows it, or one of the other three
    uniformly with probability ``eps`` (one-hot features)."""
    t = rng.integers(0, 4, n)
    y = t.copy()
    flip = rng.random(n) < eps
    y[flip] = (t[flip] + rng.integers(1, 4, int(flip.sum()))) % 4
    return np.eye(4)[y], t


def _symmetric_mi(eps):
    h = 0.0 if eps in (0.0, 1.0) else -(eps * math.log2(eps) + (1 - eps) * math.log2(1 - eps))
    return 2.0 - h - eps * math.log2(3)


@pytest.mark.parametrize("eps", [0.1, 0.35])
def test_known_information_is_recovered_within_the_interval(eps):
    """On a symmetric channel with known I(T; O), the bound's 95% interval covers the truth
    (up to 0.02 bits) and its point estimate is within 0.08 bits of it."""
    rng = np.random.default_rng(1)
    xtr, ttr = _symmetric_channel(rng, 2000, eps)
    xte, tte = _symmetric_channel(rng, 2000, eps)
    out = D.information_lower_bound(xtr, ttr, xte, tte, 4, rng=rng)
    truth = _symmetric_mi(eps)
    lo, hi = out["ci95"]
    assert lo - 0.02 <= truth <= hi + 0.02, (truth, out)
    assert abs(out["bits"] - truth) < 0.08
    assert out["accuracy"] == pytest.approx(1 - eps, abs=0.04)


def test_history_independent_of_the_target_reads_zero():
    """A history drawn independently of the target reads 0 bits, interval within 0.05."""
    rng = np.random.default_rng(2)
    x = rng.normal(size=(600, 40)).astype(np.float32)
    t = rng.integers(0, 4, 600)
    out = D.information_lower_bound(x[:300], t[:300], x[300:], t[300:], 4, rng=rng)
    assert out["bits"] < 0.02
    assert out["ci95"][1] <= 0.05


def test_constant_history_falls_back_to_the_training_frequencies():
    """A history that never varies carries nothing: the predictor is the smoothed training
    frequencies and the reading stays below 0.05 bits."""
    rng = np.random.default_rng(3)
    t = rng.integers(0, 4, 400)
    x = np.ones((400, 12), np.float32)
    out = D.information_lower_bound(x[:200], t[:200], x[200:], t[200:], 4, rng=rng)
    assert math.isnan(out["c"])
    assert out["ci95"][1] < 0.05


def test_perfectly_separable_history_reads_close_to_two_bits():
    """Histories that name the target exactly read close to H(T) = 2 bits."""
    rng = np.random.default_rng(4)
    xtr, ttr = _symmetric_channel(rng, 400, 0.0)
    xte, tte = _symmetric_channel(rng, 400, 0.0)
    out = D.information_lower_bound(xtr, ttr, xte, tte, 4, rng=rng)
    assert out["bits"] > 1.9 and out["accuracy"] == 1.0


def test_softmax_fit_matches_the_posterior_of_a_known_model():
    """With one-hot features and weak regularisation the fitted p(t | o) is the empirical
    posterior of the symmetric channel, 1 - eps on the diagonal."""
    rng = np.random.default_rng(5)
    x, t = _symmetric_channel(rng, 4000, 0.2)
    w = D.fit_softmax(x, t, 4, l2=1e-3)
    p = D.softmax_proba(np.eye(4), w)
    assert np.allclose(np.diag(p), 0.8, atol=0.03)


def test_probe_family_names():
    """The carrying arenas probe holding still and every follower gain; the uncoupled arena
    only holding still."""
    from empirics import arenas

    names = [p.name for p in D.probe_family(arenas.load("bimanual_pc"))]
    assert names == ["still", "follower_0", "follower_1", "follower_3", "follower_10"]
    assert [p.name for p in D.probe_family(arenas.load("uav_ugv"))] == ["still"]


def test_measure_refuses_too_few_episodes():
    """The meter needs enough episodes to train and score a predictor."""
    from empirics import arenas

    with pytest.raises(ValueError, match="at least 16"):
        D.measure(arenas.load("uav_ugv"), episodes=8)


def test_silent_ceiling_of_a_square_of_targets():
    """Four targets at the corners of a square of half-diagonal 0.22 (the bimanual ring): with
    a level bar of span 0.61 one receiver point reaches three of them (the fourth sits too
    close to any point 0.305 from the other three), and a bar tilted enough reaches all four
    from the ring's centre."""
    import numpy as np

    from empirics.analysis import silent_ceiling as S

    a = 0.22 / np.sqrt(2)
    targets = np.array([[a, a], [-a, a], [-a, -a], [a, -a]])
    level = S.silent_ceiling(targets, span=0.61, tol=0.07, dz_max=0.0, box=0.5, grid=51)
    tilted = S.silent_ceiling(targets, span=0.61, tol=0.07, dz_max=0.5, box=0.5, grid=51)
    assert level.fraction == 0.75 and len(level.reached) == 3
    assert tilted.fraction == 1.0
    assert S.reachable(targets, np.zeros(2), *tilted.half_span, 0.07).all()
    assert not S.reachable(targets, np.zeros(2), 0.305, 0.305, 0.07).any()


def test_a_measurement_compiles_one_program_for_both_halves(monkeypatch):
    """`measure` builds one roll-out program and rolls both halves (fit and score) through it
    (it built one per half before, so every measurement compiled the arena twice)."""
    from empirics import arenas

    arena = arenas.load("uav_ugv")
    built = []
    real = D.probe_program

    def counting(*args, **kw):
        built.append(args)
        return real(*args, **kw)

    monkeypatch.setattr(D, "probe_program", counting)
    reading = D.measure(arena, episodes=16)
    assert len(built) == 1 and reading.readings[0].train_episodes == 8


def _histories(rng, n, steps, width, informative=None, eps=0.0):
    """``[n, steps * width]`` noise histories; at step ``informative`` (if any) the first four
    features are the symmetric channel's one-hot of the target."""
    t = rng.integers(0, 4, n)
    h = rng.normal(size=(n, steps, width))
    if informative is not None:
        x, t = _symmetric_channel(rng, n, eps)
        h[:, informative, :4] = x
    return h.reshape(n, -1).astype(np.float32), t


def test_one_step_bound_finds_the_one_informative_observation():
    """Where a single recorded step names the target (through a channel of known information)
    and every other is noise, the one-observation bound picks that step and reads what
    information_lower_bound reads on that step's features alone (same seeds), within the
    truth's interval."""
    rng = np.random.default_rng(5)
    xtr, ttr = _histories(rng, 400, 6, 5, informative=3, eps=0.1)
    xte, tte = _histories(rng, 400, 6, 5, informative=3, eps=0.1)
    out = D.one_step_lower_bound(xtr, ttr, xte, tte, 4, 5, rng=np.random.default_rng(0))
    assert out["index"] == 3
    alone = D.information_lower_bound(
        xtr.reshape(400, 6, 5)[:, 3], ttr, xte.reshape(400, 6, 5)[:, 3], tte, 4,
        rng=np.random.default_rng(0),
    )  # fmt: skip
    assert out["bits"] == pytest.approx(alone["bits"], abs=1e-9) and out["c"] == alone["c"]
    lo, hi = out["ci95"]
    assert lo - 0.02 <= _symmetric_mi(0.1) <= hi + 0.02


def test_one_step_bound_of_noise_reads_zero():
    """Histories independent of the target read about 0 bits one observation at a time, even
    though the step is chosen among many (the choice spends no test episode)."""
    rng = np.random.default_rng(6)
    xtr, ttr = _histories(rng, 300, 10, 6)
    xte, tte = _histories(rng, 300, 10, 6)
    out = D.one_step_lower_bound(xtr, ttr, xte, tte, 4, 6, rng=rng)
    assert out["bits"] < 0.03 and out["ci95"][1] <= 0.06


def test_a_measurement_reports_the_one_observation_reading_beside_the_history():
    """Each probe's reading carries its one-observation bound, at a control step that is a
    multiple of the stride, and the entry names the probe whose bound is largest; readings
    without one (made with ``one_step=False``) write none."""
    from dataclasses import replace

    from empirics import arenas

    arena = arenas.load("uav_ugv")
    d = D.measure(arena, episodes=16, stride=3)
    for r in d.readings:
        assert r.one_step is not None and r.one_step["step"] % 3 == 0
        assert 0.0 <= r.one_step["bits"] <= 2.0
    entry = d.to_dict()
    best = max(d.readings, key=lambda r: r.one_step["bits"])
    assert entry["one_step"]["probe"] == best.probe
    assert entry["probes"][best.probe]["one_step"]["bits"] == best.one_step["bits"]
    plain = D.Disclosure(d.arena, d.overrides, tuple(replace(r, one_step=None) for r in d.readings))
    assert "one_step" not in plain.to_dict()
    assert all("one_step" not in p for p in plain.to_dict()["probes"].values())


def test_the_decoder_acts_on_the_step_and_model_the_one_step_bound_scores():
    """fit_one_step_decoder keeps the step and C that one_step_lower_bound chooses from the
    same training episodes, its cross-validated accuracy is a share of them, and the JAX guess
    a policy acts on names the same target as the numpy predictor, row by row."""
    rng = np.random.default_rng(7)
    xtr, ttr = _histories(rng, 300, 6, 5, informative=2, eps=0.2)
    xte, tte = _histories(rng, 300, 6, 5, informative=2, eps=0.2)
    bound = D.one_step_lower_bound(xtr, ttr, xte, tte, 4, 5, rng=np.random.default_rng(0))
    dec = D.fit_one_step_decoder(xtr, ttr, 4, 5, rng=np.random.default_rng(0))
    assert (dec.index, dec.c) == (bound["index"], bound["c"]) == (2, dec.c)
    assert 0.5 < dec.cv_accuracy <= 1.0
    obs = xte.reshape(300, 6, 5)[:, dec.index]
    got = dec.predict(obs)
    assert np.mean(got == tte) == pytest.approx(bound["accuracy"], abs=1e-12)
    guesses = [int(dec.guess(jnp.asarray(o))) for o in obs[:40]]
    assert guesses == list(got[:40])


def test_histories_that_carry_nothing_decode_to_the_most_frequent_training_target():
    """Constant histories leave nothing to decode: the decoder is the training frequencies, so
    numpy and JAX alike guess the most frequent target whatever the observation, and its
    cross-validated accuracy is that target's share of the held-out folds."""
    t = np.array([2] * 16 + [0, 1, 3] * 8)
    dec = D.fit_one_step_decoder(
        np.ones((40, 12), np.float32), t, 4, 4, rng=np.random.default_rng(0)
    )
    assert dec.index == 0 and math.isnan(dec.c) and not dec.keep.any()
    obs = np.random.default_rng(1).normal(size=(5, 4))
    assert list(dec.predict(obs)) == [2] * 5
    assert int(dec.guess(jnp.asarray(obs[0], jnp.float32))) == 2
    assert dec.cv_accuracy == pytest.approx(16 / 40)
