"""The rigidly coupled arena: two humanoids carry one box through fixed handles.

Each humanoid has four actuators: a planar base drive (``vx, vy``; velocity servos standing
in for gait), a leg extension (height; position servo) and a shoulder (position servo). A
passive wrist ends in a grip welded to the box's handle, so each body is constrained to the
other through the box at every instant and its own proprioception (e.g. the wrist angle or
being dragged off its commanded velocity) carries the partner's motion.

Humanoid ``a`` (agent 0, the sender) sees the target zone, one of four points on a ring of
radius ``ring_radius`` around the box's start (angles ``pi/4 + k pi/2``); humanoid ``b``
(agent 1, the receiver) must carry with it. Success: the box centre is ``lift`` above its
height when control starts and within ``tolerance`` of the target in ``xy``. Drop: box roll
or pitch beyond ``drop_tilt`` (a one-sided lift).

Actions: ``a[0:2]`` is the base velocity command (``base_speed * a``); ``a[2]`` and ``a[3]``
move the leg and shoulder servo targets at ``legs_speed`` (m/s) and ``shoulder_speed``
(rad/s), clipped to their ranges. The scene is settled for ``settle_steps`` physics steps
at construction, so it starts at rest under gravity.

Reward (team), with ``d`` the box-target ``xy`` distance and ``h = min(z - z_0, lift)``::

    r = progress_reward (d_prev - d) + lift_reward (h - h_prev) - step_cost
        + success_reward [success first attained] - drop_penalty [drop]

Observations (message slots last)::

    sender   (30): base xy 2, base vel 2, legs 1, shoulder 1, wrist 1, legs vel 1,
                   box pos 3, box vel 3, tilt (roll, pitch) 2, partner hand height 1,
                   target one-hot 4, clock 1, msg 8
    receiver (26): the same without the target one-hot

With ``partner_blind`` (default on) the receiver's box pose, box velocity, tilt and
partner-hand coordinates (9 of its 18 non-message coordinates) are zeroed; widths do not
change. ``partner_blind=False`` is the open-channel condition.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from empirics.arenas import _mjx
from empirics.arenas._carry import CarryArena, blind_indices, carry_metrics
from empirics.arenas.base import MESSAGE_SLOTS, State

XML_PATH = _mjx.XML_DIR / "bihumanoid.xml"

_SHARED = (
    ("base_xy", 2),
    ("base_vel", 2),
    ("legs", 1),
    ("shoulder", 1),
    ("wrist", 1),
    ("legs_vel", 1),
    ("box_pos", 3),
    ("box_vel", 3),
    ("tilt", 2),
    ("partner_hand", 1),
)
SENDER_LAYOUT = _SHARED + (("target", 4), ("clock", 1), ("message", MESSAGE_SLOTS))
RECEIVER_LAYOUT = _SHARED + (("clock", 1), ("message", MESSAGE_SLOTS))
BLIND_SEGMENTS = ("box_pos", "box_vel", "tilt", "partner_hand")

# qpos / qvel addresses (fixed by the XML's joint order; checked at construction)
_Q = {"a": 7, "b": 12}
_V = {"a": 6, "b": 11}


@dataclasses.dataclass(frozen=True)
class BiHumanoidConfig:
    """Every quantity the rigidly coupled arena uses (lengths in m, angles in rad, s)."""

    timestep: float = 0.005
    substeps: int = 5
    horizon: int = 150
    n_targets: int = 4
    ring_radius: float = 0.95
    tolerance: float = 0.30
    lift: float = 0.14
    drop_tilt: float = 0.55
    settle_steps: int = 40
    base_speed: float = 0.5
    legs_speed: float = 0.3
    legs_range: tuple[float, float] = (-0.1, 0.25)
    shoulder_speed: float = 1.5
    shoulder_range: tuple[float, float] = (-0.6, 0.9)
    success_reward: float = 1.0
    progress_reward: float = 0.6
    lift_reward: float = 0.9
    step_cost: float = 0.004
    drop_penalty: float = 0.30
    partner_blind: bool = True
    iterations: int = 2
    ls_iterations: int = 4

    def __post_init__(self):
        _mjx.check_config(
            self, ("timestep", "ring_radius", "tolerance", "lift", "drop_tilt", "base_speed")
        )
        for name in ("legs_range", "shoulder_range"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"{name} must be (low, high) with low < high, got {(lo, hi)}")
        if self.settle_steps < 0:
            raise ValueError("settle_steps must be >= 0")


def default_config() -> BiHumanoidConfig:
    return BiHumanoidConfig()


class BiHumanoid(CarryArena):
    """The rigidly coupled bi-humanoid arena (see the module docstring)."""

    agents = ("a", "b")
    registry_name = "bihumanoid"
    target_segment = "target"
    #: the lift requirement is measured from the height where control starts (else absolute)
    lift_above_start = True
    sender_layout = SENDER_LAYOUT
    receiver_layout = RECEIVER_LAYOUT
    blind_zeroed = blind_indices(RECEIVER_LAYOUT, BLIND_SEGMENTS)

    def __init__(self, config: BiHumanoidConfig | None = None):
        super().__init__(config or default_config())
        cfg = self.config
        m = _mjx.load_model(
            XML_PATH,
            timestep=cfg.timestep,
            iterations=cfg.iterations,
            ls_iterations=cfg.ls_iterations,
        )
        for who in "ab":
            if m.jnt_qposadr[m.joint(f"{who}_x").id] != _Q[who]:
                raise RuntimeError("bihumanoid.xml joint order changed; update _Q/_V")
        self.targets = _mjx.ring_points(cfg.ring_radius, cfg.n_targets)
        for k, point in enumerate(np.asarray(self.targets)):
            gid = m.geom(f"target{k}").id
            m.geom_pos[gid, :2] = point
            m.geom_size[gid, 0] = cfg.tolerance
        m.geom_size[m.geom("goal").id, 0] = cfg.tolerance
        self.mj_model = m
        self._base_home = {w: jnp.asarray(m.body_pos[m.body(f"{w}_base").id]) for w in "ab"}
        self._grip_id = {w: m.body(f"{w}_grip").id for w in "ab"}
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        for _ in range(cfg.settle_steps):
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        self.mx = _mjx.to_mjx(m)
        self._data0 = _mjx.mjx.put_data(m, d, impl="jax")
        self.box_start = jnp.asarray(d.qpos[0:3], jnp.float32)
        #: base xy of a and b when control starts, float32[2, 2]
        self.base_start = jnp.stack([self.base_xy(self._data0, w) for w in "ab"])
        lo = np.array([cfg.legs_range[0], cfg.shoulder_range[0]] * 2, np.float32)
        hi = np.array([cfg.legs_range[1], cfg.shoulder_range[1]] * 2, np.float32)
        self._pos_lo, self._pos_hi = jnp.asarray(lo), jnp.asarray(hi)
        mask = np.ones(_mjx.layout_width(RECEIVER_LAYOUT), np.float32)
        if cfg.partner_blind:
            mask[list(self.blind_zeroed)] = 0.0
        self._receiver_mask = jnp.asarray(mask)

    # ----------------------------------------------------------------------------- sizes
    @property
    def observation_size(self) -> dict[str, int]:
        return {"a": _mjx.layout_width(SENDER_LAYOUT), "b": _mjx.layout_width(RECEIVER_LAYOUT)}

    @property
    def action_size(self) -> dict[str, int]:
        return {"a": 4, "b": 4}

    # ----------------------------------------------------------------------------- geometry
    def base_xy(self, data, who: str) -> jax.Array:
        return data.qpos[_Q[who] : _Q[who] + 2] + self._base_home[who][:2]

    @staticmethod
    def box_pos(data) -> jax.Array:
        return data.qpos[0:3]

    @staticmethod
    def tilt(data) -> jax.Array:
        """``float32[2]``: roll and pitch of the box (rad)."""
        return jnp.stack(_mjx.roll_pitch(data.qpos[3:7]))

    def _proprio(self, data, who: str) -> jax.Array:
        q, v = _Q[who], _V[who]
        return jnp.concatenate(
            [
                self.base_xy(data, who),
                data.qvel[v : v + 2],
                data.qpos[q + 2 : q + 5],
                data.qvel[v + 2 : v + 3],
            ]
        )

    def _observe(self, data, info) -> dict[str, jax.Array]:
        cfg = self.config
        box = jnp.concatenate([self.box_pos(data), data.qvel[0:3], self.tilt(data)])
        hand = {w: data.xpos[self._grip_id[w], 2:3] for w in "ab"}
        clock = jnp.reshape(info["step"] / cfg.horizon, (1,)).astype(jnp.float32)
        msg = jnp.zeros(MESSAGE_SLOTS, jnp.float32)
        target = _mjx.one_hot(info["hidden"], cfg.n_targets)
        sender = jnp.concatenate([self._proprio(data, "a"), box, hand["b"], target, clock, msg])
        receiver = jnp.concatenate([self._proprio(data, "b"), box, hand["a"], clock, msg])
        return {
            "a": sender.astype(jnp.float32),
            "b": (receiver * self._receiver_mask).astype(jnp.float32),
        }

    def _progress(self, data, info):
        box = self.box_pos(data)
        distance = jnp.linalg.norm(box[:2] - info["target"])
        height = jnp.minimum(box[2] - self.box_start[2], self.config.lift)
        return distance, height

    def outcome(self, data, info) -> tuple[jax.Array, jax.Array]:
        """``(reached, dropped)`` of a physics state: the success and drop conditions."""
        cfg = self.config
        box = self.box_pos(data)
        distance = jnp.linalg.norm(box[:2] - info["target"])
        reached = (box[2] - self.box_start[2] >= cfg.lift) & (distance <= cfg.tolerance)
        dropped = jnp.max(jnp.abs(self.tilt(data))) > cfg.drop_tilt
        return reached, dropped

    # ----------------------------------------------------------------------------- dynamics
    def _reset(self, key: jax.Array) -> State:
        cfg = self.config
        k_next, k_hidden = jax.random.split(key)
        hidden = jax.random.randint(k_hidden, (), 0, cfg.n_targets, dtype=jnp.int32)
        target = self.box_start[:2] + self.targets[hidden]
        data = self._data0.replace(
            mocap_pos=self._data0.mocap_pos.at[0, :2].set(target),
        )
        info = {
            "key": k_next,
            "step": jnp.zeros((), jnp.int32),
            "hidden": hidden,
            "success": jnp.zeros((), bool),
            "target": target,
        }
        distance, height = self._progress(data, info)
        info["distance"], info["height"] = distance, height
        zero = jnp.zeros((), jnp.float32)
        terms = dict.fromkeys(("progress", "lift", "step_cost", "success", "drop"), zero)
        return State(
            pipeline_state=data,
            obs=self._observe(data, info),
            reward={a: zero for a in self.agents},
            done=jnp.zeros((), bool),
            metrics=carry_metrics(info["success"], jnp.zeros((), bool), terms, distance),
            info=info,
        )

    def control(self, ctrl: jax.Array, actions: dict[str, jax.Array]) -> jax.Array:
        """Actuator commands: base velocities, and leg/shoulder targets moved by the rates."""
        cfg = self.config
        a = jnp.clip(actions["a"], -1.0, 1.0)
        b = jnp.clip(actions["b"], -1.0, 1.0)
        dt = cfg.substeps * cfg.timestep
        rates = jnp.array([cfg.legs_speed, cfg.shoulder_speed] * 2, jnp.float32) * dt
        pos = ctrl[jnp.array([2, 3, 6, 7])] + rates * jnp.concatenate([a[2:], b[2:]])
        pos = jnp.clip(pos, self._pos_lo, self._pos_hi)
        vel = cfg.base_speed * jnp.concatenate([a[:2], b[:2]])
        return jnp.concatenate([vel[:2], pos[:2], vel[2:], pos[2:]])

    # ----------------------------------------------------------------------------- channel hooks
    def scripted_symbol(self, state: State) -> jax.Array:
        return state.info["hidden"].astype(jnp.int32)

    def oracle_features(self, state: State) -> jax.Array:
        """The target zone's xy coordinates, padded with zeros to ``MESSAGE_SLOTS``."""
        t = state.info["target"].astype(jnp.float32)
        return jnp.zeros(MESSAGE_SLOTS, jnp.float32).at[: t.shape[-1]].set(t)
