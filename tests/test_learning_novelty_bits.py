"""Binary descriptors as bits: the same distances, bit for bit, as the exact float path."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.learning import NoveltyArchive
from asyncevo.learning.novelty import _exact_matrix
from asyncevo.learning.novelty_bits import binary_matrix, pack_counted, pack_rows, words_for


def _bits(rows: np.ndarray) -> np.ndarray:
    out = np.empty((len(rows), words_for(rows.shape[1])), dtype=np.uint64)
    assert pack_rows(rows, out)
    return out


def test_pack_rows_sets_one_bit_per_one_and_refuses_other_values() -> None:
    rows = np.zeros((2, 70))
    rows[0, [0, 63, 64, 69]] = 1.0
    bits = _bits(rows)
    assert bits.shape == (2, 2)
    assert bits[0, 0] == (1 | 1 << 63) and bits[0, 1] == (1 | 1 << 5) and not bits[1].any()
    for bad in (2.0, 0.5, -1.0, np.nan, np.inf):
        other = rows.copy()
        other[1, 3] = bad
        assert not pack_rows(other, np.empty((2, 2), dtype=np.uint64))
    rows[1, 0] = -0.0  # equal to 0
    assert _bits(rows)[1, 0] == 0


@pytest.mark.parametrize("seed", range(30))
def test_binary_matrix_equals_the_exact_float_matrix(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, m, d = int(rng.integers(1, 25)), int(rng.integers(0, 120)), int(rng.integers(1, 200))
    pop = (rng.random((n, d)) < rng.choice([0.05, 0.3, 0.9])).astype(float)
    arch = (rng.random((m, d)) < 0.3).astype(float)
    sq_pop, sq_arch = np.einsum("ij,ij->i", pop, pop), np.einsum("ij,ij->i", arch, arch)
    for self_distance in (0.0, np.inf):
        expected = _exact_matrix(sq_pop, sq_arch, pop @ pop.T, pop @ arch.T, self_distance)
        got = binary_matrix(_bits(pop), _bits(arch).reshape(m, -1), sq_pop, sq_arch, self_distance)
        assert got.tobytes() == expected.tobytes()


@pytest.mark.parametrize("seed", range(12))
def test_archive_scores_from_bits_equal_the_float_path(seed: int) -> None:
    rng = np.random.default_rng(seed)
    with_bits, without = NoveltyArchive(5, threshold=2.0, probability=0.4), NoveltyArchive(5, threshold=2.0,
                                                                                          probability=0.4)
    without._binary = False  # noqa: SLF001 - the float path, for comparison
    r1, r2 = np.random.default_rng(seed), np.random.default_rng(seed)
    for gen in range(15):
        pop = (rng.random((10, 64)) < 0.3).astype(float)
        if seed % 3 == 0 and gen == 9:
            pop[2, 5] = 2.0  # small integers, not binary: the archive leaves the bits from then on
        a, b = with_bits.score_and_update(pop, r1, 5, False), without.score_and_update(pop, r2, 5, False)
        assert a.tobytes() == b.tobytes()
        assert with_bits.scores(pop).tobytes() == without.scores(pop).tobytes()
    assert with_bits.items.tobytes() == without.items.tobytes()
    assert with_bits._binary == (seed % 3 != 0)  # noqa: SLF001


@pytest.mark.parametrize("seed", range(8))
def test_pack_counted_packs_and_counts_the_ones_as_the_squared_norms(seed: int) -> None:
    rng = np.random.default_rng(seed)
    rows = (rng.random((int(rng.integers(1, 30)), int(rng.integers(1, 200)))) < rng.choice([0.0, 0.3, 1.0])).astype(float)
    bits, ones = np.empty((len(rows), words_for(rows.shape[1])), dtype=np.uint64), np.empty(len(rows))
    assert pack_counted(rows, bits, ones)
    assert np.array_equal(bits, _bits(rows)) and ones.tobytes() == np.einsum("ij,ij->i", rows, rows).tobytes()
    rows[-1, -1] = 0.5
    assert not pack_counted(rows, bits, ones)


def test_the_archive_keeps_the_bits_of_the_rows_that_joined_from_a_scored_population() -> None:
    rng = np.random.default_rng(2)
    archive = NoveltyArchive(3, threshold=None, probability=0.5)
    archive.add_rows((rng.random((4, 70)) < 0.3).astype(float))
    for _ in range(6):
        archive.score_and_update((rng.random((10, 70)) < 0.3).astype(float), rng, 3, False)
    assert len(archive) > 10
    assert np.array_equal(archive._bits[: len(archive)], _bits(archive.items))  # noqa: SLF001
    assert np.array_equal(archive._sq[: len(archive)], np.einsum("ij,ij->i", archive.items, archive.items))  # noqa: SLF001
