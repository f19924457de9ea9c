"""One experiment spec per table or figure of the paper.

A :class:`Spec` names the arenas, the channel conditions it trains, the seeds, the step
budget, any arena overrides (``partner_blind``) and trainer options (critic, warm start). A
spec may also *borrow* conditions that another spec trains: the baselines table compares
against the main table's ``vq_k4`` seeds instead of training them again, and the warm start
compares against the main table's cold ``vq_k4``, engineered and silent seeds. Borrowed
conditions are read from the ledger under the lending spec's name and are never scheduled
twice.

Every trained (arena, condition, seed) of a spec is one :class:`Job`, whose
:attr:`Job.key` is exactly the ledger key the trainer records, so ``sweep`` can skip what is
already in the ledger.

Seeds are paired across conditions (seed ``s`` of every condition of one spec is the same
training seed), which is what licenses the paired tests of :mod:`empirics.analysis.stats`.

A *sweep* (:data:`SWEEPS`) names several specs along one axis, one spec per value, because a
ledger key holds the spec but not the arena overrides: the coupling sweep's specs
``coupling_b<backdrive>`` train the paper's partial arena at each knob value of
:data:`COUPLING_BACKDRIVE` (``ratebound sweep plan --spec coupling`` takes them all).

>>> SPECS["main"].n_jobs
300
>>> [j.condition for j in SPECS["warmstart"].jobs()][:1]
['vq_k4']
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from empirics.experiments.ledger import RecordKey, config_hash
from empirics.ppo.warm_parts import check_warm_fresh

__all__ = [
    "ARENAS",
    "ARENA_LABELS",
    "PAPER_ARENAS",
    "PARTIAL",
    "LEGACY_PARTIAL",
    "CONDITIONS",
    "PAPER_STEPS",
    "PAPER_SEEDS",
    "Spec",
    "Job",
    "EvalSpec",
    "SPECS",
    "EVAL_SPECS",
    "FIGURES",
    "get_spec",
    "COUPLING_NOISE",
    "COUPLING_BACKDRIVE",
    "coupling_spec_name",
    "coupling_point",
    "SWEEPS",
]

#: the paper's partially coupled arena: non-backdrivable arms, the contact discloses nothing
PARTIAL = "bimanual_pc"
#: the earlier construction of it (backdrivable arms, the contact discloses the target); its
#: records stay in the ledger under this name and are reported as that construction
LEGACY_PARTIAL = "bimanual"
#: registry names of the paper's arenas, uncoupled -> rigidly coupled
PAPER_ARENAS: tuple[str, ...] = ("uav_ugv", PARTIAL, "bihumanoid")
#: every arena a spec may train: the paper's, then our variants and the earlier construction
ARENAS: tuple[str, ...] = PAPER_ARENAS + ("uav_ugv_balanced", LEGACY_PARTIAL)

#: the coupling regime of each arena as the paper names it
ARENA_LABELS: Mapping[str, str] = {
    "uav_ugv": "uncoupled",
    PARTIAL: "partial",
    "bihumanoid": "rigid",
    "uav_ugv_balanced": "uncoupled (balanced)",
    LEGACY_PARTIAL: "partial, backdrivable (earlier construction)",
}

#: every channel condition a spec may name (the channels package owns their definitions)
CONDITIONS: tuple[str, ...] = (
    "oracle",
    "engineered",
    "silence",
    "vq_k2",
    "vq_k4",
    "vq_k8",
    "vq_k16",
    "cat_k4",
    "dru_b2",
    "stdru_b2",
    "rial",
    "eccles",
    "ae_grounding",
    "ib_vq",
)

#: environment steps per seed throughout the paper
PAPER_STEPS = 15_000_000
#: the 25 paired seeds of every condition
PAPER_SEEDS: tuple[int, ...] = tuple(range(25))

_BLIND = (("partner_blind", True),)
_OPEN = (("partner_blind", False),)


def _freeze(overrides: Mapping[str, Any] | tuple) -> tuple[tuple[str, Any], ...]:
    items = overrides.items() if isinstance(overrides, Mapping) else overrides
    return tuple(sorted((str(k), v) for k, v in items))


@dataclasses.dataclass(frozen=True)
class Job:
    """One trained seed: what the trainer runs and the ledger key it records."""

    spec: str
    arena: str
    condition: str
    seed: int
    steps: int
    arena_overrides: tuple[tuple[str, Any], ...] = ()
    trainer: tuple[tuple[str, Any], ...] = ()

    @property
    def key(self) -> RecordKey:
        """The ledger key of this job."""
        return RecordKey(self.spec, self.arena, self.condition, self.seed, self.steps)

    @property
    def group(self) -> tuple:
        """Jobs with one group differ only by seed and can share one vmapped program."""
        return (
            self.spec,
            self.arena,
            self.condition,
            self.steps,
            self.arena_overrides,
            self.trainer,
        )

    def config(self) -> dict[str, Any]:
        """The seed-free configuration of the job (its :func:`config_hash` input)."""
        return {
            "spec": self.spec,
            "arena": self.arena,
            "condition": self.condition,
            "steps": self.steps,
            "arena_overrides": dict(self.arena_overrides),
            "trainer": dict(self.trainer),
        }

    def config_hash(self) -> str:
        """:func:`empirics.experiments.ledger.config_hash` of :meth:`config`."""
        return config_hash(self.config())


@dataclasses.dataclass(frozen=True)
class Spec:
    """An experiment behind one table or figure of the paper.

    Parameters
    ----------
    name
        Ledger name of the spec (the ``spec`` field of its records).
    paper
        The table/figure/section of the paper it reproduces.
    arenas, conditions
        What it trains: every arena x condition x seed.
    seeds, steps
        Training seeds (paired across conditions) and environment steps per seed.
    arena_overrides
        ``{arena: ((key, value), ...)}`` passed to ``empirics.arenas.load``.
    trainer
        Trainer options: ``critic`` (``"ippo"`` default, ``"mappo"``); ``warm_start``
        ``"<spec>/<condition>"`` -- start from the final parameters of that spec's run of the
        same arena and seed; ``reinit_codebook`` -- re-initialise the channel's codebook;
        ``channel_overrides`` -- ``((field, value), ...)`` replacing the channel's
        configuration (``empirics.channels.load``) for every condition the spec trains;
        ``warm_fresh`` -- parts of a warm start taken from the cold start instead
        (``empirics.ppo.warm_parts``, sorted).
    borrows
        ``((condition, spec), ...)``: conditions read from another spec's records.
    note
        What the spec is for, in one line.
    """

    name: str
    paper: str
    arenas: tuple[str, ...]
    conditions: tuple[str, ...]
    seeds: tuple[int, ...] = PAPER_SEEDS
    steps: int = PAPER_STEPS
    arena_overrides: Mapping[str, tuple[tuple[str, Any], ...]] = dataclasses.field(
        default_factory=dict
    )
    trainer: tuple[tuple[str, Any], ...] = ()
    borrows: tuple[tuple[str, str], ...] = ()
    note: str = ""

    def __post_init__(self) -> None:
        if not self.name or not self.name.replace("_", "").isalnum():
            raise ValueError(f"spec name must be a non-empty identifier, got {self.name!r}")
        for a in self.arenas:
            if a not in ARENAS:
                raise ValueError(f"spec {self.name!r}: unknown arena {a!r}; known: {ARENAS}")
        for c in self.conditions + tuple(c for c, _ in self.borrows):
            if c not in CONDITIONS:
                raise ValueError(
                    f"spec {self.name!r}: unknown condition {c!r}; known: {CONDITIONS}"
                )
        clash = set(self.conditions) & {c for c, _ in self.borrows}
        if clash:
            raise ValueError(f"spec {self.name!r}: conditions both trained and borrowed: {clash}")
        if len(set(self.seeds)) != len(self.seeds) or any(s < 0 for s in self.seeds):
            raise ValueError(f"spec {self.name!r}: seeds must be distinct and >= 0")
        if self.steps <= 0:
            raise ValueError(f"spec {self.name!r}: steps must be positive, got {self.steps}")
        for a in self.arena_overrides:
            if a not in self.arenas:
                raise ValueError(f"spec {self.name!r}: overrides for arena {a!r} not in spec")
        over = dict(self.trainer).get("channel_overrides", ())
        if not isinstance(over, tuple) or not all(
            isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], str) for p in over
        ):
            raise ValueError(
                f"spec {self.name!r}: channel_overrides must be ((field, value), ...), got {over!r}"
            )
        opts = dict(self.trainer)
        if "warm_fresh" in opts:
            if "warm_start" not in opts:
                raise ValueError(f"spec {self.name!r}: warm_fresh needs a warm_start")
            try:
                fresh = check_warm_fresh(opts["warm_fresh"])
            except ValueError as err:
                raise ValueError(f"spec {self.name!r}: {err}") from None
            if fresh != tuple(opts["warm_fresh"]):
                raise ValueError(f"spec {self.name!r}: list warm_fresh sorted, as {fresh}")

    @property
    def n_jobs(self) -> int:
        """How many seeds this spec trains in all."""
        return len(self.arenas) * len(self.conditions) * len(self.seeds)

    @property
    def all_conditions(self) -> tuple[str, ...]:
        """Trained and borrowed conditions, trained first."""
        return self.conditions + tuple(c for c, _ in self.borrows)

    def source(self, condition: str) -> str:
        """The spec whose records hold ``condition`` for this spec's tables."""
        if condition in self.conditions:
            return self.name
        for c, s in self.borrows:
            if c == condition:
                return s
        raise KeyError(f"spec {self.name!r} has no condition {condition!r}")

    def jobs(self, seeds: tuple[int, ...] | None = None) -> list[Job]:
        """Every trained (arena, condition, seed) as a :class:`Job`, in a fixed order."""
        use = self.seeds if seeds is None else seeds
        out = []
        for arena in self.arenas:
            over = _freeze(self.arena_overrides.get(arena, ()))
            for condition in self.conditions:
                for seed in use:
                    out.append(
                        Job(
                            self.name,
                            arena,
                            condition,
                            int(seed),
                            self.steps,
                            over,
                            _freeze(self.trainer),
                        )
                    )
        return out


