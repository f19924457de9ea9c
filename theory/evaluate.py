r"""Exact values, best responses and optima of joint policies with broadcast messages.

Information structure (assumption A8: broadcast, delivered within the step)
--------------------------------------------------------------------------
Steps are :math:`t = 0, \dots, H-1`; :math:`s_0 \sim b_0`. Agent :math:`i`'s *private history*
at step :math:`t` is its own observations :math:`x^i_t = (o^i_1, \dots, o^i_t)` (empty at
:math:`t = 0`), and the *common record* is the past messages
:math:`c_t = (m_0, \dots, m_{t-1})`, :math:`m_k = (m^0_k, m^1_k)`. Within step :math:`t`:

1. each agent sends :math:`m^i_t \sim \mu^i(\cdot \mid x^i_t, c_t)` -- its message depends on
   its private history and the common record of *past* messages only;
2. both messages reach both agents: the record becomes :math:`c_{t+1} = c_t \cdot m_t`;
3. each agent acts, :math:`a^i_t \sim \pi^i(\cdot \mid x^i_t, c_{t+1})` -- on its private
   history and all messages so far, including both of this step's;
4. the team earns :math:`\gamma^t r(s_t, a_t)`; then :math:`s_{t+1} \sim T(\cdot \mid s_t,
   a_t)` and :math:`(o^0_{t+1}, o^1_{t+1}) \sim O(\cdot \mid a_t, s_{t+1})`.

An agent's own past actions and messages are functions of what it conditions on (for a
deterministic policy), so they are not listed separately. A silent agent (:math:`|M^i| = 1`)
always sends message 0, and with both agents silent this is the ordinary Dec-POMDP. The value
of a joint policy is :math:`V = \mathbb E \sum_{t<H} \gamma^t r(s_t, a_t)`.

Policies
--------
:class:`AgentPolicy` holds tables keyed by ``(private, record)`` with ``private`` a tuple of
observation indices and ``record`` a tuple of ``(m0, m1)`` pairs: a message key at step ``t``
has ``len(private) == len(record) == t``, an action key has ``len(record) == t + 1``. A value
is an index (deterministic) or a probability vector (randomised). Any object with the methods
``message(private, record)`` and ``action(private, record)`` is accepted as a policy.

Functions
---------
:func:`expected_return` (forward propagation of the joint law of state and histories; exact in
Fraction arithmetic for Fraction models), :func:`expected_return_bruteforce` (an independent sum
over every trajectory), :func:`best_response` (exact, by backward induction on the responder's
history tree), :func:`enumerate_policies` and :func:`optimum_by_enumeration` (for tiny
instances), and :func:`solve`, the exact optimum by dynamic programming over sufficient
plan-time statistics with lossless clustering (see its docstring).

>>> from theory.problems import dec_tiger
>>> tiger = dec_tiger(horizon=1, exact=True)
>>> listen = AgentPolicy(actions={((), ((0, 0),)): 0})
>>> expected_return(tiger, (listen, listen))
Fraction(-2, 1)
>>> round(solve(dec_tiger(horizon=2)).value, 6)
-4.0
"""

from __future__ import annotations

import itertools
import math
import time
from collections import defaultdict
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Protocol

import numpy as np

from theory.decpomdp import DecPOMDP
from theory.memory_guard import check_memory

__all__ = [
    "AgentPolicy",
    "BestResponse",
    "PolicyLike",
    "Solution",
    "best_response",
    "enumerate_policies",
    "expected_return",
    "expected_return_bruteforce",
    "optimum_by_enumeration",
    "solve",
]

Key = tuple[tuple[int, ...], tuple[tuple[int, int], ...]]


class PolicyLike(Protocol):
    """What the evaluators need of one agent's policy."""

    def message(self, private: tuple[int, ...], record: tuple[tuple[int, int], ...]) -> Any: ...

    def action(self, private: tuple[int, ...], record: tuple[tuple[int, int], ...]) -> Any: ...


@dataclass(frozen=True)
class AgentPolicy:
    """One agent's policy as tables (see the module docstring for the keys).

    Parameters
    ----------
    actions, messages
        ``{(private, record): index or probability vector}``.
    default_action, default_message
        Used for keys not in a table (histories of probability zero, or a silent agent's
        messages); ``None`` makes a missing key an error.
    """

    actions: Mapping[Key, Any]
    messages: Mapping[Key, Any] = field(default_factory=dict)
    default_action: int | None = None
    default_message: int | None = 0

    def action(self, private: tuple[int, ...], record: tuple[tuple[int, int], ...]) -> Any:
        """The action (index or distribution) at ``(private, record)``."""
        try:
            return self.actions[(private, record)]
        except KeyError:
            if self.default_action is None:
                raise KeyError(
                    f"policy has no action for private history {private} and messages {record}"
                ) from None
            return self.default_action

    def message(self, private: tuple[int, ...], record: tuple[tuple[int, int], ...]) -> Any:
        """The message (index or distribution) at ``(private, record)``."""
        try:
            return self.messages[(private, record)]
        except KeyError:
            if self.default_message is None:
                raise KeyError(
                    f"policy has no message for private history {private} and messages {record}"
                ) from None
            return self.default_message


def _dist(value: Any, n: int, what: str) -> list[tuple[int, Any]]:
    """``[(index, probability), ...]`` of a deterministic choice or a distribution."""
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        k = int(value)
        if not 0 <= k < n:
            raise ValueError(f"{what}: index {k} out of range 0..{n - 1}")
        return [(k, 1)]
    probs = list(value)
    if len(probs) != n:
        raise ValueError(f"{what}: distribution of length {len(probs)}, expected {n}")
    if any(p < 0 for p in probs):
        raise ValueError(f"{what}: negative probability in {probs}")
    total = sum(probs)
    exact = all(isinstance(p, (int, Fraction)) for p in probs)
    if (total != 1) if exact else abs(float(total) - 1.0) > 1e-9:
        raise ValueError(f"{what}: probabilities sum to {total}, not 1")
    return [(k, p) for k, p in enumerate(probs) if p != 0]


def _check_pair(model: DecPOMDP, policies: Sequence[PolicyLike]) -> tuple[PolicyLike, PolicyLike]:
    if len(policies) != 2:
        raise ValueError(f"need one policy per agent (two), got {len(policies)}")
    return policies[0], policies[1]


