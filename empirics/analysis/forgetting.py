"""Seeds that learn and then lose: a training curve's smoothed peak set against its end.

The held-out score is taken once, from the final parameters, so a seed whose team worked
well at some point of training and then decayed scores like one that never got there. The
two say different things about a search: the first found a good joint policy and did not
keep it, the second did not find one. This module tells them apart from the records' own
training curves (``train_success_curve``: the stochastic policy's success over the episodes
that ended in each logged update).

Each curve is smoothed by the mean of ``window`` consecutive readings (:func:`windows`), so
that one lucky update is no peak. With :math:`w_j` the window means in order,

.. math:: \\text{peak} = \\max_j w_j, \\qquad \\text{end} = w_{\\text{last}},

and since the end is one of the windows, :math:`\\text{peak} \\ge \\text{end}`. A seed is
*lost* when :math:`\\text{peak} - \\text{end} > \\text{margin}`. Runs log about sixteen
readings whatever their budget, so a window of three spans about a fifth of any run.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["MARGIN", "WINDOW", "Trajectory", "GroupForgetting", "by_group", "trajectory", "windows"]

#: readings in each window of the smoothed curve
WINDOW = 3
#: how far, in success, the end must lie below the peak for a seed to count as lost
MARGIN = 0.1


def windows(curve: Sequence[Sequence[float]], window: int = WINDOW) -> list[tuple[int, float]]:
    """The means of ``window`` consecutive readings of ``[[steps, value], ...]``, each keyed
    by the steps of its last reading; [] when the curve has fewer readings than ``window``.

    >>> windows([[0, 0.0], [1, 0.25], [2, 0.5], [3, 0.75]], 2)
    [(1, 0.125), (2, 0.375), (3, 0.625)]
    """
    if window < 1:
        raise ValueError(f"window must be at least 1 reading, not {window}")
    pts = [(int(s), float(v)) for s, v in curve]
    return [
        (pts[i + window - 1][0], sum(v for _, v in pts[i : i + window]) / window)
        for i in range(len(pts) - window + 1)
    ]


@dataclass(frozen=True)
class Trajectory:
    """One seed's smoothed training curve reduced to its peak and its end."""

    peak: float
    peak_steps: int
    end: float

    def drop(self) -> float:
        """How far the end lies below the peak (never negative)."""
        return self.peak - self.end

    def lost(self, margin: float = MARGIN) -> bool:
        """Whether the seed fell more than ``margin`` below its peak by the end."""
        return self.drop() > margin


def trajectory(curve: Sequence[Sequence[float]], window: int = WINDOW) -> Trajectory | None:
    """The :class:`Trajectory` of a training curve; None when it is too short for one window
    or holds a non-finite reading (stored as None: the seed diverged).

    >>> t = trajectory([[0, 0.0], [1, 0.9], [2, 0.9], [3, 0.9], [4, 0.3], [5, 0.3], [6, 0.3]])
    >>> round(t.peak, 3), t.peak_steps, round(t.end, 3), t.lost()
    (0.9, 3, 0.3, True)
    """
    if any(v is None for _, v in curve):
        return None
    ws = windows(curve, window)
    if not ws:
        return None
    steps, peak = max(ws, key=lambda sw: (sw[1], -sw[0]))  # the first window at the peak
    return Trajectory(peak=peak, peak_steps=steps, end=ws[-1][1])


@dataclass(frozen=True)
class GroupForgetting:
    """Per ``(spec, arena, condition)`` at one budget: which seeds were lost, and how the
    held-out success splits between them and the rest.

    ``shortfall_share`` is the lost seeds' part of what the group misses of a perfect score,
    :math:`\\sum_{s \\in L}(1 - y_s) / \\sum_s (1 - y_s)` over held-out successes
    :math:`y_s` (None when every seed scores 1).
    """

    spec: str
    arena: str
    condition: str
    steps: int
    lost: Mapping[int, Trajectory]
    kept: Mapping[int, Trajectory]
    success: Mapping[int, float]

    @property
    def n(self) -> int:
        """Seeds in the group (those with a trajectory)."""
        return len(self.success)

    @property
    def shortfall_share(self) -> float | None:
        total = sum(1.0 - y for y in self.success.values())
        if total <= 0:
            return None
        return sum(1.0 - self.success[s] for s in self.lost) / total

    def mean_success(self, lost: bool) -> float | None:
        """Mean held-out success of the lost seeds (``lost``) or of the rest."""
        seeds = self.lost if lost else self.kept
        return sum(self.success[s] for s in seeds) / len(seeds) if seeds else None


def by_group(
    records: Sequence[Mapping[str, Any]], margin: float = MARGIN, window: int = WINDOW
) -> list[GroupForgetting]:
    """:class:`GroupForgetting` of every ``(spec, arena, condition, steps)`` whose records
    carry training curves, seeds without a :func:`trajectory` left out; sorted by key."""
    groups: dict[tuple[str, str, str, int], dict[int, tuple[Trajectory, float]]] = {}
    for r in records:
        t = trajectory(r.get("train_success_curve") or [], window)
        if t is None:
            continue
        key = (str(r["spec"]), str(r["arena"]), str(r["condition"]), int(r["steps"]))
        groups.setdefault(key, {})[int(r["seed"])] = (t, float(r["success"]))
    out = []
    for (spec, arena, cond, steps), seeds in sorted(groups.items()):
        lost = {s: t for s, (t, _) in sorted(seeds.items()) if t.lost(margin)}
        kept = {s: t for s, (t, _) in sorted(seeds.items()) if s not in lost}
        success = {s: y for s, (_, y) in sorted(seeds.items())}
        out.append(GroupForgetting(spec, arena, cond, steps, lost, kept, success))
    return out
