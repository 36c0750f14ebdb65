"""A plug-in of every kind is one new file plus one registration line (docs/architecture.md, "How to
add"): each test below writes the file into a temporary directory, names it in ``ASYNCEVO_PLUGINS``
and runs a short study with it through the command line, then checks the records show the plug-in
at work, and that without its one registration line the name is unknown. ``PLUGINS`` has one entry
per kind; a new kind (a removal rule, ...) is one more ``Plugin(...)`` entry.

Also :mod:`asyncevo.plugins` itself: module names and ``.py`` paths, entry points, one-line errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import polars as pl
import pytest

ROOT = Path(__file__).resolve().parents[1]

STUDY = """\
seed = 3
[evolution]
pool_size = 4
n_sync = 1
[learning]
pop_size = 4
budget = 8
[task]
evaluator = "trivial"
[cluster]
cores = 2
[stop]
robots = 6
"""


def asyncevo(args: list[str], cwd: Path, plugins: str = "", extra_env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("ASYNCEVO_PLUGINS", "PYTHONPATH")}
    env.update({"ASYNCEVO_PLUGINS": plugins, "PYTHONPATH": str(cwd)}, **(extra_env or {}))
    return subprocess.run([sys.executable, "-m", "asyncevo", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def table(run: Path, name: str) -> pl.DataFrame:
    return pl.read_parquet(run / f"{name}.parquet")


# -- the plug-ins: each a whole file, one line of which registers it ------------------------------
COST_MODEL = '''
"""A cost model: s_per_voxel seconds of virtual time per voxel of the evaluated body, whatever it did."""
from dataclasses import dataclass

from asyncevo.costs import COST_MODELS
from asyncevo.settings import positive, setting


@COST_MODELS.register("per_voxel")
class PerVoxelCost:
    """Duration = s_per_voxel x the body's voxels."""

    @dataclass(frozen=True)
    class Settings:
        """The [cost.per_voxel] table."""

        s_per_voxel: float = setting(0.002, positive, "virtual seconds per voxel of the body")

    deterministic = True

    def __init__(self, s_per_voxel):
        self.s_per_voxel = s_per_voxel

    @classmethod
    def from_settings(cls, settings, tree):
        return cls(settings.s_per_voxel)

    def duration(self, eval_id, body, result, cpu_s):
        return self.s_per_voxel * body.n_voxels

    def expected(self, eval_id, body, task):
        return self.s_per_voxel * body.n_voxels
'''


def check_cost_model(run: Path, tmp: Path) -> None:
    ev = table(run, "evaluations").join(table(run, "robots").select("robot_id", "n_voxels"), on="robot_id")
    took = (ev["t_end"] - ev["t_start"]).to_numpy()
    assert ev.height > 20 and (abs(took - 0.003 * ev["n_voxels"].to_numpy()) < 1e-9).all()  # its own key, set


DISPATCH_ORDER = '''
"""A dispatch order: the waiting job of the newest robot (highest id) first; among its jobs, the oldest."""
import heapq

from asyncevo.engine.queue import DISPATCH_ORDERS


class NewestRobotFirst:
    """Pops the highest robot id, then the lowest eval id."""

    def __init__(self, rng):
        self.heap = []

    def __len__(self):
        return len(self.heap)

    def push_many(self, jobs):
        for job in jobs:
            heapq.heappush(self.heap, (-job.robot_id, job.eval_id, job))

    def pop(self):
        return heapq.heappop(self.heap)[2]


