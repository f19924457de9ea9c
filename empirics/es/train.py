"""OpenAI-ES (evosax) for a sender/receiver arena and one channel, beside the PPO trainer.

The learner searches the parameters of the joint policy -- the sender's actor (message head
included), the receiver's actor and the channel's own parameters (a ``vq_*`` codebook) -- with
the same networks, arena, channel and rate accounting as :mod:`empirics.ppo.train`. Actions
are the policy means and the channel runs in evaluation mode, so every message is a hard
symbol and nothing is differentiated: the search needs no gradient estimator through the
channel. The actors' log standard deviations do not act on a greedy policy and are not
searched; the critics are kept at their initial values (ES trains none) so a final parameter
file has the PPO trainer's structure and loads wherever a PPO one does.

One generation of one seed (``generation_one``):

1. evosax's ``Open_ES.ask`` draws ``population / 2`` antithetic pairs
   ``theta +- sigma eps_i``, ``eps_i ~ N(0, I)``;
2. member ``i`` is scored on ``episodes`` fresh training episodes of its own key
   (:func:`member_keys`), by the PPO trainer's greedy episode loop (``Trainer.evaluate_one``):
   its fitness is the mean team return of those episodes;
3. ``Open_ES.tell`` replaces the fitnesses by centred ranks and moves ``theta`` by Adam with
   an L2 pull (:class:`empirics.es.config.ESConfig`).

Every key is a pure function of the seed's root key (``split_seed_key``): the parameters start
from the PPO trainer's cold start of the same seed, generations draw from its training key,
and the held-out evaluation uses its evaluation key, so an ES seed and a PPO seed of the same
number start from the same parameters and are evaluated on the same held-out episodes.
Seeds, and within a seed the population, are ``vmap``-ped; generations are a ``lax.scan``.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import optax
from evosax.algorithms import Open_ES
from evosax.core.fitness_shaping import centered_rank_fitness_shaping_fn
from flax import struct

from empirics.channels.base import ChannelContext, perplexity
from empirics.es.config import ESConfig
from empirics.ppo import losses
from empirics.ppo.train import TrainConfig, Trainer, split_seed_key

#: the actor leaf that a greedy policy never reads, left out of the search
UNSEARCHED_ACTOR_LEAF = "log_std"


@dataclasses.dataclass(frozen=True)
class ESLayout:
    """The ES program has one layout; its label is what a checkpoint and a record carry."""

    label: str = "es"


@struct.dataclass
class ESState:
    """The full state of one seed (vmapped: a leading seed axis on every leaf).

    ``params`` is the complete parameter tree (both agents' actors and critics, the channel)
    with the search mean written in; ``strategy`` is evosax's state (mean, Adam state);
    ``update`` counts generations; ``eval_key`` is reserved for the held-out evaluation.
    """

    params: Any
    strategy: Any
    key: jax.Array
    eval_key: jax.Array
    update: jax.Array


def _actor_searched(actor: dict) -> dict:
    return {"params": {k: v for k, v in actor["params"].items() if k != UNSEARCHED_ACTOR_LEAF}}


def searched(params: dict) -> dict:
    """The searched part of a parameter tree: both actors without ``log_std``, the channel."""
    return {
        "sender": _actor_searched(params["sender"]["actor"]),
        "receiver": _actor_searched(params["receiver"]["actor"]),
        "channel": params["channel"],
    }


def merged(params: dict, theta: dict) -> dict:
    """``params`` with the searched part replaced by ``theta`` (inverse of :func:`searched`)."""

    def agent(name: str) -> dict:
        actor = params[name]["actor"]
        inner = {**actor["params"], **theta[name]["params"]}
        return {**params[name], "actor": {**actor, "params": inner}}

    return {"sender": agent("sender"), "receiver": agent("receiver"), "channel": theta["channel"]}


def strongly_typed(tree: Any) -> Any:
    """``tree`` with every weakly typed leaf (a Python scalar evosax stores, such as its
    generation counter) made a strongly typed array of its dtype, so that a state is of one
    type before and after a generation and a compiled program is reused, not traced again."""
    return jax.tree.map(lambda x: jnp.asarray(x, dtype=jnp.result_type(x)), tree)


def member_keys(key: jax.Array, population: int) -> jax.Array:
    """The episode key of each member of one generation: ``split(key, population)``."""
    return jax.random.split(key, population)


def ppo_view(config: ESConfig, episodes: int) -> TrainConfig:
    """The PPO configuration whose greedy episode loop scores ``episodes`` episodes on the
    same arena, channel and networks (its training fields are unused)."""
    return TrainConfig(
        arena=config.arena,
        condition=config.condition,
        arena_overrides=tuple(config.arena_overrides),
        channel_overrides=tuple(config.channel_overrides),
        total_steps=1,
        num_envs=1,
        rollout_len=1,
        num_minibatches=1,
        hidden=tuple(config.hidden),
        eval_episodes=episodes,
    )


class ESTrainer:
    """The ES program of one configuration, in jittable, vmappable pieces.

    Per-seed functions (``init_one``, ``generation_one``, ``run_one``) are pure; ``init``,
    ``run`` and ``evaluate`` vmap them over seeds and jit them. The names ``run``,
    ``evaluate``, ``channel``, ``layout`` and the state's ``update``/``params``/``eval_key``
    are those :class:`empirics.ppo.session.TrainSession` reads.
    """

    def __init__(self, config: ESConfig):
        config.check_budget()
        self.config = config
        self.layout = ESLayout()
        self.scorer = Trainer(ppo_view(config, config.episodes))
        self.evaluator = (
            self.scorer
            if config.eval_episodes == config.episodes
            else Trainer(ppo_view(config, config.eval_episodes))
        )
        self.arena = self.scorer.arena
        self.channel = self.scorer.channel
        template = searched(self.scorer.seed_params(jax.random.PRNGKey(0)))
        optimizer = optax.chain(
            optax.add_decayed_weights(config.weight_decay), optax.adam(config.lr)
        )
        self.strategy = Open_ES(
            population_size=config.population,
            solution=template,
            use_antithetic_sampling=True,
            optimizer=optimizer,
            std_schedule=optax.constant_schedule(config.sigma),
            fitness_shaping_fn=centered_rank_fitness_shaping_fn,
        )
        self.es_params = self.strategy.default_params
        self._jit_cache: dict[Any, Callable] = {}

    @classmethod
    def for_config(cls, config: ESConfig) -> ESTrainer:
        """A shared trainer per configuration (each program compiles once)."""
        return _cached_trainer(config)

    @property
    def num_dims(self) -> int:
        """Dimension of the searched parameter vector."""
        return int(self.strategy.num_dims)

    # --------------------------------------------------------------------------- per seed
    def init_one(self, key: jax.Array) -> ESState:
        """The initial state of one seed: the PPO cold start's parameters as the mean."""
        _, k_strategy, k_run, k_eval = split_seed_key(key)
        params = self.scorer.seed_params(key)
        strategy = strongly_typed(self.strategy.init(k_strategy, searched(params), self.es_params))
        return ESState(
            params=params,
            strategy=strategy,
            key=k_run,
            eval_key=k_eval,
            update=jnp.zeros((), jnp.int32),
        )

    def generation_keys(self, key: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
        """A generation's keys from the seed's running key: ``(next, ask, members, tell)``,
        the members' key then split by :func:`member_keys`."""
        k_next, k_ask, k_members, k_tell = jax.random.split(key, 4)
        return k_next, k_ask, k_members, k_tell

    def score(self, params: dict, theta: dict, key: jax.Array) -> dict[str, jax.Array]:
        """One member's greedy training episodes: ``success``, ``return``, ``first_symbol``.

        ``first_symbol`` (``[episodes]``) is the symbol the member's sender sends at the
        first step of each episode, the input of the population's codebook perplexity.
        """
        full = merged(params, theta)
        out = self.scorer.evaluate_one(full, key)
        env_state, _ = self.scorer.held_out_start(key)
        a = self.arena
        ctx = ChannelContext(
            scripted_symbol=jax.vmap(a.scripted_symbol)(env_state).astype(jnp.int32),
            oracle=jax.vmap(a.oracle_features)(env_state).astype(jnp.float32),
            sender_obs=env_state.obs[a.sender],
        )
        chan_keys = jax.random.split(jax.random.fold_in(key, 1), self.config.episodes)
        _, _, msg, *_ = losses.forward(
            self.scorer.nets,
            self.channel,
            full,
            env_state.obs[a.sender],
            env_state.obs[a.receiver],
            ctx,
            chan_keys,
            False,
        )
        return {"success": out["success"], "return": out["return"], "first_symbol": msg.symbol}

    def generation_one(self, state: ESState) -> tuple[ESState, dict[str, jax.Array]]:
        """One generation of one seed: ask, score every member, tell (rank-shaped)."""
        cfg = self.config
        key, k_ask, k_members, k_tell = self.generation_keys(state.key)
        population, strategy = self.strategy.ask(k_ask, state.strategy, self.es_params)
        keys = member_keys(k_members, cfg.population)
        scores = jax.vmap(self.score, in_axes=(None, 0, 0))(state.params, population, keys)
        # evosax minimises: the fitness it is told is minus the return
        strategy, _ = self.strategy.tell(
            k_tell, population, -scores["return"], strategy, self.es_params
        )
        strategy = strongly_typed(strategy)
        theta = self.strategy.get_mean(strategy)
        metrics = {
            "train/success": scores["success"].mean(),
            "train/reward": scores["return"].mean(),
            "train/return_max": scores["return"].max(),
            "es/mean_norm": jnp.linalg.norm(strategy.mean),
        }
        if self.channel.alphabet is not None:
            metrics["channel/perplexity"] = perplexity(
                scores["first_symbol"], self.channel.alphabet
            )
        new_state = ESState(
            params=merged(state.params, theta),
            strategy=strategy,
            key=key,
            eval_key=state.eval_key,
            update=state.update + 1,
        )
        return new_state, metrics

    def run_one(self, state: ESState, n_generations: int):
        """``n_generations`` generations of one seed as a ``lax.scan``; metrics ``[n]``."""
        return jax.lax.scan(lambda s, _: self.generation_one(s), state, None, n_generations)

    def evaluate_one(self, params: Any, eval_key: jax.Array) -> dict[str, jax.Array]:
        """The PPO trainer's held-out greedy evaluation, unchanged."""
        return self.evaluator.evaluate_one(params, eval_key)

    # --------------------------------------------------------------------------- batched
    def _jitted(self, name: str, fn: Callable) -> Callable:
        if name not in self._jit_cache:
            self._jit_cache[name] = jax.jit(fn)
        return self._jit_cache[name]

    def init(self, keys: jax.Array) -> ESState:
        """Initial states of ``len(keys)`` seeds."""
        return self._jitted("init", jax.vmap(self.init_one))(keys)

    def run(self, state: ESState, n_generations: int):
        """``n_generations`` of every seed in one program; returns ``(state, metrics)``."""
        fn = self._jitted(f"run{n_generations}", jax.vmap(lambda s: self.run_one(s, n_generations)))
        return fn(state)

    def eval_program(self) -> Callable:
        """The jitted held-out evaluation of every seed, called on :meth:`eval_args` (as the
        PPO trainer's)."""
        return self._jitted("eval", jax.vmap(self.evaluate_one))

    def eval_args(self, state: ESState) -> tuple[Any, ...]:
        """What :meth:`eval_program` reads of ``state``."""
        return (state.params, state.eval_key)

    def evaluate(self, state: ESState) -> dict[str, jax.Array]:
        """Per-seed held-out evaluation results, each ``[n_seeds]``."""
        return self.eval_program()(*self.eval_args(state))


@functools.lru_cache(maxsize=8)
def _cached_trainer(config: ESConfig) -> ESTrainer:
    return ESTrainer(config)


def make_train(config: ESConfig) -> Callable[[jax.Array], dict[str, Any]]:
    """PureJaxRL-style ``train(key)`` for one seed: init, every generation, evaluation.

    ``jax.jit(jax.vmap(make_train(cfg)))(keys)`` trains ``len(keys)`` seeds as one program.
    Returns ``{"state": ESState, "metrics": {name: [generations]}, "eval": {...}}``.
    """
    trainer = ESTrainer(config)

    def train(key: jax.Array) -> dict[str, Any]:
        state = trainer.init_one(key)
        state, metrics = trainer.run_one(state, config.generations)
        return {
            "state": state,
            "metrics": metrics,
            "eval": trainer.evaluate_one(state.params, state.eval_key),
        }

    return train


__all__ = [
    "ESLayout",
    "ESState",
    "ESTrainer",
    "make_train",
    "member_keys",
    "merged",
    "ppo_view",
    "searched",
]
