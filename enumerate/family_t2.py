r"""The T2 families: ``healing``, ``flag`` and ``chain``, as exact Dec-POMDPs with a deployed code.

Every family is a two-agent :class:`theory.decpomdp.DecPOMDP` in Fractions. Agent 0 (the
sender) watches the state and has one action (it only talks); agent 1 (the receiver) sees
nothing itself and earns reward 1 for naming the current cell (chain) or failure mode
(healing, flag), 0 otherwise. Transitions and observations do not depend on actions, so the
receiver's best policy given any information is greedy on its belief, and the value of an
information structure is :math:`\sum_{t<H} \mathbb E[\max_a \beta_t \cdot r_a]`.

The *rate-limited channel* is a fixed per-step code ``code[o, m]`` :math:`= q(m \mid o)` on
the sender's current observation with fewer letters than the sender's view has values; the
model's ``messages`` / ``rates`` record that alphabet (agent 1 is silent). The *compression
loss* :math:`J^\star(H) - J(H)` compares the omniscient receiver (acting on
:math:`\beta_t = P(s_t \mid o_{1:t})`) with the deployed one (acting on the common belief
:math:`\hat\beta_t = P(s_t \mid m_{1:t})`); :mod:`enumerate.sweep_t2` computes it exactly.

Timing follows the Dec-POMDP convention: :math:`s_0 \sim b_0` is decided on with no
observation (so step 0 loses nothing), then each step moves the state and the sender observes
the new one.

Why a *per-step* code. T2 bounds the loss of a deployed pair whose code injects a per-step
distortion. A code allowed to depend on the whole history could, in the flag family, spend
later steps announcing the failure mode (an absorbing event needs only a bounded number of
bits in total), and the quadratic regime would vanish; the rate deficit that makes the flag
quadratic is a deficit *per step*, which is what these codes have.

What the channel cannot carry, and the distortion that injects (the terms of
:func:`theory.dobrushin.error_profile`, checked exactly in the tests):

* healing / flag: the failure *mode*, which the sender sees only at the step it happens. The
  per-step distortion is :math:`\varepsilon_t = \tfrac12 P(\text{failure event at } t) \le
  \varepsilon/2`; nothing afterwards re-synchronises the receiver, so the error propagates
  with factor exactly :math:`1 - \lambda` (a repair resets both beliefs):
  :math:`e_t = (1-\lambda)e_{t-1} + \varepsilon_t`. At :math:`\lambda = 0` it accumulates,
  :math:`e_t \approx \varepsilon t/2`, and the loss :math:`\sum_t e_t` is quadratic.
* chain: the cell's position within its block. Every sighting injects
  :math:`\varepsilon_t = (1-\eta)(1 - n_{blocks}/n_{cells})`, but the next sighting
  re-synchronises both beliefs, so the error propagates with factor exactly
  :math:`\eta(1-\lambda)`, far below ρ: :math:`e_t` settles at
  :math:`\bar\varepsilon / (1 - \eta(1-\lambda))` and the loss is linear in :math:`H`.

ρ of each family, from :func:`theory.dobrushin.rho_of_model` (the joint observation kernel is
the sender's view, since the receiver observes nothing):

* healing(λ): :math:`\mathfrak d(T) = \lambda` (the two failure rows share only the repair
  mass), :math:`\mathfrak d(Z) = 0` (the sender's views of ``ok`` and of a fresh failure are
  disjoint), so :math:`\rho = 2(1-\lambda)` for :math:`\lambda \le 1 - \varepsilon`.
* flag: healing at :math:`\lambda = 0`, :math:`\rho = 2`.
* chain(λ, η): :math:`T = (1-\lambda) I + \lambda U` has :math:`\mathfrak d(T) = \lambda`; the
  erasure view shares only the erasure symbol between cells, :math:`\mathfrak d(Z) = \eta`; so
  :math:`\rho = (1-\lambda)(2-\eta)`.

>>> f = healing("3/4")
>>> f.rho, f.rho_formula
(Fraction(1, 2), Fraction(1, 2))
>>> chain("1/2", "1/4").rho
Fraction(7, 8)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from theory.decpomdp import DecPOMDP
from theory.dobrushin import FilterInstance, rho_of_model

__all__ = [
    "DEFAULT_HAZARD",
    "PerStepCodeSender",
    "T2Family",
    "chain",
    "exact_fraction",
    "flag",
    "healing",
]

#: Per-step failure probability ε of the healing/flag families. Small enough that the flag's
#: failure probability by the largest fitted horizon stays small (ε·128 ≈ 0.13), i.e. the
#: fitted window sits before saturation, where Ω(min(εH², H)) is εH².
DEFAULT_HAZARD = Fraction(1, 1000)


def exact_fraction(x: Any, what: str) -> Fraction:
    """``x`` as a Fraction; floats go through their shortest ``repr`` (0.9 -> 9/10).

    >>> exact_fraction(0.9, "lam"), exact_fraction("1/4", "eta")
    (Fraction(9, 10), Fraction(1, 4))
    """
    if isinstance(x, bool):
        raise TypeError(f"{what}: expected a number, got {x!r}")
    if isinstance(x, Fraction):
        return x
    if isinstance(x, int):
        return Fraction(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            raise ValueError(f"{what}: must be finite, got {x!r}")
        return Fraction(repr(x))
    if isinstance(x, str):
        try:
            return Fraction(x)
        except ValueError as err:
            raise ValueError(f"{what}: cannot read {x!r} as a number") from err
    raise TypeError(f"{what}: expected a number, got {type(x).__name__} {x!r}")


def _unit(x: Any, what: str, *, open_low: bool = False) -> Fraction:
    f = exact_fraction(x, what)
    if not (0 < f <= 1 if open_low else 0 <= f <= 1):
        bound = "(0, 1]" if open_low else "[0, 1]"
        raise ValueError(f"{what} must lie in {bound}, got {f}")
    return f


@dataclass(frozen=True, eq=False)
class T2Family:
    """A T2 family instance: the model, its deployed per-step code, and its documentation.

    Attributes
    ----------
    name : "healing", "flag" or "chain"
    params : dict of the construction's parameters (Fractions)
    model : DecPOMDP, exact, with the rate-limited alphabet in ``messages`` / ``rates``
    code : object array (O0, K), :math:`q(m \\mid o^0)`, the deployed per-step code
    rho_formula : the closed-form ρ of the construction (checked against ``rho``)
    cannot_carry : what the channel drops and why that injects distortion
    """

    name: str
    params: dict
    model: DecPOMDP
    code: np.ndarray
    rho_formula: Fraction
    cannot_carry: str = field(repr=False)

    @property
    def rho(self) -> Fraction:
        """The composite ρ computed from the model's kernels."""
        return rho_of_model(self.model)

    def filter_instance(self) -> FilterInstance:
        """The model as a :class:`theory.dobrushin.FilterInstance` (HMM, code, reward).

        Raises
        ------
        ValueError
            The transition or observation kernel depends on the actions (not a passive model).
        """
        return passive_instance(self.model, self.code)

    def sender_policy(self) -> PerStepCodeSender:
        """The deployed code as a sender policy for :mod:`theory.evaluate` (deterministic codes).

        With it, ``evaluate.best_response(model, (policy, None), 1).value`` is :math:`J(H)`;
        with :meth:`PerStepCodeSender.identity` on ``model.with_channel((O0, 1))`` it is
        :math:`J^\\star(H)` (the tests cross-check :mod:`enumerate.sweep_t2` this way).
        """
        table = []
        for o, row in enumerate(self.code):
            hot = [m for m, x in enumerate(row) if x == 1]
            if len(hot) != 1:
                raise ValueError(f"{self.name}: the code is randomised at observation {o}")
            table.append(hot[0])
        return PerStepCodeSender(tuple(table))

    def params_json(self) -> dict:
        """The parameters as strings of Fractions (for JSON)."""
        return {k: str(v) for k, v in self.params.items()}


