"""What travels to the accelerator machine, and the room it leaves for a paused checkpoint.

A device command runs on a copy of the checkout: every tracked file, every untracked file git
does not ignore, and the ignored paths the call carries (the MuJoCo wheels ``.whl``, the code
snapshot ``.gpu_tree``), together at most :data:`TREE_LIMIT_BYTES`. A run longer than one
command resumes from its paused checkpoint, which must travel too, so the room left is

    room = TREE_LIMIT_BYTES - (tracked + untracked-not-ignored + carried bytes),

and a paused checkpoint committed under :data:`RESUME_DIR` is already inside the tracked
term. Each file is charged as an archive holds it, not by its size alone: a
:data:`BLOCK`-byte header and its data padded to whole blocks, and each folder one header,

    footprint(file of s bytes) = BLOCK + BLOCK * ceil(s / BLOCK),

about 0.9 MiB over the raw sizes of this checkout's ~1,100 files. The device's own count is
not published; raw sizes under-priced it: a command whose files summed to
63.8 MiB was refused as over 64 MiB while one of 62.8 MiB had passed
(``results/logs/gpu_20261225_session4``); the footprints, 64.7 and 63.7 MiB, fall on the side
of the limit that the device chose in both.

The planner (``ratebound sweep plan``) sizes a chunk of several segments to that room, so a
run is never started whose checkpoint could not travel back to its next segment.

The code snapshot is ``git archive`` of :data:`SNAPSHOT_PATHS` at the commit that runs, with
``results`` linked to the checkout's (a link travels as a link): it freezes the code a call
runs while results are committed between calls. Where no snapshot exists yet, its bytes are
those paths' tracked bytes (:func:`snapshot_bytes`).
"""

from __future__ import annotations

import io
import shutil
import subprocess
import tarfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "BLOCK",
    "CARRIED",
    "finished_resume_files",
    "make_snapshot",
    "resume_keys",
    "RESUME_DIR",
    "SNAPSHOT_DIR",
    "SNAPSHOT_PATHS",
    "TREE_LIMIT_BYTES",
    "Travel",
    "footprint",
    "files_bytes",
    "path_bytes",
    "snapshot_bytes",
    "travel",
    "travelling_files",
]

#: the most bytes a device command's working tree may hold (tracked, untracked-not-ignored,
#: carried), 64 MiB
TREE_LIMIT_BYTES = 64 * 2**20
#: the archive block: a file's or folder's header, and the unit its data is padded to, bytes
BLOCK = 512
#: the folder, relative to the checkout, that the device recipe snapshots the code into
SNAPSHOT_DIR = ".gpu_tree"
#: what the snapshot holds: the code the queue imports and runs (``results`` is linked)
SNAPSHOT_PATHS = (
    "empirics",
    "theory",
    "enumerate",
    "proofs_checks",
    "benchmarks",
    "pyproject.toml",
)
#: the ignored paths a device command carries besides the tree
CARRIED = (".whl", SNAPSHOT_DIR)
#: where a paused run's checkpoint (``ck_<run>.tgz``) is committed until its run completes,
#: so that a cut session keeps it; it travels as a tracked file (``CK_IN=results/resume``)
RESUME_DIR = "results/resume"


def _git(root: Path, *args: str) -> bytes:
    """The output of ``git args`` in ``root``; RuntimeError naming the command if it fails."""
    proc = subprocess.run(["git", *args], cwd=root, capture_output=True, check=False)
    if proc.returncode != 0:
        msg = proc.stderr.decode(errors="replace").strip().splitlines()
        raise RuntimeError(f"git {' '.join(args)} failed in {root}: {msg[-1] if msg else ''}")
    return proc.stdout


def travelling_files(root: Path) -> list[Path]:
    """The files of the checkout at ``root`` that a device command copies: tracked files
    that exist (a deleted one does not travel) and untracked files git does not ignore."""
    out = _git(root, "ls-files", "-z", "--cached", "--others", "--exclude-standard")
    names = dict.fromkeys(n for n in out.decode().split("\0") if n)
    return [root / n for n in names if (root / n).is_file() or (root / n).is_symlink()]


