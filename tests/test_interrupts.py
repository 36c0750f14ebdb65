"""SIGINT and SIGTERM become one exception that carries the signal and its exit code."""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys

import pytest

from asyncevo.interrupts import Interrupted, as_interrupted, install, sigint_blocked


def test_exit_codes_names_and_a_copy_that_survives_pickling():
    stop = Interrupted(signal.SIGTERM)
    assert (stop.exit_code, stop.name) == (143, "SIGTERM") and isinstance(stop, KeyboardInterrupt)
    again = pickle.loads(pickle.dumps(stop))
    assert isinstance(again, Interrupted) and again.exit_code == 143
    assert Interrupted("SIGINT").exit_code == 130
    assert as_interrupted(KeyboardInterrupt()).exit_code == 130


def test_a_signal_raises_once_in_the_main_thread():
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        install()
        with pytest.raises(Interrupted) as info:
            os.kill(os.getpid(), signal.SIGTERM)
            signal.sigtimedwait([], 0)  # a bytecode boundary: the handler runs here at the latest
        assert info.value.exit_code == 143
        os.kill(os.getpid(), signal.SIGTERM)  # a second signal during the clean-up: ignored
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def test_a_child_started_with_sigint_blocked_cannot_be_interrupted_before_it_is_ready():
    code = "import signal, sys; sys.exit(0 if signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []) else 1)"
    with sigint_blocked():
        proc = subprocess.run([sys.executable, "-c", code])
    assert proc.returncode == 0
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])


def _send_sigint_blocked(conn) -> None:
    conn.send(signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []))
    conn.close()


def test_a_spawned_child_starts_with_sigint_blocked_even_when_it_starts_the_resource_tracker():
    # starting the first spawned child starts multiprocessing's resource tracker, whose start unblocks
    # SIGINT in the starting thread just before the child is spawned (CPython's ensure_running)
    from multiprocessing import get_context

    from asyncevo.interrupts import stop_helper_processes

    ctx = get_context("spawn")
    stop_helper_processes()  # the tracker not running: the next start starts it
    reader, writer = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_send_sigint_blocked, args=(writer,))
    with sigint_blocked():
        proc.start()
        assert signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])  # still blocked here
    writer.close()
    assert reader.recv() is True  # and the child started with it blocked
    proc.join(timeout=60)
    stop_helper_processes()
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])


_SIGNAL_IN_A_DESTRUCTOR = """
import os, signal, sys, time
from asyncevo.interrupts import Interrupted, delivered, install, raise_if_swallowed

class Dies:
    def __del__(self):  # Python cannot propagate an exception from here: it would print and lose it
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(1000):
            pass

install()
since = delivered()
try:
    obj = Dies()
    del obj  # the handler raised inside __del__
    raise_if_swallowed(since)  # where a run goes on normally (an engine's ask)
    print("went on")
except Interrupted as exc:
    print("interrupted", exc.exit_code)
"""


def test_a_signal_raised_inside_a_destructor_is_not_printed_and_lost_but_raised_where_the_process_goes_on():
    proc = subprocess.run([sys.executable, "-c", _SIGNAL_IN_A_DESTRUCTOR], capture_output=True, text=True, timeout=120)
    assert proc.stdout.strip() == "interrupted 143", (proc.stdout, proc.stderr)
    assert "Exception ignored" not in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
