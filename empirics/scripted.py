"""Scripted controllers: the engineered sender, informed receivers and the no-channel floor.

All controllers are jittable functions of observations (never of the hidden state), so they
are honest agents: the receiver-side controllers read only the receiver's own observation
and, where informed, the 2-bit symbol the engineered sender put on the channel.

* :func:`engineered_symbol` -- the engineered sender: the index of the one-hot target
  segment of the sender's observation (2 bits, four values).
* :func:`informed_policy` -- per arena, a scripted team that knows the target (the sender
  from its observation, the receiver from the symbol), showing the task is solvable.
* :func:`floor_policy` -- the uncoupled arena's strongest scripted controller without a
  channel: drive to a sector centre, sense on arrival, go on to the next sector if the goal
  is not there, while the horizon lasts (on ``uav_ugv_balanced`` the same law, its receiver
  turning its body frame into the world's).
* :func:`follower_policy` -- per contact-rich arena, a team with no channel: the informed
  sender and a receiver that follows its own measured velocity (proprioception only), which
  measures how much of the target the coupling itself carries.
* :func:`listening_policy` -- on the bimanual arenas, a team with no channel whose receiver
  decodes the target from one observation of the contact and then acts as if informed.
* :func:`pivot_policy` -- on the bimanual arenas, a team with no channel that reads nothing:
  the receiver heads for one fixed point in every episode and the informed sender swings the
  bar about it (the strategy :mod:`empirics.analysis.silent_ceiling` bounds by geometry).
* :func:`tour_policy` -- on the bimanual arenas, a team that knows nothing of the target:
  both hands carry the bar along one fixed loop that passes every target in turn
  (:func:`tour_path`), which the success rule (first attainment ends the episode, passing
  another target costs nothing) rewards as soon as the right target comes by.
* :func:`evaluate` -- success of a scripted team over a batch of first episodes.

Policies and compiled programs are built once per static structure and reused: an arena is
determined by its class and configuration, so the policy builders return the same functions
for equal arenas and arguments, and :func:`evaluate` keeps its jitted programs per arena and
policy (least recently used first out, :data:`POLICY_CACHE_SIZE` and
:data:`PROGRAM_CACHE_SIZE`); keys enter the programs as arguments, never as constants.
:func:`clear_caches` forgets both. A follower's gain stays a constant of its program, one
program per gain: passed as an argument instead, XLA no longer folds it into the law's other
constants and the returns move in the sixth digit (measured on the bimanual follower at gain 3).

A policy is a pair ``(init(key) -> memory, act(obs, symbol, memory) -> (actions, memory))``
where ``obs`` maps agent name to its observation and ``symbol`` is an int32 in 0..3 (ignored
by the floor).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from empirics.arenas import _mjx
from empirics.arenas.base import MultiAgentArena

Policy = tuple[Callable[[jax.Array], Any], Callable[..., tuple[dict[str, jax.Array], Any]]]


def _arena_name(arena: MultiAgentArena) -> str:
    name = getattr(arena, "registry_name", None)
    if name is None:
        raise TypeError(f"{type(arena).__name__} is not a registered arena")
    return name


class _ArenaKey:
    """An arena as a cache key: equal for arenas of one class and one configuration.

    An arena is built from its configuration alone (``type(arena)(config)``), so programs and
    policies built for one serve every equal arena; the key holds the first arena it was made
    for, to build from. An arena whose configuration is unhashable is keyed by identity.
    """

    __slots__ = ("arena", "key")

    def __init__(self, arena: MultiAgentArena):
        self.arena = arena
        try:
            hash(arena.config)
            self.key: tuple = (type(arena), arena.config)
        except TypeError:
            self.key = (type(arena), id(arena))

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _ArenaKey) and self.key == other.key


#: policies kept by the builders (each holds its arena's constants)
POLICY_CACHE_SIZE = 32
#: jitted ``(start, tick)`` pairs kept by :func:`evaluate` (each keeps its compiled shapes)
PROGRAM_CACHE_SIZE = 8


@functools.lru_cache(maxsize=POLICY_CACHE_SIZE)
def _built(builder: Callable[..., Policy], arena: _ArenaKey, *params: Any) -> Policy:
    """``builder(arena, *params)`` once per equal arena and parameters (hashable ``params``)."""
    return tuple(builder(arena.arena, *params))


def clear_caches() -> None:
    """Forget every cached policy and compiled program; the next calls build afresh."""
    _built.cache_clear()
    _programs.cache_clear()


def program_cache_info() -> Any:
    """Hits, misses and size of :func:`evaluate`'s program cache (``functools`` statistics)."""
    return _programs.cache_info()


def engineered_symbol(arena: MultiAgentArena, sender_obs: jax.Array) -> jax.Array:
    """The engineered sender's symbol: argmax of the target one-hot in its observation.

    Reads the segment named ``arena.target_segment`` of the sender layout, so the symbol is a
    function of what the sender sees (equal to ``arena.scripted_symbol(state)``).
    """
    sl = _mjx.layout_slices(arena.sender_layout)[arena.target_segment]
    return jnp.argmax(sender_obs[..., sl], axis=-1).astype(jnp.int32)


