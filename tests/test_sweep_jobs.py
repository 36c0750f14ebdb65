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
