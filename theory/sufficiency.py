r"""T1: the receiver-facing statistic :math:`\Psi`, the garble, and state-reconstruction codes.

For a one-stage :class:`~theory.rate_distortion.DecisionProblem` the sender's history is
:math:`h = (u, x)` and the receiver's is :math:`(u, y)`. Two maps of the sender's history are
all the receiver can ever care about:

* the **receiver-posterior map** :math:`\kappa(h) = p(y \mid u, x)` — what the sender's
  history says about the receiver's private information;
* the **response-profile map** :math:`\tilde u(h) = v(u, x, \cdot, \cdot)` — the payoff of each
  receiver action after each receiver observation. In a single stage there are no downstream
  information costs, so the continuation payoff net of them is the stage payoff itself and the
  dual optimizer :math:`\lambda^*` does not enter the map.

:math:`\Psi = \sigma(\kappa, \tilde u)` is the partition of histories into atoms on which
both maps are constant (within a context: :math:`U` is common). The **garble** of a code
:math:`\mu` replaces :math:`\mu(\cdot \mid h)` by the law of the message given the atom,
:math:`\mu'(m \mid h) = \mathbb{P}_\mu(M = m \mid \Psi = \Psi(h), U = u)`. Because
:math:`\kappa` is constant on an atom, :math:`Y \perp X \mid \Psi` and the receiver-facing law
of :math:`(U, Y, \Psi, M)` is unchanged by the garble, hence so are the receiver's best
responses and the value; and by the chain rule
:math:`I(X; M\mid U) = I(\Psi; M\mid U) + I(X; M\mid \Psi, U)` the garble lowers the cost by
exactly :math:`I(X; M \mid \Psi, U)`.

The state-reconstructing code of T1.C is the Blahut–Arimoto optimum of the Hamming
rate–distortion problem for :math:`X` given :math:`U` at the same rate, with the receiver
best-responding to its reconstruction (:func:`reconstruction_code`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from theory import info
from theory.rate_distortion import (
    DecisionProblem,
    conditional_mutual_information_bits,
    distortion_rate,
    hamming_distortion,
)

__all__ = [
    "receiver_posterior_map",
    "response_profile_map",
    "receiver_facing_statistic",
    "garble",
    "receiver_facing_law",
    "psi_conditional_information",
    "psi_entropy",
    "ReconstructionCode",
    "reconstruction_code",
]


def receiver_posterior_map(problem: DecisionProblem) -> np.ndarray:
    r""":math:`\kappa(u, x) = p(y \mid u, x)`, shape ``(n_u, n_x, n_y)``."""
    return np.array(problem.likelihood)


def response_profile_map(problem: DecisionProblem) -> np.ndarray:
    r""":math:`\tilde u(u, x) = v(u, x, \cdot, \cdot)` flattened, shape ``(n_u, n_x, n_y n_a)``."""
    n_u, n_x, n_y, n_a = problem.shape
    return np.array(problem.value).reshape(n_u, n_x, n_y * n_a)


def receiver_facing_statistic(problem: DecisionProblem, *, atol: float = 1e-12) -> np.ndarray:
    r"""Atom labels ``psi[u, x]`` of :math:`\Psi = \sigma(\kappa, \tilde u)` within each context.

    Two states of one context share an atom iff their posterior and response-profile rows agree
    to ``atol``. Labels are ``0, 1, ...`` in order of first appearance in each context.

    >>> prob = DecisionProblem.simple([0.25] * 4, [[1, 0], [1, 0], [0, 1], [0, 1]])
    >>> receiver_facing_statistic(prob).tolist()
    [[0, 0, 1, 1]]
    """
    rows = np.concatenate([receiver_posterior_map(problem), response_profile_map(problem)], axis=2)
    n_u, n_x, _ = rows.shape
    labels = np.empty((n_u, n_x), dtype=int)
    for u in range(n_u):
        reps: list[np.ndarray] = []
        for x in range(n_x):
            for k, rep in enumerate(reps):
                if np.max(np.abs(rep - rows[u, x])) <= atol:
                    labels[u, x] = k
                    break
            else:
                labels[u, x] = len(reps)
                reps.append(rows[u, x])
    return labels


def _labels(problem: DecisionProblem, labels) -> np.ndarray:
    if labels is None:
        return receiver_facing_statistic(problem)
    lab = np.asarray(labels, dtype=int)
    if lab.shape != problem.prior.shape or np.any(lab < 0):
        raise ValueError(f"labels must be nonnegative ints of shape {problem.prior.shape}")
    return lab


def garble(problem: DecisionProblem, kernel, labels=None) -> np.ndarray:
    r"""The garble :math:`\mu'(m \mid u, x) = \mathbb{P}_\mu(M = m \mid \Psi = \Psi(u,x), U = u)`.

    On an atom of probability zero the code is left as it was.

    >>> prob = DecisionProblem.simple([0.25] * 4, [[1, 0], [1, 0], [0, 1], [0, 1]])
    >>> mu = np.eye(4)[None]                      # send the state itself
    >>> garble(prob, mu)[0].tolist()[0]
    [0.5, 0.5, 0.0, 0.0]
    """
    mu = problem._kernel(kernel)
    lab = _labels(problem, labels)
    out = mu.copy()
    for u in range(lab.shape[0]):
        for k in np.unique(lab[u]):
            atom = lab[u] == k
            w = problem.prior[u, atom]
            if w.sum() <= 0:
                continue
            out[u, atom] = (w[:, None] * mu[u, atom]).sum(axis=0) / w.sum()
    return out


def receiver_facing_law(problem: DecisionProblem, kernel, labels=None) -> np.ndarray:
    r"""The joint law :math:`P(u, \psi, y, m)` of context, atom, receiver observation, message.

    Shape ``(n_u, n_atoms, n_y, n_m)``, with ``n_atoms`` the largest atom count of a context.
    The receiver's value depends on the code only through this law (with :math:`\tilde u`
    constant on each atom).
    """
    mu = problem._kernel(kernel)
    lab = _labels(problem, labels)
    n_u, n_x, n_y, _ = problem.shape
    out = np.zeros((n_u, int(lab.max()) + 1, n_y, mu.shape[2]))
    joint = np.einsum("ux,uxy,uxm->uxym", problem.prior, problem.likelihood, mu)
    for u in range(n_u):
        for x in range(n_x):
            out[u, lab[u, x]] += joint[u, x]
    return out


def _atom_law(problem: DecisionProblem, lab: np.ndarray) -> np.ndarray:
    """:math:`p(\\psi, x \\mid u)` flattened to a 'source' over pairs for the CMI helpers."""
    n_u, n_x = lab.shape
    n_k = int(lab.max()) + 1
    joint = np.zeros((n_u, n_k, n_x))
    for u in range(n_u):
        joint[u, lab[u], np.arange(n_x)] = problem.prior[u]
    return joint


def psi_conditional_information(problem: DecisionProblem, kernel, labels=None) -> float:
    r""":math:`I(X; M \mid \Psi, U)` in bits: what the code says about the state beyond its atom.

    Computed as :math:`\sum_{u,\psi} p(u,\psi)\, I(X; M \mid U=u, \Psi=\psi)`.

    >>> prob = DecisionProblem.simple([0.25] * 4, [[1, 0], [1, 0], [0, 1], [0, 1]])
    >>> psi_conditional_information(prob, np.eye(4)[None])
    1.0
    """
    mu = problem._kernel(kernel)
    lab = _labels(problem, labels)
    joint = _atom_law(problem, lab)  # (u, k, x)
    n_u, n_k, n_x = joint.shape
    w = joint.sum(axis=2).reshape(-1)  # p(u, psi)
    src = joint.reshape(n_u * n_k, n_x)
    live = w > 0
    src = src[live] / w[live][:, None]
    kern = np.repeat(mu, n_k, axis=0)[live]
    return conditional_mutual_information_bits(w[live] / w[live].sum(), src, kern)


def psi_entropy(problem: DecisionProblem, labels=None) -> float:
    r""":math:`H(\Psi \mid U)` in bits.

    >>> prob = DecisionProblem.simple([0.25] * 4, [[1, 0], [1, 0], [0, 1], [0, 1]])
    >>> psi_entropy(prob)
    1.0
    """
    lab = _labels(problem, labels)
    joint = _atom_law(problem, lab).sum(axis=2)  # p(u, psi)
    return float(info.entropy(joint) - info.entropy(joint, 0))


@dataclass(frozen=True)
class ReconstructionCode:
    r"""The Hamming-optimal code for :math:`X` given :math:`U` at a rate, receiver best-responding.

    Attributes
    ----------
    rate : the budget (bits). cost : :math:`I(X; \hat X \mid U)` of ``kernel`` (at most ``rate``).
    distortion : its Hamming distortion :math:`P(\hat X \ne X)`.
    kernel : :math:`Q(\hat x \mid u, x)`, shape ``(n_u, n_x, n_x)``.
    value : the value with the receiver best-responding to :math:`(u, \hat x, y)`.
    """

    rate: float
    cost: float
    distortion: float
    kernel: np.ndarray
    value: float


def reconstruction_code(
    problem: DecisionProblem, rate: float, *, tol: float = 1e-10
) -> ReconstructionCode:
    r"""The state-reconstructing code of T1.C: :math:`D_{\mathrm{Hamming}}(R)`-optimal for
    :math:`X` given :math:`U`, computed by certified Blahut–Arimoto.

    >>> prob = DecisionProblem.simple([0.5, 0.5], [[1.0, 0.0], [0.0, 1.0]])
    >>> round(reconstruction_code(prob, 1.0).value, 9)
    1.0
    """
    n_u, n_x = problem.prior.shape
    w = problem.context_weights
    src = problem.conditional_prior
    dist = np.broadcast_to(hamming_distortion(n_x), (n_u, n_x, n_x))
    res = distortion_rate(src, dist, rate, weights=w, tol=tol)
    kern = res.kernel if res.kernel.ndim == 3 else res.kernel[None]
    if kern.shape[0] != n_u:  # contexts of probability zero were dropped by the solver
        full = np.broadcast_to(np.eye(n_x), (n_u, n_x, n_x)).copy()
        full[w > 0] = kern
        kern = full
    return ReconstructionCode(
        rate=float(rate),
        cost=problem.information_cost(kern),
        distortion=float(res.distortion),
        kernel=kern,
        value=problem.code_value(kern),
    )
