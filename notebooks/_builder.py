"""Shared by the ``build_*.py`` scripts: a notebook from a ``CELLS`` list, written beside them."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook


def build(cells: Sequence[tuple[str, str]]) -> nbformat.NotebookNode:
    """An unexecuted notebook of ``("md" | "code", source)`` cells, Python 3 kernel.

    Cell ids are numbered, so rebuilding an unchanged list rewrites the same file.
    """
    nb = new_notebook()
    nb.cells = [
        new_markdown_cell(src) if kind == "md" else new_code_cell(src) for kind, src in cells
    ]
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"cell-{i:02d}"
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    return nb


def write(cells: Sequence[tuple[str, str]], name: str) -> Path:
    """Write ``build(cells)`` to ``notebooks/<name>`` and return the path."""
    path = Path(__file__).resolve().parent / name
    nbformat.write(build(cells), path)
    print(f"wrote {path}")
    return path
