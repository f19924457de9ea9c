"""The parts of the report package: the document model and its renderer, the cell formats,
the condition-comparison skeleton, the earlier-construction retitling, the hook for section
providers, and the channel rates that fail loudly."""

from __future__ import annotations

import doctest
import importlib
import sys

import pytest

from empirics.analysis import report
from empirics.analysis.report import build, comparisons, document, formatting, learners
from empirics.experiments.specs import LEGACY_PARTIAL


@pytest.mark.parametrize(
    "name",
    [
        "empirics.analysis.report.document",
        "empirics.analysis.report.formatting",
        "empirics.analysis.report.learning",
        "empirics.analysis.report.output",
    ],
)
def test_doctests(name):
    """Every example in the module's docstrings gives the stated output."""
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_render_writes_each_block_then_a_blank_line():
    """Headings, paragraphs and tables each end in one blank line, a cell is written with
    str, and a provider's lines stay exactly as given."""
    section = document.Section(
        (
            document.Heading("Sub", 3),
            document.Paragraph("Text."),
            document.Table.of(["x", "n"], [["a", 3]]),
            document.Markdown(("raw",)),
        )
    )
    assert document.render(section) == [
        "### Sub", "", "Text.", "", "| x | n |", "|---|---|", "| a | 3 |", "", "raw",
    ]  # fmt: skip
    with pytest.raises(TypeError, match="not a report block"):
        document.render_block("## a string")  # type: ignore[arg-type]


def test_a_table_row_of_another_width_than_its_header_is_refused():
    """A row with a cell more or less than the header is an error at construction, naming
    both widths, instead of a shifted markdown row."""
    assert document.Table.of(("a", "b"), [[1, 2]]).rows == ((1, 2),)
    with pytest.raises(ValueError, match="a table row has 3 cells, its header 2"):
        document.Table.of(("a", "b"), [[1, 2, 3]])
    with pytest.raises(ValueError, match="a table row has 1 cells, its header 2"):
        document.Table(("a", "b"), ((1,),))


def test_cells_read_a_dash_where_there_is_no_number():
    """Missing, non-finite and seedless values format as '—', never as a number."""
    nan = float("nan")
    assert formatting.number(None) == formatting.number(nan) == "—"
    assert formatting.plus_minus(nan, 0.1) == "—"
    assert formatting.plus_minus(0.5, nan) == "0.500"
    assert formatting.contrast_cell({"n": 0}) == "—"
    assert formatting.holm_p({"n": 3, "p": nan}) == "no test (zero variance)"
    assert formatting.success_with_n({"n": 0}) == "no records"
    assert formatting.success_with_n({"n": 4, "mean": 0.25, "hw": 0.1}) == "0.250 ± 0.100 (n=4)"
    # the bound is shown only for a non-significant contrast
    assert formatting.upper_note({"n": 5, "p_holm": 0.01, "upper": 0.2}) == "—"
    assert formatting.upper_note({"n": 5, "p_holm": 0.20, "upper": 0.2}) == "+0.200"


def test_comparison_skeleton_pairs_seeds_and_fills_no_number_without_records():
    """compare() summarises each condition and Holm-adjusts each family on its own;
    condition_rows() writes lead, n, success, own and paper cells, and a condition without
    records reads 'no records' with a dash in each of its own cells."""
    a = {s: 1.0 - 0.01 * s for s in range(6)}
    b = {s: 0.1 * (s % 2) for s in range(6)}
    c = {s: 0.5 + 0.01 * s for s in range(4)}
    comparison = comparisons.compare(
        {"a": a, "b": b, "none": {}},
        {"one": {"a-b": (a, b), "c-b": (c, b)}, "other": {"a-c": (a, c)}},
        n_boot=100,
    )
    one, other = comparison.families["one"], comparison.families["other"]
    assert one["a-b"]["n"] == 6 and one["c-b"]["n"] == 4 and other["a-c"]["n"] == 4
    # a family of one is not adjusted; a family of two is (Holm never lowers a p)
    assert other["a-c"]["p_holm"] == other["a-c"]["p"]
    assert one["a-b"]["p_holm"] >= one["a-b"]["p"]
    assert comparison.tables() == {"summary": comparison.summary, **comparison.families}
    rows = comparisons.condition_rows(
        ("a", "none"),
        comparison.summary,
        lead=lambda k: [k.upper()],
        ours=lambda k: ["own"],
        n_ours=1,
        paper=lambda k: ["paper"],
    )
    assert rows[0][:2] == ["A", "6"] and rows[0][3:] == ["own", "paper"]
    assert rows[1] == ["NONE", "0", "no records", "—", "paper"]


