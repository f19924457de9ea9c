"""Every exhaustive sweep, in one namespace: the T1 rate sweep, the T2 exponent fits and the
T3 orbit table. Each lives beside its family (``sweep_t1``, ``sweep_t2``, ``sweep_t3``); the
CLI tables (``ratebound theory t1|t2|t3``) are built from these functions.
"""

from __future__ import annotations

from enumerate.sweep_t1 import sweep as t1_sweep
from enumerate.sweep_t1 import t3_value_curve, waste_range
from enumerate.sweep_t2 import compression_loss, fit_exponent, t2_table, window_sensitivity
from enumerate.sweep_t3 import (
    credit_sweep,
    identifiability_table,
    rate_sweep,
    sequential_orbits,
    task_weight_sweep,
)

__all__ = [
    "compression_loss",
    "credit_sweep",
    "fit_exponent",
    "identifiability_table",
    "rate_sweep",
    "sequential_orbits",
    "t1_sweep",
    "t2_table",
    "t3_value_curve",
    "task_weight_sweep",
    "waste_range",
    "window_sensitivity",
]
