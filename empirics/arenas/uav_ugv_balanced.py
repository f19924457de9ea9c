r"""The uncoupled arena with a balanced common context: the UGV's compass heading.

Everything of :mod:`empirics.arenas.uav_ugv` holds (scene, dynamics, rewards, horizon, rate
accounting, ``uav_visible=False``), plus one common context per control step: the UGV's
heading, a quarter turn :math:`c_t \in \{0, 1, 2, 3\}`,

.. math:: c_t = (c_0 + \lfloor t / \tau \rfloor) \bmod 4, \qquad
          c_0 \sim \mathrm{Uniform}\{0, 1, 2, 3\}, \qquad \theta_t = c_t\,\pi/2,

with the start heading :math:`c_0` drawn at reset from a key of its own, independent of the
goal, and :math:`\tau` = ``turn_every`` control steps per quarter turn (default 1: the
heading turns every step; ``turn_every = 0`` keeps the start heading all episode). Both
agents observe :math:`c_t` (the one-hot segment ``frame``). The UGV senses and acts in its
body frame, whose ``x`` axis points along :math:`\theta_t`:

* its position, velocity and goal offset (and the UAV's ``xy`` when ``uav_visible``) arrive
  rotated by :math:`-\theta_t`, :math:`o_b = R_{c_t}^\top o_w`;
* its velocity command ``a`` at step ``t`` is read in the frame it observed,
  :math:`a_w = R_{c_t} a`, then clipped and scaled exactly as in the uncoupled arena
  (``R_c`` is a signed permutation of the coordinates, so clipping and the unit-norm limit
  commute with it: top speed ``ugv_speed`` in every direction, as before).

The sender sees the world frame, as in the uncoupled arena (goal sector one-hot in world
terms), and :math:`c_t`.

Why a heading. World sector :math:`x` (centre at angle :math:`\pi/4 + x\pi/2`) lies in the
UGV's body sector :math:`(x - c_t) \bmod 4`. The sender's observation names :math:`x`; the
receiver's observations and actions live in body coordinates, so somewhere the team must
compose the sector with the heading: a sender that states the world sector needs a receiver
that turns it, a sender that states the body sector :math:`(x - c_t) \bmod 4` needs none,
and any mixture per context is as good. Seeds that split the composition differently send
different messages for the same :math:`x` in different contexts, in ways no single (global)
relabeling aligns; the per-context group Ĝ aligns them all. That is T3's contrast, and
:mod:`enumerate.family_balanced` gives its exact prediction.

Balanced by construction. The cross-play context cell of a step is :math:`c_t`
(``context_cell``, ``n_contexts = 4``), not a time cell: the rollout producer reads it from
the arena. With ``turn_every = 1`` an episode of :math:`L` decision steps puts
:math:`\lfloor L/4 \rfloor` or :math:`\lceil L/4 \rceil` of them in every cell, whatever the
team does and however many held-out episodes there are, so every cell holds at least
:math:`\lfloor L/4 \rfloor / L \ge 1/5` of an episode's steps once :math:`L \ge 15` (an
episode needs at least 23 steps to reach the nearest goal). A start heading held all
episode (``turn_every = 0``) balances the cells only in expectation: the producer's
held-out streams of 48 to 512 episodes then put 17% to 23% of their episodes in the
emptiest cell.

Observations (message slots last, zeroed by the arena)::

    sender   (27): uav pos 3, uav vel 3, ugv pos 2, ugv vel 2, sector one-hot 4,
                   frame one-hot 4, clock 1, msg 8                          (world frame)
    receiver (23): ugv pos 2, ugv vel 2, uav pos 3, goal sensed 1, goal offset 2,
                   frame one-hot 4, clock 1, msg 8                          (body frame)

The scene adds one decoration to the uncoupled arena's: a mark on the start pad,
``heading_mark`` metres along the current heading (mocap body 1), for the render.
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
    """The uncoupled arena's configuration plus the heading's turning and its render mark."""

    #: control steps per quarter turn of the heading (0: the start heading all episode)
    turn_every: int = 1
    #: distance (m) of the render's heading mark from the origin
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
        if int(self.config.turn_every) != self.config.turn_every or self.config.turn_every < 0:
            raise ValueError(f"turn_every must be an integer >= 0, got {self.config.turn_every}")

    @property
    def observation_size(self) -> dict[str, int]:
        return {
            "uav": _mjx.layout_width(SENDER_LAYOUT),
            "ugv": _mjx.layout_width(RECEIVER_LAYOUT),
        }

    def spec(self) -> dict:
        out = super().spec()
        out["contexts"] = N_HEADINGS
        out["context"] = (
            "UGV heading c_t * 90 deg, c_t = (c_0 + t // turn_every) mod 4, c_0 uniform per "
            "episode; observed by both agents, the UGV's observations and actions in its frame"
        )
        out["turn_every"] = int(self.config.turn_every)
        out["heading_mark"] = self.config.heading_mark
        return out

    # ----------------------------------------------------------------------------- context
    def context_cell(self, state: State) -> jax.Array:
        """The cross-play context cell of a state: the current heading (int32 in 0..3)."""
        return state.info["context"].astype(jnp.int32)

    def heading(self, start: jax.Array, step: jax.Array) -> jax.Array:
        r"""The heading :math:`c_t = (c_0 + \lfloor t / \tau \rfloor) \bmod 4` at step ``step``
        from start heading ``start`` (``c_0`` throughout for ``tau = turn_every = 0``)."""
        tau = int(self.config.turn_every)
        turns = step // tau if tau else jnp.zeros_like(step)
        return jnp.mod(start + turns, N_HEADINGS).astype(jnp.int32)

    def _with_mark(self, data, context: jax.Array):
        mark = self.config.heading_mark * ROTATIONS[context][:, 0]
        return data.replace(mocap_pos=data.mocap_pos.at[1, :2].set(mark))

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
        start = jax.random.randint(k_context, (), 0, N_HEADINGS, dtype=jnp.int32)
        state = self._fresh(k_base, {"heading0": start, "context": start})
        return state.replace(pipeline_state=self._with_mark(state.pipeline_state, start))

    def _step(self, state: State, actions: dict[str, jax.Array]) -> State:
        """The uncoupled arena's step with the UGV's body-frame command turned to the world
        (by the heading the UGV observed when it chose the command)."""
        world = to_world(state.info["context"], jnp.asarray(actions["ugv"], jnp.float32))
        return super()._step(state, {**actions, "ugv": world})

    def _finish(self, state: State, data) -> State:
        """The uncoupled arena's bookkeeping, the next step observed under the next heading."""
        context = self.heading(state.info["heading0"], state.info["step"] + 1)
        state = state.replace(info={**state.info, "context": context})
        return super()._finish(state, self._with_mark(data, context))
