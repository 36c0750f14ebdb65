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
    with pytest.raises(UserError, match="is gone; put the original back"):
        check_inputs(manifest, tmp_path)
