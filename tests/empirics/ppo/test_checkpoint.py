"""Checkpoints written with ``keep``: fewer bytes, the kept leaves exact, and the missing ones
taken from the template only where the reader allows it."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics.ppo import checkpoint


def _tree():
    return {"big": jnp.arange(4096, dtype=jnp.float32), "small": jnp.arange(3), "k": jnp.ones(2)}


def test_save_with_keep_writes_the_kept_leaves_alone(tmp_path):
    """Keeping two of three leaves writes fewer bytes than the full file; reading it back
    with the dropped leaf allowed gives the kept leaves exactly and the template's for the
    dropped one, and the metadata says which leaves are kept."""
    tree = _tree()
    template = jax.tree.map(jnp.zeros_like, tree)
    keep = [False, True, True]  # tree_leaves order: big, k, small
    full = checkpoint.save(tmp_path / "full.npz", tree, {"n": 1})
    small = checkpoint.save(tmp_path / "small.npz", tree, {"n": 1}, keep=keep)
    assert small.stat().st_size < full.stat().st_size / 4
    loaded, meta = checkpoint.load(small, template, fill_missing=[True, False, False])
    assert meta["n"] == 1 and meta[checkpoint.KEPT] == [1, 2] and meta[checkpoint.TOTAL] == 3
    np.testing.assert_array_equal(loaded["big"], template["big"])
    np.testing.assert_array_equal(loaded["small"], tree["small"])
    np.testing.assert_array_equal(loaded["k"], tree["k"])


def test_keeping_every_leaf_writes_a_full_checkpoint(tmp_path):
    """``keep`` all True is the plain file: no compact metadata, readable by any reader."""
    tree = _tree()
    path = checkpoint.save(tmp_path / "x.npz", tree, keep=[True, True, True])
    assert checkpoint.KEPT not in checkpoint.read_meta(path)
    loaded, _ = checkpoint.load(path, tree)
    np.testing.assert_array_equal(loaded["big"], tree["big"])


def test_a_reader_is_never_handed_a_leaf_it_did_not_allow(tmp_path):
    """A compact file is refused by a reader that allows no filling, and by one whose mask
    does not cover a missing leaf (named in the message); ``keep`` of the wrong length or
    keeping nothing is refused at writing."""
    tree = _tree()
    path = checkpoint.save(tmp_path / "x.npz", tree, keep=[False, True, True])
    with pytest.raises(ValueError, match="compact"):
        checkpoint.load(path, tree)
    with pytest.raises(ValueError, match="cannot take from the template.*big"):
        checkpoint.load(path, tree, fill_missing=[False, True, True])
    with pytest.raises(ValueError, match="leaves"):
        checkpoint.save(tmp_path / "y.npz", tree, keep=[True, True])
    with pytest.raises(ValueError, match="nothing"):
        checkpoint.save(tmp_path / "y.npz", tree, keep=[False, False, False])


def test_filled_leaves_are_placed_like_loaded_ones(tmp_path):
    """A leaf taken from the template comes back on the template leaf's device, committed
    like every loaded leaf, so a compiled program sees one argument signature."""
    tree = _tree()
    path = checkpoint.save(tmp_path / "x.npz", tree, keep=[False, True, True])
    loaded, _ = checkpoint.load(path, tree, fill_missing=True)
    for x in jax.tree_util.tree_leaves(loaded):
        assert x.sharding == tree["big"].sharding and x.committed