def _toward(offset: jax.Array, max_step: jax.Array) -> jax.Array:
    """Unit-bounded command along ``offset`` that covers at most ``max_step`` per step."""
    dist = jnp.linalg.norm(offset)
    scale = jnp.minimum(1.0, dist / max_step) / jnp.maximum(dist, 1e-6)
    return offset * scale


# ----------------------------------------------------------------------------- uav_ugv


@dataclasses.dataclass(frozen=True)
class FloorConfig:
    """The floor's parameters.

    ``arrive_radius`` (m): at this distance from a sector centre the whole jitter square lies
    within sensing range, ``sense_radius - sqrt(2) goal_jitter`` when left ``None``.
    ``max_sectors``: how many sector centres to try (``None``: as many as time allows).
    """

    arrive_radius: float | None = None
    max_sectors: int | None = None


def _ugv_driver(arena, first_sector, advance: bool, max_sectors: int | None, arrive: float):
    """Shared UGV law: head for the current sector, chase the goal once sensed."""
    cfg = arena.config
    sl = _mjx.layout_slices(arena.receiver_layout)
    centres = arena.targets
    step_len = cfg.ugv_speed * cfg.substeps * cfg.timestep
    limit = jnp.int32(cfg.n_targets if max_sectors is None else max_sectors)

    def init(key):
        return {
            "sector": first_sector(key),
            "tried": jnp.ones((), jnp.int32),
            "reached": jnp.zeros((), jnp.int32),
            "here": jnp.zeros((), bool),
        }

    def act(obs, symbol, memory):
        o = obs["ugv"]
        pos = o[sl["ugv_pos"]]
        sensed = o[sl["goal_sensed"]][0] > 0.5
        to_centre = centres[memory["sector"]] - pos
        arrived = jnp.linalg.norm(to_centre) <= arrive
        # a sector counts as reached when its centre is reached or the goal is sensed
        newly = (arrived | sensed) & ~memory["here"]
        reached = memory["reached"] + newly.astype(jnp.int32)
        here = memory["here"] | newly
        move_on = advance & arrived & ~sensed & (memory["tried"] < limit)
        sector = jnp.where(move_on, (memory["sector"] + 1) % cfg.n_targets, memory["sector"])
        tried = memory["tried"] + move_on.astype(jnp.int32)
        here = here & ~move_on
        target = jnp.where(sensed, o[sl["goal_offset"]], centres[sector] - pos)
        stop = arrived & ~sensed & ~move_on
        cmd = jnp.where(stop, 0.0, _toward(target, step_len))
        actions = {"uav": jnp.zeros(3, jnp.float32), "ugv": cmd.astype(jnp.float32)}
        return actions, {"sector": sector, "tried": tried, "reached": reached, "here": here}

    return init, act


def _arrive_radius(arena, floor: FloorConfig) -> float:
    cfg = arena.config
    if floor.arrive_radius is not None:
        return float(floor.arrive_radius)
    return max(0.02, cfg.sense_radius - math.sqrt(2.0) * cfg.goal_jitter)


def floor_policy(arena: MultiAgentArena, floor: FloorConfig | None = None) -> Policy:
    """The scripted no-channel floor of the uncoupled arena (ignores the symbol).

    The first sector is drawn uniformly from the policy's key; on arriving at a centre without
    sensing the goal the UGV heads for the adjacent sector (``k + 1 mod 4``, one ring hop of
    ``ring_radius * sqrt(2)``), up to ``max_sectors``. Memory ``reached`` counts the sectors
    reached, so ``reached >= 2`` marks an episode that reached a second sector.
    """
    name = _arena_name(arena)
    if name not in ("uav_ugv", "uav_ugv_balanced"):
        raise ValueError(
            f"the scripted floor is defined for uav_ugv and uav_ugv_balanced, not {name}"
        )
    floor = floor or FloorConfig()
    if floor.max_sectors is not None and floor.max_sectors < 1:
        raise ValueError(f"max_sectors must be >= 1, got {floor.max_sectors}")
    return _built(_floor, _ArenaKey(arena), floor)


def _floor(arena, floor: FloorConfig) -> Policy:
    n = arena.config.n_targets
    policy = _ugv_driver(
        arena,
        lambda key: jax.random.randint(key, (), 0, n, dtype=jnp.int32),
        True,
        floor.max_sectors,
        _arrive_radius(arena, floor),
    )
    return _in_world_frame(arena, policy) if _arena_name(arena) == "uav_ugv_balanced" else policy


