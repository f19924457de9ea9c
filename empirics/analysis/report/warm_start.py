"""The warm start (paper §4.3, Figure 4), our three controls of it, and the inherited agents
under fresh channels before any update (``results/transfer/``).

Holm families: the three warm-start contrasts; the four contrasts of each control.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from empirics.analysis import paper_values
from empirics.analysis.report.document import Heading, Paragraph, Section, Table
from empirics.analysis.report.formatting import (
    number,
    p_value,
    paper_plus_minus,
    plus_minus,
    upper_note,
)
from empirics.analysis.report.main_table import matched_path
from empirics.analysis.report.seeds import (
    contrast,
    contrast_dict,
    contrast_history,
    has_no_records,
    holm_pairs,
    seed_values,
    summary,
)
from empirics.experiments.specs import SPECS

CONTRAST_HEADER = ("contrast", "n paired", "mean", "p (Holm)", "d_z",
                   "one-sided 95% upper (if n.s.)")  # fmt: skip


def contrast_cells(c: Mapping[str, Any]) -> list[str]:
    """n, mean ± half-width, Holm p, d_z and the bound if non-significant of one contrast."""
    if c["n"] == 0:
        return ["0", "no paired seeds", "—", "—", "—"]
    return [str(c["n"]), plus_minus(c["mean"], c["hw"], True), p_value(c["p_holm"]),
            number(c["dz"], 2), upper_note(c)]  # fmt: skip


def source_notes(records, spec: str, arena: str, finals=None) -> list[str]:
    """What a spec's warm starts on ``arena`` started from, where that is a replica
    (:mod:`empirics.experiments.replica`): one sentence per replica source, from the
    ``replica.json`` of the recorded ``warm_start`` folder or of the kept folder of its name
    under ``finals`` (default ``results/checkpoints``); empty where every source is the
    recorded run itself."""
    from empirics.experiments.replica import read_replica
    from empirics.experiments.runner import default_finals_dirs

    where = default_finals_dirs() if finals is None else tuple(Path(d) for d in finals)
    paths = sorted(
        {
            str(r["warm_start"])
            for r in records
            if r.get("spec") == spec and r.get("arena") == arena and r.get("warm_start")
        }
    )
    notes = []
    for path in paths:
        doc = next(
            (d for d in map(read_replica, (Path(path), *(w / Path(path).name for w in where)))
             if d is not None),
            None,
        )  # fmt: skip
        if doc is None:
            continue
        n = len(doc["seeds"])
        notes.append(
            f"Its sources are a replica of `{doc['spec']}`'s `{doc['condition']}` run on "
            f"`{doc['arena']}` (folder `{doc['folder']}`): the recorded run's final parameters "
            f"were never kept, so that configuration was trained again (code "
            f"{', '.join(doc['replica_code_version'])}, {', '.join(doc['replica_device'])}; the "
            f"recorded run: {', '.join(doc['ledger_code_version'])}, "
            f"{', '.join(doc['ledger_device'])}). The replica's success is "
            f"{number(doc['mean_success_replica'])} against the recorded "
            f"{number(doc['mean_success_ledger'])}, {doc['identical_seeds']} of {n} seeds "
            "identical; the contrasts pair with the recorded runs."
        )
    return notes


def warmstart_section(records, n_boot: int, arena: str | None = None) -> Section:
    """The warm start against the cold start (the main table's ``vq_k4``), silence and the
    engineered sender, paired by seed; the paper's values beside ours."""
    arena = arena or SPECS["warmstart"].arenas[0]
    warm = seed_values(records, "warmstart", arena, "vq_k4")
    cold = seed_values(records, "main", arena, "vq_k4")
    eng = seed_values(records, "warmstart", arena, "engineered")
    sil = seed_values(records, "warmstart", arena, "silence")
    h = holm_pairs(
        {"warm-cold": (warm, cold), "warm-silence": (warm, sil), "engineered-warm": (eng, warm)}
    )
    # the main table's matched-rate contrast again (both sides come from spec main)
    ec = {**contrast_dict(contrast(eng, cold)), "same_as": matched_path(arena)}
    out = {
        "warm": summary(warm, n_boot),
        "cold": summary(cold, n_boot),
        "contrasts": h,
        "engineered-cold": ec,
        "values": {"warm": warm, "cold": cold, "engineered": eng, "silence": sil},
    }
    pw = paper_values.WARMSTART
    head = Heading("Warm start: discovery, not representation (paper §4.3, Figure 4)")
    if has_no_records(out["warm"]):
        return Section((head, Paragraph("No warm-start records yet.")), out)
    rows = [
        ["warm start", str(out["warm"]["n"]), plus_minus(out["warm"]["mean"], out["warm"]["hw"]),
         paper_plus_minus(pw["warm"])],
        ["cold start (main)", str(out["cold"].get("n", 0)),
         plus_minus(out["cold"].get("mean", math.nan), out["cold"].get("hw", math.nan)),
         paper_plus_minus(pw["cold"])],
    ]  # fmt: skip

    def contrast_row(name, key, paper_key, upper_paper="—"):
        return [name, *contrast_cells(h[key]), paper_plus_minus(pw[paper_key], True),
                pw[f"p_{paper_key}"], f"{pw[f'dz_{paper_key}']:.2f}", upper_paper]  # fmt: skip

    crows = [
        contrast_row("warm − cold", "warm-cold", "warm_minus_cold"),
        contrast_row("warm − silence", "warm-silence", "warm_vs_silence"),
        contrast_row("engineered − warm", "engineered-warm", "engineered_minus_warm",
                     f"{pw['upper_engineered_minus_warm']:+.3f}"),
    ]  # fmt: skip
    blocks = [
        head,
        Table.of(("condition", "n", "success", "paper"), rows),
        Table.of(CONTRAST_HEADER + ("paper", "paper p", "paper d_z", "paper upper"), crows),
        *map(Paragraph, source_notes(records, "warmstart", arena)),
    ]
    wc = h["warm-cold"]
    if wc["n"]:
        i, w_, t = pw["improved_worse_tied"]
        blocks.append(
            Paragraph(
                f"Per seed, warm start improves on {wc['improved']}, is worse on {wc['worse']} "
                f"and ties on {wc['tied']} of {wc['n']} (paper: {i} / {w_} / {t} of "
                f"{pw['n']}). Engineered minus cold on the same arena: "
                f"{plus_minus(ec.get('mean', math.nan), ec.get('hw', math.nan), True)}, "
                f"one-sided upper {number(ec.get('upper'), sign=True)}."
            )
        )
        hist = contrast_history(warm, cold)
        out["history"] = hist
        if len(hist) > 1:
            ours = "; ".join(f"n = {n}: {number(m, sign=True)} (d_z {number(dz, 2)})"
                             for n, m, dz in hist)  # fmt: skip
            paper = "; ".join(f"n = {n}: {m:+.3f} (d_z {dz:.2f})" for n, m, dz in pw["history"])
            blocks.append(
                Paragraph(
                    "Warm − cold as the paired seeds accumulated (in the order recorded): "
                    f"{ours} (paper: {paper})."
                )
            )
    return Section(tuple(blocks), out)


@dataclasses.dataclass(frozen=True)
class WarmControl:
    """One of our controls of the warm start: a spec that changes one thing about it."""

    spec: str
    short: str
    title: str
    explain: str


#: our controls of the warm start (none is in the paper), in the report's order
WARM_CONTROLS: tuple[WarmControl, ...] = (
    WarmControl(
        "warmstart_letters",
        "letters",
        "Warm start with the codebook at the engineered letters",
        "The warm start above gives the inherited receiver fresh Gaussian codewords, a message "
        "form it never heard; here the codebook starts at the one-hot letters the engineered "
        "sender wrote (`init_codebook = letters`), and which letter a state gets is still the "
        "fresh sender's choice.",
    ),
    WarmControl(
        "warmstart_fresh_receiver",
        "fresh receiver",
        "Warm start with a fresh receiver",
        "The warm start with the receiver taken from the cold start of the same seed "
        "(`warm_fresh = receiver`): only the sender's motor policy and critic are inherited, "
        "so a gain over the warm start locates its failure in the inherited listener.",
    ),
    WarmControl(
        "warmstart_fresh_sender",
        "fresh sender",
        "Warm start with a fresh sender",
        "The warm start with the sender taken from the cold start of the same seed "
        "(`warm_fresh = sender`): a listener trained on the engineered letters and a new "
        "speaker, the question the paper's warm start asks without the inherited sender's "
        "motor policy.",
    ),
)


def warm_control_section(
    records, n_boot: int, control: WarmControl, arena: str | None = None
) -> Section:
    """One control of the warm start beside the warm start, the cold start, silence and the
    engineered sender, paired by seed with Holm within the control. The paper has no such
    run; every number here is ours."""
    arena = arena or SPECS[control.spec].arenas[0]
    mine = seed_values(records, control.spec, arena, "vq_k4")
    warm = seed_values(records, "warmstart", arena, "vq_k4")
    cold = seed_values(records, "main", arena, "vq_k4")
    eng = seed_values(records, control.spec, arena, "engineered")
    sil = seed_values(records, control.spec, arena, "silence")
    h = holm_pairs(
        {
            "control-warm": (mine, warm),
            "control-cold": (mine, cold),
            "control-silence": (mine, sil),
            "engineered-control": (eng, mine),
        }
    )
    out = {"control": summary(mine, n_boot), "contrasts": h, "values": mine}
    blocks: list = [Heading(f"{control.title} (our control, not in the paper)"),
                    Paragraph(control.explain)]  # fmt: skip
    if has_no_records(out["control"]):
        blocks.append(Paragraph(f"No records of this control yet (spec `{control.spec}`)."))
        return Section(tuple(blocks), out)
    mean = plus_minus(out["control"]["mean"], out["control"]["hw"])
    blocks.append(
        Table.of(
            ("condition", "n", "success"),
            [[f"warm start, {control.short}", str(out["control"]["n"]), mean]],
        )
    )
    rows = []
    for name, key in (
        (f"{control.short} − warm start (Gaussian codebook)", "control-warm"),
        (f"{control.short} − cold start (main)", "control-cold"),
        (f"{control.short} − silence", "control-silence"),
        (f"engineered − {control.short}", "engineered-control"),
    ):
        c = h[key]
        tally = "—" if c["n"] == 0 else f"{c['improved']} / {c['worse']} / {c['tied']}"
        rows.append([name, *contrast_cells(c), tally])
    blocks.append(Table.of(CONTRAST_HEADER + ("better / worse / tied",), rows))
    blocks.extend(map(Paragraph, source_notes(records, control.spec, arena)))
    return Section(tuple(blocks), out)


def solved_histogram_cell(doc: Mapping[str, Any], arena: str, episodes: int, per_seed) -> str:
    """``"a / b / c / d / e"``: seeds solving 0..4 targets (:mod:`empirics.analysis.targets`),
    with ``+ k unexplained`` / ``+ k ambiguous`` appended; ``"—"`` without counts."""
    from empirics.analysis.targets import (
        SolvedTargets,
        counts_for,
        solved_histogram,
        solved_targets,
    )

    counts = counts_for(doc, arena, episodes)
    if not counts or any(s not in counts for s in per_seed):
        return "—"
    rows = []
    for seed, v in per_seed.items():
        rec = {"seed": seed, "success": v["success"], "eval_episodes": episodes}
        try:
            rows.append(solved_targets(rec, counts[seed]))
        except ValueError:  # not a whole number of episodes: no target set explains it
            rows.append(SolvedTargets(seed, float(v["success"]), tuple(counts[seed]), ()))
    hist = solved_histogram(rows)
    extra = "".join(
        f" + {hist[name]} {name}" for name in ("ambiguous", "unexplained") if hist[name]
    )
    return " / ".join(str(hist[str(k)]) for k in range(5)) + extra


def transfer_section(root: Path | None) -> Section:
    """The inherited agents under fresh channels before any update (``results/transfer``,
    written by ``ratebound transfer --json``): the first point of every warm start. Where
    ``results/held_out_targets.json`` holds the source arena's counts, each row also says
    how many targets each seed's team solves."""
    from empirics.analysis.targets import read_counts
    from empirics.analysis.transfer import summarise

    head = Heading("Before any update: the inherited agents with fresh channels", 3)
    paths = [] if root is None else sorted((Path(root) / "transfer").glob("*.json"))
    if not paths:
        missing = "No measurement (`results/transfer/`, from `ratebound transfer --json`)."
        return Section((head, Paragraph(missing)), {})
    counts_doc = read_counts(Path(root) / "held_out_targets.json")
    out: dict[str, Any] = {}
    rows = []
    for path in paths:
        doc = json.loads(path.read_text(encoding="utf-8"))
        per = {lab: {int(s): v for s, v in seeds.items()} for lab, seeds in doc["per_seed"].items()}
        out[path.stem] = {lab: summarise(v) for lab, v in per.items()}
        config = doc.get("source", {}).get("config", {})
        arena, episodes = config.get("arena", ""), int(config.get("eval_episodes", 128))
        for t in doc["targets"]:
            sm = out[path.stem][t["label"]]
            over = ", ".join(f"{k}={v}" for k, v in t["channel_overrides"]) or "—"
            solved = solved_histogram_cell(counts_doc, arena, episodes, per[t["label"]])
            rows.append(
                [f"`{doc['run_dir']}`", t["label"], t["condition"], over, str(sm["n"]),
                 plus_minus(sm["mean"], sm["hw"]), solved]
            )  # fmt: skip
    blocks = (
        head,
        Paragraph(
            "Each source run's final agents, scored on its own held-out episodes with a channel "
            "freshly initialised from each seed's key (the state a warm start begins from):"
        ),
        Table.of(
            (
                "source run",
                "target",
                "channel",
                "overrides",
                "n",
                "success before any update",
                "seeds solving 0 / 1 / 2 / 3 / 4 targets",
            ),
            rows,
        ),  # fmt: skip
    )
    return Section(blocks, out)
