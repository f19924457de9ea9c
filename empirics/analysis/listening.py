"""The listening team: what a team without a channel reaches by reading the contact once.

The disclosure meter (:mod:`empirics.analysis.disclosure`) bounds how many bits about the
target reach the blind receiver; it does not say whether a team can act on them. This module
measures that directly, as an achieved success on held-out episodes, so that a learned silent
team can be read against what its arena lets a silent team reach:

1. Roll the meter's probes (informed sender, target-independent receiver) on ``train``
   episodes and fit, per probe, the one-observation decoder of
   :func:`empirics.analysis.disclosure.fit_one_step_decoder` (recorded step and L2 strength
   chosen by cross-validated log-loss), and run the schedule below on the same training
   episodes with the true target in place of the guess. The probe kept is the one whose
   cross-validated decoding accuracy times that schedule success (the success it predicts)
   is largest: the whole choice spends training episodes only. (Decoding well is not enough:
   a late read or a probe that drags the bar costs the schedule more than it gains.) One more
   candidate, :data:`NO_PROBE`, listens to nothing: the informed team on the most frequent
   training target from step 0 (the frequency decoder, the schedule at step 0), so a probe is
   kept only where its predicted success beats the guess that needs no contact at all.
2. On fresh episodes run :func:`empirics.scripted.listening_policy`: the probe until the
   chosen control step ``s``, then the decoder's guess, the sender pausing ``s`` control steps
   so that the hands move in lockstep, then the informed team on the guess.

Reported with Wilson 95% intervals over the held-out episodes: the team's ``success``; the
decoder's ``accuracy`` on the observations those episodes show at ``s`` (the same keys
reproduce them exactly); and ``schedule_success``, the same schedule with the true target in
place of the guess, which is what the pause and the probing cost by themselves. Roughly
``success ~ accuracy x schedule_success``: a guess that is wrong sends the two hands to
different places.

Where nothing the receiver sees varies with the target under a probe, that probe's decoder is
the training frequencies (a fixed guess, read at step 0), so on an arena that discloses nothing
the team solves about the share of episodes of one target.

The team is a lower bound on what a silent team can reach on the arena (one read, one
linear decoder, one fixed schedule), and it keeps its guess in memory; the trainer's
memoryless networks would have to hold it in the receiver's own posture.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import jax
import numpy as np

from empirics import scripted
from empirics.analysis import disclosure
from empirics.arenas.base import MESSAGE_SLOTS, MultiAgentArena

__all__ = ["NO_PROBE", "Listening", "oracle_guess", "measure"]

#: the candidate that reads nothing: one fixed guess (the most frequent training target)
NO_PROBE = "none"


def oracle_guess(obs: jax.Array, symbol: jax.Array) -> jax.Array:
    """The true target (the engineered symbol): the schedule's own ceiling, a diagnostic."""
    return symbol


@dataclasses.dataclass(frozen=True)
class Listening:
    """One arena configuration's listening team, with the evidence for its choice."""

    arena: str
    overrides: tuple[tuple[str, Any], ...]
    probe: str
    step: int
    c: float
    success: float
    ci95: tuple[float, float]
    accuracy: float
    accuracy_ci95: tuple[float, float]
    schedule_success: float
    schedule_ci95: tuple[float, float]
    train_episodes: int
    episodes: int
    #: per probe tried: its decoder's control step, cross-validated loss (nats) and accuracy,
    #: and the schedule's success on the training episodes
    candidates: tuple[tuple[str, int, float, float, float], ...]

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["overrides"] = dict(self.overrides)
        d["fixed_guess"] = self.probe == NO_PROBE
        for k in ("ci95", "accuracy_ci95", "schedule_ci95"):
            d[k] = list(d[k])
        d["candidates"] = {
            p: {"step": s, "cv_loss": loss, "cv_accuracy": acc, "train_schedule_success": sch}
            for p, s, loss, acc, sch in self.candidates
        }
        return d


def _success(arena: MultiAgentArena, policy: scripted.Policy, key: jax.Array, n: int) -> float:
    """The share of ``n`` first episodes of ``key`` that ``policy`` solves."""
    return float(np.mean(np.asarray(scripted.evaluate(arena, policy, key, n)["success"])))


