"""Refused writes into a run directory: a full disk, an exhausted quota or a read-only file system
becomes one :class:`RecordsNotWritten` line naming the device (what was written before is kept); and
the files a command will write, checked for obstacles before it writes any (:func:`check_planned_files`)."""

from __future__ import annotations

import errno
import os
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import polars as pl

from asyncevo.errors import UserError


class RecordsNotWritten(UserError):
    """The disk refused a write (full, over quota, read-only): what was written before is kept."""


# the errors of a disk that refuses writes (not of a path): what each says of the device
DISK_ERRNOS = {errno.ENOSPC: "no space left on", errno.EDQUOT: "the disk quota is exhausted on",
                errno.EROFS: "read-only file system", errno.EACCES: "no permission to write on",
                errno.EPERM: "no permission to write on", errno.EFBIG: "file too large for"}


def _mount_of(path: Path) -> Path:
    """The mount point holding ``path`` (the device named in a disk error)."""
    path = Path(os.path.abspath(path))
    while not path.exists():
        path = path.parent
    dev = path.stat().st_dev
    while path != path.parent and path.parent.stat().st_dev == dev:
        path = path.parent
    return path


@contextmanager
def writing(run_dir: Path, tmp: Path | None = None) -> Iterator[None]:
    """Around a write into ``run_dir``: a refused write (full disk, read-only directory) removes the
    half-written ``tmp`` and becomes one :class:`RecordsNotWritten` line; other errors pass unchanged."""
    try:
        yield
    except (OSError, pl.exceptions.PolarsError) as exc:
        code = exc.errno if isinstance(exc, OSError) else None
        if code is None:  # polars' errors carry the errno in their text only: "... (os error 28): PATH"
            found = re.search(r"os error (\d+)", str(exc))
            code = int(found.group(1)) if found else None
        if tmp is not None:
            try:
                tmp.unlink(missing_ok=True)
            except OSError:
                pass
        if code not in DISK_ERRNOS:
            raise
        raise RecordsNotWritten(f"{DISK_ERRNOS[code]} {_mount_of(run_dir)}; the records so far are kept in {run_dir}; "
                                f"resume when space is freed (or the directory is writable): asyncevo resume {run_dir}") from None


def check_planned_files(out: Path, files: Sequence[Path], where: str | None = None) -> None:
    """Before anything is written into ``out``: a UserError naming the first of ``files`` (all inside
    ``out``) where something that is not a file stands (a folder), or whose folder is a file. A figures
    folder written before is updated file by file, so an obstacle found half-way would leave new files
    beside old ones. ``where``: how the message names ``out`` (default ``--out OUT``)."""
    where = where or f"--out {out}"
    for path in files:
        for folder in [p for p in path.parents if p != out and out in p.parents] + [out]:
            if folder.exists() and not folder.is_dir():
                raise UserError(f"{where}: {folder} is a file where a folder is to be written; move it away or choose "
                                "another place (nothing was written)")
        if path.exists() and not path.is_file():
            raise UserError(f"{where}: {path} is a folder where a file is to be written; move it away or choose "
                            "another place (nothing was written)")
