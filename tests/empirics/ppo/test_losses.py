"""GAE and the clipped PPO losses."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from empirics.ppo.losses import clipped_surrogate, clipped_value_loss, gae, masked_mean, normalise


def gae_loop(rewards, values, dones, last_value, gamma, lam):
    """Reference GAE: a plain backwards Python loop over time, one environment at a time."""
    T, B = rewards.shape
    adv = np.zeros((T, B))
    for b in range(B):
        running = 0.0
        for t in reversed(range(T)):
            v_next = last_value[b] if t == T - 1 else values[t + 1, b]
            nonterminal = 1.0 - dones[t, b]
            delta = rewards[t, b] + gamma * v_next * nonterminal - values[t, b]
            running = delta + gamma * lam * nonterminal * running
            adv[t, b] = running
    return adv, adv + values


@settings(max_examples=15)
@given(
    seed=st.integers(0, 2**31 - 1),
    T=st.integers(1, 9),
    B=st.integers(1, 4),
    gamma=st.floats(0.0, 1.0),
    lam=st.floats(0.0, 1.0),
)
def test_gae_scan_equals_loop(seed, T, B, gamma, lam):
    """GAE as a reverse lax.scan equals GAE as a backwards loop, episode ends included."""
    rng = np.random.default_rng(seed)
    r = rng.normal(size=(T, B))
    v = rng.normal(size=(T, B))
    d = (rng.random((T, B)) < 0.3).astype(float)
    last = rng.normal(size=B)
    adv, ret = gae(jnp.asarray(r), jnp.asarray(v), jnp.asarray(d), jnp.asarray(last), gamma, lam)
    adv_ref, ret_ref = gae_loop(r, v, d, last, gamma, lam)
    np.testing.assert_allclose(np.asarray(adv), adv_ref, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(np.asarray(ret), ret_ref, rtol=1e-4, atol=1e-4)


def test_gae_does_not_bootstrap_across_episode_end():
    """A done transition's advantage is r - V: nothing after it leaks in."""
    r = jnp.array([[1.0], [5.0]])
    v = jnp.array([[0.5], [0.0]])
    d = jnp.array([[1.0], [0.0]])
    adv, _ = gae(r, v, d, jnp.array([100.0]), 0.9, 0.95)
    assert float(adv[0, 0]) == pytest.approx(0.5)


def test_clipped_surrogate_and_value_loss():
    """At ratio 1 the surrogate is -mean(A); a ratio beyond 1+eps earns no more than 1+eps
    for positive advantages; masked entries do not count; the clipped value loss is 0 at the
    target."""
    adv = jnp.array([1.0, -2.0, 3.0, 100.0])
    mask = jnp.array([1.0, 1.0, 1.0, 0.0])
    logp = jnp.zeros(4)
    assert float(clipped_surrogate(logp, logp, adv, mask, 0.2)) == pytest.approx(-2.0 / 3.0)
    big = jnp.log(jnp.array([2.0, 2.0, 2.0, 2.0]))
    pos = jnp.array([1.0, 1.0, 1.0, 1.0])
    assert float(clipped_surrogate(big, logp, pos, mask, 0.2)) == pytest.approx(-1.2)
    t = jnp.array([1.0, 2.0, 3.0, 4.0])
    assert float(clipped_value_loss(t, t, t, mask, 0.2)) == 0.0
    assert float(masked_mean(adv, jnp.zeros(4))) == 0.0


@settings(max_examples=20)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 40), shift=st.floats(-50.0, 50.0))
@example(seed=7252381, n=39, shift=16.0)  # float32 cancellation beyond an absolute 1e-5
def test_normalise_standardises_over_the_masked_entries_alone(seed, n, shift):
    """Advantage normalisation gives the kept entries mean 0 and variance 1 whatever the
    masked-out entries hold: padding (mask 0) neither shifts nor scales the kept ones."""
    rng = np.random.default_rng(seed)
    adv = rng.normal(size=n) * rng.uniform(0.1, 10.0) + shift
    mask = np.zeros(n)
    mask[rng.choice(n, size=rng.integers(2, n + 1), replace=False)] = 1.0
    kept = adv[mask == 1]
    if np.std(kept) < 1e-3:  # a constant minibatch has no scale to normalise by
        return
    junk = np.where(mask == 1, adv, rng.normal(size=n) * 1e6)
    out = np.asarray(normalise(jnp.asarray(junk), jnp.asarray(mask)))
    # float32: subtracting the mean loses |adv| / std of float32's relative precision
    tol = 1e-5 * (1.0 + np.abs(kept).max() / kept.std())
    np.testing.assert_allclose(out[mask == 1], (kept - kept.mean()) / kept.std(), atol=tol)


def test_normalise_of_a_constant_minibatch_is_zero_not_nan():
    """All kept advantages equal: the result is 0 (the epsilon guards the division)."""
    out = np.asarray(normalise(jnp.full(5, 3.0), jnp.asarray([1.0, 1.0, 0.0, 1.0, 0.0])))
    assert np.all(np.isfinite(out)) and np.allclose(out[[0, 1, 3]], 0.0)
