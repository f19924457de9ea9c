"""Checkpoints of pytrees as ``.npz`` files: exact, atomic, structure-checked.

A checkpoint stores the flattened leaves of a pytree (``arr_0``, ``arr_1``, ... in
``jax.tree_util`` order) and a JSON metadata string. Restoring needs a *template* of the
same structure (e.g. a freshly initialised training state): the template's treedef is used
to rebuild the tree, after checking that the leaf count, shapes and dtypes agree, so a
checkpoint from a different configuration is refused instead of silently misread. Typed
PRNG key arrays are stored as their raw key data and re-wrapped. Writes go to a temporary
file in the same directory and are moved into place with ``os.replace``.

A *compact* checkpoint (:func:`compact`) keeps only some leaves, for instance a run's final
actors without their critics, which is all that cross-play and the semantics read and about
half the bytes; :func:`save` with ``keep`` writes one directly (a training state without
the environment state its next update recomputes, :meth:`empirics.ppo.train.Trainer.resume_leaves`).
Its metadata lists the kept leaf indices and the full tree's leaf count; :func:`load` refuses
it unless the caller says which missing leaves may come from the template (``fill_missing``:
True for any, or a mask per leaf), so a reader that needs a critic (a warm start) can never be
handed a fresh one silently.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from empirics.atomic import replacing

_META = "__meta__"
#: metadata keys of a compact checkpoint: kept leaf indices, and the full tree's leaf count
KEPT, TOTAL = "kept_leaves", "leaves_total"


def _is_typed_key(x: Any) -> bool:
    return hasattr(x, "dtype") and jnp.issubdtype(x.dtype, jax.dtypes.prng_key)


def _to_numpy(x: Any) -> np.ndarray:
    if _is_typed_key(x):
        x = jax.random.key_data(x)
    return np.asarray(jax.device_get(x))


def save(
    path: str | os.PathLike[str],
    tree: Any,
    meta: dict[str, Any] | None = None,
    *,
    keep: Sequence[bool] | None = None,
) -> Path:
    """Write ``tree`` (and JSON-able ``meta``) to ``path`` atomically; returns the path.

    ``keep`` (one flag per leaf, ``jax.tree_util`` order) writes a compact checkpoint of the
    flagged leaves alone; keeping every leaf writes a full one.

    Raises
    ------
    ValueError
        ``keep`` has another length than the tree's leaves, or keeps none.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    leaves = jax.tree_util.tree_leaves(tree)
    meta = dict(meta or {})
    kept = list(range(len(leaves)))
    if keep is not None:
        if len(keep) != len(leaves) or not any(keep):
            raise ValueError(
                f"keep flags {sum(map(bool, keep))} of {len(keep)} leaves, the "
                f"tree has {len(leaves)}: nothing or the wrong tree to keep"
            )
        if not all(keep):
            kept = [i for i, k in enumerate(keep) if k]
            meta.update({KEPT: kept, TOTAL: len(leaves)})
    arrays = {f"arr_{j}": _to_numpy(leaves[i]) for j, i in enumerate(kept)}
    _write(path, arrays, meta)
    return path


