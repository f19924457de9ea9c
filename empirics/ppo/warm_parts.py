"""Which parts of the agents a warm start takes fresh rather than from its source run.

Kept free of JAX so that experiment specs can check the names without loading a backend.
"""

from __future__ import annotations

from typing import Any

__all__ = ["WARM_FRESH_PARTS", "check_warm_fresh", "is_fresh_leaf"]

#: Parts of the agents a warm start can take fresh instead of from its source.
WARM_FRESH_PARTS: tuple[str, ...] = ("log_std", "critics", "sender", "receiver")


def check_warm_fresh(parts: Any) -> tuple[str, ...]:
    """``parts`` as a sorted tuple of distinct names of :data:`WARM_FRESH_PARTS`.

    >>> check_warm_fresh(["critics", "log_std"])
    ('critics', 'log_std')

    Raises
    ------
    ValueError
        A name is unknown or repeated, or ``parts`` is a bare string.
    """
    if isinstance(parts, str):
        raise ValueError(f"warm_fresh is a list of part names, got the string {parts!r}")
    names = tuple(str(p) for p in parts)
    unknown = [p for p in names if p not in WARM_FRESH_PARTS]
    if unknown:
        raise ValueError(f"warm_fresh: unknown part(s) {unknown}; known: {list(WARM_FRESH_PARTS)}")
    if len(set(names)) != len(names):
        raise ValueError(f"warm_fresh names a part twice: {list(names)}")
    return tuple(sorted(names))


def is_fresh_leaf(path: tuple[str, ...], parts: tuple[str, ...]) -> bool:
    """Whether the agent-tree leaf at ``path`` (key names, agent first) belongs to ``parts``.

    >>> is_fresh_leaf(("receiver", "actor", "params", "log_std"), ("log_std",))
    True
    >>> is_fresh_leaf(("sender", "critic", "params", "Dense_0", "bias"), ("receiver",))
    False
    """
    agent = path[0]
    return (
        agent in parts
        or ("critics" in parts and "critic" in path)
        or ("log_std" in parts and path[-1] == "log_std")
    )