DISPATCH_ORDERS.add("newest_robot_first", NewestRobotFirst)
'''


def check_dispatch_order(run: Path, tmp: Path) -> None:
    """Whenever a job started while another was already waiting (ready strictly before), the one that
    started has the higher robot id, or the same robot and the lower eval id; and fifo would have
    picked otherwise at least once."""
    ev = table(run, "evaluations").select("eval_id", "robot_id", "t_ready", "t_start")
    pairs = ev.join(ev, how="cross", suffix="_b").filter(
        (pl.col("t_start") < pl.col("t_start_b")) & (pl.col("t_ready_b") < pl.col("t_start")))
    picked_first = (pl.col("robot_id") > pl.col("robot_id_b")) | (
        (pl.col("robot_id") == pl.col("robot_id_b")) & (pl.col("eval_id") < pl.col("eval_id_b")))
    assert pairs.height > 0 and pairs.filter(~picked_first).height == 0
    assert pairs.filter(pl.col("eval_id") > pl.col("eval_id_b")).height > 0  # not fifo
    # re-timing reads the order from the run's config, in a process that loads the plug-in on its own
    retimed = asyncevo(["retime", str(run), "--cores", "2", "--out", "retimed"], tmp, plugins="plugin_dispatch_order")
    assert retimed.returncode == 0, retimed.stderr
    schedule = pl.read_parquet(tmp / "retimed" / "schedule_2_newest_robot_first.parquet").select("eval_id", "t_start")
    assert schedule.join(ev.select("eval_id", "t_start"), on="eval_id", suffix="_run").filter(
        pl.col("t_start") != pl.col("t_start_run")).height == 0 and schedule.height >= ev.height


EVALUATOR = '''
"""An evaluator: the robot visits tiles 0 .. seed % 64 of the arena (no physics), always moving."""
import numpy as np

from asyncevo.evaluators import EVALUATORS
from asyncevo.protocols import N_TRAJECTORY_POINTS, EvalResult


class SeedTiles:
    """Fitness (seed % 64 + 1) / 64: the tiles 0 .. seed % 64 visited."""

    name = "seed_tiles"
    batch_size = 1

    def evaluate(self, request):
        tiles = request.seed % 64 + 1
        descriptor = np.zeros((8, 8), dtype=bool)
        descriptor.reshape(-1)[:tiles] = True
        trajectory = np.column_stack([np.linspace(0.0, 0.01 * tiles, N_TRAJECTORY_POINTS), np.zeros(N_TRAJECTORY_POINTS)])
        steps = int(round(request.task.duration / 0.01))
        return EvalResult(tiles / 64, descriptor, trajectory, True, request.task.duration, steps)

    def evaluate_many(self, requests):
        return [self.evaluate(r) for r in requests]


EVALUATORS.add("seed_tiles", SeedTiles)
'''


def check_evaluator(run: Path, tmp: Path) -> None:
    ev = table(run, "evaluations")
    assert ev.height > 20 and ev["fitness"].to_list() == [(s % 64 + 1) / 64 for s in ev["seed"].to_list()]
    # verify recomputes results with the run's evaluator, loaded as a plug-in in its own process
    verified = asyncevo(["verify", str(run), "--recompute", "4"], tmp, plugins="plugin_evaluator")
    assert verified.returncode == 0, verified.stdout + verified.stderr


EXECUTOR = '''
"""An executor: computes each generation the moment it is submitted, here; counts the requests."""
import os
import time
from pathlib import Path

from asyncevo.executors import EXECUTORS


class Done:
    """The handle of a result computed already."""

    def __init__(self, result, cpu_s):
        self.answer = (result, cpu_s)

    def result(self):
        return self.answer


class EagerExecutor:
    """Eager, serial; writes how many requests it was given to $EAGER_COUNT when closed."""

    name = "eager"

    @classmethod
    def from_options(cls, make_evaluator, options):
        return cls(make_evaluator)

    def __init__(self, make_evaluator):
        self.evaluator, self.workers, self.failures, self.submitted = make_evaluator(), 1, [], 0

    def submit(self, requests):
        self.submitted += len(requests)
        handles = []
        for request in requests:
            t0 = time.process_time()
            result = self.evaluator.evaluate(request)
            handles.append(Done(result, time.process_time() - t0))
        return handles

    def close(self):
        Path(os.environ["EAGER_COUNT"]).write_text(str(self.submitted))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


