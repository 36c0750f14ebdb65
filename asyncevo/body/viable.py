"""Random viable bodies of asyncevo's encoding (any encoding: :func:`asyncevo.body.encoding.random_viable_with`)."""

from __future__ import annotations

import numpy as np

from asyncevo.body.encoding import NoViableBody, encoding, random_viable_with
from asyncevo.body.genome import Genome
from asyncevo.body.plan import BodyPlan

__all__ = ["NoViableBody", "random_viable"]


def random_viable(rng: np.random.Generator, max_tries: int = 10_000) -> tuple[Genome, BodyPlan, int]:
    """``(genome, plan, tries)``: the first of ``random_genome(rng)``, ``random_genome(rng)``, ... whose
    body is viable, and how many genomes were drawn; raises :class:`NoViableBody` after ``max_tries``."""
    return random_viable_with(encoding("asyncevo"), rng, max_tries)
