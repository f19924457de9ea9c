"""empirics.main_job: ``ratebound main`` strings the exact tables and a scripted run together."""

from __future__ import annotations

from empirics import main_job


def test_exact_optima_match_the_published_optima():
    """The problems the main job solves reach the published optima: Dec-Tiger to 1e-6, the
    broadcast channel to the two decimals published."""
    from theory import problems
    from theory.evaluate import solve

    for (name, horizon), published in main_job.PUBLISHED.items():
        value = float(solve(getattr(problems, name)(horizon=horizon)).exact_value)
        tolerance = 1e-6 if name == "dec_tiger" else 5e-3
        assert abs(value - published) <= tolerance, (name, horizon, value)
    assert len(main_job.exact_optima_table().splitlines()) == 1 + len(main_job.PUBLISHED)


def test_main_theory_only_runs_every_theorem_table(capsys):
    """``ratebound main --skip-arena`` exits 0 and prints the T1, T2 and T3 tables."""
    from empirics.cli import main

    assert main(["main", "--skip-arena"]) == 0
    out = capsys.readouterr().out
    for heading in ("Theory T1", "Theory T2", "Theory T3", "Exact optima"):
        assert heading in out
