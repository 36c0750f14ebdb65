"""Body-plans: CPPN genome (networkx graph compiled to numpy), decoder + repair, organs, and the
morphological descriptor / distance / features.

``genome = random_genome(rng)``; ``child = mutate(crossover(a, b, rng), rng)``; ``plan = decode(genome)``;
``morph_distance(plan_a, plan_b)``. See :mod:`asyncevo.body.decode` for the decoding pipeline. These
are the default (``asyncevo``) encoding's functions; :mod:`asyncevo.body.encoding` holds every body
encoding behind one registry (``encoding(name).random / decode / mutate / crossover / offspring / to_json``).
Its names load on first use (:mod:`asyncevo.lazy`): the decoder imports scipy.ndimage, the genome networkx.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from asyncevo.lazy import lazy_package

if TYPE_CHECKING:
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

lazy_package(__name__, {  # public name -> the module defining it
    "CompiledCPPN": "cppn", "compile_cppn": "cppn", "decode": "decode", "morph_descriptor": "descriptor",
    "morph_distance": "descriptor", "morph_features": "descriptor", "morph_variance": "descriptor",
    "morph_variance_value": "descriptor", "positional_distance": "descriptor", "Genome": "genome",
    "crossover": "genome", "genome_from_json": "genome", "genome_to_json": "genome", "genomes_equal": "genome",
    "mutate": "genome", "random_genome": "genome", "validate_genome": "genome", "BodyPlan": "plan",
    "Organ": "plan", "NoViableBody": "viable", "random_viable": "viable",
})
