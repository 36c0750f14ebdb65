"""The Ray executor: same records as inline/process, faults retried, clear message without Ray."""

import functools
import sys
from pathlib import Path

import pytest

from asyncevo.cli import main
from asyncevo.engine import Engine
from asyncevo.runner import engine_parts
from asyncevo.executors.inline import InlineExecutor
from asyncevo.executors.process import ProcessExecutor
from asyncevo.evaluators.faults import FaultyEvaluator
from asyncevo.evaluators.trivial import TrivialEvaluator
from asyncevo.learning.trivial import trivial_factory
from asyncevo.errors import UserError
from engine_helpers import small_config


def outcome(executor):
    with executor as ex:
        config = small_config(stop={"robots": 8})
        engine = Engine(config, engine_parts(config, ex, learner_factory=trivial_factory(budget=20)))
        result = engine.run()
    rows = sorted((r.robot_id, r.fitness, r.n_evals, r.learn_end) for r in engine.robots.values() if r.finished)
    return result.counts, rows


@pytest.fixture(scope="module")
def ray():
    ray = pytest.importorskip("ray")
    from asyncevo.executors.ray_actors import init_ray

    init_ray(None, 2)
    yield ray
    ray.shutdown()


@pytest.mark.slow
def test_ray_gives_the_same_results_as_inline_and_processes(ray):
    from asyncevo.executors.ray_actors import RayExecutor

    inline = outcome(InlineExecutor(TrivialEvaluator))
    assert outcome(ProcessExecutor(TrivialEvaluator, workers=2)) == inline
    assert outcome(RayExecutor(TrivialEvaluator, workers=2)) == inline


@pytest.mark.slow
def test_ray_retries_raising_dying_and_hanging_evaluations(ray, tmp_path):
    from asyncevo.executors.ray_actors import RayExecutor

    clean = outcome(InlineExecutor(TrivialEvaluator))
    factory = functools.partial(FaultyEvaluator, TrivialEvaluator, tmp_path, {4: "raise", 20: "kill", 45: "hang"})
    # a real-time limit no healthy chunk reaches on a busy machine (Ray's scheduling included), and
    # retries to spare: what is checked is that each injected fault is caught and changes nothing
    ex = RayExecutor(factory, workers=2, timeout_s=15.0, retries=4)
    assert outcome(ex) == clean
    for eid, reason in {4: "injected fault", 20: "died", 45: "real-time limit"}.items():
        assert any(eid in f["eval_ids"] and reason in f["reason"] for f in ex.failures), (eid, ex.failures)


def test_without_ray_the_executor_says_how_to_install_it(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    from asyncevo.executors.ray_actors import import_ray

    with pytest.raises(UserError, match=r"pip install 'asyncevo\[ray\]'"):
        import_ray()
    code = main(["run", str(Path(__file__).resolve().parents[1] / "scenarios" / "quickstart.toml"), "--executor", "ray", "--out", str(tmp_path / "r")])
    assert code == 2 and "pip install 'asyncevo[ray]'" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_more_workers_than_the_cluster_has_cpus_is_refused_not_left_waiting(ray):
    # each actor takes one CPU: asking for more than Ray has would wait forever for the last actors
    from asyncevo.executors.ray_actors import RayExecutor

    cpus = int(ray.cluster_resources()["CPU"])
    with pytest.raises(UserError, match=f"has {cpus} CPU.*at most --workers {cpus}"):
        RayExecutor(TrivialEvaluator, workers=cpus + 1)