@dataclasses.dataclass(frozen=True)
class EvalSpec:
    """An analysis of trained checkpoints (no training): cross-play or code semantics."""

    name: str
    paper: str
    arena: str
    condition: str
    source_spec: str
    seeds: tuple[int, ...] = PAPER_SEEDS
    episodes: int = 48
    maps: tuple[str, ...] = ()
    note: str = ""


_MAIN = Spec(
    name="main",
    paper="Table 2 (tab:main), Figures 1 and 3",
    arenas=PAPER_ARENAS,
    conditions=("oracle", "engineered", "vq_k4", "silence"),
    arena_overrides={PARTIAL: _BLIND, "bihumanoid": _BLIND},
    note="success against silence on all three arenas; the matched-rate contrast",
)

_WARMSTART = Spec(
    name="warmstart",
    paper="Section 4.3 and Figure 4 (fig:warmstart)",
    arenas=(PARTIAL,),
    conditions=("vq_k4",),
    arena_overrides={PARTIAL: _BLIND},
    trainer=(("warm_start", "main/engineered"), ("reinit_codebook", True)),
    borrows=(("engineered", "main"), ("silence", "main")),
    note="vq_k4 started from the engineered run's final parameters, same seed",
)


def _warm_control(name: str, question: str, note: str, *trainer: tuple[str, Any]) -> Spec:
    """Our control of the warm start: the same spec with the ``trainer`` options added."""
    return dataclasses.replace(
        _WARMSTART,
        name=name,
        paper=f"none: our control for Section 4.3 ({question})",
        trainer=_WARMSTART.trainer + trainer,
        note=note,
    )


