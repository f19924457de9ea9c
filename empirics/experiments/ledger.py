"""The append-only results ledger: one JSON object per line, one line per trained seed.

A record is identified by its key ``(spec, arena, condition, seed, steps)``. The ledger never
holds two records with one key: appending a record whose key is already present raises
:class:`DuplicateRecordError` when the two are identical and :class:`ConflictingRecordError`
when they differ, so a re-run can neither double-count a seed nor silently replace a result.

Every write is atomic. Under an exclusive lock on the ledger's directory
(:func:`exclusive_lock`, so any number of processes may append to one ledger) the current
file is read, the new lines are validated against it, and ``old contents + new lines`` is
written to a temporary file in the same directory, flushed to disk and moved over the ledger
with :func:`os.replace`. An interrupted writer therefore leaves either the old ledger or the
new one, never a partial record. A ledger that nevertheless ends in a torn line (written by
some other tool, or truncated in transit) is reported by the reader with
:class:`TornRecordError` naming the line; nothing is repaired or dropped silently. A line
that names one field twice is refused too (JSON would keep the last value unseen).

A path that holds no ledger is an empty ledger to a writer, which creates the file; a reading
command opens it with ``must_exist=True`` instead (:class:`MissingLedgerError`), so a typo in a
path is an error rather than an empty result.

Required fields and their types (extra JSON fields, e.g. ``return`` or ``throughput``, are
kept as they are; a seed whose parameters went non-finite carries ``diverged: true`` and
None for the metrics it cannot have, see :mod:`empirics.ppo.divergence`):

============== ========= =====================================================
field          type      meaning
============== ========= =====================================================
spec           str       the experiment spec (see :mod:`empirics.experiments.specs`)
arena          str       registry name of the arena
condition      str       channel condition (``vq_k4``, ``engineered``, ...)
seed           int >= 0  training seed
steps          int > 0   the spec's environment-step budget per seed (a trainer
                         that rounds to whole updates keeps the budget here and
                         may add the steps taken as ``steps_trained``)
success        float     evaluation success rate, in [0, 1]
config_hash    str       :func:`config_hash` of the run's configuration
code_version   str       :func:`code_version` of the tree that ran
device         str       the machine that ran it
wall_s         float     wall-clock seconds of the run, >= 0
============== ========= =====================================================

>>> import tempfile, os
>>> d = tempfile.mkdtemp()
>>> led = Ledger(os.path.join(d, "ledger.jsonl"))
>>> rec = dict(spec="main", arena="uav_ugv", condition="silence", seed=0, steps=1000,
...            success=0.25, config_hash="abc", code_version="v0", device="cpu", wall_s=1.5)
>>> led.append(rec)
>>> led.has(("main", "uav_ugv", "silence", 0, 1000)), len(led.records())
(True, 1)
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from empirics.provenance import code_version, config_hash, names_a_commit
from empirics.provenance import plain as _plain

__all__ = [
    "REQUIRED_FIELDS",
    "KEY_FIELDS",
    "RecordKey",
    "LedgerError",
    "InvalidRecordError",
    "DuplicateRecordError",
    "ConflictingRecordError",
    "TornRecordError",
    "MissingLedgerError",
    "Ledger",
    "exclusive_lock",
    "validate_record",
    "record_key",
    "code_version",
    "names_a_commit",
    "config_hash",
    "default_ledger_path",
    "ledger_for_writing",
    "repository_path",
]

#: fields that identify a record; at most one record per key
KEY_FIELDS: tuple[str, ...] = ("spec", "arena", "condition", "seed", "steps")

#: every required field and the check applied to it
REQUIRED_FIELDS: tuple[str, ...] = KEY_FIELDS + (
    "success",
    "config_hash",
    "code_version",
    "device",
    "wall_s",
)

_STR_FIELDS = ("spec", "arena", "condition", "config_hash", "code_version", "device")

_REPO = Path(__file__).resolve().parents[2]


class RecordKey(NamedTuple):
    """The identity of a ledger record."""

    spec: str
    arena: str
    condition: str
    seed: int
    steps: int


class LedgerError(ValueError):
    """Base class of every ledger error."""


class InvalidRecordError(LedgerError):
    """A record that is missing a required field or holds a value of the wrong type/range."""


class DuplicateRecordError(LedgerError):
    """A record identical to one already in the ledger."""


class ConflictingRecordError(LedgerError):
    """A record whose key is already in the ledger with different contents."""


class TornRecordError(LedgerError):
    """The ledger's last line is incomplete (no newline, or not parseable JSON)."""


class MissingLedgerError(LedgerError):
    """No ledger where one must be read, or no ledger named where one would be written."""


def default_ledger_path() -> Path:
    """``results/ledger.jsonl`` in the repository that holds this module."""
    return _REPO / "results" / "ledger.jsonl"


