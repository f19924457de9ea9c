"""Synthetic data with planted effects, for testing the analysis without a GPU.

Nothing here is a result: these generators exist so that the tests (and anyone checking the
pipeline) can plant a known effect and see the statistics, cross-play, semantics and report
recover it.

* :func:`planted_ledger_records` — ledger records whose per-seed success is a planted mean
  per (spec, arena, condition) plus a shared per-seed offset (so seeds are paired) and noise.
* :class:`PlantedCode` — a population of seeds whose protocols are one base code relabeled by
  a planted element of G or Ĝ per seed; it produces self-play rollouts and evaluates any
  sender/receiver pair under a relabeling exactly (it implements
  :class:`empirics.analysis.rollouts.RolloutProducer`).
* :func:`planted_semantics` — self-play rollouts whose messages carry a chosen candidate
  meaning with a chosen reliability and nothing else.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from empirics.analysis.rollouts import CrossPlayOutcomes, SelfPlayRollouts
from theory.protocol import Relabeling, random_relabeling

__all__ = [
    "planted_ledger_records",
    "PlantedCode",
    "planted_crossplay",
    "planted_semantics",
]


def planted_ledger_records(
    effects: Mapping[tuple[str, str, str], float],
    *,
    seeds: Sequence[int] = tuple(range(25)),
    steps: int = 15_000_000,
    noise: float = 0.05,
    seed_spread: float = 0.05,
    seed: int = 0,
) -> list[dict]:
    """One record per (spec, arena, condition) of ``effects`` and seed.

    ``success = clip(mean + u_seed + noise * z, 0, 1)`` with ``u_seed ~ N(0, seed_spread^2)``
    shared by all conditions of a seed (pairing) and ``z`` standard normal.
    """
    rng = np.random.default_rng(seed)
    offset = {s: float(rng.normal(0.0, seed_spread)) for s in seeds}
    out = []
    for (spec, arena, condition), mean in effects.items():
        for s in seeds:
            value = float(np.clip(mean + offset[s] + noise * rng.standard_normal(), 0.0, 1.0))
            out.append(
                dict(
                    spec=spec,
                    arena=arena,
                    condition=condition,
                    seed=int(s),
                    steps=int(steps),
                    success=value,
                    config_hash="synthetic",
                    code_version="synthetic",
                    device="synthetic",
                    wall_s=0.0,
                )
            )
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class PlantedCode:
    """Seeds sharing one base code up to a planted relabeling each.

    Seed ``s`` sends ``m = sigma_s[c, base[c, x]]`` (with probability ``noise`` a uniform
    letter instead) and its receiver decodes ``x = base^-1[c, sigma_s^-1[c, m]]``. Episodes
    visit context ``c`` with probability ``occupancy[c]``; private information is uniform.
    """

    n_seeds: int = 8
    n_contexts: int = 4
    n_messages: int = 4
    group: str = "G"
    occupancy: tuple[float, ...] = (0.55, 0.3, 0.1, 0.05)
    noise: float = 0.0
    steps_per_episode: int = 20
    seed: int = 0

    def __post_init__(self) -> None:
        if len(self.occupancy) != self.n_contexts or abs(sum(self.occupancy) - 1) > 1e-9:
            raise ValueError("occupancy must be a distribution over the contexts")
        rng = np.random.default_rng(self.seed)
        base = np.stack([rng.permutation(self.n_messages) for _ in range(self.n_contexts)])
        sig = [
            random_relabeling(rng, self.n_contexts, self.n_messages, self.group)
            for _ in range(self.n_seeds)
        ]
        object.__setattr__(self, "_base", base)
        object.__setattr__(self, "_sigma", sig)

    @property
    def sigma(self) -> list[Relabeling]:
        """The planted relabeling of each seed."""
        return list(self._sigma)

    def true_alignment(self, sender: int, receiver: int) -> Relabeling:
        """The relabeling that makes the receiver read the sender exactly."""
        return self._sigma[receiver] * self._sigma[sender].inverse()

    def selfplay(self, seed: int, episodes: int) -> SelfPlayRollouts:
        """Self-play rollouts: every step of an episode shares its context cell."""
        rng = np.random.default_rng((self.seed, seed, episodes))
        t = self.steps_per_episode
        ctx_e = rng.choice(self.n_contexts, size=episodes, p=np.asarray(self.occupancy))
        context = np.repeat(ctx_e, t)
        episode = np.repeat(np.arange(episodes), t)
        step = np.tile(np.arange(t), episodes)
        private = np.repeat(rng.integers(0, self.n_messages, size=episodes), t)
        message = self._sigma[seed].perms[context, self._base[context, private]]
        flip = rng.random(message.size) < self.noise
        message = np.where(flip, rng.integers(0, self.n_messages, size=message.size), message)
        return SelfPlayRollouts(
            seed=seed,
            episode=episode,
            step=step,
            context=context,
            private=private,
            message=message,
            success=np.ones(episodes),
            n_contexts=self.n_contexts,
            n_private=self.n_messages,
            n_messages=self.n_messages,
            horizon=t,
        )

    def expected_success(self, sender: int, receiver: int, perms: np.ndarray) -> float:
        """Exact success of a pair under ``perms``: P(receiver decodes x), noise-free."""
        inv_base = np.argsort(self._base, axis=1)
        inv_rec = self._sigma[receiver].inverse().perms
        total = 0.0
        for c in range(self.n_contexts):
            x = np.arange(self.n_messages)
            m = perms[c, self._sigma[sender].perms[c, self._base[c, x]]]
            decoded = inv_base[c, inv_rec[c, m]]
            total += self.occupancy[c] * float(np.mean(decoded == x))
        return total

    def crossplay(self, sender_seed: int, receiver_seed: int, perms, episodes: int) -> np.ndarray:
        """Per-episode success (Bernoulli draws at :meth:`expected_success`)."""
        p = self.expected_success(sender_seed, receiver_seed, np.asarray(perms))
        rng = np.random.default_rng((self.seed, sender_seed, receiver_seed, episodes))
        return (rng.random(episodes) < p).astype(np.float64)


def planted_crossplay(code: PlantedCode, plan, *, episodes: int | None = None) -> CrossPlayOutcomes:
    """Evaluate every pair of ``plan`` on ``code``: exact success, or Bernoulli ``episodes``."""
    seeds = plan.seeds
    n = len(seeds)
    success = np.full((len(plan.maps), n, n), np.nan)
    count = np.zeros((len(plan.maps), n, n), dtype=np.int64)
    for m, name in enumerate(plan.maps):
        for a, i in enumerate(seeds):
            for b, j in enumerate(seeds):
                if a == b and name != "none":
                    continue
                perms = plan.perms[m, a, b]
                if episodes is None:
                    success[m, a, b] = code.expected_success(i, j, perms)
                    count[m, a, b] = 1
                else:
                    success[m, a, b] = code.crossplay(i, j, perms, episodes).mean()
                    count[m, a, b] = episodes
    return CrossPlayOutcomes(tuple(seeds), tuple(plan.maps), success, count)


def planted_semantics(
    *,
    seeds: Sequence[int] = tuple(range(6)),
    episodes: int = 40,
    horizon: int = 40,
    carries: str = "sector",
    reliability: float = 0.8,
    n_messages: int = 4,
    scramble: bool = True,
    seed: int = 0,
) -> list[SelfPlayRollouts]:
    """Rollouts whose code carries only ``carries`` ("sector" or "bearing").

    Each seed uses its own random relabeling of the carried value (``scramble``), so a
    decoder fitted on one seed does not transfer unaligned. Bearing, range and the aligned
    flag are drawn independently of the sector; the episode length is random.
    """
    if carries not in ("sector", "bearing"):
        raise ValueError(f"carries must be 'sector' or 'bearing', got {carries!r}")
    rng = np.random.default_rng(seed)
    out = []
    for s in seeds:
        perm = rng.permutation(n_messages) if scramble else np.arange(n_messages)
        rows: dict[str, list] = {k: [] for k in ("episode", "step", "private", "message")}
        feats: dict[str, list] = {"bearing": [], "range": [], "aligned": []}
        for e in range(episodes):
            length = int(rng.integers(horizon // 4, horizon + 1))
            sector = int(rng.integers(0, 4))
            bearing = rng.uniform(-np.pi, np.pi, size=length)
            rng_m = rng.uniform(0.0, 3.0, size=length)
            if carries == "sector":
                value = np.full(length, sector)
            else:
                value = np.clip(((bearing + np.pi) // (np.pi / 2)).astype(int), 0, 3)
            keep = rng.random(length) < reliability
            msg = np.where(keep, perm[value % n_messages], rng.integers(0, n_messages, length))
            rows["episode"].append(np.full(length, e))
            rows["step"].append(np.arange(length))
            rows["private"].append(np.full(length, sector))
            rows["message"].append(msg)
            feats["bearing"].append(bearing)
            feats["range"].append(rng_m)
            feats["aligned"].append((rng.random(length) < 0.3).astype(float))
        cat = {k: np.concatenate(v) for k, v in rows.items()}
        out.append(
            SelfPlayRollouts(
                seed=int(s),
                episode=cat["episode"],
                step=cat["step"],
                context=np.minimum(cat["step"] * 4 // horizon, 3),
                private=cat["private"],
                message=cat["message"],
                success=np.ones(episodes),
                n_contexts=4,
                n_private=4,
                n_messages=n_messages,
                horizon=horizon,
                features={k: np.concatenate(v) for k, v in feats.items()},
            )
        )
    return out
