r"""The package's own constructors of the two standard benchmark Dec-POMDPs.

Both are built from their verbal definitions (not from a file); the tests check that each equals
the MADP reference file in ``../shared/data/dpomdp/`` where that is present. Every number is
built exactly (Fractions) and converted to float64 unless ``exact=True``.

Dec-Tiger (Nair et al., 2003)
    A tiger is behind the left or the right door, equally likely. Each agent listens or opens a
    door. Listening (by both) keeps the tiger where it is and each agent independently hears it
    on its true side with probability ``accuracy`` (0.85); any opening resets the tiger
    uniformly and the observations are uninformative. Rewards per step: both listen -2; both
    open the tiger-free door +20; both open the tiger's door -50; they open different doors
    -100; one listens while the other opens the tiger-free door +9, the tiger's door -101.

Broadcast channel (Hansen, Bernstein and Zilberstein, 2004)
    Two nodes share a channel; a node's buffer holds at most one packet. The state records the
    two buffers (``S<b0><b1>``, 1 = full). Per step a node sends or waits; the team earns 1 when
    exactly one node sends and its buffer was full. A sending node's buffer is full at the next
    step with probability ``arrival[i]`` (0.9 and 0.1): what it held is gone, a new packet may
    arrive. A waiting node keeps a full buffer, and an empty one fills with probability
    ``arrival[i]``; the nodes' buffers evolve independently. Each node observes whether there was
    a collision (both sent), correctly with probability ``accuracy`` (0.9), independently. The
    start state is ``S11``.

>>> tiger = dec_tiger(horizon=2)
>>> tiger.n_states, tiger.n_actions, tiger.n_observations
(2, (3, 3), (2, 2))
>>> float(tiger.reward[0, 1, 1]), float(tiger.reward[1, 1, 1])
(-50.0, 20.0)
>>> broadcast_channel(horizon=3, exact=True).transition[3, 1, 0, 2]  # S11, wait send -> S10
Fraction(9, 10)
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from theory.decpomdp import DecPOMDP

__all__ = ["broadcast_channel", "dec_tiger"]


def _frac(x) -> Fraction:
    return x if isinstance(x, Fraction) else Fraction(repr(float(x)) if isinstance(x, float) else x)


def _finish(exact: bool, **kwargs) -> DecPOMDP:
    model = DecPOMDP(**kwargs)
    return model if exact else model.as_float()


def dec_tiger(
    horizon: int = 1,
    *,
    accuracy=Fraction(85, 100),
    discount=1,
    exact: bool = False,
    messages: tuple[int, int] = (1, 1),
    rates: tuple[float, float] = (0.0, 0.0),
) -> DecPOMDP:
    """The two-agent tiger problem (see the module docstring).

    Parameters
    ----------
    horizon
        Decision steps.
    accuracy
        Probability that a listening agent hears the tiger on its true side.
    discount
        The discount factor (1 in the benchmark).
    exact
        Keep Fraction tables; else float64.
    messages, rates
        An optional broadcast channel (silent by default).
    """
    q = _frac(accuracy)
    states = ("tiger-left", "tiger-right")
    acts = ("listen", "open-left", "open-right")
    obs = ("hear-left", "hear-right")
    LISTEN, LEFT, RIGHT = 0, 1, 2
    zero, half, quarter = Fraction(0), Fraction(1, 2), Fraction(1, 4)

    T = np.full((2, 3, 3, 2), half, dtype=object)
    for s in range(2):
        T[s, LISTEN, LISTEN, :] = [Fraction(int(s == t)) for t in range(2)]

    O = np.full((3, 3, 2, 2, 2), quarter, dtype=object)
    for t in range(2):  # tiger side after the step; hear-left = 0 matches tiger-left = 0
        for o0 in range(2):
            for o1 in range(2):
                p0 = q if o0 == t else 1 - q
                p1 = q if o1 == t else 1 - q
                O[LISTEN, LISTEN, t, o0, o1] = p0 * p1

    def single(s: int, a: int) -> Fraction:
        """Reward when one agent listens and the other takes ``a``."""
        tiger_door = LEFT if s == 0 else RIGHT
        return Fraction(-101) if a == tiger_door else Fraction(9)

    R = np.full((2, 3, 3), zero, dtype=object)
    for s in range(2):
        tiger_door = LEFT if s == 0 else RIGHT
        for a0 in range(3):
            for a1 in range(3):
                if a0 == LISTEN and a1 == LISTEN:
                    r = Fraction(-2)
                elif a0 == LISTEN:
                    r = single(s, a1)
                elif a1 == LISTEN:
                    r = single(s, a0)
                elif a0 != a1:
                    r = Fraction(-100)
                else:
                    r = Fraction(-50) if a0 == tiger_door else Fraction(20)
                R[s, a0, a1] = r

    return _finish(
        exact,
        states=states,
        actions=(acts, acts),
        observations=(obs, obs),
        initial=np.array([half, half], dtype=object),
        transition=T,
        observation=O,
        reward=R,
        horizon=horizon,
        discount=_frac(discount),
        messages=messages,
        rates=rates,
        name="dec-tiger",
    )


def broadcast_channel(
    horizon: int = 1,
    *,
    arrival=(Fraction(9, 10), Fraction(1, 10)),
    accuracy=Fraction(9, 10),
    discount=1,
    exact: bool = False,
    messages: tuple[int, int] = (1, 1),
    rates: tuple[float, float] = (0.0, 0.0),
) -> DecPOMDP:
    """The two-node broadcast channel (see the module docstring).

    Parameters
    ----------
    horizon
        Decision steps.
    arrival
        Per-node probability that the buffer is full at the next step after sending (or after
        waiting with an empty buffer).
    accuracy
        Probability that a node observes the collision indicator correctly.
    discount, exact, messages, rates
        As in :func:`dec_tiger`.
    """
    p = (_frac(arrival[0]), _frac(arrival[1]))
    q = _frac(accuracy)
    states = tuple(f"S{b0}{b1}" for b0 in (0, 1) for b1 in (0, 1))  # S00 S01 S10 S11
    acts = ("send", "wait")
    obs = ("Collision", "No-Collision")
    SEND = 0

    def buffers(s: int) -> tuple[int, int]:
        return divmod(s, 2)

    def full_next(i: int, full: int, sends: bool) -> Fraction:
        """P(node i's buffer is full at the next step)."""
        if sends or not full:
            return p[i]
        return Fraction(1)

    T = np.empty((4, 2, 2, 4), dtype=object)
    O = np.empty((2, 2, 4, 2, 2), dtype=object)
    R = np.empty((4, 2, 2), dtype=object)
    for a0 in range(2):
        for a1 in range(2):
            collision = a0 == SEND and a1 == SEND
            for s in range(4):
                b = buffers(s)
                f0 = full_next(0, b[0], a0 == SEND)
                f1 = full_next(1, b[1], a1 == SEND)
                for t in range(4):
                    n0, n1 = buffers(t)
                    T[s, a0, a1, t] = (f0 if n0 else 1 - f0) * (f1 if n1 else 1 - f1)
                lone = (a0 == SEND) != (a1 == SEND)
                sender_full = b[0] if a0 == SEND else b[1]
                R[s, a0, a1] = Fraction(int(lone and bool(sender_full)))
            for t in range(4):
                for o0 in range(2):
                    for o1 in range(2):
                        c0 = q if (o0 == 0) == collision else 1 - q
                        c1 = q if (o1 == 0) == collision else 1 - q
                        O[a0, a1, t, o0, o1] = c0 * c1

    initial = np.array([Fraction(int(s == 3)) for s in range(4)], dtype=object)
    return _finish(
        exact,
        states=states,
        actions=(acts, acts),
        observations=(obs, obs),
        initial=initial,
        transition=T,
        observation=O,
        reward=R,
        horizon=horizon,
        discount=_frac(discount),
        messages=messages,
        rates=rates,
        name="broadcast-channel",
    )
