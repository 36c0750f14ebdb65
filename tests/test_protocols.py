"""The protocols' own promises (every registered plug-in is checked against its protocol in
tests/test_contracts.py): the parts that are not registered, and what the protocols reject."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo import protocols
from asyncevo.evaluators import EVALUATORS, EvalRequest, TaskSettings
from asyncevo.seeding import SeedTree


def test_the_fault_injector_is_an_evaluator(tmp_path):
    from asyncevo.evaluators.faults import FaultyEvaluator
    from asyncevo.evaluators.trivial import TrivialEvaluator

    faulty = FaultyEvaluator(TrivialEvaluator, tmp_path, {})
    assert isinstance(faulty, protocols.Evaluator) and faulty.name == "faulty-trivial"


def test_the_recorded_results_executor_is_a_running_executor_but_not_a_registered_one():
    from asyncevo.evaluators.trivial import TrivialEvaluator
    from asyncevo.executors.inline import InlineExecutor
    from asyncevo.executors.recorded import RecordedExecutor

    request = EvalRequest(body=None, params=np.full(3, 0.2), seed=1, task=TaskSettings(), eval_id=0)
    with InlineExecutor(TrivialEvaluator) as inline:
        replay = RecordedExecutor({}, inline)
        assert isinstance(replay, protocols.RunningExecutor) and replay.failures is inline.failures
        assert not isinstance(replay, protocols.Executor)  # built from records, not from options
        assert isinstance(replay.submit([request])[0], protocols.Handle)


def test_learners_are_learners():
    from asyncevo.learning import NIPESLearner
    from asyncevo.learning.trivial import TrivialLearner

    assert isinstance(NIPESLearner(12, SeedTree(0)), protocols.Learner)
    assert isinstance(TrivialLearner(12, SeedTree(0)), protocols.Learner)


def test_the_recorded_durations_of_retiming_are_durations_only():
    from asyncevo.engine.retime import RecordedDurations

    recorded = RecordedDurations({3: 1.5})
    assert isinstance(recorded, protocols.Durations) and not isinstance(recorded, protocols.CostModel)


def test_an_object_missing_a_method_is_not_an_evaluator():
    class Half:
        name = "half"
        batch_size = 1

        def evaluate(self, request):
            return None

    assert not isinstance(Half(), protocols.Evaluator)
    assert "pybullet" in EVALUATORS


def test_the_old_home_of_the_request_types_re_exports_them():
    from asyncevo.evaluators import protocol as old

    assert old.EvalRequest is protocols.EvalRequest and old.EvalResult is protocols.EvalResult
    assert old.TaskSettings is protocols.TaskSettings and old.N_TRAJECTORY_POINTS == protocols.N_TRAJECTORY_POINTS == 180


def test_request_and_result_init_match_their_fields_and_stay_frozen():
    import dataclasses
    import inspect
    import pickle

    from asyncevo.protocols import EvalRequest, EvalResult, TaskSettings

    for cls in (EvalRequest, EvalResult):  # the hand-written __init__ takes exactly the fields, in order
        names = list(inspect.signature(cls.__init__).parameters)[1:]
        assert names == [f.name for f in dataclasses.fields(cls)], cls
    request = EvalRequest(body=None, params=np.full(3, 0.2), seed=1)
    assert request.task == TaskSettings() and request.eval_id == -1  # the fields' defaults
    result = EvalResult(fitness=0.5, descriptor=np.zeros((8, 8), bool), trajectory=np.zeros((180, 2)), moved=True,
                        sim_time=60.0, steps=600)
    for obj in (request, result):
        with pytest.raises(dataclasses.FrozenInstanceError):
            obj.seed = 2  # type: ignore[misc]
        back = pickle.loads(pickle.dumps(obj))  # what the process and Ray executors send
        assert all(type(getattr(back, f.name)) is type(getattr(obj, f.name)) for f in dataclasses.fields(obj))
    assert dataclasses.replace(result, fitness=0.25).fitness == 0.25 and dataclasses.replace(request, seed=7).seed == 7
    assert pickle.loads(pickle.dumps(request)).seed == 1 and pickle.loads(pickle.dumps(result)).steps == 600
