"""IPPO (and MAPPO, with a centralised critic) for a sender/receiver arena and one channel.

Follows PureJaxRL's ``make_train(config) -> train(key)``: everything -- rollouts, GAE, the
PPO epochs, evaluation -- is a pure function of a PRNG key, fully ``lax.scan``-ned, so
``jax.jit(jax.vmap(train))(keys)`` trains many seeds as one program. ``Trainer`` exposes the
same computation in pieces (``init``, ``run(state, n_updates)``, ``evaluate``) so a long
run can be checkpointed between device commands and resumed with exactly the result an
uninterrupted run gives; ``make_train`` is built from the same pieces.

One update: ``rollout_len`` control steps of ``num_envs`` environments per seed (channel in
training mode), GAE per agent, then ``update_epochs`` passes of ``num_minibatches`` clipped
PPO steps on all parameters jointly (both agents, both critics, the channel's own
parameters). An *environment step* is one control step of one environment; the budget
``total_steps`` counts them per seed.

Seeds are sharded across all local devices (``Mesh`` + ``NamedSharding``) when there are
several; with one device nothing changes. See :mod:`empirics.ppo.layout`.

Every seed may carry *arena parameters* (``RunnerState.arena_params``): values of packable
arena configuration fields that the program reads as data, so seeds of several jobs that
differ only in those fields train in one program (:mod:`empirics.ppo.packing`). An unpacked
run carries none (``{}``), and its program is the one without packing.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import optax
from flax import struct

from empirics.arenas.base import MESSAGE_SLOTS, MultiAgentArena
from empirics.arenas.bench import physics_steps_per_second
from empirics.channels import load as load_channel
from empirics.channels.base import Channel, ChannelContext, perplexity
from empirics.ppo import liveness, losses, packing
from empirics.ppo.layout import JitCache, ProgramLayout, seed_mesh, shard
from empirics.ppo.networks import Actor, Critic, gaussian_logp


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """Every setting of a training run (hashed into the ledger's ``config_hash``).

    Attributes
    ----------
    arena, condition : registry names (``"toy"``: ``empirics.arenas.toy``).
    arena_overrides, channel_overrides : ``((field, value), ...)`` replacing defaults.
    critic : ``"ippo"`` (own-observation critics) or ``"mappo"`` (centralised critics).
    total_steps : environment steps per seed.
    num_envs : environments per seed.
    rollout_len : control steps per environment per update.
    update_epochs, num_minibatches : PPO epochs over each rollout and minibatches per epoch.
    gamma, gae_lambda, clip_eps, vf_coef, ent_coef : the usual PPO coefficients.
    msg_ent_coef : entropy bonus of a RIAL-style message policy.
    lr, anneal_lr, max_grad_norm : Adam learning rate, linear decay to 0, gradient clip.
    hidden : widths of every actor and critic trunk (identical across conditions).
    eval_episodes : held-out greedy evaluation episodes per seed.
    """

    arena: str = "uav_ugv"
    condition: str = "vq_k4"
    arena_overrides: tuple[tuple[str, Any], ...] = ()
    channel_overrides: tuple[tuple[str, Any], ...] = ()
    critic: str = "ippo"
    total_steps: int = 15_000_000
    num_envs: int = 512
    rollout_len: int = 32
    update_epochs: int = 4
    num_minibatches: int = 4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_eps: float = 0.2
    vf_coef: float = 0.5
    ent_coef: float = 0.0
    msg_ent_coef: float = 0.01
    lr: float = 3e-4
    anneal_lr: bool = True
    max_grad_norm: float = 0.5
    hidden: tuple[int, ...] = (128, 128)
    eval_episodes: int = 128

    def __post_init__(self):
        if self.critic not in ("ippo", "mappo"):
            raise ValueError(f"critic must be 'ippo' or 'mappo', got {self.critic!r}")
        for name in ("total_steps", "num_envs", "rollout_len", "update_epochs"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        if (self.num_envs * self.rollout_len) % self.num_minibatches:
            raise ValueError(
                f"num_envs * rollout_len = {self.num_envs * self.rollout_len} is not divisible "
                f"by num_minibatches = {self.num_minibatches}"
            )
        if self.num_updates < 1:
            raise ValueError(
                f"total_steps = {self.total_steps} is less than one update "
                f"(num_envs * rollout_len = {self.steps_per_update})"
            )

    @property
    def steps_per_update(self) -> int:
        return self.num_envs * self.rollout_len

    @property
    def num_updates(self) -> int:
        """Updates run: ``total_steps // (num_envs * rollout_len)``."""
        return self.total_steps // self.steps_per_update

    @property
    def steps_trained(self) -> int:
        """Environment steps actually taken per seed (the budget rounded down to updates)."""
        return self.num_updates * self.steps_per_update

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["arena_overrides"] = [list(p) for p in self.arena_overrides]
        d["channel_overrides"] = [list(p) for p in self.channel_overrides]
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainConfig:
        d = dict(d)
        d["arena_overrides"] = tuple(tuple(p) for p in d.get("arena_overrides", ()))
        d["channel_overrides"] = tuple(tuple(p) for p in d.get("channel_overrides", ()))
        d["hidden"] = tuple(d.get("hidden", (128, 128)))
        return cls(**d)


def load_arena(name: str, **overrides: Any) -> MultiAgentArena:
    """The arena ``name`` from the registry (``empirics.arenas.load``; ``"toy"`` included)."""
    import empirics.arenas as arenas

    return arenas.load(name, **overrides)


@dataclasses.dataclass(frozen=True)
class Networks:
    """The four flax modules of a run (static, hashable)."""

    actor_s: Actor
    actor_r: Actor
    critic_s: Critic
    critic_r: Critic
    centralised: bool


@struct.dataclass
class RunnerState:
    """The full training state of one seed (vmapped: a leading seed axis on every leaf).

    ``update`` counts the updates done; ``key`` drives all remaining randomness;
    ``eval_key`` is reserved for held-out evaluation and never used in training;
    ``arena_params`` the seed's packed arena parameters (``{}``: none, no leaves).
    """

    params: Any
    opt_state: Any
    env_state: Any
    key: jax.Array
    eval_key: jax.Array
    update: jax.Array
    arena_params: Any = struct.field(default_factory=dict)


@struct.dataclass
class Act:
    """What both agents do in every environment of one seed at one control step (``[B]``).

    ``pi_s`` and ``pi_r`` are the policies' ``(mean, log_std)``; ``out`` is the channel's
    output and ``ctx`` what the channel saw; ``chan_keys`` its per-environment keys; ``v_s``
    and ``v_r`` the critics' values.
    """

    act_s: jax.Array
    act_r: jax.Array
    pi_s: tuple[jax.Array, jax.Array]
    pi_r: tuple[jax.Array, jax.Array]
    out: Any
    ctx: ChannelContext
    chan_keys: jax.Array
    v_s: jax.Array
    v_r: jax.Array


@struct.dataclass
class Transition:
    """One control step of every environment (``[B]`` leading; ``[T, B]`` after the scan)."""

    obs_s: jax.Array
    obs_r: jax.Array
    scripted: jax.Array
    oracle: jax.Array
    chan_key: jax.Array
    symbol: jax.Array
    act_s: jax.Array
    act_r: jax.Array
    logp_s: jax.Array
    logp_r: jax.Array
    v_s: jax.Array
    v_r: jax.Array
    reward_s: jax.Array
    reward_r: jax.Array
    done: jax.Array
    valid: jax.Array
    success: jax.Array


#: the loss batch's fields that GAE computes rather than the rollout records
_FROM_GAE = ("adv_s", "adv_r", "ret_s", "ret_r")


def loss_batch(
    traj: Transition, adv_s: jax.Array, adv_r: jax.Array, ret_s: jax.Array, ret_r: jax.Array
) -> losses.Batch:
    """The PPO loss's batch (``[T, B]``): every field the rollout recorded under the batch's
    field name, the advantages and returns of GAE, and ``valid`` as a float mask."""
    recorded = {
        f.name: getattr(traj, f.name)
        for f in dataclasses.fields(losses.Batch)
        if f.name not in _FROM_GAE
    }
    recorded["valid"] = traj.valid.astype(jnp.float32)
    return losses.Batch(**recorded, adv_s=adv_s, adv_r=adv_r, ret_s=ret_s, ret_r=ret_r)


class Trainer:
    """The training program of one configuration, in jittable, vmappable pieces.

    Per-seed functions (``init_one``, ``update_one``, ``evaluate_one``) are pure; the
    batched entry points (``init``, ``run``, ``evaluate``) vmap them over seeds, jit them
    and shard the seed axis over the local devices.
    """

    def __init__(
        self,
        config: TrainConfig,
        devices: list | None = None,
        layout: ProgramLayout | None = None,
    ):
        self.config = config
        self.layout = layout if layout is not None else ProgramLayout.default_for(config.arena)
        self.arena = load_arena(config.arena, **dict(config.arena_overrides))
        self.channel: Channel = load_channel(config.condition, **dict(config.channel_overrides))
        a = self.arena
        s, r = a.sender, a.receiver
        self.obs_size_s = a.observation_size[s]
        self.obs_size_r = a.observation_size[r]
        hidden = tuple(config.hidden)
        self.nets = Networks(
            actor_s=Actor(a.action_size[s], hidden, message_head=True),
            actor_r=Actor(a.action_size[r], hidden, message_head=False),
            critic_s=Critic(hidden),
            critic_r=Critic(hidden),
            centralised=config.critic == "mappo",
        )
        if config.anneal_lr:
            total = config.num_updates * config.update_epochs * config.num_minibatches
            lr: Any = optax.linear_schedule(config.lr, 0.0, total)
        else:
            lr = config.lr
        optimizer = optax.chain(
            optax.clip_by_global_norm(config.max_grad_norm), optax.adam(lr, eps=1e-5)
        )
        self.optimizer = optax.flatten(optimizer) if self.layout.flat_optimizer else optimizer
        self.devices = list(devices) if devices is not None else jax.local_devices()
        self._jit = JitCache()
        self._resume_leaves: dict[Any, tuple[bool, ...]] = {}

    @classmethod
    def for_config(cls, config: TrainConfig, layout: ProgramLayout | None = None) -> Trainer:
        """A shared trainer per configuration and layout (each program compiles once)."""
        layout = layout if layout is not None else ProgramLayout.default_for(config.arena)
        try:
            hash(config)
        except TypeError:
            return cls(config, layout=layout)
        return _cached_trainer(config, layout)

    # --------------------------------------------------------------------------- per seed
    def init_params(self, key: jax.Array) -> dict[str, Any]:
        """Fresh parameters of both agents and of the channel for one seed."""
        k_as, k_ar, k_cs, k_cr, k_ch = jax.random.split(key, 5)
        obs_s = jnp.zeros(self.obs_size_s)
        obs_r = jnp.zeros(self.obs_size_r)
        critic_in_s = (
            jnp.zeros(self.obs_size_s + self.obs_size_r) if self.nets.centralised else obs_s
        )
        critic_in_r = (
            jnp.zeros(self.obs_size_s + self.obs_size_r) if self.nets.centralised else obs_r
        )
        return {
            "sender": {
                "actor": self.nets.actor_s.init(k_as, obs_s),
                "critic": self.nets.critic_s.init(k_cs, critic_in_s),
            },
            "receiver": {
                "actor": self.nets.actor_r.init(k_ar, obs_r),
                "critic": self.nets.critic_r.init(k_cr, critic_in_r),
            },
            "channel": self.channel.init(k_ch, self.obs_size_s),
        }

    def seed_params(self, key: jax.Array) -> dict[str, Any]:
        """The parameters a cold start of the seed with root ``key`` begins from."""
        return self.init_params(split_seed_key(key)[0])

    def arena_for(self, arena_params: Any) -> MultiAgentArena:
        """The arena one seed steps: this configuration's, with the seed's packed arena
        parameters bound (:func:`empirics.ppo.packing.bind`; none: the arena itself)."""
        return packing.bind(self.arena, arena_params)

    def init_one(
        self, key: jax.Array, warm_agents: Any = None, arena_params: Any = None
    ) -> RunnerState:
        """The initial state of one seed; ``warm_agents`` replaces the agents' parameters,
        ``arena_params`` are the seed's packed arena parameters (None: none).

        A warm start keeps every agent parameter of the source run (both actors, message
        head included, and both critics) and takes the channel's parameters fresh from this
        run's key (the codebook is re-initialised); the optimiser state starts fresh.
        """
        arena_params = {} if arena_params is None else arena_params
        _, k_env, k_run, k_eval = split_seed_key(key)
        params = self.seed_params(key)
        if warm_agents is not None:
            params = {
                "sender": warm_agents["sender"],
                "receiver": warm_agents["receiver"],
                "channel": params["channel"],
            }
        env_keys = jax.random.split(k_env, self.config.num_envs)
        env_state = jax.vmap(self.arena_for(arena_params).reset)(env_keys)
        return RunnerState(
            params=params,
            opt_state=self.optimizer.init(params),
            env_state=env_state,
            key=k_run,
            eval_key=k_eval,
            update=jnp.zeros((), jnp.int32),
            arena_params=arena_params,
        )

    def _context(self, env_state: Any, arena: MultiAgentArena | None = None) -> ChannelContext:
        a = self.arena if arena is None else arena
        return ChannelContext(
            scripted_symbol=jax.vmap(a.scripted_symbol)(env_state).astype(jnp.int32),
            oracle=jax.vmap(a.oracle_features)(env_state).astype(jnp.float32),
            sender_obs=env_state.obs[a.sender],
        )

    def _act(self, params, env_state, key, training: bool, arena=None) -> Act:
        """Actions, channel output and values for every environment of one seed."""
        a = self.arena if arena is None else arena
        n = self.config.num_envs if training else self.config.eval_episodes
        k_s, k_r, k_ch = jax.random.split(key, 3)
        chan_keys = jax.random.split(k_ch, n)
        obs_s = env_state.obs[a.sender]
        obs_r_raw = env_state.obs[a.receiver]
        ctx = self._context(env_state, a)
        pi_s, pi_r, out, _, v_s, v_r = losses.forward(
            self.nets, self.channel, params, obs_s, obs_r_raw, ctx, chan_keys, training
        )
        if training:
            act_s = pi_s[0] + jnp.exp(pi_s[1]) * jax.random.normal(k_s, pi_s[0].shape)
            act_r = pi_r[0] + jnp.exp(pi_r[1]) * jax.random.normal(k_r, pi_r[0].shape)
        else:
            act_s, act_r = pi_s[0], pi_r[0]
        return Act(act_s, act_r, pi_s, pi_r, out, ctx, chan_keys, v_s, v_r)

    def _rollout(self, params, env_state, key, arena=None):
        a = self.arena if arena is None else arena
        cfg = self.config

        def step(carry, _):
            env_state, key = carry
            key, k_act = jax.random.split(key)
            act = self._act(params, env_state, k_act, True, a)
            nxt = jax.vmap(a.step)(env_state, {a.sender: act.act_s, a.receiver: act.act_r})
            tr = Transition(
                obs_s=env_state.obs[a.sender],
                obs_r=env_state.obs[a.receiver],
                scripted=act.ctx.scripted_symbol,
                oracle=act.ctx.oracle,
                chan_key=act.chan_keys,
                symbol=act.out.symbol,
                act_s=act.act_s,
                act_r=act.act_r,
                logp_s=gaussian_logp(act.act_s, *act.pi_s) + act.out.logp,
                logp_r=gaussian_logp(act.act_r, *act.pi_r),
                v_s=act.v_s,
                v_r=act.v_r,
                reward_s=nxt.reward[a.sender].astype(jnp.float32),
                reward_r=nxt.reward[a.receiver].astype(jnp.float32),
                done=nxt.done,
                valid=~env_state.done,
                success=nxt.metrics["success"].astype(jnp.float32),
            )
            return (nxt, key), tr

        (env_state, key), traj = jax.lax.scan(
            step, (env_state, key), None, cfg.rollout_len, unroll=self.layout.rollout_unroll
        )
        return env_state, key, traj

    def update_one(self, state: RunnerState) -> tuple[RunnerState, dict[str, jax.Array]]:
        """One PPO update of one seed: rollout, GAE, epochs of minibatch steps."""
        cfg = self.config
        arena = self.arena_for(state.arena_params)
        key, k_last, k_perm = jax.random.split(state.key, 3)
        env_state, key, traj = self._rollout(state.params, state.env_state, key, arena)
        last = self._act(state.params, env_state, k_last, True, arena)
        adv_s, ret_s = losses.gae(
            traj.reward_s, traj.v_s, traj.done, last.v_s, cfg.gamma, cfg.gae_lambda
        )
        adv_r, ret_r = losses.gae(
            traj.reward_r, traj.v_r, traj.done, last.v_r, cfg.gamma, cfg.gae_lambda
        )
        batch = loss_batch(traj, adv_s, adv_r, ret_s, ret_r)
        n = cfg.steps_per_update
        flat = jax.tree.map(lambda x: x.reshape((n,) + x.shape[2:]), batch)
        grad_fn = jax.value_and_grad(losses.ppo_loss, has_aux=True)

        def minibatch_step(carry, mb):
            params, opt_state = carry
            (loss, parts), grads = grad_fn(params, mb, self.nets, self.channel, cfg)
            updates, opt_state = self.optimizer.update(grads, opt_state, params)
            params = optax.apply_updates(params, updates)
            return (params, opt_state), {"loss/total": loss, **parts}

        def epoch(carry, k):
            perm = jax.random.permutation(k, n)
            shuffled = jax.tree.map(lambda x: x[perm], flat)
            mbs = jax.tree.map(
                lambda x: x.reshape((cfg.num_minibatches, -1) + x.shape[1:]), shuffled
            )
            return jax.lax.scan(minibatch_step, carry, mbs, unroll=self.layout.minibatch_unroll)

        perm_keys = jax.random.split(k_perm, cfg.update_epochs)
        (params, opt_state), parts = jax.lax.scan(epoch, (state.params, state.opt_state), perm_keys)
        params = self._refresh_channel(state.params, params, traj, k_perm)
        metrics = {k: v.mean() for k, v in parts.items()}
        ended = traj.done.astype(jnp.float32)
        metrics["train/episodes"] = ended.sum()
        metrics["train/success"] = (ended * traj.success).sum() / jnp.maximum(ended.sum(), 1.0)
        metrics["train/reward"] = traj.reward_r.mean()
        if self.channel.alphabet is not None:
            metrics["channel/perplexity"] = perplexity(
                traj.symbol, self.channel.alphabet, traj.valid
            )
        new_state = RunnerState(
            params=params,
            opt_state=opt_state,
            env_state=env_state,
            key=key,
            eval_key=state.eval_key,
            update=state.update + 1,
            arena_params=state.arena_params,
        )
        return new_state, metrics

    def _refresh_channel(self, rollout_params, params, traj: Transition, key):
        """``params`` with the channel's post-rollout refresh applied (codeword restarts).

        Heads are recomputed under the parameters that produced the rollout, so they are
        the heads its symbols were quantised from. The key is folded off ``key`` rather than
        split from the run's stream, so channels without a refresh draw the same numbers
        as before.
        """
        if type(self.channel).refresh is Channel.refresh:
            return params
        obs = traj.obs_s.reshape((-1,) + traj.obs_s.shape[2:])
        _, _, heads = self.nets.actor_s.apply(rollout_params["sender"]["actor"], obs)
        chan = self.channel.refresh(
            params["channel"],
            heads,
            traj.symbol.reshape(-1),
            traj.valid.reshape(-1),
            jax.random.fold_in(key, 0x5EED),
        )
        return {**params, "channel": chan}

    def resume_leaves(self, state: RunnerState) -> tuple[bool, ...]:
        """Per leaf of ``state`` (several seeds: a leading seed axis on every leaf;
        ``jax.tree_util`` order), whether resuming from it needs the leaf's value.

        Every leaf is needed but those of ``env_state`` that :meth:`update_one` never reads:
        the physics state that the next control step recomputes before anything reads it
        (``mjx.step`` runs ``forward`` first: kinematics, inertia, contacts, constraints,
        actuation) and the last step's reward and metrics. Since the state is the update's
        only input, an update from ``state`` with those leaves replaced by anything is the
        update from ``state``, bit for bit. Which leaves those are is read off the update's
        jaxpr (:func:`empirics.ppo.liveness.read_leaves`), so it follows the arena, its
        configuration and MJX; fields that ``step`` passes through unwritten (applied forces,
        mocap bodies, ...) are read and kept. Cached per state structure.
        """
        one = jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape[1:], x.dtype), state)
        leaves, treedef = jax.tree_util.tree_flatten(one)
        key = (treedef, tuple((x.shape, x.dtype) for x in leaves))
        if key not in self._resume_leaves:
            (read,) = liveness.read_leaves(self.update_one, one)
            needed = jax.tree.map(lambda _: True, one).replace(env_state=read.env_state)
            self._resume_leaves[key] = tuple(jax.tree_util.tree_leaves(needed))
        return self._resume_leaves[key]

    def run_one(self, state: RunnerState, n_updates: int):
        """``n_updates`` updates of one seed as a ``lax.scan``; metrics stacked ``[n]``."""
        return jax.lax.scan(lambda s, _: self.update_one(s), state, None, n_updates)

    def held_out_start(
        self, eval_key: jax.Array, arena_params: Any = None
    ) -> tuple[Any, jax.Array]:
        """The first states of the ``eval_episodes`` held-out episodes of one seed, and the
        key of the evaluation loop; ``eval_key`` is the seed's ``split_seed_key(key)[3]``."""
        k_reset, k_loop = jax.random.split(eval_key)
        keys = jax.random.split(k_reset, self.config.eval_episodes)
        return jax.vmap(self.arena_for(arena_params).reset)(keys), k_loop

    def evaluate_one(
        self, params: Any, eval_key: jax.Array, arena_params: Any = None
    ) -> dict[str, jax.Array]:
        """Greedy held-out evaluation of one seed: one episode in each of ``eval_episodes``.

        Actions are the policy means and the channel runs in evaluation mode (hard
        messages); an episode's success is its latched success flag when it ends.
        """
        a = self.arena_for(arena_params)
        n = self.config.eval_episodes
        env_state, k_loop = self.held_out_start(eval_key, arena_params)
        zeros = jnp.zeros(n, jnp.bool_)

        def step(carry, k):
            env_state, finished, success, ret = carry
            act = self._act(params, env_state, k, False, a)
            nxt = jax.vmap(a.step)(env_state, {a.sender: act.act_s, a.receiver: act.act_r})
            live = ~finished
            ret = ret + jnp.where(live, nxt.reward[a.receiver], 0.0)
            ends = live & nxt.done
            success = success | (ends & (nxt.metrics["success"] > 0.5))
            return (nxt, finished | nxt.done, success, ret), (act.out.symbol, live)

        keys = jax.random.split(k_loop, a.horizon + 1)
        init = (env_state, zeros, zeros, jnp.zeros(n, jnp.float32))
        (_, finished, success, ret), (symbols, live) = jax.lax.scan(step, init, keys)
        result = {
            "success": success.astype(jnp.float32).mean(),
            "return": ret.mean(),
            "finished": finished.astype(jnp.float32).mean(),
        }
        if self.channel.alphabet is not None:
            result["perplexity"] = perplexity(symbols, self.channel.alphabet, live)
        return result

    # --------------------------------------------------------------------------- batched
    def mesh(self, n_seeds: int) -> jax.sharding.Mesh | None:
        """The device mesh of ``n_seeds`` seeds of this configuration (:func:`seed_mesh`)."""
        return seed_mesh(self.devices, n_seeds, self.config.num_envs, self.config.eval_episodes)

    def shard_state(self, tree: Any, n_seeds: int) -> Any:
        """``tree`` placed on :meth:`mesh` (:func:`shard`; one device: unchanged)."""
        return shard(tree, self.mesh(n_seeds))

    def init(
        self, keys: jax.Array, warm_agents: Any = None, arena_params: Any = None
    ) -> RunnerState:
        """Initial states of ``len(keys)`` seeds (``warm_agents``: per-seed agent params;
        ``arena_params``: per-seed packed arena parameters, :func:`packing.stack_params`)."""
        n = keys.shape[0]
        keys = self.shard_state(keys, n)
        arena_params = self.shard_state({} if arena_params is None else arena_params, n)
        if warm_agents is None:
            fn = self._jit.get("init", jax.vmap(lambda k, p: self.init_one(k, None, p)))
            state = fn(keys, arena_params)
        else:
            warm_agents = self.shard_state(warm_agents, n)
            state = self._jit.get("init_warm", jax.vmap(self.init_one))(
                keys, warm_agents, arena_params
            )
        return self.shard_state(state, n)

    def run(self, state: RunnerState, n_updates: int):
        """``n_updates`` updates of every seed in one program; returns ``(state, metrics)``."""
        name = f"run{n_updates}"
        fn = self._jit.get(name, jax.vmap(lambda s: self.run_one(s, n_updates)))
        state, metrics = fn(state)
        return self.shard_state(state, state.key.shape[0]), metrics

    def eval_program(self) -> Callable:
        """The jitted held-out evaluation of every seed, called on :meth:`eval_args`; a
        session may compile it ahead, while the last chunks train."""
        return self._jit.get("eval", jax.vmap(self.evaluate_one))

    def eval_args(self, state: RunnerState) -> tuple[Any, ...]:
        """What :meth:`eval_program` reads of ``state``."""
        return (state.params, state.eval_key, state.arena_params)

    def evaluate(self, state: RunnerState) -> dict[str, jax.Array]:
        """Per-seed greedy evaluation results, each ``[n_seeds]``."""
        return self.eval_program()(*self.eval_args(state))