def _tables(model: DecPOMDP):
    """Model tables as nested Python lists (fast scalar access; Fractions stay exact)."""
    return model.initial.tolist(), model.transition.tolist(), model.observation.tolist()


def _successors(model: DecPOMDP):
    """``succ[s][a0][a1] = [(s', o0, o1, T*O), ...]`` over the nonzero terms."""
    S = model.n_states
    A0, A1 = model.n_actions
    O0, O1 = model.n_observations
    _, T, O = _tables(model)
    succ = [[[[] for _ in range(A1)] for _ in range(A0)] for _ in range(S)]
    for s in range(S):
        for a0 in range(A0):
            for a1 in range(A1):
                out = succ[s][a0][a1]
                for t in range(S):
                    pt = T[s][a0][a1][t]
                    if pt == 0:
                        continue
                    for o0 in range(O0):
                        for o1 in range(O1):
                            po = O[a0][a1][t][o0][o1]
                            if po != 0:
                                out.append((t, o0, o1, pt * po))
    return succ


def expected_return(model: DecPOMDP, policies: Sequence[PolicyLike]):
    r"""Exact :math:`\mathbb E \sum_{t<H} \gamma^t r(s_t, a_t)` of a joint policy.

    Propagates the joint law of :math:`(s_t, x^0_t, x^1_t, c_t)` forward through the message
    and action phases of each step (histories of probability zero are dropped). With a Fraction
    model and deterministic or Fraction-valued policies the result is an exact Fraction;
    otherwise a float.
    """
    pi = _check_pair(model, policies)
    b0, _, _ = _tables(model)
    R = model.reward.tolist()
    succ = _successors(model)
    M0, M1 = model.messages
    A0, A1 = model.n_actions
    H, g = model.horizon, model.discount
    frontier: dict = {(s, (), (), ()): p for s, p in enumerate(b0) if p != 0}
    total: Any = 0
    disc: Any = 1
    for t in range(H):
        sent: dict = defaultdict(int)
        for (s, x0, x1, c), p in frontier.items():
            for m0, q0 in _dist(pi[0].message(x0, c), M0, f"agent 0 message at {x0}, {c}"):
                for m1, q1 in _dist(pi[1].message(x1, c), M1, f"agent 1 message at {x1}, {c}"):
                    sent[(s, x0, x1, c + ((m0, m1),))] += p * q0 * q1
        nxt: dict = defaultdict(int)
        for (s, x0, x1, c), p in sent.items():
            for a0, q0 in _dist(pi[0].action(x0, c), A0, f"agent 0 action at {x0}, {c}"):
                for a1, q1 in _dist(pi[1].action(x1, c), A1, f"agent 1 action at {x1}, {c}"):
                    w = p * q0 * q1
                    total += disc * w * R[s][a0][a1]
                    if t + 1 < H:
                        for s2, o0, o1, q in succ[s][a0][a1]:
                            nxt[(s2, x0 + (o0,), x1 + (o1,), c)] += w * q
        frontier = nxt
        disc = disc * g
    return total if isinstance(total, Fraction) else float(total)


def expected_return_bruteforce(model: DecPOMDP, policies: Sequence[PolicyLike]):
    r"""The same value as :func:`expected_return`, by summing over every trajectory.

    Enumerates every sequence of states :math:`s_0..s_{H-1}`, joint observations
    :math:`o_1..o_{H-1}`, messages and actions, multiplies out its probability and sums
    probability times discounted return -- no dynamic programming and no merging of histories,
    so it is an independent check (and exponential: for tiny instances only).
    """
    pi = _check_pair(model, policies)
    b0, T, O = _tables(model)
    R = model.reward.tolist()
    S, H, g = model.n_states, model.horizon, model.discount
    O0, O1 = model.n_observations
    M0, M1 = model.messages
    A0, A1 = model.n_actions
    total: Any = 0
    for states in itertools.product(range(S), repeat=H):
        if b0[states[0]] == 0:
            continue
        for obs in itertools.product(itertools.product(range(O0), range(O1)), repeat=H - 1):
            total += _trajectory_sum(pi, states, obs, b0[states[0]], T, O, R, g, (M0, M1), (A0, A1))
    return total if isinstance(total, Fraction) else float(total)


def _trajectory_sum(pi, states, obs, p0, T, O, R, g, M, A):
    """Sum over the message/action choices along one state/observation trajectory."""
    H = len(states)
    out: Any = 0
    # Depth-first over (message pair, action pair) per step; ``p`` the probability so far.
    stack = [(0, (), p0, 0)]  # (t, record, probability, discounted return so far)
    while stack:
        t, c, p, ret = stack.pop()
        x0 = tuple(o[0] for o in obs[:t])
        x1 = tuple(o[1] for o in obs[:t])
        for m0, q0 in _dist(pi[0].message(x0, c), M[0], "agent 0 message"):
            for m1, q1 in _dist(pi[1].message(x1, c), M[1], "agent 1 message"):
                c2 = c + ((m0, m1),)
                for a0, r0 in _dist(pi[0].action(x0, c2), A[0], "agent 0 action"):
                    for a1, r1 in _dist(pi[1].action(x1, c2), A[1], "agent 1 action"):
                        w = p * q0 * q1 * r0 * r1
                        ret2 = ret + g**t * R[states[t]][a0][a1]
                        if t + 1 == H:
                            out += w * ret2
                            continue
                        s, s2 = states[t], states[t + 1]
                        o0, o1 = obs[t]
                        w = w * T[s][a0][a1][s2] * O[a0][a1][s2][o0][o1]
                        if w != 0:
                            stack.append((t + 1, c2, w, ret2))
    return out


# ---------------------------------------------------------------------- best response
@dataclass(frozen=True)
class BestResponse:
    """An exact best response: its value and the responder's policy."""

    value: Any
    policy: AgentPolicy
    agent: int


