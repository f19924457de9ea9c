"""The data that cross-play and code semantics consume, produced by the trainer's evaluation.

Two frozen containers, with validated shapes and ranges:

:class:`SelfPlayRollouts`
    greedy self-play of one trained seed on held-out episodes, one row per sender decision
    step: episode index, control step, context cell, the sender's private information (the
    hidden variable), the transmitted code, and the raw per-step features the candidate
    meanings are built from (``bearing`` in radians, signed, positive = turn left;
    ``range`` in metres; ``aligned`` as 0/1), plus each episode's success.
:class:`CrossPlayOutcomes`
    held-out success of every ordered (sender seed, receiver seed) pair under each
    alignment map: ``success[m, i, j]`` and the episode count behind it. The diagonal of
    map ``"none"`` is self-play; the other maps' diagonals are not run (0 episodes).

The producer side is the trainer's: :class:`RolloutProducer` names the two calls the
evaluation must provide (greedy self-play rollouts of a checkpoint, and the held-out success
of a sender/receiver pair with the sender's messages relabeled). Everything downstream
(:mod:`empirics.analysis.crossplay`, :mod:`empirics.analysis.semantics`, the report) works
on these containers alone and is tested on synthetic ones
(:mod:`empirics.analysis.synthetic`).

Files are ``.npz`` archives written atomically (:mod:`empirics.atomic`); an existing
file with different contents is never overwritten.
"""

from __future__ import annotations

import dataclasses
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Protocol as TypingProtocol

import numpy as np

from empirics.atomic import write_bytes_atomic

__all__ = [
    "SelfPlayRollouts",
    "CrossPlayOutcomes",
    "RolloutProducer",
    "save_selfplay",
    "load_selfplay",
    "save_crossplay",
    "load_crossplay",
    "selfplay_dir",
    "crossplay_path",
    "FEATURES",
]

#: raw per-step features the semantics candidates need
FEATURES: tuple[str, ...] = ("bearing", "range", "aligned")

_REPO = Path(__file__).resolve().parents[2]


def _int_array(name: str, a, n: int | None = None, bound: int | None = None) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-d, got shape {arr.shape}")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(f"{name} must hold integers, got dtype {arr.dtype}")
    arr = arr.astype(np.int64)
    if n is not None and arr.size != n:
        raise ValueError(f"{name} has {arr.size} entries, expected {n}")
    if arr.size and arr.min() < 0:
        raise ValueError(f"{name} holds a negative index")
    if bound is not None and arr.size and arr.max() >= bound:
        raise ValueError(f"{name} holds index {arr.max()} outside 0..{bound - 1}")
    arr.setflags(write=False)
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class SelfPlayRollouts:
    """Greedy self-play rollouts of one seed; one row per sender decision step.

    Parameters
    ----------
    seed
        Training seed of the checkpoint.
    episode, step, context, private, message
        int arrays ``[N]``: episode index (into ``success``), control step within the
        episode, context cell, the sender's private information, the transmitted code.
    success
        float ``[E]`` in [0, 1]: outcome of each episode.
    features
        ``{name: float array [N]}`` with at least :data:`FEATURES` for semantics (may be
        empty for cross-play alone).
    n_contexts, n_private, n_messages, horizon
        Sizes: context cells, private values, code alphabet, control steps per episode.
    """

    seed: int
    episode: np.ndarray
    step: np.ndarray
    context: np.ndarray
    private: np.ndarray
    message: np.ndarray
    success: np.ndarray
    n_contexts: int
    n_private: int
    n_messages: int
    horizon: int
    features: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("n_contexts", "n_private", "n_messages", "horizon"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if int(self.seed) < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")
        success = np.asarray(self.success, dtype=np.float64)
        if success.ndim != 1 or success.size == 0:
            raise ValueError("success must be a non-empty 1-d array, one entry per episode")
        if not np.all((success >= 0) & (success <= 1)):
            raise ValueError("success must lie in [0, 1]")
        success.setflags(write=False)
        n = np.asarray(self.message).size
        fields = {
            "episode": _int_array("episode", self.episode, n, success.size),
            "step": _int_array("step", self.step, n, int(self.horizon)),
            "context": _int_array("context", self.context, n, int(self.n_contexts)),
            "private": _int_array("private", self.private, n, int(self.n_private)),
            "message": _int_array("message", self.message, n, int(self.n_messages)),
        }
        feats = {}
        for k, v in dict(self.features).items():
            arr = np.asarray(v, dtype=np.float64)
            if arr.shape != (n,):
                raise ValueError(f"feature {k!r} has shape {arr.shape}, expected ({n},)")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"feature {k!r} holds non-finite values")
            arr.setflags(write=False)
            feats[str(k)] = arr
        for k, v in fields.items():
            object.__setattr__(self, k, v)
        object.__setattr__(self, "success", success)
        object.__setattr__(self, "features", feats)
        for name in ("seed", "n_contexts", "n_private", "n_messages", "horizon"):
            object.__setattr__(self, name, int(getattr(self, name)))

    @property
    def n_steps(self) -> int:
        """Rows (sender decision steps)."""
        return int(self.message.size)

    def occupancy(self) -> np.ndarray:
        """Steps per context cell, ``[n_contexts]``."""
        return np.bincount(self.context, minlength=self.n_contexts).astype(np.float64)

    def episodes(self, which: np.ndarray) -> SelfPlayRollouts:
        """The rollouts restricted to the episodes whose index is in ``which``."""
        keep = np.isin(self.episode, np.asarray(which))
        return dataclasses.replace(
            self,
            episode=self.episode[keep],
            step=self.step[keep],
            context=self.context[keep],
            private=self.private[keep],
            message=self.message[keep],
            features={k: v[keep] for k, v in self.features.items()},
        )


