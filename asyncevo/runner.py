"""The Python API of a run: ``run(config, out)`` makes one run directory.

```python
from asyncevo.config import load_config
from asyncevo.runner import run
run(load_config("scenarios/quickstart.toml", sets=["cluster.cores=32"]), "runs/q32")
```
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from asyncevo.config import RunConfig, to_toml
from asyncevo.engine import Engine, make_executor
from asyncevo.errors import UserError
from asyncevo.record import RunStore


def make_evaluator(name: str) -> Any:
    """The evaluator called ``name``: pybullet, kinematic, or trivial (a synthetic one for engine tests)."""
    if name == "trivial":
        from asyncevo.engine.trivial import TrivialEvaluator

        return TrivialEvaluator()
    from asyncevo.evaluators import evaluator_for

    return evaluator_for(name)


def evaluator_factory(config: RunConfig):
    """A picklable zero-argument factory of the config's evaluator (for worker processes)."""
    return functools.partial(make_evaluator, config.task.evaluator)


def run(
    config: RunConfig,
    out: str | Path,
    executor: str = "inline",
    workers: int | None = None,
    progress: Any = None,
) -> dict[str, Any]:
    """Run ``config`` into the new directory ``out``; returns the manifest's counts."""
    out = Path(out)
    store = RunStore(out)
    if config.cost.model == "trace" and not Path(config.cost.trace).is_file():
        raise UserError(f"cost.trace = {config.cost.trace!r}: no such file")
    deterministic = config.cost.model != "measured"
    store.create(
        to_toml(config.to_dict()),
        seed=config.seed,
        deterministic=deterministic,
        extra={"executor": executor, "workers": workers or 0},
    )
    status = "failed"
    counts: dict[str, Any] = {}
    try:
        with make_executor(executor, evaluator_factory(config), workers) as ex:
            engine = Engine(config, ex, store=store, progress=progress)
            outcome = engine.run()
        status, counts = outcome.status, outcome.counts
    finally:
        store.finalize(status, counts)
        if progress is not None and hasattr(progress, "close"):
            progress.close()
    return counts