def best_response(model: DecPOMDP, policies: Sequence[PolicyLike], agent: int) -> BestResponse:
    r"""Exact best response of ``agent`` to the other agent's fixed policy.

    With the partner's policy fixed, the responder faces a single-agent decision problem whose
    hidden variable is (state, partner's private history). Backward induction over the
    responder's own history tree -- a message node :math:`(x^i_t, c_t)`, then for each partner
    message an action node :math:`(x^i_t, c_{t+1})`, then for each own observation the next
    message node -- carries the unnormalised weights
    :math:`w(s, x^j) = P(s_t = s, x^j_t, x^i_t, c)` and maximises at every node, which is exact
    for this finite tree. ``policies[agent]`` is ignored (pass anything, e.g. ``None``).
    Histories of probability zero get the default action/message 0. Ties go to the lowest index.
    """
    if agent not in (0, 1):
        raise ValueError(f"agent must be 0 or 1, got {agent!r}")
    if len(policies) != 2:
        raise ValueError(f"need one policy per agent (two), got {len(policies)}")
    j = 1 - agent
    other = policies[j]
    b0, _, _ = _tables(model)
    R = model.reward.tolist()
    succ = _successors(model)
    H, g = model.horizon, model.discount
    Mi, Mj = model.messages[agent], model.messages[j]
    Ai, Aj = model.n_actions[agent], model.n_actions[j]

    def pair(mine: int, theirs: int) -> tuple[int, int]:
        return (mine, theirs) if agent == 0 else (theirs, mine)

    def reward(s: int, ai: int, aj: int):
        return R[s][ai][aj] if agent == 0 else R[s][aj][ai]

    def step(s: int, ai: int, aj: int):
        if agent == 0:
            return succ[s][ai][aj]
        return [(s2, o1, o0, q) for s2, o0, o1, q in succ[s][aj][ai]]

    # Each node returns (value, actions, messages) for its subtree. The tables of a subtree are
    # kept only for the chosen option: the keys below an action node do not record the
    # responder's own action, so the subtrees of different candidate actions share keys.
    def message_node(t: int, x: tuple, c: tuple, W: dict):
        best = None
        for m in range(Mi):
            split: dict = defaultdict(lambda: defaultdict(int))
            for (s, xj), w in W.items():
                for mj, q in _dist(other.message(xj, c), Mj, f"agent {j} message at {xj}, {c}"):
                    split[mj][(s, xj)] += w * q
            v: Any = 0
            acts: dict = {}
            msgs: dict = {(x, c): m} if Mi > 1 else {}
            for mj, Wm in split.items():
                val, a_tab, m_tab = action_node(t, x, c + (pair(m, mj),), Wm)
                v += val
                acts.update(a_tab)
                msgs.update(m_tab)
            if best is None or v > best[0]:
                best = (v, acts, msgs)
        return best

    def action_node(t: int, x: tuple, c: tuple, W: dict):
        # Partner's action distribution per (s, xj), shared by all own actions.
        partner = {
            key: _dist(other.action(key[1], c), Aj, f"agent {j} action at {key[1]}, {c}")
            for key in W
        }
        best = None
        for a in range(Ai):
            v: Any = 0
            nxt: dict = defaultdict(lambda: defaultdict(int))
            for (s, xj), w in W.items():
                for aj, q in partner[(s, xj)]:
                    wq = w * q
                    v += wq * reward(s, a, aj)
                    if t + 1 < H:
                        for s2, oi, oj, p in step(s, a, aj):
                            nxt[oi][(s2, xj + (oj,))] += wq * p
            acts: dict = {(x, c): a}
            msgs: dict = {}
            if t + 1 < H:
                cont: Any = 0
                for oi, Wo in nxt.items():
                    val, a_tab, m_tab = message_node(t + 1, x + (oi,), c, Wo)
                    cont += val
                    acts.update(a_tab)
                    msgs.update(m_tab)
                v = v + g * cont
            if best is None or v > best[0]:
                best = (v, acts, msgs)
        return best

    W0 = {(s, ()): p for s, p in enumerate(b0) if p != 0}
    value, actions, messages = message_node(0, (), (), W0)
    value = value if isinstance(value, Fraction) else float(value)
    policy = AgentPolicy(actions=actions, messages=messages, default_action=0, default_message=0)
    return BestResponse(value=value, policy=policy, agent=agent)


# ---------------------------------------------------------------------- enumeration
def enumerate_policies(model: DecPOMDP, agent: int) -> Iterator[AgentPolicy]:
    """Every deterministic policy of ``agent``, tabulated on the histories it can reach.

    A history is reachable under the agent's own choices: its record holds the agent's own
    messages as its policy sent them, and any message of the partner. The count is
    exponential in the horizon (Dec-Tiger, H=3: 3^7 = 2187 per agent); for tiny instances.
    """
    if agent not in (0, 1):
        raise ValueError(f"agent must be 0 or 1, got {agent!r}")
    H = model.horizon
    Mi, Mj = model.messages[agent], model.messages[1 - agent]
    Ai, Oi = model.n_actions[agent], model.n_observations[agent]

    def pair(mine: int, theirs: int) -> tuple[int, int]:
        return (mine, theirs) if agent == 0 else (theirs, mine)

    def message_node(t: int, x: tuple, c: tuple) -> list[dict]:
        out = []
        for m in range(Mi):
            subs = [action_node(t, x, c + (pair(m, mj),)) for mj in range(Mj)]
            for combo in itertools.product(*subs):
                d: dict = {("m", x, c): m} if Mi > 1 else {}
                for part in combo:
                    d.update(part)
                out.append(d)
        return out

    def action_node(t: int, x: tuple, c: tuple) -> list[dict]:
        subs = [message_node(t + 1, x + (o,), c) for o in range(Oi)] if t + 1 < H else []
        out = []
        for a in range(Ai):
            for combo in itertools.product(*subs):
                d: dict = {("a", x, c): a}
                for part in combo:
                    d.update(part)
                out.append(d)
        return out

    for table in message_node(0, (), ()):
        acts = {(x, c): v for (kind, x, c), v in table.items() if kind == "a"}
        msgs = {(x, c): v for (kind, x, c), v in table.items() if kind == "m"}
        yield AgentPolicy(actions=acts, messages=msgs, default_action=None, default_message=0)


def optimum_by_enumeration(model: DecPOMDP, agent: int = 0) -> Solution:
    """Exact optimum by enumerating ``agent``'s policies and best-responding with the other.

    Exact because for every fixed policy of one agent the best response attains the best value
    of the pair, so the maximum over the enumerated agent's policies of its best-response value
    is the optimum. Exponential; a cross-check of :func:`solve` on tiny instances.
    """
    start = time.perf_counter()
    best: BestResponse | None = None
    best_pol = None
    n = 0
    for pol in enumerate_policies(model, agent):
        n += 1
        pair = [pol, pol]
        br = best_response(model, pair, 1 - agent)
        if best is None or br.value > best.value:
            best, best_pol = br, pol
    assert best is not None and best_pol is not None
    pols = (best_pol, best.policy) if agent == 0 else (best.policy, best_pol)
    return Solution(
        value=float(best.value),
        exact_value=expected_return(model, pols),
        policies=pols,
        method="enumeration + best response",
        seconds=time.perf_counter() - start,
        stats={"policies_enumerated": n},
    )


