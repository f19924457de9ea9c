"""Tests of theory.problems: the constructors equal the reference files and mean what they say."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from theory.dpomdp_format import read_dpomdp
from theory.problems import broadcast_channel, dec_tiger

CASES = [("dectiger.dpomdp", dec_tiger), ("broadcastChannel.dpomdp", broadcast_channel)]


@pytest.mark.parametrize("exact", [False, True])
@pytest.mark.parametrize("filename, build", CASES)
def test_constructor_equals_shared_file(shared_dpomdp_dir, filename, build, exact):
    """Each constructor builds exactly the model of the MADP reference file (names, b0, T, O,
    expected R, discount), in float and in Fraction arithmetic."""
    parsed = read_dpomdp(shared_dpomdp_dir / filename, horizon=3, exact=exact)
    built = build(horizon=3, exact=exact).replace(name=parsed.name)
    assert built == parsed, built.difference(parsed)


def test_dec_tiger_semantics():
    """Listening keeps the tiger and is 0.85 accurate per agent; opening resets uniformly."""
    m = dec_tiger(horizon=2, exact=True)
    hear = m.observation[0, 0].sum(axis=2)  # agent 0's marginal: [tiger side, o0]
    assert hear.tolist() == [
        [Fraction(17, 20), Fraction(3, 20)],
        [Fraction(3, 20), Fraction(17, 20)],
    ]
    assert m.transition[0, 0, 0].tolist() == [1, 0]
    assert m.transition[0, 1, 0].tolist() == [Fraction(1, 2)] * 2
    assert m.reward[0, 0, 0] == -2 and m.reward[0, 2, 2] == 20 and m.reward[0, 0, 1] == -101
    assert dec_tiger(accuracy=0.5).observation[0, 0, 0, 0, 0] == pytest.approx(0.25)


def test_broadcast_channel_semantics():
    """Reward 1 exactly when a lone sender has a packet; a waiting full buffer stays full."""
    m = broadcast_channel(horizon=2, exact=True)
    SEND, WAIT = 0, 1
    for s, name in enumerate(m.states):
        b0, b1 = int(name[1]), int(name[2])
        assert m.reward[s, SEND, WAIT] == b0 and m.reward[s, WAIT, SEND] == b1
        assert m.reward[s, SEND, SEND] == 0 and m.reward[s, WAIT, WAIT] == 0
        if b0:  # agent 0 waits with a full buffer: it is full next step
            full0 = m.transition[s, WAIT, SEND].reshape(2, 2).sum(axis=1)[1]
            assert full0 == 1
    collide = m.observation[SEND, SEND, 0].astype(float)
    np.testing.assert_allclose(collide, [[0.81, 0.09], [0.09, 0.01]])
    assert m.initial.tolist() == [0, 0, 0, 1]


def test_constructors_take_a_channel():
    """A channel can be attached at construction; its alphabet is checked against the rate."""
    assert dec_tiger(messages=(2, 1), rates=(1.0, 0.0)).messages == (2, 1)
    with pytest.raises(ValueError, match="larger than its rate"):
        broadcast_channel(messages=(2, 2), rates=(1.0, 0.5))


def test_docstring_examples():
    """The module's docstring examples hold."""
    import doctest

    import theory.problems as module

    assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0
