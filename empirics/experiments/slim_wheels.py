"""Shrink the MuJoCo wheels that travel to the GPU machine (stdlib only).

The device command's working tree may hold 64 MiB, and the repository with its committed final
parameters already takes about 43 MiB; the CPython 3.12 wheels of ``mujoco`` and
``mujoco-mjx`` take 34 MiB as downloaded. Most of that is code the trainer never imports:
MuJoCo Studio (``mujoco/experimental``), the Filament renderer, the C headers and MJX's test
models. Dropping those leaves about 10 MiB::

    python3 -m empirics.experiments.slim_wheels .whl

A slimmed wheel is unpacked on the device, not pip-installed: its RECORD still lists the
dropped files (``empirics/experiments/gpu_queue.sh`` unpacks with ``python3 -m zipfile -e``).
"""

from __future__ import annotations

import argparse
import zipfile
from collections.abc import Sequence
from pathlib import Path

from empirics.atomic import replacing

__all__ = ["UNUSED_PREFIXES", "slim_wheel", "main"]

#: archive paths the trainer never loads (MuJoCo 3.17)
UNUSED_PREFIXES: tuple[str, ...] = (
    "mujoco/experimental/",
    "mujoco/_render_filament",
    "mujoco/include/",
    "mujoco/mjx/test_data/",
)


def slim_wheel(path: Path, drop: Sequence[str] = UNUSED_PREFIXES) -> tuple[int, int]:
    """Rewrite the wheel at ``path`` without members under ``drop``; returns the archive's
    size in bytes (before, after). The rewrite goes through a temporary file and replaces
    the original only once complete."""
    path = Path(path)
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path} is not a wheel (not a zip archive)")
    before = path.stat().st_size
    with replacing(path, "wb") as fh:
        with zipfile.ZipFile(path) as src, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as out:
            for member in src.infolist():
                if not member.filename.startswith(tuple(drop)):
                    out.writestr(member, src.read(member.filename))
    return before, path.stat().st_size


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="folder of downloaded wheels (e.g. .whl)")
    args = parser.parse_args(argv)
    wheels = sorted(args.folder.glob("mujoco*.whl"))
    if not wheels:
        parser.error(f"no mujoco*.whl in {args.folder}")
    for wheel in wheels:
        before, after = slim_wheel(wheel)
        print(f"{wheel.name}: {before / 2**20:.1f} MiB -> {after / 2**20:.1f} MiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
