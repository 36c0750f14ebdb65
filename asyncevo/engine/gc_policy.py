"""The garbage collector's settings while a run simulates.

A run allocates millions of short-lived objects (events, rows, results) on top of a large long-lived
heap (modules, compiled kernels, learners, the pool). With CPython's default thresholds (700, 10, 10)
the collector runs a young collection every 700 allocations and a full one whenever the long-lived
heap grew by a quarter, each full collection traversing every live container again: in ``bench
study`` (100 robots) that was about 0.9 CPU s, 5 % of the run. While a run simulates,
:func:`run_collector` therefore

- freezes what exists before the run starts (``gc.freeze``: moved to the permanent generation, never
  traversed again while frozen; it is the run's set-up, still alive afterwards; the engine enters the
  block before it makes the initial population: decoding it at CPython's thresholds cost ten young
  collections and one of the middle generation), and
- collects young objects every :data:`YOUNG_THRESHOLD` allocations instead of 700 (fewer, larger
  collections; the older generations keep their default ratios, so cyclic garbage of the run -- retired
  learners, for example -- is still collected during the run).

On exit the previous thresholds are restored and the frozen objects return to the oldest generation
(``gc.unfreeze``). Nested uses (a run inside a run) leave the outer one's settings alone. The collector
never changes what a run computes: records are byte-identical with or without it.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

YOUNG_THRESHOLD = 10_000  # allocations between young collections while a run simulates (CPython: 700)

_depth = 0  # runs simulating now in this process (only the outermost sets the collector)


@contextmanager
def run_collector() -> Iterator[None]:
    """The collector's run settings for the duration of the ``with`` block (see the module docstring)."""
    global _depth
    if _depth or not gc.isenabled():
        _depth += 1
        try:
            yield
        finally:
            _depth -= 1
        return
    before = gc.get_threshold()
    _depth += 1
    gc.freeze()
    gc.set_threshold(YOUNG_THRESHOLD, *before[1:])
    try:
        yield
    finally:
        gc.set_threshold(*before)
        gc.unfreeze()
        _depth -= 1
