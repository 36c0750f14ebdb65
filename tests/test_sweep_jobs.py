"""A sweep's local jobs: one child process per point, a failed point named in one UserError."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import pytest

from asyncevo.config import config_from_dict
from asyncevo.errors import UserError
from asyncevo.sweep_jobs import run_points
from engine_helpers import trivial_toml


@dataclass
class P:
    name: str
    config: Any


def test_points_run_in_children_and_a_failed_one_is_named(tmp_path):
    import tomllib

    config = config_from_dict(tomllib.loads(trivial_toml(6)))
    (tmp_path / "blocked").write_text("a file where a run directory should go")
    done = []
    with pytest.raises(UserError, match="sweep point blocked: .*not a directory"):
        run_points([P("ok", config), P("blocked", config)], tmp_path, 2, done.append)
    assert [p.name for p in done] == ["ok"] and (tmp_path / "ok" / "evaluations.parquet").is_file()



class Watch:
    """Records what run_points tells a watch."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self.updates: dict[str, list] = {}
        self.pulses = 0

    def started(self, name: str) -> None:
        self.names.append(name)

    def update(self, name: str, progress) -> None:
        self.updates.setdefault(name, []).append(progress)

    def pulse(self) -> float | None:
        self.pulses += 1
        return None


def test_the_children_report_their_engines_progress_to_the_watch(tmp_path):
    import tomllib

    config = config_from_dict(tomllib.loads(trivial_toml(6)))
    watch, done = Watch(), []
    run_points([P("a", config), P("b", config)], tmp_path, 2, done.append, watch=watch)
    assert sorted(watch.names) == ["a", "b"] and sorted(p.name for p in done) == ["a", "b"] and watch.pulses >= 1
    for name in ("a", "b"):
        last = watch.updates[name][-1]  # the engine's report at the end of the run came before the point was done
        assert last.robots_done == last.robots_target == 6 and last.evaluations > 0
