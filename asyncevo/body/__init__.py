"""Body-plans: CPPN genome (networkx graph compiled to numpy), decoder + repair, organs, and the
morphological descriptor / distance / features.

``genome = random_genome(rng)``; ``child = mutate(crossover(a, b, rng), rng)``; ``plan = decode(genome)``;
``morph_distance(plan_a, plan_b)``. See :mod:`asyncevo.body.decode` for the decoding pipeline. These
are the default (``asyncevo``) encoding's functions; :mod:`asyncevo.body.encoding` holds every body
encoding behind one registry (``encoding(name).random / decode / mutate / crossover / to_json``).
"""

from __future__ import annotations

from asyncevo.body.cppn import CompiledCPPN, compile_cppn
from asyncevo.body.decode import decode
from asyncevo.body.descriptor import (
    morph_descriptor,
    morph_distance,
    morph_features,
    morph_variance,
    morph_variance_value,
    positional_distance,
)
from asyncevo.body.genome import (
    Genome,
    crossover,
    genome_from_json,
    genome_to_json,
    genomes_equal,
    mutate,
    random_genome,
    validate_genome,
)
from asyncevo.body.plan import BodyPlan, Organ
from asyncevo.body.viable import NoViableBody, random_viable

__all__ = [
    "BodyPlan",
    "CompiledCPPN",
    "Genome",
    "NoViableBody",
    "Organ",
    "compile_cppn",
    "crossover",
    "decode",
    "genome_from_json",
    "genome_to_json",
    "genomes_equal",
    "morph_descriptor",
    "morph_distance",
    "morph_features",
    "morph_variance",
    "morph_variance_value",
    "mutate",
    "positional_distance",
    "random_genome",
    "random_viable",
    "validate_genome",
]
