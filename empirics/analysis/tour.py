"""The tour team: a silent team that needs no information at all, run in the physics.

A bimanual episode succeeds the first time the lifted bar's centre comes within the
tolerance of the hidden target, and passing any other target costs nothing. So a team that
knows nothing can carry the bar past every target in turn and is rewarded when the right one
comes by. :func:`empirics.scripted.tour_policy` is that team: both hands track one fixed path
(:func:`empirics.scripted.tour_path`, a loop of radius ``r`` about the start). Neither agent
reads the target, the symbol or the contact. This module measures what it reaches:

1. Candidate radii (:func:`candidates`). A radius qualifies when the planned path passes
   within the tolerance of every target before the horizon ends. For each one, the control
   step at which it first comes within the tolerance of each target.
2. Each candidate's team on ``train`` episodes. The most successful is kept; ties go to the
   smaller radius, the shorter loop. Only training episodes are spent on the choice.
3. Its success on fresh episodes, with a Wilson 95% interval, its drop rate, and its success
   per target.
4. The same lift with the loop's speed at 0 (the bar lifted and held still) on the training
   episodes: its drop rate and mean length say how long the grip lasts without motion, which
   tells a tour's drops from the grip's own lifetime on that configuration.

The tour needs no information, so its success is a floor under every silent team and every
channel condition on the same arena. Where it reaches what the informed team reaches, the
task does not need information within its horizon: what a channel changes there is how fast
the bar gets there (the return), not whether it does (the success). This is unlike
:mod:`empirics.analysis.pivot`, whose receiver parks and which the geometric ceiling of
:mod:`empirics.analysis.silent_ceiling` bounds: the tour's receiver moves, along a path that
is the same in every episode.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

import jax
import numpy as np

from empirics import scripted

__all__ = ["RADII", "Candidate", "Tour", "candidates", "measure"]

#: radii tried, as offsets inward from the targets' mean distance to the start (m)
RADII = (0.06, 0.05, 0.04, 0.03)


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A loop radius and the control step its path first passes each target within the
    tolerance (in target order)."""

    radius: float
    first_pass: tuple[int, ...]


def candidates(arena, *, inward: Sequence[float] = RADII) -> tuple[Candidate, ...]:
    """The radii of step 1 of the module doc, smallest first: those whose planned path passes
    every target within the tolerance before the horizon ends.

    >>> from empirics import arenas
    >>> c = candidates(arenas.load("bimanual_pc"))
    >>> [round(x.radius, 2) for x in c], max(c[0].first_pass) < 120
    ([0.16, 0.17, 0.18, 0.19], True)
    """
    if not inward:
        raise ValueError("need at least one radius offset")
    targets = np.asarray(arena.targets, np.float64)
    ring = float(np.mean(np.linalg.norm(targets, axis=1)))
    tol = float(arena.config.tolerance)
    out = []
    for d in sorted(set(float(x) for x in inward), reverse=True):
        r = round(ring - d, 4)
        if not (math.isfinite(r) and r > 0):
            raise ValueError(f"offset {d} leaves no positive radius (targets at {ring:.3f} m)")
        path = scripted.tour_path(arena, r)
        near = np.linalg.norm(path[None, :, :2] - targets[:, None, :], axis=-1) <= tol
        if near.any(axis=1).all():
            out.append(Candidate(r, tuple(int(np.argmax(row)) for row in near)))
    return tuple(out)


@dataclasses.dataclass(frozen=True)
class Tour:
    """One arena configuration's tour team, with the candidates it was chosen from."""

    arena: str
    overrides: tuple[tuple[str, Any], ...]
    radius: float
    first_pass: tuple[int, ...]
    success: float
    ci95: tuple[float, float]
    drop: float
    #: mean control steps of the held-out episodes (success, drop or the horizon ends them)
    length: float
    #: mean held-out team return: the tour's detours cost progress reward and step cost, so
    #: its return sits below the informed team's even where its success does not
    mean_return: float
    #: per target index: held-out success and the number of episodes of that target
    per_target: tuple[tuple[int, float, int], ...]
    train_episodes: int
    episodes: int
    #: per candidate: radius, first passes, training success
    candidates: tuple[tuple[float, tuple[int, ...], float], ...]
    #: the bar lifted and held still on the training episodes: drop rate and mean length
    hold_drop: float
    hold_length: float

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["overrides"] = dict(self.overrides)
        d["first_pass"] = list(self.first_pass)
        d["ci95"] = list(self.ci95)
        d["per_target"] = {str(k): {"success": s, "episodes": n} for k, s, n in self.per_target}
        d["candidates"] = [
            {"radius": r, "first_pass": list(f), "train_success": s} for r, f, s in self.candidates
        ]
        return d


def measure(
    arena,
    *,
    overrides: Sequence[tuple[str, Any]] = (),
    train_episodes: int = 64,
    episodes: int = 256,
    seed: int = 0,
    inward: Sequence[float] = RADII,
    progress: Callable[[str], None] | None = None,
) -> Tour:
    """Choose the radius on ``train_episodes`` episodes and score the tour team on
    ``episodes`` fresh ones (module docstring)."""
    if train_episodes < 1 or episodes < 1:
        raise ValueError(
            f"need >= 1 training episode and >= 1 episode, got {train_episodes}, {episodes}"
        )
    say = progress or (lambda _line: None)
    cands = candidates(arena, inward=inward)
    if not cands:
        raise ValueError("no radius passes every target within the horizon")
    k_train, k_eval = jax.random.split(jax.random.key(seed))
    tried = []
    for c in cands:
        team = scripted.tour_policy(arena, c.radius)
        hits = np.asarray(scripted.evaluate(arena, team, k_train, train_episodes)["success"])
        tried.append((c, float(hits.mean())))
        say(
            f"radius {c.radius:.3f} m: passes targets at steps {list(c.first_pass)}, "
            f"training success {hits.mean():.3f}"
        )
    best = max(tried, key=lambda t: t[1])[0]  # the first maximum: the smallest radius
    out = scripted.evaluate(arena, scripted.tour_policy(arena, best.radius), k_eval, episodes)
    hits = np.asarray(out["success"])
    k = int(hits.sum())
    per = scripted.per_target(hits, out["target"])
    held = scripted.evaluate(
        arena, scripted.tour_policy(arena, best.radius, speed=0.0), k_train, train_episodes
    )
    hold_drop = float(np.mean(np.asarray(held["drop"])))
    hold_length = float(np.mean(np.asarray(held["length"])))
    say(
        f"{arena.registry_name} tour team, radius {best.radius:.3f} m: success {k / episodes:.3f}, "
        "per target "
        + ", ".join(f"{t}: {s:.2f}" for t, s, _ in per)
        + f"; the bar held still drops in {hold_drop:.3f} of episodes (mean length "
        f"{hold_length:.1f})"
    )
    return Tour(
        arena=arena.registry_name,
        overrides=tuple(overrides),
        radius=best.radius,
        first_pass=best.first_pass,
        success=k / episodes,
        ci95=scripted.wilson_interval(k, episodes),
        drop=float(np.mean(np.asarray(out["drop"]))),
        length=float(np.mean(np.asarray(out["length"]))),
        mean_return=float(np.mean(np.asarray(out["return"]))),
        per_target=per,
        train_episodes=train_episodes,
        episodes=episodes,
        candidates=tuple((c.radius, c.first_pass, s) for c, s in tried),
        hold_drop=hold_drop,
        hold_length=hold_length,
    )
