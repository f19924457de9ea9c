"""Executes notebooks/t2_horizon.ipynb end to end."""

from __future__ import annotations

import pytest


@pytest.mark.notebook
def test_t2_horizon_notebook_runs(run_notebook):
    """The T2 notebook (loss vs horizon, fits, rho vs exponent) runs without a cell error and
    prints one fitted row per table family."""
    nb = run_notebook("t2_horizon.ipynb")
    text = "".join(
        out.get("text", "")
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
    )
    assert text.count("exponent=") == 11
