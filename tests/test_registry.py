"""The plug-in registries: names, lazy entries, one clear error, and what config and the CLI read."""

from __future__ import annotations

import pytest

from asyncevo.registry import Registry


def test_register_load_and_lazy_entries():
    reg = Registry("gadget", {"lazy": "asyncevo.evaluators.trivial:TrivialEvaluator"})

    @reg.register("eager")
    class Eager:
        pass

    assert list(reg) == ["lazy", "eager"]
    assert reg.load("eager") is Eager
    from asyncevo.evaluators.trivial import TrivialEvaluator

    assert reg.load("lazy") is TrivialEvaluator
    with pytest.raises(ValueError, match="unknown gadget 'moon'; choose from lazy, eager"):
        reg.load("moon")
    copy = reg.copy()
    copy.register("more")(object)
    assert "more" in copy and "more" not in reg and copy.kind == "gadget"


def test_a_name_registered_twice_by_two_owners_raises_naming_both():
    from asyncevo.registry import DuplicateName

    reg = Registry("gadget", {"lazy": "somewhere.else:Thing"})

    class First:
        pass

    reg.register("first")(First)
    reg.register("first")(First)  # the same owner again (a module reloaded): allowed
    with pytest.raises(DuplicateName, match=r"gadget 'first' is registered twice: by test_registry:.*First and by test_registry:.*Second"):
        @reg.register("first")
        class Second:
            pass

    with pytest.raises(DuplicateName, match="gadget 'lazy' is registered twice: by somewhere.else:Thing and by other.place:Thing"):
        reg.add("lazy", "other.place:Thing")
    with pytest.raises(DuplicateName, match="registered twice"):
        Registry("gadget", {"a": "x:A"}).add("a", "y:A")
    assert reg.load("first") is First


def test_two_settings_with_one_key_in_one_section_raise_naming_both_owners():
    from dataclasses import dataclass

    from asyncevo.settings import section, setting

    @dataclass(frozen=True)
    class SimTime:
        setup_s: float = setting(0.04, None, "set-up")

    @dataclass(frozen=True)
    class PerVoxel:
        setup_s: float = setting(0.5, None, "another set-up")

    with pytest.raises(ValueError, match=r"config section CostConfig: key 'setup_s' is declared by both test_registry\..*SimTime and test_registry\..*PerVoxel"):
        section("CostConfig", [], [SimTime, PerVoxel])
    with pytest.raises(ValueError, match="key 'model' is declared by both"):
        section("CostConfig", [("model", "str", setting("body"))], [_with_model()])
    assert [f for f in section("CostConfig", [], [SimTime]).__dataclass_fields__] == ["setup_s"]


def _with_model() -> type:
    from dataclasses import dataclass

    from asyncevo.settings import setting

    @dataclass(frozen=True)
    class Model:
        model: str = setting("x", None, "clashes with the section's own key")

    return Model


def test_every_plugin_of_a_section_has_its_own_table_named_after_no_key():
    """[cost] and [task] hold their own keys; each registered plug-in's settings are the table named
    after it, which no key of the section shares (config_tables.plugin_tables checks it)."""
    from asyncevo.config import SECTIONS
    from asyncevo.config_tables import plugin_tables
    from asyncevo.costs import COST_MODELS
    from asyncevo.evaluators import EVALUATORS
    from asyncevo.settings import keys

    assert list(plugin_tables(SECTIONS["cost"])) == list(COST_MODELS)
    assert list(plugin_tables(SECTIONS["task"])) == list(EVALUATORS)
    for name, cls in SECTIONS.items():
        assert not set(plugin_tables(cls)) & set(keys(cls)), name


def test_a_lazy_pair_gives_its_settings_without_importing_the_class():
    import subprocess
    import sys

    code = ("import sys; from asyncevo.evaluators import EVALUATORS; s = EVALUATORS.settings('pybullet'); "
            "print(s.__name__, 'pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["PhysicsSettings", "False"] and out.stderr == ""


def test_a_new_executor_is_one_class_and_one_registration_line(monkeypatch):
    """Registered by name, it is a --executor choice and make_executor builds it."""
    import argparse

    from asyncevo import executors
    from asyncevo.commands.executor_args import add_executor_arguments
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.executors.inline import InlineExecutor

    monkeypatch.setitem(executors.EXECUTORS, "elsewhere", "asyncevo.executors.inline:InlineExecutor")
    parser = argparse.ArgumentParser()
    add_executor_arguments(parser)
    assert parser.parse_args(["--executor", "elsewhere"]).executor == "elsewhere"
    with executors.make_executor("elsewhere", TrivialEvaluator) as ex:
        assert isinstance(ex, InlineExecutor)


def test_an_unknown_executor_is_one_line():
    from asyncevo.errors import UserError
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.executors import make_executor

    from asyncevo.executors import EXECUTORS

    with pytest.raises(UserError, match=f"unknown executor 'moon'; choose from {', '.join(EXECUTORS)} \\(a plug-in of your own: name its module in ASYNCEVO_PLUGINS\\)$"):
        make_executor("moon", TrivialEvaluator)


def test_an_old_name_reads_as_the_new_one_and_cannot_be_taken():
    from asyncevo.registry import DuplicateName, Registry

    class New:
        """The renamed entry."""

    reg = Registry("gadget", {"new": New})
    reg.alias("old", "new")
    assert "old" in reg and reg.load("old") is New and reg.canonical("old") == "new" and list(reg) == ["new"]
    assert reg.copy().canonical("old") == "new"
    with pytest.raises(DuplicateName, match="'old' is the old name of 'new'"):
        reg.add("old", New)
    with pytest.raises(DuplicateName, match="'new' is registered"):
        reg.alias("new", "other")
