"""Every registered plug-in satisfies its protocol (structurally: no base class needed)."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo import protocols
from asyncevo.costs import COST_MODELS, CostConfig, cost_model
from asyncevo.engine.queue import DISPATCH_ORDERS
from asyncevo.evaluators import EVALUATORS, EvalRequest, TaskSettings, evaluator_for
from asyncevo.seeding import SeedTree


@pytest.mark.parametrize("name", ["kinematic", "trivial"])  # pybullet: tests/test_evaluators_pybullet.py
def test_evaluators_are_evaluators(name):
    evaluator = evaluator_for(name)
    assert isinstance(evaluator, protocols.Evaluator)
    assert evaluator.batch_size >= 1


def test_the_fault_injector_is_an_evaluator(tmp_path):
    from asyncevo.evaluators.faults import FaultyEvaluator
    from asyncevo.evaluators.trivial import TrivialEvaluator

    faulty = FaultyEvaluator(TrivialEvaluator, tmp_path, {})
    assert isinstance(faulty, protocols.Evaluator) and faulty.name == "faulty-trivial"


@pytest.mark.parametrize("name", list(COST_MODELS))
def test_cost_models_are_cost_models(name, tmp_path):
    import dataclasses

    config = CostConfig(model=name)
    if name == "trace":
        trace = tmp_path / "times.csv"
        trace.write_text("eval,id,start_us,end_us\n0,0,0,1000\n1,0,1000,3000\n")
        config = dataclasses.replace(config, trace=str(trace))
    model = cost_model(config, SeedTree(0))
    assert isinstance(model, protocols.CostModel)
    assert isinstance(COST_MODELS.load(name).deterministic, bool)


@pytest.mark.parametrize("name", list(DISPATCH_ORDERS))
def test_dispatch_orders_are_dispatch_orders(name):
    assert isinstance(DISPATCH_ORDERS.load(name)(np.random.default_rng(0)), protocols.DispatchOrder)


def test_executors_and_their_handles(tmp_path):
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.executors.inline import InlineExecutor
    from asyncevo.executors.replay import ReplayExecutor

    request = EvalRequest(body=None, params=np.full(3, 0.2), seed=1, task=TaskSettings(), eval_id=0)
    with InlineExecutor(TrivialEvaluator) as inline:
        assert isinstance(inline, protocols.Executor)
        handle = inline.submit([request])[0]
        assert isinstance(handle, protocols.Handle)
        replay = ReplayExecutor({}, inline)
        assert isinstance(replay, protocols.Executor) and replay.failures is inline.failures


def test_learners_are_learners():
    from asyncevo.learning import NIPESLearner
    from asyncevo.learning.trivial import TrivialLearner

    assert isinstance(NIPESLearner(12, SeedTree(0)), protocols.Learner)
    assert isinstance(TrivialLearner(12, SeedTree(0)), protocols.Learner)


def test_an_object_missing_a_method_is_not_an_evaluator():
    class Half:
        name = "half"
        batch_size = 1

        def evaluate(self, request):
            return None

    assert not isinstance(Half(), protocols.Evaluator)
    assert "pybullet" in EVALUATORS
