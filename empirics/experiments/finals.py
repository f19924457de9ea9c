"""Final parameters kept compact: a finished run's actors without their critics.

The committed final parameters of a run are read by cross-play, the semantics and the
transfer analysis, which run the policies and never a critic; warm starts read whole agents.
So a run kept only for cross-play can drop its critics (about half its bytes: the critic of
each agent is as large as its actor), which keeps the tree that travels to an accelerator
under its size limit. The kept arrays are byte-identical, so a compacted run's cross-play is
the same as the full run's; a warm start from a compacted run is refused
(:func:`empirics.ppo.checkpoint.load` without ``fill_missing``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Compacted", "compact_run", "is_critic_leaf"]

_FINAL = re.compile(r"final_seed(\d+)\.npz$")


def is_critic_leaf(names: tuple[str, ...]) -> bool:
    """Whether the agent-tree leaf at key path ``names`` belongs to a critic.

    >>> is_critic_leaf(("sender", "critic", "params", "Dense_0", "kernel"))
    True
    >>> is_critic_leaf(("receiver", "actor", "params", "log_std"))
    False
    """
    return "critic" in names


@dataclass(frozen=True)
class Compacted:
    """What :func:`compact_run` did to one run folder."""

    run_dir: Path
    files: int
    bytes_before: int
    bytes_after: int


def compact_run(run_dir: str | Path) -> Compacted:
    """Drop the critics from every ``final_seed<s>.npz`` of ``run_dir``, in place.

    The template comes from the training configuration stored in the first checkpoint's
    metadata; every file is checked against it before any is rewritten.

    Raises
    ------
    FileNotFoundError
        ``run_dir`` holds no ``final_seed<s>.npz``.
    ValueError
        A checkpoint carries no configuration, does not match it, is compact already, or
        holds no critic (an ES run's finals, say).
    """
    import jax

    from empirics.ppo import checkpoint
    from empirics.ppo.train import TrainConfig, Trainer

    run_dir = Path(run_dir)
    files = sorted(
        (p for p in run_dir.iterdir() if _FINAL.search(p.name)),
        key=lambda p: int(_FINAL.search(p.name).group(1)),
    )
    if not files:
        raise FileNotFoundError(f"{run_dir} holds no final_seed<s>.npz")
    meta = checkpoint.read_meta(files[0])
    if "config" not in meta:
        raise ValueError(f"{files[0]} carries no training configuration")
    for f in files:
        if checkpoint.KEPT in checkpoint.read_meta(f):
            raise ValueError(f"checkpoint {f} is compact already")
    template = Trainer.for_config(TrainConfig.from_dict(meta["config"])).init_params(
        jax.random.PRNGKey(0)
    )
    agents = {"sender": template["sender"], "receiver": template["receiver"]}
    for f in files:
        checkpoint.load(f, agents)  # refuse before rewriting anything
    before = after = 0
    for f in files:
        b, a = checkpoint.compact(f, agents, lambda names: not is_critic_leaf(names))
        before, after = before + b, after + a
    return Compacted(run_dir, len(files), before, after)
