"""Fault injection: an evaluator wrapper that fails on purpose, to test fault handling end to end.

``FaultyEvaluator(inner_factory, marker_dir, faults)`` behaves like the inner evaluator except for the
evaluation ids in ``faults``, which fail on their *first* attempt only (a marker file in
``marker_dir`` remembers the attempt across processes):

- ``"raise"``: raises RuntimeError;
- ``"kill"``: the worker process kills itself with SIGKILL (as a segfaulting physics engine would);
- ``"hang"``: sleeps for an hour (the per-evaluation real-time limit must catch it);
- ``"wait"``: touches ``waiting-ID`` in ``marker_dir``, waits (at most ``WAIT_LIMIT_S``) until a file
  ``release`` appears there, then evaluates normally: a test holds a run at a known point this way, without timing.

From the command line: ``ASYNCEVO_INJECT_FAULTS="12:raise,40:kill,77:hang"`` and
``ASYNCEVO_FAULT_DIR=/some/dir`` make every evaluator of ``asyncevo run`` such a wrapper.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from asyncevo.errors import UserError
from asyncevo.evaluators.protocol import EvalRequest, EvalResult

FAULT_KINDS = ("raise", "kill", "hang", "always", "wait")
WAIT_LIMIT_S = 300.0  # real seconds a "wait" fault waits for its release file at most


def parse_faults(text: str) -> dict[int, str]:
    """``"12:raise,40:kill"`` -> {12: "raise", 40: "kill"}."""
    faults: dict[int, str] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        eid, _, kind = part.partition(":")
        if not eid.strip().isdigit() or kind not in FAULT_KINDS:
            raise UserError(f"ASYNCEVO_INJECT_FAULTS: {part!r} should be EVAL_ID:{'|'.join(FAULT_KINDS)}")
        faults[int(eid)] = kind
    return faults


class FaultyEvaluator:
    """See the module docstring. ``"always"`` fails every attempt (to test the give-up path)."""

    def __init__(self, inner_factory: Callable[[], Any], marker_dir: str | Path, faults: dict[int, str]) -> None:
        self.inner = inner_factory()
        self.name = f"faulty-{self.inner.name}"
        self.batch_size = 1
        self.marker_dir = Path(marker_dir)
        self.faults = dict(faults)

    def _first_attempt(self, eval_id: int) -> bool:
        marker = self.marker_dir / f"fault-{eval_id}"
        try:
            marker.touch(exist_ok=False)
        except FileExistsError:
            return False
        return True

    def evaluate(self, request: EvalRequest) -> EvalResult:
        kind = self.faults.get(request.eval_id)
        if kind == "wait":
            (self.marker_dir / f"waiting-{request.eval_id}").touch()  # the test sees the run is held here
            release, waited = self.marker_dir / "release", 0.0
            while not release.exists() and waited < WAIT_LIMIT_S:
                time.sleep(0.02)
                waited += 0.02
        if kind == "always":
            raise RuntimeError(f"injected permanent fault in evaluation {request.eval_id}")
        if kind in ("raise", "kill", "hang") and self._first_attempt(request.eval_id):
            if kind == "raise":
                raise RuntimeError(f"injected fault in evaluation {request.eval_id}")
            if kind == "kill":
                os.kill(os.getpid(), signal.SIGKILL)
            if kind == "hang":
                time.sleep(3600)
        return self.inner.evaluate(request)

    def evaluate_many(self, requests: Sequence[EvalRequest]) -> list[EvalResult]:
        return [self.evaluate(r) for r in requests]