def expected_floor(config, max_sectors: int | None = None) -> tuple[float, int]:
    """The floor's success rate implied by the geometry, and the sectors it can reach.

    Travelling at the top speed ``v`` for ``T = horizon * substeps * timestep`` seconds, the
    UGV reaches sector ``k`` (``k = 1, 2, ...``) in the worst case after
    ``R + (k - 1) R sqrt(2)`` metres (a ring hop is ``R sqrt(2)``) plus the final approach of
    at most ``sqrt(2) goal_jitter - tolerance`` metres. The goal's sector is uniform and
    independent of the order of visits, so the success rate is ``k_max / n_targets``, ignoring
    acceleration and control-period rounding (a few centimetres).

    >>> from empirics.arenas.uav_ugv import default_config
    >>> expected_floor(default_config())
    (0.5, 2)
    >>> expected_floor(default_config(), max_sectors=1)
    (0.25, 1)
    """
    c = config
    budget = c.horizon * c.substeps * c.timestep * c.ugv_speed
    approach = max(0.0, math.sqrt(2.0) * c.goal_jitter - c.tolerance)
    k = 0
    limit = c.n_targets if max_sectors is None else min(max_sectors, c.n_targets)
    while k < limit and c.ring_radius + k * c.ring_radius * math.sqrt(2.0) + approach <= budget:
        k += 1
    return k / c.n_targets, k


def _informed_uav_ugv(arena) -> Policy:
    init, act = _ugv_driver(
        arena, lambda key: jnp.zeros((), jnp.int32), False, 1, _arrive_radius(arena, FloorConfig())
    )

    def act_informed(obs, symbol, memory):
        return act(obs, symbol, {**memory, "sector": symbol.astype(jnp.int32)})

    return init, act_informed


# ----------------------------------------------------------------------------- uav_ugv_balanced


def _in_world_frame(arena, policy: Policy) -> Policy:
    """A world-frame UGV law driven by a UGV that senses and acts in its body frame.

    The receiver reads its heading ``c`` from its own ``frame`` one-hot, turns its body-frame
    position, velocity and goal offset into the world frame (``R_c o``), lets ``policy`` act
    there, and turns the command back (``R_c^T a``), as :mod:`empirics.arenas.uav_ugv_balanced`
    expects it. The symbol is passed on unchanged (the world sector, for the engineered
    sender), so the informed team composes the sector with the heading at the receiver.
    """
    from empirics.arenas.uav_ugv_balanced import ROTATIONS

    init, act = policy
    sl = _mjx.layout_slices(arena.receiver_layout)

    def act_body(obs, symbol, memory):
        o = obs["ugv"]
        rot = ROTATIONS[jnp.argmax(o[sl["frame"]])]
        world = o
        for seg in ("ugv_pos", "ugv_vel", "goal_offset"):
            world = world.at[sl[seg]].set(rot @ o[sl[seg]])
        actions, memory = act({**obs, "ugv": world}, symbol, memory)
        return {**actions, "ugv": rot.T @ actions["ugv"]}, memory

    return init, act_body


def _informed_uav_ugv_balanced(arena) -> Policy:
    """The uncoupled arena's informed team, its receiver turning frames (``_in_world_frame``)."""
    return _in_world_frame(arena, _informed_uav_ugv(arena))


# ----------------------------------------------------------------------------- bimanual


def _bimanual_motion(arena, lift_margin: float) -> tuple[float, float]:
    """``(step_len, rise)``: how far a hand's servo target moves in one control step at full
    command, and how far the scripted hands rise above their start (``lift`` minus the bar's
    start height, plus ``lift_margin``)."""
    cfg = arena.config
    step_len = cfg.hand_speed * cfg.substeps * cfg.timestep
    return step_len, cfg.lift - arena.bar_start[2] + lift_margin


def _informed_bimanual(arena, lift_margin: float = 0.03) -> Policy:
    """Both hands track the same rigid displacement of the start grip.

    Each hand heads for its start position shifted by the target's ``xy`` offset and raised
    by ``lift - bar start height + lift_margin``; the sender reads the target from its
    one-hot, the receiver from the symbol. Commands are saturated deadbeat steps, so the two
    hands move in lockstep and the squeeze is kept.
    """
    sl_s = _mjx.layout_slices(arena.sender_layout)
    sl_r = _mjx.layout_slices(arena.receiver_layout)
    step_len, rise = _bimanual_motion(arena, lift_margin)
    start = arena.hand_start

    def init(key):
        return {}

    def goal(i, k):
        shift = jnp.concatenate([arena.targets[k], jnp.reshape(rise, (1,))])
        return start[i] + shift

    def act(obs, symbol, memory):
        k_sender = jnp.argmax(obs["left"][sl_s["target"]]).astype(jnp.int32)
        a_l = (goal(0, k_sender) - obs["left"][sl_s["hand_pos"]]) / step_len
        a_r = (goal(1, symbol) - obs["right"][sl_r["hand_pos"]]) / step_len
        return {"left": jnp.clip(a_l, -1, 1), "right": jnp.clip(a_r, -1, 1)}, memory

    return init, act


# ----------------------------------------------------------------------------- bihumanoid


def _bihumanoid_motion(arena, lift_margin: float) -> tuple[float, float, float]:
    """``(step_len, legs_step, legs_goal)``: a base's and the legs' travel in one control step
    at full command, and the leg extension the scripted humanoids hold (``lift +
    lift_margin``, within the legs' range)."""
    cfg = arena.config
    step_len = cfg.base_speed * cfg.substeps * cfg.timestep
    legs_step = cfg.legs_speed * cfg.substeps * cfg.timestep
    return step_len, legs_step, min(cfg.lift + lift_margin, cfg.legs_range[1])


