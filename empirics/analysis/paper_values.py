"""The seed paper's reported values: a labelled REFERENCE, never an output.

These numbers are transcribed from ``../shared/spec/seed-paper.tex`` so that the generated
report can print them in columns labelled "paper" beside our computed values. Nothing in the
analysis reads them to compute anything, and no construction is tuned to them.

Conventions: ``mean`` and ``hw`` are a mean and its 95% t half-width; ``iqm`` with
``(lo, hi)`` its bootstrap interval; ``p`` a Holm-corrected p-value as the paper states it
(a string where the paper gives a bound such as ``"<0.001"``, None where it gives none).

Per-arena values are keyed by the coupling regime the paper names (``"uncoupled"``,
``"partial"``, ``"rigid"``), not by a registry name: the paper's numbers describe its arenas,
and which registry arena builds each regime is :data:`empirics.experiments.specs.ARENA_LABELS`'s
business (the report maps through :func:`regime`). An arena that is not one of the paper's
(a variant, or an earlier construction of one) has no paper values.
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = [
    "SOURCE",
    "REGIMES",
    "regime",
    "MAIN",
    "MATCHED_RATE",
    "NULL_BOUND",
    "BASELINES",
    "ESTIMATOR",
    "WARMSTART",
    "MAPPO",
    "RATES",
    "CROSSPLAY",
    "OCCUPANCY",
    "SEMANTICS",
    "DECODERS",
    "FLOOR",
]

SOURCE = "seed paper (../shared/spec/seed-paper.tex)"

#: the paper's three coupling regimes, uncoupled -> rigidly coupled
REGIMES: tuple[str, ...] = ("uncoupled", "partial", "rigid")


def regime(arena: str) -> str | None:
    """The paper's regime that registry ``arena`` builds, or None when it builds none of them.

    >>> regime("bimanual_pc"), regime("bimanual"), regime("uav_ugv_balanced")
    ('partial', None, None)
    """
    from empirics.experiments.specs import ARENA_LABELS, PAPER_ARENAS

    return ARENA_LABELS[arena] if arena in PAPER_ARENAS else None


#: Table tab:main: (coupling regime, condition) -> values
MAIN: Mapping[tuple[str, str], Mapping[str, object]] = {
    ("uncoupled", "oracle"): dict(
        n=25, mean=1.000, hw=0.000, iqm=(1.000, 1.000, 1.000), vs=(1.000, 0.000), p=None
    ),
    ("uncoupled", "engineered"): dict(
        n=25, mean=0.999, hw=0.001, iqm=(1.000, 1.000, 1.000), vs=(0.999, 0.001), p="<0.001"
    ),
    ("uncoupled", "vq_k4"): dict(
        n=25, mean=0.983, hw=0.010, iqm=(0.992, 0.977, 0.999), vs=(0.983, 0.010), p="<0.001"
    ),
    ("uncoupled", "silence"): dict(
        n=25, mean=0.000, hw=0.000, iqm=(0.000, 0.000, 0.000), vs=None, p=None
    ),
    ("partial", "oracle"): dict(
        n=25, mean=0.984, hw=0.032, iqm=(1.000, 1.000, 1.000), vs=(0.490, 0.124), p="<0.001"
    ),
    ("partial", "engineered"): dict(
        n=25, mean=0.936, hw=0.076, iqm=(1.000, 1.000, 1.000), vs=(0.441, 0.129), p="<0.001"
    ),
    ("partial", "vq_k4"): dict(
        n=25, mean=0.562, hw=0.127, iqm=(0.482, 0.321, 0.719), vs=(0.068, 0.163), p="0.400"
    ),
    ("partial", "silence"): dict(
        n=25, mean=0.494, hw=0.124, iqm=(0.368, 0.297, 0.583), vs=None, p=None
    ),
    ("rigid", "oracle"): dict(
        n=25, mean=1.000, hw=0.000, iqm=(1.000, 1.000, 1.000), vs=(0.001, 0.001), p="0.982"
    ),
    ("rigid", "engineered"): dict(
        n=25, mean=1.000, hw=0.000, iqm=(1.000, 1.000, 1.000), vs=(0.001, 0.001), p="0.982"
    ),
    ("rigid", "vq_k4"): dict(
        n=25, mean=1.000, hw=0.000, iqm=(1.000, 1.000, 1.000), vs=(0.001, 0.001), p="0.982"
    ),
    ("rigid", "silence"): dict(
        n=25, mean=0.999, hw=0.001, iqm=(1.000, 1.000, 1.000), vs=None, p=None
    ),
}

#: engineered minus vq_k4, paired on seeds, Holm across the arenas: coupling regime -> values
MATCHED_RATE: Mapping[str, Mapping[str, object]] = {
    "uncoupled": dict(mean=0.017, hw=0.010, p="0.002", dz=0.68),
    "partial": dict(mean=0.374, hw=0.125, p="<0.001", dz=1.23),
    "rigid": dict(mean=0.000, hw=0.000, p=None, dz=None),
}

#: one-sided 95% upper bound of vq_k4 over silence on the partial arena, and engineered's gain
NULL_BOUND: Mapping[str, float] = {"vq_k4_upper": 0.202, "engineered_vs_silence": 0.441}

#: Table tab:baselines (uncoupled arena): condition -> values; ``vs`` is minus vq_k4
BASELINES: Mapping[str, Mapping[str, object]] = {
    "vq_k4": dict(label="DIAL + VQ (ours)", n=25, mean=0.983, hw=0.010, vs=None, p=None),
    "rial": dict(label="RIAL", n=25, mean=0.998, hw=0.003, vs=(0.016, 0.011), p="0.024"),
    "stdru_b2": dict(label="ST-DRU", n=25, mean=0.998, hw=0.002, vs=(0.016, 0.009), p="0.010"),
    "dru_b2": dict(label="DRU", n=25, mean=0.991, hw=0.005, vs=(0.009, 0.011), p="0.105"),
    "eccles": dict(
        label="Eccles biases", n=25, mean=0.931, hw=0.041, vs=(-0.052, 0.040), p="0.041"
    ),
    "ae_grounding": dict(
        label="AE-grounding", n=25, mean=0.931, hw=0.043, vs=(-0.052, 0.045), p="0.050"
    ),
    "ib_vq": dict(label="IB-VQ", n=25, mean=0.930, hw=0.036, vs=(-0.052, 0.033), p="0.015"),
}

#: the estimator follow-up on the partial arena: condition -> values
ESTIMATOR: Mapping[str, Mapping[str, object]] = {
    "rial": dict(
        n=25,
        mean=0.691,
        hw=0.129,
        vs_silence=(0.196, 0.150),
        p_silence="0.013",
        engineered_minus=(0.245, 0.121),
        p_engineered="<0.001",
    ),
    "stdru_b2": dict(
        n=25,
        mean=0.486,
        hw=0.117,
        vs_silence=(-0.008, 0.138),
        p_silence="0.904",
        engineered_minus=(0.449, 0.142),
        p_engineered="<0.001",
    ),
}

#: the warm start on the partial arena
WARMSTART: Mapping[str, object] = dict(
    n=25,
    warm=(0.857, 0.096),
    cold=(0.562, 0.127),
    warm_minus_cold=(0.295, 0.131),
    p_warm_minus_cold="<0.001",
    dz_warm_minus_cold=0.93,
    improved_worse_tied=(16, 2, 7),
    warm_vs_silence=(0.362, 0.134),
    p_warm_vs_silence="<0.001",
    dz_warm_vs_silence=1.11,
    engineered_minus_warm=(0.079, 0.092),
    p_engineered_minus_warm="0.090",
    dz_engineered_minus_warm=0.35,
    upper_engineered_minus_warm=0.155,
    # (n, warm - cold, d_z) as the seeds accumulated
    history=((12, 0.372, 1.18), (16, 0.272, 0.83), (25, 0.295, 0.93)),
)

#: MAPPO appendix: critic -> values
MAPPO: Mapping[str, Mapping[str, object]] = {
    "ippo": dict(n=25, learned=(0.562, 0.127), engineered_minus=(0.374, 0.125)),
    "mappo": dict(n=11, learned=(0.531, 0.191), engineered_minus=(0.447, 0.206)),
}

#: Table tab:rate: condition -> bits per decision (None: excluded from the rate axis)
RATES: Mapping[str, float | None] = {
    "engineered": 2.0,
    "vq_k4": 2.0,
    "cat_k4": 2.0,
    "dru_b2": 2.0,
    "stdru_b2": 2.0,
    "vq_k2": 1.0,
    "vq_k8": 3.0,
    "vq_k16": 4.0,
    "silence": 0.0,
    "oracle": None,
}

#: cross-play on the uncoupled arena: statistic -> (estimate, lo, hi)
CROSSPLAY: Mapping[str, tuple[float, float, float] | float] = {
    "selfplay": (0.980, 0.967, 0.991),
    "cross_none": (0.144, 0.123, 0.171),
    "gap": (0.836, 0.807, 0.862),
    "recovered_global": (0.173, 0.126, 0.226),
    "recovered_per_context": (0.147, 0.102, 0.196),
    "recovered_shuffled": (0.086, 0.039, 0.137),
    "ghat_minus_global": (-0.022, -0.043, -0.001),
    "p_le_zero": 0.983,
    "gap_left_at_least": 0.77,
    "distinct_perms_per_pair": 2.1,
}

#: mean time-paired steps per context cell
OCCUPANCY: tuple[float, ...] = (1270.5, 484.5, 8.8, 1.6)

#: appendix semantics table: candidate -> (NMI, lift, lo, hi, p)
SEMANTICS: Mapping[str, tuple[float, float, float, float, str]] = {
    "sector": (0.232, 0.176, 0.141, 0.213, "<0.001"),
    "bearing": (0.298, 0.167, 0.137, 0.197, "<0.001"),
    "turn_sign": (0.070, 0.058, 0.040, 0.077, "<0.001"),
    "range": (0.029, 0.021, 0.011, 0.033, "0.002"),
    "elapsed": (0.035, 0.011, 0.006, 0.017, "0.002"),
    "aligned": (0.218, 0.003, 0.000, 0.010, "0.322"),
}

#: code-to-sector decoders
DECODERS: Mapping[str, float] = {
    "within": 0.535,
    "majority": 0.445,
    "cross_unaligned": 0.271,
    "cross_aligned": 0.416,
}

#: the scripted no-channel floor on the uncoupled arena: (mean, half-width, episodes)
FLOOR: tuple[float, float, int] = (0.242, 0.037, 512)
