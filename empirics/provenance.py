"""Provenance of a record: what configuration and what code produced it.

:func:`config_hash` names a configuration by the SHA-256 of its canonical JSON (:func:`plain`
with sorted keys), so equal settings hash equally whatever their order or container types;
:func:`code_version` names the code as ``git describe`` does, marked ``+dirty`` when the tree
differs from its commit; :func:`names_a_commit` says whether such a name points at committed
code. The trainer stamps both on every record, and the experiments layer (the ledger, the
sweep and the GPU queue) checks them; this module sits below both and imports neither.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["code_version", "config_hash", "names_a_commit", "plain"]

_REPO = Path(__file__).resolve().parents[1]


def plain(value: Any) -> Any:
    """``value`` as plain JSON types: numpy scalars and arrays, tuples and dataclasses converted,
    mapping keys required to be strings, non-finite floats refused.

    >>> plain({"a": (1, 2), "b": np.float32(0.5)})
    {'a': [1, 2], 'b': 0.5}
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise TypeError(f"mapping keys must be str, got {k!r} ({type(k).__name__})")
            out[k] = plain(v)
        return out
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if value is None or isinstance(value, str | bool | int | float):
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"non-finite float {value!r} cannot be stored in JSON")
        return value
    raise TypeError(f"value of type {type(value).__name__} is not JSON-serialisable: {value!r}")


def config_hash(cfg: Any, *, length: int = 16) -> str:
    """A stable hex digest of a configuration (dict, dataclass, or nested lists/tuples).

    The configuration is rendered as canonical JSON (sorted keys, no whitespace, tuples as
    lists, numpy scalars as Python numbers) and hashed with SHA-256; the first ``length`` hex
    digits are returned. Key order never matters:

    >>> config_hash({"a": 1, "b": [1, 2]}) == config_hash({"b": (1, 2), "a": 1})
    True
    >>> len(config_hash({"a": 1}))
    16
    """
    if not 1 <= length <= 64:
        raise ValueError(f"length must be in 1..64, got {length}")
    text = json.dumps(plain(cfg), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:length]


def code_version(repo: str | os.PathLike[str] | None = None) -> str:
    """The tree's version: ``git describe --always --tags``, with ``+dirty`` when modified.

    ``RATEBOUND_CODE_VERSION`` in the environment takes precedence (the accelerator machine
    receives the tree without ``.git``, so a launcher passes the version along); without git
    and without that variable the answer is ``"unknown"``. Git is asked read-only
    (``--no-optional-locks``), so the index is never rewritten.
    """
    env = os.environ.get("RATEBOUND_CODE_VERSION")
    if env:
        return env
    cwd = Path(repo) if repo is not None else _REPO
    try:
        out = subprocess.run(
            [
                "git",
                "--no-optional-locks",
                "describe",
                "--always",
                "--tags",
                "--dirty=+dirty",
            ],
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=20,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    version = out.stdout.strip()
    return version if out.returncode == 0 and version else "unknown"


def names_a_commit(version: str) -> bool:
    """Whether a :func:`code_version` answer names committed code (neither dirty nor unknown).

    >>> [names_a_commit(v) for v in ("5b217a9", "5b217a9+dirty", "unknown")]
    [True, False, False]
    """
    return version != "unknown" and not version.endswith("+dirty")
