r"""Rate–distortion and information-constrained decisions, solved two independent ways.

Everything here is one convex program in two guises,

.. math::

    R(D) = \min_{Q(y\mid u,x)} I(X; Y \mid U)
           \quad\text{s.t.}\quad \mathbb{E}\,d(U, X, Y) \le D,
    \qquad
    D(R) = \min_{Q} \mathbb{E}\,d \quad\text{s.t.}\quad I(X; Y \mid U) \le R,

where the context :math:`U` is known to both ends (common randomness / public history) and
:math:`I(X; Y \mid U) = \sum_u p(u)\, I(X; Y \mid U = u)`. A context-free problem is the case
of one context. Rates are in **bits** throughout the public API. The modules:

* :mod:`.problem` — the problem's data, checked and normalised, and the rate it measures;
* :mod:`.blahut` — method 1, Blahut–Arimoto with a certified bracket on every answer;
* :mod:`.clarabel` — method 2, the exponential-cone programs solved by Clarabel, certified
  from its own primal and dual;
* :mod:`.closed_forms` — the Hamming closed forms both are checked against;
* :mod:`.decision` — the decision problem of a rate-limited message as a :math:`D(R)`.

Every name is importable from the package (``from theory.rate_distortion import
distortion_rate``).
"""

from __future__ import annotations

from theory.rate_distortion.blahut import (
    BAResult,
    blahut_arimoto,
    distortion_rate,
    minimum_distortion_rate,
    rate_distortion,
)
from theory.rate_distortion.clarabel import (
    CLARABEL_INACCURATE_GAP,
    CLARABEL_SETTINGS,
    CLARABEL_TIERS,
    distortion_rate_cvxpy,
    minimum_distortion_rate_cvxpy,
    rate_distortion_cvxpy,
)
from theory.rate_distortion.closed_forms import (
    binary_hamming_rate,
    hamming_distortion,
    uniform_hamming_rate,
)
from theory.rate_distortion.decision import (
    DecisionProblem,
    DecisionSolution,
    optimal_value,
    value_curve,
    zero_loss_rate,
)
from theory.rate_distortion.problem import LN2, RDResult, conditional_mutual_information_bits

__all__ = [
    "CLARABEL_SETTINGS",
    "CLARABEL_TIERS",
    "CLARABEL_INACCURATE_GAP",
    "LN2",
    "BAResult",
    "RDResult",
    "DecisionProblem",
    "DecisionSolution",
    "blahut_arimoto",
    "rate_distortion",
    "distortion_rate",
    "minimum_distortion_rate",
    "rate_distortion_cvxpy",
    "distortion_rate_cvxpy",
    "minimum_distortion_rate_cvxpy",
    "binary_hamming_rate",
    "uniform_hamming_rate",
    "hamming_distortion",
    "conditional_mutual_information_bits",
    "optimal_value",
    "value_curve",
    "zero_loss_rate",
]
