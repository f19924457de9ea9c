"""The report's files: ``REPORT.md`` (written atomically) and the figures under
``results/figures/``. Both are generated artifacts: a ``REPORT.md`` that does not carry the
generated header is never overwritten, nor, unless forced, one built from more records than
the ledger now holds.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from empirics.analysis.report.build import GENERATED_MARK, Report, build_report
from empirics.analysis.report.formatting import EARLIER_LABEL
from empirics.analysis.report.learners import channel_rates
from empirics.analysis.report.scripted import arena_specs
from empirics.analysis.report.seeds import seed_values
from empirics.analysis.report.warm_start import WARM_CONTROLS
from empirics.atomic import write_text_atomic
from empirics.experiments.ledger import Ledger, repository_path
from empirics.experiments.specs import ARENA_LABELS, LEGACY_PARTIAL, PARTIAL, SPECS


def draw_figures(report: Report, records, out_dir: Path) -> list[Path]:
    """Write the four figures (those with data) under ``out_dir``, figure 2 again for the
    earlier construction of the partial arena where it has main-spec records, the
    warm-start controls' figure where any control has records, and the coupling axis
    (success contrasts against measured disclosure); returns the paths."""
    from empirics.analysis import figures

    paths = []
    main = SPECS["main"]
    data = {
        a: {c: seed_values(records, "main", a, c) for c in main.conditions} for a in main.arenas
    }
    coupling = figures.fig1_coupling(data, main.arenas, ARENA_LABELS)
    paths.append(figures.save(coupling, out_dir / "fig1_coupling.png"))
    paths.append(figures.save(figures.fig2_bimodal(data[PARTIAL]), out_dir / "fig2_bimodal.png"))
    earlier = {c: seed_values(records, "main", LEGACY_PARTIAL, c) for c in main.conditions}
    if any(earlier.values()):
        fig = figures.fig2_bimodal(earlier, arena=f"partial, {EARLIER_LABEL}")
        paths.append(figures.save(fig, out_dir / "fig2_bimodal_earlier.png"))
    outcomes = report.figures.get("outcomes")
    if outcomes is not None:
        res = report.tables.get("crossplay", {}).get("analysis")
        recovered = {m: r.estimate for m, r in res.recovered.items()} if res else None
        fig = figures.fig3_crossplay(outcomes, recovered)
        paths.append(figures.save(fig, out_dir / "fig3_crossplay.png"))
    for tabs, suffix in ((report.tables, ""), (report.tables["earlier"], "_earlier")):
        ws = tabs["warmstart"]["values"]
        if suffix and not any(ws.values()):
            continue
        fig = figures.fig4_warmstart(ws["cold"], ws["warm"], ws["engineered"], ws["silence"])
        if suffix:
            name_earlier(fig)
        paths.append(figures.save(fig, out_dir / f"fig4_warmstart{suffix}.png"))
        controls = {c.short: tabs[c.spec]["values"] for c in WARM_CONTROLS}
        if any(controls.values()):
            columns = {"cold start": ws["cold"], "warm start": ws["warm"], **controls}
            refs = {"engineered": ws["engineered"], "silence": ws["silence"]}
            fig = figures.warm_controls(columns, refs)
            if suffix:
                name_earlier(fig)
            paths.append(figures.save(fig, out_dir / f"warm_controls{suffix}.png"))
    if "coupling" in report.tables:
        from empirics.analysis.coupling_section import draw_coupling_figure

        paths.append(draw_coupling_figure(report.tables["coupling"], out_dir))
    return paths


def name_earlier(fig) -> None:
    """Head each panel's title with the earlier construction's name."""
    for ax in fig.axes:
        ax.set_title(f"partial, {EARLIER_LABEL}\n{ax.get_title()}", fontsize=8)
    fig.tight_layout()


def records_reported(text: str) -> int | None:
    """How many records a generated report's header says it was built from, or None.

    >>> records_reported("Generated from `results/ledger.jsonl`: 878 records; code versions x")
    878
    """
    found = re.search(r"^Generated from .*: (\d+) records; code versions", text, re.MULTILINE)
    return int(found.group(1)) if found else None


def ledger_source(ledger_path: Path) -> str:
    """The ledger as a report names it: its path in the repository, never a machine's own
    absolute path (a ledger outside the repository goes by its file name)."""
    inside = repository_path(ledger_path)
    if inside is not None:
        return f"`{inside}`"
    return f"`{Path(ledger_path).name}` (outside the repository)"


def write_report(
    ledger_path: Path,
    results_root: Path,
    *,
    out: Path | None = None,
    figures: bool = True,
    n_boot: int = 10_000,
    rates: bool = True,
    force: bool = False,
) -> tuple[Path, list[Path]]:
    """Regenerate ``REPORT.md`` (and figures) from the ledger; returns the written paths.

    The ledger must exist (a missing path is not an empty ledger). A report at ``out`` that
    was not generated here is never replaced, nor, unless ``force``, one built from more
    records than the ledger now holds (a ledger given by mistake would otherwise replace every
    table with "no records"); either refusal comes before any figure is drawn.
    """
    records = Ledger(ledger_path, must_exist=True).records()
    out = Path(out) if out is not None else Path(results_root) / "REPORT.md"
    if out.exists():
        old = out.read_text(encoding="utf-8")
        if GENERATED_MARK not in old.splitlines()[:1]:
            raise FileExistsError(
                f"{out} exists and was not generated by `ratebound report`; refusing to "
                "overwrite it"
            )
        before = records_reported(old)
        if not force and before is not None and len(records) < before:
            raise FileExistsError(
                f"{out} was built from {before} records and {ledger_path} holds "
                f"{len(records)}; refusing to replace it with a report of fewer records "
                "(force it with `ratebound report --force`)"
            )
    rep = build_report(
        records,
        results_root=results_root,
        n_boot=n_boot,
        source=ledger_source(ledger_path),
        rates=channel_rates() if rates else None,
        specs=arena_specs(),
    )
    paths: list[Path] = []
    text = rep.markdown
    if figures:
        paths = draw_figures(rep, records, Path(results_root) / "figures")
        text += "## Figures\n\n" + "".join(
            f"![{p.stem}]({os.path.relpath(p, out.parent)})\n\n" for p in paths
        )
    write_text_atomic(out, text)
    return out, paths
