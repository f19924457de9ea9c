"""Executes notebooks/t1_sufficiency.ipynb end to end."""

from __future__ import annotations

import pytest


@pytest.mark.notebook
def test_t1_sufficiency_notebook_runs(run_notebook):
    """The T1 notebook (value curves, optimal vs reconstruction codes, the garble) runs without
    error and reports the garble keeping the receiver-facing law."""
    nb = run_notebook("t1_sufficiency.ipynb")
    text = "".join(
        out.get("text", "")
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
    )
    assert "law unchanged: True" in text