@dataclass(frozen=True)
class PerStepCodeSender:
    """Sends ``table[o_t]`` for its current observation (message 0 at step 0); acts 0.

    Implements the ``message`` / ``action`` methods :mod:`theory.evaluate` asks of a policy.
    """

    table: tuple[int, ...]

    @classmethod
    def identity(cls, n_observations: int) -> PerStepCodeSender:
        """The sender that forwards its whole current observation."""
        return cls(tuple(range(n_observations)))

    def message(self, private: tuple[int, ...], record: tuple) -> int:
        return self.table[private[-1]] if private else 0

    def action(self, private: tuple[int, ...], record: tuple) -> int:
        return 0


def passive_instance(model: DecPOMDP, code: np.ndarray) -> FilterInstance:
    """A passive Dec-POMDP (actions move nothing) viewed as an HMM watched by the sender."""
    T, O = model.transition, model.observation
    S, A0, A1 = T.shape[:3]
    for a0 in range(A0):
        for a1 in range(A1):
            if not (
                np.array_equal(T[:, a0, a1, :], T[:, 0, 0, :])
                and np.array_equal(O[a0, a1], O[0, 0])
            ):
                raise ValueError(
                    f"{model.name}: transition/observation depend on the joint action "
                    f"({a0}, {a1}); T2's myopic evaluation needs a passive model"
                )
    if A0 != 1:
        raise ValueError(f"{model.name}: the sender must have one action, has {A0}")
    Z = np.array(O[0, 0]).reshape(S, -1)
    if code.shape[0] != Z.shape[1]:
        raise ValueError(
            f"{model.name}: code has {code.shape[0]} rows but the joint view has "
            f"{Z.shape[1]} values"
        )
    return FilterInstance(
        initial=np.array(model.initial),
        transition=np.array(T[:, 0, 0, :]),
        observation=Z,
        code=np.array(code),
        reward=np.array(model.reward[:, 0, :]),
    )