def _rate(hits: np.ndarray) -> tuple[float, tuple[float, float]]:
    n = int(hits.size)
    return float(hits.mean()), scripted.wilson_interval(int(hits.sum()), n)


def measure(
    arena: MultiAgentArena,
    *,
    overrides: Sequence[tuple[str, Any]] = (),
    train_episodes: int = 256,
    episodes: int = 256,
    seed: int = 0,
    stride: int = 2,
    probes: Sequence[disclosure.Probe] | None = None,
    progress: Callable[[str], None] | None = None,
) -> Listening:
    """Fit the decoders on ``train_episodes`` probe episodes, keep the best probe, and score
    the listening team on ``episodes`` fresh ones (module docstring)."""
    if train_episodes < 16 or episodes < 1:
        raise ValueError(
            f"need >= 16 training episodes and >= 1 episode, got {train_episodes}, {episodes}"
        )
    say = progress or (lambda _line: None)
    n_values = int(arena.config.n_targets)
    width = arena.observation_size[arena.receiver] - MESSAGE_SLOTS
    probes = tuple(probes or disclosure.probe_family(arena))
    k_train, k_eval = jax.random.split(jax.random.key(seed))
    trains = disclosure.probe_histories(arena, probes, k_train, train_episodes, stride=stride)
    fitted = []
    for probe, train in zip(probes, trains):
        dec = disclosure.fit_one_step_decoder(
            train["history"], train["target"], n_values, width, rng=np.random.default_rng(seed)
        )
        schedule = scripted.listening_policy(
            arena, probe.make(arena), oracle_guess, dec.index * stride
        )
        sched = _success(arena, schedule, k_train, train_episodes)
        fitted.append((probe.name, probe, dec, sched))
        say(
            f"{probe.name}: step {dec.index * stride}, cv accuracy {dec.cv_accuracy:.3f}, "
            f"schedule on training episodes {sched:.3f}"
        )
    fixed = disclosure.fit_frequency_decoder(
        trains[0]["target"], n_values, width, rng=np.random.default_rng(seed)
    )
    # read at step 0 the schedule is the informed team itself
    sched = _success(arena, scripted.informed_policy(arena), k_train, train_episodes)
    fitted.append((NO_PROBE, probes[0], fixed, sched))
    say(f"{NO_PROBE}: fixed guess, cv accuracy {fixed.cv_accuracy:.3f}, informed team {sched:.3f}")
    # on a tie (a probe whose decoder is the frequencies too) the fixed guess is kept
    name, probe, dec, _ = max(fitted, key=lambda f: (f[2].cv_accuracy * f[3], f[0] == NO_PROBE))
    step = dec.index * stride

    def guess(obs, symbol):
        return dec.guess(obs[:width])

    team = scripted.listening_policy(arena, probe.make(arena), guess, step)
    out = scripted.evaluate(arena, team, k_eval, episodes)
    schedule = scripted.listening_policy(arena, probe.make(arena), oracle_guess, step)
    out_sched = scripted.evaluate(arena, schedule, k_eval, episodes)
    (held,) = disclosure.probe_histories(arena, (probe,), k_eval, episodes, stride=stride)
    obs = held["history"].reshape(episodes, -1, width)[:, dec.index]
    success, ci = _rate(np.asarray(out["success"]))
    accuracy, acc_ci = _rate(dec.predict(obs) == held["target"])
    sched, sched_ci = _rate(np.asarray(out_sched["success"]))
    say(
        f"{arena.registry_name} listening through {name} at step {step}: success "
        f"{success:.3f} [{ci[0]:.3f}, {ci[1]:.3f}], accuracy {accuracy:.3f}, schedule {sched:.3f}"
    )
    return Listening(
        arena=arena.registry_name,
        overrides=tuple(overrides),
        probe=name,
        step=step,
        c=dec.c,
        success=success,
        ci95=ci,
        accuracy=accuracy,
        accuracy_ci95=acc_ci,
        schedule_success=sched,
        schedule_ci95=sched_ci,
        train_episodes=train_episodes,
        episodes=episodes,
        candidates=tuple(
            (n, d.index * stride, d.cv_loss, d.cv_accuracy, sch) for n, _, d, sch in fitted
        ),
    )
