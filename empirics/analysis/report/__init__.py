"""``results/REPORT.md``: every table of the paper recomputed from the ledger, on the CPU.

:func:`build_report` reads the ledger (and, where present, the cross-play outcomes and
self-play rollouts under ``results/`` and the measurement files beside them) and returns a
:class:`Report`: the markdown text and the computed numbers of every table
(``Report.tables``), so tests can check that planted effects are recovered. Our values stand
beside the paper's, which come only from :mod:`empirics.analysis.paper_values` and sit in
columns headed "paper". Every table states the ``n`` each condition has reached; a condition
without records says so and nothing is filled in for it.

Each section computes a :class:`~empirics.analysis.report.document.Section` (its headings,
paragraphs and tables of rows, and the numbers behind them); one renderer writes it
(:mod:`~empirics.analysis.report.document`). The modules, one per family of sections:

- :mod:`~empirics.analysis.report.seeds`: per-seed values, summaries, paired contrasts, Holm;
- :mod:`~empirics.analysis.report.comparisons`: the skeleton of a condition-comparison table;
- :mod:`~empirics.analysis.report.main_table`: the main table and the matched-rate contrast;
- :mod:`~empirics.analysis.report.learners`: baselines, estimators, MAPPO, rate sweep, open
  channel;
- :mod:`~empirics.analysis.report.warm_start`: the warm start, its controls, the transfer;
- :mod:`~empirics.analysis.report.codes`: cross-play and semantics of the learned codes;
- :mod:`~empirics.analysis.report.scripted`: the scripted floor, followers, disclosure and the
  silent ceiling;
- :mod:`~empirics.analysis.report.learning`: learning curves and held-out success by target;
- :mod:`~empirics.analysis.report.coverage`: the n reached, unused records, upper bounds;
- :mod:`~empirics.analysis.report.build`: the report's order, the earlier construction's
  repeats and the hook for section modules outside the package
  (:data:`~empirics.analysis.report.build.SECTION_PROVIDERS`);
- :mod:`~empirics.analysis.report.output`: ``REPORT.md`` and the figures.

:func:`write_report` writes ``REPORT.md`` atomically and the figures under
``results/figures/``. Both are generated artifacts: a ``REPORT.md`` that does not carry the
generated header is never overwritten.
"""

from empirics.analysis.report.build import (
    GENERATED_MARK,
    SECTION_PROVIDERS,
    Report,
    build_report,
)
from empirics.analysis.report.formatting import EARLIER_LABEL
from empirics.analysis.report.learners import channel_rates
from empirics.analysis.report.learning import (
    CURVE_READINGS,
    CURVE_TOLERANCE,
    curve_at,
    curve_near,
)
from empirics.analysis.report.output import (
    draw_figures,
    ledger_source,
    records_reported,
    write_report,
)
from empirics.analysis.report.scripted import (
    DISCLOSURE_EXPECTED,
    DISCLOSURE_MAX_BITS,
    INFORMED_EPISODES,
    INFORMED_MIN_SUCCESS,
    arena_specs,
)
from empirics.analysis.report.seeds import (
    SeedValues,
    contrast_history,
    diverged_seeds,
    nonsignificant,
    seed_values,
)
from empirics.analysis.report.warm_start import WARM_CONTROLS, WarmControl

__all__ = [
    "Report",
    "build_report",
    "write_report",
    "draw_figures",
    "seed_values",
    "arena_specs",
    "channel_rates",
    "GENERATED_MARK",
    "EARLIER_LABEL",
    "SECTION_PROVIDERS",
    "CURVE_READINGS",
    "CURVE_TOLERANCE",
    "curve_at",
    "curve_near",
    "contrast_history",
    "diverged_seeds",
    "nonsignificant",
    "records_reported",
    "ledger_source",
    "SeedValues",
    "WARM_CONTROLS",
    "WarmControl",
    "DISCLOSURE_EXPECTED",
    "DISCLOSURE_MAX_BITS",
    "INFORMED_EPISODES",
    "INFORMED_MIN_SUCCESS",
]
