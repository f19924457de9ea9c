r"""The uncoupled arena with a balanced common context: the UGV's compass heading.

Everything of :mod:`empirics.arenas.uav_ugv` holds (scene, dynamics, rewards, horizon, rate
accounting, ``uav_visible=False``), plus one per-episode context

.. math:: c \sim \mathrm{Uniform}\{0, 1, 2, 3\}, \qquad \theta_c = c\,\pi/2,

drawn at reset from a key of its own, independent of the goal, and observed by both agents
(the one-hot segment ``frame``): the UGV's heading. The UGV senses and acts in its own body
frame, whose ``x`` axis points along :math:`\theta_c`:

* its position, velocity and goal offset (and the UAV's ``xy`` when ``uav_visible``) arrive
  rotated by :math:`-\theta_c`, :math:`o_b = R_c^\top o_w`;
* its velocity command ``a`` is read in the body frame, :math:`a_w = R_c a`, then clipped
  and scaled exactly as in the uncoupled arena (``R_c`` is a signed permutation of the
  coordinates, so clipping and the unit-norm limit commute with it: top speed ``ugv_speed``
  in every direction, as before).

The sender sees the world frame, as in the uncoupled arena (goal sector one-hot in world
terms), and the frame ``c``.

Why a heading. World sector :math:`x` (centre at angle :math:`\pi/4 + x\pi/2`) lies in the
UGV's body sector :math:`(x - c) \bmod 4`. The sender's observation names :math:`x`; the
receiver's observations and actions live in body coordinates, so somewhere the team must
compose the sector with the heading: a sender that states the world sector needs a receiver
that rotates, a sender that states the body sector :math:`(x - c) \bmod 4` needs no rotation
at the receiver, and any mixture per context is as good. Seeds that split the composition
differently send different messages for the same :math:`x` in different contexts, in ways no
single (global) relabeling aligns; the per-context group Ĝ aligns them all. That is T3's
contrast, and :mod:`enumerate.family_balanced` gives its exact prediction.

Cross-play context. The context cell of every step is :math:`c` (``context_cell``,
``n_contexts = 4``), not a time cell: the rollout producer reads it from the arena. Since
:math:`c` is uniform, independent of the goal, and the arena is equivariant under rotating
:math:`c` and the goal together (sector centres are quarter turns of each other, the jitter
square and the speed limit are invariant, the rotations are exact), each cell holds a quarter
of the episodes and, for a team that plays every heading alike, a quarter of the time-paired
steps in expectation. What a given team's held-out episodes hold is measured
(``results/balanced_arena.json``, ``ratebound crossplay``).

Observations (message slots last, zeroed by the arena)::

    sender   (27): uav pos 3, uav vel 3, ugv pos 2, ugv vel 2, sector one-hot 4,
                   frame one-hot 4, clock 1, msg 8                          (world frame)
    receiver (23): ugv pos 2, ugv vel 2, uav pos 3, goal sensed 1, goal offset 2,
                   frame one-hot 4, clock 1, msg 8                          (body frame)

The scene adds one decoration to the uncoupled arena's: a mark on the start pad,
``heading_mark`` metres along the heading (mocap body 1), for the render.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from empirics.arenas import _mjx
from empirics.arenas.base import MESSAGE_SLOTS, State
from empirics.arenas.uav_ugv import UavUgv, UavUgvConfig

XML_PATH = _mjx.XML_DIR / "uav_ugv_balanced.xml"

#: the headings (context cells): quarter turns
N_HEADINGS = 4

#: ``ROTATIONS[c]``: the exact rotation by ``c`` quarter turns (body -> world)
ROTATIONS = jnp.array(
    [
        [[1.0, 0.0], [0.0, 1.0]],
        [[0.0, -1.0], [1.0, 0.0]],
        [[-1.0, 0.0], [0.0, -1.0]],
        [[0.0, 1.0], [-1.0, 0.0]],
    ],
    jnp.float32,
)

SENDER_LAYOUT = (
    ("uav_pos", 3),
    ("uav_vel", 3),
    ("ugv_pos", 2),
    ("ugv_vel", 2),
    ("sector", 4),
    ("frame", N_HEADINGS),
    ("clock", 1),
    ("message", MESSAGE_SLOTS),
)
RECEIVER_LAYOUT = (
    ("ugv_pos", 2),
    ("ugv_vel", 2),
    ("uav_pos", 3),
    ("goal_sensed", 1),
    ("goal_offset", 2),
    ("frame", N_HEADINGS),
    ("clock", 1),
    ("message", MESSAGE_SLOTS),
)


@dataclasses.dataclass(frozen=True)
class UavUgvBalancedConfig(UavUgvConfig):
    """The uncoupled arena's configuration plus the render's heading mark (m from the origin)."""

    heading_mark: float = 0.5


def default_config() -> UavUgvBalancedConfig:
    return UavUgvBalancedConfig()


def to_body(context: jax.Array, v: jax.Array) -> jax.Array:
    """World ``xy`` vector -> the UGV's body frame under heading ``context``: ``R_c^T v``."""
    return ROTATIONS[context].T @ v


