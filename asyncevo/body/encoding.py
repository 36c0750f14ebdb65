"""Body encodings behind one registry: each owns its genome creation, decoder, mutation, crossover
and JSON form.

``evolution.body_encoding`` names the entry (``BODY_ENCODINGS``); :func:`encoding` gives its
instance. Every encoding decodes into the same :class:`~asyncevo.body.plan.BodyPlan` and meets the
same invariants (the repaired chassis of :func:`~asyncevo.body.decode.repair_chassis`, organ sites on
+-x / +-y faces, no organ overlapping the chassis, the head or another organ, at most 8 organs and 4
legs), so evaluators, descriptors and reports never ask which encoding made a body. The robots
table's ``genome`` column holds ``to_json(genome)``; a reader re-decodes it with the encoding named in
the run's ``config.toml``.

- ``asyncevo`` (the default): :mod:`asyncevo.body.genome` + :mod:`asyncevo.body.decode`.
- ``reference``: the reference framework's nn2 CPPN as it ran for the paper
  (:mod:`asyncevo.body.nn2_genome` + :mod:`asyncevo.body.nn2_decode`); its crossover leaves the child
  equal to parent 1, as the reference's did.
- ``reference_crossover``: the same with nn2's crossover rule as written (activations copied between
  nodes of equal degree).

A new encoding is one module with a class like :class:`AsyncevoEncoding` plus one registration line.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from asyncevo.body.decode import decode as _decode
from asyncevo.body.genome import Genome, crossover, genome_from_json, genome_to_json, genomes_equal, mutate, offspring, random_genome
from asyncevo.body.plan import BodyPlan
from asyncevo.registry import Registry


class NoViableBody(RuntimeError):
    """``tries`` genomes in a row decoded into non-viable bodies."""

    def __init__(self, tries: int) -> None:
        super().__init__(f"no viable random genome in {tries} draws")
        self.tries = tries


class AsyncevoEncoding:
    """asyncevo's CPPN (normalised inputs + bias, presence output, greedy placement); see
    :mod:`asyncevo.body.genome` and :mod:`asyncevo.body.decode`."""

    name = "asyncevo"
    genome_type = Genome
    json_format = "asyncevo-cppn"

    def __init__(self, cppn_sums: str = "ordered") -> None:
        self.cppn_sums = cppn_sums  # evolution.cppn_sums: asyncevo.body.cppn.SUM_RULES

    def random(self, rng: np.random.Generator) -> Any:
        """A random genome (every draw from ``rng``)."""
        return random_genome(rng)

    def decode(self, genome: Any) -> BodyPlan:
        """The body-plan ``genome`` encodes (deterministic)."""
        return _decode(genome, self.cppn_sums)

    def mutate(self, genome: Any, rng: np.random.Generator) -> Any:
        """A mutated copy (the argument is not modified)."""
        return mutate(genome, rng)

    def crossover(self, parent1: Any, parent2: Any, rng: np.random.Generator) -> Any:
        """A child of the two parents (neither is modified)."""
        return crossover(parent1, parent2, rng)

    def offspring(self, parent1: Any, parent2: Any, rng: np.random.Generator) -> Any:
        """``mutate(crossover(parent1, parent2, rng), rng)`` with one copy of the graph (neither parent modified)."""
        return offspring(parent1, parent2, rng)

    def to_json(self, genome: Any) -> str:
        """The genome as the robots table's ``genome`` text."""
        return genome_to_json(genome)

    def from_json(self, text: str) -> Any:
        """The genome written by :meth:`to_json`; ValueError with the reason otherwise."""
        return genome_from_json(text)

    def equal(self, a: Any, b: Any) -> bool:
        """Same genome."""
        return genomes_equal(a, b)


BODY_ENCODINGS = Registry("body encoding", {
    "asyncevo": AsyncevoEncoding,
    "reference": "asyncevo.body.nn2_decode:ReferenceEncoding",
    "reference_crossover": "asyncevo.body.nn2_decode:ReferenceCrossoverEncoding",
})

_INSTANCES: dict[tuple[str, str], Any] = {}


def encoding(name: str = "asyncevo", cppn_sums: str = "ordered") -> Any:
    """The (stateless, shared) instance of the encoding registered as ``name``; ``cppn_sums`` is the
    run's ``evolution.cppn_sums``, read by the ``asyncevo`` encoding only."""
    key = (name, cppn_sums if name == AsyncevoEncoding.name else "")
    if key not in _INSTANCES:
        cls = BODY_ENCODINGS.load(name)
        _INSTANCES[key] = cls(cppn_sums) if cls is AsyncevoEncoding else cls()
    return _INSTANCES[key]


def random_viable_with(enc: Any, rng: np.random.Generator, max_tries: int = 10_000) -> tuple[Any, BodyPlan, int]:
    """``(genome, plan, tries)``: the first of ``enc.random(rng)``, ``enc.random(rng)``, ... whose body
    is viable, and how many genomes were drawn; :class:`NoViableBody` after ``max_tries``."""
    for tries in range(1, max_tries + 1):
        genome = enc.random(rng)
        plan = enc.decode(genome)
        if plan.viable:
            return genome, plan, tries
    raise NoViableBody(max_tries)


def encoding_of(genome: Any) -> Any:
    """The encoding whose genomes have the type of ``genome`` (an in-memory genome says which)."""
    for name in BODY_ENCODINGS:
        enc = encoding(name)
        if isinstance(genome, enc.genome_type):
            return enc
    raise TypeError(f"{type(genome).__name__} is not the genome of any body encoding ({', '.join(BODY_ENCODINGS)})")


def genome_to_json_any(genome: Any) -> str:
    """The robots table's ``genome`` text of a genome of any encoding."""
    return encoding_of(genome).to_json(genome)


def genome_from_json_as(text: str, name: str | None = None) -> Any:
    """The genome in ``text``, read by the encoding ``name`` (a run's ``evolution.body_encoding``);
    ``None``: the encoding whose JSON ``format`` the text names. ValueError when they disagree."""
    try:
        fmt = json.loads(text).get("format")
    except (json.JSONDecodeError, TypeError, AttributeError) as exc:
        raise ValueError(f"genome JSON is not a JSON object: {exc}") from exc
    by_format: dict[str, str] = {}
    for n in BODY_ENCODINGS:  # encodings sharing a genome (reference, reference_crossover) decode alike
        by_format.setdefault(encoding(n).json_format, n)
    if name is None:
        if fmt not in by_format:
            raise ValueError(f"genome JSON format {fmt!r} is none of the body encodings' ({', '.join(by_format)})")
        name = by_format[fmt]
    elif fmt != encoding(name).json_format:
        raise ValueError(f"genome JSON format {fmt!r} is not body encoding {name!r}'s; set evolution.body_encoding "
                         f"to {by_format.get(fmt, 'the encoding that wrote it')!r}")
    return encoding(name).from_json(text)


def plan_from_json(text: str, name: str | None = None, cppn_sums: str = "ordered") -> BodyPlan:
    """The body-plan of a recorded genome (see :func:`genome_from_json_as`), decoded with the run's
    ``evolution.cppn_sums``."""
    genome = genome_from_json_as(text, name)
    enc = encoding_of(genome)
    if isinstance(enc, AsyncevoEncoding):
        enc = encoding(enc.name, cppn_sums)
    return enc.decode(genome)


def decode_any(genome: Any) -> BodyPlan:
    """Decode an in-memory genome of any registered encoding (its type says which)."""
    return encoding_of(genome).decode(genome)
