"""The disclosure meter: how many bits about the hidden variable reach the blind agent through
the physics alone.

For an arena, roll out the informed scripted sender with no channel beside a receiver that
runs a fixed, target-independent *probe* policy, and record the receiver's own observation
history ``O`` (every non-message coordinate it actually sees, so whatever ``partner_blind``
or ``uav_visible`` zeroes is constant and carries nothing). For any predictor ``q(t | o)``
fitted on separate episodes, cross-entropy bounds the mutual information from below::

    I(T; O) = H(T) - H(T | O) >= H(T) - E[-log2 q(T | O)] =: H(T) - CE(q),

since ``CE(q) = H(T | O) + E[KL(p(. | O) || q(. | O))] >= H(T | O)``. The hidden variable is
drawn uniformly from four values, so ``H(T) = 2`` bits exactly. ``q`` is a standardised
multinomial logistic regression (:func:`fit_softmax`, scipy's L-BFGS, so the meter runs
wherever the arenas do) whose L2 strength is chosen by cross-validated log-loss on the
training episodes; ``CE`` is measured on held-out episodes, with a percentile bootstrap
over those episodes for its 95% interval. The meter's reading for a probe is
``max(0, H(T) - CE)``; an arena's *disclosure* is the largest reading over its probe family.

The probe roll-outs run the physics through the whole window without terminating (a drop or
a success does not end them), so every history has the same length and the episode's end
time -- which the agent never sees while acting -- cannot carry the target into the meter.
The physics after an episode would have ended can only add information, so the reading is
conservative for a claim that an arena discloses nothing.

Probes (:func:`probe_family`): ``still`` (zero commands throughout) on every arena; on the
object-carrying arenas also the silent followers of :func:`empirics.scripted.follower_policy`
at each gain of :data:`PROBE_GAINS` (gain 1 on the bi-humanoid is the passive follower). Each
probe's team success (sender informed, receiver probing) is reported beside its reading: a
follower that succeeds reads the target through the contact by construction.

One observation: the trainer's networks are memoryless, so a learned receiver acts at each
step on that step's observation alone, and what its actions can carry about the target is
bounded by ``max_s I(T; O_s)`` (data processing), which can be far below ``I(T; O)`` where
the target shows only in how noisy readings drift. Each probe therefore also reports the same
held-out bound for the single recorded observation chosen, with the L2 strength, by
cross-validation on the training episodes (:func:`one_step_lower_bound`).

Sensor noise: the history is the receiver's observation as the arena delivers it, so under the
bimanual arena's ``proprio_noise`` (its encoder noise, fresh at every step) the predictor reads
noisy hand positions and velocities and the followers act on them. Noise-free physics with
deterministic probes leaves one history per target at any coupling that moves the receiver's
hand at all, and the bound then reads ``H(T)`` however weak the coupling; with noise, a
contact deflection below the noise is buried and the reading falls with the coupling, which is
what makes the coupling knob a graded axis. Every reading stays a held-out lower bound on
``I(T; O)`` of the noisy history, and its interval covers the test episodes' sampling only (not
the training episodes'), so two readings of one configuration under different seeds can differ
by more than their intervals suggest.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from empirics import scripted
from empirics.arenas.base import MESSAGE_SLOTS, MultiAgentArena

__all__ = [
    "PROBE_GAINS",
    "Probe",
    "ProbeReading",
    "Disclosure",
    "probe_family",
    "probe_program",
    "probe_histories",
    "information_lower_bound",
    "one_step_lower_bound",
    "OneStepDecoder",
    "fit_frequency_decoder",
    "fit_one_step_decoder",
    "measure",
]

#: follower gains probed per object-carrying arena (both ends of the bimanual knob alike)
PROBE_GAINS: dict[str, tuple[float, ...]] = {
    "bimanual": (0.0, 1.0, 3.0, 10.0),
    "bimanual_pc": (0.0, 1.0, 3.0, 10.0),
    "bihumanoid": (0.0, 1.0),
}

#: candidate inverse L2 strengths of the logistic regression, chosen by cross-validation
C_GRID: tuple[float, ...] = (1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0)


@dataclasses.dataclass(frozen=True)
class Probe:
    """A target-independent receiver policy: ``name`` and ``make(arena) -> scripted.Policy``
    (a team whose sender is informed and whose receiver ignores the symbol)."""

    name: str
    make: Callable[[MultiAgentArena], scripted.Policy]


def _still(arena: MultiAgentArena) -> scripted.Policy:
    """The informed team's sender beside a receiver that commands zero throughout."""
    init, informed = scripted.informed_policy(arena)
    zero = jnp.zeros(arena.action_size[arena.receiver], jnp.float32)

    def act(obs, symbol, memory):
        actions, memory = informed(obs, symbol, memory)
        return {**actions, arena.receiver: zero}, memory

    return init, act


