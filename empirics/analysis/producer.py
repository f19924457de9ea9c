r"""The rollout producer: trained per-seed parameters -> self-play rollouts and cross-play.

:class:`CheckpointProducer` implements :class:`empirics.analysis.rollouts.RolloutProducer`
from the per-seed final parameters a :class:`empirics.ppo.session.TrainSession` writes
(``final_seed<N>.npz`` for both agents, ``channel_seed<N>.npz`` for the channel), or from a
batched :class:`empirics.ppo.train.RunnerState`, or from a plain ``{seed: params}`` mapping.

Greedy rollouts
---------------
Every rollout is the trainer's held-out evaluation (:meth:`empirics.ppo.train.Trainer.
evaluate_one`): actions are the policy means, the channel runs in evaluation mode (hard
messages), one episode per environment, and an episode's success is its latched success flag
when it ends. One episode is a ``lax.scan`` over the horizon; episodes are ``vmap``-ped,
pairs of seeds are ``vmap``-ped on top (:meth:`CheckpointProducer.crossplay_pairs`), and the
whole program is jitted once per shape, with the parameters as arguments (one compilation
serves every seed and every pair).

At control step :math:`t` of an episode the sender's head :math:`h_t` goes through its own
channel, giving the symbol :math:`k_t` (the argmax / nearest codeword / hard bits the channel
transmits: ``ChannelOutput.symbol``) and the message vector :math:`m_t`.

* self-play: the receiver reads :math:`m_t` exactly as in training and evaluation;
* cross-play (sender seed :math:`i`, receiver seed :math:`j`, relabeling ``perms``): the
  receiver reads the message *its own* channel would emit for the symbol
  :math:`k'_t = \text{perms}[c_t, k_t]` (:func:`symbol_message`: codeword :math:`k'` of
  receiver ``j``'s codebook for VQ channels, the one-hot of :math:`k'` for categorical and
  RIAL-style channels, its binary digits for DRU channels), where :math:`c_t` is the context
  cell of step :math:`t`. With :math:`i = j` and the identity this is self-play again.

Held-out episodes
-----------------
Episodes come from ``PRNGKey(episode_seed)`` (default :data:`EPISODE_SEED`), never from a
training seed's key: stream ``"fit"`` (``fold_in(., 0)``) for :meth:`selfplay`, stream
``"eval"`` (``fold_in(., 1)``) for :meth:`crossplay`, so alignments fitted on self-play are
scored on other episodes, and every seed and every pair meets the same episodes of a
stream. Within a stream the keys are laid out as in ``Trainer.evaluate_one``
(:func:`episode_keys`), so ``selfplay(seed, n, key=<that seed's eval_key>)`` reproduces the
trainer's own greedy evaluation.

Context cells
-------------
An arena that defines its own common context (``arena.context_cell(state)`` and
``arena.n_contexts``, as ``uav_ugv_balanced`` does with the UGV's heading) gets those cells
(:func:`arena_cell`); every other arena gets time cells
(:func:`theory.protocol.time_contexts`): by default ``n_cells = 4`` equal cells of
the horizon, edges ``round(q H / 4)`` for ``q = 1, 2, 3`` (``[40, 80, 120]`` for ``H = 160``);
``edges`` may be given instead. The cell is computed inside the program (it indexes
``perms``) and recomputed on the host with :func:`theory.protocol.time_contexts` for the
returned rollouts; the two agree by construction and the tests check it.

Candidate features (``uav_ugv``, ``uav_ugv_balanced``)
------------------------------------------------------
Per sender decision step, from the state *before* the step (what the sender sees when it
speaks), with :math:`p` = UGV position ``qpos[0:2]``, :math:`v` = UGV velocity ``qvel[0:2]``,
:math:`g` = the goal ``info["goal"]`` and :math:`d = g - p`:

* ``range`` :math:`= \lVert d \rVert` (metres);
* heading :math:`\psi = \operatorname{atan2}(v_y, v_x)` when :math:`\lVert v\rVert >`
  ``min_speed`` (the UGV is holonomic, so its direction of travel is the only heading it
  has), else :math:`\psi = 0` (the world :math:`x` axis: at rest, e.g. at step 0, the bearing
  is the goal's world direction);
* ``bearing`` :math:`= \operatorname{wrap}(\operatorname{atan2}(d_y, d_x) - \psi)` in
  :math:`[-\pi, \pi)`; positive = the goal lies counter-clockwise of the heading (a left turn);
* ``aligned`` :math:`= [\lVert v\rVert > \text{min\_speed}] \cdot
  [|\text{bearing}| \le \text{align\_tol}]` (moving, and pointed at the goal within
  ``align_tol``, default :math:`\pi/8`).

:mod:`empirics.analysis.semantics` buckets these (bearing into quarter turns, turn sign,
range at pooled quartiles) and derives ``sector`` from the hidden variable and ``elapsed``
from the step. The toy arena (``empirics.arenas.toy``) keeps no velocity, so its heading
is always the world axis and ``aligned`` is 0; other arenas get no features (semantics then
has ``sector`` and ``elapsed`` only).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from empirics.analysis.rollouts import (
    SelfPlayRollouts,
    crossplay_path,
    save_crossplay,
    save_selfplay,
    selfplay_dir,
)
from empirics.arenas.base import MESSAGE_SLOTS, MultiAgentArena, State
from empirics.channels.ae_grounding import AEGrounding
from empirics.channels.base import Channel, ChannelContext, pad_slots
from empirics.channels.dru import DRU
from empirics.channels.gumbel import GumbelST
from empirics.channels.reference import Engineered, Silence
from empirics.channels.rial import RIAL
from empirics.channels.vq import VQ
from empirics.ppo import checkpoint
from empirics.ppo.train import RunnerState, TrainConfig, Trainer
from theory.protocol import time_contexts

__all__ = [
    "EPISODE_SEED",
    "STREAMS",
    "FeatureConfig",
    "Trace",
    "arena_cell",
    "CheckpointProducer",
    "default_edges",
    "episode_keys",
    "stream_key",
    "symbol_message",
    "planar_features",
    "run_and_save",
    "feature_extractor",
    "greedy_episode",
    "time_cell",
    "validate_perms",
]

#: root of every held-out episode key (no training key derives from it)
EPISODE_SEED = 1_000_003

#: key streams: ``fold_in(PRNGKey(episode_seed), index)``
STREAMS: dict[str, int] = {"fit": 0, "eval": 1}


def default_edges(horizon: int, n_cells: int = 4) -> tuple[int, ...]:
    """Edges of ``n_cells`` equal time cells of ``horizon`` steps.

    >>> default_edges(160), default_edges(16), default_edges(160, 1)
    ((40, 80, 120), (4, 8, 12), ())
    """
    if int(n_cells) < 1:
        raise ValueError(f"n_cells must be >= 1, got {n_cells}")
    if int(n_cells) > int(horizon):
        raise ValueError(f"cannot cut a horizon of {horizon} steps into {n_cells} time cells")
    return tuple(int(round(q * horizon / n_cells)) for q in range(1, int(n_cells)))


def stream_key(episode_seed: int, stream: str) -> jax.Array:
    """The root key of a named episode stream (:data:`STREAMS`)."""
    if stream not in STREAMS:
        raise ValueError(f"unknown episode stream {stream!r}; known: {sorted(STREAMS)}")
    return jax.random.fold_in(jax.random.PRNGKey(int(episode_seed)), STREAMS[stream])


def episode_keys(key: jax.Array, episodes: int, horizon: int) -> tuple[jax.Array, jax.Array]:
    """``(reset_keys[E], chan_keys[H, E])`` laid out as in ``Trainer.evaluate_one``.

    ``k_reset, k_loop = split(key)``; episode ``e`` resets from ``split(k_reset, E)[e]``;
    at step ``t`` its channel key is ``split(split(split(k_loop, H + 1)[t], 3)[2], E)[e]``.
    """
    k_reset, k_loop = jax.random.split(key)
    reset = jax.random.split(k_reset, episodes)
    loop = jax.random.split(k_loop, horizon + 1)[:horizon]
    chan = jax.vmap(lambda k: jax.random.split(jax.random.split(k, 3)[2], episodes))(loop)
    return reset, chan


def validate_perms(perms: Any, n_contexts: int, n_messages: int) -> np.ndarray:
    """``perms`` as an int array ``[n_contexts, n_messages]`` whose rows are permutations."""
    p = np.asarray(perms)
    if p.shape != (n_contexts, n_messages):
        raise ValueError(
            f"perms must have shape (n_contexts, n_messages) = {(n_contexts, n_messages)}, "
            f"got {p.shape}"
        )
    if p.size and not np.issubdtype(p.dtype, np.integer):
        raise TypeError(f"perms must hold integers, got dtype {p.dtype}")
    want = np.arange(n_messages)
    for c, row in enumerate(p):
        if not np.array_equal(np.sort(row), want):
            raise ValueError(
                f"perms row {c} ({row.tolist()}) is not a permutation of 0..{n_messages - 1}"
            )
    return p.astype(np.int32)


# ---------------------------------------------------------------------------------- channels
def symbol_message(channel: Channel, params: Any, symbol: jax.Array) -> jax.Array:
    """The message vector ``float32[MESSAGE_SLOTS]`` ``channel`` sends for ``symbol`` in
    evaluation mode (what its receiver was trained to read).

    VQ channels (``vq_*``, ``ib_vq``): codeword ``symbol`` of the codebook; DRU channels:
    the binary digits of ``symbol``, least significant first; categorical and RIAL-style
    channels (``cat_k4``, ``rial``, ``eccles``, ``ae_grounding``, ``engineered``): the
    one-hot of ``symbol``; silence: zeros. The oracle has no symbols and is refused.
    """
    symbol = jnp.asarray(symbol, jnp.int32)
    if isinstance(channel, VQ):
        return pad_slots(params["codebook"][symbol].astype(jnp.float32))
    if isinstance(channel, DRU):
        bits = (symbol >> jnp.arange(channel.units)) & 1
        return pad_slots(bits.astype(jnp.float32))
    if isinstance(channel, Silence):
        return jnp.zeros(MESSAGE_SLOTS, jnp.float32)
    if isinstance(channel, RIAL | GumbelST | AEGrounding | Engineered):
        return pad_slots(jax.nn.one_hot(symbol, channel.alphabet, dtype=jnp.float32))
    raise TypeError(
        f"channel {channel.name!r} ({type(channel).__name__}) has no symbol -> message map"
    )


# ---------------------------------------------------------------------------------- features
@dataclasses.dataclass(frozen=True)
class FeatureConfig:
    """Thresholds of the candidate features (see the module docstring)."""

    min_speed: float = 0.05
    align_tol: float = math.pi / 8

    def __post_init__(self):
        if not self.min_speed >= 0:
            raise ValueError(f"min_speed must be >= 0, got {self.min_speed}")
        if not 0 < self.align_tol <= math.pi:
            raise ValueError(f"align_tol must lie in (0, pi], got {self.align_tol}")


def planar_features(
    pos: jax.Array, vel: jax.Array, goal: jax.Array, cfg: FeatureConfig
) -> dict[str, jax.Array]:
    """``{"bearing", "range", "aligned"}`` of a planar vehicle (module docstring).

    >>> import jax.numpy as jnp
    >>> f = planar_features(jnp.zeros(2), jnp.array([1.0, 0.0]), jnp.array([0.0, 2.0]),
    ...                     FeatureConfig())
    >>> round(float(f["bearing"]), 4), float(f["range"]), float(f["aligned"])
    (1.5708, 2.0, 0.0)
    """
    d = goal - pos
    speed = jnp.linalg.norm(vel)
    moving = speed > cfg.min_speed
    heading = jnp.where(moving, jnp.arctan2(vel[1], vel[0]), 0.0)
    raw = jnp.arctan2(d[1], d[0]) - heading
    bearing = jnp.mod(raw + jnp.pi, 2 * jnp.pi) - jnp.pi
    aligned = moving & (jnp.abs(bearing) <= cfg.align_tol)
    return {
        "bearing": bearing.astype(jnp.float32),
        "range": jnp.linalg.norm(d).astype(jnp.float32),
        "aligned": aligned.astype(jnp.float32),
    }


def feature_extractor(
    arena: MultiAgentArena, cfg: FeatureConfig | None = None
) -> Callable[[State], dict[str, jax.Array]] | None:
    """The per-state feature function of ``arena``, or None where its state has no
    vehicle/goal geometry (then rollouts carry no features)."""
    cfg = cfg or FeatureConfig()
    # bearing, range and alignment are invariant under turning the frame, so the balanced
    # variant's world-frame state gives its body-frame features too
    if getattr(arena, "registry_name", None) in ("uav_ugv", "uav_ugv_balanced"):

        def uav_ugv(state: State) -> dict[str, jax.Array]:
            data = state.pipeline_state
            return planar_features(data.qpos[0:2], data.qvel[0:2], state.info["goal"], cfg)

        return uav_ugv
    from empirics.arenas.toy import ToySignalling

    if isinstance(arena, ToySignalling):

        def toy(state: State) -> dict[str, jax.Array]:
            pos = state.pipeline_state
            goal = arena.goal(state.info["hidden"])
            return planar_features(pos, jnp.zeros_like(pos), goal, cfg)

        return toy
    return None


# ---------------------------------------------------------------------------------- rollouts
@struct.dataclass
class Trace:
    """One batch of greedy episodes; per-step fields ``[..., E, H]``, per-episode ``[..., E]``.

    ``live[e, t]``: step ``t`` is a decision step of episode ``e`` (before it ended);
    ``step``, ``context``, ``private``: control step, time cell, hidden variable;
    ``symbol``: what the sender's channel transmitted; ``delivered``: the symbol the receiver
    read (``perms[context, symbol]`` in cross-play, ``symbol`` in self-play); ``action_r``:
    the receiver's greedy action ``[..., E, H, A]``; ``features``: name -> ``[..., E, H]``;
    ``success``, ``ret``, ``finished``: the episode's outcome, receiver return, and whether it
    ended within the horizon.
    """

    live: jax.Array
    step: jax.Array
    context: jax.Array
    private: jax.Array
    symbol: jax.Array
    delivered: jax.Array
    action_r: jax.Array
    features: dict[str, jax.Array]
    success: jax.Array
    ret: jax.Array
    finished: jax.Array


def _seed_params(tree: Any) -> Any:
    return jax.tree.map(jnp.asarray, tree)


def time_cell(step: jax.Array, edges: Sequence[int]) -> jax.Array:
    """In-program :func:`theory.protocol.time_contexts`: ``#{i : edges[i] <= step}``."""
    e = jnp.asarray(edges, jnp.int32)
    return jnp.searchsorted(e, step, side="right").astype(jnp.int32)


