"""The pivot team: the silent ceiling's strategy, run in the physics.

:mod:`empirics.analysis.silent_ceiling` bounds, by geometry alone, what a silent team reaches
on the bimanual arenas when its receiver parks at one point ``R`` in every episode and the
informed sender swings the bar about it. This module measures what the physics lets that
strategy achieve, as a held-out success of :func:`empirics.scripted.pivot_policy`, so that
learned silence can be read against an achieved silent success that needs no information:

1. Candidate points (:func:`candidates`). On a grid of the workspace square, each point's
   set of targets in reach with the bar level, ``| |c_k - R| - L / 2 | <= tolerance``
   (:func:`empirics.analysis.silent_ceiling.reachable`), and the swing each target needs,
   ``|wrap(theta_k - theta_0)|`` with ``theta_k`` the direction from ``R`` to target ``k``'s
   bar centre and ``theta_0`` the start direction from the receiver's hand to the sender's.
   The bar is held by friction between hands that keep their orientation, so a long swing
   costs the grip: per distinct non-empty set, the point whose largest swing is smallest;
   the ``top`` largest sets (then the smallest swings) are kept.
2. Each candidate's team on ``train`` episodes; the most successful is kept (the choice
   spends training episodes only).
3. Its success on fresh episodes, with a Wilson 95% interval, its drop rate, and its success
   per target.

The team is a lower bound on what a silent team reaches (one fixed point, one swing law)
and reads nothing of the contact, so on every configuration of the knob it is the same
strategy: where learned silence stays below it, the learner misses a silent strategy the
arena allows; where the geometric ceiling lies above it, the physics (the grip through the
swing, the horizon) is what stops the rest.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

import jax
import numpy as np

from empirics import scripted
from empirics.analysis import silent_ceiling

__all__ = ["Candidate", "Pivot", "candidates", "measure"]


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A receiver point, the targets its level bar reaches, and the largest swing (rad)."""

    receiver_xy: tuple[float, float]
    reach: tuple[int, ...]
    swing: float


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.mod(a + np.pi, 2 * np.pi) - np.pi


def candidates(arena, *, grid: int = 41, top: int = 6) -> tuple[Candidate, ...]:
    """The candidate receiver points of step 1 of the module doc, largest sets first.

    >>> from empirics import arenas
    >>> c = candidates(arenas.load("bimanual_pc"))
    >>> len(c[0].reach) >= len(c[-1].reach) and all(0 <= x.swing <= math.pi for x in c)
    True
    """
    if grid < 2 or top < 1:
        raise ValueError(f"need grid >= 2 and top >= 1, got {grid}, {top}")
    hands = np.asarray(arena.hand_start, np.float64)
    span = float(np.linalg.norm(hands[1] - hands[0]))
    start = hands[0, :2] - hands[1, :2]
    theta0 = math.atan2(start[1], start[0])
    centres = np.asarray(arena.targets, np.float64) + np.asarray(arena.bar_start[:2])
    tol, box = float(arena.config.tolerance), float(arena.config.workspace)
    best: dict[tuple[int, ...], Candidate] = {}
    for x in np.linspace(-box, box, grid):
        for y in np.linspace(-box, box, grid):
            here = np.array([x, y])
            hit = silent_ceiling.reachable(centres, here, span / 2, span / 2, tol)
            reach = tuple(int(k) for k in np.flatnonzero(hit))
            if not reach:
                continue
            d = centres[list(reach)] - here
            swing = float(np.max(np.abs(_wrap(np.arctan2(d[:, 1], d[:, 0]) - theta0))))
            if reach not in best or swing < best[reach].swing:
                best[reach] = Candidate((float(x), float(y)), reach, swing)
    ranked = sorted(best.values(), key=lambda c: (-len(c.reach), c.swing, c.reach))
    return tuple(ranked[:top])