def _informed_bihumanoid(arena, lift_margin: float = 0.05) -> Policy:
    """Both humanoids walk their bases by the target's offset and extend their legs.

    Each base heads for its start position shifted by the target's ``xy`` offset (saturated
    deadbeat velocity commands); the legs extend to ``lift + lift_margin``; the shoulders
    hold still. The sender reads the target from its one-hot, the receiver from the symbol.
    """
    sl_s = _mjx.layout_slices(arena.sender_layout)
    sl_r = _mjx.layout_slices(arena.receiver_layout)
    step_len, legs_step, legs_goal = _bihumanoid_motion(arena, lift_margin)
    start = arena.base_start

    def init(key):
        return {}

    def one(o, sl, i, k):
        a_xy = (start[i] + arena.targets[k] - o[sl["base_xy"]]) / step_len
        a_legs = (legs_goal - o[sl["legs"]]) / legs_step
        return jnp.clip(jnp.concatenate([a_xy, a_legs, jnp.zeros(1)]), -1.0, 1.0)

    def act(obs, symbol, memory):
        k_sender = jnp.argmax(obs["a"][sl_s["target"]]).astype(jnp.int32)
        return {"a": one(obs["a"], sl_s, 0, k_sender), "b": one(obs["b"], sl_r, 1, symbol)}, memory

    return init, act


# ----------------------------------------------------------------------------- followers


#: The follower gain each contact-rich arena gets unless one is named (see ``follower_policy``):
#: on the bi-humanoid the passive follower (1); on the bimanual arena 3, the smallest of the
#: gains tried (0, 1, 3, 10) at which the follower keeps the bar -- ``results/follower.json``
#: reports 0 and 1 beside it.
FOLLOWER_GAIN = {"bimanual": 3.0, "bimanual_pc": 3.0, "bihumanoid": 1.0}


def _follower_bimanual(arena, gain: float, lift_margin: float = 0.03) -> Policy:
    """Informed left hand; the right hand follows its own velocity and lifts.

    The right hand's servo target moves each control step by ``step_len * clip(u)`` with
    ``u_xy = gain * v_xy / hand_speed`` (``v`` its own measured hand velocity) and ``u_z``
    the informed hand's deadbeat lift. A hand servo lags its target, so a hand the bar drags
    moves its own target along the drag; ``gain = 0`` holds the target still in ``xy``.
    """
    cfg = arena.config
    sl_r = _mjx.layout_slices(arena.receiver_layout)
    step_len, rise = _bimanual_motion(arena, lift_margin)
    lift_to = arena.hand_start[1][2] + rise
    init, informed = _informed_bimanual(arena, lift_margin)

    def act(obs, symbol, memory):
        actions, memory = informed(obs, symbol, memory)
        o = obs["right"]
        u_xy = gain * o[sl_r["hand_vel"]][:2] / cfg.hand_speed
        u_z = (lift_to - o[sl_r["hand_pos"]][2]) / step_len
        u = jnp.clip(jnp.concatenate([u_xy, jnp.reshape(u_z, (1,))]), -1.0, 1.0)
        return {"left": actions["left"], "right": u}, memory

    return init, act


def _follower_bihumanoid(arena, gain: float, lift_margin: float = 0.05) -> Policy:
    """Informed humanoid ``a``; humanoid ``b`` commands its own base velocity times ``gain``.

    With velocity servos of equal ``kv`` on both bases and the box rigid between them, the
    servo forces balance at ``kv (v_a - v) + kv (gain v - v) = 0`` (damping ignored), so the
    team's steady speed under a sender command ``v_a`` is ``v_a / (2 - gain)`` for
    ``gain < 2``: ``gain = 1`` makes ``b``'s base servo exert no force (a passive follower),
    ``gain = 0`` makes it resist and halves the speed. Legs extend as the informed team's
    do; the shoulder holds still.
    """
    cfg = arena.config
    sl_r = _mjx.layout_slices(arena.receiver_layout)
    _, legs_step, legs_goal = _bihumanoid_motion(arena, lift_margin)
    init, informed = _informed_bihumanoid(arena, lift_margin)

    def act(obs, symbol, memory):
        actions, memory = informed(obs, symbol, memory)
        o = obs["b"]
        u_xy = gain * o[sl_r["base_vel"]] / cfg.base_speed
        u_legs = (legs_goal - o[sl_r["legs"]]) / legs_step
        u = jnp.clip(jnp.concatenate([u_xy, jnp.reshape(u_legs, (1,)), jnp.zeros(1)]), -1, 1)
        return {"a": actions["a"], "b": u}, memory

    return init, act


