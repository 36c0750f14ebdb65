"""One writer per run directory: an exclusive lock held for the whole life of a writer.

The lock is ``fcntl.flock`` on ``PARENT/.NAME.lock`` next to the run directory ``PARENT/NAME`` (outside
it, so a run directory's contents stay exactly what the run wrote). The kernel releases a flock when
its process dies, so a killed run never leaves a stale lock: the next writer gets it at once. The
file holds the writer's process id, for the message a second writer gets. Readers never take it; they
ask :func:`writer_of` whether someone is writing.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from types import TracebackType

from asyncevo.errors import UserError


def lock_path(run_dir: Path) -> Path:
    run_dir = Path(run_dir).absolute()
    return run_dir.parent / f".{run_dir.name}.lock"


class RunLock:
    """``with RunLock(run_dir):`` — the one writer of ``run_dir``; a second gets a UserError at once."""

    def __init__(self, run_dir: str | Path) -> None:
        self.run_dir = Path(run_dir)
        self.path = lock_path(self.run_dir)
        self._fd: int | None = None

    def acquire(self) -> "RunLock":
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise UserError(f"cannot write next to {self.run_dir} ({exc.strerror}); choose another --out") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = _read_pid(fd)
            os.close(fd)
            raise UserError(f"{self.run_dir} is being written by process {pid or '?'}; wait or stop it") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> "RunLock":
        return self.acquire()

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.release()


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode().strip()
        return int(text) if text else None
    except (OSError, ValueError):
        return None


def writer_of(run_dir: str | Path) -> int | None:
    """The process id writing ``run_dir`` now (0 if unknown), or None when no one is."""
    path = lock_path(Path(run_dir))
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _read_pid(fd) or 0
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)
