"""Morphological descriptor, distance (symmetric, zero iff equal descriptors), features, variance."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from asyncevo.body import (decode, morph_descriptor, morph_distance, morph_features, morph_variance, morph_variance_value, mutate,
                           positional_distance, random_genome)
from asyncevo.body.decode import BASE_RING_MASK
from asyncevo.body.geometry import ORGAN_CODE, VOXEL_SIZE
from asyncevo.body.plan import BodyPlan, Organ

SEEDS = st.integers(min_value=0, max_value=2**63 - 1)


def organ(kind: str, cell, normal=(1, 0, 0)) -> Organ:
    position = tuple((c + 0.5 * n) * VOXEL_SIZE for c, n in zip(cell, normal))
    return Organ(kind=kind, cell=tuple(cell), normal=tuple(normal), position=position, roll=0.0)


def body(*organs: Organ, voxels: np.ndarray | None = None) -> BodyPlan:
    return BodyPlan(voxels=BASE_RING_MASK.copy() if voxels is None else voxels, organs=tuple(organs))


def test_descriptor_holds_organ_codes_at_their_cells() -> None:
    plan = body(organ("wheel", (3, 0, -5)), organ("leg", (-3, 1, -5), (-1, 0, 0)), organ("caster", (0, 3, -5), (0, 1, 0)))
    desc = morph_descriptor(plan)
    assert desc.shape == (11, 11, 11) and np.issubdtype(desc.dtype, np.integer)
    assert desc[8, 5, 0] == ORGAN_CODE["wheel"] == 1
    assert desc[2, 6, 0] == ORGAN_CODE["leg"] == 3
    assert desc[5, 8, 0] == ORGAN_CODE["caster"] == 4
    assert np.count_nonzero(desc) == 3
    with pytest.raises(ValueError):
        desc[0, 0, 0] = 1  # read-only: it is cached on the plan


def test_two_organs_on_one_voxel_keep_the_larger_code_whatever_their_order() -> None:
    a, b = organ("sensor", (3, 3, -5), (1, 0, 0)), organ("wheel", (3, 3, -5), (0, 1, 0))
    assert morph_descriptor(body(a, b))[8, 8, 0] == morph_descriptor(body(b, a))[8, 8, 0] == 2


def test_distance_rules_on_hand_made_bodies() -> None:
    empty = body()
    wheel = body(organ("wheel", (3, 0, -5)))
    sensor_same_cell = body(organ("sensor", (3, 0, -5)))
    wheel_3_away = body(organ("wheel", (3, -2, -4)))
    leg_2_away = body(organ("leg", (3, 2, -5)))
    assert morph_distance(wheel, wheel) == 0
    assert morph_distance(wheel, empty) == 11  # nothing to pair with
    assert morph_distance(wheel, sensor_same_cell) == 11  # same cell, other type
    assert morph_distance(wheel, wheel_3_away) == 3  # paired, Manhattan 2 + 1
    assert morph_distance(wheel, leg_2_away) == 2 + 11
    two = body(organ("wheel", (3, 0, -5)), organ("sensor", (-3, 0, -5), (-1, 0, 0)))
    assert morph_distance(two, wheel) == 11
    assert morph_distance(two, leg_2_away) == 2 + 11 + 11  # the leg pairs with the closer wheel


def test_pairing_is_global_and_symmetric_where_a_one_sided_greedy_is_not() -> None:
    # along y: A has wheels at 0 and 3, B at 2 and -5. Scanning A's organs in order would pair 0-2 (2)
    # then 3-(-5) (8) = 10; scanning B's would pair 2-3 (1) then -5-0 (5) = 6. The global order by
    # distance pairs 2-3 first, then 0-(-5), both ways.
    a = body(organ("wheel", (3, 0, -5)), organ("wheel", (3, 3, -5)))
    b = body(organ("wheel", (3, 2, -5)), organ("wheel", (3, -5, -5)))
    assert morph_distance(a, b) == morph_distance(b, a) == 1 + 5


def test_positional_distance_matches_each_organ_of_the_larger_set_to_its_nearest() -> None:
    empty = body()
    wheel = body(organ("wheel", (3, 0, -5)))
    assert positional_distance(wheel, wheel) == 0
    assert positional_distance(wheel, empty) == positional_distance(empty, wheel) == 11
    assert positional_distance(wheel, body(organ("sensor", (3, 0, -5)))) == 11  # same cell, other type
    assert positional_distance(wheel, body(organ("leg", (3, 2, -5)))) == 2 + 11
    # not one-to-one: both wheels of A take B's single leg as their nearest (2 + 11 and 4 + 11), where
    # the one-to-one matching pairs one and charges 11 for the other
    a = body(organ("wheel", (3, 0, -5)), organ("wheel", (3, 4, -5)))
    leg = body(organ("leg", (3, 2, -5)))
    assert positional_distance(a, leg) == positional_distance(leg, a) == (2 + 11) + (2 + 11)
    assert morph_distance(a, leg) == 2 + 11 + 11
    # the same example as the global-pairing test: A's organs each take their nearest in B
    # (0 -> 2: 2, 3 -> 2: 1); with equal counts the first argument's organs are matched, so B -> A
    # gives 2 -> 3: 1, -5 -> 0: 5
    a = body(organ("wheel", (3, 0, -5)), organ("wheel", (3, 3, -5)))
    b = body(organ("wheel", (3, 2, -5)), organ("wheel", (3, -5, -5)))
    assert positional_distance(a, b) == 2 + 1
    assert positional_distance(b, a) == 1 + 5


def test_positional_distance_breaks_ties_by_the_reference_cell_order() -> None:
    # B: a leg at (3, -1) and a wheel at (3, 1). A's wheel at (-3, 0) is 7 from both; the reference
    # scans cells x fastest, then y, then z, so the leg (y = -1) comes first: 7 + 11, not 7 + 0
    a = body(organ("sensor", (3, 0, -5)), organ("wheel", (-3, 0, -5), (-1, 0, 0)), organ("sensor", (0, 3, -5), (0, 1, 0)))
    b = body(organ("leg", (3, -1, -5)), organ("wheel", (3, 1, -5)))
    # (3, 0) sensor -> leg at 1 (tie with the wheel, either kind differs): 1 + 11; (-3, 0) wheel -> leg
    # at 7: 7 + 11; (0, 3) sensor -> wheel at 5: 5 + 11
    assert positional_distance(a, b) == (1 + 11) + (7 + 11) + (5 + 11)


def test_distance_accepts_descriptors() -> None:
    a, b = body(organ("wheel", (3, 0, -5))), body(organ("leg", (3, 2, -5)))
    assert morph_distance(morph_descriptor(a), morph_descriptor(b)) == morph_distance(a, b)
    with pytest.raises(ValueError, match="shape"):
        morph_distance(np.zeros((3, 3)), a)


@settings(deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow])
@given(seed_a=SEEDS, seed_b=SEEDS)
def test_distance_is_symmetric_zero_for_identical_and_positive_otherwise(seed_a: int, seed_b: int) -> None:
    a = decode(random_genome(np.random.default_rng(seed_a)))
    b = decode(mutate(random_genome(np.random.default_rng(seed_b)), np.random.default_rng(seed_a), rate=0.5))
    d_ab, d_ba = morph_distance(a, b), morph_distance(b, a)
    assert d_ab == d_ba
    assert morph_distance(a, a) == 0
    assert morph_distance(a, decode(random_genome(np.random.default_rng(seed_a)))) == 0
    same = np.array_equal(morph_descriptor(a), morph_descriptor(b))
    assert (d_ab == 0) == same
    if not same:
        assert d_ab >= 1


def test_distance_symmetry_on_random_organ_sets() -> None:
    rng = np.random.default_rng(0)
    kinds = ["wheel", "sensor", "leg", "caster"]
    for _ in range(300):
        plans = []
        for _ in range(2):
            cells = {tuple(int(v) for v in rng.integers(-5, 6, 3)) for _ in range(int(rng.integers(0, 9)))}
            plans.append(body(*(organ(kinds[int(rng.integers(4))], c) for c in sorted(cells))))
        a, b = plans
        assert morph_distance(a, b) == morph_distance(b, a)
        assert (morph_distance(a, b) == 0) == np.array_equal(morph_descriptor(a), morph_descriptor(b))


def test_distance_of_a_bigger_random_set_is_bounded_by_leaving_everything_unpaired_plus_distances() -> None:
    rng = np.random.default_rng(3)
    for a, b in itertools.pairwise(decode(random_genome(rng)) for _ in range(40)):
        n = len(a.organs) + len(b.organs)
        assert 0 <= morph_distance(a, b) <= n * 11 + min(len(a.organs), len(b.organs)) * 30


def test_features_and_variance_value() -> None:
    voxels = BASE_RING_MASK.copy()
    voxels[8, 5, 1] = True  # one voxel above the ring: height 2
    plan = body(organ("wheel", (3, 0, -5)), organ("wheel", (-3, 0, -5), (-1, 0, 0)), organ("leg", (0, 3, -5), (0, 1, 0)), organ("sensor", (3, 1, -4)), voxels=voxels)
    f = morph_features(plan)
    expected = [7 / 11, 7 / 11, 2 / 11, 25 / 1331, 2 / 16, 1 / 16, 2 / 16, 0.0]
    np.testing.assert_allclose(f, expected)
    assert morph_variance_value(plan) == pytest.approx(7 / 11 + 7 / 11 + 2 / 11 + (2 + 1 + 2 + 0) / 16)
    ring = body()
    assert morph_variance([plan, plan]) == 0.0
    values = [morph_variance_value(plan), morph_variance_value(ring)]
    assert morph_variance([plan, ring]) == pytest.approx(np.var(values))
    with pytest.raises(ValueError):
        morph_variance([])


def test_connector_extent_is_the_organs_bounding_box_with_the_origin() -> None:
    from asyncevo.body.descriptor import CONNECTOR_SCALE, connector_extent

    wheel = organ("wheel", (3, 0, -5))  # face centre x = 3.5 voxels, z = -5 voxels (0 in the reference's frame)
    sensor = organ("sensor", (-3, 1, 0), normal=(0, 1, 0))  # y = 1.5 voxels, z = 0 (+5 voxels)
    plan = body(wheel, sensor)
    w, d, h = connector_extent(plan)
    assert w == pytest.approx(6.5 * VOXEL_SIZE)  # from x = -3 to 3.5
    assert d == pytest.approx(1.5 * VOXEL_SIZE)  # from the origin (y = 0) to 1.5
    assert h == pytest.approx(5 * VOXEL_SIZE)  # from the origin height (the bottom layer's centre) to z = 0
    assert connector_extent(body()) == (0.0, 0.0, 0.0)
    f = morph_features(plan, "connectors")
    assert f[:3] == pytest.approx(np.array([w, d, h]) / CONNECTOR_SCALE)
    assert f[3:] == pytest.approx(morph_features(plan)[3:])  # only the dimensions change
    assert morph_features(plan)[0] == pytest.approx(7 / 11)  # voxels: the base ring spans 7 cells
    assert morph_variance_value(plan, "connectors") == pytest.approx(sum(f[[0, 1, 2, 4, 5, 6, 7]]))
    with pytest.raises(ValueError, match="voxels, connectors"):
        morph_features(plan, "boxes")


def test_the_descriptor_is_the_plans_memoised_organ_matrix():
    from asyncevo.body import random_viable

    _, plan, _ = random_viable(np.random.default_rng(8))
    assert morph_descriptor(plan) is plan.organ_matrix is plan.organ_matrix  # computed once per plan
    assert not plan.organ_matrix.flags.writeable and plan.organ_matrix.dtype == np.int8
    assert int(np.count_nonzero(plan.organ_matrix)) == len({o.cell for o in plan.organs})


def _desc(*cells_codes) -> np.ndarray:
    d = np.zeros((11, 11, 11), dtype=np.int8)
    for cell, code in cells_codes:
        d[cell] = code
    return d


def test_cell_order_x_slowest_picks_the_reference_loops_first_cell_on_a_tie() -> None:
    # S = B: a wheel at (1, 0, 0) and a sensor at (0, 0, 1); A's wheels at (1, 0, 1) and (10, 10, 10)
    # are each equally far from both (1 and 29). x fastest lists the wheel (z = 0) first, x slowest
    # (the reference's for x { for y { for z } }) the sensor (x = 0), which costs + 11 twice
    w, s = ORGAN_CODE["wheel"], ORGAN_CODE["sensor"]
    a = _desc(((1, 0, 1), w), ((10, 10, 10), w))
    b = _desc(((1, 0, 0), w), ((0, 0, 1), s))
    assert positional_distance(a, b, cell_order="x_fastest") == 1 + 29
    assert positional_distance(a, b, cell_order="x_slowest") == (1 + 11) + (29 + 11)
    with pytest.raises(ValueError, match="cell_order"):
        positional_distance(a, b, cell_order="z_first")