#: the receiver's encoder noise (m, ``proprio_noise`` of :mod:`empirics.arenas.bimanual`) at
#: every point of the coupling sweep: one realistic level (that module's docstring), so that the
#: disclosure of a knob value is graded rather than all or nothing
COUPLING_NOISE = 1e-4
#: the coupling sweep's knob values (``backdrive``), the paper's arena first and the
#: backdrivable construction last, chosen at :data:`COUPLING_NOISE` from their measured
#: disclosure alone (``results/disclosure.json``, before any learning run on them) so that the
#: points are spaced roughly evenly in bits rather than in the knob's raw value: of the values
#: measured (0, 0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1: 0.00, 0.14, 0.66, 0.89, 1.00, 1.22,
#: 1.26, 1.98 bits over 128 episodes each), the two interior ones nearest a third and two
#: thirds of the way from the end at 0 to the end at 1
#: (:func:`empirics.analysis.coupling_section.evenly_spaced_knob`)
COUPLING_BACKDRIVE: tuple[float, ...] = (0.0, 0.003, 0.3, 1.0)


def coupling_spec_name(backdrive: float) -> str:
    """The name of the coupling sweep's spec at one knob value (decimal point as ``p``).

    >>> coupling_spec_name(0.0), coupling_spec_name(0.0003), coupling_spec_name(1.0)
    ('coupling_b0', 'coupling_b0p0003', 'coupling_b1')
    """
    text = f"{float(backdrive):.8f}".rstrip("0").rstrip(".")
    if not 0.0 <= float(backdrive) <= 1.0 or float(text) != float(backdrive):
        raise ValueError(f"backdrive must be in [0, 1] with at most 8 decimals, got {backdrive!r}")
    return "coupling_b" + text.replace(".", "p")


