"""Channels: shapes, gradient paths, configured rates, alphabets, the CLI."""

from __future__ import annotations

import argparse
import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics.arenas.base import MESSAGE_SLOTS
from empirics.channels import ChannelContext, load, names, perplexity, rate_table
from empirics.channels import commands as channel_commands

OBS = 13
DIFFERENTIABLE = {"vq_k2", "vq_k4", "vq_k8", "vq_k16", "cat_k4", "dru_b2", "stdru_b2", "ib_vq"}
NO_GRADIENT = {"silence", "oracle", "engineered", "rial", "eccles", "ae_grounding"}


def _context(n: int, key) -> ChannelContext:
    k1, k2 = jax.random.split(key)
    sym = jax.random.randint(k1, (n,), 0, 4)
    oracle = jnp.concatenate([jax.random.normal(k2, (n, 2)), jnp.zeros((n, 6))], axis=1)
    return ChannelContext(scripted_symbol=sym, oracle=oracle, sender_obs=jnp.ones((n, OBS)))


def _encode(channel, params, head, ctx, keys, training):
    return jax.vmap(lambda h, c, k: channel.encode(params, h, c, k, training))(head, ctx, keys)


def test_registry_covers_every_condition_in_both_partitions():
    """Every registered condition is classified as differentiable or gradient-free, once."""
    assert set(names()) == DIFFERENTIABLE | NO_GRADIENT
    assert not DIFFERENTIABLE & NO_GRADIENT


def test_rate_table_is_the_configured_fixed_length_charge():
    """Rates follow from configuration: log2 K for K-symbol alphabets, b for b binary units,
    0 for silence and None (excluded) for the oracle -- the paper's rate table."""
    expected = {
        "silence": 0.0,
        "oracle": None,
        "engineered": 2.0,
        "vq_k2": 1.0,
        "vq_k4": 2.0,
        "vq_k8": 3.0,
        "vq_k16": 4.0,
        "cat_k4": 2.0,
        "dru_b2": 2.0,
        "stdru_b2": 2.0,
        "rial": 2.0,
        "eccles": 2.0,
        "ae_grounding": 2.0,
        "ib_vq": 2.0,
    }
    assert rate_table() == {k: {"bits": v} for k, v in expected.items()}
    for name, bits in expected.items():
        ch = load(name)
        if bits not in (None, 0.0):
            assert ch.rate_bits == math.log2(ch.alphabet)


def test_rate_depends_on_configuration_not_on_messages():
    """Overriding the alphabet changes the charge; the charge has no data argument at all."""
    assert load("vq_k4", codes=32).rate_bits == 5.0
    assert load("dru_b2", units=3).rate_bits == 3.0
    with pytest.raises(ValueError, match="unknown channel condition"):
        load("vq_k5")
    with pytest.raises(ValueError, match="cannot override"):
        load("vq_k4", nonsense=1)


@pytest.mark.parametrize("name", sorted(DIFFERENTIABLE | NO_GRADIENT))
def test_shapes_alphabet_and_gradient_path(name):
    """Messages are float32[8] in training and evaluation; evaluation messages take at most
    2^bits distinct values; the gradient of the message w.r.t. the head is non-zero exactly
    for the DIAL-style channels (RIAL's, the engineered symbol's and the oracle's are 0)."""
    ch = load(name)
    n = 64
    key = jax.random.PRNGKey(0)
    k_head, k_par, k_ctx, k_noise = jax.random.split(key, 4)
    params = ch.init(k_par, OBS)
    head = 2.0 * jax.random.normal(k_head, (n, MESSAGE_SLOTS))
    ctx = _context(n, k_ctx)
    keys = jax.random.split(k_noise, n)
    for training in (True, False):
        out = _encode(ch, params, head, ctx, keys, training)
        assert out.message.shape == (n, MESSAGE_SLOTS) and out.message.dtype == jnp.float32
        assert out.symbol.shape == (n,) and out.aux.shape == (n,)
        assert bool(jnp.all(jnp.isfinite(out.message)))
    ev = np.asarray(_encode(ch, params, head, ctx, keys, False).message)
    distinct = {tuple(np.round(r, 6)) for r in ev}
    if ch.rate_bits is not None:
        assert len(distinct) <= 2**ch.rate_bits
        if ch.alphabet and ch.alphabet > 1:
            sym = np.asarray(_encode(ch, params, head, ctx, keys, False).symbol)
            assert sym.min() >= 0 and sym.max() < ch.alphabet

    w = jax.random.normal(jax.random.PRNGKey(1), (n, MESSAGE_SLOTS))

    def receiver_loss(h):
        return jnp.sum(_encode(ch, params, h, ctx, keys, True).message * w)

    g = jax.grad(receiver_loss)(head)
    if name in DIFFERENTIABLE:
        assert float(jnp.abs(g).sum()) > 0.0, "DIAL gradient must reach the sender"
    else:
        assert float(jnp.abs(g).sum()) == 0.0, "no gradient may pass through this message"


