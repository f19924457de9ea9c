"""Several jobs in one program: arena configuration fields that enter the program as data.

A *job* is one training configuration over its seeds, recorded under its own ledger keys and
configuration hash. Jobs that share the arena, the channel, every trainer setting and every
arena configuration field except some *packable* ones compile to the same program once those
fields are data rather than constants, so one jitted, vmapped program can train all their
seeds together: a packed program of jobs ``j = 1..J`` with seeds ``S_j`` is a program of
``sum_j |S_j|`` seeds, seed ``(j, s)`` starting from ``PRNGKey(s)`` (the key it has alone)
and carrying job ``j``'s *arena parameters* (``RunnerState.arena_params``). Since a seed's
computation never mixes with another seed's, each job's records are, to float tolerance,
those of its run alone (``tests/empirics/ppo/test_packing.py`` checks it seed by seed).

The arena side is a declaration and two optional hooks:

* ``config.packable()`` (or a class attribute ``PACKABLE``) names the fields of an arena
  configuration whose values the arena's compiled ``reset``/``step`` may read as data. A field
  is packable when it enters only arithmetic of the traced step, never Python control flow or
  shapes; a field may be packable at some values only (the bimanual ``backdrive`` below 1:
  at 1 the arena runs MuJoCo's unmodified step, another program).
* ``arena.packed_data(field)`` -> the pytree of arrays one job carries for ``field``
  (default ``{"value": float32(config.field)}``), for example batched MJX model fields
  derived from the value when the arena is built.
* ``arena.bind_packed(params)``, called on a copy of the arena whose configuration already
  holds every field's traced ``value``, sets whatever else the arena derives from them.

Only the fields whose values differ between the packed jobs are carried
(:func:`varying_fields`); every other field stays a constant of the program, so a set of jobs
that differ in nothing is the ordinary unpacked program.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp

__all__ = [
    "arena_config",
    "arena_params",
    "bind",
    "init_fields",
    "program_overrides",
    "pack_problem",
    "packable_fields",
    "packed_session",
    "stack_params",
    "varying_fields",
]


def packable_fields(config: Any) -> tuple[str, ...]:
    """The fields of an arena configuration that may vary within one program at its values:
    ``config.packable()`` where the configuration defines it, else its ``PACKABLE``, else ().

    >>> from empirics.arenas.toy import ToyConfig
    >>> "speed" in packable_fields(ToyConfig()), "horizon" in packable_fields(ToyConfig())
    (True, False)
    """
    method = getattr(config, "packable", None)
    if callable(method):
        return tuple(method())
    return tuple(getattr(type(config), "PACKABLE", ()))


def arena_config(name: str, overrides: Sequence[tuple[str, Any]] = ()) -> Any:
    """The configuration the arena ``name`` is built with under ``overrides``, without
    building it (no physics model is loaded); ValueError names an unknown arena or field."""
    from empirics.arenas.base import replace_config

    if name == "toy":
        from empirics.arenas.toy import default_config
    else:
        from empirics.arenas import _module

        default_config = _module(name).default_config
    return replace_config(default_config(), dict(overrides))


def varying_fields(configs: Sequence[Any]) -> tuple[str, ...]:
    """The fields of ``configs`` (arena configurations of one class) whose values are not
    all equal, in declaration order.

    >>> from empirics.arenas.toy import ToyConfig
    >>> varying_fields([ToyConfig(), ToyConfig(speed=0.3, horizon=16.0)])
    ('speed',)
    """
    first = configs[0]
    names = [f.name for f in dataclasses.fields(first)]
    return tuple(n for n in names if any(getattr(c, n) != getattr(first, n) for c in configs))


def pack_problem(configs: Sequence[Any]) -> str | None:
    """Why the training configurations ``configs`` (``TrainConfig``) cannot be trained as one
    program, as a one-line message; None where they can.

    They must agree on every trainer field but ``arena_overrides`` and the channel overrides
    that set only its initial parameters (:func:`program_overrides`), build arena
    configurations of one class, and differ only in fields that every one of them declares
    packable (:func:`packable_fields`). ValueError for an unknown arena or field.
    """
    if len(configs) < 2:
        return None
    first = configs[0]
    for cfg in configs[1:]:
        for f in dataclasses.fields(first):
            if f.name == "channel_overrides" and cfg.condition == first.condition:
                mine, theirs = program_overrides(first), program_overrides(cfg)
                if mine != theirs:
                    return (
                        "jobs packed into one program may differ in the channel only in "
                        f"fields that set its initial parameters ({list(init_fields(first))}); "
                        f"they differ in channel_overrides ({list(mine)} and {list(theirs)})"
                    )
            elif f.name != "arena_overrides" and getattr(cfg, f.name) != getattr(first, f.name):
                return (
                    f"jobs packed into one program must share every training setting but the "
                    f"arena's fields; they differ in {f.name} ({getattr(first, f.name)!r} and "
                    f"{getattr(cfg, f.name)!r})"
                )
    arenas = [arena_config(c.arena, c.arena_overrides) for c in configs]
    varying = varying_fields(arenas)
    for field in varying:
        for a in arenas:
            allowed = packable_fields(a)
            if field not in allowed:
                return (
                    f"jobs packed into one program may differ only in the packable fields of "
                    f"{type(a).__name__} at their values ({list(allowed)} at {field}="
                    f"{getattr(a, field)!r}); they differ in {field}"
                )
    return None


def init_fields(config: Any) -> tuple[str, ...]:
    """The channel fields of the training configuration ``config`` that set only the
    channel's initial parameters (its class's ``INIT_FIELDS``); ValueError for an unknown
    condition.

    >>> from empirics.ppo.train import TrainConfig
    >>> init_fields(TrainConfig(condition="vq_k4")), init_fields(TrainConfig(condition="silence"))
    (('init_codebook', 'init_scale'), ())
    """
    from empirics.channels import load as load_channel

    return tuple(type(load_channel(config.condition)).INIT_FIELDS)


def program_overrides(config: Any) -> tuple[tuple[str, Any], ...]:
    """The channel overrides of ``config`` that enter the compiled program: all but those of
    :func:`init_fields`, which a packed program takes per job at initialisation.

    >>> from empirics.ppo.train import TrainConfig
    >>> over = (("beta", 0.5), ("init_codebook", "letters"))
    >>> program_overrides(TrainConfig(condition="vq_k4", channel_overrides=over))
    (('beta', 0.5),)
    """
    skip = set(init_fields(config))
    return tuple((k, v) for k, v in config.channel_overrides if k not in skip)


def arena_params(arena: Any, fields: Sequence[str]) -> dict[str, Any]:
    """The arena parameters one job carries for the packed ``fields``: per field the arena's
    ``packed_data(field)`` where it defines one, else ``{"value": float32(config.field)}``."""
    hook = getattr(arena, "packed_data", None)
    out = {}
    for field in fields:
        data = hook(field) if hook is not None else None
        if data is None:
            data = {"value": jnp.asarray(getattr(arena.config, field), jnp.float32)}
        out[field] = data
    return out


def bind(arena: Any, params: dict[str, Any]) -> Any:
    """The arena of one seed of a packed program: a copy of ``arena`` whose configuration
    holds each packed field's (traced) ``value``, then ``bind_packed(params)`` where the arena
    defines it. No parameters: ``arena`` itself (the unpacked program, unchanged)."""
    if not params:
        return arena
    cfg = copy.copy(arena.config)
    for field, data in params.items():
        object.__setattr__(cfg, field, data["value"])  # a frozen dataclass, copied
    bound = copy.copy(arena)
    bound.config = cfg
    hook = getattr(bound, "bind_packed", None)
    if hook is not None:
        hook(params)
    return bound


def stack_params(per_job: Sequence[dict[str, Any]], counts: Sequence[int]) -> dict[str, Any]:
    """Per-seed arena parameters of a packed program: job ``j``'s parameters repeated for
    its ``counts[j]`` seeds, jobs in order, stacked on a leading seed axis."""
    if not per_job or not per_job[0]:
        return {}
    rows = [p for p, n in zip(per_job, counts, strict=True) for _ in range(n)]
    return jax.tree.map(lambda *xs: jnp.stack(xs), *rows)


def packed_session(factory: Callable[..., Any], jobs: Sequence[Any], **kwargs: Any) -> Any:
    """The session that trains ``jobs`` in one program, built by ``factory`` (a session
    class such as ``empirics.ppo.session.TrainSession``).

    Each job is a :class:`~empirics.ppo.session.PackedJob` (a configuration, its seeds and the
    spec and label it is recorded under). The first job with seeds is the session's own, every
    later job with seeds joins it through ``pack``; jobs without seeds are left out, and
    ``pack`` is passed only where some job joins, so a class that trains one job alone (a
    stand-in, ``ESSession``) takes a single job. ``kwargs`` are the session's other arguments
    (``checkpoint_dir``, ``chunk``, ``warm_start``, ...). This is the one place where
    ``ratebound train --pack`` and ``ratebound sweep run`` build their sessions, so a packed
    chunk of the sweep is the program ``train --pack`` trains.

    >>> from empirics.ppo.session import PackedJob
    >>> def show(config, seeds, **kw):
    ...     return config, seeds, kw["spec"], [(p.spec, p.seeds) for p in kw.get("pack", ())]
    >>> packed_session(show, [PackedJob("a", (), "sa"), PackedJob("b", (0, 1), "sb"),
    ...                       PackedJob("c", (1,), "sc")])
    ('b', [0, 1], 'sb', [('sc', (1,))])

    Raises
    ------
    ValueError
        No job has seeds.
    """
    todo = [j for j in jobs if j.seeds]
    if not todo:
        raise ValueError("no job of the program has seeds left to train")
    own, rest = todo[0], todo[1:]
    if rest:
        kwargs = {**kwargs, "pack": list(rest)}
    return factory(own.config, list(own.seeds), spec=own.spec, label=own.label, **kwargs)
