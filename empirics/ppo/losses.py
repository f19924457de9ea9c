"""GAE and the clipped PPO losses, with the channel in the loop.

Shapes: ``T`` = rollout length, ``B`` = environments of one seed, ``N`` = transitions of a
minibatch (flattened ``T * B`` then split).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from empirics.arenas.base import MultiAgentArena
from empirics.channels.base import Channel, ChannelContext
from empirics.ppo.networks import gaussian_entropy, gaussian_logp, hellinger_sq


def gae(
    rewards: jax.Array,
    values: jax.Array,
    dones: jax.Array,
    last_value: jax.Array,
    gamma: float,
    lam: float,
) -> tuple[jax.Array, jax.Array]:
    """Generalised advantage estimation as a reverse ``lax.scan``.

    With ``delta_t = r_t + gamma (1 - d_t) V_{t+1} - V_t``,
    ``A_t = delta_t + gamma lam (1 - d_t) A_{t+1}``, and ``V_T`` = ``last_value``.

    Parameters
    ----------
    rewards, values, dones : ``[T, B]``; ``dones[t]`` is 1 when the transition ``t`` ended
        its episode (nothing is bootstrapped across it).
    last_value : ``[B]``, the value of the state after the last transition.

    Returns
    -------
    advantages, returns : ``[T, B]`` each; ``returns = advantages + values``.
    """

    def body(carry, x):
        adv_next, v_next = carry
        r, v, d = x
        nonterminal = 1.0 - d
        delta = r + gamma * v_next * nonterminal - v
        adv = delta + gamma * lam * nonterminal * adv_next
        return (adv, v), adv

    dones = dones.astype(values.dtype)
    init = (jnp.zeros_like(last_value), last_value)
    _, adv = jax.lax.scan(body, init, (rewards, values, dones), reverse=True)
    return adv, adv + values


def clipped_surrogate(
    logp: jax.Array, logp_old: jax.Array, adv: jax.Array, mask: jax.Array, clip: float
) -> jax.Array:
    """PPO's clipped policy loss ``-E[min(rho A, clip(rho, 1-eps, 1+eps) A)]``, ``[N] -> []``.

    ``mask`` (``[N]``, 0/1) drops transitions that are not real decisions.
    """
    ratio = jnp.exp(logp - logp_old)
    unclipped = ratio * adv
    clipped = jnp.clip(ratio, 1.0 - clip, 1.0 + clip) * adv
    return -masked_mean(jnp.minimum(unclipped, clipped), mask)


def clipped_value_loss(
    value: jax.Array, value_old: jax.Array, target: jax.Array, mask: jax.Array, clip: float
) -> jax.Array:
    """Clipped value loss ``0.5 E[max((V - G)^2, (V_old + clip(V - V_old) - G)^2)]``, ``[N]``."""
    v_clip = value_old + jnp.clip(value - value_old, -clip, clip)
    loss = jnp.maximum((value - target) ** 2, (v_clip - target) ** 2)
    return 0.5 * masked_mean(loss, mask)


def masked_mean(x: jax.Array, mask: jax.Array) -> jax.Array:
    """Mean of ``x`` over entries where ``mask`` is 1 (0 if none)."""
    mask = mask.astype(x.dtype)
    return jnp.sum(x * mask) / jnp.maximum(jnp.sum(mask), 1.0)


def normalise(adv: jax.Array, mask: jax.Array) -> jax.Array:
    """Advantages standardised over the masked entries of a minibatch, ``[N] -> [N]``."""
    mean = masked_mean(adv, mask)
    var = masked_mean((adv - mean) ** 2, mask)
    return (adv - mean) / (jnp.sqrt(var) + 1e-8)


@struct.dataclass
class Batch:
    """A minibatch of transitions, every field with leading axis ``[N]``.

    ``obs_r`` is the receiver's observation *without* the message, which the loss
    recomputes from the current sender so that DIAL gradients reach the sender.
    """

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
    adv_s: jax.Array
    adv_r: jax.Array
    ret_s: jax.Array
    ret_r: jax.Array
    valid: jax.Array


def forward(
    nets: Any,
    channel: Channel,
    params: Any,
    obs_s: jax.Array,
    obs_r_raw: jax.Array,
    ctx: ChannelContext,
    chan_key: jax.Array,
    training: bool,
    symbol: jax.Array | None = None,
):
    """Both agents' policies and values for a batch ``[N]``, the channel in between.

    Returns ``(pi_s, pi_r, out, obs_r, v_s, v_r)`` with ``pi = (mean, log_std)``.
    """
    mean_s, logstd_s, head = nets.actor_s.apply(params["sender"]["actor"], obs_s)
    if symbol is None:
        enc = jax.vmap(lambda h, c, k: channel.encode(params["channel"], h, c, k, training))
        out = enc(head, ctx, chan_key)
    else:
        enc = jax.vmap(
            lambda h, c, k, s: channel.encode(params["channel"], h, c, k, training, symbol=s)
        )
        out = enc(head, ctx, chan_key, symbol)
    obs_r = MultiAgentArena.write_message(obs_r_raw, out.message)
    mean_r, logstd_r, _ = nets.actor_r.apply(params["receiver"]["actor"], obs_r)
    if nets.centralised:
        joint = jnp.concatenate([obs_s, obs_r], axis=-1)
        v_s = nets.critic_s.apply(params["sender"]["critic"], joint)
        v_r = nets.critic_r.apply(params["receiver"]["critic"], joint)
    else:
        v_s = nets.critic_s.apply(params["sender"]["critic"], obs_s)
        v_r = nets.critic_r.apply(params["receiver"]["critic"], obs_r)
    return (mean_s, logstd_s), (mean_r, logstd_r), out, obs_r, v_s, v_r


def ppo_loss(params: Any, batch: Batch, nets: Any, channel: Channel, cfg: Any):
    """Total PPO loss of one minibatch ``[N]`` and its components.

    ``L = sum_agents [L_clip + vf_coef L_V - ent_coef H] - msg_ent_coef H_msg
    + L_channel - listening_coef H^2(pi_r(.|m), pi_r(.|0))``.

    The receiver's observation is rebuilt from the current sender's message (with the
    rollout's channel noise), so a differentiable channel passes the receiver's loss to the
    sender; a RIAL-style channel rescores the stored symbol instead.
    """
    ctx = ChannelContext(
        scripted_symbol=batch.scripted, oracle=batch.oracle, sender_obs=batch.obs_s
    )
    symbol = batch.symbol if channel.policy_message else None
    pi_s, pi_r, out, obs_r, v_s, v_r = forward(
        nets, channel, params, batch.obs_s, batch.obs_r, ctx, batch.chan_key, True, symbol
    )
    mask = batch.valid
    logp_s = gaussian_logp(batch.act_s, *pi_s) + out.logp
    logp_r = gaussian_logp(batch.act_r, *pi_r)
    adv_s = normalise(batch.adv_s, mask)
    adv_r = normalise(batch.adv_r, mask)
    pg_s = clipped_surrogate(logp_s, batch.logp_s, adv_s, mask, cfg.clip_eps)
    pg_r = clipped_surrogate(logp_r, batch.logp_r, adv_r, mask, cfg.clip_eps)
    vl_s = clipped_value_loss(v_s, batch.v_s, batch.ret_s, mask, cfg.clip_eps)
    vl_r = clipped_value_loss(v_r, batch.v_r, batch.ret_r, mask, cfg.clip_eps)
    ent = masked_mean(gaussian_entropy(pi_s[1]) + gaussian_entropy(pi_r[1]), mask)
    msg_ent = masked_mean(out.entropy, mask)
    aux = channel.batch_aux(out)
    total = pg_s + pg_r + cfg.vf_coef * (vl_s + vl_r) - cfg.ent_coef * ent
    total = total - cfg.msg_ent_coef * msg_ent + aux
    listening = jnp.zeros(())
    if channel.listening_coef > 0:
        silent_obs = MultiAgentArena.write_message(batch.obs_r, jnp.zeros_like(out.message))
        mean_0, _, _ = nets.actor_r.apply(params["receiver"]["actor"], silent_obs)
        h2 = hellinger_sq(pi_r[0], jax.lax.stop_gradient(mean_0), pi_r[1])
        listening = masked_mean(h2, mask)
        total = total - channel.listening_coef * listening
    parts = {
        "loss/pg_sender": pg_s,
        "loss/pg_receiver": pg_r,
        "loss/value_sender": vl_s,
        "loss/value_receiver": vl_r,
        "loss/entropy": ent,
        "loss/channel_aux": aux,
        "loss/listening": listening,
    }
    return total, parts
