import math

import numpy as np
import pytest

from asyncevo.body import decode
from asyncevo.evolution.config import EvolutionConfig
from asyncevo.evolution import EvolutionPolicy, Learned
from asyncevo.seeding import SeedTree


def finish_all(policy, robots, now, rng):
    updates = []
    for r in robots:
        upd = policy.finished(r, Learned(n_evals=1, fitness=float(rng.random()), best_params=np.zeros(3)), now)
        if upd is not None:
            updates.append(upd)
    return updates


def test_initial_population_is_p_viable_random_robots():
    policy = EvolutionPolicy(EvolutionConfig(pool_size=7), SeedTree(1))
    robots = policy.initial_population()
    assert len(robots) == 7 and all(r.plan.viable and r.parents == (-1, -1) for r in robots)
    assert [r.robot_id for r in robots] == list(range(7))
    with pytest.raises(RuntimeError):
        policy.initial_population()


def test_asynchronous_policy_replaces_one_by_one_after_the_warm_up():
    P = 6
    policy = EvolutionPolicy(EvolutionConfig(pool_size=P, n_sync=1, removal="oldest"), SeedTree(2))
    rng = np.random.default_rng(0)
    learning = policy.initial_population()
    updates = finish_all(policy, learning[:-1], 1.0, rng)
    assert updates == [] and policy.updates == 0 and len(policy.learning) == 1  # no child before P entered
    assert all(r.age == 0 for r in policy.parents)
    (warm,) = finish_all(policy, learning[-1:], 1.5, rng)
    assert warm.index == 0 and warm.removed == () and len(warm.children) == P and warm.entered == P
    assert all(r.age == 1 for r in policy.parents) and len(policy.learning) == P
    children = list(warm.children)
    updates = finish_all(policy, children, 2.0, rng)
    assert len(updates) == P and all(len(u.children) == 1 for u in updates)
    assert all(len(u.removed) == 1 and len(u.members) == P for u in updates)
    assert [u.entered for u in updates] == list(range(P + 1, 2 * P + 1))
    assert len(policy.learning) == P  # the learning pool stays at P
    assert all(c.parents[0] >= 0 or c.parents == (-1, -1) for c in children)


def test_breed_warm_up_applies_the_n_rule_from_the_first_robot():
    P = 6
    policy = EvolutionPolicy(EvolutionConfig(pool_size=P, n_sync=1, removal="oldest", warmup="breed"), SeedTree(2))
    rng = np.random.default_rng(0)
    learning = policy.initial_population()
    updates = finish_all(policy, learning, 1.0, rng)
    assert len(updates) == P and all(len(u.children) == 1 for u in updates)
    assert [len(u.removed) for u in updates] == [0] * P
    assert [len(u.members) for u in updates] == list(range(1, P + 1))
    assert [u.entered for u in updates] == list(range(1, P + 1))
    first_child = updates[0].children[0]
    assert first_child.parents == (learning[0].robot_id, learning[0].robot_id) or first_child.parents == (-1, -1)


@pytest.mark.parametrize("n_sync", [1, 3, 6])
def test_the_warm_up_makes_exactly_p_children_whatever_n(n_sync):
    P = 6
    policy = EvolutionPolicy(EvolutionConfig(pool_size=P, n_sync=n_sync), SeedTree(4))
    rng = np.random.default_rng(1)
    learning = policy.initial_population()
    updates = finish_all(policy, learning, 1.0, rng)
    assert len(updates) == 1 and len(updates[0].children) == P and updates[0].entered == P
    updates = finish_all(policy, list(updates[0].children), 2.0, rng)
    assert len(updates) == P // n_sync and all(len(u.children) == n_sync for u in updates)


def test_novelty_tournaments_use_scores_of_the_whole_pool_computed_once_per_update():
    P = 8
    policy = EvolutionPolicy(EvolutionConfig(pool_size=P, n_sync=P, objective="novelty", novelty_k=3,
                                             novelty_archive=True, novelty_archive_probability=0.5), SeedTree(7))
    rng = np.random.default_rng(2)
    (u0,) = finish_all(policy, policy.initial_population(), 1.0, rng)
    plans = [r.plan for r in policy.parents]
    from asyncevo.body import positional_distance

    expected = []
    for a in plans:  # self included at distance 0, k = 3 nearest (the archive was empty when scored)
        d = sorted(positional_distance(a, b) for b in plans)
        expected.append(sum(d[:3]) / 3)
    assert [policy.objective.scores[r.robot_id] for r in policy.parents] == pytest.approx(expected)
    assert 0 < policy.objective.novelty.archive_size <= P  # each member joined with probability 0.5