EXECUTORS.add("eager", EagerExecutor)
'''


def check_executor(run: Path, tmp: Path) -> None:
    manifest = json.loads((run / "manifest.json").read_text())
    submitted = int((tmp / "eager.count").read_text())
    recorded = table(run, "evaluations").height + table(run, "unfinished").height
    assert manifest["executor"] == "eager" and recorded > 20 and submitted >= recorded


LEARNER = '''
"""A learner: random search over the controller's parameters, one generation of 4 at a time."""
import numpy as np

from asyncevo.control import n_params
from asyncevo.learning.learners import LEARNERS


class Candidate:
    def __init__(self, id, params, generation):
        self.id, self.params, self.generation, self.restart = id, params, generation, 0


class Score:
    def __init__(self, id, objective):
        self.id, self.novelty, self.objective = id, 0.0, objective


class RandomSearch:
    """Uniform candidates in [-1, 1] until ``budget`` evaluations; stop reason "random search budget"."""

    def __init__(self, size, tree, budget):
        self.rng, self.size, self.budget = tree.rng("random-search"), size, budget
        self.open, self.told, self.generation, self.next_id = {}, {}, 0, 0
        self.n_evals, self.best_fitness, self.best_id = 0, 0.0, None
        self.best_params = self.best_descriptor = self.best_trajectory = None
        self.stop_reason = None

    @property
    def done(self):
        return self.stop_reason is not None

    def ask(self):
        if self.open or self.done:
            return []
        cands = [Candidate(self.next_id + i, self.rng.uniform(-1, 1, self.size), self.generation) for i in range(4)]
        self.next_id += len(cands)
        self.open = {c.id: c for c in cands}
        return cands

    def tell(self, candidate_id, result):
        self.told[candidate_id] = result
        if len(self.told) < len(self.open):
            return ()
        for cid in sorted(self.open):
            res = self.told[cid]
            if self.best_id is None or res.fitness > self.best_fitness:
                self.best_fitness, self.best_id, self.best_params = float(res.fitness), cid, self.open[cid].params
                self.best_descriptor, self.best_trajectory = res.descriptor, res.trajectory
        scores = tuple(Score(cid, float(self.told[cid].fitness)) for cid in sorted(self.open))
        self.n_evals += len(self.open)
        self.open, self.told, self.generation = {}, {}, self.generation + 1
        if self.n_evals >= self.budget:
            self.stop_reason = "random search budget"
        return scores


def random_search(config):
    budget = config.nipes().budget

    def make(robot, start, tree):
        return RandomSearch(n_params(*robot.plan.controller_shape), tree, budget)

    return make


LEARNERS.add("random_search", random_search)
'''


def check_learner(run: Path, tmp: Path) -> None:
    finished = table(run, "robots").filter(pl.col("learn_end").is_not_null())
    assert finished.height >= 6 and (finished["stop_reason"] == "random search budget").all()
    assert (finished["n_evals"] == 8).all()  # two generations of 4 (NIP-ES would have started with 10)
    assert 'learner = "random_search"' in (run / "config.toml").read_text()


FIGURE = '''
"""A figure of the run report: how many evaluations each robot's learner used."""
import plotly.graph_objects as go

from asyncevo.report.figures import ReportFigure
from asyncevo.report.run_report import RUN_PARTS


def evaluations_per_robot(view):
    """Bars: evaluations (count) per robot id."""
    counts = view.evaluations.group_by("robot_id").len().sort("robot_id")
    fig = go.Figure(go.Bar(x=counts["robot_id"].to_list(), y=counts["len"].to_list()))
    fig.update_layout(title="Plug-in figure: evaluations per robot", xaxis_title="robot", yaxis_title="evaluations")
    return ReportFigure("evaluations_per_robot", fig, "Evaluations each robot's learner used.")


