"""One writer per run directory: an exclusive lock held on the directory itself for a writer's life.

The lock is ``fcntl.flock`` on an open descriptor of the run directory (or sweep directory) itself, so
it is keyed by the directory's device and inode, not by a name: a symlink to the directory, a relative
path, ``..`` components or a second mount of the same tree all reach the same lock, and there is no
lock file that could be deleted or left behind (nothing is added to the directory's contents, so the
run-directory contract, same config + seed => identical contents, is untouched). A directory that does
not exist yet is created (empty) first and removed again if the writer leaves it empty. The kernel
releases a flock when its process dies, so a killed writer never leaves a stale lock: the next one
gets it at once. The writer's process id, for the message a second writer gets, is read from
``/proc/locks`` (the kernel's own table), so it is never stale. Readers never take the lock; they ask
:func:`writer_of` whether someone is writing.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from types import TracebackType

from asyncevo.errors import UserError


def _open_dir(path: Path) -> int:
    return os.open(path, os.O_RDONLY | os.O_DIRECTORY)


class RunLock:
    """``with RunLock(run_dir):`` — the one writer of ``run_dir``; a second gets a UserError at once."""

    def __init__(self, run_dir: str | Path) -> None:
        self.run_dir = Path(run_dir)
        self._fd: int | None = None
        self._created: list[Path] = []  # directories made for this writer, removed again if left empty

    def _make_dirs(self) -> None:
        missing = []
        path = self.run_dir.absolute()
        while not path.exists() and path != path.parent:
            missing.append(path)
            path = path.parent
        for path in reversed(missing):
            try:
                path.mkdir()
            except FileExistsError:
                continue
            self._created.append(path)

    def acquire(self) -> "RunLock":
        try:
            self._make_dirs()
            fd = _open_dir(self.run_dir)
        except NotADirectoryError:
            self._remove_created()
            blocker = next((p for p in (self.run_dir, *self.run_dir.parents) if p.exists()), self.run_dir)
            raise UserError(f"{blocker} is a file, not a directory; choose another --out") from None
        except OSError as exc:
            self._remove_created()
            raise UserError(f"cannot create or open {self.run_dir} ({exc.strerror}); choose another --out") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = _holder(fd)
            os.close(fd)
            self._remove_created()
            raise UserError(f"{self.run_dir} is being written by process {pid or '?'}; wait or stop it") from None
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None
        self._remove_created()

    def _remove_created(self) -> None:
        for path in reversed(self._created):
            try:
                path.rmdir()  # only when still empty: what the writer wrote stays
            except OSError:
                break
        self._created = []

    def __enter__(self) -> "RunLock":
        return self.acquire()

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.release()


def _holder(fd: int) -> int | None:
    """The process holding a flock on the file open at ``fd``, from ``/proc/locks`` (None if unknown)."""
    st = os.fstat(fd)
    key = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    try:
        with open("/proc/locks", encoding="ascii", errors="replace") as f:
            for line in f:
                fields = line.split()
                if "FLOCK" in fields and key in fields and "->" not in fields:
                    return int(fields[fields.index(key) - 1])
    except (OSError, ValueError, IndexError):
        return None
    return None


def writer_of(run_dir: str | Path) -> int | None:
    """The process id writing ``run_dir`` now (0 if unknown), or None when no one is."""
    try:
        fd = _open_dir(Path(run_dir))
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _holder(fd) or 0
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)
