"""The uncoupled arena: an aerial observer names the sector, a ground vehicle drives there.

The UAV (agent 0, the sender) sees which of four sectors holds the goal; the UGV (agent 1,
the receiver) must come within ``tolerance`` of the goal, a point drawn uniformly in the
square of half-width ``goal_jitter`` around one of four sector centres on a ring of radius
``ring_radius`` (at angles ``pi/4 + k pi/2``). The UGV senses the goal only within
``sense_radius``; the bodies never touch (contacts are disabled), so the message is the only
information path from the sector to the UGV.

Dynamics. Both bodies ride on slide joints driven by velocity servos. The UAV's action is its
velocity command ``uav_speed * a``; the UGV's action is scaled to at most unit norm and then
to ``ugv_speed``, so the UGV's top speed is exactly ``ugv_speed`` in every direction. A
horizon buys ``horizon * substeps * timestep`` seconds of travel (``160 * 5 * 0.005 = 4`` s,
``6.4`` m at ``1.6`` m/s).

Reward (team, both agents alike), per control step with ``d`` the UGV-goal distance::

    r = progress_reward * (d_prev - d) - step_cost + success_reward * [success first attained]

Observations (message slots last, zeroed by the arena)::

    sender   (23): uav pos 3, uav vel 3, ugv pos 2, ugv vel 2, sector one-hot 4, clock 1, msg 8
    receiver (19): ugv pos 2, ugv vel 2, uav pos 3, goal sensed 1, goal offset 2, clock 1, msg 8

The goal offset is ``goal - ugv`` while ``d <= sense_radius`` and zero otherwise.

The receiver's three UAV slots are zero unless ``uav_visible`` is set. The sender's action
moves the UAV, so a UGV that sees the UAV can simply follow it: a physical side channel
outside the rate accounting, which PPO finds (silence reached about 1.0 training success by
12 M steps on an H100 with it open). With the default ``uav_visible=False`` the receiver's
observation does not depend on the sender's actions at all, which is what makes the message
the only information path; ``uav_visible=True`` is the open side channel, kept as a
configuration. The slots stay, so widths and network shapes do not change.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from empirics.arenas import _mjx
from empirics.arenas.base import MESSAGE_SLOTS, MultiAgentArena, State

XML_PATH = _mjx.XML_DIR / "uav_ugv.xml"

SENDER_LAYOUT = (
    ("uav_pos", 3),
    ("uav_vel", 3),
    ("ugv_pos", 2),
    ("ugv_vel", 2),
    ("sector", 4),
    ("clock", 1),
    ("message", MESSAGE_SLOTS),
)
RECEIVER_LAYOUT = (
    ("ugv_pos", 2),
    ("ugv_vel", 2),
    ("uav_pos", 3),
    ("goal_sensed", 1),
    ("goal_offset", 2),
    ("clock", 1),
    ("message", MESSAGE_SLOTS),
)


@dataclasses.dataclass(frozen=True)
class UavUgvConfig:
    """Every quantity the uncoupled arena uses (lengths in m, times in s)."""

    timestep: float = 0.005
    substeps: int = 5
    horizon: int = 160
    n_targets: int = 4
    ring_radius: float = 1.9
    goal_jitter: float = 0.45
    sense_radius: float = 0.7
    tolerance: float = 0.35
    ugv_speed: float = 1.6
    uav_speed: float = 2.0
    uav_height: float = 1.5
    success_reward: float = 1.0
    progress_reward: float = 0.35
    step_cost: float = 0.004
    iterations: int = 1
    ls_iterations: int = 1
    #: whether the UGV observes the UAV's position (an open side channel; see the module doc)
    uav_visible: bool = False

    def __post_init__(self):
        _mjx.check_config(
            self, ("timestep", "ring_radius", "sense_radius", "tolerance", "ugv_speed")
        )


def default_config() -> UavUgvConfig:
    return UavUgvConfig()


class UavUgv(MultiAgentArena):
    """The uncoupled UAV-UGV arena (see the module docstring)."""

    agents = ("uav", "ugv")
    registry_name = "uav_ugv"
    #: the sender-layout segment holding the hidden variable (one-hot)
    target_segment = "sector"
    sender_layout = SENDER_LAYOUT
    receiver_layout = RECEIVER_LAYOUT
    blind_zeroed = None

    #: the scene this arena compiles
    xml_path = XML_PATH

    def __init__(self, config: UavUgvConfig | None = None):
        super().__init__(config or default_config())
        cfg = self.config
        self.mj_model = _mjx.load_model(
            self.xml_path,
            timestep=cfg.timestep,
            iterations=cfg.iterations,
            ls_iterations=cfg.ls_iterations,
        )
        self.targets = _mjx.ring_points(cfg.ring_radius, cfg.n_targets)
        for k, point in enumerate(np.asarray(self.targets)):
            gid = self.mj_model.geom(f"sector{k}").id
            self.mj_model.geom_pos[gid, :2] = point
            self.mj_model.geom_size[gid, 0] = cfg.goal_jitter
        self.mj_model.geom_size[self.mj_model.geom("ugv_sense").id, 0] = cfg.sense_radius
        self.mj_model.geom_size[self.mj_model.geom("goal").id, 0] = cfg.tolerance
        self.mj_model.body_pos[self.mj_model.body("uav").id, 2] = cfg.uav_height
        self.mx = _mjx.to_mjx(self.mj_model)
        self._data0 = _mjx.mjx.make_data(self.mx)

    # ----------------------------------------------------------------------------- sizes
    @property
    def observation_size(self) -> dict[str, int]:
        return {
            "uav": _mjx.layout_width(SENDER_LAYOUT),
            "ugv": _mjx.layout_width(RECEIVER_LAYOUT),
        }

    @property
    def action_size(self) -> dict[str, int]:
        return {"uav": 3, "ugv": 2}

    # ----------------------------------------------------------------------------- helpers
    @staticmethod
    def ugv_xy(data) -> jax.Array:
        return data.qpos[0:2]

    def uav_xyz(self, data) -> jax.Array:
        return data.qpos[2:5] + jnp.array([0.0, 0.0, self.config.uav_height])

    def _observe(self, data, info) -> dict[str, jax.Array]:
        cfg = self.config
        ugv, ugv_v = data.qpos[0:2], data.qvel[0:2]
        uav = self.uav_xyz(data)
        uav_v = data.qvel[2:5]
        clock = jnp.reshape(info["step"] / cfg.horizon, (1,)).astype(jnp.float32)
        offset = info["goal"] - ugv
        sensed = jnp.linalg.norm(offset) <= cfg.sense_radius
        msg = jnp.zeros(MESSAGE_SLOTS, jnp.float32)
        sender = jnp.concatenate(
            [uav, uav_v, ugv, ugv_v, _mjx.one_hot(info["hidden"], cfg.n_targets), clock, msg]
        )
        receiver = jnp.concatenate(
            [
                ugv,
                ugv_v,
                uav if cfg.uav_visible else jnp.zeros_like(uav),
                sensed[None].astype(jnp.float32),
                jnp.where(sensed, offset, 0.0),
                clock,
                msg,
            ]
        )
        return {"uav": sender.astype(jnp.float32), "ugv": receiver.astype(jnp.float32)}

    def _metrics(self, success, progress, step_cost, bonus, distance) -> dict[str, jax.Array]:
        f = jnp.float32
        return {
            "success": success.astype(f),
            "distance": distance.astype(f),
            "reward/progress": progress.astype(f),
            "reward/step_cost": step_cost.astype(f),
            "reward/success": bonus.astype(f),
        }

    # ----------------------------------------------------------------------------- dynamics
    def _reset(self, key: jax.Array) -> State:
        return self._fresh(key)

    def _fresh(self, key: jax.Array, extra: dict[str, jax.Array] | None = None) -> State:
        """A fresh episode from ``key``; ``extra`` joins the info before the first observation
        (per-episode draws of a variant, made from keys of its own)."""
        cfg = self.config
        k_next, k_hidden, k_jitter = jax.random.split(key, 3)
        hidden = jax.random.randint(k_hidden, (), 0, cfg.n_targets, dtype=jnp.int32)
        jitter = jax.random.uniform(k_jitter, (2,), jnp.float32, -cfg.goal_jitter, cfg.goal_jitter)
        goal = self.targets[hidden] + jitter
        data = self._data0.replace(
            mocap_pos=self._data0.mocap_pos.at[0, :2].set(goal),
        )
        distance = jnp.linalg.norm(goal - self.ugv_xy(data))
        info = {
            "key": k_next,
            "step": jnp.zeros((), jnp.int32),
            "hidden": hidden,
            "success": jnp.zeros((), bool),
            "goal": goal,
            "distance": distance,
            **(extra or {}),
        }
        zero = jnp.zeros((), jnp.float32)
        return State(
            pipeline_state=data,
            obs=self._observe(data, info),
            reward={a: zero for a in self.agents},
            done=jnp.zeros((), bool),
            metrics=self._metrics(info["success"], zero, zero, zero, distance),
            info=info,
        )

    def control(self, actions: dict[str, jax.Array]) -> jax.Array:
        """Actuator commands (velocities in m/s) from clipped actions."""
        cfg = self.config
        a_uav = jnp.clip(actions["uav"], -1.0, 1.0)
        a_ugv = jnp.clip(actions["ugv"], -1.0, 1.0)
        a_ugv = a_ugv / jnp.maximum(1.0, jnp.linalg.norm(a_ugv))
        return jnp.concatenate([cfg.ugv_speed * a_ugv, cfg.uav_speed * a_uav])

    def _step(self, state: State, actions: dict[str, jax.Array]) -> State:
        cfg = self.config
        data = _mjx.control_step(self.mx, state.pipeline_state, self.control(actions), cfg.substeps)
        return self._finish(state, data)

    def outcome(self, data, info) -> tuple[jax.Array, jax.Array]:
        """``(reached, dropped)`` of a physics state; this arena has no drop."""
        distance = jnp.linalg.norm(info["goal"] - self.ugv_xy(data))
        return distance <= self.config.tolerance, jnp.zeros((), bool)

    def _finish(self, state: State, data) -> State:
        """Reward, termination and observation of a new physics state (after a step)."""
        cfg = self.config
        info = dict(state.info)
        info["step"] = state.info["step"] + 1
        distance = jnp.linalg.norm(info["goal"] - self.ugv_xy(data))
        reached, _ = self.outcome(data, info)
        first = reached & ~state.info["success"]
        success = state.info["success"] | reached
        progress = cfg.progress_reward * (state.info["distance"] - distance)
        step_cost = jnp.asarray(-cfg.step_cost, jnp.float32)
        bonus = cfg.success_reward * first.astype(jnp.float32)
        reward = progress + step_cost + bonus
        info["success"] = success
        info["distance"] = distance
        done = success | (info["step"] >= cfg.horizon)
        return State(
            pipeline_state=data,
            obs=self._observe(data, info),
            reward={a: reward.astype(jnp.float32) for a in self.agents},
            done=done,
            metrics=self._metrics(success, progress, step_cost, bonus, distance),
            info=info,
        )

    # ----------------------------------------------------------------------------- channel hooks
    def scripted_symbol(self, state: State) -> jax.Array:
        return state.info["hidden"].astype(jnp.int32)

    def oracle_features(self, state: State) -> jax.Array:
        """The goal's xy coordinates, padded with zeros to ``MESSAGE_SLOTS``."""
        goal = state.info["goal"].astype(jnp.float32)
        return jnp.zeros(MESSAGE_SLOTS, jnp.float32).at[: goal.shape[-1]].set(goal)
