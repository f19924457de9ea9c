"""The multi-agent arena API every MJX arena implements.

Arenas are pure functions on frozen dataclasses, in the style of Brax / MuJoCo Playground,
with per-agent data keyed by agent name (JaxMARL):

* ``reset(key) -> State`` and ``step(state, actions) -> State`` are pure and jittable;
  ``actions`` maps agent name to a ``float32[action_size[agent]]`` array, clipped to [-1, 1]
  by the arena.
* Agent ``agents[0]`` is the sender (it sees the hidden variable), ``agents[1]`` the receiver.
  Nothing here assumes only the sender speaks: every agent's observation ends in
  ``MESSAGE_SLOTS`` message-input slots, which the arena leaves at zero and the channel fills
  (``write_message``) with what the *other* agent sent at the same step (A8: delivery within
  the step).
* ``step`` auto-resets: once an episode is ``done`` the next ``step`` starts a fresh episode
  from the key carried in ``state.info["key"]``. Subclasses implement ``_reset`` and
  ``_step`` only; auto-reset lives here, once.
* Reward terms are logged as ``metrics["reward/<term>"]``; ``metrics["success"]`` is the
  latched success flag of the current episode.
"""

from __future__ import annotations

import abc
import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

#: Width of the message input at the end of every agent's observation.
MESSAGE_SLOTS = 8


@struct.dataclass
class State:
    """One arena state.

    Attributes
    ----------
    pipeline_state : the physics state (``mjx.Data``).
    obs : agent name -> ``float32[obs_size]``, message slots zeroed.
    reward : agent name -> scalar team reward of the last step.
    done : scalar bool, the last step ended the episode (success, drop or horizon).
    metrics : name -> scalar; reward terms under ``reward/<term>`` and ``success``.
    info : arena bookkeeping; always holds ``key`` (for auto-reset), ``step`` (control steps
        taken in this episode), ``hidden`` (int32 hidden variable in 0..3) and ``success``.
    """

    pipeline_state: Any
    obs: dict[str, jax.Array]
    reward: dict[str, jax.Array]
    done: jax.Array
    metrics: dict[str, jax.Array]
    info: dict[str, Any]


