"""The configuration of an evolution-strategies run and its budget in environment steps.

One *generation* evaluates ``population`` perturbed parameter vectors, each on ``episodes``
fresh training episodes. An episode is simulated for ``horizon + 1`` control steps whatever
its length (the held-out evaluation loop of the PPO trainer, reused as the fitness; the steps
after an episode ends start the next one and are not scored), so a generation costs

    steps_per_generation = population * episodes * (horizon + 1)

environment steps per seed, and a budget of ``total_steps`` runs
``total_steps // steps_per_generation`` generations. These are steps the physics actually
takes, the quantity PPO's ``total_steps`` counts, so the two learners compare at equal
steps (ES uses at most, not exactly, the steps it is charged: the unscored tails count).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

#: the learner name the ledger records carry
LEARNER = "es"
#: what every ES ledger spec begins with (:func:`es_spec`); no PPO spec may
SPEC_PREFIX = f"{LEARNER}_"


def es_spec(spec: str) -> str:
    """The ledger spec of an ES run under ``spec``: ``es_<spec>``, so that an ES record
    never shares a ledger key with the PPO record of the same spec, arena, condition, seed
    and budget.

    >>> es_spec("main")
    'es_main'
    """
    return SPEC_PREFIX + spec


def ppo_only(
    *, warm_start: bool, warm_fresh: bool, critic: str | None, layout: str | None
) -> tuple[str, str] | None:
    """The PPO-only setting among these that an ES run cannot honour, as ``(what, flag)``
    (what it is, and the ``ratebound train`` flag that sets it), or None.

    ES starts cold (a warm start loads PPO's finals into a PPO run), trains no critic (so
    only IPPO's, the default, is no change) and has no program layout. The one rule both the
    train command (:func:`empirics.es.commands.es_problem`) and the sweep planner apply.

    >>> ppo_only(warm_start=False, warm_fresh=False, critic="ippo", layout=None) is None
    True
    >>> ppo_only(warm_start=False, warm_fresh=False, critic="mappo", layout=None)
    ('a critic (mappo)', '--critic')
    """
    if warm_start or warm_fresh:
        return "a warm start", "--warm-start/--warm-fresh"
    if critic not in (None, "ippo"):
        return f"a critic ({critic})", "--critic"
    if layout is not None:
        return "a PPO layout", "--layout"
    return None


@functools.lru_cache(maxsize=32)
def arena_horizon(arena: str, arena_overrides: tuple[tuple[str, Any], ...] = ()) -> int:
    """Control steps of one episode of ``arena`` under ``arena_overrides``."""
    from empirics.ppo.train import load_arena

    return int(load_arena(arena, **dict(arena_overrides)).horizon)


@dataclasses.dataclass(frozen=True)
class ESConfig:
    """Every setting of an OpenAI-ES run (hashed into the ledger's ``config_hash``).

    The search distribution is ``N(theta, sigma^2 I)`` over the searched parameters (both
    actors without their log standard deviations, and the channel's own parameters);
    ``population / 2`` antithetic pairs ``theta +- sigma eps`` are drawn per generation, their
    fitnesses replaced by centred ranks in ``[-0.5, 0.5]``, and ``theta`` moved by Adam
    (``lr``) along ``g = (1 / (population sigma)) sum_i rank_i eps_i`` plus an L2 pull
    ``weight_decay * theta`` (Salimans et al., 2017).

    Attributes
    ----------
    arena, condition, arena_overrides, channel_overrides, hidden, eval_episodes : as in
        :class:`empirics.ppo.train.TrainConfig` (the same arena, channel, networks and
        held-out evaluation).
    total_steps : environment steps per seed.
    population : perturbations per generation (even: antithetic pairs).
    episodes : training episodes each perturbation is scored on.
    sigma : standard deviation of the perturbations.
    lr : Adam learning rate of the search mean.
    weight_decay : L2 coefficient added to the ES gradient.
    """

    arena: str = "bimanual_pc"
    condition: str = "vq_k4"
    arena_overrides: tuple[tuple[str, Any], ...] = ()
    channel_overrides: tuple[tuple[str, Any], ...] = ()
    total_steps: int = 15_000_000
    population: int = 256
    episodes: int = 1
    sigma: float = 0.02
    lr: float = 0.01
    weight_decay: float = 0.005
    hidden: tuple[int, ...] = (128, 128)
    eval_episodes: int = 128

    def __post_init__(self):
        for name in ("total_steps", "population", "episodes", "eval_episodes"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if self.population % 2:
            raise ValueError(f"population must be even (antithetic pairs), got {self.population}")
        for name in ("sigma", "lr"):
            if not float(getattr(self, name)) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not float(self.weight_decay) >= 0:
            raise ValueError(f"weight_decay must be >= 0, got {self.weight_decay!r}")
        if not self.hidden or any(int(w) < 1 for w in self.hidden):
            raise ValueError(f"hidden must be positive widths, got {self.hidden!r}")

    # ----------------------------------------------------------------- the session's view
    #: ES trains no critic; records say so
    critic = "none"
    learner = LEARNER

    @property
    def num_envs(self) -> int:
        """Environments one seed simulates at once: ``population * episodes``."""
        return self.population * self.episodes

    @property
    def horizon(self) -> int:
        return arena_horizon(self.arena, tuple(self.arena_overrides))

    @property
    def steps_per_generation(self) -> int:
        """``population * episodes * (horizon + 1)`` environment steps per seed."""
        return self.population * self.episodes * (self.horizon + 1)

    @property
    def generations(self) -> int:
        """Generations run: ``total_steps // steps_per_generation``."""
        return self.total_steps // self.steps_per_generation

    # the names the resumable session (empirics.ppo.session.TrainSession) reads
    @property
    def steps_per_update(self) -> int:
        return self.steps_per_generation

    @property
    def num_updates(self) -> int:
        return self.generations

    @property
    def steps_trained(self) -> int:
        """Environment steps actually charged per seed (the budget rounded down)."""
        return self.generations * self.steps_per_generation

    def check_budget(self) -> None:
        """Raise ValueError when ``total_steps`` buys not even one generation."""
        if self.generations < 1:
            raise ValueError(
                f"total_steps = {self.total_steps} is less than one generation "
                f"(population * episodes * (horizon + 1) = {self.steps_per_generation})"
            )

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["arena_overrides"] = [list(p) for p in self.arena_overrides]
        d["channel_overrides"] = [list(p) for p in self.channel_overrides]
        d["hidden"] = list(self.hidden)
        d["learner"] = LEARNER
        d["algorithm"] = "open_es"
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ESConfig:
        d = {k: v for k, v in d.items() if k not in ("learner", "algorithm")}
        d["arena_overrides"] = tuple(tuple(p) for p in d.get("arena_overrides", ()))
        d["channel_overrides"] = tuple(tuple(p) for p in d.get("channel_overrides", ()))
        d["hidden"] = tuple(d.get("hidden", (128, 128)))
        return cls(**d)