def test_synchronous_worst_removal_keeps_the_best_p():
    P = 5
    policy = EvolutionPolicy(EvolutionConfig(pool_size=P, n_sync=P, removal="worst"), SeedTree(3))
    rng = np.random.default_rng(1)
    first = policy.initial_population()
    (u0,) = finish_all(policy, first, 1.0, rng)
    assert u0.removed == () and len(u0.children) == P
    (u1,) = finish_all(policy, list(u0.children), 2.0, rng)
    everyone = {r.robot_id: r.fitness for r in first + list(u0.children)}
    best = sorted(everyone, key=lambda i: -everyone[i])[:P]
    assert sorted(u1.members) == sorted(best)
    assert all(not math.isnan(policy_r.removed_at) for policy_r in first + list(u0.children) if policy_r.robot_id in u1.removed)


def test_oldest_removal_keeps_the_youngest_and_ages_grow():
    P = 4
    policy = EvolutionPolicy(EvolutionConfig(pool_size=P, n_sync=P, removal="oldest"), SeedTree(4))
    rng = np.random.default_rng(2)
    (u0,) = finish_all(policy, policy.initial_population(), 1.0, rng)
    assert all(r.age == 1 for r in policy.parents)
    (u1,) = finish_all(policy, list(u0.children), 2.0, rng)
    assert sorted(u1.members) == sorted(c.robot_id for c in u0.children)


def test_children_are_viable_and_descend_from_tournament_winners():
    policy = EvolutionPolicy(EvolutionConfig(pool_size=8, n_sync=8, objective="novelty"), SeedTree(5))
    rng = np.random.default_rng(3)
    (u0,) = finish_all(policy, policy.initial_population(), 1.0, rng)
    ids = {r.robot_id for r in policy.parents}
    for child in u0.children:
        assert child.plan.viable and decode(child.genome).viable
        assert child.parents == (-1, -1) or set(child.parents) <= ids


def test_controller_archive_is_fed_by_finished_robots():
    from asyncevo.control import n_params

    policy = EvolutionPolicy(EvolutionConfig(pool_size=6, n_sync=6), SeedTree(6))
    robots = policy.initial_population()
    best: dict = {}
    for i, r in enumerate(robots):
        size = n_params(*r.plan.controller_shape)
        params = np.full(size, i / 10.0)
        best[r.plan.archive_key] = params  # later robots are strictly better
        policy.finished(r, Learned(n_evals=1, fitness=0.1 * (i + 1), best_params=params), 1.0)
    for r in robots:
        assert np.array_equal(policy.start_point(r), best[r.plan.archive_key])
    newcomer = policy.learning[0]
    expected = best.get(newcomer.plan.archive_key)
    got = policy.start_point(newcomer)
    assert (got is None) == (expected is None)


def test_same_seed_same_decisions():
    def trace(seed):
        policy = EvolutionPolicy(EvolutionConfig(pool_size=5, n_sync=1, removal="worst"), SeedTree(seed))
        rng = np.random.default_rng(9)
        robots = policy.initial_population()
        out = []
        for _ in range(3):
            ups = finish_all(policy, robots, 1.0, rng)
            robots = [c for u in ups for c in u.children]
            out.append([(u.removed, u.members, [c.parents for c in u.children]) for u in ups])
        return out

    assert trace(8) == trace(8)
    assert trace(8) != trace(9)


def _reference_policy(P: int, N: int, **kw) -> EvolutionPolicy:
    return EvolutionPolicy(EvolutionConfig(pool_size=P, n_sync=N, update_sequence="reference", **kw), SeedTree(3))


def _finish_one(policy, robot, now, fitness=0.5):
    return policy.finished(robot, Learned(n_evals=1, fitness=fitness, best_params=np.zeros(3)), now)