def _write(path: Path, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
    """``arrays`` and ``meta`` as one ``.npz`` at ``path``, atomically."""
    arrays = {**arrays, _META: np.array(json.dumps(meta, sort_keys=True))}
    with replacing(path, "wb") as fh:
        np.savez(fh, **arrays)


def read_meta(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The metadata stored with a checkpoint."""
    with np.load(path, allow_pickle=False) as data:
        return json.loads(str(data[_META]))


def load(
    path: str | os.PathLike[str],
    template: Any,
    *,
    fill_missing: bool | Sequence[bool] = False,
) -> tuple[Any, dict[str, Any]]:
    """Restore the tree saved at ``path`` into the structure of ``template``.

    Returns ``(tree, meta)``. Leaves come back as ``jax.Array`` with the template's
    placement (sharding) when the template leaf has one. A compact checkpoint's missing
    leaves are the template's own, and only where ``fill_missing`` allows: True for every
    leaf, or a flag per template leaf (``jax.tree_util`` order).

    Raises
    ------
    ValueError
        The checkpoint's leaf count, a shape or a dtype differs from the template's, or it is
        compact and misses a leaf that ``fill_missing`` does not allow.
    """
    leaves_t, treedef = jax.tree_util.tree_flatten(template)
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data[_META]))
        stored = len(data.files) - 1
        if KEPT in meta:
            if fill_missing is False:
                raise ValueError(
                    f"checkpoint {path} is compact (it keeps {stored} of {meta[TOTAL]} leaves): "
                    "this reader needs a full one, e.g. the run's finals from the machine that "
                    "trained it"
                )
            n, kept = int(meta[TOTAL]), [int(i) for i in meta[KEPT]]
        else:
            n, kept = stored, list(range(stored))
        if n != len(leaves_t) or len(kept) != stored:
            raise ValueError(
                f"checkpoint {path} has {n} leaves, the template has {len(leaves_t)}: "
                "it was written by a different configuration"
            )
        if fill_missing is not True and len(kept) < n:
            _check_fillable(path, template, set(range(n)) - set(kept), fill_missing)
        arrays = {i: data[f"arr_{j}"] for j, i in enumerate(kept)}
        out = []
        for i, t in enumerate(leaves_t):
            if i not in arrays:  # placed as a loaded leaf is, so a program sees one signature
                sharding = getattr(t, "sharding", None)
                out.append(t if sharding is None else jax.device_put(t, sharding))
                continue
            arr = arrays[i]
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


def compact(
    path: str | os.PathLike[str], template: Any, keep: Callable[[tuple[str, ...]], bool]
) -> tuple[int, int]:
    """Rewrite the full checkpoint at ``path`` in place, keeping the leaves whose key path
    (the names of ``jax.tree_util.tree_flatten_with_path`` of ``template``) satisfies
    ``keep``; the kept arrays are byte-identical. Returns ``(bytes before, bytes after)``.

    Raises
    ------
    ValueError
        The checkpoint does not match ``template`` (:func:`load`), is compact already, or
        ``keep`` keeps every leaf or none.
    """
    path = Path(path)
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data[_META]))
        if KEPT in meta:
            raise ValueError(f"checkpoint {path} is compact already")
        arrays = [data[f"arr_{i}"] for i in range(len(data.files) - 1)]
    load(path, template)  # the shape and dtype check against the template
    paths = [_key_names(kp) for kp, _ in jax.tree_util.tree_flatten_with_path(template)[0]]
    kept = [i for i, names in enumerate(paths) if keep(names)]
    if not kept or len(kept) == len(paths):
        raise ValueError(f"keeping {len(kept)} of {len(paths)} leaves of {path} compacts nothing")
    before = path.stat().st_size
    out = {f"arr_{j}": arrays[i] for j, i in enumerate(kept)}
    _write(path, out, {**meta, KEPT: kept, TOTAL: len(paths)})
    return before, path.stat().st_size


def _check_fillable(path: Path, template: Any, missing: set[int], fillable: Sequence[bool]) -> None:
    """Refuse a compact checkpoint that misses a leaf the template may not stand in for."""
    named = jax.tree_util.tree_flatten_with_path(template)[0]
    if len(fillable) != len(named):
        raise ValueError(
            f"fill_missing flags {len(fillable)} leaves, the template has {len(named)}"
        )
    refused = [i for i in sorted(missing) if not fillable[i]]
    if refused:
        names = ", ".join("/".join(_key_names(named[i][0])) for i in refused[:3])
        raise ValueError(
            f"checkpoint {path} leaves out {len(refused)} leaves that this reader cannot take "
            f"from the template ({names}{', ...' if len(refused) > 3 else ''})"
        )


def _key_names(key_path: Any) -> tuple[str, ...]:
    """The names along a pytree key path (dict keys, attribute names, indices as text)."""
    names = []
    for k in key_path:
        for attr in ("key", "name", "idx"):
            if hasattr(k, attr):
                names.append(str(getattr(k, attr)))
                break
        else:
            names.append(str(k))
    return tuple(names)