def follower_policy(arena: MultiAgentArena, gain: float | None = None) -> Policy:
    """A team without a channel on a contact-rich arena: informed sender, following receiver.

    The receiver ignores the symbol and reads only coordinates that ``partner_blind`` keeps
    (its own velocity and position, the lift it must make), so its success measures what
    the physical coupling alone tells it about the target. ``gain`` scales how strongly it
    moves along its own measured velocity (default :data:`FOLLOWER_GAIN` of the arena).
    """
    name = _arena_name(arena)
    builders = {
        "bimanual": _follower_bimanual,
        "bimanual_pc": _follower_bimanual,
        "bihumanoid": _follower_bihumanoid,
    }
    if name not in builders:
        raise ValueError(f"no follower for arena {name!r}: defined for {sorted(builders)}")
    gain = FOLLOWER_GAIN[name] if gain is None else float(gain)
    if not math.isfinite(gain) or gain < 0:
        raise ValueError(f"follower gain must be finite and >= 0, got {gain}")
    # abs: -0.0 and 0.0 share a cache entry, so both act as 0.0 (+0 commands)
    return _built(builders[name], _ArenaKey(arena), abs(gain))


def listening_policy(
    arena: MultiAgentArena,
    probe: Policy,
    guess: Callable[[jax.Array, jax.Array], jax.Array],
    step: int,
) -> Policy:
    """A team without a channel that reads the target off the contact once, then acts on it.

    For control steps ``t < step`` the team is ``probe`` (an informed sender beside a receiver
    that ignores the symbol, e.g. a follower). At ``t = step`` the receiver turns its own
    observation into a guess ``k = guess(o, symbol)`` (a decoder of the non-message
    coordinates; the symbol is passed only so that a diagnostic oracle can return it) and from
    then on moves as the informed receiver does on ``k``. The receiver then trails the sender
    by ``step`` control steps of saturated motion, so the sender holds still (zero commands)
    for the ``step`` control steps ``step <= t < 2 step`` and the two hands move in lockstep
    again, as the informed team's do. The guess is kept in the policy's memory (a memoryless
    network would have to keep it in its own posture). Defined on the bimanual arenas, whose
    informed team :func:`_informed_bimanual` this extends.
    """
    name = _arena_name(arena)
    if name not in ("bimanual", "bimanual_pc"):
        raise ValueError(f"no listening team for arena {name!r}: defined for bimanual arenas")
    if step < 0:
        raise ValueError(f"the listening step must be >= 0, got {step}")
    init_p, act_p = probe
    init_i, act_i = informed_policy(arena)
    sender, receiver = arena.sender, arena.receiver

    def init(key):
        k_p, k_i = jax.random.split(key)
        return {"probe": init_p(k_p), "informed": init_i(k_i), "t": jnp.int32(0),
                "guess": jnp.int32(0)}  # fmt: skip

    def act(obs, symbol, memory):
        t = memory["t"]
        k = jnp.where(t == step, guess(obs[receiver], symbol), memory["guess"])
        a_p, m_p = act_p(obs, symbol, memory["probe"])
        a_i, m_i = act_i(obs, k, memory["informed"])
        listened = t >= step
        actions = jax.tree_util.tree_map(lambda p, i: jnp.where(listened, i, p), a_p, a_i)
        wait = listened & (t < 2 * step)
        actions = {**actions, sender: jnp.where(wait, 0.0, actions[sender])}
        return actions, {"probe": m_p, "informed": m_i, "t": t + 1, "guess": k}

    return init, act


#: default swing rate of :func:`pivot_policy`, in units of ``step_len / span`` radians per
#: control step (the sender hand's arc speed over a hand step; per-axis saturation lets a
#: diagonal step go up to sqrt 2 further)
PIVOT_SWING = 1.4


def pivot_policy(
    arena: MultiAgentArena, receiver_xy: tuple[float, float], swing: float = PIVOT_SWING
) -> Policy:
    """A team without a channel whose receiver does the same thing in every episode.

    The receiver heads for the fixed point ``R = receiver_xy`` (world ``xy``) raised by the
    informed team's rise, reading only its own hand position, so its commands carry nothing
    of the target. The informed sender, which sees the partner's hand, keeps its own hand one
    grip span ``L`` (the settled start separation) from the receiver's next position, at an
    angle that turns each control step by at most ``swing * step_len / L`` radians toward
    ``theta_k = atan2(c_k - R)``, the direction from ``R`` to target ``k``'s bar centre
    ``c_k``; with the bar centred between the hands its centre then lies on the ray from
    ``R`` to ``c_k``, at ``L / 2`` from ``R``. Target ``k`` is in reach when
    ``| |c_k - R| - L / 2 | <= tolerance`` (the level bar of
    :func:`empirics.analysis.silent_ceiling.reachable`) and the physics keeps the grip
    through the swing, which is what evaluating this team measures.
    """
    name = _arena_name(arena)
    if name not in ("bimanual", "bimanual_pc"):
        raise ValueError(f"no pivot team for arena {name!r}: defined for bimanual arenas")
    point = tuple(float(v) for v in receiver_xy)
    if len(point) != 2 or not all(math.isfinite(v) for v in point):
        raise ValueError(f"the receiver point must be two finite numbers, got {receiver_xy!r}")
    if not math.isfinite(swing) or swing <= 0:
        raise ValueError(f"the swing rate must be finite and > 0, got {swing}")
    return _built(_pivot_bimanual, _ArenaKey(arena), point, float(swing))