@dataclasses.dataclass(frozen=True, eq=False)
class CrossPlayOutcomes:
    """Held-out success of every ordered seed pair under every alignment map.

    ``success[m, i, j]``: mean success of sender ``seeds[i]`` with receiver ``seeds[j]``
    under ``maps[m]``; ``episodes[m, i, j]``: episodes behind it (0 = not run, NaN success).
    """

    seeds: tuple[int, ...]
    maps: tuple[str, ...]
    success: np.ndarray
    episodes: np.ndarray

    def __post_init__(self) -> None:
        seeds = tuple(int(s) for s in self.seeds)
        maps = tuple(str(m) for m in self.maps)
        if len(set(seeds)) != len(seeds) or len(seeds) < 2:
            raise ValueError("seeds must be at least two distinct seeds")
        if "none" not in maps:
            raise ValueError("maps must include 'none' (the unaligned pairing and self-play)")
        shape = (len(maps), len(seeds), len(seeds))
        s = np.asarray(self.success, dtype=np.float64)
        e = np.asarray(self.episodes)
        if s.shape != shape or e.shape != shape:
            raise ValueError(f"success/episodes must have shape {shape}, got {s.shape}, {e.shape}")
        e = e.astype(np.int64)
        run = e > 0
        if np.any(e < 0):
            raise ValueError("episodes must be >= 0")
        if not np.all(np.isfinite(s[run])) or np.any((s[run] < 0) | (s[run] > 1)):
            raise ValueError("success of every run pair must lie in [0, 1]")
        s = np.where(run, s, np.nan)
        s.setflags(write=False)
        e.setflags(write=False)
        object.__setattr__(self, "seeds", seeds)
        object.__setattr__(self, "maps", maps)
        object.__setattr__(self, "success", s)
        object.__setattr__(self, "episodes", e)

    def panel(self, name: str) -> np.ndarray:
        """``success[maps.index(name)]`` (an ``[S, S]`` array)."""
        if name not in self.maps:
            raise KeyError(f"no alignment map {name!r}; have {self.maps}")
        return self.success[self.maps.index(name)]


class RolloutProducer(TypingProtocol):
    """What the trainer's evaluation provides (implemented on the accelerator side).

    ``selfplay(seed, episodes)`` rolls out the checkpoint of ``seed`` greedily on held-out
    episodes; ``crossplay(sender_seed, receiver_seed, perms, episodes)`` pairs the sender of
    one checkpoint with the receiver of another, delivering ``perms[context, message]`` in
    place of each sent message, and returns per-episode success.
    """

    def selfplay(self, seed: int, episodes: int) -> SelfPlayRollouts: ...

    def crossplay(
        self, sender_seed: int, receiver_seed: int, perms: np.ndarray, episodes: int
    ) -> np.ndarray: ...


# ---------------------------------------------------------------------------------- files
def selfplay_dir(spec: str, arena: str, condition: str, root: Path | None = None) -> Path:
    """``results/rollouts/<spec>/<arena>/<condition>/`` (one ``seed<N>.npz`` per seed)."""
    return (root or _REPO / "results") / "rollouts" / spec / arena / condition


