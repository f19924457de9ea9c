r"""Ergodicity coefficients, the composite :math:`\rho` of T2, and belief-error recursions.

Overlap form of the Dobrushin ergodicity coefficient. For a row-stochastic matrix
:math:`P` (rows indexed by the conditioning value),

.. math::

    \mathfrak d(P) = \min_{i, j} \sum_k \min(P_{ik}, P_{jk}) \in [0, 1],

the smallest probability mass two rows share. :math:`1 - \mathfrak d(P)` is the largest total
variation distance between two rows, which is the contraction coefficient of
:math:`p \mapsto pP` in total variation: :math:`\|pP - qP\|_{TV} \le (1 - \mathfrak d(P))
\|p - q\|_{TV}`. A kernel whose rows are disjoint somewhere (a fully informative observation, the
identity) has :math:`\mathfrak d = 0`; the uniform kernel has :math:`\mathfrak d = 1`.

The composite coefficient of T2 is

.. math::

    \rho = \sup_a \big(1 - \mathfrak d(T_a)\big)\big(2 - \mathfrak d(Z_a)\big),

with :math:`T_a` the transition kernel and :math:`Z_a` the (joint) observation kernel under
action :math:`a`. It bounds one step of the Bayes filter
:math:`F(\beta, a, o) \propto (\beta T_a) \odot Z_a[:, o]`: when :math:`o` is drawn from the
:math:`p`-side predictive and :math:`q T_a Z_a` charges every observation that
:math:`p T_a Z_a` charges (the *support condition*),

.. math::

    \mathbb E_o \|F(p, a, o) - F(q, a, o)\|_{TV} \le \rho \, \|p - q\|_{TV}.

(Proof: with :math:`u = pT_a`, :math:`v = qT_a`, the :math:`\ell_1` gap of the posteriors
weighted by :math:`uZ(o)` is at most :math:`\|u - v\|_1 + \|uZ - vZ\|_1 \le (2 - \mathfrak
d(Z))\|u - v\|_1`, and :math:`\|u - v\|_1 \le (1 - \mathfrak d(T))\|p - q\|_1`.)

Beliefs of the proof overview. States :math:`s_0 \sim b_0`, then for :math:`t \ge 1`
:math:`s_t \sim T(s_{t-1}, \cdot)` and the observation :math:`o_t \sim Z(s_t, \cdot)`; the
sender sees :math:`o_t` and sends :math:`m_t \sim q(\cdot \mid o_t)`, a per-step code of a
smaller alphabet.

* the omniscient belief :math:`\beta_t = P(s_t \mid o_{1:t})`, i.e. :math:`\beta_t =
  F(\beta_{t-1}, o_t)`, :math:`\beta_0 = b_0`;
* the deployed common belief :math:`\hat\beta_t`, reconstructed from the messages only:
  :math:`\hat\beta_t = \mathrm{smooth}_\eta(F_L(\hat\beta_{t-1}, m_t))` with the message
  likelihood :math:`L = Zq` and optional :math:`\eta`-smoothing towards uniform (which
  enforces the support condition); :math:`\hat\beta_0 = b_0`;
* the belief error :math:`e_t = \mathbb E\|\beta_t - \hat\beta_t\|_{TV}`;
* the per-step distortion :math:`\varepsilon_t = \mathbb E\|F(\hat\beta_{t-1}, o_t) -
  \hat\beta_t\|_{TV}`, the gap between the deployed belief updated with the truth and the
  deployed belief actually formed.

The triangle inequality and the contraction above give :math:`e_t \le \rho e_{t-1} +
\varepsilon_t` (checked in :mod:`proofs_checks.t2`). :func:`error_profile` computes every term
exactly (Fractions in, Fractions out) by enumerating the tree of observation/message histories
and merging nodes with the same belief pair.

>>> import numpy as np
>>> overlap(np.eye(3)), overlap(np.full((2, 2), 0.5))
(0.0, 1.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = [
    "ErrorProfile",
    "FilterInstance",
    "bayes_filter",
    "belief_path",
    "composite_rho",
    "contraction",
    "error_profile",
    "kernels_of",
    "overlap",
    "rho_of_model",
    "smooth",
    "tv",
]

#: Tolerance on float row sums.
ROW_TOLERANCE = 1e-9
#: Decimals of the rounding used to merge equal float beliefs in :func:`error_profile`.
MERGE_DECIMALS = 12


def _is_exact(a: np.ndarray) -> bool:
    return a.dtype == object


def _as_kernel(P: Any, what: str) -> np.ndarray:
    """A validated 2-D row-stochastic array, kept exact when it holds Fractions."""
    if isinstance(P, np.ndarray) and P.dtype == object:
        arr = P
    else:
        arr = np.asarray(P, dtype=object)
        if any(isinstance(x, Fraction) for x in arr.reshape(-1)):
            arr = np.vectorize(Fraction, otypes=[object])(arr)
        else:
            arr = np.asarray(P, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"{what}: expected a non-empty 2-D kernel, got shape {arr.shape}")
    exact = _is_exact(arr)
    for i in range(arr.shape[0]):
        row = arr[i]
        if exact:
            if any(not isinstance(x, (Fraction, int)) for x in row):
                raise TypeError(f"{what}: row {i} mixes Fractions with other types")
            if any(x < 0 for x in row):
                raise ValueError(f"{what}: row {i} has a negative entry")
            total = sum(row, Fraction(0))
            if total != 1:
                raise ValueError(f"{what}: row {i} sums to {total}, not 1")
        else:
            if not np.all(np.isfinite(row)) or np.any(row < 0):
                raise ValueError(f"{what}: row {i} has a negative or non-finite entry")
            if abs(float(row.sum()) - 1.0) > ROW_TOLERANCE:
                raise ValueError(f"{what}: row {i} sums to {float(row.sum())!r}, not 1")
    return arr


def overlap(P: Any) -> Any:
    r"""The overlap coefficient :math:`\mathfrak d(P) = \min_{i,j}\sum_k \min(P_{ik}, P_{jk})`.

    Parameters
    ----------
    P : array (n, m)
        Row-stochastic; an object array of Fractions gives an exact Fraction.

    Returns
    -------
    Fraction or float
        In :math:`[0, 1]`; 1 for a single row (every row pair coincides).

    Raises
    ------
    ValueError
        ``P`` is not a non-empty 2-D row-stochastic array.

    >>> from fractions import Fraction as F
    >>> overlap([[F(1, 2), F(1, 2)], [F(1, 4), F(3, 4)]])
    Fraction(3, 4)
    >>> overlap(np.eye(2))
    0.0
    """
    arr = _as_kernel(P, "overlap")
    n = arr.shape[0]
    if _is_exact(arr):
        best = Fraction(1)
        for i in range(n):
            for j in range(i + 1, n):
                shared = sum((min(a, b) for a, b in zip(arr[i], arr[j])), Fraction(0))
                best = min(best, shared)
        return best
    if n == 1:
        return 1.0
    shared = np.minimum(arr[:, None, :], arr[None, :, :]).sum(axis=2)
    return float(min(1.0, shared.min()))


def contraction(P: Any) -> Any:
    r"""The Dobrushin contraction coefficient :math:`1 - \mathfrak d(P)` (max row TV distance).

    >>> contraction(np.eye(3)), contraction(np.full((3, 3), 1 / 3))
    (1.0, 0.0)
    """
    return 1 - overlap(P)


def composite_rho(transitions: Sequence[Any], observations: Sequence[Any]) -> Any:
    r""":math:`\rho = \max_a (1 - \mathfrak d(T_a))(2 - \mathfrak d(Z_a))` over paired kernels.

    Parameters
    ----------
    transitions : sequence of (S, S) kernels :math:`T_a`
    observations : sequence of (S, O) kernels :math:`Z_a`, the same length

    >>> from fractions import Fraction as F
    >>> I = [[F(1), F(0)], [F(0), F(1)]]
    >>> composite_rho([I], [I])
    Fraction(2, 1)
    >>> U = [[F(1, 2), F(1, 2)], [F(1, 2), F(1, 2)]]
    >>> composite_rho([I, U], [U, I])
    Fraction(1, 1)
    """
    if len(transitions) != len(observations) or not transitions:
        raise ValueError(
            f"composite_rho: need as many transition as observation kernels (>= 1), got "
            f"{len(transitions)} and {len(observations)}"
        )
    values = []
    for a, (T, Z) in enumerate(zip(transitions, observations)):
        Tk = _as_kernel(T, f"composite_rho: transition kernel {a}")
        Zk = _as_kernel(Z, f"composite_rho: observation kernel {a}")
        if Tk.shape[0] != Tk.shape[1] or Zk.shape[0] != Tk.shape[1]:
            raise ValueError(
                f"composite_rho: action {a} has transition {Tk.shape} and observation "
                f"{Zk.shape}; expected (S, S) and (S, O)"
            )
        values.append((1 - overlap(Tk)) * (2 - overlap(Zk)))
    return max(values)


def kernels_of(model: Any) -> tuple[list[np.ndarray], list[np.ndarray]]:
    r"""Per joint action :math:`a = (a^0, a^1)`: :math:`T_a[s, s']` and the joint
    observation kernel :math:`Z_a[s', (o^0, o^1)]` of a :class:`theory.decpomdp.DecPOMDP`.

    The omniscient belief conditions on both agents' observations, so the joint kernel (the
    last two axes flattened, agent 1 fastest) is the one :math:`\rho` uses.
    """
    T = model.transition
    O = model.observation
    S, A0, A1 = T.shape[:3]
    Ts, Zs = [], []
    for a0 in range(A0):
        for a1 in range(A1):
            Ts.append(np.array(T[:, a0, a1, :]))
            Zs.append(np.array(O[a0, a1]).reshape(S, -1))
    return Ts, Zs


def rho_of_model(model: Any) -> Any:
    """The composite :math:`\\rho` of a Dec-POMDP (exact for an exact model)."""
    Ts, Zs = kernels_of(model)
    return composite_rho(Ts, Zs)


def tv(p: Any, q: Any) -> Any:
    r"""Total variation :math:`\tfrac12 \sum_s |p_s - q_s|` (exact for Fractions).

    >>> from fractions import Fraction as F
    >>> tv([F(1), F(0)], [F(1, 4), F(3, 4)])
    Fraction(3, 4)
    """
    if len(p) != len(q):
        raise ValueError(f"tv: vectors of lengths {len(p)} and {len(q)}")
    if any(isinstance(x, Fraction) for x in (*p, *q)):
        return sum((abs(Fraction(a) - Fraction(b)) for a, b in zip(p, q)), Fraction(0)) / 2
    return 0.5 * float(np.abs(np.asarray(p, dtype=float) - np.asarray(q, dtype=float)).sum())


def _vec(x: Any, exact: bool) -> np.ndarray:
    if exact:
        return np.array([Fraction(v) for v in x], dtype=object)
    return np.asarray(x, dtype=np.float64)


def bayes_filter(belief: Any, T: Any, L: Any, y: int) -> np.ndarray:
    r"""One filter step :math:`F(\beta, y) = \frac{(\beta T) \odot L[:, y]}{(\beta T) L[:, y]}`.

    Raises
    ------
    ValueError
        The predictive probability of ``y`` is zero under ``belief``: the decoder has ruled out
        a signal (the support condition of T2 fails at this belief).

    >>> from fractions import Fraction as F
    >>> T = np.array([[F(1), F(0)], [F(0), F(1)]], dtype=object)
    >>> L = np.array([[F(3, 4), F(1, 4)], [F(1, 4), F(3, 4)]], dtype=object)
    >>> list(bayes_filter([F(1, 2), F(1, 2)], T, L, 0))
    [Fraction(3, 4), Fraction(1, 4)]
    """
    T = np.asarray(T) if not isinstance(T, np.ndarray) else T
    L = np.asarray(L) if not isinstance(L, np.ndarray) else L
    exact = _is_exact(T) or _is_exact(L)
    b = _vec(belief, exact)
    unnorm = (b @ T) * L[:, y]
    z = unnorm.sum()
    if z == 0:
        raise ValueError(
            f"bayes_filter: signal {y} has predictive probability 0 under the belief "
            f"{list(b)}; the support condition fails"
        )
    return unnorm / z


def smooth(belief: Any, eta: Any) -> np.ndarray:
    r""":math:`\eta`-smoothing :math:`(1 - \eta)\beta + \eta / |S|`, which gives full support.

    >>> from fractions import Fraction as F
    >>> list(smooth([F(1), F(0)], F(1, 2)))
    [Fraction(3, 4), Fraction(1, 4)]
    """
    if not 0 <= eta <= 1:
        raise ValueError(f"smooth: eta must lie in [0, 1], got {eta}")
    exact = isinstance(eta, Fraction) or any(isinstance(x, Fraction) for x in belief)
    b = _vec(belief, exact)
    if exact:
        eta = Fraction(eta)
        return np.array([(1 - eta) * x + eta / len(b) for x in b], dtype=object)
    return (1 - eta) * b + eta / len(b)


@dataclass(frozen=True, eq=False)
class FilterInstance:
    r"""A hidden Markov model watched by a sender who compresses each observation.

    Parameters
    ----------
    initial : (S,)
        :math:`b_0`.
    transition : (S, S)
        :math:`T`.
    observation : (S, O)
        :math:`Z`, the sender's (= the omniscient) view of :math:`s_t`.
    code : (O, K)
        The deployed per-step code :math:`q(m \mid o)`.
    smoothing : scalar
        :math:`\eta \in [0, 1)` applied to the deployed belief after each update.
    reward : (S, A) or None
        A receiver's reward :math:`r(s, a)` (for the value bound).

    All arrays are float64, or object arrays of Fractions for an exact instance.
    """

    initial: np.ndarray
    transition: np.ndarray
    observation: np.ndarray
    code: np.ndarray
    smoothing: Any = 0
    reward: np.ndarray | None = None

    def __post_init__(self) -> None:
        T = _as_kernel(self.transition, "FilterInstance.transition")
        Z = _as_kernel(self.observation, "FilterInstance.observation")
        q = _as_kernel(self.code, "FilterInstance.code")
        b0 = _as_kernel(np.asarray(self.initial).reshape(1, -1), "FilterInstance.initial")[0]
        S = T.shape[0]
        if T.shape != (S, S) or Z.shape[0] != S or b0.shape != (S,) or q.shape[0] != Z.shape[1]:
            raise ValueError(
                f"FilterInstance: shapes initial {b0.shape}, transition {T.shape}, observation "
                f"{Z.shape}, code {q.shape} do not fit (S,), (S,S), (S,O), (O,K)"
            )
        if not 0 <= self.smoothing < 1:
            raise ValueError(f"FilterInstance: smoothing must lie in [0, 1), got {self.smoothing}")
        for name, arr in (("transition", T), ("observation", Z), ("code", q), ("initial", b0)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.reward is not None:
            r = np.asarray(self.reward)
            if r.ndim != 2 or r.shape[0] != S:
                raise ValueError(f"FilterInstance: reward has shape {r.shape}, expected (S, A)")
            object.__setattr__(self, "reward", r)

    @property
    def exact(self) -> bool:
        """True when the kernels hold Fractions."""
        return _is_exact(self.transition)

    @property
    def message_likelihood(self) -> np.ndarray:
        """:math:`L = Zq`, :math:`L[s, m] = P(m \\mid s)`."""
        return self.observation @ self.code

    @property
    def rho(self) -> Any:
        """:math:`(1 - \\mathfrak d(T))(2 - \\mathfrak d(Z))` (a single action)."""
        return composite_rho([self.transition], [self.observation])


def belief_path(
    instance: FilterInstance, observations: Sequence[int], messages: Sequence[int]
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    r"""The omniscient and deployed beliefs along one history.

    Returns :math:`(\beta_0, \dots, \beta_t)` with :math:`\beta_k = F(\beta_{k-1}, o_k)` and
    :math:`(\hat\beta_0, \dots, \hat\beta_t)` with :math:`\hat\beta_k =
    \mathrm{smooth}_\eta(F_L(\hat\beta_{k-1}, m_k))`, both from :math:`b_0`.

    Raises
    ------
    ValueError
        Unequal lengths, a message the code cannot send from that observation, or a history of
        probability zero.

    >>> from fractions import Fraction as F
    >>> I = np.array([[F(1), F(0)], [F(0), F(1)]], dtype=object)
    >>> silent = np.array([[F(1)], [F(1)]], dtype=object)
    >>> beta, beta_hat = belief_path(FilterInstance([F(1, 2), F(1, 2)], I, I, silent), [1], [0])
    >>> list(beta[-1]), list(beta_hat[-1])
    ([Fraction(0, 1), Fraction(1, 1)], [Fraction(1, 2), Fraction(1, 2)])
    """
    if len(observations) != len(messages):
        raise ValueError(
            f"belief_path: {len(observations)} observations but {len(messages)} messages"
        )
    exact = instance.exact
    T, Z, q, L = (
        instance.transition,
        instance.observation,
        instance.code,
        instance.message_likelihood,
    )
    beta = [_vec(instance.initial, exact)]
    beta_hat = [_vec(instance.initial, exact)]
    for k, (o, m) in enumerate(zip(observations, messages), start=1):
        if q[o, m] == 0:
            raise ValueError(f"belief_path: step {k}: the code never sends {m} on seeing {o}")
        beta.append(bayes_filter(beta[-1], T, Z, o))
        b = bayes_filter(beta_hat[-1], T, L, m)
        beta_hat.append(smooth(b, instance.smoothing) if instance.smoothing else b)
    return beta, beta_hat


@dataclass(frozen=True)
class ErrorProfile:
    r"""Exact belief-error terms for :math:`t = 1, \dots, t_{\max}` (index ``t - 1``).

    Attributes
    ----------
    error : :math:`e_t = \mathbb E\|\beta_t - \hat\beta_t\|_{TV}`
    distortion : :math:`\varepsilon_t = \mathbb E\|F(\hat\beta_{t-1}, o_t) - \hat\beta_t\|_{TV}`
    propagated : :math:`\mathbb E\|F(\beta_{t-1}, o_t) - F(\hat\beta_{t-1}, o_t)\|_{TV}`
    omniscient_value, deployed_value : per-step expected reward of a receiver acting greedily
        on :math:`\beta_t` and on :math:`\hat\beta_t` (only when the instance has a reward;
        index ``t`` for ``t = 0..t_max``, so entry 0 is the prior's decision)
    nodes : number of distinct belief pairs at each step
    """

    error: tuple
    distortion: tuple
    propagated: tuple
    omniscient_value: tuple | None
    deployed_value: tuple | None
    nodes: tuple


def _key(v: np.ndarray, exact: bool) -> tuple:
    if exact:
        return tuple(v)
    return tuple(np.round(v, MERGE_DECIMALS).tolist())


def _greedy_value(beta: np.ndarray, act_on: np.ndarray, reward: np.ndarray) -> Any:
    """Expected reward under ``beta`` of the first action maximising ``act_on @ reward``."""
    scores = act_on @ reward
    best = max(range(len(scores)), key=lambda a: (scores[a], -a))
    return beta @ reward[:, best]


def error_profile(instance: FilterInstance, t_max: int) -> ErrorProfile:
    r"""Compute :math:`e_t`, :math:`\varepsilon_t` and the propagated term exactly.

    The expectation is over the true process. Histories are a tree over (observation,
    message) pairs; two histories with the same (:math:`\beta`, :math:`\hat\beta`) pair evolve
    identically, so the tree is collapsed onto distinct pairs with their probability masses
    (exact for Fractions; floats merge pairs equal to :data:`MERGE_DECIMALS` decimals).
    Complexity: at most :math:`(OK)^{t}` pairs at step :math:`t`.

    >>> from fractions import Fraction as F
    >>> I = np.array([[F(1), F(0)], [F(0), F(1)]], dtype=object)
    >>> silent = np.array([[F(1)], [F(1)]], dtype=object)
    >>> inst = FilterInstance([F(1, 2), F(1, 2)], I, I, silent)
    >>> error_profile(inst, 2).error
    (Fraction(1, 2), Fraction(1, 2))
    """
    if t_max < 1:
        raise ValueError(f"error_profile: t_max must be at least 1, got {t_max}")
    exact = instance.exact
    T, Z, q = instance.transition, instance.observation, instance.code
    L = instance.message_likelihood
    eta = instance.smoothing
    reward = instance.reward
    O, K = q.shape
    zero = Fraction(0) if exact else 0.0
    b0 = _vec(instance.initial, exact)
    nodes: dict[tuple, list] = {
        (_key(b0, exact), _key(b0, exact)): [b0, b0, Fraction(1) if exact else 1.0]
    }
    errs, dists, props, n_nodes = [], [], [], []
    omni_v: list = []
    dep_v: list = []
    if reward is not None:
        r = np.asarray(reward, dtype=object if exact else np.float64)
        omni_v.append(_greedy_value(b0, b0, r))
        dep_v.append(_greedy_value(b0, b0, r))
    for _t in range(1, t_max + 1):
        new: dict[tuple, list] = {}
        e_t = d_t = p_t = zero
        ov = dv = zero
        for beta, beta_hat, mass in nodes.values():
            pred = beta @ T
            pred_hat = beta_hat @ T
            obs_prob = pred @ Z
            for o in range(O):
                po = obs_prob[o]
                if po == 0:
                    continue
                beta_new = pred * Z[:, o] / po
                z_hat_o = pred_hat @ Z[:, o]
                if z_hat_o == 0:
                    raise ValueError(
                        "error_profile: the deployed belief rules out observation "
                        f"{o}, which the true system can produce (support condition fails)"
                    )
                truth_updated = pred_hat * Z[:, o] / z_hat_o
                for m in range(K):
                    pm = q[o, m]
                    if pm == 0:
                        continue
                    z_hat_m = pred_hat @ L[:, m]
                    deployed = pred_hat * L[:, m] / z_hat_m
                    if eta:
                        deployed = smooth(deployed, eta)
                    w = mass * po * pm
                    e_t += w * tv(beta_new, deployed)
                    d_t += w * tv(truth_updated, deployed)
                    p_t += w * tv(beta_new, truth_updated)
                    if reward is not None:
                        ov += w * _greedy_value(beta_new, beta_new, r)
                        dv += w * _greedy_value(beta_new, deployed, r)
                    key = (_key(beta_new, exact), _key(deployed, exact))
                    if key in new:
                        new[key][2] += w
                    else:
                        new[key] = [beta_new, deployed, w]
        nodes = new
        errs.append(e_t)
        dists.append(d_t)
        props.append(p_t)
        n_nodes.append(len(nodes))
        if reward is not None:
            omni_v.append(ov)
            dep_v.append(dv)
    return ErrorProfile(
        error=tuple(errs),
        distortion=tuple(dists),
        propagated=tuple(props),
        omniscient_value=tuple(omni_v) if reward is not None else None,
        deployed_value=tuple(dep_v) if reward is not None else None,
        nodes=tuple(n_nodes),
    )