def test_earlier_construction_becomes_a_subsection_of_its_own():
    """A section repeated on the earlier construction is retitled as a level-3 heading named
    for it, with a note that its seeds are paired within that arena only; its numbers are
    kept, and a section without a level-2 title is refused."""
    section = document.Section(
        (document.Heading("Warm start"), document.Paragraph("body")), {"x": 1}
    )
    earlier = build.on_earlier_construction(section)
    assert earlier.blocks[0] == document.Heading(f"Warm start: {formatting.EARLIER_LABEL}", 3)
    assert f"arena `{LEGACY_PARTIAL}`" in earlier.blocks[1].text
    assert earlier.blocks[2:] == section.blocks[1:] and earlier.tables == {"x": 1}
    with pytest.raises(ValueError, match="level-2 heading"):
        build.on_earlier_construction(document.Section((document.Paragraph("no title"),)))


def test_section_providers_are_hooked_in_after_semantics(monkeypatch, tmp_path):
    """Each entry of SECTION_PROVIDERS is called with the records, the results directory
    and at most 5,000 bootstrap draws; its lines appear once, after the semantics section and
    before the upper bounds, and its tables under its key. Without a results directory no
    provider runs."""
    calls = []

    def provider(records, root, n_boot):
        calls.append((len(records), root, n_boot))
        return ["## Planted provider section", "", "planted body", ""], {"planted": 7}

    providers = (*build.SECTION_PROVIDERS, ("planted", provider))
    monkeypatch.setattr(build, "SECTION_PROVIDERS", providers)
    rep = report.build_report([], results_root=tmp_path, n_boot=9_000)
    assert calls == [(0, tmp_path, 5_000)]
    assert rep.tables["planted"] == {"planted": 7}
    md = rep.markdown
    assert md.count("## Planted provider section\n\nplanted body\n") == 1
    semantics = md.index("## What the learned code carries")
    assert semantics < md.index("## Planted provider section") < md.index("## One-sided 95%")
    report.build_report([], n_boot=50)
    assert len(calls) == 1


def test_channel_rates_let_a_broken_registry_fail(monkeypatch):
    """channel_rates() does not turn a registry that cannot be read into an empty table (a
    rate column of dashes): the registry's error reaches the caller."""

    class Broken:
        @staticmethod
        def rate_table():
            raise RuntimeError("planted registry failure")

    monkeypatch.setitem(sys.modules, "empirics.channels.registry", Broken)
    with pytest.raises(RuntimeError, match="planted registry failure"):
        learners.channel_rates()


def test_public_names_stay_importable_from_the_package():
    """Every name the rest of the repository imports from empirics.analysis.report is there."""
    for name in report.__all__:
        assert hasattr(report, name), name
    for name in (
        "seed_values",
        "curve_at",
        "write_report",
        "EARLIER_LABEL",
        "build_report",
        "draw_figures",
        "nonsignificant",
        "DISCLOSURE_EXPECTED",
        "GENERATED_MARK",
    ):
        assert name in report.__all__  # fmt: skip


def test_a_warm_start_from_a_replica_says_so(tmp_path):
    """A warm start whose recorded source folder is kept with a replica.json gets a sentence
    naming the replica, both runs' code and success and the identical count; one whose
    source is the recorded run gets none."""
    import json

    from empirics.analysis.report import warm_start
    from empirics.experiments.specs import PARTIAL

    name = f"main_{PARTIAL}_engineered_seeds0-24_15000000_abcd1234"
    (tmp_path / name).mkdir()
    doc = dict(spec="main", arena=PARTIAL, condition="engineered", folder=name,
               seeds=list(range(25)), mean_success_replica=0.96, mean_success_ledger=1.0,
               identical_seeds=3, replica_code_version=["new"], replica_device=["gpu:B"],
               ledger_code_version=["old"], ledger_device=["gpu:A"])  # fmt: skip
    (tmp_path / name / "replica.json").write_text(json.dumps(doc))
    recs = [dict(spec="warmstart", arena=PARTIAL, condition="vq_k4", seed=s,
                 warm_start=f"/elsewhere/replica/{name}") for s in range(2)]  # fmt: skip
    (note,) = warm_start.source_notes(recs, "warmstart", PARTIAL, finals=[tmp_path])
    assert "replica" in note and "0.960 against the recorded 1.000" in note
    assert "3 of 25 seeds identical" in note and "new" in note and "old" in note
    plain = [{**r, "warm_start": "/elsewhere/main_other"} for r in recs]
    assert warm_start.source_notes(plain, "warmstart", PARTIAL, finals=[tmp_path]) == []
