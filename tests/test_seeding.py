import numpy as np
import pytest

from asyncevo.seeding import SeedTree


def test_named_children_are_stable_and_independent_of_order():
    a = SeedTree(7)
    first = a.rng("learner", 3).random(4)
    a.rng("evolution").random(100)  # asking for another stream does not shift this one
    again = SeedTree(7).rng("learner", 3).random(4)
    assert np.array_equal(first, again)


def test_different_names_and_seeds_give_different_streams():
    t = SeedTree(7)
    draws = {
        tuple(t.rng("learner", 3).integers(0, 2**31, 4)),
        tuple(t.rng("learner", 4).integers(0, 2**31, 4)),
        tuple(t.rng("evolution").integers(0, 2**31, 4)),
        tuple(SeedTree(8).rng("learner", 3).integers(0, 2**31, 4)),
    }
    assert len(draws) == 4


def test_child_path_composes():
    t = SeedTree(1)
    assert np.array_equal(t.child("a").child(2).rng().random(3), t.rng("a", 2).random(3))
    assert t.child("a", 2).path == t.child("a").child(2).path


def test_integer_seeds_are_32_bit_and_deterministic():
    t = SeedTree(5)
    value = t.integer("cma")
    assert 0 <= value < 2**32
    assert value == SeedTree(5).integer("cma")
    assert value != SeedTree(5).integer("cma", 1)


def test_string_and_small_int_keys_do_not_collide():
    t = SeedTree(3)
    assert t.child("x").path != t.child(0).path


@pytest.mark.parametrize("bad", [-1, 1.5, "7", True])
def test_bad_seeds_are_rejected(bad):
    with pytest.raises((ValueError, TypeError)):
        SeedTree(bad)


def test_global_rng_untouched():
    state = np.random.get_state()
    SeedTree(11).rng("anything").normal(size=100)
    after = np.random.get_state()
    assert state[0] == after[0] and np.array_equal(state[1], after[1]) and state[2:] == after[2:]


@pytest.mark.parametrize("seed", [0, 1, np.int64(7), 2**63 - 1])
def test_seed_problem_accepts_every_recordable_seed(seed):
    from asyncevo.seeding import MAX_SEED, seed_problem

    assert MAX_SEED == 2**63 - 1 and seed_problem(seed) is None


@pytest.mark.parametrize("seed, problem", [
    (-1, "at most 2**63 - 1 = 9223372036854775807"),
    (2**63, "at most 2**63 - 1 = 9223372036854775807"),
    (10**23, "at most 2**63 - 1"),
    (True, "a non-negative integer"),
    (1.0, "a non-negative integer"),
    ("3", "a non-negative integer"),
])
def test_seed_problem_names_what_is_wrong(seed, problem):
    from asyncevo.seeding import seed_problem

    assert problem in seed_problem(seed)
