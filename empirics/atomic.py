"""Atomic file writes: a reader sees a file's old contents or its new ones, never a part.

The data go to a temporary file in the target's directory, which is flushed, synced to disk
(``fsync``), given mode ``0644`` and then renamed onto the target with :func:`os.replace`,
which POSIX makes atomic within one file system. On any error, interruption included, the
temporary file is removed and the target is left as it was.

>>> import pathlib, tempfile
>>> path = pathlib.Path(tempfile.mkdtemp()) / "a" / "note.txt"
>>> write_text_atomic(path, "one\\n").read_text()
'one\\n'
>>> try:
...     with replacing(path) as fh:
...         _ = fh.write("half")
...         raise RuntimeError("interrupted")
... except RuntimeError:
...     pass
>>> path.read_text(), sorted(p.name for p in path.parent.iterdir())
('one\\n', ['note.txt'])
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = ["replacing", "write_bytes_atomic", "write_new_text", "write_text_atomic"]


@contextlib.contextmanager
def replacing(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO[Any]]:
    """A file opened in ``mode`` (``"w"``: UTF-8 text, ``"wb"``: bytes) that replaces ``path``
    when the block ends without an error; parent directories are created."""
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Replace ``path`` by ``text`` (UTF-8) atomically; returns the path."""
    with replacing(path, "w") as fh:
        fh.write(text)
    return Path(path)


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Replace ``path`` by ``data`` atomically; returns the path."""
    with replacing(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def write_new_text(
    directory: str | os.PathLike[str], stem: str, text: str, suffix: str = ".json"
) -> Path:
    """Write ``text`` to ``directory/<stem><suffix>``, or where that exists to the first free
    ``<stem>.1<suffix>``, ``<stem>.2<suffix>``, ...; returns the path. An earlier file is never
    replaced: the name is claimed with an exclusive create before the atomic write, so two
    writers at once get two files.

    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> [write_new_text(d, "run", t).name for t in ("a", "b")], (d / "run.json").read_text()
    (['run.json', 'run.1.json'], 'a')
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    i = 0
    while True:
        path = directory / f"{stem}{'' if i == 0 else f'.{i}'}{suffix}"
        try:
            os.close(os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
        except FileExistsError:
            i += 1
            continue
        return write_text_atomic(path, text)