def arena_cell(arena: MultiAgentArena, state: State, step: jax.Array, edges) -> jax.Array:
    """The context cell of a step: the arena's own common context where it defines one
    (``arena.context_cell(state)``, e.g. ``uav_ugv_balanced``'s heading), else the time cell."""
    if hasattr(arena, "context_cell"):
        return arena.context_cell(state).astype(jnp.int32)
    return time_cell(step, edges)


def greedy_episode(
    trainer: Trainer,
    edges: Sequence[int],
    features: Callable[[State], dict[str, jax.Array]] | None,
    sender: Any,
    receiver: Any,
    perms: jax.Array,
    reset_key: jax.Array,
    chan_keys: jax.Array,
    relabel: bool,
) -> Trace:
    """One greedy episode (pure): ``sender``'s agents and channel speak, ``receiver``'s
    receiver acts; ``relabel`` switches from self-play delivery (the sender channel's own
    message) to cross-play delivery (``symbol_message(receiver channel, perms[cell, k])``).

    ``sender``/``receiver`` are whole per-seed parameter trees; ``chan_keys`` ``[H]``.
    """
    a, nets, ch = trainer.arena, trainer.nets, trainer.channel

    def body(carry, k_ch):
        st, finished, success, ret = carry
        obs_s = st.obs[a.sender]
        ctx = ChannelContext(
            scripted_symbol=a.scripted_symbol(st).astype(jnp.int32),
            oracle=a.oracle_features(st).astype(jnp.float32),
            sender_obs=obs_s,
        )
        mean_s, _, head = nets.actor_s.apply(sender["sender"]["actor"], obs_s)
        out = ch.encode(sender["channel"], head, ctx, k_ch, False)
        t = st.info["step"]
        cell = arena_cell(a, st, t, edges)
        if relabel:
            delivered = perms[cell, out.symbol]
            message = symbol_message(ch, receiver["channel"], delivered)
        else:
            delivered, message = out.symbol, out.message
        obs_r = a.write_message(st.obs[a.receiver], message)
        mean_r, _, _ = nets.actor_r.apply(receiver["receiver"]["actor"], obs_r)
        nxt = a.step(st, {a.sender: mean_s, a.receiver: mean_r})
        live = ~finished
        ret = ret + jnp.where(live, nxt.reward[a.receiver], 0.0)
        ends = live & nxt.done
        success = success | (ends & (nxt.metrics["success"] > 0.5))
        feats = features(st) if features is not None else {}
        rec = (live, t, cell, st.info["hidden"], out.symbol, delivered, mean_r, feats)
        return (nxt, finished | nxt.done, success, ret), rec

    st0 = a.reset(reset_key)
    false = jnp.zeros((), jnp.bool_)
    init = (st0, false, false, jnp.zeros((), jnp.float32))
    (_, finished, success, ret), rec = jax.lax.scan(body, init, chan_keys)
    live, t, cell, hidden, symbol, delivered, act_r, feats = rec
    return Trace(
        live=live,
        step=t.astype(jnp.int32),
        context=cell,
        private=hidden.astype(jnp.int32),
        symbol=symbol.astype(jnp.int32),
        delivered=delivered.astype(jnp.int32),
        action_r=act_r,
        features=feats,
        success=success,
        ret=ret,
        finished=finished,
    )