def _obj(rows) -> np.ndarray:
    return np.array([[Fraction(x) for x in row] for row in rows], dtype=object)


def _build(
    name, states, T, view_names, Z, code, b0, horizon, params, rho_formula, note, *, guesses=None
):
    """Assemble the DecPOMDP. ``guesses[a]`` lists the states where ``guess a`` earns 1
    (default: one guess per state, right on that state only)."""
    S = len(states)
    K = code.shape[1]
    if guesses is None:
        guesses = {s: (s,) for s in states}
    names = list(guesses)
    A = len(names)
    transition = np.empty((S, 1, A, S), dtype=object)
    observation = np.empty((1, A, S, len(view_names), 1), dtype=object)
    reward = np.empty((S, 1, A), dtype=object)
    for a, g in enumerate(names):
        for s in range(S):
            transition[s, 0, a, :] = T[s]
            observation[0, a, s, :, 0] = Z[s]
            reward[s, 0, a] = Fraction(int(states[s] in guesses[g]))
    model = DecPOMDP(
        states=tuple(states),
        actions=(("send",), tuple(f"guess_{g}" for g in names)),
        observations=(tuple(view_names), ("nothing",)),
        initial=np.array(b0, dtype=object),
        transition=transition,
        observation=observation,
        reward=reward,
        horizon=horizon,
        discount=Fraction(1),
        messages=(K, 1),
        rates=(math.log2(K), 0.0),
        name=name,
    )
    return T2Family(name, params, model, code, rho_formula, note)


HEALING_NOTE = (
    "The sender sees the failure event and its mode (a or b) at the step it happens, and "
    "afterwards only that the system is failed. The one-bit per-step code says only 'failed or "
    "not', so the mode, seen once, is never carried: at each failure event (probability eps per "
    "step) the truth-updated deployed belief jumps to the true mode while the deployed belief "
    "splits evenly, a distortion of about eps/2 per step. No later observation re-synchronises "
    "the receiver, so the error persists until a repair (probability lam per step) resets both "
    "beliefs to ok; at lam=0 (the flag) it never does, the belief error grows like eps*t/2 and "
    "the loss like eps*H^2/4."
)

CHAIN_NOTE = (
    "The sender sees the target's cell (or an erasure, probability eta); the per-step code "
    "carries the block of the cell (or 'blank'), not the position within the block. Each "
    "sighting injects that lost within-block position as distortion. It does not accumulate: "
    "the next sighting collapses both beliefs onto the new cell/block, and without one the old "
    "error shrinks by (1-lam) per step, so the effective contraction is eta*(1-lam) < 1 even "
    "where rho = (1-lam)(2-eta) > 1 (rho bounds the worst case in one direction only)."
)