def test_engineered_sends_the_scripted_symbol_and_oracle_the_features():
    """engineered = one-hot of the scripted symbol; oracle = the oracle features verbatim."""
    n = 8
    ctx = _context(n, jax.random.PRNGKey(3))
    keys = jax.random.split(jax.random.PRNGKey(4), n)
    head = jnp.zeros((n, MESSAGE_SLOTS))
    eng = _encode(load("engineered"), {}, head, ctx, keys, False)
    np.testing.assert_array_equal(np.argmax(eng.message[:, :4], 1), ctx.scripted_symbol)
    np.testing.assert_array_equal(eng.message[:, 4:], 0.0)
    orc = _encode(load("oracle"), {}, head, ctx, keys, True)
    np.testing.assert_array_equal(orc.message, ctx.oracle)
    sil = _encode(load("silence"), {}, head + 1, ctx, keys, True)
    np.testing.assert_array_equal(sil.message, 0.0)


def test_vq_quantises_to_nearest_codeword_and_reinitialises():
    """vq_k4 sends the nearest codeword; reinit draws a fresh codebook from the new key."""
    ch = load("vq_k4")
    params = ch.init(jax.random.PRNGKey(0), OBS)
    book = params["codebook"]
    head = book[2] + 0.01
    out = ch.encode(params, head, _context(1, jax.random.PRNGKey(0)), jax.random.PRNGKey(0), True)
    np.testing.assert_allclose(out.message, book[2], rtol=1e-6)
    assert int(out.symbol) == 2
    fresh = ch.reinit(params, jax.random.PRNGKey(7), OBS)
    assert fresh["codebook"].shape == book.shape
    assert not np.allclose(fresh["codebook"], book)


def test_vq_letters_codebook_speaks_in_the_engineered_letters():
    """init_codebook='letters' starts e_k at the engineered channel's one-hot letter k, for
    every key (nothing is drawn); a head is sent as the letter of its largest first-K slot,
    so the receiver sees exactly what the engineered sender would write for that symbol."""
    ch = load("vq_k4", init_codebook="letters")
    book = ch.init(jax.random.PRNGKey(0), OBS)["codebook"]
    np.testing.assert_array_equal(book, np.eye(4, MESSAGE_SLOTS))
    again = ch.reinit({"codebook": book}, jax.random.PRNGKey(9), OBS)
    np.testing.assert_array_equal(again["codebook"], book)
    n = 16
    head = jax.random.normal(jax.random.PRNGKey(5), (n, MESSAGE_SLOTS))
    keys = jax.random.split(jax.random.PRNGKey(6), n)
    ctx = _context(n, jax.random.PRNGKey(7))
    out = _encode(ch, {"codebook": book}, head, ctx, keys, False)
    expected = np.argmax(np.asarray(head[:, :4]), 1)
    np.testing.assert_array_equal(out.symbol, expected)
    as_engineered = ChannelContext(expected, ctx.oracle, ctx.sender_obs)
    eng = _encode(load("engineered"), {}, head, as_engineered, keys, False)
    np.testing.assert_allclose(out.message, eng.message, atol=1e-6)
    assert ch.rate_bits == load("vq_k4").rate_bits == 2.0


def test_vq_codebook_initialisation_is_checked():
    """An unknown initialisation, or letters for more codewords than slots, is refused."""
    with pytest.raises(ValueError, match="init_codebook must be one of"):
        load("vq_k4", init_codebook="uniform")
    with pytest.raises(ValueError, match="needs codes <= 8"):
        load("vq_k16", init_codebook="letters")
    assert load("vq_k8", init_codebook="letters").alphabet == 8