def ledger_for_writing(path: str | os.PathLike[str] | None, cwd: Path | None = None) -> Path:
    """The ledger a training command appends to: ``path`` where one is named.

    Without one, the repository's own ``results/ledger.jsonl``, but only for a command run
    from the repository's root folder (``cwd``, default the current one), where that is the
    path ``results/ledger.jsonl`` names; from anywhere else a run must name its ledger, so that
    no scratch or test run lands among the paper's records unasked.

    Raises
    ------
    MissingLedgerError
        No ``path``, and ``cwd`` is not the repository's root.
    """
    if path is not None:
        return Path(path)
    here = (Path.cwd() if cwd is None else Path(cwd)).resolve()
    if here == _REPO:
        return default_ledger_path()
    raise MissingLedgerError(
        f"no ledger named, and {here} is not the repository's root ({_REPO}): pass "
        f"--ledger PATH (the project's is --ledger {default_ledger_path()})"
    )


def repository_path(path: str | os.PathLike[str]) -> str | None:
    """``path`` relative to the repository's root (POSIX form), or None outside it.

    >>> repository_path(default_ledger_path())
    'results/ledger.jsonl'
    >>> repository_path("/") is None
    True
    """
    try:
        return Path(path).resolve().relative_to(_REPO).as_posix()
    except ValueError:
        return None


@contextlib.contextmanager
def exclusive_lock(
    path: str | os.PathLike[str], on_wait: Callable[[], None] | None = None
) -> Iterator[None]:
    """Hold an exclusive ``fcntl.flock`` on ``path`` (a file or directory that exists).

    Every process that takes the lock on the same ``path`` waits for the one holding it; the
    lock goes with the process (released on exit, however it ends). ``on_wait`` is called
    once, before waiting, where another process holds the lock. A ledger is locked through its
    directory, since each write replaces the file itself (a new inode) and a lock on the old
    file would not exclude a writer that opened the new one.
    """
    fd = os.open(path, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if on_wait is not None:
                on_wait()
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases its lock


def _is_int(value: Any) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)


def _is_real(value: Any) -> bool:
    return (
        isinstance(value, int | float | np.integer | np.floating)
        and not isinstance(value, bool | np.bool_)
        and math.isfinite(float(value))
    )


def validate_record(record: Mapping[str, Any]) -> dict[str, Any]:
    """Check one record and return it as a plain JSON dict.

    Raises
    ------
    InvalidRecordError
        A required field is missing, a string field is empty or not a string, ``seed`` is not
        a non-negative int, ``steps`` not a positive int, ``success`` not a finite number in
        [0, 1], ``wall_s`` not a finite number >= 0, or some value is not JSON-serialisable.
    """
    if not isinstance(record, Mapping):
        raise InvalidRecordError(f"a record must be a mapping, got {type(record).__name__}")
    missing = [f for f in REQUIRED_FIELDS if f not in record]
    if missing:
        raise InvalidRecordError(f"record is missing required field(s) {missing}: {record!r}")
    for f in _STR_FIELDS:
        if not isinstance(record[f], str) or not record[f]:
            raise InvalidRecordError(f"field {f!r} must be a non-empty str, got {record[f]!r}")
    if not _is_int(record["seed"]) or record["seed"] < 0:
        raise InvalidRecordError(f"field 'seed' must be an int >= 0, got {record['seed']!r}")
    if not _is_int(record["steps"]) or record["steps"] <= 0:
        raise InvalidRecordError(f"field 'steps' must be an int > 0, got {record['steps']!r}")
    if not _is_real(record["success"]) or not 0.0 <= float(record["success"]) <= 1.0:
        raise InvalidRecordError(
            f"field 'success' must be a finite number in [0, 1], got {record['success']!r}"
        )
    if not _is_real(record["wall_s"]) or float(record["wall_s"]) < 0.0:
        raise InvalidRecordError(
            f"field 'wall_s' must be a finite number >= 0, got {record['wall_s']!r}"
        )
    try:
        plain = _plain(record)
    except (TypeError, ValueError) as err:
        raise InvalidRecordError(f"record cannot be stored as JSON: {err}") from err
    return plain


def record_key(record: Mapping[str, Any]) -> RecordKey:
    """The :class:`RecordKey` of a (valid) record."""
    return RecordKey(
        str(record["spec"]),
        str(record["arena"]),
        str(record["condition"]),
        int(record["seed"]),
        int(record["steps"]),
    )


def _as_key(key: RecordKey | tuple | Mapping[str, Any]) -> RecordKey:
    if isinstance(key, Mapping):
        return record_key(key)
    if isinstance(key, tuple) and len(key) == len(KEY_FIELDS):
        spec, arena, condition, seed, steps = key
        if not (_is_int(seed) and _is_int(steps)):
            raise TypeError(f"seed and steps of a key must be ints, got {key!r}")
        return RecordKey(str(spec), str(arena), str(condition), int(seed), int(steps))
    raise TypeError(f"a key is a 5-tuple {KEY_FIELDS} or a record mapping, got {key!r}")