@functools.lru_cache(maxsize=16)
def _program(
    config: TrainConfig, edges: tuple[int, ...], features: FeatureConfig | None, relabel: bool
) -> Callable:
    """``jit(vmap_pairs(vmap_episodes(greedy_episode)))``, one per configuration:
    ``(S[P], R[P], perms[P, C, K], reset[E], chan[H, E]) -> Trace[P, E, ...]``."""
    trainer = Trainer.for_config(config)
    feat = None if features is None else feature_extractor(trainer.arena, features)

    def batch(sender, receiver, perms, reset_keys, chan_keys):
        def one(rk, ck):
            return greedy_episode(trainer, edges, feat, sender, receiver, perms, rk, ck, relabel)

        return jax.vmap(one, in_axes=(0, 1))(reset_keys, chan_keys)

    return jax.jit(jax.vmap(batch, in_axes=(0, 0, 0, None, None)))


class CheckpointProducer:
    """:class:`~empirics.analysis.rollouts.RolloutProducer` over per-seed parameters.

    Parameters
    ----------
    config
        The training configuration the parameters belong to (arena, channel, networks).
    params
        ``{seed: {"sender": ..., "receiver": ..., "channel": ...}}``, each the tree of
        ``Trainer.init_params`` without a seed axis.
    n_cells, edges
        Time cells: ``n_cells`` equal cells of the horizon, or explicit ``edges``.
    episode_seed
        Root of the held-out episode keys (module docstring).
    features
        Thresholds of the candidate features; ``None`` turns features off.
    n_private
        Values of the hidden variable (default: the arena configuration's ``n_targets``, else 4).
    """

    def __init__(
        self,
        config: TrainConfig,
        params: Mapping[int, Any],
        *,
        n_cells: int = 4,
        edges: Sequence[int] | None = None,
        episode_seed: int = EPISODE_SEED,
        features: FeatureConfig | None = FeatureConfig(),
        n_private: int | None = None,
    ):
        if not params:
            raise ValueError("params must hold at least one seed")
        self.config = config
        self.trainer = Trainer.for_config(config)
        self.arena = self.trainer.arena
        self.channel = self.trainer.channel
        if self.channel.alphabet is None:
            raise ValueError(
                f"channel {self.channel.name!r} sends no discrete symbols; it has no code to "
                "roll out or relabel"
            )
        self.n_messages = int(self.channel.alphabet)
        self.horizon = int(self.arena.horizon)
        self.edges = tuple(
            int(e) for e in (edges if edges is not None else default_edges(self.horizon, n_cells))
        )
        time_contexts(np.zeros(0, np.int64), self.edges)  # validates the edges
        #: whether the context cells are the arena's own (``context_cell``), not time cells
        self.arena_contexts = hasattr(self.arena, "context_cell")
        self.n_contexts = int(self.arena.n_contexts) if self.arena_contexts else len(self.edges) + 1
        self.n_private = int(
            n_private if n_private is not None else getattr(self.arena.config, "n_targets", 4)
        )
        self.episode_seed = int(episode_seed)
        self._feature_cfg = features
        self.params = {int(s): _seed_params(p) for s, p in params.items()}

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_state(
        cls, config: TrainConfig, state: RunnerState, seeds: Sequence[int], **kw: Any
    ) -> CheckpointProducer:
        """From a batched training state (leading seed axis, in the order of ``seeds``)."""
        n = int(np.asarray(state.update).reshape(-1).shape[0])
        if n != len(seeds):
            raise ValueError(f"the state holds {n} seeds, {len(seeds)} seeds were named")
        params = {
            int(s): jax.tree.map(lambda x, i=i: x[i], state.params) for i, s in enumerate(seeds)
        }
        return cls(config, params, **kw)

    @classmethod
    def from_run_dir(
        cls, config: TrainConfig, run_dir: Path, seeds: Sequence[int], **kw: Any
    ) -> CheckpointProducer:
        """From a finished session's ``final_seed<N>.npz`` and ``channel_seed<N>.npz``."""
        run_dir = Path(run_dir)
        template = Trainer.for_config(config).init_params(jax.random.PRNGKey(0))
        agents_t = {"sender": template["sender"], "receiver": template["receiver"]}
        params = {}
        for s in seeds:
            final = run_dir / f"final_seed{int(s)}.npz"
            chan = run_dir / f"channel_seed{int(s)}.npz"
            for path in (final, chan):
                if not path.exists():
                    raise FileNotFoundError(f"no checkpoint {path} for seed {s}")
            agents, _ = checkpoint.load(final, agents_t, fill_missing=True)  # actors only
            channel, _ = checkpoint.load(chan, template["channel"])
            params[int(s)] = {**agents, "channel": channel}
        return cls(config, params, **kw)

    @property
    def seeds(self) -> tuple[int, ...]:
        return tuple(sorted(self.params))

    # ------------------------------------------------------------------ the program
    def _program(self, relabel: bool) -> Callable:
        return _program(self.config, self.edges, self._feature_cfg, bool(relabel))

    def _stack(self, seeds: Sequence[int]) -> Any:
        for s in seeds:
            if int(s) not in self.params:
                raise KeyError(f"no parameters for seed {s}; have {self.seeds}")
        return jax.tree.map(lambda *xs: jnp.stack(xs), *[self.params[int(s)] for s in seeds])

    def _keys(self, episodes: int, stream: str, key: jax.Array | None):
        if int(episodes) < 1:
            raise ValueError(f"episodes must be >= 1, got {episodes}")
        root = stream_key(self.episode_seed, stream) if key is None else key
        return episode_keys(root, int(episodes), self.horizon)

    def trace(
        self,
        senders: Sequence[int],
        receivers: Sequence[int],
        perms: np.ndarray | None,
        episodes: int,
        *,
        stream: str = "eval",
        key: jax.Array | None = None,
    ) -> Trace:
        """Raw traces of ``P`` (sender, receiver) pairs on the same ``episodes`` episodes.

        ``perms`` (``[P, C, K]``) relabels the sender's symbol before the receiver reads it
        (cross-play path); ``None`` lets each receiver read its sender's own channel output
        (self-play path: use with ``senders == receivers``). ``key`` overrides the stream.
        """
        senders, receivers = [int(s) for s in senders], [int(s) for s in receivers]
        if len(senders) != len(receivers) or not senders:
            raise ValueError("senders and receivers must be equal-length, non-empty")
        reset, chan = self._keys(episodes, stream, key)
        relabel = perms is not None
        if relabel:
            p = np.asarray(perms)
            if p.ndim != 3 or p.shape[0] != len(senders):
                raise ValueError(f"perms must be [P, C, K] with P = {len(senders)}, got {p.shape}")
            p = np.stack([validate_perms(x, self.n_contexts, self.n_messages) for x in p])
        else:
            p = np.zeros((len(senders), self.n_contexts, self.n_messages), np.int32)
        out = self._program(relabel)(
            self._stack(senders), self._stack(receivers), jnp.asarray(p), reset, chan
        )
        out = jax.device_get(out)
        if not np.all(out.finished):
            raise RuntimeError(
                f"{int(np.sum(~np.asarray(out.finished)))} episodes did not end within the "
                f"horizon of {self.horizon} steps"
            )
        return out

    # ------------------------------------------------------------------ the interface
    def selfplay(
        self, seed: int, episodes: int, *, stream: str = "fit", key: jax.Array | None = None
    ) -> SelfPlayRollouts:
        """Greedy self-play of ``seed`` on ``episodes`` held-out episodes, one row per
        sender decision step (rows ordered by episode, then step)."""
        tr = jax.tree.map(
            lambda x: np.asarray(x)[0],
            self.trace([seed], [seed], None, episodes, stream=stream, key=key),
        )
        live = np.asarray(tr.live, bool)
        e_idx = np.broadcast_to(np.arange(live.shape[0])[:, None], live.shape)
        step = np.asarray(tr.step, np.int64)[live]
        if self.arena_contexts:
            context = np.asarray(tr.context, np.int64)[live]
        else:
            context = time_contexts(step, self.edges)
            if not np.array_equal(context, np.asarray(tr.context)[live]):
                raise RuntimeError(
                    "in-program time cells disagree with theory.protocol.time_contexts"
                )
        return SelfPlayRollouts(
            seed=int(seed),
            episode=e_idx[live].astype(np.int64),
            step=step,
            context=context,
            private=np.asarray(tr.private, np.int64)[live],
            message=np.asarray(tr.symbol, np.int64)[live],
            success=np.asarray(tr.success, np.float64),
            n_contexts=self.n_contexts,
            n_private=self.n_private,
            n_messages=self.n_messages,
            horizon=self.horizon,
            features={k: np.asarray(v, np.float64)[live] for k, v in tr.features.items()},
        )

    def crossplay(
        self,
        sender_seed: int,
        receiver_seed: int,
        perms: np.ndarray,
        episodes: int,
        *,
        stream: str = "eval",
        key: jax.Array | None = None,
    ) -> np.ndarray:
        """Per-episode success ``[episodes]`` of ``sender_seed``'s sender with
        ``receiver_seed``'s receiver, the receiver reading ``perms[context, symbol]``."""
        perms = validate_perms(perms, self.n_contexts, self.n_messages)
        return self.crossplay_pairs(
            [(sender_seed, receiver_seed)],
            np.asarray(perms)[None],
            episodes,
            stream=stream,
            key=key,
        )[0]

    def crossplay_pairs(
        self,
        pairs: Sequence[tuple[int, int]],
        perms: np.ndarray,
        episodes: int,
        *,
        stream: str = "eval",
        key: jax.Array | None = None,
        chunk: int | None = None,
    ) -> np.ndarray:
        """:meth:`crossplay` of many ``(sender, receiver)`` pairs, ``[P, E]``.

        All pairs run in one program, or in programs of ``chunk`` pairs (the last chunk
        padded by repeating its final pair, so every chunk has one shape and compiles once).
        """
        pairs = [(int(i), int(j)) for i, j in pairs]
        perms = np.asarray(perms)
        if perms.ndim != 3 or perms.shape[0] != len(pairs):
            raise ValueError(f"perms must be [P, C, K] with P = {len(pairs)}, got {perms.shape}")
        size = len(pairs) if chunk is None else int(chunk)
        if size < 1:
            raise ValueError(f"chunk must be >= 1, got {chunk}")
        out = []
        for start in range(0, len(pairs), size):
            part = pairs[start : start + size]
            p = perms[start : start + size]
            pad = size - len(part)
            if pad:
                part = part + [part[-1]] * pad
                p = np.concatenate([p, np.repeat(p[-1:], pad, axis=0)])
            tr = self.trace(
                [i for i, _ in part], [j for _, j in part], p, episodes, stream=stream, key=key
            )
            out.append(np.asarray(tr.success, np.float64)[: size - pad])
        return np.concatenate(out)


def run_and_save(
    producer: CheckpointProducer,
    seeds: Sequence[int],
    *,
    spec: str,
    condition: str,
    fit_episodes: int,
    eval_episodes: int,
    root: Path | None = None,
    seed: int = 0,
    pair_chunk: int = 64,
    progress: Callable[[str], None] | None = None,
) -> tuple[list[Path], Path]:
    """:func:`empirics.analysis.crossplay.run_crossplay` against ``producer``, then the
    self-play rollouts (which semantics reads too) under :func:`rollouts.selfplay_dir` and
    the outcomes at :func:`rollouts.crossplay_path` (never overwriting a different file).

    Returns ``(selfplay paths, crossplay path)``.
    """
    from empirics.analysis.crossplay import run_crossplay

    arena = producer.config.arena
    rolls, _, outcomes = run_crossplay(
        producer,
        seeds,
        fit_episodes=fit_episodes,
        eval_episodes=eval_episodes,
        seed=seed,
        pair_chunk=pair_chunk,
        progress=progress,
    )
    directory = selfplay_dir(spec, arena, condition, root)
    paths = [save_selfplay(r, directory) for r in rolls]
    return paths, save_crossplay(outcomes, crossplay_path(spec, arena, condition, root))
