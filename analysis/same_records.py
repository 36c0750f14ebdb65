"""Are two run directories the same run? Compares config.toml and every consolidated table byte for
byte (segments are cut by real time, so only their rows matter, and those are the tables).

    python analysis/same_records.py RUN_A RUN_B

Used to check that a refactoring leaves records unchanged: run the same scenario and seed on the old
commit (a git worktree on PYTHONPATH) and on the new one, then compare. Prints the files that differ
and the manifest keys that differ (wall_clock_s always does); exit 1 when a record differs.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def differences(a: Path, b: Path) -> tuple[list[str], list[str]]:
    """(record files that differ or exist on one side only, manifest keys that differ)."""
    files_a = {p.name for p in a.glob("*") if p.is_file() and p.name != "manifest.json"}
    files_b = {p.name for p in b.glob("*") if p.is_file() and p.name != "manifest.json"}
    differ = sorted(files_a ^ files_b)
    differ += [n for n in sorted(files_a & files_b) if (a / n).read_bytes() != (b / n).read_bytes()]
    ma, mb = (json.loads((d / "manifest.json").read_text()) for d in (a, b))
    return differ, sorted(k for k in set(ma) | set(mb) if ma.get(k) != mb.get(k))


if __name__ == "__main__":
    files, keys = differences(Path(sys.argv[1]), Path(sys.argv[2]))
    print("manifest keys differing:", ", ".join(keys) or "none")
    print("records differing:", ", ".join(files) or "none (identical)")
    sys.exit(1 if files else 0)
