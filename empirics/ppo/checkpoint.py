"""Checkpoints of pytrees as ``.npz`` files: exact, atomic, structure-checked.

A checkpoint stores the flattened leaves of a pytree (``arr_0``, ``arr_1``, ... in
``jax.tree_util`` order) and a JSON metadata string. Restoring needs a *template* of the
same structure (e.g. a freshly initialised training state): the template's treedef is used
to rebuild the tree, after checking that the leaf count, shapes and dtypes agree, so a
checkpoint from a different configuration is refused instead of silently misread. Typed
PRNG key arrays are stored as their raw key data and re-wrapped. Writes go to a temporary
file in the same directory and are moved into place with ``os.replace``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from empirics.atomic import replacing

_META = "__meta__"


def _is_typed_key(x: Any) -> bool:
    return hasattr(x, "dtype") and jnp.issubdtype(x.dtype, jax.dtypes.prng_key)


def _to_numpy(x: Any) -> np.ndarray:
    if _is_typed_key(x):
        x = jax.random.key_data(x)
    return np.asarray(jax.device_get(x))


def save(path: str | os.PathLike[str], tree: Any, meta: dict[str, Any] | None = None) -> Path:
    """Write ``tree`` (and JSON-able ``meta``) to ``path`` atomically; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    leaves = jax.tree_util.tree_leaves(tree)
    arrays = {f"arr_{i}": _to_numpy(x) for i, x in enumerate(leaves)}
    arrays[_META] = np.array(json.dumps(meta or {}, sort_keys=True))
    with replacing(path, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def read_meta(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The metadata stored with a checkpoint."""
    with np.load(path, allow_pickle=False) as data:
        return json.loads(str(data[_META]))


def load(path: str | os.PathLike[str], template: Any) -> tuple[Any, dict[str, Any]]:
    """Restore the tree saved at ``path`` into the structure of ``template``.

    Returns ``(tree, meta)``. Leaves come back as ``jax.Array`` with the template's
    placement (sharding) when the template leaf has one.

    Raises
    ------
    ValueError
        The checkpoint's leaf count, a shape or a dtype differs from the template's.
    """
    leaves_t, treedef = jax.tree_util.tree_flatten(template)
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data[_META]))
        n = len(data.files) - 1
        if n != len(leaves_t):
            raise ValueError(
                f"checkpoint {path} has {n} leaves, the template has {len(leaves_t)}: "
                "it was written by a different configuration"
            )
        out = []
        for i, t in enumerate(leaves_t):
            arr = data[f"arr_{i}"]
            if _is_typed_key(t):
                raw = jax.random.key_data(t)
                want_shape, dtype = tuple(raw.shape), np.dtype(raw.dtype)
            else:
                want_shape = tuple(np.shape(t))
                dtype = np.dtype(t.dtype if hasattr(t, "dtype") else np.result_type(t))
            if arr.shape != want_shape or arr.dtype != dtype:
                raise ValueError(
                    f"checkpoint {path} leaf {i}: {arr.dtype}{list(arr.shape)} does not match "
                    f"the template's {dtype}{list(want_shape)}"
                )
            x = jnp.asarray(arr)
            if _is_typed_key(t):
                x = jax.random.wrap_key_data(x, impl=jax.random.key_impl(t))
            sharding = getattr(t, "sharding", None)
            if sharding is not None:
                x = jax.device_put(x, sharding)
            out.append(x)
    return jax.tree_util.tree_unflatten(treedef, out), meta