# ---------------------------------------------------------------------- exact solver
@dataclass(frozen=True)
class Solution:
    """An optimal joint policy and its value.

    ``value`` is the optimum as found by the search (float); ``exact_value`` is
    :func:`expected_return` of ``policies`` (a Fraction for a Fraction model).
    """

    value: float
    exact_value: Any
    policies: tuple[AgentPolicy, AgentPolicy]
    method: str
    seconds: float
    stats: dict = field(default_factory=dict)


_ROUND = 11  # decimals kept when comparing conditional distributions (lossless clustering)


def _cluster_axis(P: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """Merge the types along ``axis`` (1 or 2) with equal conditionals; drop zero types.

    Returns the merged array, ``labels[type] = cluster or -1`` and whether anything changed.
    """
    Q = np.moveaxis(P, axis, 0)  # (n, S, m)
    n = Q.shape[0]
    flat = Q.reshape(n, -1)
    mass = flat.sum(axis=1)
    labels = np.full(n, -1, dtype=np.int64)
    keep = np.nonzero(mass > 0)[0]
    cond = np.round(flat[keep] / mass[keep, None], _ROUND) + 0.0  # + 0.0: no negative zeros
    # Clusters numbered in order of first appearance (stable, deterministic).
    seen: dict[bytes, int] = {}
    for i, row in zip(keep.tolist(), cond):
        labels[i] = seen.setdefault(row.tobytes(), len(seen))
    k = len(seen)
    if k == n:
        return P, labels, False
    merged = np.zeros((k, *Q.shape[1:]))
    np.add.at(merged, labels[keep], Q[keep])
    return np.moveaxis(merged, 0, axis), labels, True


def _cluster(P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lossless clustering of both agents' types until nothing merges."""
    lab0 = np.arange(P.shape[1])
    lab1 = np.arange(P.shape[2])
    while True:
        P, l0, _ = _cluster_axis(P, 1)
        lab0 = np.where(lab0 >= 0, l0[np.maximum(lab0, 0)], -1)
        P, l1, changed = _cluster_axis(P, 2)
        lab1 = np.where(lab1 >= 0, l1[np.maximum(lab1, 0)], -1)
        if not changed:  # agent 0's conditionals change only when agent 1's types merge
            return P, lab0, lab1


def _canonical(P: np.ndarray) -> tuple[bytes, np.ndarray, np.ndarray]:
    """A memo key invariant to (most) relabelings of clusters, and the sorting orders."""
    R = np.round(P, _ROUND)
    f0 = np.sort(R.transpose(1, 0, 2).reshape(R.shape[1], -1), axis=1)
    f1 = np.sort(R.transpose(2, 0, 1).reshape(R.shape[2], -1), axis=1)
    o0 = np.lexsort(f0.T[::-1]) if f0.shape[1] else np.arange(R.shape[1])
    o1 = np.lexsort(f1.T[::-1]) if f1.shape[1] else np.arange(R.shape[2])
    C = R[:, o0][:, :, o1]
    return C.shape.__repr__().encode() + C.tobytes(), o0, o1


class _Solver:
    """Dynamic programming over clustered plan-time statistics (see :func:`solve`)."""

    def __init__(
        self,
        model: DecPOMDP,
        max_memory: int | None = None,
        incremental: bool = True,
        heuristic: str = "qbg",
    ) -> None:
        if heuristic not in ("qbg", "pomdp"):
            raise ValueError(f"heuristic must be 'qbg' or 'pomdp', got {heuristic!r}")
        f = model.as_float()
        self.model = model
        self.max_memory = max_memory
        self.incremental = incremental
        self.T = f.transition
        self.O = f.observation
        self.R = f.reward
        self.g = float(f.discount)
        self.H = f.horizon
        self.S = f.n_states
        self.A = f.n_actions
        self.Ob = f.n_observations
        self.M = f.messages
        self.talk = self.M != (1, 1)
        # phases: (t, "m") message phases only when someone can talk; (t, "a") action phases.
        self.phases = []
        for t in range(self.H):
            if self.talk:
                self.phases.append((t, "m"))
            self.phases.append((t, "a"))
        self.memo: dict = {}
        self.bounds: dict = {}
        self.pomdp_memo: dict = {}
        self.qbg_memo: dict = {}
        # Q_BG needs every joint rule of one agent on its observations; silent models only.
        self.qbg = heuristic == "qbg" and not self.talk
        if self.qbg and min(self.A[0] ** self.Ob[0], self.A[1] ** self.Ob[1]) > QBG_RULES:
            self.qbg = False
        self.expanded = 0
        self.pruned = 0

    # -- the centralised (POMDP) value: an admissible upper bound
    def pomdp_q(self, steps: int, belief: np.ndarray) -> np.ndarray:
        """``Q[a0, a1]``: optimal value of ``steps`` more steps starting with joint action
        ``(a0, a1)``, for a controller that sees both agents' observations (a POMDP)."""
        key = (steps, np.round(belief, _ROUND).tobytes())
        hit = self.pomdp_memo.get(key)
        if hit is not None:
            return hit
        A0, A1 = self.A
        q = np.einsum("s,sab->ab", belief, self.R)
        if steps > 1:
            nb = np.einsum("s,sabt->abt", belief, self.T)  # (A0, A1, S')
            joint = nb[:, :, :, None, None] * self.O  # (A0, A1, S', O0, O1)
            po = joint.sum(axis=2)  # (A0, A1, O0, O1)
            for a0, a1, o0, o1 in zip(*np.nonzero(po > 0)):
                p = po[a0, a1, o0, o1]
                cont = self.pomdp_q(steps - 1, joint[a0, a1, :, o0, o1] / p).max()
                q[a0, a1] += self.g * p * cont
        self.pomdp_memo[key] = q
        return q

    def qbg_q(self, steps: int, belief: np.ndarray) -> np.ndarray:
        r"""``Q[a0, a1]``: the Q_BG value (Oliehoek, Spaan and Vlassis 2008) of ``steps`` more
        steps from ``belief`` starting with ``(a0, a1)``: a controller that knows the joint
        history up to the previous step, while each agent's newest observation stays private,

        .. math:: Q(b, a) = r(b, a) + \gamma \max_{\beta^0, \beta^1} \sum_{o}
                  P(o \mid b, a)\, Q(b^{a,o}, \beta^0(o^0), \beta^1(o^1)),

        a one-step Bayesian game per joint action. A silent agent's information is a subset
        of that controller's, so this bounds the Dec-POMDP value from above, and more tightly
        than the POMDP value (which also shares the newest observations). Not a bound when
        messages can carry the newest observations, so it serves silent models only."""
        key = (steps, np.round(belief, _ROUND).tobytes())
        hit = self.qbg_memo.get(key)
        if hit is not None:
            return hit
        A0, A1 = self.A
        O0, O1 = self.Ob
        q = np.einsum("s,sab->ab", belief, self.R)
        if steps > 1:
            nb = np.einsum("s,sabt->abt", belief, self.T)  # (A0, A1, S')
            joint = nb[:, :, :, None, None] * self.O  # (A0, A1, S', O0, O1)
            po = joint.sum(axis=2)  # (A0, A1, O0, O1)
            for a0 in range(A0):
                for a1 in range(A1):
                    C = np.zeros((O0, O1, A0, A1))
                    for o0, o1 in zip(*np.nonzero(po[a0, a1] > 0)):
                        p = po[a0, a1, o0, o1]
                        C[o0, o1] = p * self.qbg_q(steps - 1, joint[a0, a1, :, o0, o1] / p)
                    q[a0, a1] += self.g * _bayesian_game_value(C)
        self.qbg_memo[key] = q
        return q

    def local_bounds(self, phase: int, P: np.ndarray) -> np.ndarray:
        """``U[c0, c1, d0, d1]``: bound on the contribution of joint type (c0, c1) when it takes
        the joint choice (d0, d1) now; summing over types bounds a joint decision rule."""
        t, kind = self.phases[phase]
        steps = self.H - t
        n0, n1 = P.shape[1:]
        alph = self.M if kind == "m" else self.A
        U = np.zeros((n0, n1, *alph))
        mass = P.sum(axis=0)
        bound = self.qbg_q if self.qbg else self.pomdp_q
        for c0, c1 in zip(*np.nonzero(mass > 0)):
            q = bound(steps, P[:, c0, c1] / mass[c0, c1])
            U[c0, c1] = mass[c0, c1] * (q if kind == "a" else q.max())
        return U

    # -- transitions of the statistic
    def act(self, P: np.ndarray, d0: np.ndarray, d1: np.ndarray, last: bool):
        """Immediate reward and (if not last) the successor types (unclustered)."""
        Rsel = self.R[:, d0[:, None], d1[None, :]]
        r = float(np.sum(P * Rsel))
        if last:
            return r, None
        Tsel = self.T[:, d0[:, None], d1[None, :], :]  # (S, n0, n1, S')
        Osel = self.O[d0[:, None], d1[None, :]]  # (n0, n1, S', O0, O1)
        Q = np.einsum("sxy,sxyt->xyt", P, Tsel)
        N = np.einsum("xyt,xytab->txayb", Q, Osel)
        n0, n1 = P.shape[1:]
        return r, N.reshape(self.S, n0 * self.Ob[0], n1 * self.Ob[1])

    def send(self, P: np.ndarray, d0: np.ndarray, d1: np.ndarray) -> np.ndarray:
        """Types after a message phase: agent 0 (c0, m1), agent 1 (c1, m0) (unclustered)."""
        S, n0, n1 = P.shape
        M0, M1 = self.M
        N = np.zeros((S, n0, M1, n1, M0))
        i0 = np.arange(n0)[:, None]
        i1 = np.arange(n1)[None, :]
        N[:, i0, d1[None, :], i1, d0[:, None]] = P
        return N.reshape(S, n0 * M1, n1 * M0)

    # -- the last action phase: a one-shot team decision problem
    def last_stage(self, P: np.ndarray, need: float = -math.inf):
        r"""The last phase, :math:`\max_{\delta^0, \delta^1} \sum_{c_0, c_1}
        Q[c_0, c_1, \delta^0(c_0), \delta^1(c_1)]` with :math:`Q = \sum_s P\, r`, exactly:
        ``(v, d0, d1)``, or ``None`` where no joint rule beats ``need``.

        One agent's rule is enumerated, the other best-responds type by type. With
        ``incremental`` (the default) the enumeration is a breadth-first branch and bound over
        the enumerated agent's types: a partial rule on its first ``m`` types is bounded by
        letting each remaining type pick its best action separately for every action of the
        responder, :math:`\sum_{c_o} \max_{a} (W[c_o, a] + \sum_{c_e \ge m}
        \max_{a_e} Q[c_e, c_o, a_e, a])`, and partial rules whose bound cannot beat the
        incumbent (found first by alternating best responses) or ``need`` are dropped.
        Without it every rule is tabulated."""
        Q = np.einsum("sxy,sab->xyab", P, self.R)  # (n0, n1, A0, A1)
        n0, n1 = P.shape[1:]
        A0, A1 = self.A
        swap = A0**n0 > A1**n1
        if swap:
            Q = Q.transpose(1, 0, 3, 2)
        ne, no, ae, ao = Q.shape
        if self.incremental:
            found = self._last_stage_bb(Q, need)
        else:
            found = self._last_stage_all(Q)
        if found is None:
            return None
        v, d_enum, d_resp = found
        return (v, d_resp, d_enum) if swap else (v, d_enum, d_resp)

    def _last_stage_all(self, Q: np.ndarray):
        """Every rule of the enumerated agent tabulated (the reference scheme)."""
        ne, no, ae, ao = Q.shape
        check_memory(
            16 * ae**ne * no * ao,
            self.max_memory,
            f"the last step of {self.H} ({ne} x {no} types, {ae**ne} rules enumerated)",
        )
        # G[k, c1, a1] = sum_c0 Q[c0, c1, d_k(c0), a1] over all rules d_k (lexicographic, c0 = 0
        # most significant), accumulated one type at a time.
        G = np.zeros((1, no, ao))
        for c in range(ne):
            G = (G[:, None] + Q[c].transpose(1, 0, 2)[None]).reshape(-1, no, ao)
        vals = G.max(axis=2).sum(axis=1)
        k = int(np.argmax(vals))
        d_enum = np.array(np.unravel_index(k, (ae,) * ne), dtype=np.int64).reshape(ne)
        return float(vals[k]), d_enum, G[k].argmax(axis=1)

    def _last_stage_bb(self, Q: np.ndarray, need: float):
        """Breadth-first branch and bound over the enumerated agent's types (see
        :meth:`last_stage`); ``None`` where nothing beats ``need``."""
        ne, no, ae, ao = Q.shape
        # Incumbent: alternating best responses from each type's greedy action.
        d_e = Q.max(axis=3).sum(axis=1).argmax(axis=1)
        best = -math.inf
        while True:
            d_o = Q[np.arange(ne), :, d_e].sum(axis=0).argmax(axis=1)  # (no,)
            val = float(Q[np.arange(ne)[:, None], np.arange(no)[None], d_e[:, None], d_o].sum())
            if val <= best:
                break
            best, inc = val, (d_e.copy(), d_o.copy())
            d_e = Q[:, np.arange(no), :, d_o].sum(axis=0).argmax(axis=1)  # (no, ne, ae) summed
        thr = max(best, need)
        cut = thr + _tol(thr)
        # rem[m][c_o, a] = sum_{c_e >= m} max_{a_e} Q[c_e, c_o, a_e, a]
        peak = Q.max(axis=2)  # (ne, no, ao)
        rem = np.concatenate([np.cumsum(peak[::-1], axis=0)[::-1], np.zeros((1, no, ao))])
        W = np.zeros((1, no, ao))
        D = np.zeros((1, 0), dtype=np.int64)
        for m in range(ne):
            check_memory(
                16 * len(W) * ae * (no * ao + m + 1),
                self.max_memory,
                f"the last step of {self.H} ({ne} x {no} types, {len(W) * ae} partial rules)",
            )
            W = (W[:, None] + Q[m].transpose(1, 0, 2)[None]).reshape(-1, no, ao)
            D = np.concatenate(
                [np.repeat(D, ae, axis=0), np.tile(np.arange(ae), len(D))[:, None]], axis=1
            )
            keep = (W + rem[m + 1]).max(axis=2).sum(axis=1) > cut
            W, D = W[keep], D[keep]
            if not len(W):
                break
        if len(W):
            vals = W.max(axis=2).sum(axis=1)
            k = int(np.argmax(vals))
            if vals[k] > best:
                best, inc = float(vals[k]), (D[k], W[k].argmax(axis=1))
        if best <= need + _tol(need):
            return None
        return best, inc[0], inc[1]

    # -- the recursion
    def value(self, phase: int, P: np.ndarray, need: float = -math.inf) -> tuple[float, bool]:
        """``(v, True)`` with ``v`` the optimal value of the phases from ``phase`` on, from
        statistic ``P``, if it exceeds ``need`` (memoised with its decision); otherwise
        ``(u, False)`` with ``u`` an upper bound on it that is at most ``need`` (up to the
        pruning tolerance; memoised as a bound). ``need`` is what the caller requires to
        improve on its best so far, so a subtree that cannot beat it is not solved. Only an
        exact value may select a decision: a bound is not the value of any decision rule."""
        key, o0, o1 = _canonical(P)
        key = (phase, key)
        hit = self.memo.get(key)
        if hit is not None:
            return hit[0], True
        bound = self.bounds.get(key)
        if bound is not None and bound <= need:
            return bound, False
        self.expanded += 1
        t, kind = self.phases[phase]
        n0, n1 = P.shape[1:]
        last = phase == len(self.phases) - 1
        Pc = P[:, o0][:, :, o1]
        if last:
            found = self.last_stage(Pc, need)
            if found is None:  # no rule beats need, so need bounds the value
                self.bounds[key] = need
                return need, False
            v, d0, d1 = found
            self.memo[key] = (v, d0, d1)
            return v, True
        alph = self.M if kind == "m" else self.A
        k0, k1 = alph[0] ** n0, alph[1] ** n1
        if self.incremental:  # one agent's rules are enumerated, the other's searched
            need_bytes = 16 * min(k0 * (n0 + n1 * alph[1]), k1 * (n1 + n0 * alph[0]))
        else:  # every joint rule's bound, and its sort order
            need_bytes = 8 * (k0 * n0 + k1 * n1 + k0 * n1 * alph[1] + 2 * k0 * k1)
        check_memory(
            need_bytes,
            self.max_memory,
            f"the search at step {t + 1} of {self.H} ({n0} x {n1} types, "
            f"{k0} x {k1} joint decision rules)",
        )
        U = self.local_bounds(phase, Pc)
        best, best_d = -math.inf, None

        def threshold() -> float:
            thr = max(best, need)
            return thr + _tol(thr)

        explored = 0
        rules = self._rules_incremental if self.incremental else self._rules_sorted
        for d0, d1 in rules(U, alph, threshold):
            explored += 1
            thr = max(best, need)
            if kind == "m":
                r, N, disc = 0.0, self.send(Pc, d0, d1), 1.0
            else:
                (r, N), disc = self.act(Pc, d0, d1, False), self.g
            C, _, _ = _cluster(N)
            child_need = (thr - r) / disc if disc > 0 and thr > -math.inf else -math.inf
            child, exact = self.value(phase + 1, C, child_need)
            if not exact:
                # The child is worth at most child_need, so this rule at most thr: it cannot
                # improve, and its bound (rounded back through r and disc) must not be taken
                # for the value of this rule.
                continue
            v = r + disc * child
            if v > best:
                best, best_d = v, (d0, d1)
        self.pruned += k0 * k1 - explored
        if best_d is not None and best > need + _tol(need):
            self.memo[key] = (best, best_d[0], best_d[1])
            return best, True
        # Nothing here beats ``need``: every choice is worth at most max(best, need).
        upper = max(best, need)
        self.bounds[key] = upper
        return upper, False

    # -- the joint decision rules of a node, best bound first, while the bound beats thr
    @staticmethod
    def _rules_sorted(U: np.ndarray, alph: tuple[int, int], threshold):
        """Every joint rule's bound ``ub[k0, k1] = sum_{c0,c1} U[c0, c1, d0(c0), d1(c1)]``,
        sorted once; rules are yielded in that order until a bound falls to ``threshold()``
        (the plain scheme, kept as the reference of the benchmark's ablation)."""
        n0, n1 = U.shape[:2]
        D0 = np.array(list(itertools.product(range(alph[0]), repeat=n0)), dtype=np.int64)
        D1 = np.array(list(itertools.product(range(alph[1]), repeat=n1)), dtype=np.int64)
        W = np.zeros((1, n1, alph[1]))
        for c0 in range(n0):
            W = (W[:, None] + U[c0].transpose(1, 0, 2)[None]).reshape(-1, n1, alph[1])
        ub = np.zeros((len(D0), 1))
        for c1 in range(n1):
            ub = (ub[:, :, None] + W[:, c1, None, :]).reshape(len(D0), -1)
        for flat in np.argsort(-ub, axis=None, kind="stable"):
            k0, k1 = divmod(int(flat), len(D1))
            if ub[k0, k1] <= threshold():
                return
            yield D0[k0], D1[k1]

    @staticmethod
    def _rules_incremental(U: np.ndarray, alph: tuple[int, int], threshold):
        r"""The joint rules whose bound beats ``threshold()`` (re-read after every rule, as
        the caller's best improves), without tabulating all of them (incremental expansion).

        The agent with fewer rules is enumerated: for each of its rules :math:`\delta^e`,
        :math:`W[c_o, a] = \sum_{c_e} U[c_e, c_o, \delta^e(c_e), a]` gives the other agent's
        per-type terms, whose best completion is :math:`\sum_{c_o} \max_a W[c_o, a]`. Rules
        :math:`\delta^e` are taken in decreasing order of that bound, stopping at the first
        that cannot beat the threshold; under each, the other agent's rule is searched depth
        first over its types, actions in decreasing order of :math:`W`, cutting a branch as
        soon as its partial sum plus the best completion of the remaining types cannot beat
        the threshold. Every rule whose bound beats the threshold is yielded, so pruning stays
        exact; only those few are ever materialised."""
        n0, n1 = U.shape[:2]
        swap = alph[0] ** n0 > alph[1] ** n1
        if swap:
            U = U.transpose(1, 0, 3, 2)
        ne, no, ae, ao = U.shape
        De = np.array(list(itertools.product(range(ae), repeat=ne)), dtype=np.int64)
        W = np.zeros((1, no, ao))
        for ce in range(ne):
            W = (W[:, None] + U[ce].transpose(1, 0, 2)[None]).reshape(-1, no, ao)
        top = W.max(axis=2)  # (rules, no)
        ub = top.sum(axis=1)
        for k in np.argsort(-ub, kind="stable"):
            if ub[k] <= threshold():
                return
            rest = np.concatenate([np.cumsum(top[k][::-1])[::-1], [0.0]])  # rest[c]: c.. end
            for chosen in _Solver._completions(W[k], rest, threshold):
                yield (chosen, De[k]) if swap else (De[k], chosen)

    @staticmethod
    def _completions(Wk: np.ndarray, rest: np.ndarray, threshold):
        """Depth first over the types ``c`` of ``Wk`` (``Wk[c, a]``: the term of action ``a``
        at type ``c``; ``rest[c]``: the best total of types ``c..``), every assignment whose
        total beats ``threshold()``, actions tried in decreasing order of their term."""
        no = len(Wk)
        opts = np.argsort(-Wk, axis=1, kind="stable")
        chosen = np.zeros(no, dtype=np.int64)
        stack = [(0, 0.0, 0)]  # (type, partial sum, rank of the next action to try)
        while stack:
            c, partial, j = stack.pop()
            if c == no:
                yield chosen.copy()
                continue
            if j >= opts.shape[1]:
                continue
            a = opts[c, j]
            if partial + Wk[c, a] + rest[c + 1] <= threshold():
                continue  # later actions of this type have smaller terms
            stack.append((c, partial, j + 1))
            chosen[c] = a
            stack.append((c + 1, partial + Wk[c, a], 0))

    # -- policy extraction: replay the optimal decisions on actual histories
    def extract(self) -> tuple[AgentPolicy, AgentPolicy]:
        P = self.model.as_float().initial.reshape(self.S, 1, 1).copy()
        # groups_i[k]: the histories (private, record) of agent i in its cluster k
        groups0: list[list] = [[((), ())]]
        groups1: list[list] = [[((), ())]]
        acts: list[dict] = [{}, {}]
        msgs: list[dict] = [{}, {}]
        for phase, (_, kind) in enumerate(self.phases):
            # Work in the canonical order, as value() did, so that the successors computed
            # here are the very arrays whose decisions the memo holds.
            key, o0, o1 = _canonical(P)
            if (phase, key) not in self.memo:  # only if rounding put a successor elsewhere
                self.value(phase, P)
            _, d0, d1 = self.memo[(phase, key)]
            P = P[:, o0][:, :, o1]
            groups0 = [groups0[k] for k in o0]
            groups1 = [groups1[k] for k in o1]
            if kind == "a" and not self.talk:
                # Silent agents: the record still gains this step's (0, 0) before acting.
                groups0 = [[(x, c + ((0, 0),)) for x, c in hs] for hs in groups0]
                groups1 = [[(x, c + ((0, 0),)) for x, c in hs] for hs in groups1]
            table = msgs if kind == "m" else acts
            for i, (groups, d) in enumerate(((groups0, d0), (groups1, d1))):
                for k, hs in enumerate(groups):
                    for h in hs:
                        table[i][h] = int(d[k])
            if phase == len(self.phases) - 1:
                break
            if kind == "m":
                N = self.send(P, d0, d1)
                M0, M1 = self.M
                new0 = [
                    [(x, c + ((int(d0[k]), m1),)) for x, c in hs]
                    for k, hs in enumerate(groups0)
                    for m1 in range(M1)
                ]
                new1 = [
                    [(x, c + ((m0, int(d1[k])),)) for x, c in hs]
                    for k, hs in enumerate(groups1)
                    for m0 in range(M0)
                ]
            else:
                _, N = self.act(P, d0, d1, False)
                new0 = [[(x + (o,), c) for x, c in hs] for hs in groups0 for o in range(self.Ob[0])]
                new1 = [[(x + (o,), c) for x, c in hs] for hs in groups1 for o in range(self.Ob[1])]
            P, lab0, lab1 = _cluster(N)
            groups0 = _regroup(new0, lab0, P.shape[1])
            groups1 = _regroup(new1, lab1, P.shape[2])
        return tuple(
            AgentPolicy(actions=acts[i], messages=msgs[i], default_action=0, default_message=0)
            for i in range(2)
        )


#: Q_BG is used where one agent has at most this many rules on its observations.
QBG_RULES = 4096


def _bayesian_game_value(C: np.ndarray) -> float:
    """``max over b0, b1 of sum_{o0, o1} C[o0, o1, b0(o0), b1(o1)]`` (one agent's rules
    enumerated, the other best-responding per observation)."""
    O0, O1, A0, A1 = C.shape
    if A0**O0 > A1**O1:
        C = C.transpose(1, 0, 3, 2)
        O0, O1, A0, A1 = O1, O0, A1, A0
    G = np.zeros((1, O1, A1))
    for o0 in range(O0):
        G = (G[:, None] + C[o0].transpose(1, 0, 2)[None]).reshape(-1, O1, A1)
    return float(G.max(axis=2).sum(axis=1).max())


def _tol(x: float) -> float:
    """The pruning tolerance at value ``x`` (relative 1e-9, absolute near zero)."""
    return 1e-9 * max(1.0, abs(x)) if math.isfinite(x) else 0.0


def _regroup(types: list[list], labels: np.ndarray, k: int) -> list[list]:
    groups: list[list] = [[] for _ in range(k)]
    for typ, lab in zip(types, labels):
        if lab >= 0:
            groups[lab].extend(typ)
    return groups


def solve(
    model: DecPOMDP,
    *,
    max_memory: int | None = None,
    heuristic: str = "qbg",
    incremental: bool = True,
) -> Solution:
    r"""The exact optimal joint policy (messages and actions) and its value.

    Method: dynamic programming over *sufficient plan-time statistics* (Oliehoek 2013) with
    *lossless clustering* of histories (Oliehoek, Whiteson and Spaan 2009), and depth-first
    branch and bound.

    * The statistic before a phase (a message or an action phase of a step) is the joint law
      :math:`\sigma(s, \theta^0, \theta^1)` of the state and the agents' types induced by the
      decision rules chosen so far. The optimal value of the remaining phases is a function of
      :math:`\sigma` alone, so
      :math:`V_k(\sigma) = \max_{\delta}\, [\, r(\sigma, \delta) + \gamma_k V_{k+1}(
      \sigma'(\sigma, \delta))]` over joint decision rules :math:`\delta = (\delta^0,
      \delta^1)`, :math:`\delta^i` a map from agent :math:`i`'s types to its actions (or
      messages) -- an exact recursion, memoised on :math:`\sigma`.
    * Two types of agent :math:`i` with the same conditional law :math:`\sigma(s, \theta^j
      \mid \theta^i)` are probabilistically equivalent: every continuation policy earns the
      same from both, so an optimal policy may treat them alike and merging them loses no
      value. Types of probability zero are dropped. Clustering is repeated for both agents
      until nothing merges. After a message phase a type is (type, partner's message); after
      an action phase it is (type, observation).
    * The last action phase is a one-shot team problem, solved exactly by a breadth-first
      branch and bound over the rules of the agent with fewer of them (the other
      best-responding type by type), seeded with an incumbent from alternating best
      responses, and cut at ``need`` (see :meth:`_Solver.last_stage`).
    * Inside a node, joint decision rules are bounded by sums of per-joint-type terms: the
      immediate reward plus an admissible heuristic of each joint type's belief -- Q_BG, the
      value when the joint history up to the previous step is shared (Oliehoek, Spaan and
      Vlassis 2008), for silent agents; the centralised POMDP value where agents talk, since
      messages may share the newest observations and Q_BG would then not be a bound.
    * Incremental expansion: the rules are generated lazily in (nearly) decreasing bound
      order -- one agent's rules sorted by their best completion, the other's searched depth
      first with the remaining types' best terms as the bound -- and only those whose bound
      beats the threshold are ever built (:meth:`_Solver._rules_incremental`).
    * Branch and bound across the tree: each call carries ``need``, the value its subtree
      must exceed to improve on the best joint policy found so far by its ancestors (the
      recursion is depth first). A rule whose bound does not exceed ``max(best, need)``
      (plus a relative 1e-9) is skipped; a subtree that cannot beat ``need`` returns an
      upper bound instead of its value, memoised as a bound and re-solved if a later caller
      needs less, and a bound never selects a decision. Skipping cannot remove a joint policy
      better than the one kept by more than that tolerance, so the value returned at the
      root is the optimum.

    Reach (measured on the shared 2-core machine, see ``benchmarks/madp_suite.py``):
    Dec-Tiger h=5 in about 0.1 s and h=6 in about 2 s. Message phases multiply the types by
    the alphabet and their rules are not pruned by the centralised bound (a message changes
    no centralised value), so channels cost more.

    Deterministic policies suffice: the value is linear in each agent's randomisation, so some
    deterministic joint policy attains the optimum over randomised ones.

    Arithmetic is float64; conditionals are compared after rounding to 11 decimals (two
    distinct conditionals closer than that would be merged, the only approximation). The
    returned joint policy is re-evaluated with :func:`expected_return` (exactly, for a Fraction
    model) as ``exact_value``; ``value`` and ``exact_value`` agree to rounding error.

    ``heuristic="pomdp"`` (the centralised bound throughout) and ``incremental=False`` (every
    joint rule's bound tabulated and sorted, every last-stage rule tabulated) switch the two
    speed-ups off, for the benchmark's ablation; the optimum is the same.

    ``max_memory`` (bytes; ``None``: no limit): before each table of joint decision rules is
    built, its size is estimated from the numbers of types and actions, and a
    :class:`~theory.memory_guard.MemoryLimitError` naming the estimate and the limit is raised
    where it exceeds the limit.
    """
    start = time.perf_counter()
    solver = _Solver(model, max_memory, incremental=incremental, heuristic=heuristic)
    P0 = model.as_float().initial.reshape(model.n_states, 1, 1).copy()
    value, _ = solver.value(0, P0)
    policies = solver.extract()
    exact = expected_return(model, policies)
    seconds = time.perf_counter() - start
    if abs(float(exact) - value) > 1e-6 * max(1.0, abs(value)):
        raise RuntimeError(
            f"solver inconsistency on {model.name!r}: search value {value!r} but the extracted "
            f"policy evaluates to {float(exact)!r}"
        )
    return Solution(
        value=value,
        exact_value=exact,
        policies=policies,
        method="plan-time statistic DP with lossless clustering"
        + (", Q_BG bound" if solver.qbg else ", POMDP bound")
        + (", incremental expansion" if incremental else ""),
        seconds=seconds,
        stats={
            "statistics": len(solver.memo),
            "expanded": solver.expanded,
            "pruned": solver.pruned,
        },
    )
