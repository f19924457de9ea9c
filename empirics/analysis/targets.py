"""What a held-out score means where episodes differ only in their hidden target.

On the contact-rich arenas a reset draws the hidden target and nothing else, the physics is
deterministic and the held-out evaluation is greedy (policy means, hard messages). A seed's
held-out episodes are then copies of at most four distinct episodes, one per target, and
its success is the share of episodes whose target lies in the set ``S`` of targets the
team solves. (Copies up to rounding: batch lanes round differently, so copies drift apart
by about 1e-5 over a few contact steps; the records test whether that ever changes an
outcome.)

.. math::

    \\text{success} = \\frac{1}{n} \\sum_{k \\in S} c_k,

with ``c_k`` the number of held-out episodes of target ``k`` (``n = \\sum_k c_k``). Given
the counts, a recorded success therefore names ``S`` up to the subsets whose counts have
the same sum (:func:`consistent_sets`); a recorded success that no subset explains would
contradict the premise and is reported as such, so the premise is checked by every record.
Sixteen subsets give at most sixteen scores of the ``n + 1`` possible, so a record that
did not decompose by target would be explained by chance only about one time in eight at
``n = 128``.

``|S| / 4``, the share of targets solved, weighs every target equally; the recorded success
weighs them by the draw of held-out episodes, which adds multinomial noise of its own.

:func:`held_out_counts` reproduces the trainer's held-out episodes of every seed
(``Trainer.held_out_start``) and checks, on their first states, that episodes of one target
are identical.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "SolvedTargets",
    "consistent_sets",
    "counts_for",
    "held_out_counts",
    "read_counts",
    "solved_histogram",
    "solved_targets",
    "summarise_conditions",
]


def consistent_sets(counts: Sequence[int], successes: int) -> list[tuple[int, ...]]:
    """Every set of targets whose held-out episode counts sum to ``successes``.

    >>> consistent_sets([31, 46, 25, 26], 25)
    [(2,)]
    >>> consistent_sets([25, 36, 31, 36], 61)
    [(0, 1), (0, 3)]
    >>> consistent_sets([30, 30, 30, 38], 31)
    []
    """
    c = [int(x) for x in counts]
    return [
        subset
        for r in range(len(c) + 1)
        for subset in itertools.combinations(range(len(c)), r)
        if sum(c[k] for k in subset) == int(successes)
    ]


@dataclasses.dataclass(frozen=True)
class SolvedTargets:
    """The targets one record's team solves, as far as its held-out success tells.

    ``sets``: every consistent set (:func:`consistent_sets`); empty when none explains the
    success. ``fewest`` / ``most``: the range of ``|S|`` over them (None when empty).
    """

    seed: int
    success: float
    counts: tuple[int, ...]
    sets: tuple[tuple[int, ...], ...]

    @property
    def explained(self) -> bool:
        return bool(self.sets)

    @property
    def fewest(self) -> int | None:
        return min(len(s) for s in self.sets) if self.sets else None

    @property
    def most(self) -> int | None:
        return max(len(s) for s in self.sets) if self.sets else None

    @property
    def exact(self) -> int | None:
        """``|S|`` when every consistent set has the same size, else None."""
        return self.fewest if self.sets and self.fewest == self.most else None


def solved_targets(record: Mapping[str, Any], counts: Sequence[int]) -> SolvedTargets:
    """:class:`SolvedTargets` of a ledger record given its seed's held-out ``counts``.

    Raises
    ------
    ValueError
        The record's ``eval_episodes`` differs from ``sum(counts)``, or its success is not a
        whole number of episodes.
    """
    n = int(sum(counts))
    episodes = int(record.get("eval_episodes", n))
    if episodes != n:
        raise ValueError(
            f"record of seed {record.get('seed')} was evaluated on {episodes} episodes; the "
            f"counts are of {n}"
        )
    wins = float(record["success"]) * n
    if abs(wins - round(wins)) > 1e-6 * n:
        raise ValueError(f"success {record['success']} is not a whole number of {n} episodes")
    sets = consistent_sets(counts, round(wins))
    return SolvedTargets(int(record["seed"]), float(record["success"]), tuple(counts), tuple(sets))


def _same_except_keys(states: Any, rows: np.ndarray) -> bool:
    """Whether the states at ``rows`` agree on every leaf but PRNG keys."""
    import jax

    for path, leaf in jax.tree_util.tree_leaves_with_path(states):
        if any(str(getattr(k, "key", "")) == "key" for k in path):
            continue
        x = np.asarray(leaf)[rows]
        if not np.array_equal(x, np.broadcast_to(x[:1], x.shape)):
            return False
    return True


def held_out_counts(
    arena: str,
    seeds: Sequence[int],
    *,
    episodes: int = 128,
    arena_overrides: tuple[tuple[str, Any], ...] = (),
) -> dict[int, list[int]]:
    """Per seed, the number of held-out episodes of each target, as the trainer draws them.

    Raises
    ------
    ValueError
        Two held-out episodes of one target begin in different states (beyond their PRNG
        keys): on that arena a record's success does not decompose by target.
    """
    from empirics.ppo.train import TrainConfig, Trainer, seed_keys, split_seed_key

    config = TrainConfig(
        arena=arena,
        condition="silence",
        arena_overrides=tuple(arena_overrides),
        num_envs=2,
        rollout_len=2,
        num_minibatches=1,
        total_steps=4,
        eval_episodes=episodes,
    )
    trainer = Trainer(config)
    n_targets = int(trainer.arena.config.n_targets)
    out: dict[int, list[int]] = {}
    for seed, key in zip(seeds, seed_keys(list(seeds))):
        states, _ = trainer.held_out_start(split_seed_key(key)[3])
        hidden = np.asarray(states.info["hidden"])
        for k in range(n_targets):
            rows = np.flatnonzero(hidden == k)
            if len(rows) > 1 and not _same_except_keys(states, rows):
                raise ValueError(
                    f"{arena}: held-out episodes of seed {seed} with target {k} begin in "
                    "different states, so success does not decompose by target"
                )
        out[int(seed)] = np.bincount(hidden, minlength=n_targets).astype(int).tolist()
    return out


def counts_for(doc: Mapping[str, Any], arena: str, episodes: int) -> dict[int, list[int]]:
    """The stored held-out counts of ``arena`` at ``episodes`` per seed (``{}``: none)."""
    entry = doc.get(arena, {}).get(str(int(episodes)), {})
    return {int(s): list(c) for s, c in entry.items()}


def solved_histogram(rows: Sequence[SolvedTargets]) -> dict[str, int]:
    """Seeds by ``|S|`` (keys ``"0"`` .. ``"<n_targets>"``), plus ``ambiguous`` (consistent
    sets of different sizes) and ``unexplained`` (no consistent set)."""
    k = len(rows[0].counts) if rows else 4
    hist: dict[str, int] = {str(i): 0 for i in range(k + 1)}
    hist.update(ambiguous=0, unexplained=0)
    for r in rows:
        if not r.explained:
            hist["unexplained"] += 1
        elif r.exact is None:
            hist["ambiguous"] += 1
        else:
            hist[str(r.exact)] += 1
    return hist


def summarise_conditions(
    doc: Mapping[str, Any], records: Sequence[Mapping[str, Any]]
) -> dict[tuple[str, str, str], dict[str, Any]]:
    """Per (spec, arena, condition) of the records whose seeds have stored counts.

    ``n``: records decomposed (diverged seeds are left out and counted in ``diverged``);
    ``success``: their mean held-out success; ``solved_share_low`` / ``_high``: the mean of
    ``|S| / n_targets`` taking every ambiguous seed at its fewest / most targets, over the
    explained seeds; ``histogram``: seeds by ``|S|`` (0 .. n_targets), with ``ambiguous``
    (consistent sets of different sizes) and ``unexplained`` (no consistent set: the
    premise fails for that record); ``per_seed``: each seed's consistent sets.
    """
    groups: dict[tuple[str, str, str], list[SolvedTargets]] = {}
    diverged: dict[tuple[str, str, str], int] = {}
    for rec in records:
        arena = str(rec["arena"])
        counts = counts_for(doc, arena, int(rec.get("eval_episodes", 128))).get(int(rec["seed"]))
        if counts is None:
            continue
        key = (str(rec["spec"]), arena, str(rec["condition"]))
        if rec.get("diverged"):
            diverged[key] = diverged.get(key, 0) + 1
            continue
        groups.setdefault(key, []).append(solved_targets(rec, counts))
    out: dict[tuple[str, str, str], dict[str, Any]] = {}
    for key in sorted(groups):
        rows = sorted(groups[key], key=lambda r: r.seed)
        k = len(rows[0].counts)
        hist = solved_histogram(rows)
        explained = [r for r in rows if r.explained]
        low = [r.fewest / k for r in explained]
        high = [r.most / k for r in explained]
        surely = [sum(all(t in s for s in r.sets) for r in explained) for t in range(k)]
        maybe = [sum(any(t in s for s in r.sets) for r in explained) for t in range(k)]
        out[key] = {
            "n": len(rows),
            "per_target_low": surely,
            "per_target_high": maybe,
            "diverged": diverged.get(key, 0),
            "success": float(np.mean([r.success for r in rows])),
            "solved_share_low": float(np.mean(low)) if low else float("nan"),
            "solved_share_high": float(np.mean(high)) if high else float("nan"),
            "histogram": hist,
            "per_seed": {r.seed: [list(s) for s in r.sets] for r in rows},
        }
    return out


def read_counts(path: Path) -> dict[str, Any]:
    """The counts file (``{arena: {episodes: {seed: [c_0, ...]}}}``), or ``{}``."""
    if not path.exists():
        return {}
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: expected an object {{arena: {{episodes: {{seed: counts}}}}}}")
    return doc