def _pivot_bimanual(arena, receiver_xy, swing: float, lift_margin: float = 0.03) -> Policy:
    sl_s = _mjx.layout_slices(arena.sender_layout)
    sl_r = _mjx.layout_slices(arena.receiver_layout)
    step_len, rise = _bimanual_motion(arena, lift_margin)
    start = arena.hand_start
    span = jnp.linalg.norm(start[0] - start[1])
    here = jnp.asarray(receiver_xy, jnp.float32)
    park = jnp.concatenate([here, start[1][2:] + rise])
    centre = arena.targets + arena.bar_start[:2] - here
    heading = jnp.arctan2(centre[:, 1], centre[:, 0])
    turn = swing * step_len / span

    def init(key):
        return {}

    def act(obs, symbol, memory):
        o = obs["left"]
        k = jnp.argmax(o[sl_s["target"]])
        me, other = o[sl_s["hand_pos"]], o[sl_s["partner_hand"]]
        nxt = other + jnp.clip((park - other) / step_len, -1.0, 1.0) * step_len
        d = me[:2] - other[:2]
        now = jnp.arctan2(d[1], d[0])
        gap = jnp.mod(heading[k] - now + jnp.pi, 2 * jnp.pi) - jnp.pi
        angle = now + jnp.clip(gap, -turn, turn)
        arm = span * jnp.stack([jnp.cos(angle), jnp.sin(angle)])
        want = jnp.concatenate([nxt[:2] + arm, nxt[2:]])
        a_l = (want - me) / step_len
        a_r = (park - obs["right"][sl_r["hand_pos"]]) / step_len
        return {"left": jnp.clip(a_l, -1.0, 1.0), "right": jnp.clip(a_r, -1.0, 1.0)}, memory

    return init, act


#: default rise of :func:`tour_policy`'s hands: the fewest control steps of its half-cosine ramp,
#: and the margin (m) above the lift height (the friction grip sags by about 2 cm while carried)
TOUR_RISE_STEPS, TOUR_LIFT_MARGIN = 20, 0.06


def _check_tour(radius: float, rise_steps: int, speed: float) -> None:
    """Refuse a tour whose radius, rise or speed is out of range (one line each)."""
    if not (math.isfinite(radius) and radius > 0):
        raise ValueError(f"the tour radius must be finite and > 0, got {radius}")
    if rise_steps < 1:
        raise ValueError(f"rise_steps must be >= 1, got {rise_steps}")
    if not 0 <= speed <= 1:
        raise ValueError(f"the tour speed must be in [0, 1], got {speed}")