def _follower(gain: float) -> Callable[[MultiAgentArena], scripted.Policy]:
    return lambda arena: scripted.follower_policy(arena, gain)


def probe_family(arena: MultiAgentArena) -> tuple[Probe, ...]:
    """The fixed probe family of ``arena``: ``still``, then one follower per probed gain."""
    probes = [Probe("still", _still)]
    for gain in PROBE_GAINS.get(arena.registry_name, ()):
        probes.append(Probe(f"follower_{gain:g}", _follower(gain)))
    return tuple(probes)


def probe_program(arena: MultiAgentArena, probes: Sequence[Probe], stride: int = 2):
    """The jitted roll-out of :func:`probe_histories`: ``(keys[B], probe index) -> (target[B],
    history[B, F], success[B])``. One program serves all probes (the probe index selects the
    policy through ``lax.switch``), so the arena compiles once per batch shape; build it once
    and pass it to every :func:`probe_histories` call of one measurement."""
    if stride < 1:
        raise ValueError(f"need stride >= 1; got {stride}")
    policies = [probe.make(arena) for probe in probes]
    init = policies[0][0]
    acts = [act for _, act in policies]
    width = arena.observation_size[arena.receiver] - MESSAGE_SLOTS

    def one(k, which):
        k_env, k_pol = jax.random.split(k)
        state = arena.reset(k_env)
        symbol = scripted.engineered_symbol(arena, state.obs[arena.sender])

        def tick(carry, _):
            state, memory, ended, success = carry
            branches = [lambda o, s, m, a=a: a(o, s, m) for a in acts]
            actions, memory = jax.lax.switch(which, branches, state.obs, symbol, memory)
            nxt = arena._step(state, actions)
            success = jnp.where(ended, success, nxt.metrics["success"] > 0.5)
            ended = ended | nxt.done
            return (nxt, memory, ended, success), nxt.obs[arena.receiver][:width]

        carry0 = (state, init(k_pol), jnp.zeros((), bool), jnp.zeros((), bool))
        (_, _, _, success), obs = jax.lax.scan(tick, carry0, None, length=arena.horizon)
        obs = jnp.concatenate([state.obs[arena.receiver][None, :width], obs])[::stride]
        return state.info["hidden"], jnp.reshape(obs, (-1,)), success

    return jax.jit(jax.vmap(one, in_axes=(0, None)))