class MultiAgentArena(abc.ABC):
    """Base class: shared conventions, auto-reset and message-slot handling."""

    #: agent names, sender first
    agents: tuple[str, str]

    def __init__(self, config: Any):
        self.config = config

    # ----------------------------------------------------------------------------- sizes
    @property
    @abc.abstractmethod
    def observation_size(self) -> dict[str, int]:
        """Agent name -> observation width, message slots included."""

    @property
    @abc.abstractmethod
    def action_size(self) -> dict[str, int]:
        """Agent name -> action width."""

    @property
    def horizon(self) -> int:
        return int(self.config.horizon)

    @property
    def sender(self) -> str:
        return self.agents[0]

    @property
    def receiver(self) -> str:
        return self.agents[1]

    # ----------------------------------------------------------------------------- description
    #: indices of the receiver observation zeroed under ``partner_blind`` (None: no mask)
    blind_zeroed: tuple[int, ...] | None = None

    def spec(self) -> dict[str, Any]:
        """The values this arena's code uses, as plain JSON-able data.

        Sizes come from the observation/action properties, everything else from the
        configuration; ``blind_zeroed`` is ``None`` for an arena without a blind mask, else
        ``{"count", "of", "indices", "active"}`` (``of`` = non-message receiver width).
        """
        cfg = self.config
        dt = float(cfg.timestep) * int(cfg.substeps)
        out: dict[str, Any] = {
            "agents": list(self.agents),
            "horizon": self.horizon,
            "obs_sender": self.observation_size[self.sender],
            "obs_receiver": self.observation_size[self.receiver],
            "act_sender": self.action_size[self.sender],
            "act_receiver": self.action_size[self.receiver],
            "message_slots": MESSAGE_SLOTS,
            "blind_zeroed": None,
            "timestep": float(cfg.timestep),
            "substeps": int(cfg.substeps),
            "control_hz": 1.0 / dt,
            "episode_seconds": self.horizon * dt,
            "hidden_values": int(cfg.n_targets),
        }
        if self.blind_zeroed is not None:
            out["blind_zeroed"] = {
                "count": len(self.blind_zeroed),
                "of": self.observation_size[self.receiver] - MESSAGE_SLOTS,
                "indices": list(self.blind_zeroed),
                "active": bool(getattr(cfg, "partner_blind", False)),
            }
        for name in (
            "ring_radius",
            "tolerance",
            "lift",
            "success_reward",
            "progress_reward",
            "lift_reward",
            "step_cost",
            "drop_penalty",
            "goal_jitter",
            "sense_radius",
            "ugv_speed",
            "drop_tilt",
            "uav_visible",
            "preload",
            "settle_steps",
            "backdrive",
        ):
            if hasattr(cfg, name):
                out[name] = getattr(cfg, name)
        if "lift" in out:
            out["lift_above_start"] = bool(getattr(self, "lift_above_start", False))
        return out

    # ----------------------------------------------------------------------------- dynamics
    @abc.abstractmethod
    def _reset(self, key: jax.Array) -> State:
        """A fresh episode. ``info["key"]`` must hold a key not used for anything else."""

    @abc.abstractmethod
    def _step(self, state: State, actions: dict[str, jax.Array]) -> State:
        """One control step of a live episode (no auto-reset)."""

    def reset(self, key: jax.Array) -> State:
        return self._reset(key)

    def step(self, state: State, actions: dict[str, jax.Array]) -> State:
        """One control step; a state that was already ``done`` is replaced by a fresh episode.

        The carried key ``state.info["key"]`` is split once per step: one half seeds the
        (possibly discarded) fresh episode, the other is carried on by the live episode, so no
        key is ever consumed twice (``jax.debug_key_reuse(True)`` holds over reset and step).
        """
        k_reset, k_carry = jax.random.split(state.info["key"])
        fresh = self._reset(k_reset)
        live = self._step(state, actions)
        live = live.replace(info={**live.info, "key": k_carry})
        return jax.tree.map(lambda f, s: _select(state.done, f, s), fresh, live)

    # ----------------------------------------------------------------------------- channel hooks
    @abc.abstractmethod
    def scripted_symbol(self, state: State) -> jax.Array:
        """The engineered sender's 2-bit symbol (int32 in 0..3) naming the hidden variable."""

    @abc.abstractmethod
    def oracle_features(self, state: State) -> jax.Array:
        """The hidden variable unquantized (``float32[MESSAGE_SLOTS]``), for the oracle channel."""

    @staticmethod
    def write_message(obs: jax.Array, message: jax.Array) -> jax.Array:
        """Place ``message`` (``float32[..., MESSAGE_SLOTS]``) into the observation's last slots."""
        return obs.at[..., -MESSAGE_SLOTS:].set(message)


def _select(pred: jax.Array, on_true: jax.Array, on_false: jax.Array) -> jax.Array:
    """``jnp.where`` that also selects typed PRNG keys, through their raw key data.

    A ``where`` over key arrays counts as a use of both keys for ``jax.debug_key_reuse``;
    selecting the raw data and re-wrapping it does not.
    """
    if jnp.issubdtype(on_true.dtype, jax.dtypes.prng_key):
        data = jnp.where(pred, jax.random.key_data(on_true), jax.random.key_data(on_false))
        return jax.random.wrap_key_data(data, impl=jax.random.key_impl(on_true))
    return jnp.where(pred, on_true, on_false)


def replace_config(config: Any, overrides: dict[str, Any]) -> Any:
    """``dataclasses.replace`` that names an unknown field instead of a bare TypeError, and a
    value of the wrong kind (:func:`empirics.overrides.type_problem`) instead of storing it."""
    known = {f.name for f in dataclasses.fields(config)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ValueError(
            f"unknown config field(s) {unknown} for {type(config).__name__}; known: {sorted(known)}"
        )
    from empirics.overrides import type_problem

    problem = type_problem(config, overrides)
    if problem:
        raise ValueError(f"{type(config).__name__}: {problem}")
    return dataclasses.replace(config, **overrides)
