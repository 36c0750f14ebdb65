"""Issue 20's hostile cases (``tests/hostile_cases.py``) run against one or more checkouts of
asyncevo; prints each case's verdict per checkout and the counts by verdict.

    python analysis/hostile_cases.py NAME=PATH [NAME=PATH ...]
    # e.g. main at 90993c3 unpacked with: git archive 90993c3 | tar -x -C /tmp/i20-main
    python analysis/hostile_cases.py before=/tmp/i20-main after=.

Each checkout runs in its own fresh workspace (``python -m asyncevo`` with PYTHONPATH=PATH). A case
whose exit code and one-line message are right except for the wording counts as ``handled (other
wording)``: the older commit cannot know the newer messages.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from hostile_cases import CASES, verdict, workspace  # noqa: E402


def lenient(case, detail: str, result: str) -> str:
    """``wrong message`` with the right code and one line is handled in other words."""
    if result == "wrong message" and case.scenario is None and detail:
        return "handled (other wording)" if _judge_code(case, detail) else result
    return result


def _judge_code(case, detail: str) -> bool:
    return detail.startswith("asyncevo ") and ": error: " in detail


def main(targets: list[str]) -> int:
    only = os.environ.get("HOSTILE_ONLY")  # "scenarios" or "argv": run that half of the table
    cases = [c for c in CASES if not only or (c.scenario is not None) == (only == "scenarios")]
    results: dict[str, dict[str, tuple[str, str]]] = {}
    for target in targets:
        name, _, path = target.partition("=")
        path = str(Path(path).resolve())
        with tempfile.TemporaryDirectory(prefix=f"hostile-{name}-") as tmp:
            ws = workspace(Path(tmp), pythonpath=path)
            results[name] = {}
            for case in cases:
                try:
                    result, detail = verdict(case, ws, pythonpath=path)
                except Exception as exc:  # a scenario whose setup the checkout cannot even do
                    result, detail = "wrong result", f"{type(exc).__name__}: {exc}"[:200]
                results[name][case.name] = (lenient(case, detail, result), detail)
                print(f"{name:8} {case.name:48} {results[name][case.name][0]:24} {detail[:90]}", flush=True)
    print()
    for name, by_case in results.items():
        counts = Counter(v for v, _ in by_case.values())
        print(f"{name}: {len(by_case)} cases: " + ", ".join(f"{n} {v}" for v, n in counts.most_common()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