def probe_histories(
    arena: MultiAgentArena,
    probes: Sequence[Probe],
    key: jax.Array,
    episodes: int,
    *,
    stride: int = 2,
    chunk: int = scripted.EVAL_CHUNK,
    program: Callable | None = None,
) -> list[dict[str, np.ndarray]]:
    """Roll ``episodes`` episodes per probe for the arena's whole horizon, never terminating.

    Every probe sees the same keys (hence the same targets). Per probe, returns ``target``
    (int[N]), ``history`` (float32[N, F]: the receiver's non-message observation at steps
    ``0, stride, 2 stride, ...`` up to the horizon, flattened) and ``success`` (bool[N]: the
    team's success latched at the episode's first end, what :func:`empirics.scripted.evaluate`
    reports). Episodes run ``chunk`` at a time through ``program`` (default: a fresh
    :func:`probe_program` of ``arena``, ``probes`` and ``stride``; pass the same one to every
    call over one arena so that it compiles once).
    """
    if episodes < 1 or stride < 1 or chunk < 1:
        raise ValueError(f"need episodes, stride, chunk >= 1; got {episodes}, {stride}, {chunk}")
    run = program if program is not None else probe_program(arena, probes, stride)
    keys = jax.random.split(key, episodes)
    batch = min(chunk, episodes)
    out = []
    for which in range(len(probes)):
        parts = []
        for lo in range(0, episodes, batch):
            idx = jnp.minimum(jnp.arange(lo, lo + batch), episodes - 1)
            got = jax.device_get(run(keys[idx], jnp.int32(which)))
            parts.append(tuple(np.asarray(x)[: episodes - lo] for x in got))
        target, history, success = (np.concatenate(p) for p in zip(*parts))
        out.append(
            {
                "target": target.astype(np.int64),
                "history": history.astype(np.float32),
                "success": success.astype(bool),
            }
        )
    return out


@dataclasses.dataclass(frozen=True)
class ProbeReading:
    """One probe's meter reading (bits) with its held-out evidence."""

    probe: str
    bits: float
    ci95: tuple[float, float]
    raw_bits: float
    accuracy: float
    chance: float
    success: float
    train_episodes: int
    test_episodes: int
    c: float
    #: :func:`one_step_lower_bound` of the same episodes: ``bits``, ``ci95``, ``raw_bits``,
    #: ``accuracy``, ``c`` and ``step`` (the control step of the chosen observation); None
    #: where not measured
    one_step: Mapping[str, Any] | None = None


def fit_softmax(x: np.ndarray, t: np.ndarray, n_values: int, l2: float) -> np.ndarray:
    """Multinomial logistic regression: ``W`` (``[F + 1, K]``, bias last) minimising

    ``sum_i -log softmax(x_i W)[t_i] + (l2 / 2) ||W without bias||^2`` by L-BFGS (scipy).
    ``x`` should be standardised. The objective is convex, so the optimum is unique for
    ``l2 > 0``.
    """
    from scipy.optimize import minimize

    n, f = x.shape
    xb = np.concatenate([x, np.ones((n, 1))], axis=1)
    onehot = np.eye(n_values)[t]
    penal = np.ones((f + 1, 1))
    penal[-1] = 0.0

    def objective(w_flat):
        w = w_flat.reshape(f + 1, n_values)
        z = xb @ w
        z = z - z.max(axis=1, keepdims=True)
        logp = z - np.log(np.exp(z).sum(axis=1, keepdims=True))
        loss = -(onehot * logp).sum() + 0.5 * l2 * float((penal * w * w).sum())
        grad = xb.T @ (np.exp(logp) - onehot) + l2 * penal * w
        return loss, grad.ravel()

    res = minimize(
        objective,
        np.zeros((f + 1) * n_values),
        jac=True,
        method="L-BFGS-B",
        options={"maxiter": 2000},
    )
    return res.x.reshape(f + 1, n_values)


