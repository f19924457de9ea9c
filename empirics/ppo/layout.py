"""How a training program is laid out on the devices, as opposed to what it computes.

:class:`ProgramLayout` sets the scans' unrolling and whether the optimiser runs on one
flattened vector; :func:`seed_mesh` and :func:`shard` place a batch of seeds on the local
devices; :class:`JitCache` keeps each compiled entry point of a trainer, so a program compiles
once per trainer. None of this is hashed into a record's configuration: a layout changes how
fast a run is, and the seed-only sharding not even the floating point.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

import jax
import numpy as np

__all__ = ["JitCache", "ProgramLayout", "seed_mesh", "shard"]


@dataclasses.dataclass(frozen=True)
class ProgramLayout:
    """How the training program is laid out on the device -- not what it computes, so it
    is not part of ``TrainConfig`` or its hash.

    Attributes
    ----------
    rollout_unroll, minibatch_unroll : iterations of the rollout scan and of each epoch's
        minibatch scan unrolled into one loop body (fewer loop trips on the device).
    flat_optimizer : run gradient clipping and Adam on one flattened vector of every
        parameter (``optax.flatten``: a few large kernels instead of a few per leaf). Adam
        is elementwise, so only the summation order of the global norm changes; the
        optimiser state's tree differs, so a checkpoint resumes only under its own layout.

    ``default_for(arena)`` is the layout a run gets unless it names one; see there.
    """

    rollout_unroll: int = 1
    minibatch_unroll: int = 1
    flat_optimizer: bool = False

    def __post_init__(self):
        for name in ("rollout_unroll", "minibatch_unroll"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")

    @classmethod
    def parse(cls, text: str) -> ProgramLayout:
        """``"R:M"`` or ``"R:M:flat"`` -> the layout with those unrolls (and flat Adam)."""
        parts = text.split(":")
        if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] != "flat"):
            raise ValueError(f"a layout is R:M or R:M:flat, got {text!r}")
        try:
            r, m = int(parts[0]), int(parts[1])
        except ValueError:
            raise ValueError(f"a layout's R and M are integers, got {text!r}") from None
        return cls(rollout_unroll=r, minibatch_unroll=m, flat_optimizer=len(parts) == 3)

    @classmethod
    def default_for(cls, arena: str) -> ProgramLayout:
        """The layout a run on ``arena`` gets unless it names one: ``4:4:flat`` on the
        uncoupled arena, whose physics is cheap, so unrolling the scans speeds its update up;
        ``1:1`` on the contact-rich arenas, where an update is mostly physics and unrolling the
        rollout multiplies the compiled MJX steps, costing more compile time than it saves.
        The measurements are in ``results/benchmarks/README.md``.
        """
        return cls.parse("4:4:flat") if arena == "uav_ugv" else cls()

    @property
    def label(self) -> str:
        flat = ":flat" if self.flat_optimizer else ""
        return f"{self.rollout_unroll}:{self.minibatch_unroll}{flat}"


def seed_mesh(
    devices: Sequence[Any], n_seeds: int, num_envs: int, eval_episodes: int
) -> jax.sharding.Mesh | None:
    """The device mesh ``("seed", "env")`` for ``n_seeds`` seeds (``None``: one device).

    Seeds are spread over ``gcd(n_seeds, n_devices)`` devices; the remaining factor of the
    devices splits each seed's environments when ``num_envs`` and ``eval_episodes`` divide
    evenly (otherwise those devices stay idle). Sharding only the seed axis keeps every seed's
    computation on one device, so results match the single-device run bit for bit; splitting
    environments spreads a seed's reductions over devices.
    """
    n_dev = len(devices)
    ds = math.gcd(n_seeds, n_dev)
    de = n_dev // ds
    if num_envs % de or eval_episodes % de:
        de = 1
    if ds * de == 1:
        return None
    grid = np.array(list(devices)[: ds * de], dtype=object).reshape(ds, de)
    return jax.sharding.Mesh(grid, ("seed", "env"))


def shard(tree: Any, mesh: jax.sharding.Mesh | None) -> Any:
    """``tree`` placed on ``mesh``: every leaf's leading (seed) axis over ``seed``, and for a
    training state (a tree with an ``env_state`` field) the environment axis of that field over
    ``env`` too. With no mesh the tree is returned as it is."""
    if mesh is None:
        return tree
    P = jax.sharding.PartitionSpec
    by_seed = jax.sharding.NamedSharding(mesh, P("seed"))
    if hasattr(tree, "env_state") and hasattr(tree, "replace"):
        by_env = jax.sharding.NamedSharding(mesh, P("seed", "env"))
        fields = {f.name: getattr(tree, f.name) for f in dataclasses.fields(tree)}
        placed = {
            k: jax.device_put(v, by_env if k == "env_state" else by_seed) for k, v in fields.items()
        }
        return tree.replace(**placed)
    return jax.device_put(tree, by_seed)


class JitCache:
    """``jax.jit`` of each named entry point, built on first use and kept."""

    def __init__(self) -> None:
        self._fns: dict[str, Callable] = {}

    def get(self, name: str, fn: Callable, **jit_kw: Any) -> Callable:
        """The compiled ``fn`` under ``name`` (``fn`` is jitted only the first time)."""
        if name not in self._fns:
            self._fns[name] = jax.jit(fn, **jit_kw)
        return self._fns[name]
