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


def test_every_registry_holds_the_names_users_see():
    from asyncevo.costs import COST_MODELS
    from asyncevo.engine.queue import DISPATCH_ORDERS
    from asyncevo.evaluators import EVALUATORS
    from asyncevo.executors import EXECUTORS

    assert list(EVALUATORS) == ["pybullet", "kinematic", "trivial"]
    assert list(EXECUTORS) == ["inline", "process", "ray"]
    assert list(COST_MODELS) == ["body", "sim_time", "lognormal", "fixed", "measured", "trace"]
    assert list(DISPATCH_ORDERS) == ["fifo", "lifo", "random"]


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

    with pytest.raises(UserError, match="unknown executor 'moon'; choose from inline, process, ray"):
        make_executor("moon", TrivialEvaluator)