def _no_repeated_fields(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """``object_pairs_hook`` of the reader: a JSON object as a dict, refused (ValueError)
    where it names one field twice, since plain JSON would keep the last value unseen."""
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"field {k!r} appears twice in one object")
        out[k] = v
    return out


def _dumps(record: Mapping[str, Any]) -> str:
    return json.dumps(record, sort_keys=True, separators=(",", ":"), allow_nan=False)


class Ledger:
    """An append-only JSON-lines ledger of per-seed results at ``path``.

    The file need not exist yet; the first :meth:`append` creates it (and its directory).
    With ``must_exist`` (every reading command) a path that holds no file is refused with
    :class:`MissingLedgerError`. Reads are cached by the file's size and modification time and
    re-validated whenever the file changes.
    """

    def __init__(self, path: str | os.PathLike[str], *, must_exist: bool = False) -> None:
        self.path = Path(path)
        if self.path.exists() and not self.path.is_file():
            raise LedgerError(f"ledger path {self.path} exists and is not a regular file")
        if must_exist and not self.path.exists():
            raise MissingLedgerError(f"no ledger at {self.path}")
        self._cache_sig: tuple[int, int, int] | None = None
        self._cache: list[dict[str, Any]] = []

    def __repr__(self) -> str:
        return f"Ledger({str(self.path)!r})"

    # ------------------------------------------------------------------ reading
    def _parse(self, text: str) -> list[dict[str, Any]]:
        """Validate the whole text of a ledger file and return its records."""
        if not text:
            return []
        lines = text.split("\n")
        torn_tail = not text.endswith("\n")
        if not torn_tail:
            lines = lines[:-1]
        records: list[dict[str, Any]] = []
        seen: dict[RecordKey, int] = {}
        for number, line in enumerate(lines, start=1):
            last = number == len(lines)
            if last and torn_tail:
                raise TornRecordError(
                    f"{self.path}: line {number} (the last) has no terminating newline, so it "
                    f"is an incomplete record from an interrupted or foreign writer: "
                    f"{line[:120]!r}. Nothing was dropped; move the fragment aside by hand."
                )
            if not line.strip():
                raise LedgerError(f"{self.path}: line {number} is blank")
            try:
                obj = json.loads(line, object_pairs_hook=_no_repeated_fields)
            except json.JSONDecodeError as err:
                raise LedgerError(f"{self.path}: line {number} is not valid JSON ({err})") from err
            except ValueError as err:  # a field named twice
                raise LedgerError(f"{self.path}: line {number}: {err}") from err
            try:
                rec = validate_record(obj)
            except InvalidRecordError as err:
                raise InvalidRecordError(f"{self.path}: line {number}: {err}") from err
            key = record_key(rec)
            if key in seen:
                first = records[seen[key]]
                kind = DuplicateRecordError if first == rec else ConflictingRecordError
                raise kind(
                    f"{self.path}: line {number} repeats key {tuple(key)} of line "
                    f"{seen[key] + 1}" + ("" if first == rec else " with different contents")
                )
            seen[key] = len(records)
            records.append(rec)
        return records

    def _signature(self) -> tuple[int, int, int] | None:
        try:
            st = self.path.stat()
        except FileNotFoundError:
            return None
        return (st.st_ino, st.st_size, st.st_mtime_ns)

    def records(self) -> list[dict[str, Any]]:
        """Every record, validated, in the order written (a fresh list of fresh dicts).

        Raises
        ------
        TornRecordError
            The final line is incomplete.
        LedgerError
            A line is blank or not JSON, a record is invalid, or two lines share a key.
        """
        sig = self._signature()
        if sig is None:
            return []
        if sig != self._cache_sig:
            text = self.path.read_text(encoding="utf-8")
            self._cache = self._parse(text)
            self._cache_sig = sig
        return [dict(r) for r in self._cache]

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self.records())

    def __len__(self) -> int:
        return len(self.records())

    def __bool__(self) -> bool:  # an empty ledger is still a ledger (``if ledger:``)
        return True

    def keys(self) -> set[RecordKey]:
        """The set of keys recorded."""
        return {record_key(r) for r in self.records()}

    def has(self, key: RecordKey | tuple | Mapping[str, Any]) -> bool:
        """Whether a record with this key (a 5-tuple or a record) is present."""
        return _as_key(key) in self.keys()

    def get(self, key: RecordKey | tuple | Mapping[str, Any]) -> dict[str, Any] | None:
        """The record with this key, or None."""
        k = _as_key(key)
        for r in self.records():
            if record_key(r) == k:
                return r
        return None

    def select(self, **where: Any) -> list[dict[str, Any]]:
        """Records whose fields equal every ``field=value`` given (``value`` may be a set)."""
        out = []
        for r in self.records():
            ok = True
            for f, v in where.items():
                if isinstance(v, set | frozenset | list | tuple):
                    ok = r.get(f) in v
                else:
                    ok = r.get(f) == v
                if not ok:
                    break
            if ok:
                out.append(r)
        return out

    # ------------------------------------------------------------------ writing
    @contextlib.contextmanager
    def _locked(self) -> Iterator[None]:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with exclusive_lock(self.path.parent):
            yield

    def append(self, record: Mapping[str, Any]) -> None:
        """Validate ``record`` and append it atomically.

        Raises
        ------
        InvalidRecordError
            The record fails :func:`validate_record`.
        DuplicateRecordError
            An identical record is already present.
        ConflictingRecordError
            A record with the same key and different contents is present.
        TornRecordError, LedgerError
            The existing ledger does not read cleanly (nothing is written then).
        """
        self.extend([record])

    def extend(self, records: Iterable[Mapping[str, Any]], *, skip_identical: bool = False) -> int:
        """Append several records in one atomic write; return how many were added.

        With ``skip_identical`` a record identical to one already present (e.g. when merging a
        ledger copied back from the accelerator a second time) is skipped instead of refused;
        a conflicting record is always refused, and then nothing of the batch is written.
        """

        def settle(old: dict[str, Any], rec: dict[str, Any], recorded: bool) -> bool:
            if skip_identical and old == rec:
                return True
            raise self._refusal(old, rec)

        return self._write(records, settle)[0]

    def extend_unrecorded(
        self, records: Iterable[Mapping[str, Any]]
    ) -> tuple[int, list[dict[str, Any]]]:
        """Append, in one atomic write, the records whose keys the ledger does not hold yet;
        return how many were added and, for each record left out, the one the ledger holds.

        For a writer that may have been overtaken, such as two runs of one key started side by
        side: the ledger is read under the lock, so the later writer learns here that its key
        was recorded meanwhile and keeps its own record to report, while the rest of its batch
        is written. Two records of one key within ``records`` are still refused.
        """

        def settle(old: dict[str, Any], rec: dict[str, Any], recorded: bool) -> bool:
            if recorded:
                return True
            raise self._refusal(old, rec)

        return self._write(records, settle)

    def _refusal(self, old: dict[str, Any], rec: dict[str, Any]) -> LedgerError:
        """The error of appending ``rec`` where ``old`` holds its key."""
        key = tuple(record_key(rec))
        if old == rec:
            return DuplicateRecordError(
                f"{self.path}: record {key} is already in the ledger "
                f"(identical); a re-run should skip recorded keys"
            )
        diff = sorted(f for f in set(old) | set(rec) if old.get(f, None) != rec.get(f, None))
        return ConflictingRecordError(
            f"{self.path}: record {key} is already in the ledger with "
            f"different values in {diff}; the ledger never overwrites a result"
        )

    def _write(
        self,
        records: Iterable[Mapping[str, Any]],
        settle: Callable[[dict[str, Any], dict[str, Any], bool], bool],
    ) -> tuple[int, list[dict[str, Any]]]:
        """Validate ``records`` and append them under the lock. A record whose key is already
        held goes to ``settle(held, record, held_by_the_ledger)``, which returns True to leave
        it out or raises; returns the count written and the held records of those left out."""
        batch = [validate_record(r) for r in records]
        with self._locked():
            text = self.path.read_text(encoding="utf-8") if self.path.exists() else ""
            recorded = {record_key(r): r for r in self._parse(text)}
            existing = dict(recorded)
            new_lines: list[str] = []
            left_out: list[dict[str, Any]] = []
            for rec in batch:
                key = record_key(rec)
                if key in existing:
                    held_by_ledger = key in recorded
                    if settle(existing[key], rec, held_by_ledger) and held_by_ledger:
                        left_out.append(dict(recorded[key]))
                    continue
                existing[key] = rec
                new_lines.append(_dumps(rec) + "\n")
            if new_lines:
                self._atomic_write(text + "".join(new_lines))
        return len(new_lines), left_out

    def merge(self, other: Ledger | str | os.PathLike[str]) -> int:
        """Append every record of another ledger (which must exist) not already here;
        identical ones are skipped, a conflicting one is refused."""
        src = other if isinstance(other, Ledger) else Ledger(other, must_exist=True)
        return self.extend(src.records(), skip_identical=True)

    def _atomic_write(self, text: str) -> None:
        directory = self.path.parent
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=directory)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
            if self.path.exists():
                os.chmod(tmp, self.path.stat().st_mode & 0o777)
            else:
                os.chmod(tmp, 0o644)
            os.replace(tmp, self.path)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise
        dfd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