def coupling_point(backdrive: float) -> Spec:
    """The coupling sweep's spec at one knob value: the paper's partial arena (blind receiver)
    with ``backdrive`` and :data:`COUPLING_NOISE`, trained as engineered, ``vq_k4`` and
    silence at the paper's seeds and budget."""
    over = _BLIND + (("backdrive", float(backdrive)), ("proprio_noise", COUPLING_NOISE))
    return Spec(
        name=coupling_spec_name(backdrive),
        paper="none: communication value along the coupling axis (issue 47 section 2)",
        arenas=(PARTIAL,),
        conditions=("engineered", "vq_k4", "silence"),
        arena_overrides={PARTIAL: over},
        note=f"backdrive {backdrive:g}, receiver encoder noise {COUPLING_NOISE:g} m",
    )


SPECS: Mapping[str, Spec] = {
    s.name: s
    for s in (
        _MAIN,
        Spec(
            name="baselines",
            paper="Table 3 (tab:baselines)",
            arenas=("uav_ugv",),
            conditions=("rial", "stdru_b2", "dru_b2", "eccles", "ae_grounding", "ib_vq"),
            borrows=(("vq_k4", "main"), ("silence", "main")),
            note="published 2-bit learners on the uncoupled arena, paired on the main seeds",
        ),
        Spec(
            name="estimator",
            paper="Section 4.2, 'not specific to our channel'",
            arenas=(PARTIAL,),
            conditions=("rial", "stdru_b2"),
            arena_overrides={PARTIAL: _BLIND},
            borrows=(("engineered", "main"), ("vq_k4", "main"), ("silence", "main")),
            note="the two stronger estimators carried to the partially coupled arena",
        ),
        _WARMSTART,
        _warm_control(
            "warmstart_letters",
            "the warm start's message format",
            "the warm start with the codebook started at the engineered one-hot letters",
            ("channel_overrides", (("init_codebook", "letters"),)),
        ),
        _warm_control(
            "warmstart_fresh_receiver",
            "which inherited agent blocks discovery",
            "the warm start with the receiver taken fresh: only the sender is inherited",
            ("warm_fresh", ("receiver",)),
        ),
        _warm_control(
            "warmstart_fresh_sender",
            "a trained listener, a new speaker",
            "the warm start with the sender taken fresh: only the receiver is inherited",
            ("warm_fresh", ("sender",)),
        ),
        Spec(
            name="mappo",
            paper="Appendix 'a different learner' (app:learner)",
            arenas=(PARTIAL,),
            conditions=("engineered", "vq_k4", "silence"),
            arena_overrides={PARTIAL: _BLIND},
            trainer=(("critic", "mappo"),),
            note="a centralised critic with its own engineered and silent references",
        ),
        Spec(
            name="rate_sweep",
            paper="Table 1 (tab:rate) rows vq_k2 / vq_k8 / vq_k16",
            arenas=(PARTIAL,),
            conditions=("vq_k2", "vq_k8", "vq_k16"),
            arena_overrides={PARTIAL: _BLIND},
            borrows=(("vq_k4", "main"), ("engineered", "main"), ("silence", "main")),
            note="does more rate close the matched-rate gap where it is large?",
        ),
        Spec(
            name="open_channel",
            paper="Discussion: 'the open-channel condition is unmeasured'",
            arenas=(PARTIAL, "bihumanoid"),
            conditions=("engineered", "vq_k4", "silence"),
            arena_overrides={PARTIAL: _OPEN, "bihumanoid": _OPEN},
            note="partner_blind off: the physical side channel left open (new measurement)",
        ),
        Spec(
            name="balanced",
            paper="none: T3's empirical leg on a balanced context (issue 46; paper §4.5)",
            arenas=("uav_ugv_balanced",),
            conditions=("vq_k4", "engineered", "silence"),
            note="cross-play of vq_k4 seeds (finals kept) where the context cells are balanced",
        ),
        Spec(
            name="long",
            paper="Discussion: no longer budget was tested (issue 48)",
            arenas=(PARTIAL, "bihumanoid"),
            conditions=("vq_k4", "silence"),
            seeds=tuple(range(10)),
            steps=4 * PAPER_STEPS,
            arena_overrides={PARTIAL: _BLIND, "bihumanoid": _BLIND},
            borrows=(("engineered", "main"),),
            note="PPO at 4x the paper's budget: does the shortfall to engineered (partial) "
            "and to the scripted no-channel 1.000 (rigid) close with time?",
        ),
        *map(coupling_point, COUPLING_BACKDRIVE),
    )
}

