"""A run holds what it depends on: the files a config names (an arena, a cost trace) are hashed into
the manifest at the start, and checked before a resume or a verify reads them again.

Editing such a file after the run therefore cannot silently change a resumed or verified run: the
resume or verify is refused with one line naming the file. An arena file's text is kept in the
manifest too (a few hundred bytes), so the report draws the arena the run used, whatever became of
the file. A cost trace can be millions of lines; only its sha256 is kept.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from asyncevo.errors import UserError
from asyncevo.record.store import file_sha256

INPUTS = "inputs"  # the manifest key


def input_files(config: Any) -> dict[str, Path]:
    """The files ``config`` reads besides itself, by config key (a packaged arena is not a file)."""
    from asyncevo.task.arena import known_arenas

    files = {}
    arena = str(config.task.arena)
    if arena not in known_arenas() and Path(arena).is_file():
        files["task.arena"] = Path(arena)
    if config.cost.model == "trace" and config.cost.model_settings.path:
        files["cost.trace.path"] = Path(config.cost.model_settings.path)
    return files


def record_inputs(config: Any) -> dict[str, dict[str, str]]:
    """The manifest's ``inputs``: each file's path, sha256 and (for an arena) its text."""
    out = {}
    for key, path in input_files(config).items():
        out[key] = {"path": str(path), "sha256": file_sha256(path)}
        if key == "task.arena":
            out[key]["text"] = path.read_text(encoding="utf-8")
    return out


def check_inputs(manifest: dict[str, Any], run_dir: Path) -> None:
    """A UserError naming the first input file that is gone or changed since the run started."""
    for key, entry in (manifest.get(INPUTS) or {}).items():
        path = Path(entry["path"])
        try:
            same = file_sha256(path) == entry["sha256"]
        except OSError:
            looked = "" if path.is_absolute() else f" (a path from the directory the run started in: looked for at {path.resolve()})"
            raise UserError(f"{key} = {entry['path']!r}, which {run_dir} was run with, is gone{looked}; "
                            "put the original back, or run the command from that directory, to resume or verify this run") from None
        if not same:
            raise UserError(f"{key} = {entry['path']!r} was changed after {run_dir} started (its sha256 differs from "
                            "the manifest's); put the original back to resume or verify this run")


def recorded_arena_text(manifest: dict[str, Any]) -> str | None:
    """The arena file's text as it was when the run started (None: a packaged arena, or an old run)."""
    entry = (manifest.get(INPUTS) or {}).get("task.arena")
    return entry.get("text") if isinstance(entry, dict) else None
