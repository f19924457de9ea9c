"""The geometric ceiling of a silent team whose receiver parks, on the bimanual arenas.

Without a message the blind receiver's commands cannot depend on the target, but an informed
sender that sees the receiver can adapt to a receiver that moves the same way in every
episode. The team bounded here parks the receiver's hand at one point ``R`` (the same in
every episode) and lets the sender swing the bar around it. The bar stays gripped only while its
centre stays near the midpoint of the hands (the drop rule) and the hands stay one bar
length ``L`` apart (the squeeze), so the bar centre ``C`` lies on a circle about ``R`` of
radius ``h = sqrt((L / 2)^2 - (dz / 2)^2)``, where ``dz`` is the hands' height difference.
Target ``T`` is reachable iff some feasible ``h`` puts ``C`` within the success tolerance of
``T``::

    h_lo - tolerance <= |T - R| <= h_hi + tolerance,

with ``h_hi = L / 2`` (bar level) and ``h_lo`` set by the largest height difference the
workspace allows while the centre clears the lift (``h_lo = h_hi`` if the bar must stay
level). The ceiling is the largest fraction of the targets one ``R`` reaches, over a grid of
receiver points inside the workspace. It is geometry only: an upper bound on what a silent
team whose receiver parks reaches, not a claim that the physics lets a team swing the bar
that far. It bounds no silent team whose receiver moves: one that carries the bar past every
target in turn, the same way in every episode, reaches them all where the horizon and the
grip allow (:mod:`empirics.analysis.tour`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ["Ceiling", "reachable", "silent_ceiling", "for_arena"]


@dataclasses.dataclass(frozen=True)
class Ceiling:
    """The best fixed receiver point and the fraction of targets it reaches."""

    fraction: float
    receiver_xy: tuple[float, float]
    reached: tuple[int, ...]
    half_span: tuple[float, float]


def reachable(
    targets: np.ndarray, receiver: np.ndarray, h_lo: float, h_hi: float, tol: float
) -> np.ndarray:
    """``bool[K]``: which targets a bar centre on a circle of radius in ``[h_lo, h_hi]``
    about ``receiver`` comes within ``tol`` of.

    >>> t = np.array([[0.3, 0.0], [0.0, 0.0]])
    >>> reachable(t, np.zeros(2), 0.25, 0.3, 0.01).tolist()
    [True, False]
    """
    d = np.linalg.norm(np.asarray(targets) - np.asarray(receiver), axis=-1)
    return (d >= h_lo - tol) & (d <= h_hi + tol)


def silent_ceiling(
    targets: np.ndarray,
    *,
    span: float,
    tol: float,
    dz_max: float,
    box: float,
    grid: int = 201,
) -> Ceiling:
    """The best fixed receiver point on a ``grid x grid`` lattice of ``[-box, box]^2``.

    ``span`` is the hands' separation ``L``; ``dz_max`` the largest height difference of
    the hands (0: the bar stays level). Ties go to the first point found.
    """
    h_hi = span / 2
    h_lo = math.sqrt(max(0.0, h_hi**2 - (min(dz_max, span) / 2) ** 2))
    best = None
    for x in np.linspace(-box, box, grid):
        for y in np.linspace(-box, box, grid):
            hit = reachable(targets, np.array([x, y]), h_lo, h_hi, tol)
            if best is None or hit.sum() > best[0].sum():
                best = (hit, (float(x), float(y)))
    hit, point = best
    return Ceiling(
        fraction=float(hit.mean()),
        receiver_xy=point,
        reached=tuple(int(k) for k in np.flatnonzero(hit)),
        half_span=(h_lo, h_hi),
    )


def for_arena(arena, *, grid: int = 201) -> dict[str, Ceiling]:
    """The level-bar and the tilted-bar ceilings of a bimanual arena, from its geometry.

    The hands' separation is read from the settled grip and the hands' height range from the
    servo limits; a tilted bar must keep its centre at ``lift`` or above, so with the upper
    hand at the top of the range the lower one may sit no lower than ``2 lift - z_top``
    (nor below the floor of the range). Receiver points range over the workspace square.
    """
    cfg = arena.config
    hands = np.asarray(arena.hand_start, np.float64)
    span = float(np.linalg.norm(hands[1] - hands[0]))
    home_z = float(arena._hand_home[1][2])
    z_lo = float(np.asarray(arena._ctrl_lo)[2]) + home_z
    z_hi = float(np.asarray(arena._ctrl_hi)[2]) + home_z
    # the centre (z_low + z_high) / 2 must clear the lift: dz = z_high - z_low with
    # z_high <= z_hi and z_low >= max(z_lo, 2 lift - z_high)
    dz_max = max(0.0, z_hi - max(z_lo, 2 * cfg.lift - z_hi))
    targets = np.asarray(arena.targets, np.float64) + np.asarray(arena.bar_start[:2])
    box = float(cfg.workspace)
    return {
        "level": silent_ceiling(
            targets, span=span, tol=cfg.tolerance, dz_max=0.0, box=box, grid=grid
        ),
        "tilted": silent_ceiling(
            targets, span=span, tol=cfg.tolerance, dz_max=dz_max, box=box, grid=grid
        ),
    }
