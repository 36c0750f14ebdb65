"""The collector's run settings: applied inside, restored after, nested uses leave the outer alone."""

from __future__ import annotations

import gc

import pytest

from asyncevo.engine.gc_policy import YOUNG_THRESHOLD, run_collector


def test_settings_inside_and_restored_after() -> None:
    before = gc.get_threshold()
    with run_collector():
        assert gc.get_threshold() == (YOUNG_THRESHOLD, *before[1:])
        assert gc.get_freeze_count() > 0  # what existed before the run is frozen
    assert gc.get_threshold() == before
    assert gc.get_freeze_count() == 0


def test_restored_when_the_run_raises() -> None:
    before = gc.get_threshold()
    with pytest.raises(ValueError), run_collector():
        raise ValueError("boom")
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0


def test_nested_use_keeps_the_outer_settings() -> None:
    before = gc.get_threshold()
    with run_collector():
        with run_collector():
            assert gc.get_threshold()[0] == YOUNG_THRESHOLD
        assert gc.get_threshold()[0] == YOUNG_THRESHOLD and gc.get_freeze_count() > 0
    assert gc.get_threshold() == before


def test_a_disabled_collector_stays_untouched() -> None:
    before = gc.get_threshold()
    gc.disable()
    try:
        with run_collector():
            assert gc.get_threshold() == before and gc.get_freeze_count() == 0
    finally:
        gc.enable()


def test_cyclic_garbage_of_the_run_is_still_collected() -> None:
    import weakref

    class Node:
        pass

    with run_collector():
        a, b = Node(), Node()
        a.other, b.other = b, a  # a cycle
        alive = weakref.ref(a)
        del a, b  # garbage now, freed only by the collector
        assert alive() is not None
        gc.collect()
        assert alive() is None  # collected inside the run (only what existed before it is frozen)


def test_the_engine_makes_its_initial_population_under_the_run_settings(monkeypatch) -> None:
    from engine_helpers import run_trivial, small_config

    from asyncevo.evolution import EvolutionPolicy

    seen = []
    made = EvolutionPolicy.initial_population

    def watched(self, now: float = 0.0):
        seen.append((gc.get_threshold()[0], gc.get_freeze_count() > 0))
        return made(self, now)

    monkeypatch.setattr(EvolutionPolicy, "initial_population", watched)
    before = gc.get_threshold()
    run_trivial(small_config(stop={"robots": 2}), None, budget=4)
    assert seen == [(YOUNG_THRESHOLD, True)]  # decoded with the run's thresholds, the set-up frozen
    assert gc.get_threshold() == before
