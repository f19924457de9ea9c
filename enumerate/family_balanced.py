r"""The tabular abstraction of ``uav_ugv_balanced`` and its exact T3 prediction.

The game
--------
Context :math:`c \in [C]` (the UGV's heading, ``C = 4`` quarter turns) and private
information :math:`x \in [4]` (the goal's world sector) are independent and uniform,
:math:`p(c, x) = 1/(4C)`; both agents know :math:`c`, the sender knows :math:`x` and sends
one of :math:`K` messages (:math:`K = 4`: the arena's 2 bits); the receiver, knowing
:math:`(c, m)`, picks a *route*: an ordered tuple of distinct sectors in its body frame,
visited in turn, of at most ``stops`` sectors. World sector :math:`x` is body sector
:math:`b = (x - c) \bmod 4`. The arena's success is reaching the goal within the horizon, so

.. math:: r(c, x, \text{route}) = [\, b \in \text{route} \,] - \delta\, s(b, \text{route}),

with :math:`s` the number of sectors the route visits until it finds :math:`b` (all of them
if it never does) and :math:`\delta \ge 0` a time cost. Three payoffs:

* ``one_shot``: ``stops = 1``, :math:`\delta = 0`: the receiver names one sector;
* ``success``: ``stops`` = what the arena's horizon allows (:func:`reachable_stops`: 2 for
  the uncoupled geometry, since ``ring_radius`` plus one hop of at most ``2 ring_radius``
  plus the final approach fits in ``horizon * substeps * timestep * ugv_speed``, and a third
  sector does not), :math:`\delta = 0`: the arena's success exactly;
* ``success_then_time``: the same routes with :math:`\delta = 1/64`, the arena's step cost
  as a tie-break. Success probabilities are multiples of :math:`1/(4C)` and
  :math:`\delta (\text{stops} - 1) < 1/16`, so :math:`\delta` orders only protocols of equal
  success: the team's reward (success bonus 1, a step cost) ranks them so.

Exact answer (by hand; the functions below reproduce it with ``Fraction`` values)
---------------------------------------------------------------------------------
The receiver sees :math:`c`, so :math:`V(\mu) = \sum_c V_c(\mu_c)` and the optimal set is
the product :math:`\prod_c O_c` of the per-context optimal sets. Ĝ acts per context, so the
optimal Ĝ-orbits are :math:`\prod_c |O_c / S_K|`; G acts diagonally, counted by Burnside's
lemma :math:`|O/G| = \frac{1}{K!} \sum_{\sigma \in S_K} \prod_c |\mathrm{Fix}_\sigma(O_c)|`.

=================  ===  =======  ======================================  ========  ==========
payoff             K    V*       per-context optimum (partitions)        Ĝ-orbits  G-orbits
=================  ===  =======  ======================================  ========  ==========
one_shot           4    1        injective (1)                           1         13824
one_shot           2    1/2      two blocks (7)                          2401      19208
success            4    1        blocks of at most two sectors (10)      10000     72162468
success            2    1        two pairs (3)                           81        648
success_then_time  4    63/64    injective (1)                           1         13824
success_then_time  2    125/128  two pairs (3)                           81        648
=================  ===  =======  ======================================  ========  ==========

On injective per-context optima G acts freely, so there are :math:`24^4 / 24 = 13824`
G-orbits: **one Ĝ-orbit but many G-orbits**, T3's prediction that per-context alignment
recovers what global alignment cannot. On success alone the 2-bit rate does not bind (one
bit and two stops already succeed always), every per-context partition into blocks of at
most two sectors is optimal, and the optimum is not identifiable even under Ĝ. The learners
maximise the reward, whose step cost breaks those ties, so ``success_then_time`` is the
prediction the empirical leg tests.

>>> row = prediction(BalancedContexts(payoff="success_then_time"))
>>> str(row.value), row.n_optimal, row.orbits_ghat, row.orbits_g, row.one_ghat_many_g
('63/64', 331776, 1, 13824, True)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass
from fractions import Fraction
from functools import cached_property

import numpy as np

from enumerate.signalling import protocol_value
from theory.protocol import (
    Protocol,
    Relabeling,
    count_orbits,
    orbit,
    orbit_representatives,
    relabel_protocol,
)

__all__ = [
    "PAYOFFS",
    "TIME_COST",
    "BalancedContexts",
    "Prediction",
    "prediction",
    "prediction_table",
    "product_orbits",
    "product_protocols",
    "reachable_stops",
]

#: the sectors (private values) and the arena's headings
N_SECTORS = 4
#: the time cost of ``success_then_time`` (see the module docstring for why it only breaks ties)
TIME_COST = Fraction(1, 64)
PAYOFFS = ("one_shot", "success", "success_then_time")


def reachable_stops(config) -> int:
    """Sectors a route can visit within the horizon of an uncoupled-arena configuration.

    A route starting at the origin reaches its first sector centre after ``ring_radius``,
    each further one after a hop of ``ring_radius * sqrt(2)`` (adjacent) or
    ``2 ring_radius`` (opposite), and must then approach a goal up to
    ``sqrt(2) goal_jitter - tolerance`` from the centre; ``k`` sectors are reachable when the
    cheapest ``k``-sector route fits in ``horizon * substeps * timestep * ugv_speed`` and the
    dearest two-sector route fits too for ``k >= 2`` (so every route of ``k`` stops is).

    >>> from empirics.arenas.uav_ugv_balanced import default_config
    >>> reachable_stops(default_config())
    2
    """
    c = config
    budget = c.horizon * c.substeps * c.timestep * c.ugv_speed
    approach = max(0.0, math.sqrt(2.0) * c.goal_jitter - c.tolerance)
    r = c.ring_radius
    if r + approach > budget:
        return 0
    k = 1
    # the dearest route of k + 1 stops: k opposite or adjacent hops, whichever is longer
    while k < N_SECTORS and r + k * max(2 * r, r * math.sqrt(2.0)) + approach <= budget:
        k += 1
    return k


@dataclass(frozen=True)
class BalancedContexts:
    """The tabular game (module docstring): ``n_contexts`` headings, four sectors, ``K``
    messages, routes of at most ``stops`` body sectors (``None``: :func:`reachable_stops` of
    the arena's default configuration, or 1 for ``one_shot``)."""

    n_contexts: int = 4
    n_messages: int = 4
    payoff: str = "success_then_time"
    stops: int | None = None

    def __post_init__(self) -> None:
        if self.payoff not in PAYOFFS:
            raise ValueError(f"unknown payoff {self.payoff!r}; known: {PAYOFFS}")
        if self.n_contexts < 1 or self.n_messages < 1:
            raise ValueError("need n_contexts >= 1 and n_messages >= 1")
        if self.stops is not None and not 1 <= self.stops <= N_SECTORS:
            raise ValueError(f"stops must lie in 1..{N_SECTORS}, got {self.stops}")

    @property
    def route_stops(self) -> int:
        if self.payoff == "one_shot":
            return 1
        if self.stops is not None:
            return int(self.stops)
        from empirics.arenas.uav_ugv_balanced import default_config

        return reachable_stops(default_config())

    @property
    def time_cost(self) -> Fraction:
        return TIME_COST if self.payoff == "success_then_time" else Fraction(0)

    @cached_property
    def routes(self) -> tuple[tuple[int, ...], ...]:
        """Every route: ordered tuples of distinct body sectors, 1..``route_stops`` long."""
        return tuple(
            r
            for n in range(1, self.route_stops + 1)
            for r in itertools.permutations(range(N_SECTORS), n)
        )

    def route_reward(self, body: int, route: tuple[int, ...]) -> Fraction:
        """:math:`[b \\in \\text{route}] - \\delta\\, s(b, \\text{route})`."""
        if body in route:
            return 1 - self.time_cost * (route.index(body) + 1)
        return -self.time_cost * len(route)

    @cached_property
    def prior(self) -> np.ndarray:
        """``p[c, x] = 1 / (4 C)`` (object array of Fractions)."""
        p = Fraction(1, N_SECTORS * self.n_contexts)
        return np.full((self.n_contexts, N_SECTORS), p, dtype=object)

    @cached_property
    def reward(self) -> np.ndarray:
        """``r[c, x, a]`` over the routes ``a`` (object array of Fractions)."""
        out = np.empty((self.n_contexts, N_SECTORS, len(self.routes)), dtype=object)
        for c in range(self.n_contexts):
            for x in range(N_SECTORS):
                body = (x - c) % N_SECTORS
                for a, route in enumerate(self.routes):
                    out[c, x, a] = self.route_reward(body, route)
        return out

    def value(self, protocol: Protocol) -> Fraction:
        """:math:`V(\\mu)` against the best receiver (``enumerate.signalling.protocol_value``)."""
        return protocol_value(self.prior, self.reward, protocol)

    def context_optimum(self, c: int) -> tuple[Fraction, tuple[Protocol, ...]]:
        r"""``(V_c*, O_c)``: the best value in context ``c`` (under :math:`p(x \mid c)`) and
        every deterministic map ``x -> m`` attaining it, each as a one-context exact
        :class:`theory.protocol.Protocol`.

        The value is invariant under relabeling, so one map per orbit is valued
        (:func:`theory.protocol.orbit_representatives`) and ``O_c`` is the union of the
        optimal representatives' orbits (:func:`theory.protocol.orbit`)."""
        prior = self.prior[c : c + 1] * self.n_contexts
        reward = self.reward[c : c + 1]
        best, reps = None, []
        for rep in orbit_representatives(1, N_SECTORS, self.n_messages, "Ghat"):
            p = Protocol.deterministic(rep.table, self.n_messages, exact=True)
            v = protocol_value(prior, reward, p)
            if best is None or v > best:
                best, reps = v, [p]
            elif v == best:
                reps.append(p)
        return best, tuple(q for rep in reps for q in orbit(rep, "Ghat"))


def product_orbits(optima: list[tuple[Protocol, ...]], n_messages: int) -> tuple[int, int]:
    """``(Ĝ-orbits, G-orbits)`` of the product :math:`\\prod_c O_c` of one-context sets.

    Ĝ relabels each context on its own: :math:`\\prod_c |O_c / S_K|` (orbits counted by
    :func:`theory.protocol.count_orbits`). G applies one :math:`\\sigma` everywhere, so by
    Burnside :math:`\\frac{1}{K!}\\sum_\\sigma \\prod_c |\\{\\mu \\in O_c : \\sigma\\cdot\\mu =
    \\mu\\}|`, the action being :func:`theory.protocol.relabel_protocol`. Each :math:`O_c` must
    be closed under relabeling (an optimal set is).
    """
    ghat = math.prod(count_orbits(o, "Ghat") for o in optima)
    total = 0
    for sigma in itertools.permutations(range(n_messages)):
        g = Relabeling.constant(sigma, 1)
        total += math.prod(sum(relabel_protocol(p, g) == p for p in o) for o in optima)
    orbits_g, rest = divmod(total, math.factorial(n_messages))
    if rest:
        raise ValueError("the sets are not closed under relabeling (Burnside's mean is not whole)")
    return ghat, orbits_g


@dataclass(frozen=True)
class Prediction:
    """T3's exact answer for one game: the optimum, its size and its orbits under Ĝ and G."""

    payoff: str
    n_contexts: int
    n_messages: int
    stops: int
    value: Fraction
    n_optimal: int
    orbits_ghat: int
    orbits_g: int
    #: the optimum is one Ĝ-orbit but several G-orbits (what cross-play tests)
    one_ghat_many_g: bool
    #: the per-context optimal partitions of the sectors (one per Ĝ-orbit of ``O_c``)
    context_partitions: int

    def as_dict(self) -> dict:
        d = asdict(self)
        d["value"] = str(self.value)
        return d


def prediction(game: BalancedContexts) -> Prediction:
    """The exact optimum of ``game`` and its orbit counts (module docstring)."""
    per = [game.context_optimum(c) for c in range(game.n_contexts)]
    optima = [o for _, o in per]
    ghat, g = product_orbits(optima, game.n_messages)
    return Prediction(
        payoff=game.payoff,
        n_contexts=game.n_contexts,
        n_messages=game.n_messages,
        stops=game.route_stops,
        value=sum((v for v, _ in per), Fraction(0)) / game.n_contexts,
        n_optimal=math.prod(len(o) for o in optima),
        orbits_ghat=ghat,
        orbits_g=g,
        one_ghat_many_g=ghat == 1 and g > 1,
        context_partitions=count_orbits(optima[0], "Ghat"),
    )


def product_protocols(optima: list[tuple[Protocol, ...]]):
    """Every protocol of :math:`\\prod_c O_c` as one multi-context exact Protocol (for
    cross-checks by direct orbit counting on small products)."""
    for rows in itertools.product(*optima):
        yield Protocol.deterministic([r.table[0] for r in rows], rows[0].n_messages, exact=True)


def prediction_table() -> list[Prediction]:
    """The rows of the module docstring's table (the arena's four contexts)."""
    rows = []
    for payoff in PAYOFFS:
        for k in (4, 2):
            rows.append(prediction(BalancedContexts(n_messages=k, payoff=payoff)))
    return rows


def main(argv: list[str] | None = None) -> int:
    """``python -m enumerate.family_balanced [--out results/balanced_t3.json]``: the table."""
    import argparse
    import json
    import sys

    parser = argparse.ArgumentParser(prog="python -m enumerate.family_balanced")
    parser.add_argument("--out", default=None, help="JSON file (default: stdout)")
    args = parser.parse_args(argv)
    doc = {
        "what": "exact T3 prediction for uav_ugv_balanced (enumerate.family_balanced)",
        "time_cost": str(TIME_COST),
        "rows": [r.as_dict() for r in prediction_table()],
    }
    text = json.dumps(doc, indent=2)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text + "\n")
    else:
        sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