def crossplay_path(spec: str, arena: str, condition: str, root: Path | None = None) -> Path:
    """``results/crossplay/<spec>_<arena>_<condition>.npz``."""
    return (root or _REPO / "results") / "crossplay" / f"{spec}_{arena}_{condition}.npz"


def saved_runs(arenas: Sequence[str], root: Path | None = None) -> list[tuple[str, str, str]]:
    """Every ``(spec, arena, condition)`` with self-play rollouts or cross-play outcomes on
    disk, sorted: the inverse of :func:`selfplay_dir` and :func:`crossplay_path`.

    A cross-play file's stem ``<spec>_<arena>_<condition>`` is split at the longest of
    ``arenas`` it contains (specs and conditions may hold underscores, arena names are known).
    """
    base = root or _REPO / "results"
    runs = {
        (d.parent.parent.name, d.parent.name, d.name)
        for d in (base / "rollouts").glob("*/*/*")
        if d.is_dir() and any(d.glob("seed*.npz"))
    }
    for path in (base / "crossplay").glob("*.npz"):
        for arena in sorted(arenas, key=len, reverse=True):
            spec, sep, condition = path.stem.partition(f"_{arena}_")
            if sep:
                runs.add((spec, arena, condition))
                break
    return sorted(runs)


def _write_npz(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    data = buf.getvalue()
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists():
        if _same_npz(path, arrays):
            return
        raise FileExistsError(f"{path} exists with different contents; refusing to overwrite it")
    write_bytes_atomic(path, data)


def _same_npz(path: Path, arrays: Mapping[str, np.ndarray]) -> bool:
    with np.load(path, allow_pickle=False) as old:
        if set(old.files) != set(arrays):
            return False
        return all(np.array_equal(old[k], np.asarray(v), equal_nan=True) for k, v in arrays.items())


def save_selfplay(r: SelfPlayRollouts, directory: Path) -> Path:
    """Write ``directory/seed<N>.npz``; returns the path."""
    arrays = {
        "seed": np.int64(r.seed),
        "sizes": np.array([r.n_contexts, r.n_private, r.n_messages, r.horizon], dtype=np.int64),
        "episode": r.episode,
        "step": r.step,
        "context": r.context,
        "private": r.private,
        "message": r.message,
        "success": r.success,
    }
    for k, v in r.features.items():
        arrays[f"feature_{k}"] = v
    path = Path(directory) / f"seed{r.seed}.npz"
    _write_npz(path, arrays)
    return path


def load_selfplay(directory: Path) -> list[SelfPlayRollouts]:
    """Every ``seed<N>.npz`` under ``directory``, sorted by seed (empty when absent)."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    out = []
    for path in sorted(directory.glob("seed*.npz")):
        with np.load(path, allow_pickle=False) as z:
            c, x, k, h = (int(v) for v in z["sizes"])
            feats = {f[len("feature_") :]: z[f] for f in z.files if f.startswith("feature_")}
            out.append(
                SelfPlayRollouts(
                    seed=int(z["seed"]),
                    episode=z["episode"],
                    step=z["step"],
                    context=z["context"],
                    private=z["private"],
                    message=z["message"],
                    success=z["success"],
                    n_contexts=c,
                    n_private=x,
                    n_messages=k,
                    horizon=h,
                    features=feats,
                )
            )
    return sorted(out, key=lambda r: r.seed)


def save_crossplay(o: CrossPlayOutcomes, path: Path) -> Path:
    """Write the outcomes to ``path`` (refusing to replace a different file)."""
    arrays = {
        "seeds": np.array(o.seeds, dtype=np.int64),
        "maps": np.array(o.maps, dtype=np.str_),
        "success": np.asarray(o.success),
        "episodes": np.asarray(o.episodes),
    }
    _write_npz(Path(path), arrays)
    return Path(path)


def load_crossplay(path: Path) -> CrossPlayOutcomes | None:
    """The outcomes stored at ``path``, or None when there is no such file."""
    path = Path(path)
    if not path.exists():
        return None
    with np.load(path, allow_pickle=False) as z:
        return CrossPlayOutcomes(
            seeds=tuple(int(s) for s in z["seeds"]),
            maps=tuple(str(m) for m in z["maps"]),
            success=z["success"],
            episodes=z["episodes"],
        )


def concat_steps(rollouts: Sequence[SelfPlayRollouts], field: str) -> np.ndarray:
    """One per-step field concatenated over seeds (a feature name is looked up too)."""
    parts = []
    for r in rollouts:
        parts.append(getattr(r, field) if hasattr(r, field) else r.features[field])
    return np.concatenate(parts) if parts else np.zeros(0)
