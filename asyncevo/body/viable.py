"""Random viable bodies: draw CPPN genomes from a generator until one decodes into a viable body."""

from __future__ import annotations

import numpy as np

from asyncevo.body.decode import decode
from asyncevo.body.genome import Genome, random_genome
from asyncevo.body.plan import BodyPlan


class NoViableBody(RuntimeError):
    """``tries`` genomes in a row decoded into non-viable bodies."""

    def __init__(self, tries: int) -> None:
        super().__init__(f"no viable random genome in {tries} draws")
        self.tries = tries


def random_viable(rng: np.random.Generator, max_tries: int = 10_000) -> tuple[Genome, BodyPlan, int]:
    """``(genome, plan, tries)``: the first of ``random_genome(rng)``, ``random_genome(rng)``, ... whose
    body is viable, and how many genomes were drawn; raises :class:`NoViableBody` after ``max_tries``."""
    for tries in range(1, max_tries + 1):
        genome = random_genome(rng)
        plan = decode(genome)
        if plan.viable:
            return genome, plan, tries
    raise NoViableBody(max_tries)
