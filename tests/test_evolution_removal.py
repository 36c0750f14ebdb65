"""Removal rules are a registry: a new one is one module plus one registration line."""

from __future__ import annotations

import textwrap

import polars as pl
import pytest

from asyncevo.config import config_from_dict
from asyncevo.errors import UserError
from asyncevo.evolution.removal import REMOVAL_RULES

YOUNGEST = '''
"""youngest: the lowest age first (ties: the latest entry first): the newcomer never stays."""


class Youngest:
    """Lowest age first, then the highest pool position."""

    def __init__(self, config, tree):
        pass

    def order(self, pool, ties):
        return sorted(range(len(pool)), key=lambda i: (pool[i].age, -i))
'''


def _config(removal: str):
    return config_from_dict({
        "seed": 2, "evolution": {"pool_size": 5, "n_sync": 1, "removal": removal},
        "learning": {"pop_size": 4, "budget": 8}, "task": {"evaluator": "trivial"},
        "cluster": {"cores": 3}, "cost": {"model": "lognormal"}, "stop": {"robots": 14},
    })


def test_a_new_removal_rule_is_one_module_and_one_line(tmp_path, monkeypatch):
    from asyncevo.runner import run

    (tmp_path / "youngest_rule.py").write_text(textwrap.dedent(YOUNGEST))
    monkeypatch.syspath_prepend(str(tmp_path))
    REMOVAL_RULES.add("youngest", "youngest_rule:Youngest")  # the one line
    try:
        run(_config("youngest"), tmp_path / "run", executor="inline")
    finally:
        del REMOVAL_RULES["youngest"]
    pool = pl.read_parquet(tmp_path / "run" / "pool.parquet")
    robots = pl.read_parquet(tmp_path / "run" / "robots.parquet")
    initial = set(robots.filter(pl.col("born_update") == -1)["robot_id"].to_list())
    later = pool.filter(pl.col("update") > 0)
    assert later["update"].n_unique() >= 5
    # every update after the warm-up removed the robot that had just entered: the first P stay
    for (_,), members in later.group_by("update"):
        assert set(members["robot_id"].to_list()) == initial
    removed = set(robots.filter(pl.col("removed_at").is_not_null())["robot_id"].to_list())
    assert removed and not removed & initial


def test_an_unknown_removal_rule_is_one_line_naming_the_choices():
    with pytest.raises(UserError) as err:
        _config("youngest")
    message = str(err.value)
    assert "\n" not in message and "evolution.removal" in message and "oldest, worst" in message


def test_builtin_rules_order_every_member(tmp_path):
    import numpy as np

    from asyncevo.evolution.config import EvolutionConfig
    from asyncevo.seeding import SeedTree
    from types import SimpleNamespace

    pool = [SimpleNamespace(robot_id=i, age=a, fitness=f, plan=None) for i, (a, f) in enumerate([(2, 0.5), (0, 0.1), (2, 0.1), (1, 0.9)])]
    ties = np.array([0.9, 0.1, 0.2, 0.3])
    oldest = REMOVAL_RULES.load("oldest")(EvolutionConfig(), SeedTree(0))
    assert oldest.order(pool, ties) == [2, 0, 3, 1]  # ages 2, 2 by their tie keys, then 1, then 0
    worst = REMOVAL_RULES.load("worst")
    assert worst(EvolutionConfig(), SeedTree(0)).order(pool, ties) == [2, 1, 0, 3]  # 0.1 (older first), 0.5, 0.9
    assert worst(EvolutionConfig(worst_ties="earliest"), SeedTree(0)).order(pool, ties) == [1, 2, 0, 3]
