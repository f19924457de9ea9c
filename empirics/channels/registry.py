"""The registry of channel conditions: name -> configured channel.

>>> from empirics.channels.registry import load
>>> load("vq_k4").rate_bits, load("oracle").rate_bits, load("dru_b2").rate_bits
(2.0, None, 2.0)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from empirics.channels.ae_grounding import AEGrounding
from empirics.channels.base import Channel
from empirics.channels.dru import DRU, STDRU
from empirics.channels.eccles import Eccles
from empirics.channels.gumbel import GumbelST
from empirics.channels.ib_vq import IBVQ
from empirics.channels.reference import Engineered, Oracle, Silence
from empirics.channels.rial import RIAL
from empirics.channels.vq import VQ

#: condition name -> factory of its default configuration
CONDITIONS: dict[str, Callable[[], Channel]] = {
    "silence": Silence,
    "oracle": Oracle,
    "engineered": Engineered,
    "vq_k2": lambda: VQ(name="vq_k2", codes=2),
    "vq_k4": lambda: VQ(name="vq_k4", codes=4),
    "vq_k8": lambda: VQ(name="vq_k8", codes=8),
    "vq_k16": lambda: VQ(name="vq_k16", codes=16),
    "cat_k4": GumbelST,
    "dru_b2": DRU,
    "stdru_b2": STDRU,
    "rial": RIAL,
    "eccles": Eccles,
    "ae_grounding": AEGrounding,
    "ib_vq": IBVQ,
}


def names() -> tuple[str, ...]:
    """Every registered condition, in registry order."""
    return tuple(CONDITIONS)


def load(name: str, **overrides: Any) -> Channel:
    """The channel of condition ``name``, with configuration fields replaced by ``overrides``."""
    if name not in CONDITIONS:
        raise ValueError(f"unknown channel condition {name!r}; known: {', '.join(CONDITIONS)}")
    channel = CONDITIONS[name]()
    if overrides:
        known = {f.name for f in dataclasses.fields(channel)}
        unknown = sorted(set(overrides) - known - {"name"})
        if unknown or "name" in overrides:
            bad = unknown or ["name"]
            raise ValueError(f"cannot override {bad} of channel {name!r}; fields: {sorted(known)}")
        from empirics.overrides import type_problem

        problem = type_problem(channel, overrides)
        if problem:
            raise ValueError(f"channel {name!r}: {problem}")
        channel = dataclasses.replace(channel, **overrides)
    return channel


def rate_table() -> dict[str, dict[str, float | None]]:
    """``{condition: {"bits": rate}}`` for every condition (oracle: ``None``)."""
    return {name: {"bits": load(name).rate_bits} for name in CONDITIONS}
