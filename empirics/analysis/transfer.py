"""What inherited agents do with a fresh channel, before any training.

A warm start (spec ``warmstart``) loads a source run's final agents -- both actors, the
message head and both critics -- and gives them the channel of another condition, freshly
initialised. How well that team plays *before its first update* separates two questions the
warm-start result alone cannot: does the inherited receiver still act on what it now hears
(a listener whose input changed form may do worse than one told nothing), and how much of
the later learning curve is recovery rather than discovery.

:func:`transfer_success` evaluates exactly the state a warm-started
:class:`~empirics.ppo.session.TrainSession` begins from
(:func:`~empirics.ppo.session.warm_start_state`: the same seed keys, so the same fresh
codebook and the same held-out episodes), under any number of *targets*: a condition with
optional channel overrides, each a :class:`Target`. The source's own condition as a target
re-reads the source run's held-out success (its final evaluation, on its own episodes).

``ratebound transfer --run-dir D`` prints one row per target and ``--json`` the per-seed
values (``results/transfer/`` keeps the committed ones).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from empirics.overrides import field_value

__all__ = ["Target", "parse_target", "target_config", "transfer_success", "summarise"]


@dataclasses.dataclass(frozen=True)
class Target:
    """A channel the inherited agents are evaluated with.

    ``label`` names the row; ``condition`` is a channel registry name; ``channel_overrides``
    replace its configuration (``empirics.channels.load``).
    """

    label: str
    condition: str
    channel_overrides: tuple[tuple[str, Any], ...] = ()


def parse_target(text: str) -> Target:
    """``LABEL=CONDITION[:FIELD=VALUE,...]`` as a :class:`Target` (values read as JSON where
    they parse, else as strings).

    >>> parse_target("letters=vq_k4:init_codebook=letters")
    Target(label='letters', condition='vq_k4', channel_overrides=(('init_codebook', 'letters'),))
    >>> parse_target("silence")
    Target(label='silence', condition='silence', channel_overrides=())
    """
    label, eq, rest = text.partition("=")
    if not eq:
        label, rest = text, text
    condition, _, fields = rest.partition(":")
    if not label or not condition:
        raise ValueError(f"target {text!r} is not LABEL=CONDITION[:FIELD=VALUE,...]")
    over = []
    for item in filter(None, fields.split(",")):
        try:
            field, value = field_value(item)
        except ValueError:
            field = ""
        if not field:
            raise ValueError(f"target {text!r}: channel override {item!r} is not FIELD=VALUE")
        over.append((field, value))
    return Target(label, condition, tuple(sorted(over)))


def target_config(source, target: Target, eval_episodes: int | None = None):
    """The source run's ``TrainConfig`` with the target's channel (and, if given, another
    number of held-out episodes); arena, overrides, networks and budget are the source's."""
    changes: dict[str, Any] = {
        "condition": target.condition,
        "channel_overrides": target.channel_overrides,
    }
    if eval_episodes is not None:
        changes["eval_episodes"] = int(eval_episodes)
    return dataclasses.replace(source, **changes)


def transfer_success(
    source_dir: Path,
    seeds: Sequence[int],
    targets: Sequence[Target],
    *,
    eval_episodes: int | None = None,
    progress=None,
) -> dict[str, dict[int, dict[str, float]]]:
    """``{label: {seed: {"success", "return", ["perplexity"]}}}`` of the source run's final
    agents under each target's fresh channel, before any update.

    The source configuration is read from the checkpoint metadata of its first seed.

    Raises
    ------
    FileNotFoundError
        A seed has no ``final_seed<s>.npz`` in ``source_dir``.
    ValueError
        The checkpoints carry no configuration, a label repeats, or a seed diverged.
    """
    import jax

    from empirics.ppo import checkpoint
    from empirics.ppo.session import warm_start_state
    from empirics.ppo.train import TrainConfig, Trainer

    source_dir = Path(source_dir)
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("name at least one seed")
    labels = [t.label for t in targets]
    if len(set(labels)) != len(labels):
        raise ValueError(f"target labels repeat: {labels}")
    for s in seeds:
        if not (source_dir / f"final_seed{s}.npz").is_file():
            raise FileNotFoundError(f"{source_dir} holds no final_seed{s}.npz")
    meta = checkpoint.read_meta(source_dir / f"final_seed{seeds[0]}.npz")
    if "config" not in meta:
        raise ValueError(f"{source_dir} checkpoints carry no training configuration")
    source = TrainConfig.from_dict(meta["config"])
    out: dict[str, dict[int, dict[str, float]]] = {}
    for target in targets:
        trainer = Trainer.for_config(target_config(source, target, eval_episodes))
        state = warm_start_state(trainer, source_dir, seeds)
        result = jax.device_get(trainer.evaluate(state))
        out[target.label] = {
            s: {k: float(np.asarray(v)[i]) for k, v in result.items() if k != "finished"}
            for i, s in enumerate(seeds)
        }
        if progress is not None:
            mean = np.mean([v["success"] for v in out[target.label].values()])
            progress(f"{target.label}: mean held-out success {mean:.3f} over {len(seeds)} seeds")
    return out


def summarise(per_seed: Mapping[int, Mapping[str, float]]) -> dict[str, float]:
    """Mean success and its 95% t half-width over seeds (half-width NaN for one seed)."""
    from empirics.analysis import stats

    vals = np.array([v["success"] for _, v in sorted(per_seed.items())], float)
    if vals.size < 2:
        return {"n": int(vals.size), "mean": float(vals.mean()), "hw": float("nan")}
    m = stats.mean_ci(vals)
    return {"n": int(vals.size), "mean": float(m.mean), "hw": float(m.half_width)}
