"""Signals end things cleanly: SIGINT and SIGTERM become one exception, child processes die with us.

:func:`install` (called by the console script) turns SIGINT (Ctrl-C) and SIGTERM into
:class:`Interrupted`, a ``KeyboardInterrupt`` carrying the signal, so every ``finally`` and ``with``
runs as the stack unwinds: the run store flushes what is complete and marks the manifest
``interrupted`` (resumable), executors stop their workers, temporary directories are removed and the
run's lock is released. Only the first signal raises; a second one during that clean-up is ignored,
so the clean-up itself is not torn. One raised where Python cannot propagate it (a weakref callback,
a ``__del__``) is kept pending rather than printed and lost, and raised at the next point the process
goes on normally (:func:`_unraisable`, :func:`raise_if_swallowed`). The exit status is ``128 + signal`` (130, 143).

:func:`child_setup` is the first thing a child process does (evaluation workers, a sweep's runs):
it asks the kernel to signal it when its parent dies (``prctl(PR_SET_PDEATHSIG)`` on Linux), so no
worker outlives the process that started it, and leaves SIGINT to the parent, which stops its
children itself (a Ctrl-C reaches the whole foreground process group at once).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>
_state = {"raised": False, "delivered": 0, "signum": int(signal.SIGINT), "hook": sys.__unraisablehook__, "pending": 0}


class Interrupted(KeyboardInterrupt):
    """Raised in the main thread by SIGINT or SIGTERM; ``note`` says what was kept and how to go on."""

    def __init__(self, signum: "int | str" = signal.SIGINT) -> None:
        sig = signal.Signals[signum] if isinstance(signum, str) else signal.Signals(signum)  # (re-made from its args)
        super().__init__(sig.name)
        self.signum = int(sig)
        self.note = ""

    def __reduce__(self) -> tuple:
        return (Interrupted, (self.signum,))

    @property
    def exit_code(self) -> int:
        return 128 + self.signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


def _handler(signum: int, frame: FrameType | None) -> None:
    if _state["raised"]:
        return  # the clean-up of the first interruption goes on undisturbed
    _state["raised"] = True
    _state["delivered"] += 1
    _state["signum"] = int(signum)
    raise Interrupted(signum)


def _unraisable(info: "sys.UnraisableHookArgs") -> None:
    """``sys.unraisablehook`` while the handler is installed. An :class:`Interrupted` raised where Python
    cannot propagate an exception (a weakref callback such as importlib's module-lock clean-up, a
    ``__del__``, a garbage-collector callback) would be printed as "Exception ignored" with a traceback
    and lost: it is kept instead, pending, and :func:`raise_if_swallowed` raises it where the process
    goes on normally (a run's next ``ask``, a sweep's next wait). Anything else goes to the hook before ours."""
    exc = info.exc_value
    if isinstance(exc, Interrupted) and _state["raised"]:
        _state["pending"] = exc.signum
        return
    _state["hook"](info)


def _hook_unraisable() -> None:
    if sys.unraisablehook is not _unraisable:
        _state["hook"] = sys.unraisablehook
        sys.unraisablehook = _unraisable


def delivered() -> int:
    """How many interruptions this process's handler has raised so far (see :func:`raise_if_swallowed`)."""
    return _state["delivered"]


def raise_if_swallowed(since: int) -> None:
    """Raise the last interruption again if one was raised after ``since`` (a :func:`delivered` count) and
    the caller is still going on as if none had been: something in between swallowed it (a library's bare
    ``except:``, such as pycma's around its sampler's construction), and the handler ignores every later
    signal while the first one's clean-up is meant to run; or one Python could not raise (pending, see
    :func:`_unraisable`). Call it where a run goes on normally."""
    if _state["delivered"] != since or _state["pending"]:
        _state["pending"] = 0
        _state["raised"] = True  # its clean-up undisturbed, as the first raise's
        raise Interrupted(_state["signum"])


def install() -> None:
    """SIGINT and SIGTERM raise :class:`Interrupted` in the main thread from now on (a no-op elsewhere)."""
    if threading.current_thread() is not threading.main_thread():
        return
    _state["raised"] = False
    _hook_unraisable()
    for signum in SIGNALS:
        signal.signal(signum, _handler)


def as_interrupted(exc: KeyboardInterrupt) -> Interrupted:
    """``exc`` as an :class:`Interrupted` (a plain KeyboardInterrupt is a SIGINT)."""
    return exc if isinstance(exc, Interrupted) else Interrupted(signal.SIGINT)


@contextmanager
def sigint_blocked() -> Iterator[None]:
    """Around starting a child process: SIGINT blocked in this thread, so the child starts with it
    blocked (the mask survives fork and exec) and a Ctrl-C cannot hit it before :func:`child_setup`.

    multiprocessing's resource tracker is started first: starting a spawned child starts it when it is
    not running, and CPython's ``resource_tracker.ensure_running`` then *unblocks* SIGINT in this
    thread (``SIG_UNBLOCK``, not a restore of the mask) just before the child is spawned, which let a
    Ctrl-C kill a starting worker with a traceback (tests/test_signals.py, once in a few runs)."""
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def child_setup(parent_pid: int, death_signal: int = signal.SIGKILL, handle_term: bool = False) -> None:
    """In a child process: get ``death_signal`` when the parent dies, leave SIGINT to the parent, and
    (``handle_term``) turn SIGTERM into :class:`Interrupted` so the child's own clean-up runs."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # blocked by sigint_blocked until now
    if handle_term:
        _state["raised"] = False
        _hook_unraisable()
        signal.signal(signal.SIGTERM, _handler)
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)  # the process's own symbols, libc's among them (no ldconfig child)
            libc.prctl(_PR_SET_PDEATHSIG, int(death_signal), 0, 0, 0)
        except (OSError, AttributeError):
            pass  # no prctl: the parent still stops its children when it ends normally
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        os._exit(128 + int(death_signal))


def stop_helper_processes() -> None:
    """Stop (and reap) multiprocessing's resource tracker, which starting a spawned child starts: once
    our children are gone it would only end by itself a moment after we exit. Restarted on demand."""
    from multiprocessing import resource_tracker

    stop = getattr(getattr(resource_tracker, "_resource_tracker", None), "_stop", None)
    if stop is not None:
        try:
            stop()
        except (OSError, ChildProcessError):
            pass
