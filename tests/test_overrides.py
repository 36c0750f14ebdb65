"""--set strings and dotted-key dicts: parsed as TOML values, applied to a nested config dict."""

from __future__ import annotations

import pytest

from asyncevo.errors import UserError
from asyncevo.overrides import apply_sets, overrides_dict, parse_set


def test_values_are_toml_and_bare_words_are_strings():
    assert parse_set("cluster.cores=32") == (["cluster", "cores"], 32)
    assert parse_set("task.evaluator=kinematic") == (["task", "evaluator"], "kinematic")
    assert overrides_dict(["a.b=[1, 2]", "c=true"]) == {"a.b": [1, 2], "c": True}


def test_overrides_make_tables_and_leave_the_input_alone():
    data = {"cluster": {"cores": 2}}
    out = apply_sets(data, {"cluster.cores": 4, "stop.robots": 9})
    assert out == {"cluster": {"cores": 4}, "stop": {"robots": 9}} and data == {"cluster": {"cores": 2}}


@pytest.mark.parametrize("assignment, message", [
    ("cores", "expected key=value"),
    ("=3", "empty key"),
    ("cluster..cores=3", "the key has an empty part"),
    ('"cluster.cores"=3', "quotes are not part of a key"),
    ("'cluster'.cores=3", "quotes are not part of a key"),
])
def test_bad_keys_are_named(assignment, message):
    with pytest.raises(UserError, match=message):
        apply_sets({}, [assignment])


def test_an_override_through_a_value_names_it():
    with pytest.raises(UserError, match="cluster is not a table"):
        apply_sets({"cluster": 3}, ["cluster.cores=2"])


def test_a_table_value_sets_the_keys_it_names_and_keeps_the_others():
    from asyncevo.overrides import apply_sets

    data = {"stop": {"robots": 24}, "task": {"evaluator": "pybullet", "arena": "side_obstacles"}}
    got = apply_sets(data, {"stop": {"evaluations": 100}, "task": {"evaluator": "trivial"}})
    assert got == {"stop": {"robots": 24, "evaluations": 100}, "task": {"evaluator": "trivial", "arena": "side_obstacles"}}
    assert apply_sets(data, ["stop={evaluations=100}"])["stop"] == {"robots": 24, "evaluations": 100}
    assert data["stop"] == {"robots": 24}  # the input is not changed


def test_a_key_given_twice_is_refused_not_one_silently_winning():
    from asyncevo.overrides import overrides_dict

    with pytest.raises(UserError, match="stop.robots: given twice"):
        overrides_dict({"stop": {"robots": 5}, "stop.robots": 6})
    with pytest.raises(UserError, match="stop.robots: given twice"):
        overrides_dict(["stop.robots=5", "stop.robots=6"])


def test_an_override_of_n_replaces_the_configs_other_spelling_of_it():
    from pathlib import Path

    from asyncevo.config import load_config

    base = {"evolution": {"pool_size": 20, "n_sync": 4, "removal": "oldest"}}
    out = apply_sets(base, {"evolution.sync_ratio": 0.5})
    assert out["evolution"] == {"pool_size": 20, "sync_ratio": 0.5, "removal": "oldest"}
    assert base["evolution"]["n_sync"] == 4  # the input left alone
    assert apply_sets({"evolution": {"sync_ratio": 0.5}}, ["evolution.n_sync=3"])["evolution"] == {"n_sync": 3}
    with pytest.raises(UserError, match="both given"):
        apply_sets(base, {"evolution.sync_ratio": 0.5, "evolution.n_sync": 2})
    # every shipped scenario sets n_sync: a sync_ratio override takes its place
    scenario = Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "ago.toml"
    assert load_config(scenario, sets={"evolution.sync_ratio": 0.2}).evolution.n_sync == 5  # P = 25
    assert load_config(scenario, sets={"evolution.sync_ratio": 1.0}).evolution.n_sync == 25