def test_vq_restart_moves_only_unused_codewords_onto_rollout_heads():
    """After a collapsed rollout (every symbol 0), codewords 1..K-1 land on valid heads.

    The used codeword is untouched, invalid transitions are never drawn, and
    ``restart_below=0`` leaves the codebook exactly as it was.
    """
    ch = load("vq_k4")
    params = ch.init(jax.random.PRNGKey(0), OBS)
    book = params["codebook"]
    heads = jnp.stack([jnp.full(MESSAGE_SLOTS, 5.0), jnp.full(MESSAGE_SLOTS, -9.0)])
    symbols = jnp.array([0, 0])
    valid = jnp.array([1.0, 0.0])  # the second head is not a real decision
    new = ch.refresh(params, heads, symbols, valid, jax.random.PRNGKey(3))["codebook"]
    np.testing.assert_array_equal(new[0], book[0])
    np.testing.assert_array_equal(new[1:], jnp.broadcast_to(heads[0], (3, MESSAGE_SLOTS)))
    used = jnp.array([0, 1, 2, 3])
    kept = ch.refresh(
        params, jnp.ones((4, MESSAGE_SLOTS)), used, jnp.ones(4), jax.random.PRNGKey(3)
    )
    np.testing.assert_array_equal(kept["codebook"], book)
    off = load("vq_k4", restart_below=0.0)
    same = off.refresh(params, heads, symbols, valid, jax.random.PRNGKey(3))
    np.testing.assert_array_equal(same["codebook"], book)


def test_channels_without_codebooks_are_not_refreshed():
    """The default refresh returns the parameters unchanged (the same object)."""
    for name in ("silence", "engineered", "rial", "cat_k4"):
        ch = load(name)
        params = ch.init(jax.random.PRNGKey(0), OBS)
        assert ch.refresh(params, None, None, None, None) is params


def test_rial_scores_a_given_symbol_and_samples_from_its_policy():
    """RIAL's logp is log softmax(logits)[symbol], for a sampled and for a stored symbol."""
    ch = load("rial")
    head = jnp.array([2.0, 0.0, -1.0, 0.5, 9.0, 9.0, 9.0, 9.0])
    ctx = _context(1, jax.random.PRNGKey(0))
    ctx = jax.tree.map(lambda x: x[0], ctx)
    out = ch.encode({}, head, ctx, jax.random.PRNGKey(0), True, symbol=jnp.int32(3))
    np.testing.assert_allclose(out.logp, jax.nn.log_softmax(head[:4])[3], rtol=1e-6)
    assert int(out.symbol) == 3
    greedy = ch.encode({}, head, ctx, jax.random.PRNGKey(0), False)
    assert int(greedy.symbol) == 0


def test_eccles_signalling_loss_prefers_diverse_but_committed_messages():
    """The positive-signalling loss is lower for a batch whose per-situation policies are
    confident and whose average policy is uniform than for a batch that is always uniform."""
    ch = load("eccles", target_entropy_frac=0.0)
    ctx = jax.tree.map(lambda x: x[0], _context(1, jax.random.PRNGKey(0)))
    keys = jax.random.split(jax.random.PRNGKey(0), 4)
    confident = jnp.concatenate([8.0 * jnp.eye(4), jnp.zeros((4, 4))], axis=1)
    uniform = jnp.zeros((4, 8))
    enc = jax.vmap(lambda h, k: ch.encode({}, h, ctx, k, True))
    assert float(ch.batch_aux(enc(confident, keys))) < float(ch.batch_aux(enc(uniform, keys)))


def test_ae_grounding_loss_trains_the_head_but_not_through_the_message():
    """AE-grounding's reconstruction loss has a gradient into the head (grounding), while the
    message it delivers has none."""
    ch = load("ae_grounding")
    params = ch.init(jax.random.PRNGKey(0), OBS)
    ctx = jax.tree.map(lambda x: x[0], _context(1, jax.random.PRNGKey(0)))
    g = jax.grad(lambda h: ch.encode(params, h, ctx, jax.random.PRNGKey(1), True).aux)(
        jnp.ones(MESSAGE_SLOTS)
    )
    assert float(jnp.abs(g).sum()) > 0.0


def test_perplexity_counts_effective_codewords():
    """exp H of the usage: 1 for a collapsed code, K for uniform use, masked entries ignored."""
    assert float(perplexity(jnp.array([1, 1, 1, 1]), 4)) == pytest.approx(1.0)
    assert float(perplexity(jnp.array([0, 1, 2, 3]), 4)) == pytest.approx(4.0)
    mask = jnp.array([1, 1, 0, 0])
    assert float(perplexity(jnp.array([0, 1, 2, 2]), 4, mask)) == pytest.approx(2.0)


def test_channels_cli_json_prints_every_rate(capsys):
    """`ratebound channels --json` prints {condition: {"bits": rate}}, oracle null."""
    parser = argparse.ArgumentParser()
    channel_commands.configure_cli(parser)
    assert channel_commands.run_cli(parser.parse_args(["--json"])) == 0
    table = json.loads(capsys.readouterr().out)
    assert table["vq_k4"] == {"bits": 2.0} and table["oracle"] == {"bits": None}
    assert set(table) == set(names())
