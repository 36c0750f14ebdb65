"""NIPESConfig: reference defaults, validation naming the field, plain-dict round trip."""

from __future__ import annotations

import dataclasses
import math

import pytest

from asyncevo.learning import NIPESConfig


def test_defaults_are_the_reference_values() -> None:
    c = NIPESConfig()
    assert (c.pop_size, c.pop_factor, c.pop_max) == (10, 2, 40)
    assert (c.sigma0, c.lower, c.upper) == (1.0, -1.0, 1.0)
    assert (c.novelty_ratio, c.novelty_decrement, c.novelty_k) == (1.0, 0.05, 15)
    assert (c.archive_threshold, c.archive_probability) == (0.9, 0.4)
    assert (c.stagnation_length, c.fitness_stagnation_std, c.descriptor_stagnation_std) == (20, 0.05, 0.05)
    assert (c.budget, c.target_fitness, c.max_not_moved) == (200, 0.95, 50)
    assert (c.restart_point, c.dropped, c.not_moved_count) == ("start", "ordinary", "total")
    assert c.cma_lazy_gap is None and c.cma_lazy_factor == 5.0
    assert not hasattr(c, "elitist_restart")  # replaced by restart_point="best"


@pytest.mark.parametrize("field, options", [
    ("restart_point", ("start", "random", "best")), ("dropped", ("ordinary", "worst")),
    ("not_moved_count", ("total", "consecutive")),
])
def test_choice_fields_accept_exactly_their_options(field: str, options: tuple[str, ...]) -> None:
    for option in options:
        c = NIPESConfig(**{field: option})
        assert getattr(c, field) == option and NIPESConfig.from_mapping(c.to_dict()) == c
    for bad in ("x", "", options[0].upper(), options[0] + " ", 1, None, True):
        with pytest.raises(ValueError, match=rf"NIPESConfig\.{field}\b") as info:
            NIPESConfig(**{field: bad})
        assert repr(bad) in str(info.value) and all(o in str(info.value) for o in options)


def test_the_removed_elitist_restart_field_is_an_unknown_key() -> None:
    with pytest.raises(ValueError, match="elitist_restart"):
        NIPESConfig.from_mapping({"elitist_restart": True})
    assert NIPESConfig.from_mapping({"restart_point": "best"}).restart_point == "best"


@pytest.mark.parametrize("field, value", [
    ("pop_size", 3), ("pop_size", 10.0), ("pop_size", True),
    ("pop_factor", 0), ("pop_max", 5),
    ("sigma0", 0.0), ("sigma0", math.inf), ("sigma0", math.nan),
    ("lower", math.nan), ("upper", -1.0), ("upper", math.inf),
    ("restart_point", "x"), ("restart_point", None), ("dropped", 1), ("dropped", "Worst"),
    ("not_moved_count", "x"), ("not_moved_count", False),
    ("novelty_ratio", 1.5), ("novelty_decrement", -0.1), ("archive_probability", 2.0),
    ("novelty_k", 0), ("archive_threshold", -1.0), ("archive_threshold", math.inf),
    ("stagnation_length", 1), ("fitness_stagnation_std", -0.1), ("descriptor_stagnation_std", math.nan),
    ("budget", 0), ("target_fitness", math.nan), ("target_fitness", "0.9"), ("max_not_moved", 0),
    ("cma_lazy_gap", -1.0), ("cma_lazy_gap", math.inf), ("cma_lazy_factor", 0.0), ("cma_lazy_factor", None),
])
def test_invalid_values_raise_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=rf"NIPESConfig\.{field}\b"):
        NIPESConfig(**{field: value})


def test_none_disables_optional_tests_and_inf_target_is_allowed() -> None:
    c = NIPESConfig(archive_threshold=None, fitness_stagnation_std=None, descriptor_stagnation_std=None,
                    target_fitness=math.inf, cma_lazy_gap=5)
    assert c.fitness_stagnation_std is None and c.target_fitness == math.inf


def test_frozen_and_round_trip() -> None:
    c = NIPESConfig(budget=500, pop_max=80)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.budget = 3  # type: ignore[misc]
    assert NIPESConfig.from_mapping(c.to_dict()) == c
    with pytest.raises(ValueError, match="popsize"):
        NIPESConfig.from_mapping({"popsize": 10})
