"""Liveness of a function's inputs read off its jaxpr: the rules for plain equations, jit,
scan and conservative primitives, and soundness (an input reported unread changes nothing)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from empirics.ppo.liveness import read_leaves


def _flags(fn, *args):
    return [jax.tree_util.tree_leaves(t) for t in read_leaves(fn, *args)]


def test_unused_and_used_arguments_are_told_apart():
    """An argument no output depends on is unread; one an output passes through is read."""
    x, y, z = jnp.ones(3), jnp.ones(2), jnp.ones(())
    assert _flags(lambda x, y, z: (x * 2, z), x, y, z) == [[True], [False], [True]]


def test_jit_is_looked_into():
    """Inside a jit, an input the inner function drops stays unread (the jit is not taken
    as reading all its operands)."""
    inner = jax.jit(lambda a, b: a + 1)
    assert _flags(lambda a, b: inner(a, b), jnp.ones(2), jnp.ones(2)) == [[True], [False]]


def test_a_scan_carry_overwritten_before_it_is_read_is_unread():
    """A carry the body overwrites from the xs (and reads only after) is not read; a carry
    it passes through, or reads, is; a carry that feeds another carry is read through it."""

    def body(c, t):
        fresh, passed, acc, chained = c
        return (t * 2, passed, acc + fresh, fresh), None

    def f(c, xs):
        return jax.lax.scan(body, c, xs)[0]

    c = (jnp.ones(()), jnp.ones(()), jnp.ones(()), jnp.ones(()))
    (fresh, passed, acc, chained), xs = _flags(f, c, jnp.ones(4))
    # fresh is read (acc adds the initial fresh in the first iteration); chained is overwritten
    assert (fresh, passed, acc, chained) == (True, True, True, False) and xs == [True]

    def overwrite_only(c, xs):
        return jax.lax.scan(lambda c, t: ((t, c[1]), None), c, xs)[0]

    assert _flags(overwrite_only, (jnp.ones(()), jnp.ones(())), jnp.ones(3))[0] == [False, True]


def test_an_empty_scan_hands_its_carry_out():
    """With length 0 the initial carry is the output, so it is read even if every iteration
    would overwrite it."""
    f = lambda c, xs: jax.lax.scan(lambda c, t: (t, None), c, xs)[0]  # noqa: E731
    assert _flags(f, jnp.ones(()), jnp.ones(0))[0] == [True]


def test_other_loops_are_taken_as_reading_every_operand():
    """A while loop is handled conservatively: an operand its body ignores counts as read
    (sound, not exact)."""

    def f(x, ignored):
        return jax.lax.while_loop(lambda v: v[0] < 3, lambda v: (v[0] + 1, v[1]), (x, ignored))[0]

    assert _flags(f, jnp.zeros(()), jnp.zeros(()))[1] == [True]


def test_an_unread_leaf_may_hold_anything():
    """Soundness on a function with jit, scan and a while loop: replacing every leaf reported
    unread by NaN leaves every output unchanged, and at least one leaf is unread."""

    @jax.jit
    def step(s, t):
        pos = s["pos"] + s["vel"]
        return {"pos": pos, "vel": s["vel"] * 0.5, "seen": pos * 2, "last": t}, pos.sum()

    def f(s, xs):
        s, ys = jax.lax.scan(step, s, xs)
        n = jax.lax.while_loop(lambda k: k < s["pos"].sum(), lambda k: k + 1.0, 0.0)
        return s, ys, n

    s = {"pos": jnp.arange(3.0), "vel": jnp.ones(3), "seen": jnp.ones(3), "last": jnp.ones(())}
    xs = jnp.arange(5.0)
    (read, _) = read_leaves(f, s, xs)
    assert not read["seen"] and not read["last"] and read["pos"] and read["vel"]
    nan = jax.tree.map(lambda v, r: v if r else jnp.full_like(v, jnp.nan), s, read)
    for a, b in zip(jax.tree_util.tree_leaves(f(s, xs)), jax.tree_util.tree_leaves(f(nan, xs))):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def _scans(jaxpr):
    """Every scan equation of ``jaxpr`` and of the jaxprs inside its equations."""
    from jax.extend.core import ClosedJaxpr, Jaxpr

    for eqn in jaxpr.eqns:
        if eqn.primitive.name == "scan":
            yield eqn
        for v in eqn.params.values():
            for inner in v if isinstance(v, tuple | list) else (v,):
                if isinstance(inner, ClosedJaxpr | Jaxpr):
                    yield from _scans(getattr(inner, "jaxpr", inner))


def _with_consts_carry_xs(c, carry, xs):
    def body(k, x):
        a, b = k
        return (a + x * c, b * 2.0), (a, x + c)

    return jax.lax.scan(body, carry, xs)


@pytest.mark.parametrize("arena", ["toy", "uav_ugv"])
def test_the_scan_layout_read_off_the_avals_is_the_one_the_parameters_name(arena):
    """On the JAX here, which names ``num_consts``, ``num_carry`` and ``length``, the layout
    derived from the avals alone equals the named one at every scan of a trainer's update
    (rollout, epochs, minibatches) and of a scan with consts, a two-part carry, xs and ys;
    a machine whose JAX stops naming them (the GPU's 0.11.2 raised ``KeyError('num_consts')``)
    then reads the same layout."""
    from empirics.ppo import liveness
    from empirics.ppo.train import Trainer, seed_keys
    from tests.empirics.ppo.test_session import tiny

    trainer = Trainer(tiny(arena))
    state = jax.eval_shape(jax.vmap(trainer.init_one), seed_keys([0]))
    one = jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape[1:], x.dtype), state)
    toy = jax.make_jaxpr(_with_consts_carry_xs)(jnp.ones(3), (jnp.ones(3), 1.0), jnp.ones((5, 3)))
    scans = [*_scans(jax.make_jaxpr(trainer.update_one)(one).jaxpr), *_scans(toy.jaxpr)]
    assert len(scans) >= 4
    for eqn in scans:
        named = liveness.scan_layout(eqn)
        assert liveness.scan_layout(eqn, from_params=False) == named
        assert named[:3] == (
            eqn.params["num_consts"],
            eqn.params["num_carry"],
            eqn.params["length"],
        )


def test_a_scan_without_its_count_parameters_has_the_same_live_inputs():
    """The same scan equation with ``num_consts``, ``num_carry`` and ``length`` removed from
    its parameters gives the same live inputs, for every choice of live outputs; one
    without a body jaxpr is refused with an error naming the parameters it has."""
    from types import SimpleNamespace

    from empirics.ppo import liveness

    closed = jax.make_jaxpr(_with_consts_carry_xs)(
        jnp.ones(3), (jnp.ones(3), 1.0), jnp.ones((5, 3))
    )
    (eqn,) = list(_scans(closed.jaxpr))
    bare = eqn.replace(
        params={
            k: v for k, v in eqn.params.items() if k not in ("num_consts", "num_carry", "length")
        }
    )
    n_out = len(eqn.outvars)
    for mask in range(1, 2**n_out):
        out = [bool(mask >> j & 1) for j in range(n_out)]
        assert liveness._scan_live_inputs(bare, out) == liveness._scan_live_inputs(eqn, out)
    eqn = SimpleNamespace(
        params={"num_carry": 1, "length": 3, "consts_n": 2}, invars=[], outvars=[]
    )
    with pytest.raises(ValueError, match="without a body jaxpr .*parameters: consts_n, length"):
        liveness._scan_live_inputs(eqn, [True])
