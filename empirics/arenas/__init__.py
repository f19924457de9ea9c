"""The arena registry: ``load(name, **overrides)`` and ``names()``.

>>> names()
('uav_ugv', 'bimanual', 'bimanual_pc', 'bihumanoid', 'uav_ugv_balanced')

Besides the MuJoCo arenas it holds ``toy`` (:mod:`empirics.arenas.toy`), the pure-JAX
signalling arena the trainer's tests learn on: ``load("toy")`` builds it like any other, but
``names()`` leaves it out, since it has no physics to render, benchmark or measure.
"""

from __future__ import annotations

import importlib
from typing import Any

from empirics.arenas.base import MESSAGE_SLOTS, MultiAgentArena, State, replace_config

#: registry name -> (module, class name); modules are imported on first use
_REGISTRY: dict[str, tuple[str, str]] = {
    "uav_ugv": ("empirics.arenas.uav_ugv", "UavUgv"),
    "bimanual": ("empirics.arenas.bimanual", "Bimanual"),
    "bimanual_pc": ("empirics.arenas.bimanual_pc", "BimanualPC"),
    "bihumanoid": ("empirics.arenas.bihumanoid", "BiHumanoid"),
    "uav_ugv_balanced": ("empirics.arenas.uav_ugv_balanced", "UavUgvBalanced"),
}
#: arenas ``load`` builds but ``names`` does not list (no MuJoCo model)
_UNLISTED: dict[str, tuple[str, str]] = {"toy": ("empirics.arenas.toy", "ToySignalling")}

__all__ = ["MESSAGE_SLOTS", "MultiAgentArena", "State", "default_config", "load", "names"]


def names() -> tuple[str, ...]:
    """The registered arena names: the paper's three in order of increasing coupling, then
    the variants (``uav_ugv_balanced``: the uncoupled arena with a balanced context)."""
    return tuple(_REGISTRY)


def _module(name: str):
    if not isinstance(name, str):
        raise TypeError(f"arena name must be a string, got {type(name).__name__}")
    if name not in _REGISTRY and name not in _UNLISTED:
        raise ValueError(f"unknown arena {name!r}; known arenas: {', '.join(_REGISTRY)}")
    return importlib.import_module({**_REGISTRY, **_UNLISTED}[name][0])


def default_config(name: str) -> Any:
    """The named arena's default (paper) configuration."""
    return _module(name).default_config()


def load(name: str, **overrides: Any) -> MultiAgentArena:
    """Build the named arena; ``overrides`` replace fields of its default configuration.

    Raises ``ValueError`` naming the problem for an unknown arena or an unknown field.
    """
    module = _module(name)
    config = replace_config(module.default_config(), overrides)
    return getattr(module, {**_REGISTRY, **_UNLISTED}[name][1])(config)