@dataclasses.dataclass(frozen=True)
class Pivot:
    """One arena configuration's pivot team, with the candidates it was chosen from."""

    arena: str
    overrides: tuple[tuple[str, Any], ...]
    receiver_xy: tuple[float, float]
    reach: tuple[int, ...]
    swing_rate: float
    success: float
    ci95: tuple[float, float]
    drop: float
    #: per target index: held-out success and the number of episodes of that target
    per_target: tuple[tuple[int, float, int], ...]
    #: the share of targets the geometry reaches from the best point at level
    geometric_ceiling: float
    train_episodes: int
    episodes: int
    #: per candidate: receiver point, geometric reach, largest swing (rad), training success
    candidates: tuple[tuple[tuple[float, float], tuple[int, ...], float, float], ...]

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["overrides"] = dict(self.overrides)
        d["receiver_xy"] = list(self.receiver_xy)
        d["reach"] = list(self.reach)
        d["ci95"] = list(self.ci95)
        d["per_target"] = {str(k): {"success": s, "episodes": n} for k, s, n in self.per_target}
        d["candidates"] = [
            {"receiver_xy": list(p), "reach": list(r), "swing": w, "train_success": s}
            for p, r, w, s in self.candidates
        ]
        return d


def measure(
    arena,
    *,
    overrides: Sequence[tuple[str, Any]] = (),
    train_episodes: int = 64,
    episodes: int = 256,
    seed: int = 0,
    swing_rate: float = scripted.PIVOT_SWING,
    top: int = 6,
    progress: Callable[[str], None] | None = None,
) -> Pivot:
    """Choose the receiver point on ``train_episodes`` episodes and score the pivot team on
    ``episodes`` fresh ones (module docstring)."""
    if train_episodes < 1 or episodes < 1:
        raise ValueError(
            f"need >= 1 training episode and >= 1 episode, got {train_episodes}, {episodes}"
        )
    if not math.isfinite(swing_rate) or swing_rate <= 0:
        raise ValueError(f"the swing rate must be finite and > 0, got {swing_rate}")
    say = progress or (lambda _line: None)
    cands = candidates(arena, top=top)
    k_train, k_eval = jax.random.split(jax.random.key(seed))
    tried = []
    for c in cands:
        team = scripted.pivot_policy(arena, c.receiver_xy, swing_rate)
        hits = np.asarray(scripted.evaluate(arena, team, k_train, train_episodes)["success"])
        tried.append((c, float(hits.mean())))
        point = tuple(round(v, 3) for v in c.receiver_xy)
        say(
            f"receiver at {point}: reach {list(c.reach)}, swing {math.degrees(c.swing):.0f} deg, "
            f"training success {hits.mean():.3f}"
        )
    best, _ = max(tried, key=lambda t: t[1])
    team = scripted.pivot_policy(arena, best.receiver_xy, swing_rate)
    out = scripted.evaluate(arena, team, k_eval, episodes)
    hits = np.asarray(out["success"])
    k = int(hits.sum())
    per = scripted.per_target(hits, out["target"])
    ceiling = silent_ceiling.for_arena(arena)["level"].fraction
    say(
        f"{arena.registry_name} pivot team at {tuple(round(v, 3) for v in best.receiver_xy)}: "
        f"success {k / episodes:.3f}, per target "
        + ", ".join(f"{t}: {s:.2f}" for t, s, _ in per)
        + f"; geometric ceiling (level) {ceiling:.2f}"
    )
    return Pivot(
        arena=arena.registry_name,
        overrides=tuple(overrides),
        receiver_xy=best.receiver_xy,
        reach=best.reach,
        swing_rate=float(swing_rate),
        success=k / episodes,
        ci95=scripted.wilson_interval(k, episodes),
        drop=float(np.mean(np.asarray(out["drop"]))),
        per_target=per,
        geometric_ceiling=float(ceiling),
        train_episodes=train_episodes,
        episodes=episodes,
        candidates=tuple((c.receiver_xy, c.reach, c.swing, s) for c, s in tried),
    )