def softmax_proba(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``p(t | x)`` of :func:`fit_softmax`'s weights, ``[N, K]``."""
    z = np.concatenate([x, np.ones((len(x), 1))], axis=1) @ w
    z = z - z.max(axis=1, keepdims=True)
    p = np.exp(z)
    return p / p.sum(axis=1, keepdims=True)


def _standardise(train: np.ndarray, *others: np.ndarray) -> list[np.ndarray]:
    mean, std = train.mean(axis=0), train.std(axis=0)
    std = np.where(std > 0, std, 1.0)
    return [(a - mean) / std for a in (train, *others)]


def _folds(t: np.ndarray, k: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``k`` stratified folds of the indices of ``t`` (each value spread across the folds)."""
    fold = np.empty(len(t), int)
    for value in np.unique(t):
        idx = rng.permutation(np.flatnonzero(t == value))
        fold[idx] = np.arange(len(idx)) % k
    return [np.flatnonzero(fold == i) for i in range(k)]


def _cv_losses(
    train_x: np.ndarray, train_t: np.ndarray, n_values: int, parts: Sequence[np.ndarray]
) -> list[float]:
    """Cross-validated log-loss (nats, summed over the held-out folds) of the standardised
    logistic regression at each ``C`` of :data:`C_GRID`; ``train_x`` already has its constant
    features dropped."""
    scores = []
    for c in C_GRID:
        loss = 0.0
        for held in parts:
            fit = np.setdiff1d(np.arange(len(train_t)), held)
            a, b = _standardise(train_x[fit].astype(np.float64), train_x[held].astype(np.float64))
            p = softmax_proba(b, fit_softmax(a, train_t[fit], n_values, 1.0 / c))
            loss -= np.log(np.clip(p[np.arange(len(held)), train_t[held]], 1e-300, 1)).sum()
        scores.append(loss)
    return scores


def _cv_accuracy(
    train_x: np.ndarray, train_t: np.ndarray, n_values: int, parts: Sequence[np.ndarray], c: float
) -> float:
    """Share of training episodes whose target the predictor at ``C = c`` fitted without their
    fold puts first (the folds of :func:`_cv_losses`)."""
    hits = 0
    for held in parts:
        fit = np.setdiff1d(np.arange(len(train_t)), held)
        a, b = _standardise(train_x[fit].astype(np.float64), train_x[held].astype(np.float64))
        p = softmax_proba(b, fit_softmax(a, train_t[fit], n_values, 1.0 / c))
        hits += int(np.sum(np.argmax(p, axis=1) == train_t[held]))
    return hits / len(train_t)


def _held_out(
    train_x: np.ndarray,
    train_t: np.ndarray,
    test_x: np.ndarray,
    test_t: np.ndarray,
    n_values: int,
    c: float,
    *,
    rng: np.random.Generator,
    n_boot: int,
) -> dict[str, Any]:
    """``H(T) - CE`` on the test episodes of the predictor fitted on all training episodes at
    ``C = c`` (NaN: the smoothed training frequencies), with its bootstrap interval."""
    h = math.log2(n_values)
    if math.isnan(c):
        counts = np.bincount(train_t, minlength=n_values) + 1.0
        proba = np.tile(counts / counts.sum(), (len(test_t), 1))
    else:
        xtr, xte = _standardise(train_x.astype(np.float64), test_x.astype(np.float64))
        proba = softmax_proba(xte, fit_softmax(xtr, train_t, n_values, 1.0 / c))
    p_true = np.clip(proba[np.arange(len(test_t)), test_t], 1e-300, 1.0)
    loss = -np.log2(p_true)
    raw = h - float(loss.mean())
    idx = rng.integers(0, len(loss), size=(n_boot, len(loss)))
    boot = h - loss[idx].mean(axis=1)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return {
        "bits": max(0.0, raw),
        "raw_bits": raw,
        "ci95": (max(0.0, float(lo)), max(0.0, float(hi))),
        "accuracy": float(np.mean(np.argmax(proba, axis=1) == test_t)),
        "c": c,
    }


def information_lower_bound(
    train_x: np.ndarray,
    train_t: np.ndarray,
    test_x: np.ndarray,
    test_t: np.ndarray,
    n_values: int,
    *,
    rng: np.random.Generator,
    n_boot: int = 2000,
    folds: int = 4,
) -> dict[str, Any]:
    """``H(T) - CE`` in bits for a logistic-regression predictor (module docstring).

    ``H(T) = log2(n_values)`` (the hidden variable is uniform by construction). The L2
    strength ``1 / C`` is chosen from :data:`C_GRID` by ``folds``-fold cross-validated
    log-loss on the training episodes; the model refitted on all of them is scored on the test
    episodes. Returns ``bits`` (clipped at 0), ``raw_bits``, ``ci95`` (percentile bootstrap
    over test episodes, clipped at 0), ``accuracy`` and the chosen ``c``. Features that never
    vary in training are dropped first; with none left the predictor is the training
    frequencies (add-one smoothed).
    """
    keep = np.ptp(train_x, axis=0) > 0
    if not keep.any() or len(np.unique(train_t)) < 2:
        c_best = float("nan")
    else:
        scores = _cv_losses(train_x[:, keep], train_t, n_values, _folds(train_t, folds, rng))
        c_best = C_GRID[int(np.argmin(scores))]
    return _held_out(
        train_x[:, keep], train_t, test_x[:, keep], test_t, n_values, c_best,
        rng=rng, n_boot=n_boot,
    )  # fmt: skip


def _choose_step(
    tr: np.ndarray, train_t: np.ndarray, n_values: int, parts: Sequence[np.ndarray]
) -> tuple[float, int, float]:
    """``(cv loss, recorded step, C)`` minimising the cross-validated log-loss over every
    recorded step of ``tr`` (``[N, S, width]``) and every ``C`` of :data:`C_GRID` together;
    ``(inf, 0, nan)`` where no step varies or the targets take one value."""
    best = (math.inf, 0, float("nan"))
    steps = range(tr.shape[1]) if len(np.unique(train_t)) >= 2 else range(0)
    for s in steps:
        keep = np.ptp(tr[:, s], axis=0) > 0
        if not keep.any():
            continue
        scores = _cv_losses(tr[:, s][:, keep], train_t, n_values, parts)
        i = int(np.argmin(scores))
        if scores[i] < best[0]:
            best = (scores[i], s, C_GRID[i])
    return best


def one_step_lower_bound(
    train_h: np.ndarray,
    train_t: np.ndarray,
    test_h: np.ndarray,
    test_t: np.ndarray,
    n_values: int,
    width: int,
    *,
    rng: np.random.Generator,
    n_boot: int = 2000,
    folds: int = 4,
) -> dict[str, Any]:
    r"""A held-out lower bound on what *one* observation carries: ``max_s I(T; O_s)``.

    A receiver whose policy reads only its current observation (the trainer's networks are
    memoryless MLPs) acts at step ``s`` on ``O_s`` alone, so by data processing its action
    carries at most ``I(T; A_s) <= I(T; O_s)``; the history bound of
    :func:`information_lower_bound` can exceed every one-step bound where the target shows
    only in how the readings evolve (a drift buried in per-step noise). Histories are
    ``[N, S * width]`` as :func:`probe_histories` returns them; the recorded step ``s`` and the
    L2 strength are chosen together by cross-validated log-loss on the training episodes (so
    the choice spends no test episode), then the predictor of ``O_s`` alone is scored on the
    test episodes as in :func:`information_lower_bound`. Returns its keys plus ``index``,
    the chosen recorded step (multiply by the stride for the control step).
    """
    tr = train_h.reshape(len(train_h), -1, width)
    te = test_h.reshape(len(test_h), -1, width)
    _, s, c = _choose_step(tr, train_t, n_values, _folds(train_t, folds, rng))
    keep = np.ptp(tr[:, s], axis=0) > 0
    out = _held_out(
        tr[:, s][:, keep], train_t, te[:, s][:, keep], test_t, n_values, c,
        rng=rng, n_boot=n_boot,
    )  # fmt: skip
    return {**out, "index": int(s)}


@dataclasses.dataclass(frozen=True, eq=False)
class OneStepDecoder:
    """The one-observation predictor of :func:`one_step_lower_bound`, kept to act on.

    ``p(t | O_s) = softmax(((O_s[keep] - mean) / std) W[:-1] + W[-1])`` for the recorded step
    ``index`` (control step ``index * stride``), fitted on all training episodes at the
    cross-validated ``C``; ``cv_loss`` (nats, summed over the folds) is the score the step and
    ``C`` were chosen by and ``cv_accuracy`` the share of training episodes the same folds
    decode right, so that decoders of several probes compare on training data alone.
    """

    index: int
    c: float
    cv_loss: float
    cv_accuracy: float
    keep: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    weights: np.ndarray

    def predict(self, obs: np.ndarray) -> np.ndarray:
        """The most probable target of each row of ``obs`` (``[N, width]``), as numpy."""
        x = (obs[:, self.keep].astype(np.float64) - self.mean) / self.std
        return np.argmax(softmax_proba(x, self.weights), axis=1)

    def guess(self, obs: jax.Array) -> jax.Array:
        """:meth:`predict` of one observation (``[width]``) in JAX, for a jitted policy."""
        w = jnp.asarray(self.weights, jnp.float32)
        x = obs[jnp.asarray(np.flatnonzero(self.keep))] - jnp.asarray(self.mean, jnp.float32)
        z = (x / jnp.asarray(self.std, jnp.float32)) @ w[:-1] + w[-1]
        return jnp.argmax(z).astype(jnp.int32)


def _frequency_decoder(
    width: int, train_t: np.ndarray, n_values: int, parts: Sequence[np.ndarray]
) -> OneStepDecoder:
    """The decoder of histories that carry nothing: step 0, no feature, bias ``log`` of the
    add-one smoothed training frequencies (so it always guesses the most frequent target);
    its cross-validated loss and accuracy come from the same folds."""

    def freq(t):
        counts = np.bincount(t, minlength=n_values) + 1.0
        return counts / counts.sum()

    loss = hits = 0.0
    for held in parts:
        p = freq(np.delete(train_t, held))
        loss -= float(np.log(p[train_t[held]]).sum())
        hits += float(np.sum(train_t[held] == np.argmax(p)))
    bias = np.log(freq(train_t))[None, :]
    empty = np.zeros(0)
    return OneStepDecoder(
        0, float("nan"), loss, hits / len(train_t), np.zeros(width, bool), empty, empty, bias
    )


def fit_frequency_decoder(
    train_t: np.ndarray,
    n_values: int,
    width: int,
    *,
    rng: np.random.Generator,
    folds: int = 4,
) -> OneStepDecoder:
    """The decoder that reads nothing (:func:`_frequency_decoder`: the most frequent training
    target, at step 0), scored on the folds :func:`fit_one_step_decoder` draws from the same
    ``rng`` state, so its cross-validated accuracy compares with a probe's decoder's."""
    return _frequency_decoder(width, train_t, n_values, _folds(train_t, folds, rng))


def fit_one_step_decoder(
    train_h: np.ndarray,
    train_t: np.ndarray,
    n_values: int,
    width: int,
    *,
    rng: np.random.Generator,
    folds: int = 4,
) -> OneStepDecoder:
    """The :class:`OneStepDecoder` of the step and ``C`` that :func:`one_step_lower_bound`
    chooses from the same training episodes (and the same ``rng`` state). Where no recorded
    step varies, the predictor is the training frequencies, as in
    :func:`information_lower_bound` (:func:`_frequency_decoder`)."""
    tr = train_h.reshape(len(train_h), -1, width)
    parts = _folds(train_t, folds, rng)
    loss, s, c = _choose_step(tr, train_t, n_values, parts)
    if math.isnan(c):
        return _frequency_decoder(tr.shape[2], train_t, n_values, parts)
    keep = np.ptp(tr[:, s], axis=0) > 0
    x = tr[:, s][:, keep].astype(np.float64)
    mean, std = x.mean(axis=0), x.std(axis=0)
    std = np.where(std > 0, std, 1.0)
    w = fit_softmax((x - mean) / std, train_t, n_values, 1.0 / c)
    accuracy = _cv_accuracy(x, train_t, n_values, parts, c)
    return OneStepDecoder(int(s), c, float(loss), accuracy, keep, mean, std, w)


@dataclasses.dataclass(frozen=True)
class Disclosure:
    """An arena's disclosure: every probe's reading and the headline (the largest)."""

    arena: str
    overrides: tuple[tuple[str, Any], ...]
    readings: tuple[ProbeReading, ...]

    @property
    def headline(self) -> ProbeReading:
        return max(self.readings, key=lambda r: r.bits)

    @property
    def best_success(self) -> float:
        return max(r.success for r in self.readings)

    @property
    def one_step_headline(self) -> ProbeReading | None:
        """The probe whose one-observation reading is largest (None if none was measured)."""
        have = [r for r in self.readings if r.one_step is not None]
        return max(have, key=lambda r: r.one_step["bits"]) if have else None

    def to_dict(self) -> dict[str, Any]:
        head = self.headline
        out = {
            "arena": self.arena,
            "overrides": dict(self.overrides),
            "bits": head.bits,
            "ci95": list(head.ci95),
            "probe": head.probe,
            "best_probe_success": self.best_success,
            "probes": {r.probe: _reading_dict(r) for r in self.readings},
        }
        one = self.one_step_headline
        if one is not None:
            out["one_step"] = {"probe": one.probe, **_one_step_dict(one.one_step)}
        return out


def _one_step_dict(one: Mapping[str, Any]) -> dict[str, Any]:
    return {**one, "ci95": list(one["ci95"])}


def _reading_dict(r: ProbeReading) -> dict[str, Any]:
    d = dataclasses.asdict(r)
    d.pop("probe")
    d["ci95"] = list(r.ci95)
    if r.one_step is None:
        d.pop("one_step")
    else:
        d["one_step"] = _one_step_dict(r.one_step)
    return d


def measure(
    arena: MultiAgentArena,
    *,
    overrides: Sequence[tuple[str, Any]] = (),
    episodes: int = 512,
    seed: int = 0,
    stride: int = 2,
    probes: Sequence[Probe] | None = None,
    progress: Callable[[str], None] | None = None,
    one_step: bool = True,
) -> Disclosure:
    """Run the meter on ``arena``: half the episodes train each probe's predictor, the other
    half score it; probe episodes share keys across probes (the same targets). With
    ``one_step`` each probe also gets :func:`one_step_lower_bound` of the same episodes."""
    if episodes < 16:
        raise ValueError(f"the meter needs at least 16 episodes, got {episodes}")
    n_values = int(arena.config.n_targets)
    k_train, k_test = jax.random.split(jax.random.key(seed))
    n_train = episodes // 2
    probes = tuple(probes or probe_family(arena))
    program = probe_program(arena, probes, stride)  # both halves share one compilation
    width = arena.observation_size[arena.receiver] - MESSAGE_SLOTS
    trains = probe_histories(arena, probes, k_train, n_train, stride=stride, program=program)
    tests = probe_histories(
        arena, probes, k_test, episodes - n_train, stride=stride, program=program
    )
    readings = []
    for probe, train, test in zip(probes, trains, tests):
        bound = information_lower_bound(
            train["history"],
            train["target"],
            test["history"],
            test["target"],
            n_values,
            rng=np.random.default_rng(seed),
        )
        success = float(np.mean(np.concatenate([train["success"], test["success"]])))
        one = None
        if one_step:
            got = one_step_lower_bound(
                train["history"], train["target"], test["history"], test["target"],
                n_values, width, rng=np.random.default_rng(seed),
            )  # fmt: skip
            index = got.pop("index")
            one = {**got, "step": index * stride}
        reading = ProbeReading(
            probe=probe.name,
            bits=bound["bits"],
            ci95=bound["ci95"],
            raw_bits=bound["raw_bits"],
            accuracy=bound["accuracy"],
            chance=1.0 / n_values,
            success=success,
            train_episodes=n_train,
            test_episodes=episodes - n_train,
            c=bound["c"],
            one_step=one,
        )
        readings.append(reading)
        if progress is not None:
            lo, hi = reading.ci95
            step = (
                ""
                if one is None
                else f"; one observation {one['bits']:.3f} bits (step {one['step']})"
            )
            progress(
                f"{arena.registry_name} {probe.name}: {reading.bits:.3f} bits [{lo:.3f}, {hi:.3f}]"
                f", accuracy {reading.accuracy:.3f}, team success {reading.success:.3f}{step}"
            )
    return Disclosure(arena.registry_name, tuple(overrides), tuple(readings))