def test_reference_synchronous_sequence_on_a_pool_of_four() -> None:
    # M_NIPES.cpp@4ef0f145, N = P = 4: warm-up end breeds P - 1 = 3 (the finishing learner still
    # counts); the pool stalls at 2P - 1 = 7 and the learning pool empties; init_next_pop breeds P = 4
    # from all 7, no removal, no ageing; the first of them makes the pool exactly 2P = 8: P removed at
    # once, ages + 1, 0 children; and again
    P = 4
    policy = _reference_policy(P, P)
    initial = policy.initial_population()
    steps = []  # (pool size after, removed, children) of every update, in order
    now = 0.0
    queue = list(initial)
    while len(steps) < 7:
        now += 1.0
        upd = _finish_one(policy, queue.pop(0), now)
        if upd is not None:
            steps.append((len(upd.members), len(upd.removed), len(upd.children)))
            assert len(policy.parents) == len(upd.members)
            queue.extend(upd.children)
        assert len(policy.learning) == len(queue)
    assert steps == [(4, 0, 3), (7, 0, 4), (4, 4, 0), (7, 0, 4), (4, 4, 0), (7, 0, 4), (4, 4, 0)]


def test_reference_stall_breeding_neither_removes_nor_ages() -> None:
    P = 4
    policy = _reference_policy(P, P)
    initial = policy.initial_population()
    for i, r in enumerate(initial):
        warm = _finish_one(policy, r, 1.0 + i)
    assert all(r.age == 1 for r in policy.parents)
    children = list(warm.children)
    for c in children[:-1]:
        assert _finish_one(policy, c, 5.0) is None
    stall = _finish_one(policy, children[-1], 6.0)
    assert stall.removed == () and len(stall.children) == P and len(stall.members) == 2 * P - 1
    assert sorted(r.age for r in policy.parents) == [0, 0, 0, 1, 1, 1, 1]  # nobody aged
    assert all(c.born_update == stall.index for c in stall.children)


@pytest.mark.parametrize("N", [1, 2, 3])
def test_reference_sequence_below_p_keeps_p_minus_one_learners(N: int) -> None:
    P = 4
    policy = _reference_policy(P, N)
    queue = list(policy.initial_population())
    sizes = []
    for step in range(30):
        upd = _finish_one(policy, queue.pop(0), float(step))
        if upd is not None:
            queue.extend(upd.children)
            sizes.append((len(upd.removed), len(upd.children)))
        assert len(policy.learning) == len(queue)
    assert sizes[0] == (0, P - 1)
    assert all(s == (N, N) for s in sizes[1:])  # an update at exactly P + N: N out, N in
    assert len(policy.learning) in range(P - N, P)  # never P learners at once


def test_reference_sequence_with_one_robot_breeds_after_every_entry() -> None:
    policy = _reference_policy(1, 1)
    (robot,) = policy.initial_population()
    warm = _finish_one(policy, robot, 1.0)  # P - 1 = 0 children, the learning pool empties: 1 child
    assert warm.removed == () and len(warm.children) == 1
    nxt = _finish_one(policy, warm.children[0], 2.0)
    assert len(nxt.removed) == 1 and len(nxt.children) == 1 and len(nxt.members) == 1


def _pool_of_equal_fitness(worst_ties: str):
    # P = 2, N = 1: robot 1 enters before robot 0; at the next entry one of three equal-fitness robots goes
    policy = EvolutionPolicy(EvolutionConfig(pool_size=2, n_sync=1, removal="worst", worst_ties=worst_ties), SeedTree(4))
    r0, r1 = policy.initial_population()
    _finish_one(policy, r1, 1.0)
    warm = _finish_one(policy, r0, 2.0)
    return policy, _finish_one(policy, warm.children[0], 3.0)


def test_worst_ties_earliest_removes_the_lowest_pool_position() -> None:
    _, upd = _pool_of_equal_fitness("earliest")  # remove_worst_gene's strict ">" scan: index 0
    assert upd.removed == (1,)


def test_worst_ties_oldest_removes_the_oldest_then_the_lowest_id() -> None:
    _, upd = _pool_of_equal_fitness("oldest")
    assert upd.removed == (0,)
