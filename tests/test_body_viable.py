"""random_viable: the first viable body of a genome stream, the same draws as a hand-written loop."""

import numpy as np
import pytest

from asyncevo.body import NoViableBody, decode, genomes_equal, random_genome, random_viable


def test_random_viable_takes_the_first_viable_genome_of_the_stream():
    for seed in range(5):
        genome, plan, tries = random_viable(np.random.default_rng(seed))
        rng = np.random.default_rng(seed)
        drawn = [random_genome(rng) for _ in range(tries)]
        assert [decode(g).viable for g in drawn] == [False] * (tries - 1) + [True]
        assert genomes_equal(genome, drawn[-1]) and plan.viable


def test_random_viable_gives_up_after_max_tries(monkeypatch):
    from asyncevo.body.encoding import encoding

    monkeypatch.setattr(encoding("asyncevo"), "decode", lambda g: type("Plan", (), {"viable": False})())
    with pytest.raises(NoViableBody, match="3 draws") as info:
        random_viable(np.random.default_rng(0), max_tries=3)
    assert info.value.tries == 3
