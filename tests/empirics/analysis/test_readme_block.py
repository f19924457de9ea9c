"""The README's results block: computed from the ledger, written by `ratebound report`, and the
committed README agrees with the committed ledger."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest

from empirics.analysis import commands
from empirics.analysis import readme_block as B
from empirics.analysis.synthetic import planted_ledger_records
from empirics.experiments.ledger import Ledger, default_ledger_path
from empirics.experiments.specs import SPECS

ROOT = Path(__file__).resolve().parents[3]


def _block_of(text: str) -> str:
    lines = text.splitlines(keepends=True)
    begin = next(i for i, ln in enumerate(lines) if ln.startswith(B.BEGIN))
    end = next(i for i, ln in enumerate(lines) if ln.startswith(B.END))
    return "".join(lines[begin : end + 1])


def test_committed_readme_block_is_what_the_report_writes():
    """README.md's block equals the block computed from results/ledger.jsonl: after new records,
    `ratebound report` must be rerun before committing."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert _block_of(readme) == B.readme_block(Ledger(default_ledger_path()).records())


def test_headline_rows_are_the_planted_means():
    """Each cell is the mean and t half-width over the records' seeds at the main budget (a
    below-budget record does not count); the contrast pairs engineered and vq_k4 by seed."""
    arena = SPECS["main"].arenas[1]  # the partially coupled arena, whatever its construction
    effects = {("main", arena, "engineered"): 0.9, ("main", arena, "vq_k4"): 0.6}
    records = planted_ledger_records(effects, seeds=range(5), seed=2)
    records += planted_ledger_records({("main", arena, "silence"): 0.3}, seeds=range(3))
    records += planted_ledger_records({("main", arena, "oracle"): 0.0}, steps=1000)
    (row,) = [r for r in B.headline_rows(records) if r.arena == arena]
    oracle, eng, vq, silence = row.cells
    assert oracle.n == 0 and oracle.render() == "no records"
    assert (eng.n, vq.n, silence.n) == (5, 5, 3)

    def values(c):
        return [r["success"] for r in records if r["condition"] == c and r["steps"] > 1000]

    assert eng.mean == pytest.approx(np.mean(values("engineered")))
    assert row.matched_rate.mean == pytest.approx(eng.mean - vq.mean)
    assert row.matched_rate.n == 5
    assert f"{vq.mean:.3f} ± {vq.half_width:.3f} (n 5)" in B.render_block([row])


def test_replace_block_needs_both_markers_in_order():
    """A README without the markers, with two, or with END first is refused."""
    block = B.readme_block([])
    for text in ("no markers\n", f"{B.BEGIN}\n{B.BEGIN}\n{B.END}\n", f"{B.END}\n{B.BEGIN}\n"):
        with pytest.raises(ValueError, match="expected one"):
            B.replace_block(text, block)
    assert B.replace_block(f"a\n{B.BEGIN}\nx\n{B.END}\nb\n", block) == f"a\n{block}b\n"


def _report_args(tmp_path: Path, *more: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    commands.configure_cli(parser)
    results = tmp_path / "results"
    return parser.parse_args(
        [
            "--ledger", str(results / "ledger.jsonl"), "--results", str(results),
            "--no-figures", "--no-channel-rates", "--n-boot", "20", *more,
        ]
    )  # fmt: skip


def test_report_command_writes_the_block(tmp_path, capsys):
    """`ratebound report` rewrites the block of RESULTS/../README.md from the ledger and keeps
    the rest of the file; a README without markers is refused before the report is written."""
    ledger = Ledger(tmp_path / "results" / "ledger.jsonl")
    arena = SPECS["main"].arenas[0]
    effects = {("main", arena, c): m for c, m in (("vq_k4", 0.9), ("silence", 0.4))}
    ledger.extend(planted_ledger_records(effects, seeds=range(4)))
    readme = tmp_path / "README.md"
    readme.write_text(f"# front\n{B.BEGIN}\nstale\n{B.END}\nrest\n", encoding="utf-8")
    assert commands.run_cli(_report_args(tmp_path)) == 0
    text = readme.read_text(encoding="utf-8")
    assert text == "# front\n" + B.readme_block(ledger.records()) + "rest\n"
    assert "updated the results block" in capsys.readouterr().out
    readme.write_text("no block\n", encoding="utf-8")
    (tmp_path / "results" / "REPORT.md").unlink()
    assert commands.run_cli(_report_args(tmp_path)) == 2
    assert "expected one" in capsys.readouterr().err
    assert not (tmp_path / "results" / "REPORT.md").exists()
