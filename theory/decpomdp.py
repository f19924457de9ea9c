r"""The finite two-agent Dec-POMDP with a rate-limited broadcast channel.

A :class:`DecPOMDP` bundles

* states :math:`\mathcal S`, per-agent actions :math:`\mathcal A^0, \mathcal A^1` and
  observations :math:`\mathcal O^0, \mathcal O^1` (names as tuples of strings; the arrays are
  indexed by position);
* the initial distribution ``initial[s]`` :math:`= b_0(s)`;
* the transition kernel ``transition[s, a0, a1, s']`` :math:`= P(s' \mid s, a^0, a^1)`;
* the observation kernel ``observation[a0, a1, s', o0, o1]``
  :math:`= P(o^0, o^1 \mid a^0, a^1, s')` (the joint observation received after the joint
  action moved the state to :math:`s'`);
* the expected immediate reward ``reward[s, a0, a1]`` :math:`= r(s, a^0, a^1)`, and optionally
  the full form ``reward_full[s, a0, a1, s', o0, o1]`` of ``.dpomdp`` files, whose expectation
  :math:`r(s,a) = \sum_{s',o} T(s'|s,a)\, O(o|a,s')\, R(s,a,s',o)` is ``reward``;
* the horizon :math:`H \ge 1`, the discount :math:`\gamma \in [0, 1]`;
* a message alphabet per agent, ``messages = (|M^0|, |M^1|)`` (1 = silent), with its rate in
  bits ``rates = (R_0, R_1)``, constrained by :math:`|M^i| \le 2^{R_i}` (assumption A10).

Messages are broadcast and delivered within the step (assumption A8): at step ``t`` each agent
sends a message that may depend on its own observations and on all earlier messages, both
messages reach both agents at once, and then each agent acts. :mod:`theory.evaluate` spells out
the information structure exactly. Agent 0 is the sender by convention only: either agent may
have a non-trivial alphabet.

Arrays are either ``float64`` or object arrays of :class:`fractions.Fraction` (exact models, for
reproducing tables to the last digit). Every array is copied and made read-only; the object is
frozen, so a model never changes after validation. Stochastic rows must sum to one exactly for
Fractions and to within :data:`FLOAT_TOLERANCE` for floats; any violation raises
:class:`DecPOMDPError` (a :class:`ValueError`) naming the model, the array and the entry.

>>> m = DecPOMDP(
...     states=("s",), actions=(("a",), ("b",)), observations=(("o",), ("p",)),
...     initial=[1.0], transition=[[[[1.0]]]], observation=[[[[[1.0]]]]], reward=[[[2.0]]],
...     horizon=3,
... )
>>> m.n_states, m.n_actions, m.n_observations
(1, (1, 1), (1, 1))
>>> m.with_channel((2, 1)).rates
(1.0, 0.0)
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = [
    "FLOAT_TOLERANCE",
    "DecPOMDP",
    "DecPOMDPError",
    "as_table",
    "expected_reward",
    "is_exact",
]

#: Absolute tolerance on the row sums of float stochastic arrays.
FLOAT_TOLERANCE = 1e-9


class DecPOMDPError(ValueError):
    """An invalid Dec-POMDP; the message names the model, the array and the entry."""


def is_exact(array: np.ndarray) -> bool:
    """True when ``array`` is an object array (of :class:`~fractions.Fraction`)."""
    return array.dtype == object


def as_table(value: Any, what: str) -> np.ndarray:
    """Convert ``value`` to a float64 array, or to an object array of Fractions.

    An input with at least one :class:`~fractions.Fraction` becomes an object array of
    Fractions (ints are promoted exactly; a float beside a Fraction is refused, since it would
    silently lose exactness). Anything else numeric becomes ``float64``.

    >>> as_table([Fraction(1, 2), 1], "x")
    array([Fraction(1, 2), Fraction(1, 1)], dtype=object)
    >>> as_table([1, 2], "x").dtype
    dtype('float64')
    """
    if isinstance(value, np.ndarray) and value.dtype != object:
        if value.dtype.kind not in "fiu":
            raise TypeError(f"{what}: expected a numeric array, got dtype {value.dtype}")
        return np.array(value, dtype=np.float64)
    arr = np.array(value, dtype=object)
    flat = arr.reshape(-1)
    if any(isinstance(x, Fraction) for x in flat):
        out = np.empty(arr.shape, dtype=object)
        out_flat = out.reshape(-1)
        for k, x in enumerate(flat):
            if isinstance(x, bool) or not isinstance(x, numbers.Rational):
                raise TypeError(
                    f"{what}: mixes Fractions with {type(x).__name__} {x!r} at flat index {k}; "
                    "give all entries as Fractions (or ints) for an exact model"
                )
            out_flat[k] = Fraction(x)
        return out
    for k, x in enumerate(flat):
        if isinstance(x, bool) or not isinstance(x, numbers.Real):
            raise TypeError(f"{what}: non-numeric entry {x!r} at flat index {k}")
    return np.array(arr.tolist() if arr.ndim else arr.item(), dtype=np.float64).reshape(arr.shape)


def expected_reward(
    transition: np.ndarray, observation: np.ndarray, reward_full: np.ndarray
) -> np.ndarray:
    r"""Marginalise ``R[s,a0,a1,s',o0,o1]`` to :math:`r(s,a)=\sum_{s',o}T(s'|s,a)O(o|a,s')R`.

    Works for float and Fraction arrays alike (exact for Fractions).

    >>> T = np.ones((1, 1, 1, 1)); O = np.full((1, 1, 1, 1, 2), 0.5)
    >>> expected_reward(T, O, np.array([[[[[[1.0, 3.0]]]]]]))
    array([[[2.]]])
    """
    if is_exact(transition) or is_exact(observation) or is_exact(reward_full):
        S, A0, A1 = transition.shape[:3]
        out = np.empty((S, A0, A1), dtype=object)
        for s in range(S):
            for a0 in range(A0):
                for a1 in range(A1):
                    out[s, a0, a1] = sum(
                        (
                            transition[s, a0, a1, t]
                            * observation[a0, a1, t, o0, o1]
                            * reward_full[s, a0, a1, t, o0, o1]
                            for t in range(transition.shape[3])
                            for o0 in range(observation.shape[3])
                            for o1 in range(observation.shape[4])
                        ),
                        Fraction(0),
                    )
        return out
    return np.einsum("sabt,abtxy,sabtxy->sab", transition, observation, reward_full)


def _names(value: Any, what: str, model: str) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence):
        raise TypeError(f"DecPOMDP {model!r}: {what} must be a sequence of names, got {value!r}")
    names = tuple(value)
    if not names:
        raise DecPOMDPError(f"DecPOMDP {model!r}: {what} is empty; need at least one name")
    for n in names:
        if not isinstance(n, str) or not n:
            raise TypeError(f"DecPOMDP {model!r}: {what} has a non-string or empty name {n!r}")
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise DecPOMDPError(f"DecPOMDP {model!r}: {what} has duplicate names {dup}")
    return names


def _pair(value: Any, what: str, model: str) -> tuple[Any, Any]:
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) != 2:
        raise DecPOMDPError(
            f"DecPOMDP {model!r}: {what} must give one entry per agent (two), got {value!r}"
        )
    return value[0], value[1]


@dataclass(frozen=True, eq=False)
class DecPOMDP:
    """A validated, immutable finite two-agent Dec-POMDP with a broadcast channel.

    Parameters
    ----------
    states, actions, observations
        Names; ``actions`` and ``observations`` are pairs (agent 0, agent 1).
    initial : array (S,)
        :math:`b_0(s)`.
    transition : array (S, A0, A1, S)
        :math:`T(s' \\mid s, a^0, a^1)`; each ``transition[s, a0, a1, :]`` sums to one.
    observation : array (A0, A1, S, O0, O1)
        :math:`O(o^0, o^1 \\mid a^0, a^1, s')`; each ``observation[a0, a1, s', :, :]`` sums to
        one.
    reward : array (S, A0, A1)
        Expected immediate reward.
    horizon : int
        Number of decision steps :math:`H \\ge 1`.
    discount : float
        :math:`\\gamma \\in [0, 1]`; stored as a Fraction when it is rational (an int or a
        Fraction) and the tables are exact, else as a float.
    messages : (int, int)
        Alphabet sizes :math:`|M^0|, |M^1| \\ge 1` (1 = silent).
    rates : (float, float)
        Rates in bits with :math:`|M^i| \\le 2^{R_i}`.
    name : str
        Used in error messages and reports.
    reward_full : array (S, A0, A1, S, O0, O1) or None
        The ``.dpomdp`` reward form; when given, ``reward`` must be its expectation.

    Raises
    ------
    DecPOMDPError
        A shape mismatch, a negative probability, a row not summing to one, a non-finite
        reward, an alphabet larger than the rate allows, a horizon below one, a discount
        outside [0, 1].
    TypeError
        Names or entries of the wrong type.
    """

    states: tuple[str, ...]
    actions: tuple[tuple[str, ...], tuple[str, ...]]
    observations: tuple[tuple[str, ...], tuple[str, ...]]
    initial: np.ndarray
    transition: np.ndarray
    observation: np.ndarray
    reward: np.ndarray
    horizon: int = 1
    discount: float = 1.0
    messages: tuple[int, int] = (1, 1)
    rates: tuple[float, float] = (0.0, 0.0)
    name: str = "decpomdp"
    reward_full: np.ndarray | None = field(default=None)

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        name = self.name
        if not isinstance(name, str):
            raise TypeError(f"DecPOMDP name must be a string, got {name!r}")
        where = f"DecPOMDP {name!r}"
        put = object.__setattr__

        states = _names(self.states, "states", name)
        a_raw = _pair(self.actions, "actions", name)
        o_raw = _pair(self.observations, "observations", name)
        actions = (
            _names(a_raw[0], "actions of agent 0", name),
            _names(a_raw[1], "actions of agent 1", name),
        )
        observations = (
            _names(o_raw[0], "observations of agent 0", name),
            _names(o_raw[1], "observations of agent 1", name),
        )
        put(self, "states", states)
        put(self, "actions", actions)
        put(self, "observations", observations)
        S = len(states)
        A0, A1 = (len(a) for a in actions)
        O0, O1 = (len(o) for o in observations)

        tables = {
            "initial": (S,),
            "transition": (S, A0, A1, S),
            "observation": (A0, A1, S, O0, O1),
            "reward": (S, A0, A1),
        }
        if self.reward_full is not None:
            tables["reward_full"] = (S, A0, A1, S, O0, O1)
        arrays: dict[str, np.ndarray] = {}
        for key, shape in tables.items():
            arr = as_table(getattr(self, key), f"{where}: {key}")
            if arr.shape != shape:
                raise DecPOMDPError(
                    f"{where}: {key} has shape {arr.shape}, expected {shape} from "
                    f"{S} states, actions {A0}x{A1}, observations {O0}x{O1}"
                )
            arrays[key] = arr

        self._check_stochastic(arrays["initial"], 0, "initial", lambda idx: "b0")
        self._check_stochastic(
            arrays["transition"],
            3,
            "transition",
            lambda idx: f"T[s={states[idx[0]]}, a={_ja(actions, idx[1], idx[2])}, :]",
        )
        self._check_stochastic(
            arrays["observation"],
            3,
            "observation",
            lambda idx: f"O[a={_ja(actions, idx[0], idx[1])}, s'={states[idx[2]]}, :, :]",
        )
        for key in ("reward", "reward_full"):
            if key in arrays and not is_exact(arrays[key]):
                bad = np.argwhere(~np.isfinite(arrays[key]))
                if bad.size:
                    idx = tuple(int(i) for i in bad[0])
                    raise DecPOMDPError(f"{where}: {key} has a non-finite entry at index {idx}")
        if "reward_full" in arrays:
            marg = expected_reward(
                arrays["transition"], arrays["observation"], arrays["reward_full"]
            )
            diff = _max_abs_diff(marg, arrays["reward"])
            if diff > (0 if _all_exact(marg, arrays["reward"]) else FLOAT_TOLERANCE):
                raise DecPOMDPError(
                    f"{where}: reward is not the expectation of reward_full "
                    f"(largest difference {float(diff):.3g}); build it with "
                    "DecPOMDP.from_full_reward"
                )
        for key, arr in arrays.items():
            arr.setflags(write=False)
            put(self, key, arr)

        h = self.horizon
        if isinstance(h, bool) or not isinstance(h, numbers.Integral):
            raise TypeError(f"{where}: horizon must be an int, got {h!r}")
        if h < 1:
            raise DecPOMDPError(f"{where}: horizon is {h}; it must be at least 1")
        put(self, "horizon", int(h))

        g = self.discount
        if isinstance(g, bool) or not isinstance(g, numbers.Real):
            raise TypeError(f"{where}: discount must be a real number, got {g!r}")
        if not (0 <= g <= 1):
            raise DecPOMDPError(f"{where}: discount is {g}; it must lie in [0, 1]")
        # Exact models keep a rational discount exact (an int 1 becomes Fraction(1)).
        exact_tables = all(is_exact(arrays[k]) for k in ("transition", "observation", "reward"))
        rational = isinstance(g, numbers.Rational)
        put(self, "discount", Fraction(g) if rational and exact_tables else float(g))

        m_raw = _pair(self.messages, "messages", name)
        r_raw = _pair(self.rates, "rates", name)
        msgs = []
        rates = []
        for i in range(2):
            m, r = m_raw[i], r_raw[i]
            if isinstance(m, bool) or not isinstance(m, numbers.Integral):
                raise TypeError(f"{where}: messages[{i}] must be an int, got {m!r}")
            if m < 1:
                raise DecPOMDPError(
                    f"{where}: agent {i} has {m} messages; an alphabet has at least one "
                    "(1 = silent)"
                )
            if isinstance(r, bool) or not isinstance(r, numbers.Real) or not math.isfinite(r):
                raise TypeError(f"{where}: rates[{i}] must be a finite real, got {r!r}")
            if r < 0:
                raise DecPOMDPError(f"{where}: rates[{i}] is {r}; a rate is at least 0 bits")
            if math.log2(m) > float(r) + 1e-12:
                raise DecPOMDPError(
                    f"{where}: agent {i} has an alphabet of {m} messages, larger than its rate "
                    f"of {float(r)} bits allows (|M^{i}| <= 2^R_{i} = {2.0 ** float(r):g})"
                )
            msgs.append(int(m))
            rates.append(float(r))
        put(self, "messages", (msgs[0], msgs[1]))
        put(self, "rates", (rates[0], rates[1]))

    def _check_stochastic(self, arr: np.ndarray, n_index: int, key: str, label) -> None:
        """Rows over the trailing axes (after ``n_index`` leading ones) sum to one."""
        where = f"DecPOMDP {self.name!r}"
        exact = is_exact(arr)
        if exact:
            flat = arr.reshape(-1)
            for k, x in enumerate(flat):
                if x < 0:
                    idx = tuple(int(i) for i in np.unravel_index(k, arr.shape))
                    raise DecPOMDPError(
                        f"{where}: {key} has a negative probability {x} at index {idx}"
                    )
        else:
            if not np.all(np.isfinite(arr)):
                idx = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
                raise DecPOMDPError(f"{where}: {key} has a non-finite entry at index {idx}")
            neg = np.argwhere(arr < 0)
            if neg.size:
                idx = tuple(int(i) for i in neg[0])
                raise DecPOMDPError(
                    f"{where}: {key} has a negative probability {arr[idx]:.6g} at index {idx}"
                )
        lead = arr.shape[:n_index]
        rows = arr.reshape((*lead, -1))
        for idx in np.ndindex(*lead):
            row = rows[idx]
            total = sum(row, Fraction(0)) if exact else float(np.sum(row))
            ok = total == 1 if exact else abs(total - 1.0) <= FLOAT_TOLERANCE
            if not ok:
                raise DecPOMDPError(f"{where}: {key} row {label(idx)} sums to {total}, not 1")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_full_reward(cls, *, reward_full: Any, **kwargs: Any) -> DecPOMDP:
        """Build a model from ``R[s,a0,a1,s',o0,o1]``, computing the expected ``reward``."""
        name = kwargs.get("name", "decpomdp")
        T = as_table(kwargs["transition"], f"DecPOMDP {name!r}: transition")
        O = as_table(kwargs["observation"], f"DecPOMDP {name!r}: observation")
        Rf = as_table(reward_full, f"DecPOMDP {name!r}: reward_full")
        if T.ndim != 4 or O.ndim != 5 or Rf.shape != (*T.shape, *O.shape[3:]):
            raise DecPOMDPError(
                f"DecPOMDP {name!r}: reward_full has shape {Rf.shape}; expected "
                f"(S, A0, A1, S, O0, O1) matching transition {T.shape} and observation {O.shape}"
            )
        kwargs["transition"], kwargs["observation"] = T, O
        return cls(reward=expected_reward(T, O, Rf), reward_full=Rf, **kwargs)

    def replace(self, **changes: Any) -> DecPOMDP:
        """A validated copy with some fields changed (:func:`dataclasses.replace`)."""
        return dataclasses.replace(self, **changes)

    def with_horizon(self, horizon: int) -> DecPOMDP:
        """The same model at another horizon."""
        return self.replace(horizon=horizon)

    def with_discount(self, discount: float) -> DecPOMDP:
        """The same model with another discount."""
        return self.replace(discount=discount)

    def with_channel(
        self, messages: tuple[int, int], rates: tuple[float, float] | None = None
    ) -> DecPOMDP:
        """The same model with message alphabets; ``rates`` default to ``log2 |M^i|`` bits."""
        if rates is None:
            rates = tuple(math.log2(m) if isinstance(m, int) and m >= 1 else 0.0 for m in messages)
        return self.replace(messages=messages, rates=rates)

    # ------------------------------------------------------------------ views
    @property
    def n_states(self) -> int:
        """:math:`|\\mathcal S|`."""
        return len(self.states)

    @property
    def n_actions(self) -> tuple[int, int]:
        """:math:`(|\\mathcal A^0|, |\\mathcal A^1|)`."""
        return (len(self.actions[0]), len(self.actions[1]))

    @property
    def n_observations(self) -> tuple[int, int]:
        """:math:`(|\\mathcal O^0|, |\\mathcal O^1|)`."""
        return (len(self.observations[0]), len(self.observations[1]))

    @property
    def exact(self) -> bool:
        """True when every probability and reward table holds Fractions."""
        return all(
            is_exact(a) for a in (self.initial, self.transition, self.observation, self.reward)
        )

    def as_float(self) -> DecPOMDP:
        """A float64 copy (the identity on float models)."""

        def conv(a):
            return None if a is None else np.array(a, dtype=np.float64)

        return self.replace(
            initial=conv(self.initial),
            transition=conv(self.transition),
            observation=conv(self.observation),
            reward=conv(self.reward),
            reward_full=conv(self.reward_full),
            discount=float(self.discount),
        )

    def as_fraction(self, max_denominator: int | None = None) -> DecPOMDP:
        """An exact copy: floats become Fractions (via their shortest decimal ``repr``).

        ``Fraction(repr(x))`` maps a float written as ``0.7225`` to ``289/400``, which is what a
        decimal model meant; ``max_denominator`` further bounds the denominators. The result is
        re-validated, so rows that summed to one only within the float tolerance are refused.
        """

        def frac(x):
            f = x if isinstance(x, Fraction) else Fraction(repr(float(x)))
            return f.limit_denominator(max_denominator) if max_denominator else f

        def conv(a):
            if a is None:
                return None
            out = np.empty(a.shape, dtype=object)
            for idx in np.ndindex(*a.shape):
                out[idx] = frac(a[idx])
            return out

        return self.replace(
            initial=conv(self.initial),
            transition=conv(self.transition),
            observation=conv(self.observation),
            reward=conv(self.reward),
            reward_full=conv(self.reward_full),
            discount=frac(self.discount),
        )

    # ------------------------------------------------------------------ comparison
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DecPOMDP):
            return NotImplemented
        return self.equals(other, tol=0.0)

    __hash__ = None  # type: ignore[assignment]

    def equals(self, other: DecPOMDP, tol: float = 0.0, *, compare_full: bool = False) -> bool:
        """Same names, horizon, discount, channel, and tables equal within ``tol``.

        ``reward_full`` is compared only when ``compare_full`` (two files may write the same
        expected reward in different full forms).
        """
        if (
            self.states != other.states
            or self.actions != other.actions
            or self.observations != other.observations
            or self.horizon != other.horizon
            or self.messages != other.messages
            or abs(float(self.discount) - float(other.discount)) > tol
            or any(abs(a - b) > 1e-12 for a, b in zip(self.rates, other.rates))
        ):
            return False
        keys = ["initial", "transition", "observation", "reward"]
        if compare_full:
            keys.append("reward_full")
        for key in keys:
            a, b = getattr(self, key), getattr(other, key)
            if a is None or b is None:
                if a is not b:
                    return False
                continue
            if a.shape != b.shape or _max_abs_diff(a, b) > tol:
                return False
        return True

    def difference(self, other: DecPOMDP) -> dict[str, float]:
        """Largest absolute difference per table (for reporting a mismatch)."""
        out: dict[str, float] = {}
        for key in ("initial", "transition", "observation", "reward"):
            a, b = getattr(self, key), getattr(other, key)
            out[key] = float(_max_abs_diff(a, b)) if a.shape == b.shape else math.inf
        return out

    def __repr__(self) -> str:
        return (
            f"DecPOMDP(name={self.name!r}, states={self.n_states}, actions={self.n_actions}, "
            f"observations={self.n_observations}, horizon={self.horizon}, "
            f"discount={self.discount}, messages={self.messages}, rates={self.rates}, "
            f"exact={self.exact})"
        )


def _ja(actions, a0: int, a1: int) -> str:
    return f"({actions[0][a0]}, {actions[1][a1]})"


def _all_exact(*arrays: np.ndarray) -> bool:
    return all(is_exact(a) for a in arrays)


def _max_abs_diff(a: np.ndarray, b: np.ndarray):
    if a.size == 0:
        return 0
    if _all_exact(a, b):
        return max(abs(x - y) for x, y in zip(a.reshape(-1), b.reshape(-1)))
    return float(np.max(np.abs(np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64))))
