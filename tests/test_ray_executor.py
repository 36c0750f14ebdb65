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


RAY_PLUGIN = '''
"""An evaluator plug-in with its own settings class (pickled by reference: a worker must import this
module before it can read the evaluator's factory): fitness (seed % modulus) / modulus, no physics."""
from dataclasses import dataclass

import numpy as np

from asyncevo.evaluators import EVALUATORS
from asyncevo.protocols import N_TRAJECTORY_POINTS, EvalResult
from asyncevo.settings import at_least, setting


@EVALUATORS.register("ray_plugin_tiles")
class RayPluginTiles:
    @dataclass(frozen=True)
    class Settings:
        modulus: int = setting(16, at_least(1), "fitness = (seed % modulus) / modulus")

    name = "ray_plugin_tiles"
    batch_size = 1

    def __init__(self, settings):
        self.modulus = settings.modulus

    def evaluate(self, request):
        trajectory = np.column_stack([np.linspace(0.0, 1.0, N_TRAJECTORY_POINTS), np.zeros(N_TRAJECTORY_POINTS)])
        steps = int(round(request.task.duration / 0.01))
        return EvalResult((request.seed % self.modulus) / self.modulus, np.ones((8, 8), dtype=bool), trajectory, True,
                          request.task.duration, steps)

    def evaluate_many(self, requests):
        return [self.evaluate(r) for r in requests]
'''


@pytest.mark.slow
def test_ray_workers_load_the_drivers_plugins(ray, tmp_path, monkeypatch):
    """Ray was started before $ASYNCEVO_PLUGINS named the plug-in (so its workers do not inherit it, as
    on a cluster), and the plug-in is named by a path relative to the driver's directory: the actors
    still load it, then read a factory that names its settings class, and give the inline results."""
    from asyncevo import plugins
    from asyncevo.evaluators import EVALUATORS
    from asyncevo.executors.ray_actors import RayExecutor
    from asyncevo.runner import make_evaluator

    (tmp_path / "ray_plugin_tiles.py").write_text(RAY_PLUGIN)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(plugins.ENV, "./ray_plugin_tiles.py")
    monkeypatch.setattr(sys, "path", list(sys.path))
    try:
        assert "ray_plugin_tiles" in EVALUATORS  # loaded in the driver
        assert plugins.plugins_for_workers() == str(tmp_path / "ray_plugin_tiles.py")
        settings = EVALUATORS.settings("ray_plugin_tiles")(modulus=7)
        factory = functools.partial(make_evaluator, "ray_plugin_tiles", settings)
        inline = outcome(InlineExecutor(factory))
        assert outcome(RayExecutor(factory, workers=2)) == inline
        assert inline[1] and all(abs(f * 7 - round(f * 7)) < 1e-9 for _, f, _, _ in inline[1])  # the plug-in's fitness, in sevenths
    finally:
        dict.pop(EVALUATORS, "ray_plugin_tiles", None)
        sys.modules.pop("ray_plugin_tiles", None)


@pytest.mark.slow
def test_a_ray_sweep_runs_its_points_with_the_drivers_plugins(ray, tmp_path, monkeypatch):
    """A sweep's points on Ray tasks whose workers did not inherit $ASYNCEVO_PLUGINS: each loads the
    plug-in cost model before it reads its config (which holds the plug-in's settings class)."""
    import polars as pl

    from asyncevo import plugins
    from asyncevo.costs import COST_MODELS
    from asyncevo.sweep import Sweep
    from test_plugins import COST_MODEL, STUDY

    (tmp_path / "ray_per_voxel.py").write_text(COST_MODEL)
    (tmp_path / "study.toml").write_text(STUDY)
    monkeypatch.setenv(plugins.ENV, str(tmp_path / "ray_per_voxel.py"))
    monkeypatch.setattr(sys, "path", list(sys.path))
    try:
        plugins.load_plugins()  # in the driver, as every asyncevo command and asyncevo.sweep do first
        sweep = Sweep.from_base(tmp_path / "study.toml", sets={"cost.model": "per_voxel", "cost.per_voxel.s_per_voxel": 0.003},
                                grid={"evolution.n_sync": [1, 2]})
        summary = sweep.run(tmp_path / "out", jobs=2, progress=False, executor="ray")
        assert summary.height == 2
        for run in summary["run"].to_list():
            ev = pl.read_parquet(tmp_path / "out" / run / "evaluations.parquet").join(
                pl.read_parquet(tmp_path / "out" / run / "robots.parquet").select("robot_id", "n_voxels"), on="robot_id")
            assert ev.height > 20 and ((ev["t_end"] - ev["t_start"]) - 0.003 * ev["n_voxels"]).abs().max() < 1e-9  # the plug-in's durations
    finally:
        dict.pop(COST_MODELS, "per_voxel", None)
        sys.modules.pop("ray_per_voxel", None)


@pytest.mark.slow
def test_a_plugin_the_ray_workers_cannot_load_is_one_line(ray, monkeypatch):
    from asyncevo import plugins
    from asyncevo.executors.ray_actors import RayExecutor

    monkeypatch.setattr(plugins, "plugins_for_workers", lambda: "/nonexistent/lab_plugin.py")  # on the driver it exists; not on the node
    with pytest.raises(UserError) as caught:
        RayExecutor(TrivialEvaluator, workers=1)
    message = str(caught.value)
    assert message.startswith("a Ray evaluation actor could not start: ") and "'/nonexistent/lab_plugin.py' is not a Python file" in message
    assert len(message.splitlines()) == 1


@pytest.mark.slow
def test_a_ray_sweep_point_that_fails_says_why(ray, tmp_path, monkeypatch):
    from asyncevo import plugins
    from asyncevo.sweep import Sweep
    from engine_helpers import trivial_toml

    (tmp_path / "base.toml").write_text(trivial_toml(8))
    monkeypatch.setattr(plugins, "plugins_for_workers", lambda: "/nonexistent/lab_plugin.py")
    with pytest.raises(UserError) as caught:
        Sweep.from_base(tmp_path / "base.toml").run(tmp_path / "out", progress=False, executor="ray")
    assert "1 of 1 runs failed (s1: ASYNCEVO_PLUGINS: '/nonexistent/lab_plugin.py' is not a Python file" in str(caught.value)
