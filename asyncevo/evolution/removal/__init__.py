"""Removal rules (``evolution.removal``): which parents leave a pool holding more than P.

``REMOVAL_RULES`` is the registry (name -> class, or ``"module:Class"`` imported when used). A rule
follows :class:`asyncevo.protocols.RemovalRule`: built as ``cls(config, tree)`` on the
``[evolution]`` settings and the run's seed tree, ``order(pool, ties)`` gives the removal order. A new
rule is one module with its class plus one ``REMOVAL_RULES.add`` line below; config validation reads
the names from here and ``tests/test_contracts.py`` checks every entry.
"""

from __future__ import annotations

from asyncevo.registry import Registry

REMOVAL_RULES = Registry("removal rule")
REMOVAL_RULES.add("oldest", "asyncevo.evolution.removal.oldest:Oldest")
REMOVAL_RULES.add("worst", "asyncevo.evolution.removal.worst:Worst")
