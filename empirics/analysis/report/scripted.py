r"""What scripted teams and the physics alone reach, from committed measurement files: the
scripted floor on the uncoupled arena (``results/floor.json``), silent scripted followers on
the contact-rich arenas (``results/follower.json``), the disclosure of each arena
(``results/disclosure.json``) with the requirements issue 42 sets the paper's partial arena,
and the silent team's geometric ceiling there, beside what its strategy reaches in the physics
(``results/pivot.json``) and a team that knows nothing (``results/tour.json``).
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from empirics.analysis import paper_values
from empirics.analysis.report.document import Block, Heading, Paragraph, Section, Table
from empirics.analysis.report.formatting import (
    arena_label,
    interval,
    number,
    paper_plus_minus,
    plus_minus,
    success_with_n,
)
from empirics.analysis.report.main_table import paper_main
from empirics.analysis.report.seeds import has_no_records, seed_values, summary
from empirics.experiments.specs import LEGACY_PARTIAL, PARTIAL, SPECS


def floor_section(records, root: Path | None, n_boot: int) -> Section:
    """The uncoupled arena against the scripted floor, if ``results/floor.json`` exists.

    ``floor.json`` is the output of ``ratebound arena floor --json`` (``success`` and its
    ``ci95``). A condition's gain over the floor is its mean minus the floor, with the two
    95% half-widths combined in quadrature (the floor is an independent estimate).
    """
    head = Heading("Against the scripted floor on the uncoupled arena (paper `app:floor`)")
    fl = paper_values.FLOOR
    paper = f"{fl[0]:.3f} ± {fl[1]:.3f} over {fl[2]} episodes"
    path = None if root is None else Path(root) / "floor.json"
    if path is None or not path.exists():
        missing = (
            "No floor measurement (`results/floor.json`, from `ratebound arena floor --json`)."
            f" Paper floor: {paper}."
        )
        return Section((head, Paragraph(missing)), {})
    data = json.loads(path.read_text(encoding="utf-8"))
    floor = float(data["success"])
    lo, hi = (float(v) for v in data["ci95"])
    floor_hw = (hi - lo) / 2
    out: dict[str, Any] = {"floor": (floor, floor_hw), "gain": {}}
    rows = []
    for c in SPECS["main"].conditions:
        s = summary(seed_values(records, "main", "uav_ugv", c), n_boot)
        if has_no_records(s):
            rows.append([c, "0", "no records", "—"])
            continue
        hw = math.sqrt((s["hw"] if np.isfinite(s["hw"]) else 0.0) ** 2 + floor_hw**2)
        out["gain"][c] = (s["mean"] - floor, hw)
        rows.append([c, str(s["n"]), plus_minus(s["mean"], s["hw"]),
                     plus_minus(s["mean"] - floor, hw, True)])  # fmt: skip
    blocks = (
        head,
        Paragraph(f"Our floor: {plus_minus(floor, floor_hw)} (paper {paper})."),
        Table.of(("condition", "n", "success", "minus floor"), rows),
    )
    return Section(blocks, out)


def followers_section(records, root: Path | None, n_boot: int) -> Section:
    """Silent scripted followers beside learned silence, if ``results/follower.json`` exists.

    ``follower.json`` is the output of ``ratebound arena follower --json``: per arena and
    follower gain, the success of a team with no channel whose receiver follows its own
    measured velocity (``empirics.scripted.follower_policy``). It bounds from below what
    silence can reach on that arena, so a learned silent team far under it has a learning
    shortfall, not a missing channel.
    """
    head = Heading("Without a channel: scripted followers on the contact-rich arenas")
    path = None if root is None else Path(root) / "follower.json"
    if path is None or not path.exists():
        missing = (
            "No follower measurement (`results/follower.json`, from "
            "`ratebound arena follower --json`)."
        )
        return Section((head, Paragraph(missing)), {})
    data = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(data.get("arenas"), dict):
        raise ValueError(f"{path}: expected the output of `ratebound arena follower --json`")
    out: dict[str, Any] = {}
    rows = []
    for arena, by_gain in sorted(data["arenas"].items()):
        learned = success_with_n(summary(seed_values(records, "main", arena, "silence"), n_boot))
        pv = paper_main(arena, "silence")
        paper = paper_plus_minus((pv["mean"], pv["hw"])) if pv else "—"
        for gain, r in sorted(by_gain.items(), key=lambda kv: float(kv[0])):
            lo, hi = (float(v) for v in r["ci95"])
            out[(arena, float(gain))] = float(r["success"])
            scripted = f"{float(r['success']):.3f} [{lo:.3f}, {hi:.3f}] ({r['episodes']} episodes)"
            drops = f"{float(r.get('drop', math.nan)):.3f}"
            rows.append([arena_label(arena), gain, scripted, drops, learned, paper])
    blocks = (
        head,
        Paragraph(
            "The sender is the informed scripted sender; the receiver has no channel, ignores "
            "the blinded coordinates and moves along its own measured velocity times the gain "
            "(gain 0: it only lifts). Success with a Wilson 95% interval; measured by "
            f"`{data.get('command', 'ratebound arena follower')}` at code "
            f"`{data.get('code_version', 'unknown')}` on `{data.get('device', 'unknown')}`."
        ),
        Table.of(
            (
                "arena",
                "gain",
                "scripted silent success",
                "drops",
                "learned silence",
                "paper silence",
            ),
            rows,
        ),  # fmt: skip
    )
    return Section(blocks, out)


#: the issue-42 requirements of the default partial arena (see :func:`disclosure_section`)
DISCLOSURE_MAX_BITS = 0.1
INFORMED_MIN_SUCCESS = 0.95
INFORMED_EPISODES = 512

#: the measurements issue 42 asks for: (what, [(arena, overrides), ...] any of which is it)
DISCLOSURE_EXPECTED: tuple[tuple[str, tuple[tuple[str, Mapping[str, Any]], ...]], ...] = (
    ("uncoupled arena", (("uav_ugv", {}),)),
    ("partial arena (paper's; knob at non-backdrivable)", ((PARTIAL, {}),)),
    ("rigid arena", (("bihumanoid", {}),)),
    ("open channel (partial arena, `partner_blind` off)", ((PARTIAL, {"partner_blind": False}),)),
    ("knob at the earlier construction (backdrivable)",
     ((LEGACY_PARTIAL, {}), (PARTIAL, {"backdrive": 1.0}))),
)  # fmt: skip


def is_measurement(r: Mapping[str, Any], arena: str, overrides: Mapping[str, Any]) -> bool:
    """Whether the disclosure measurement ``r`` is of ``arena`` under exactly ``overrides``."""
    return str(r["arena"]) == arena and dict(r.get("overrides") or {}) == dict(overrides)


def arena_specs() -> dict[str, dict[str, Any]]:
    """``ratebound arena spec`` of the partial arena and of its earlier construction (builds
    both arenas' models once per process; a few seconds on the CPU)."""
    return {a: dict(v) for a, v in _cached_arena_specs().items()}


@functools.cache
def _cached_arena_specs() -> dict[str, dict[str, Any]]:
    from empirics.arenas import load

    return {a: dict(load(a).spec()) for a in (PARTIAL, LEGACY_PARTIAL)}


def spec_differences(specs: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Keys of the arena spec on which the partial arena and its earlier construction differ,
    ``backdrive`` (the coupling knob that tells them apart) left out."""
    a, b = specs[PARTIAL], specs[LEGACY_PARTIAL]
    return sorted(k for k in set(a) | set(b) if k != "backdrive" and a.get(k) != b.get(k))


def verdict(ok: bool | None) -> str:
    """A requirement's verdict cell."""
    return "not measured" if ok is None else ("holds" if ok else "FAILS")


def disclosure_section(root: Path | None, specs: Mapping[str, Mapping[str, Any]] | None) -> Section:
    """What the physics discloses to the blind agent (``results/disclosure.json``, written by
    ``ratebound arena disclosure --json``), and whether the default partial arena meets the
    three requirements of issue 42.

    A measurement's *bits* are :math:`\\max_{probe} [H(T) - CE]`, clipped at 0: the held-out
    cross-entropy of a classifier that predicts the target :math:`T` from the receiver's blind
    history lower-bounds :math:`I(T; \\text{history})`, so the upper end of its bootstrap 95%
    interval is what rules disclosure out. The requirements, each read from committed files:

    1. disclosure: the upper end of the 95% interval of the default partial arena's
       measurement (key ``PARTIAL``, no overrides) is at most ``DISCLOSURE_MAX_BITS``;
    2. the informed scripted team (``results/bimanual_pc_informed.json``) succeeds in at
       least ``INFORMED_MIN_SUCCESS`` of at least ``INFORMED_EPISODES`` episodes;
    3. the appendix quantities are unchanged: ``specs`` (:func:`arena_specs`) of the partial
       arena and its earlier construction agree on every key except ``backdrive``.
    """
    out: dict[str, Any] = {"measurements": {}, "requirements": {}}
    path = None if root is None else Path(root) / "disclosure.json"
    doc = json.loads(path.read_text(encoding="utf-8")) if path and path.exists() else None
    if doc is not None and not isinstance(doc.get("measurements"), dict):
        raise ValueError(f"{path}: expected the output of `ratebound arena disclosure --json`")
    meas: Mapping[str, Mapping[str, Any]] = {} if doc is None else doc["measurements"]
    blocks: list[Block] = [
        Heading("Disclosure: what the physics tells the blind agent (issue 42)"),
        Paragraph(
            "Bits about the hidden target that reach the blind agent through the physics "
            "alone: the informed scripted sender, no channel, the receiver under each probe of "
            "a fixed target-independent family; a classifier reads the target from the "
            "receiver's blind history on training episodes and is scored on others. Bits are "
            "H(target) minus its held-out cross-entropy, clipped at 0 (a lower bound on the "
            "mutual information), with a bootstrap 95% interval over episodes; the headline is "
            "the best probe."
        ),
    ]
    if not meas:
        blocks.append(Paragraph("No measurement (`results/disclosure.json`, from "
                                "`ratebound arena disclosure --json`)."))  # fmt: skip
    else:
        rows = []
        for key, r in sorted(meas.items()):
            lo, hi = (float(v) for v in r["ci95"])
            over = ", ".join(f"{k}={v}" for k, v in sorted(r.get("overrides", {}).items()))
            out["measurements"][key] = {"bits": float(r["bits"]), "ci95": (lo, hi)}
            rows.append(
                [f"`{key}`", arena_label(str(r["arena"])), over or "—",
                 interval(float(r["bits"]), lo, hi), str(r["probe"]),
                 number(float(r["best_probe_success"])), str(r["episodes"]), str(r["device"]),
                 f"`{r.get('code_version', 'unknown')}`"]
            )  # fmt: skip
        blocks.append(Table.of(
            ("measurement", "arena", "overrides", "bits [95% CI]", "headline probe",
             "best probe's team success", "episodes", "device", "code"),
            rows,
        ))  # fmt: skip
    found, out["expected"] = [], {}
    for what, options in DISCLOSURE_EXPECTED:
        keys = [k for k, r in sorted(meas.items()) if any(is_measurement(r, *o) for o in options)]
        out["expected"][what] = keys
        found.append([what, ", ".join(f"`{k}`" for k in keys) or "not measured"])
    blocks.append(Table.of(("measurement issue 42 asks for", "entry"), found))
    chosen = meas.get(PARTIAL)
    if chosen is not None:
        blocks.append(Paragraph(f"Per probe on the paper's partial arena (`{PARTIAL}`, default "
                                "settings):"))  # fmt: skip
        prow = []
        for name, q in sorted(chosen["probes"].items()):
            lo, hi = (float(v) for v in q["ci95"])
            prow.append(
                [name, interval(float(q["bits"]), lo, hi), number(float(q["raw_bits"]), sign=True),
                 number(float(q["accuracy"])), number(float(q["chance"])),
                 number(float(q["success"]))]
            )  # fmt: skip
        blocks.append(Table.of(("probe", "bits [95% CI]", "raw H − CE (unclipped)", "accuracy",
                                "chance", "team success"), prow))  # fmt: skip
    ipath = None if root is None else Path(root) / f"{PARTIAL}_informed.json"
    informed = None
    if ipath is not None and ipath.exists():
        informed = json.loads(ipath.read_text(encoding="utf-8")).get(PARTIAL)
    if informed is None:
        blocks.append(
            Paragraph(f"No informed-team measurement (`results/{PARTIAL}_informed.json`).")
        )
    else:
        lo, hi = (float(v) for v in informed["ci95"])
        blocks.append(Paragraph(
            f"The informed scripted team (engineered sender, informed receiver) on `{PARTIAL}`: "
            f"success {interval(float(informed['success']), lo, hi)} over "
            f"{informed['episodes']} episodes (95% interval as the file gives it)."
        ))  # fmt: skip
    req = out["requirements"]
    if chosen is None:
        req["disclosure"], d_txt = None, "no measurement of the default arena"
    else:
        upper = float(chosen["ci95"][1])
        req["disclosure"] = upper <= DISCLOSURE_MAX_BITS
        d_txt = f"upper end {number(upper)} bits"
    if informed is None:
        req["informed"], i_txt = None, "no measurement"
    else:
        s, n = float(informed["success"]), int(informed["episodes"])
        req["informed"] = s >= INFORMED_MIN_SUCCESS and n >= INFORMED_EPISODES
        i_txt = f"{number(s)} of {n} episodes"
    if specs is None:
        req["appendix"], a_txt = None, "arena specs not given to the report"
    else:
        diff = spec_differences(specs)
        req["appendix"] = not diff
        a_txt = (
            f"`{PARTIAL}` and `{LEGACY_PARTIAL}` agree on all {len(specs[PARTIAL]) - 1} keys "
            "but `backdrive`"
            if not diff
            else "they differ on " + ", ".join(f"`{k}`" for k in diff)
        )
    blocks.append(Table.of(
        ("requirement of the default partial arena (issue 42)", "measured", "verdict"),
        [
            [f"disclosure: upper end of the 95% interval ≤ {DISCLOSURE_MAX_BITS} bits", d_txt,
             verdict(req["disclosure"])],
            [f"informed scripted team succeeds in ≥ {INFORMED_MIN_SUCCESS} of "
             f"{INFORMED_EPISODES} episodes", i_txt, verdict(req["informed"])],
            ["appendix quantities unchanged (`ratebound arena spec`, every key but "
             "`backdrive`)", a_txt, verdict(req["appendix"])],
        ],
    ))  # fmt: skip
    blocks += silent_ceiling_blocks(root)
    return Section(tuple(blocks), out)


def silent_ceiling_blocks(root: Path | None) -> list[Block]:
    """The silent team's geometric ceiling on the paper's partial arena, from
    ``results/<PARTIAL>_silent_ceiling.json`` (``ratebound arena ceiling --json``)."""
    path = None if root is None else Path(root) / f"{PARTIAL}_silent_ceiling.json"
    if path is None or not path.exists():
        return [
            Paragraph(f"No silent-ceiling measurement (`results/{PARTIAL}_silent_ceiling.json`).")
        ]
    data = json.loads(path.read_text(encoding="utf-8"))
    rows = [
        [name, number(float(data[name]["fraction"])),
         ", ".join(str(k) for k in data[name]["reached"])]
        for name in ("level", "tilted")
    ]  # fmt: skip
    return [
        Paragraph(
            f"A silent team's geometric ceiling on `{PARTIAL}` (`ratebound arena ceiling`): the "
            "receiver parked at one point in every episode, the informed sender swinging the "
            "bar about it. Geometry only: an upper bound on what a team whose receiver parks "
            "reaches, not on a silent team whose receiver moves the same way in every episode "
            "(the tour section above)."
        ),
        Table.of(("bar", "fraction of targets", "targets reached"), rows),
        *pivot_blocks(root),
    ]


def pivot_blocks(root: Path | None) -> list[Block]:
    """The level strategy run in the physics on the paper's partial arena (``ratebound arena
    pivot``, the entry of ``results/pivot.json`` without overrides): its held-out success
    and each target's, beside the level ceiling's targets."""
    from empirics.analysis.coupling_section import matching_measurement, read_measurements

    found = None
    if root is not None:
        found = matching_measurement(read_measurements(Path(root), "pivot"), PARTIAL, {})
    if found is None:
        return [Paragraph(f"No pivot-team measurement of `{PARTIAL}` (`results/pivot.json`).")]
    e = found[1]
    per = sorted((int(t), float(v["success"])) for t, v in e["per_target"].items())
    lo, hi = e["ci95"]
    reached = [t for t, v in per if v >= 0.5]
    geometric = round(float(e["geometric_ceiling"]) * len(per))
    lost = 1.0 - float(e["success"])
    why = ""
    if len(reached) < geometric and lost > 0:
        why = (
            f"; {number(float(e['drop']) / lost)} of the episodes it loses end in a drop, the "
            "friction grip giving way during the swing"
        )
    return [
        Paragraph(
            f"The level strategy run in the physics (`ratebound arena pivot`: receiver parked "
            f"at ({e['receiver_xy'][0]:.3f}, {e['receiver_xy'][1]:.3f}), chosen among "
            f"{len(e['candidates'])} candidate points on {e['train_episodes']} training "
            f"episodes; {e['episodes']} held-out episodes, {e['device']}): success "
            f"{interval(float(e['success']), lo, hi)}, drops {number(float(e['drop']))}; "
            "per target "
            + ", ".join(f"{t}: {number(v)}" for t, v in per)
            + f". It reaches {len(reached)} of the {len(per)} targets (success >= 0.5) where "
            f"the level geometry reaches {geometric}{why}. This success takes no information, "
            "so the silence rows are read against it as well as against the ceiling."
        )
    ]


def tour_section(records, root: Path | None, n_boot: int) -> Section:
    """The team that knows nothing on the bimanual arenas, beside the learned conditions.

    ``results/tour.json`` (``ratebound arena tour --out``) holds, per arena configuration, the
    held-out success of :func:`empirics.scripted.tour_policy`: both hands carry the bar along
    one fixed loop past every target in turn. Its entries without overrides (the ``main``
    spec's arenas) are set beside each condition's learned success and mean return, since
    the learners maximise the return and the tour's detours cost reward. A condition whose
    success lies below the tour's misses a strategy that needs no information.
    """
    from empirics.analysis.coupling_section import matching_measurement, read_measurements

    head = Heading("Without any information: a tour past every target on the bimanual arenas")
    found = {}
    if root is not None:
        entries = read_measurements(Path(root), "tour")
        for arena in (PARTIAL, LEGACY_PARTIAL):
            got = matching_measurement(entries, arena, {})
            if got is not None:
                found[arena] = got[1]
    if not found:
        missing = "No tour-team measurement (`results/tour.json`, from `ratebound arena tour`)."
        return Section((head, Paragraph(missing)), {})
    out: dict[str, Any] = {}
    team_rows, learned_rows = [], []
    for arena, e in found.items():
        lo, hi = (float(v) for v in e["ci95"])
        out[arena] = float(e["success"])
        per = sorted((int(t), float(v["success"])) for t, v in e["per_target"].items())
        team_rows.append([
            arena_label(arena), f"{float(e['radius']):.3f}",
            f"{float(e['success']):.3f} [{lo:.3f}, {hi:.3f}] ({e['episodes']} episodes)",
            number(float(e["drop"])), f"{float(e['length']):.1f}",
            f"{float(e['mean_return']):.3f}" if "mean_return" in e else "—",
            ", ".join(f"{t}: {number(v)}" for t, v in per),
            ", ".join(str(int(x)) for x in e["first_pass"]),
            (f"{number(float(e['hold_drop']))} ({float(e['hold_length']):.1f})"
             if "hold_drop" in e else "—"),
        ])  # fmt: skip
        for c in SPECS["main"].conditions:
            s_ = summary(seed_values(records, "main", arena, c), n_boot)
            r_ = seed_values(records, "main", arena, c, "return")
            ret = f"{float(np.mean(list(r_.values()))):.3f}" if r_ else "—"
            below = not has_no_records(s_) and s_["mean"] + s_["hw"] < lo
            learned_rows.append([arena_label(arena), c, success_with_n(s_), ret,
                                 "yes" if below else "no"])  # fmt: skip
    device = next(iter(found.values())).get("device", "unknown")
    blocks = (
        head,
        Paragraph(
            "A bimanual episode ends at the first target the lifted bar reaches, and passing "
            "another target costs nothing. So a team that reads neither the target, the symbol "
            "nor the contact can carry the bar along one fixed loop past every target in turn "
            "(`ratebound arena tour`; the loop's radius is chosen on training episodes, success "
            f"with a Wilson 95% interval on held-out episodes, `{device}`). Its success is a "
            "floor under every condition on the same arena. The last column lifts the bar "
            "and holds it still on the training episodes: how long the grip lasts without "
            "motion. The tour needs no information, so the "
            "geometric ceiling of the Disclosure section (a receiver parked at one point) does not "
            "bound it."
        ),
        Table.of(
            (
                "arena",
                "loop radius (m)",
                "tour success",
                "drops",
                "mean length (steps)",
                "mean return",
                "per target",
                "loop passes targets at step",
                "held still: drops (mean length)",
            ),
            team_rows,
        ),  # fmt: skip
        Paragraph(
            "Each learned condition of spec `main` beside it: success (mean ± 95% t "
            "half-width), mean held-out return over seeds, and whether the success lies wholly "
            "below the tour's interval (a strategy that needs no information does better). The "
            "learners maximise the return, so a condition whose return is above the tour's "
            "while its success is below trades success for speed under its reward."
        ),
        Table.of(
            ("arena", "condition", "learned success", "mean return", "below the tour"),
            learned_rows,
        ),
    )
    return Section(blocks, out)
