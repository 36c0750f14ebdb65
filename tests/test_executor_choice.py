"""The default executor's one rule."""

from asyncevo.executor_choice import DEFAULT_EXECUTOR, resolve_executor
from asyncevo.executors import EXECUTORS


def test_auto_picks_processes_for_pybullet_and_inline_for_the_cheap_evaluators():
    assert resolve_executor(DEFAULT_EXECUTOR, "pybullet") == "process"
    assert resolve_executor(DEFAULT_EXECUTOR, "kinematic") == "inline"
    assert resolve_executor(DEFAULT_EXECUTOR, "trivial") == "inline"
    assert resolve_executor(DEFAULT_EXECUTOR, "kinematic", workers=2) == "process"  # workers asked for: processes


def test_a_named_executor_is_kept_and_auto_is_not_an_executor():
    for kind in EXECUTORS:
        assert resolve_executor(kind, "pybullet") == kind
    assert DEFAULT_EXECUTOR not in EXECUTORS