def healing(lam: Any, eps: Any = DEFAULT_HAZARD, *, horizon: int = 128) -> T2Family:
    r"""A failure flag that repairs with probability ``lam`` per step.

    States ``ok, fresh_a, fresh_b, fail_a, fail_b``. From ``ok`` the system fails with
    probability :math:`\varepsilon`, into ``fresh_a`` or ``fresh_b`` (probability
    :math:`\varepsilon/2` each); a failed state moves to ``fail_<mode>`` with probability
    :math:`1-\lambda` and repairs to ``ok`` with probability :math:`\lambda`. The sender sees
    ``see_ok``, ``see_fail_a`` / ``see_fail_b`` (the event, in a fresh state) or ``see_failed``
    (an old failure, mode not visible). The receiver names the mode (``guess_ok``, ``guess_a``,
    ``guess_b``; reward 1 when right). The code (2 letters, 1 bit) sends ``0`` for ``see_ok`` and
    ``1`` otherwise. :math:`b_0 = \delta_{ok}`.

    ρ = 2(1 − λ) exactly for :math:`0 \le \lambda \le 1 - \varepsilon` (the range this
    constructor accepts): every pair of failed rows shares only the repair mass :math:`\lambda`,
    and ``ok`` shares :math:`\min(1-\varepsilon, \lambda)` with them; the sender's view of ``ok``
    and of a fresh failure are disjoint, so :math:`\mathfrak d(Z) = 0`.

    >>> healing(Fraction(1, 2)).rho
    Fraction(1, 1)
    """
    lam = _unit(lam, "healing: lam")
    eps = _unit(eps, "healing: eps", open_low=True)
    if lam > 1 - eps:
        raise ValueError(
            f"healing: lam={lam} exceeds 1 - eps = {1 - eps}; there the ok row overlaps the "
            "failure rows less than they overlap each other and rho != 2(1 - lam)"
        )
    half = eps / 2
    T = _obj(
        [
            [1 - eps, half, half, 0, 0],
            [lam, 0, 0, 1 - lam, 0],
            [lam, 0, 0, 0, 1 - lam],
            [lam, 0, 0, 1 - lam, 0],
            [lam, 0, 0, 0, 1 - lam],
        ]
    )
    Z = _obj(
        [
            [1, 0, 0, 0],
            [0, 1, 0, 0],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [0, 0, 0, 1],
        ]
    )
    code = _obj([[1, 0], [0, 1], [0, 1], [0, 1]])
    name = "flag" if lam == 0 else "healing"
    return _build(
        name,
        ["ok", "fresh_a", "fresh_b", "fail_a", "fail_b"],
        T,
        ["see_ok", "see_fail_a", "see_fail_b", "see_failed"],
        Z,
        code,
        [Fraction(1), Fraction(0), Fraction(0), Fraction(0), Fraction(0)],
        horizon,
        {"lam": lam, "eps": eps},
        2 * (1 - lam),
        HEALING_NOTE,
        guesses={"ok": ("ok",), "a": ("fresh_a", "fail_a"), "b": ("fresh_b", "fail_b")},
    )


def flag(eps: Any = DEFAULT_HAZARD, *, horizon: int = 128) -> T2Family:
    r"""The healing family at :math:`\lambda = 0`: a failure that never repairs, ρ = 2.

    After a failure the deployed belief never re-synchronises on the mode, so the per-step
    loss is :math:`\tfrac12 P(\text{failed by } t) = \tfrac12(1 - (1-\varepsilon)^t)` and
    the total is :math:`\Theta(\min(\varepsilon H^2, H))` (the lower-bound family of T2).

    >>> flag().rho
    Fraction(2, 1)
    """
    return healing(0, eps, horizon=horizon)


def chain(
    lam: Any, eta: Any, *, n_cells: int = 4, n_blocks: int = 2, horizon: int = 128
) -> T2Family:
    r"""A tracking task: a target on ``n_cells`` cells teleports to a uniform cell w.p. ``lam``.

    :math:`T = (1-\lambda) I + \lambda U`; the sender sees the cell with probability
    :math:`1-\eta` and an erasure otherwise; the code has ``n_blocks + 1`` letters: the block
    (cells split into ``n_blocks`` equal runs) of a seen cell, or ``blank`` on an erasure.
    :math:`b_0` is uniform (the stationary law). :math:`\rho = (1-\lambda)(2-\eta)`.

    >>> chain(Fraction(19, 20), Fraction(1, 4)).rho
    Fraction(7, 80)
    """
    lam = _unit(lam, "chain: lam")
    eta = _unit(eta, "chain: eta")
    if eta == 1:
        raise ValueError("chain: eta=1 erases every view; nothing is ever observed")
    if not (isinstance(n_cells, int) and isinstance(n_blocks, int)):
        raise TypeError("chain: n_cells and n_blocks must be ints")
    if n_blocks < 1 or n_cells < 2 or n_cells % n_blocks:
        raise ValueError(
            f"chain: n_cells={n_cells} must be >= 2 and a multiple of n_blocks={n_blocks} >= 1"
        )
    n = n_cells
    u = Fraction(1, n)
    T = _obj([[(1 - lam) * (i == j) + lam * u for j in range(n)] for i in range(n)])
    Z = _obj([[(1 - eta) * (i == j) for j in range(n)] + [eta] for i in range(n)])
    width = n // n_blocks
    code = np.zeros((n + 1, n_blocks + 1), dtype=int)
    for c in range(n):
        code[c, c // width] = 1
    code[n, n_blocks] = 1
    return _build(
        "chain",
        [f"c{i}" for i in range(n)],
        T,
        [f"see_c{i}" for i in range(n)] + ["erased"],
        Z,
        _obj(code.tolist()),
        [u] * n,
        horizon,
        {"lam": lam, "eta": eta, "n_cells": Fraction(n), "n_blocks": Fraction(n_blocks)},
        (1 - lam) * (2 - eta),
        CHAIN_NOTE,
    )
