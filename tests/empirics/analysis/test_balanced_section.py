"""The issue-46 report section: empty inputs, and planted codes that only Ĝ aligns."""

from __future__ import annotations

import json

import numpy as np
import pytest

from empirics.analysis import balanced_section as B
from empirics.analysis import crossplay as X
from empirics.analysis.rollouts import crossplay_path, save_crossplay, save_selfplay, selfplay_dir
from empirics.analysis.synthetic import PlantedCode, planted_crossplay


def test_no_records_anywhere(tmp_path):
    """With no ledger records and no files, every part says so and nothing fails."""
    lines, tables = B.balanced_section([], tmp_path, n_boot=100)
    text = "\n".join(lines)
    assert "No measurement yet" in text
    assert "Not computed yet" in text
    assert "No records yet." in text
    assert "No cross-play records yet" in text
    assert "No self-play rollouts yet." in text
    assert tables["crossplay"] == {} and tables["semantics"] == {}


def _planted_run(root, group):
    code = PlantedCode(n_seeds=5, group=group, occupancy=(0.25,) * 4, seed=4)
    rollouts = [code.selfplay(s, 200) for s in range(5)]
    plan = X.plan_alignments(X.estimate_protocols(rollouts), seed=1)
    out = planted_crossplay(code, plan)
    for r in rollouts:
        save_selfplay(r, selfplay_dir(B.SPEC, B.ARENA, B.CONDITION, root))
    save_crossplay(out, crossplay_path(B.SPEC, B.ARENA, B.CONDITION, root))


def test_planted_per_context_codes_give_a_positive_contrast(tmp_path):
    """Seeds differing by per-context relabelings on balanced cells: the section reports
    Ĝ − G > 0 with its interval and verdict, shares near 1/4, and pairs by distinct
    permutations summing to the 20 ordered pairs."""
    _planted_run(tmp_path, "Ghat")
    lines, tables = B.balanced_section([], tmp_path, n_boot=300)
    text = "\n".join(lines)
    res = tables["crossplay"]["analysis"]
    assert res.ghat_minus_global.estimate > 0 and res.ghat_minus_global.low > 0
    assert "per-context alignment recovers more than global alignment" in text
    occ = tables["crossplay"]["occupancy"]
    assert np.all(np.abs(occ.share - 0.25) < 0.05)
    assert sum(occ.distinct_histogram().values()) == 20
    assert "pairs with 1, 2, 3, 4:" in text


def test_planted_global_codes_leave_no_contrast(tmp_path):
    """Seeds differing by one global relabeling: both maps recover everything, the contrast
    is zero, and the verdict says the two are not distinguishable."""
    _planted_run(tmp_path, "G")
    lines, tables = B.balanced_section([], tmp_path, n_boot=300)
    g = tables["crossplay"]["analysis"].ghat_minus_global
    assert g.estimate == pytest.approx(0.0, abs=1e-9)
    assert "is not distinguishable from global alignment" in "\n".join(lines)


def test_frame_lifts_tell_world_from_body_codes():
    """A code naming the world sector has lift 0.75 on it and about 0 on the body sector on
    balanced cells; a code naming the body sector the reverse."""
    rng = np.random.default_rng(0)
    n = 4000
    context, private = rng.integers(0, 4, n), rng.integers(0, 4, n)
    from empirics.analysis.rollouts import SelfPlayRollouts

    def rolls(message):
        return SelfPlayRollouts(
            seed=0,
            episode=np.arange(n),
            step=np.zeros(n, int),
            context=context,
            private=private,
            message=message,
            success=np.ones(n),
            n_contexts=4,
            n_private=4,
            n_messages=4,
            horizon=1,
        )

    (_, w_w, w_b), (_, b_w, b_b) = B.frame_lifts(
        [rolls(private), rolls(np.mod(private - context, 4))]
    )
    assert w_w == pytest.approx(0.75, abs=0.02) and abs(w_b) < 0.05
    assert b_b == pytest.approx(0.75, abs=0.02) and abs(b_w) < 0.05


def test_training_and_files_are_read(tmp_path):
    """Ledger records of the balanced spec appear with their mean and the paired
    vq_k4 − silence contrast; the committed JSON files' numbers appear in the text."""
    recs = [
        dict(spec="balanced", arena=B.ARENA, condition=c, seed=s, steps=15_000_000, success=v)
        for c, base, noise in (
            ("vq_k4", 0.9, [0.0, 0.01, -0.01]),
            ("silence", 0.5, [0.0, 0.02, -0.02]),
            ("engineered", 1.0, [0.0, 0.0, 0.0]),
        )
        for s, v in enumerate(base + np.array(noise))
    ]
    (tmp_path / "balanced_arena.json").write_text(
        json.dumps(
            {
                "episodes": 4,
                "code_version": "x",
                "informed": {
                    "success": 1.0,
                    "ci95": [0.5, 1.0],
                    "occupancy": {"steps": [1, 1, 1, 1], "share": [0.25] * 4},
                },
                "floor": {"success": 0.5, "ci95": [0.2, 0.8], "expected": 0.5},
            }
        ).replace('"share"', '"min_episode_share": 0.25, "share"')
    )
    lines, tables = B.balanced_section(recs, tmp_path, n_boot=100)
    text = "\n".join(lines)
    assert "vq_k4 − silence, paired by seed: +0.400" in text
    assert "0.900 ± " in text
    assert "informed 1.000 [0.500, 1.000]" in text
    assert tables["training"]["vq_minus_silence"].mean == pytest.approx(0.4)


def test_no_gap_gives_no_verdict(tmp_path):
    """Seeds that never succeed leave no gap: the section says the contrast is undefined
    instead of stating a verdict."""
    from empirics.analysis.rollouts import CrossPlayOutcomes

    n = 3
    out = CrossPlayOutcomes(
        tuple(range(n)), X.MAPS, np.zeros((4, n, n)), np.full((4, n, n), 5, dtype=int)
    )
    save_crossplay(out, crossplay_path(B.SPEC, B.ARENA, B.CONDITION, tmp_path))
    text = "\n".join(B.balanced_section([], tmp_path, n_boot=100)[0])
    assert "Ĝ − G is undefined here" in text
    assert "The test of T3's empirical leg" not in text
