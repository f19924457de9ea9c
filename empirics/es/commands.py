"""The ES side of ``ratebound train``: ``--learner es`` and its hyperparameter flags.

``ratebound train --learner es --arena A --condition C --seeds N --steps S`` trains the
condition with OpenAI-ES (:mod:`empirics.es.train`) instead of PPO, through the same command:
the same spec folding (a paper spec's arena and channel overrides apply), seed selection,
checkpoint-and-resume, ``--max-wall-s`` pause and ledger. Its records are filed under the spec
``es_<spec>`` (:func:`empirics.es.config.es_spec`), so they never share a ledger key with the
PPO records of the same run, and carry ``learner: "es"``. PPO-only settings that would change
what is trained are refused: a warm start, a centralised critic, a program layout.
"""

from __future__ import annotations

import argparse

from empirics.es.config import ESConfig, es_spec, ppo_only

LEARNERS: tuple[str, ...] = ("ppo", "es")


def add_es_flags(parser: argparse.ArgumentParser) -> None:
    """``--learner`` and the ES hyperparameters (defaults: :class:`ESConfig`'s)."""
    d = ESConfig.__dataclass_fields__
    p = parser
    p.add_argument(
        "--learner",
        choices=LEARNERS,
        default="ppo",
        help="ppo (default) or es: OpenAI-ES on the same networks, records under spec es_<spec>",
    )
    p.add_argument(
        "--population",
        type=int,
        default=d["population"].default,
        help="ES: perturbations per generation (even)",
    )
    p.add_argument(
        "--es-episodes",
        type=int,
        default=d["episodes"].default,
        help="ES: training episodes per perturbation",
    )
    p.add_argument("--sigma", type=float, default=d["sigma"].default, help="ES: perturbation std")
    p.add_argument(
        "--es-lr", type=float, default=d["lr"].default, help="ES: Adam learning rate of the mean"
    )
    p.add_argument(
        "--weight-decay",
        type=float,
        default=d["weight_decay"].default,
        help="ES: L2 coefficient on the mean",
    )


def es_problem(args: argparse.Namespace) -> str | None:
    """Why ``args`` (after the spec is folded in) cannot be an ES run (:func:`ppo_only`),
    or None."""
    setting = ppo_only(
        warm_start=bool(args.warm_start),
        warm_fresh=bool(args.warm_fresh),
        critic=args.critic,
        layout=args.layout,
    )
    if setting is None:
        return None
    what, flag = setting
    return f"--learner es cannot take {what} (set by {flag} or its spec); drop it"


def es_config_from_args(args: argparse.Namespace) -> ESConfig:
    """The :class:`ESConfig` of the command line; ValueError names a bad setting."""
    config = ESConfig(
        arena=args.arena,
        condition=args.condition,
        arena_overrides=tuple(sorted(args.arena_set)),
        channel_overrides=tuple(sorted(args.channel_set)),
        total_steps=args.steps,
        population=args.population,
        episodes=args.es_episodes,
        sigma=args.sigma,
        lr=args.es_lr,
        weight_decay=args.weight_decay,
        hidden=tuple(int(w) for w in args.hidden.split(",") if w),
        eval_episodes=args.eval_episodes,
    )
    config.check_budget()
    return config


def prepare(args: argparse.Namespace) -> tuple[str | None, ESConfig | None]:
    """``(problem, None)`` or ``(None, config)``; files the run under ``es_<spec>``."""
    problem = es_problem(args)
    if problem is not None:
        return problem, None
    try:
        config = es_config_from_args(args)
    except ValueError as err:
        return str(err), None
    args.spec = es_spec(args.spec)
    return None, config