#: a sweep's name -> the specs it stands for, in order along its axis (``ratebound sweep
#: plan/run/status --spec coupling`` takes every spec of the sweep)
SWEEPS: Mapping[str, tuple[str, ...]] = {
    "coupling": tuple(coupling_spec_name(b) for b in COUPLING_BACKDRIVE),
}


EVAL_SPECS: Mapping[str, EvalSpec] = {
    "crossplay": EvalSpec(
        name="crossplay",
        paper="Section 4.5 and Figure 3 (fig:crossplay)",
        arena="uav_ugv",
        condition="vq_k4",
        source_spec="main",
        maps=("none", "global", "per_context", "shuffled"),
        note="every ordered pair of distinct seeds under each alignment map",
    ),
    "semantics": EvalSpec(
        name="semantics",
        paper="Appendix 'what the emergent code carries' (app:semantics)",
        arena="uav_ugv",
        condition="vq_k4",
        source_spec="main",
        note="lift and NMI of the code against candidate meanings; decoders",
    ),
}

#: which specs each figure of the paper draws on
FIGURES: Mapping[str, tuple[str, ...]] = {
    "fig1_coupling": ("main",),
    "fig2_bimodal": ("main",),
    "fig3_crossplay": ("crossplay",),
    "fig4_warmstart": ("warmstart", "main"),
}


def get_spec(name: str) -> Spec:
    """The spec called ``name``; a clear error lists the known ones otherwise."""
    try:
        return SPECS[name]
    except KeyError:
        raise ValueError(f"unknown spec {name!r}; known specs: {sorted(SPECS)}") from None