def to_world(context: jax.Array, v: jax.Array) -> jax.Array:
    """Body-frame ``xy`` vector -> world frame: ``R_c v``.

    >>> import jax.numpy as jnp
    >>> to_world(jnp.int32(1), jnp.array([1.0, 0.0])).tolist()
    [0.0, 1.0]
    """
    return ROTATIONS[context] @ v


def body_sector(sector: jax.Array, context: jax.Array) -> jax.Array:
    """The body-frame sector of world sector ``sector`` under heading ``context``:
    ``(sector - context) mod 4``."""
    return jnp.mod(sector - context, N_HEADINGS)


class UavUgvBalanced(UavUgv):
    """The uncoupled arena with the UGV's heading as a balanced common context."""

    registry_name = "uav_ugv_balanced"
    sender_layout = SENDER_LAYOUT
    receiver_layout = RECEIVER_LAYOUT
    xml_path = XML_PATH
    #: context cells of cross-play (``context_cell``): the headings
    n_contexts = N_HEADINGS

    def __init__(self, config: UavUgvBalancedConfig | None = None):
        super().__init__(config or default_config())
        if not self.config.heading_mark >= 0:
            raise ValueError(f"heading_mark must be >= 0, got {self.config.heading_mark}")

    @property
    def observation_size(self) -> dict[str, int]:
        return {
            "uav": _mjx.layout_width(SENDER_LAYOUT),
            "ugv": _mjx.layout_width(RECEIVER_LAYOUT),
        }

    def spec(self) -> dict:
        out = super().spec()
        out["contexts"] = N_HEADINGS
        out["context"] = "UGV heading c * 90 deg, uniform per episode, observed by both agents"
        out["heading_mark"] = self.config.heading_mark
        return out

    # ----------------------------------------------------------------------------- context
    def context_cell(self, state: State) -> jax.Array:
        """The cross-play context cell of a state: the episode's heading (int32 in 0..3)."""
        return state.info["context"].astype(jnp.int32)

    # ----------------------------------------------------------------------------- dynamics
    def _observe(self, data, info) -> dict[str, jax.Array]:
        cfg = self.config
        c = info["context"]
        ugv, ugv_v = data.qpos[0:2], data.qvel[0:2]
        uav = self.uav_xyz(data)
        uav_v = data.qvel[2:5]
        clock = jnp.reshape(info["step"] / cfg.horizon, (1,)).astype(jnp.float32)
        offset = info["goal"] - ugv
        sensed = jnp.linalg.norm(offset) <= cfg.sense_radius
        frame = _mjx.one_hot(c, N_HEADINGS)
        msg = jnp.zeros(MESSAGE_SLOTS, jnp.float32)
        sender = jnp.concatenate(
            [uav, uav_v, ugv, ugv_v, _mjx.one_hot(info["hidden"], cfg.n_targets), frame, clock, msg]
        )
        uav_body = jnp.concatenate([to_body(c, uav[:2]), uav[2:]])
        receiver = jnp.concatenate(
            [
                to_body(c, ugv),
                to_body(c, ugv_v),
                uav_body if cfg.uav_visible else jnp.zeros_like(uav),
                sensed[None].astype(jnp.float32),
                jnp.where(sensed, to_body(c, offset), 0.0),
                frame,
                clock,
                msg,
            ]
        )
        return {"uav": sender.astype(jnp.float32), "ugv": receiver.astype(jnp.float32)}

    def _reset(self, key: jax.Array) -> State:
        k_base, k_context = jax.random.split(key)
        context = jax.random.randint(k_context, (), 0, N_HEADINGS, dtype=jnp.int32)
        state = self._fresh(k_base, {"context": context})
        mark = self.config.heading_mark * ROTATIONS[context][:, 0]
        data = state.pipeline_state
        data = data.replace(mocap_pos=data.mocap_pos.at[1, :2].set(mark))
        return state.replace(pipeline_state=data)

    def _step(self, state: State, actions: dict[str, jax.Array]) -> State:
        """The uncoupled arena's step with the UGV's body-frame command turned to the world."""
        world = to_world(state.info["context"], jnp.asarray(actions["ugv"], jnp.float32))
        return super()._step(state, {**actions, "ugv": world})
