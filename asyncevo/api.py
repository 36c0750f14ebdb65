"""The Python API in three functions: :func:`run` a study, :func:`load` its results, :func:`sweep` a grid.

```python
import asyncevo
run = asyncevo.run("scenarios/quickstart.toml", "runs/q", **{"task.evaluator": "kinematic", "stop.robots": 30})
run.pool_stats()          # polars: the pool's curves, one row per update (virtual seconds)
```

Overrides are always dotted config keys with values, the same as ``--set key=value`` on the command
line: ``**{"learning.budget": 50}``, or as keywords with ``__`` for the dot (``learning__budget=50``).
The default executor is :data:`~asyncevo.executor_choice.DEFAULT_EXECUTOR` (``auto``) here and on the
command line alike; it never changes results, only real time.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from asyncevo.arguments import count_arg, flag_arg, path_arg, seed_arg
from asyncevo.config import RunConfig, apply_sets, config_from_dict, load_config, parse_toml, read_scenario, to_toml
from asyncevo.errors import UserError
from asyncevo.executor_choice import DEFAULT_EXECUTOR, resolve_executor
from asyncevo.plugins import load_plugins
from asyncevo.results import Run, Study, open_results


def dotted(overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Keyword overrides as dotted keys: ``learning__budget`` -> ``learning.budget`` (dotted keys kept);
    a key given twice (``stop__robots`` and ``"stop.robots"``) is a UserError, not one silently winning."""
    out: dict[str, Any] = {}
    given: dict[str, str] = {}
    for key, value in overrides.items():
        name = key.replace("__", ".")
        if name in out:
            raise UserError(f"override {name} given twice ({given[name]!r} and {key!r}); give it once")
        out[name], given[name] = value, key
    return out


def config_of(config: "RunConfig | Mapping[str, Any] | str | Path", overrides: Mapping[str, Any] | None = None,
              seed: int | None = None) -> RunConfig:
    """A validated :class:`~asyncevo.config.RunConfig` from a config, a dict as a TOML file holds it, or
    a scenario path, with dotted ``overrides`` and ``seed`` applied (the plug-ins of
    ``$ASYNCEVO_PLUGINS`` imported first: :mod:`asyncevo.plugins`)."""
    load_plugins()
    sets = dict(overrides or {})
    if isinstance(config, RunConfig):  # checked as its config.toml will be read (one changed with
        # dataclasses.replace was never checked): the same rules, the same one-line errors
        data = parse_toml(to_toml(config.to_dict()), Path("<config>"))  # (None left out)
    elif isinstance(config, Mapping):
        data = dict(config)
    elif isinstance(config, (str, Path)):
        return load_config(Path(config), sets=sets, seed=seed)
    else:
        raise UserError(f"asyncevo.run: expected a scenario path, a config dict or a RunConfig, not {type(config).__name__}")
    data = apply_sets(data, sets)
    if seed is not None:
        data["seed"] = seed
    return config_from_dict(data)


def run(
    config: "RunConfig | Mapping[str, Any] | str | Path",
    out: str | Path,
    *,
    seed: int | None = None,
    executor: str = DEFAULT_EXECUTOR,
    workers: int | None = None,
    progress: bool = False,
    **overrides: Any,
) -> Run:
    """Run one study into the run directory ``out`` and return it as a :class:`~asyncevo.results.Run`.

    ``config``: a scenario TOML path, a config dict, or a RunConfig; ``overrides``: dotted keys
    (``**{"stop.robots": 50}`` or ``stop__robots=50``); ``seed`` replaces the config's seed;
    ``executor``: auto | inline | process | ray (see :mod:`asyncevo.executor_choice`); ``workers``:
    worker processes or Ray actors (default one per CPU); ``progress``: print the progress line to
    stderr. An ``out`` holding this very run is resumed, or returned as it is if complete. A design that
    cannot answer its question is a :class:`~asyncevo.design.DesignWarning` (``asyncevo run``'s warning lines).

    With ``executor="process"`` (``auto`` on PyBullet) in a script, keep the script's code under
    ``if __name__ == "__main__":`` (worker processes import the script)."""
    from asyncevo.runner import ExecutorSpec, run as run_study

    seed = None if seed is None else seed_arg(seed)
    out = path_arg(out, "out")
    workers = None if workers is None else count_arg(workers, "workers")
    progress = flag_arg(progress, "progress")
    cfg = config_of(config, dotted(overrides), seed)
    spec = ExecutorSpec(resolve_executor(executor, cfg.task.evaluator, workers), workers)
    display = None
    if progress:
        from asyncevo.progress import run_progress

        display = run_progress(cfg, spec.parallelism())
    run_study(cfg, out, executor=spec, progress=display)
    from asyncevo.design import warn_design

    warn_design(cfg)  # after the run, as the command line prints them
    return Run(out)


def load(path: str | Path) -> "Run | Study":
    """The results in ``path``: a :class:`~asyncevo.results.Run` for a run directory (one being written
    is read as a consistent snapshot), a :class:`~asyncevo.results.Study` for a sweep directory."""
    path = path_arg(path, "path")
    load_plugins()  # a run of a plug-in's evaluator or figure reads back with it
    return open_results(path)


def sweep(
    path_or_spec: "str | Path | Any",
    out: str | Path,
    *,
    jobs: int = 1,
    grid: "Mapping[str, Sequence[Any]] | None" = None,
    seeds: "Sequence[int] | str | None" = None,
    replicates: int | None = None,
    executor: str = "local",
    progress: bool = True,
    **overrides: Any,
) -> Study:
    """Run a sweep into the directory ``out`` (``jobs`` runs at a time) and return it as a
    :class:`~asyncevo.results.Study`.

    ``path_or_spec``: a sweep TOML (with ``base = ...``), a scenario TOML (the base; give ``grid``
    and ``seeds``), or a :class:`~asyncevo.sweep.Sweep`. ``grid``: dotted keys to lists of values,
    replacing or adding axes; ``seeds`` (a list or ``"1-5"``) or ``replicates`` (seeds 1..K) replace the
    seeds; ``overrides``: dotted keys fixed for every run, as in :func:`run`. Finished runs are skipped.
    The design's warnings are printed with the progress lines, else issued as :class:`~asyncevo.design.DesignWarning`."""
    from asyncevo.sweep import Sweep
    from asyncevo.sweep_overrides import override_sweep

    out = path_arg(out, "out")
    jobs = count_arg(jobs, "jobs")
    progress = flag_arg(progress, "progress")
    load_plugins()
    spec = path_or_spec if isinstance(path_or_spec, Sweep) else sweep_from_path(path_arg(path_or_spec, "path_or_spec"))
    spec = override_sweep(spec, sets=dotted(overrides), grid=grid, seeds=seeds, replicates=replicates)
    spec.run(out, jobs=jobs, progress=progress, executor=executor)
    if not progress:  # (its progress lines print them)
        from asyncevo.design import warn_design

        warn_design(spec.points())
    return Study(out)


def sweep_from_path(path: Path) -> Any:
    """A :class:`~asyncevo.sweep.Sweep` from a sweep TOML (it has ``base``) or a scenario TOML (one point, seed 1)."""
    from asyncevo.sweep import Sweep

    data = read_scenario(path)
    return Sweep.from_toml(path) if "base" in data else Sweep(base=data)
