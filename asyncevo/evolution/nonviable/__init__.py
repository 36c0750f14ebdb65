"""Non-viable handling (``evolution.nonviable``): what becomes of a mating whose child cannot move.

``NONVIABLE_RULES`` is the registry (name -> class, or ``"module:Class"`` imported when used). A rule
follows :class:`asyncevo.protocols.NonviableRule`: built as ``cls(config, tree)`` on the
``[evolution]`` settings and the run's seed tree, ``child(mate, random)`` gives a viable child. A new
rule is one module with its class plus one ``NONVIABLE_RULES.add`` line below; config validation reads
the names from here and ``tests/test_contracts.py`` checks every entry.
"""

from __future__ import annotations

from asyncevo.registry import Registry

NONVIABLE_RULES = Registry("non-viable rule")
NONVIABLE_RULES.add("random", "asyncevo.evolution.nonviable.random_genome:RandomGenome")
NONVIABLE_RULES.add("retry", "asyncevo.evolution.nonviable.retry:Retry")
