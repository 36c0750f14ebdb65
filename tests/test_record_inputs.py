"""The files a run reads besides its config are hashed into the manifest and checked before reuse."""

from __future__ import annotations

from importlib import resources

import pytest

from asyncevo.config import config_from_dict
from asyncevo.errors import UserError
from asyncevo.record.inputs import check_inputs, record_inputs, recorded_arena_text


def test_a_packaged_arena_is_not_a_file_and_a_users_arena_is_hashed_with_its_text(tmp_path):
    assert record_inputs(config_from_dict({})) == {}
    arena = tmp_path / "a.toml"
    arena.write_text((resources.files("asyncevo.task") / "arenas" / "empty.toml").read_text())
    inputs = record_inputs(config_from_dict({"task": {"arena": str(arena)}}))
    manifest = {"inputs": inputs}
    assert recorded_arena_text(manifest) == arena.read_text()
    check_inputs(manifest, tmp_path)
    arena.write_text(arena.read_text() + "\n# edited\n")
    with pytest.raises(UserError, match="was changed after .* started"):
        check_inputs(manifest, tmp_path)
    arena.unlink()
    with pytest.raises(UserError, match="is gone; put the original back, or run the command from that directory"):
        check_inputs(manifest, tmp_path)


def test_a_relative_input_of_a_scenario_is_found_next_to_it_from_any_directory(tmp_path, monkeypatch):
    from asyncevo.config import load_config, read_scenario

    folder = tmp_path / "scen"
    folder.mkdir()
    (folder / "my.toml").write_text((resources.files("asyncevo.task") / "arenas" / "empty.toml").read_text())
    (folder / "trace.csv").write_text("x")
    (folder / "s.toml").write_text('[task]\narena = "my.toml"\n[cost]\nmodel = "lognormal"\n[stop]\nrobots = 4\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    config = load_config(tmp_path / "scen" / "s.toml")
    assert config.task.arena == str((folder / "my.toml").resolve())
    assert "task.arena" in record_inputs(config)  # hashed into the manifest: a resume from anywhere finds it
    # a packaged arena's name, an absolute path and a file not next to the scenario are left as given
    (folder / "t.toml").write_text('[task]\narena = "empty"\n[cost]\nmodel = "trace"\n[cost.trace]\npath = "trace.csv"\n')
    data = read_scenario(folder / "t.toml")
    assert data["task"]["arena"] == "empty" and data["cost"]["trace"]["path"] == str((folder / "trace.csv").resolve())
    (folder / "u.toml").write_text('[task]\narena = "missing.toml"\n')
    assert read_scenario(folder / "u.toml")["task"]["arena"] == "missing.toml"


def test_a_relative_input_that_is_gone_names_where_it_was_looked_for(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    manifest = {"inputs": {"task.arena": {"path": "my.toml", "sha256": "0" * 64}}}
    with pytest.raises(UserError, match=f"looked for at {tmp_path.resolve() / 'my.toml'}"):
        check_inputs(manifest, tmp_path / "run")