@functools.lru_cache(maxsize=8)
def _cached_trainer(config: TrainConfig, layout: ProgramLayout) -> Trainer:
    return Trainer(config, layout=layout)


def split_seed_key(key: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """A seed's root key split into the keys of its parameters, training environments,
    training loop and held-out evaluation, in that order."""
    k_params, k_env, k_run, k_eval = jax.random.split(key, 4)
    return k_params, k_env, k_run, k_eval


def seed_keys(seeds: Any) -> jax.Array:
    """The root PRNG key of each seed: ``PRNGKey(seed)`` stacked ``[n, 2]``."""
    return jnp.stack([jax.random.PRNGKey(int(s)) for s in seeds])


def make_train(config: TrainConfig) -> Callable[[jax.Array], dict[str, Any]]:
    """PureJaxRL-style ``train(key)`` for one seed: init, every update, evaluation.

    ``jax.jit(jax.vmap(make_train(cfg)))(keys)`` trains ``len(keys)`` seeds as one program.
    Returns ``{"state": RunnerState, "metrics": {name: [num_updates]}, "eval": {...}}``.
    """
    trainer = Trainer(config)

    def train(key: jax.Array) -> dict[str, Any]:
        state = trainer.init_one(key)
        state, metrics = trainer.run_one(state, config.num_updates)
        return {
            "state": state,
            "metrics": metrics,
            "eval": trainer.evaluate_one(state.params, state.eval_key),
        }

    return train


__all__ = [
    "MESSAGE_SLOTS",
    "Act",
    "Networks",
    "ProgramLayout",
    "RunnerState",
    "TrainConfig",
    "Trainer",
    "Transition",
    "load_arena",
    "loss_batch",
    "make_train",
    "physics_steps_per_second",
    "seed_keys",
    "split_seed_key",
]