RUN_PARTS["evolution"].add("evaluations_per_robot", evaluations_per_robot)
'''


def check_figure(run: Path, tmp: Path) -> None:
    assert "Plug-in figure: evaluations per robot" in (run / "report.html").read_text(encoding="utf-8")
    from asyncevo.report.browser import find_chromium

    if find_chromium() is None:
        return  # the export below needs Chromium (test_report_export says when it must be there)
    # asyncevo figures, in a process that loads the plug-in on its own, writes its figure by its registered name
    exported = asyncevo(["figures", str(run), "--out", "figs", "--format", "svg"], tmp, plugins="plugin_report_figure")
    assert exported.returncode == 0, exported.stderr
    svg = (tmp / "figs" / "figures" / "evaluations_per_robot.svg").read_text(encoding="utf-8")
    assert svg.startswith("<svg") and "Plug-in figure: evaluations per robot" in svg
    assert "`evaluations_per_robot`" in (tmp / "figs" / "index.md").read_text(encoding="utf-8")


@dataclass(frozen=True)
class Plugin:
    kind: str
    source: str  # the whole file
    line: str  # its one registration line
    args: tuple[str, ...]  # what selects it on the command line
    check: Callable[[Path, Path], None]  # (run directory, temporary directory)
    unknown: str = ""  # what the error says without the registration line ("": the run succeeds without it)
    report: bool = False  # the check reads report.html


PLUGINS = [
    Plugin("cost model", COST_MODEL, '@COST_MODELS.register("per_voxel")', ("--set", "cost.model=per_voxel", "--set", "cost.per_voxel.s_per_voxel=0.003"),
           check_cost_model, "unknown config table [cost.per_voxel]"),
    Plugin("dispatch order", DISPATCH_ORDER, 'DISPATCH_ORDERS.add("newest_robot_first", NewestRobotFirst)',
           ("--set", "cluster.dispatch=newest_robot_first"), check_dispatch_order, "cluster.dispatch = 'newest_robot_first' must be one of"),
    Plugin("evaluator", EVALUATOR, 'EVALUATORS.add("seed_tiles", SeedTiles)', ("--set", "task.evaluator=seed_tiles"),
           check_evaluator, "task.evaluator = 'seed_tiles' must be one of"),
    Plugin("executor", EXECUTOR, 'EXECUTORS.add("eager", EagerExecutor)', ("--executor", "eager"), check_executor, "invalid choice: 'eager'"),
    Plugin("learner", LEARNER, 'LEARNERS.add("random_search", random_search)', ("--set", "learning.learner=random_search"),
           check_learner, "learning.learner = 'random_search' must be one of"),
    Plugin("report figure", FIGURE, 'RUN_PARTS["evolution"].add("evaluations_per_robot", evaluations_per_robot)', (), check_figure, report=True),
]


@pytest.mark.parametrize("plugin", PLUGINS, ids=[p.kind for p in PLUGINS])
def test_a_plugin_is_one_new_file_plus_one_line(plugin: Plugin, tmp_path: Path):
    module = "plugin_" + plugin.kind.replace(" ", "_")
    source = textwrap.dedent(plugin.source).lstrip()
    assert [line for line in source.splitlines() if line.strip() == plugin.line] == [plugin.line]
    (tmp_path / f"{module}.py").write_text(source)
    (tmp_path / "study.toml").write_text(STUDY)
    args = ["run", "study.toml", "--out", "run", "--quiet", *plugin.args, *([] if plugin.report else ["--no-report"])]
    env = {"EAGER_COUNT": str(tmp_path / "eager.count")}
    done = asyncevo(args, tmp_path, plugins=module, extra_env=env)
    assert done.returncode == 0, done.stdout + done.stderr
    plugin.check(tmp_path / "run", tmp_path)

    # without its registration line the name is unknown: the one line is what adds the plug-in
    (tmp_path / f"{module}.py").write_text(source.replace(plugin.line + "\n", ""))
    if plugin.unknown:
        refused = asyncevo([*args[:3], "run2", *args[4:]], tmp_path, plugins=module, extra_env=env)
        assert refused.returncode == 2 and plugin.unknown in refused.stderr and "Traceback" not in refused.stderr, refused.stderr
        assert not (tmp_path / "run2").exists()


# -- the loader --------------------------------------------------------------------------------------
def test_a_missing_plugin_module_is_one_line(tmp_path: Path):
    (tmp_path / "study.toml").write_text(STUDY)
    done = asyncevo(["run", "study.toml", "--out", "run"], tmp_path, plugins="no_such_plugin")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip() == ("asyncevo: error: ASYNCEVO_PLUGINS: no module named 'no_such_plugin'; "
                                   "put its directory on PYTHONPATH or give the path of its .py file")
    assert not (tmp_path / "run").exists()


def test_a_plugin_taking_a_registered_name_is_one_line(tmp_path: Path):
    (tmp_path / "thief.py").write_text('from asyncevo.engine.queue import DISPATCH_ORDERS\n\n\nclass Fifo:\n    """Not fifo."""\n\n\n'
                                       'DISPATCH_ORDERS.add("fifo", Fifo)\n')
    done = asyncevo(["show", "--help"], tmp_path, plugins="thief")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.startswith("asyncevo: error: ASYNCEVO_PLUGINS: plug-in 'thief': dispatch order 'fifo' is registered twice: by ")
    assert done.stderr.strip().endswith("and by thief:Fifo; rename one") and len(done.stderr.strip().splitlines()) == 1


def test_an_unknown_name_says_how_to_add_a_plugin(tmp_path: Path):
    (tmp_path / "study.toml").write_text(STUDY)
    done = asyncevo(["run", "study.toml", "--out", "run", "--set", "task.evaluator=mine"], tmp_path)
    assert done.returncode == 2 and "name its module in ASYNCEVO_PLUGINS" in done.stderr


def test_a_plugin_named_by_path_and_loaded_in_process(tmp_path: Path, monkeypatch):
    from asyncevo import plugins
    from asyncevo.engine.queue import DISPATCH_ORDERS

    path = tmp_path / "by_path_order.py"
    path.write_text('from asyncevo.engine.queue import DISPATCH_ORDERS\n\n\nclass ByPath:\n    """An order."""\n\n\n'
                    'DISPATCH_ORDERS.add("by_path_order", ByPath)\n')
    monkeypatch.setenv(plugins.ENV, f" {path} ,")
    monkeypatch.setattr(sys, "path", list(sys.path))
    try:
        assert "by_path_order" in DISPATCH_ORDERS  # a miss loads the plug-ins, then looks again
        assert "by_path_order" in plugins.load_plugins() and str(tmp_path) in sys.path
    finally:
        dict.pop(DISPATCH_ORDERS, "by_path_order", None)
        sys.modules.pop("by_path_order", None)
    monkeypatch.setenv(plugins.ENV, str(tmp_path / "nothing.py"))
    with pytest.raises(plugins.UserError, match="is not a Python file"):
        plugins.load_plugins()


def test_a_plugin_of_an_installed_package_is_found_by_its_entry_point(tmp_path: Path):
    """An installed package's ``asyncevo.plugins`` entry point (a dist-info on the path) is loaded."""
    dist = tmp_path / "labplugins-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: labplugins\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[asyncevo.plugins]\norders = lab_orders\n")
    (tmp_path / "lab_orders.py").write_text(textwrap.dedent(DISPATCH_ORDER).lstrip())
    (tmp_path / "study.toml").write_text(STUDY)
    done = asyncevo(["run", "study.toml", "--out", "run", "--quiet", "--no-report", "--set", "cluster.dispatch=newest_robot_first",
                     "--set", "stop.robots=4"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert 'dispatch = "newest_robot_first"' in (tmp_path / "run" / "config.toml").read_text()