def tour_path(
    arena: MultiAgentArena,
    radius: float,
    rise_steps: int = TOUR_RISE_STEPS,
    lift_margin: float = TOUR_LIFT_MARGIN,
    speed: float = 1.0,
) -> np.ndarray:
    """``float64[horizon + 1, 3]``: the shift of the start grip that :func:`tour_policy`'s
    hands track at each control step (the bar centre's planned displacement).

    In ``xy`` the path leaves the start along a half circle of radius ``r / 2`` that meets
    the circle of radius ``r = radius`` about the start tangentially at the first target's
    bearing ``phi_0`` (so the heading never jumps), then runs counter-clockwise along that
    circle past every target's bearing and half a radian on. A target at distance ``rho``
    from the start is passed at ``|rho - r|``, within the tolerance when ``r`` is chosen so.
    Along the path each step advances ``speed * step_len / max(|h_x|, |h_y|)`` for the local
    heading ``h``: at ``speed = 1`` the farthest per-axis-clipped commands move a hand, so the
    commands can follow it; ``speed = 0`` lifts the bar and holds it still.
    The heading turns smoothly because a jump in velocity along the bar's axis sheds the
    friction grip (a polygon through the targets drops the bar at its first corner). In
    ``z`` the hands rise by ``lift - bar start + lift_margin`` along a half-cosine ramp of
    ``rise_steps`` steps, or as many more as keep its steepest step within ``step_len``; the
    gentle start keeps the initial sag of the grip small. Steps are clipped to ``step_len``
    per axis against rounding.

    >>> from empirics import arenas
    >>> env = arenas.load("bimanual_pc")
    >>> p = tour_path(env, 0.17)
    >>> p.shape, bool(np.all(np.abs(np.diff(p, axis=0)) <= 0.01 + 1e-12))
    ((121, 3), True)
    """
    _check_tour(radius, rise_steps, speed)
    step_len, rise = _bimanual_motion(arena, lift_margin)
    step_len, rise = float(step_len), float(rise)
    targets = np.asarray(arena.targets, np.float64)
    bearing = np.arctan2(targets[:, 1], targets[:, 0])
    first = float(bearing[0])
    span = float(np.max(np.mod(bearing - first, 2 * np.pi)))  # counter-clockwise to the last

    def ring(a):
        return np.stack([np.cos(a), np.sin(a)], -1)

    entry = (
        0.5
        * radius
        * (ring(np.array(first)) + ring(np.linspace(first + np.pi, first + 2 * np.pi, 2001)))
    )
    loop = radius * ring(np.linspace(first, first + span + 0.5, 8001))
    curve = np.concatenate([entry, loop[1:]])
    seg = np.linalg.norm(np.diff(curve, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    # the ramp's steepest step, rise * pi / (2 n), is at most one full command
    n_rise = max(rise_steps, math.ceil(math.pi * rise / (2 * step_len)))
    out, s = [np.zeros(3)], 0.0
    for t in range(1, arena.horizon + 1):
        i = min(int(np.searchsorted(arc, s, side="right")) - 1, len(seg) - 1)
        h = (curve[i + 1] - curve[i]) / seg[i]
        s = min(s + speed * step_len / max(abs(h[0]), abs(h[1])), float(arc[-1]))
        z = rise * (0.5 - 0.5 * math.cos(math.pi * min(t, n_rise) / n_rise))
        out.append(np.array([np.interp(s, arc, curve[:, 0]), np.interp(s, arc, curve[:, 1]), z]))
    path = np.array(out)
    step = np.clip(np.diff(path, axis=0), -step_len, step_len)
    return np.concatenate([path[:1], np.cumsum(step, axis=0)])


def tour_policy(
    arena: MultiAgentArena,
    radius: float,
    rise_steps: int = TOUR_RISE_STEPS,
    lift_margin: float = TOUR_LIFT_MARGIN,
    speed: float = 1.0,
) -> Policy:
    """A team that reads nothing of the target: each hand tracks its start position shifted
    by :func:`tour_path` at the next step, from its own hand position and the clock
    (``step / horizon``) of its own observation, so the sender ignores its one-hot and the
    receiver the symbol. Each agent's action is a memoryless function of two parts of its own
    observation, which the learners' memoryless networks read too: the tour lies in their
    policy class. Both hands command the same shift, so they move in lockstep and keep the
    squeeze. The team succeeds on a target where the carried bar passes it above the lift
    height before the grip gives way or the horizon ends (what evaluating the team
    measures)."""
    name = _arena_name(arena)
    if name not in ("bimanual", "bimanual_pc"):
        raise ValueError(f"no tour team for arena {name!r}: defined for bimanual arenas")
    _check_tour(radius, rise_steps, speed)
    return _built(
        _tour_bimanual,
        _ArenaKey(arena),
        float(radius),
        int(rise_steps),
        float(lift_margin),
        float(speed),
    )


def _tour_bimanual(
    arena, radius: float, rise_steps: int, lift_margin: float, speed: float
) -> Policy:
    sl_s = _mjx.layout_slices(arena.sender_layout)
    sl_r = _mjx.layout_slices(arena.receiver_layout)
    step_len, _ = _bimanual_motion(arena, lift_margin)
    path = jnp.asarray(tour_path(arena, radius, rise_steps, lift_margin, speed), jnp.float32)
    start = arena.hand_start
    last, horizon = path.shape[0] - 1, arena.horizon

    def init(key):
        return {}

    def ahead(clock):  # the path's next point, from the observed clock ``step / horizon``
        step = jnp.round(clock[0] * horizon).astype(jnp.int32)
        return path[jnp.clip(step + 1, 0, last)]

    def act(obs, symbol, memory):
        o_l, o_r = obs["left"], obs["right"]
        a_l = (start[0] + ahead(o_l[sl_s["clock"]]) - o_l[sl_s["hand_pos"]]) / step_len
        a_r = (start[1] + ahead(o_r[sl_r["clock"]]) - o_r[sl_r["hand_pos"]]) / step_len
        return {"left": jnp.clip(a_l, -1.0, 1.0), "right": jnp.clip(a_r, -1.0, 1.0)}, memory

    return init, act


# ----------------------------------------------------------------------------- registry


def informed_policy(arena: MultiAgentArena) -> Policy:
    """The informed scripted team of ``arena`` (the receiver acts on the symbol)."""
    name = _arena_name(arena)
    builders = {
        "uav_ugv": _informed_uav_ugv,
        "bimanual": _informed_bimanual,
        "bimanual_pc": _informed_bimanual,
        "bihumanoid": _informed_bihumanoid,
        "uav_ugv_balanced": _informed_uav_ugv_balanced,
    }
    if name not in builders:
        raise ValueError(f"no informed scripted policy for arena {name!r}")
    return _built(builders[name], _ArenaKey(arena))


# ----------------------------------------------------------------------------- evaluation


#: Episodes per batched program in :func:`evaluate`. A 256-wide bi-humanoid batch hangs in
#: XLA's CPU runtime (jax 0.10.2, 2 cores: every thread parked on a futex once compiled),
#: while 128-wide batches run; the chunking leaves each episode's key, hence its outcome, as is.
EVAL_CHUNK = 128


def per_target(success: Any, target: Any) -> tuple[tuple[int, float, int], ...]:
    """``(target, success rate, episodes)`` for each target index present in ``target``, from
    :func:`evaluate`'s per-episode ``success`` and ``target``.

    >>> import numpy as np
    >>> per_target(np.array([True, False, True]), np.array([2, 0, 2]))
    ((0, 0.0, 1), (2, 1.0, 2))
    """
    hits, target = np.asarray(success), np.asarray(target)
    return tuple(
        (int(t), float(hits[target == t].mean()), int(np.sum(target == t)))
        for t in np.unique(target)
    )


def evaluate(
    arena: MultiAgentArena,
    policy: Policy,
    key: jax.Array,
    episodes: int,
    chunk: int = EVAL_CHUNK,
) -> dict[str, jax.Array]:
    """Run ``episodes`` first episodes of a scripted team; per-episode outcomes.

    Each episode is rolled for exactly ``arena.horizon`` control steps; outcomes are frozen
    at the episode's first ``done`` (later steps belong to the auto-reset episode). The
    symbol handed to the policy is :func:`engineered_symbol` of the sender's observation.
    A Python loop over one jitted batched tick keeps compilation small (it is the arena's
    ``step`` once, not a scanned horizon), built once per arena and policy
    (:func:`_programs`). Episodes run ``chunk`` at a time (the last chunk
    padded to the same shape, so the tick compiles once); each keeps its own key, so the
    outcomes do not depend on ``chunk``. Returns ``success``
    (bool[episodes]), ``return`` (float32[episodes]), ``length`` (int32[episodes]), ``drop``
    (bool[episodes]), ``reached`` (int32[episodes], from the policy memory where it keeps
    that count, else 0) and ``target`` (int32[episodes], the episode's hidden target index,
    so that outcomes can be split by target).
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    start_b, tick_b = _programs(_ArenaKey(arena), tuple(policy))
    keys = jax.random.split(key, episodes)
    batch = min(chunk, episodes)
    parts = []
    for lo in range(0, episodes, batch):
        # A short last chunk is padded with copies of its last key and trimmed afterwards,
        # so every chunk has one shape and the tick compiles once.
        idx = jnp.minimum(jnp.arange(lo, lo + batch), episodes - 1)
        carry = start_b(keys[idx])
        for _ in range(arena.horizon):
            carry = tick_b(*carry)
        parts.append({k: v[: episodes - lo] for k, v in carry[-1].items()})
    out = {k: jnp.concatenate([p[k] for p in parts]) for k in parts[0]}
    out.pop("ended")
    return out


@functools.lru_cache(maxsize=PROGRAM_CACHE_SIZE)
def _programs(key: _ArenaKey, policy: Policy) -> tuple[Callable, Callable]:
    """:func:`evaluate`'s jitted batched ``start(keys)`` and ``tick(*carry)`` for one arena and
    policy. Everything per call (keys, hence targets and states) is an argument; ``jax.jit``
    compiles once per batch shape and keeps it with the program."""
    arena = key.arena
    init, act = policy

    def start(k):
        k_env, k_pol = jax.random.split(k)
        state = arena.reset(k_env)
        out = {
            "ended": jnp.zeros((), bool),
            "success": jnp.zeros((), bool),
            "drop": jnp.zeros((), bool),
            "return": jnp.zeros((), jnp.float32),
            "length": jnp.zeros((), jnp.int32),
            "reached": jnp.zeros((), jnp.int32),
            "target": jnp.asarray(state.info["hidden"], jnp.int32),
        }
        return state, init(k_pol), engineered_symbol(arena, state.obs[arena.sender]), out

    def tick(state, memory, symbol, out):
        actions, memory = act(state.obs, symbol, memory)
        nxt = arena.step(state, actions)
        live = ~out["ended"]
        out = {
            "ended": out["ended"] | nxt.done,
            "success": jnp.where(live, nxt.metrics["success"] > 0.5, out["success"]),
            "drop": jnp.where(live, nxt.metrics.get("drop", 0.0) > 0.5, out["drop"]),
            "return": out["return"] + jnp.where(live, nxt.reward[arena.receiver], 0.0),
            "length": out["length"] + live.astype(jnp.int32),
            "reached": jnp.where(live, memory.get("reached", jnp.int32(0)), out["reached"]),
            "target": out["target"],
        }
        return nxt, memory, symbol, out

    return jax.jit(jax.vmap(start)), jax.jit(jax.vmap(tick))


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion.

    >>> lo, hi = wilson_interval(0, 10)
    >>> (round(lo, 4), round(hi, 4))
    (0.0, 0.2775)
    """
    if n < 1 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n and n >= 1, got {successes}, {n}")
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def summarize(out: dict[str, jax.Array]) -> dict[str, Any]:
    """``{"success", "ci95", "second_sector", "episodes", "mean_return"}`` of :func:`evaluate`.

    ``ci95`` is the Wilson 95% interval of the success rate; ``second_sector`` the fraction
    of episodes whose policy memory counted at least two sectors reached (0 for policies
    that keep no such count).
    """
    import numpy as np

    success = np.asarray(out["success"])
    n = int(success.size)
    k = int(success.sum())
    lo, hi = wilson_interval(k, n)
    return {
        "success": k / n,
        "ci95": [lo, hi],
        "second_sector": float(np.mean(np.asarray(out["reached"]) >= 2)),
        "episodes": n,
        "mean_return": float(np.mean(np.asarray(out["return"]))),
    }
