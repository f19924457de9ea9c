"""Executes notebooks under ``notebooks/`` end to end with nbclient (no Jupyter server)."""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"


def execute(name: str, timeout: int = 600) -> object:
    """Run ``notebooks/<name>`` top to bottom in a fresh kernel; any cell error fails the test.

    The notebook runs with the repository as working directory and the matplotlib ``Agg``
    backend, and is not written back (executing must not dirty the tree).
    """
    import nbformat
    from nbclient import NotebookClient

    path = NOTEBOOKS / name
    if not path.is_file():
        raise FileNotFoundError(f"no notebook at {path}")
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOKS.parent)}},
    )
    import os

    os.environ.setdefault("MPLBACKEND", "Agg")
    return client.execute()


@pytest.fixture
def run_notebook():
    """The ``execute`` function, as a fixture."""
    return execute
