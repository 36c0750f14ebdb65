"""Tournament objectives (``evolution.objective``): how a tournament ranks its contestants.

``OBJECTIVES`` is the registry (name -> class, or ``"module:Class"`` imported when used). An objective
follows :class:`asyncevo.protocols.Objective`: built as ``cls(config, tree)`` on the ``[evolution]``
settings and the run's seed tree; ``update(pool, removed)`` at every pool update before its
tournaments, ``rank(contestants)`` best first. A new objective is one module with its class plus one
``OBJECTIVES.add`` line below; config validation reads the names from here and
``tests/test_contracts.py`` checks every entry.
"""

from __future__ import annotations

from asyncevo.registry import Registry

OBJECTIVES = Registry("objective")
OBJECTIVES.add("goal", "asyncevo.evolution.objective.goal:Goal")
OBJECTIVES.add("novelty", "asyncevo.evolution.objective.novelty:Novelty")
