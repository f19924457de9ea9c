"""Executes notebooks/t3_identifiability.ipynb end to end."""

from __future__ import annotations

import pytest


@pytest.mark.notebook
def test_t3_identifiability_notebook_runs(run_notebook):
    """The T3 notebook (table, rate and task-weight sweeps, perturbations, G vs Ĝ) runs without
    a cell error and prints the computed verdicts: non-monotone in rate and in task weight."""
    nb = run_notebook("t3_identifiability.ipynb")
    text = "".join(
        out.get("text", "")
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
    )
    assert "non-monotone: True" in text
    assert "K=3 fails at w = ['1/2'] | non-monotone: True" in text
    assert "'orbits_Ghat': 1, 'orbits_G': 4" in text
    assert "A9 load-bearing: True" in text