def footprint(size: int) -> int:
    """What a file of ``size`` bytes weighs travelling: a :data:`BLOCK`-byte header and its
    data padded to whole blocks (module docstring).

    >>> footprint(0), footprint(1), footprint(512), footprint(513)
    (512, 1024, 1024, 1536)
    """
    return BLOCK + BLOCK * -(-int(size) // BLOCK)


def path_bytes(path: Path) -> int:
    """Bytes of the file or folder ``path`` as it would travel (:func:`footprint`): a file's
    footprint, a folder's header and its entries', a symbolic link a header alone (what it
    points to stays behind); 0 for a path that does not exist."""
    if path.is_symlink():
        return BLOCK
    if path.is_file():
        return footprint(path.stat().st_size)
    if path.is_dir():
        return BLOCK + sum(path_bytes(p) for p in path.iterdir())
    return 0


def files_bytes(root: Path, files: Iterable[Path]) -> int:
    """The travelling bytes of ``files`` under ``root``: their footprints and one header
    for each folder that holds them (``root`` itself not counted)."""
    files = list(files)
    folders = {q for f in files for q in Path(f).relative_to(root).parents if q != Path(".")}
    return sum(path_bytes(f) for f in files) + BLOCK * len(folders)


def snapshot_bytes(root: Path, paths: Iterable[str] = SNAPSHOT_PATHS) -> int:
    """The bytes of a code snapshot not made yet: the tracked files under ``paths``, as
    they would travel, in the snapshot's own folder."""
    out = _git(root, "ls-files", "-z", "--", *paths)
    return BLOCK + files_bytes(root, [root / n for n in out.decode().split("\0") if n])


def make_snapshot(root: Path, rev: str = "HEAD") -> Path:
    """Write the code snapshot of commit ``rev`` to ``root/``:data:`SNAPSHOT_DIR`, replacing
    one there: ``git archive`` of :data:`SNAPSHOT_PATHS` (the tracked files at ``rev``, not
    the working tree's), with ``results`` a link to the checkout's. Returns its folder.

    Raises
    ------
    RuntimeError
        ``rev`` names no commit, or git fails.
    """
    root = Path(root)
    dest = root / SNAPSHOT_DIR
    archive = _git(root, "archive", "--format=tar", rev, "--", *_present(root, rev))
    if dest.is_symlink() or dest.is_file():
        dest.unlink()
    elif dest.exists():
        shutil.rmtree(dest)
    dest.mkdir()
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(dest, filter="data")
    (dest / "results").symlink_to(Path("..") / "results")
    return dest


def _present(root: Path, rev: str) -> list[str]:
    """The :data:`SNAPSHOT_PATHS` that commit ``rev`` holds (``git archive`` refuses a path
    it lacks)."""
    out = _git(root, "ls-tree", "--name-only", rev, "--", *SNAPSHOT_PATHS)
    names = set(out.decode().split())
    return [p for p in SNAPSHOT_PATHS if p in names]


@dataclass(frozen=True)
class Travel:
    """What a device command from one checkout would carry, in bytes."""

    tree: int
    carried: dict[str, int]
    limit: int = TREE_LIMIT_BYTES

    @property
    def total(self) -> int:
        return self.tree + sum(self.carried.values())

    @property
    def room(self) -> int:
        """Bytes a checkpoint (or anything else) may still add: ``limit - total``, which is
        negative where the command would already be refused."""
        return self.limit - self.total

    def describe(self) -> str:
        """One line: the parts, the total and the room, in MiB.

        >>> Travel(40 * 2**20, {".whl": 10 * 2**20}).describe()
        'tree 40.0 MiB + .whl 10.0 MiB = 50.0 of 64 MiB: 14.0 MiB left'
        """
        mib = 2**20
        parts = " + ".join(
            [f"tree {self.tree / mib:.1f} MiB"]
            + [f"{k} {v / mib:.1f} MiB" for k, v in self.carried.items()]
        )
        return (
            f"{parts} = {self.total / mib:.1f} of {self.limit / mib:g} MiB: "
            f"{self.room / mib:.1f} MiB left"
        )


def travel(root: Path, carry: Sequence[str] = CARRIED) -> Travel:
    """What a device command from the checkout at ``root`` carrying ``carry`` would hold: the
    travelling files, plus each carried path as it is, except the snapshot folder, which is
    priced by :func:`snapshot_bytes` where it does not exist yet (every call carries one)."""
    root = Path(root)
    tree = files_bytes(root, travelling_files(root))
    carried = {}
    for c in carry:
        p = root / c
        carried[c] = path_bytes(p) if p.exists() or c != SNAPSHOT_DIR else snapshot_bytes(root)
    return Travel(tree, carried)


def resume_keys(tgz: Path) -> list[tuple[str, str, str, int, int]] | None:
    """The ledger keys ``(spec, arena, condition, seed, steps)`` of every seed the paused
    checkpoint ``tgz`` (``ck_<run>.tgz``: a run folder with ``state.npz``) trains, each job of
    a packed program by its own spec and label; None where the file holds no readable state
    metadata (then nothing is said of it)."""
    try:
        with tarfile.open(tgz, "r:gz") as tar:
            member = next((m for m in tar.getmembers() if m.name.endswith("/state.npz")), None)
            if member is None:
                return None
            data = tar.extractfile(member).read()
        from empirics.ppo.checkpoint import read_meta

        meta = read_meta(io.BytesIO(data))
        arena, steps = meta["config"]["arena"], int(meta["config"]["total_steps"])
        jobs = meta.get("pack") or [
            {"spec": meta["spec"], "label": meta["label"], "seeds": meta["seeds"]}
        ]
        return [
            (str(j["spec"]), str(arena), str(j["label"]), int(s), steps)
            for j in jobs
            for s in j["seeds"]
        ]
    except (OSError, KeyError, ValueError, TypeError, tarfile.TarError):
        return None


def finished_resume_files(resume_dir: Path, has: Callable[[tuple], bool]) -> list[Path]:
    """The paused checkpoints under ``resume_dir`` whose every seed the ledger now records
    (``has(key)``, e.g. ``Ledger.has``): their runs have finished, so the files only take
    room in the travelling tree and may be removed (git keeps them)."""
    out = []
    for tgz in sorted(Path(resume_dir).glob("ck_*.tgz")):
        keys = resume_keys(tgz)
        if keys and all(has(k) for k in keys):
            out.append(tgz)
    return out
