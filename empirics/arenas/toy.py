"""A tiny pure-JAX signalling arena with the ``MultiAgentArena`` API, for fast tests.

A sender sees which of four goal sectors is live; a point-mass receiver at the origin must
move to the goal, which it cannot sense, within ``horizon`` control steps. With no message
the receiver can only search, and one path enters at most a few of the goals
(:func:`silence_success_bound`); with a 2-bit message it can always succeed. There is
no physics engine: ``pipeline_state`` is the receiver's position, so thousands of steps take
milliseconds on a CPU, which is what the trainer's end-to-end tests need.

Observations (message slots last, zeroed by the arena):

* sender: one-hot goal sector (4), clock (1), its 8 message slots -> 13;
* receiver: position (2), clock (1), 8 message slots -> 11.

Reward (team, both agents): ``progress_coef`` times the decrease in distance to the goal,
``success_reward`` once on arrival within ``tolerance``, minus ``step_cost``.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction
from typing import ClassVar

import jax
import jax.numpy as jnp

from empirics.arenas.base import MESSAGE_SLOTS, MultiAgentArena, State


@dataclasses.dataclass(frozen=True)
class ToyConfig:
    """Configuration of the toy signalling arena."""

    #: fields the compiled step reads as data only, so jobs differing in them can share one
    #: program (:mod:`empirics.ppo.packing`); ``horizon`` sets loop lengths and is not one
    PACKABLE: ClassVar[tuple[str, ...]] = (
        "radius",
        "tolerance",
        "speed",
        "success_reward",
        "progress_coef",
        "step_cost",
    )

    horizon: int = 16
    radius: float = 1.0
    tolerance: float = 0.3
    speed: float = 0.15
    success_reward: float = 1.0
    progress_coef: float = 0.5
    step_cost: float = 0.004


def default_config() -> ToyConfig:
    return ToyConfig()


SECTOR_ANGLES = jnp.pi / 4 + jnp.arange(4) * (jnp.pi / 2)


def silence_success_bound(config: ToyConfig) -> Fraction:
    """An upper bound on the success of any receiver that gets no message.

    Without a message the receiver's observations (position, clock) do not depend on the
    goal, so each of its trajectories is the same for all four sectors and its success is
    the expected fraction of the four goal discs (radius ``tolerance`` about the points at
    ``radius`` on the diagonals) that one trajectory enters. A step moves at most ``speed``
    per coordinate (actions are clipped to ``[-1, 1]``), so a path of ``horizon`` steps has
    sup-norm length at most ``horizon * speed``. The sup-norm distance from the origin to a
    disc is ``d0 = (radius - tolerance) / sqrt(2)`` (its nearest point lies on the diagonal)
    and between two discs at least ``d1 = sqrt(2) radius - 2 tolerance`` (adjacent centres
    differ by ``sqrt(2) radius`` in one coordinate), so entering ``k`` discs needs
    ``d0 + (k - 1) d1 <= horizon * speed``; the bound is the largest such ``k`` over 4.

    >>> silence_success_bound(ToyConfig(horizon=8))
    Fraction(1, 4)
    >>> silence_success_bound(ToyConfig())
    Fraction(3, 4)
    """
    reach = config.horizon * config.speed
    d0 = (config.radius - config.tolerance) / math.sqrt(2)
    d1 = math.sqrt(2) * config.radius - 2 * config.tolerance
    if reach < d0:
        return Fraction(0)
    k = 1 + (int((reach - d0) / d1) if d1 > 0 else 3)
    return Fraction(min(k, 4), 4)


class ToySignalling(MultiAgentArena):
    """Four-sector point-mass signalling game (sender sees the sector, receiver moves)."""

    agents = ("sender", "receiver")

    def __init__(self, config: ToyConfig | None = None):
        super().__init__(config or default_config())

    @property
    def observation_size(self) -> dict[str, int]:
        return {"sender": 5 + MESSAGE_SLOTS, "receiver": 3 + MESSAGE_SLOTS}

    @property
    def action_size(self) -> dict[str, int]:
        return {"sender": 1, "receiver": 2}

    def goal(self, hidden: jax.Array) -> jax.Array:
        ang = SECTOR_ANGLES[hidden]
        return self.config.radius * jnp.stack([jnp.cos(ang), jnp.sin(ang)])

    def _obs(self, pos, hidden, step):
        clock = jnp.asarray(step, jnp.float32)[None] / self.horizon
        slots = jnp.zeros(MESSAGE_SLOTS, jnp.float32)
        sender = jnp.concatenate([jax.nn.one_hot(hidden, 4), clock, slots])
        receiver = jnp.concatenate([pos, clock, slots])
        return {"sender": sender, "receiver": receiver}

    def _reset(self, key: jax.Array) -> State:
        key, sub = jax.random.split(key)
        hidden = jax.random.randint(sub, (), 0, 4).astype(jnp.int32)
        pos = jnp.zeros(2, jnp.float32)
        zero = jnp.zeros((), jnp.float32)
        info = {
            "key": key,
            "step": jnp.zeros((), jnp.int32),
            "hidden": hidden,
            "success": jnp.zeros((), jnp.bool_),
        }
        metrics = {"success": zero, "reward/progress": zero, "reward/success": zero}
        return State(
            pipeline_state=pos,
            obs=self._obs(pos, hidden, 0),
            reward={a: zero for a in self.agents},
            done=jnp.zeros((), jnp.bool_),
            metrics=metrics,
            info=info,
        )

    def _step(self, state: State, actions: dict[str, jax.Array]) -> State:
        cfg = self.config
        act = jnp.clip(actions["receiver"], -1.0, 1.0)
        hidden = state.info["hidden"]
        goal = self.goal(hidden)
        pos = state.pipeline_state
        new_pos = pos + cfg.speed * act
        d_old = jnp.linalg.norm(pos - goal)
        d_new = jnp.linalg.norm(new_pos - goal)
        arrived = (d_new < cfg.tolerance) & ~state.info["success"]
        success = state.info["success"] | arrived
        step = state.info["step"] + 1
        done = success | (step >= self.horizon)
        progress = cfg.progress_coef * (d_old - d_new)
        r_success = cfg.success_reward * arrived.astype(jnp.float32)
        reward = progress + r_success - cfg.step_cost
        info = {**state.info, "step": step, "success": success}
        metrics = {
            "success": success.astype(jnp.float32),
            "reward/progress": progress,
            "reward/success": r_success,
        }
        return State(
            pipeline_state=new_pos,
            obs=self._obs(new_pos, hidden, step),
            reward={a: reward for a in self.agents},
            done=done,
            metrics=metrics,
            info=info,
        )

    def scripted_symbol(self, state: State) -> jax.Array:
        return state.info["hidden"].astype(jnp.int32)

    def oracle_features(self, state: State) -> jax.Array:
        goal = self.goal(state.info["hidden"])
        return jnp.concatenate([goal, jnp.zeros(MESSAGE_SLOTS - 2, jnp.float32)])
