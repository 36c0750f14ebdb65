"""The README's Python example (five lines or fewer, import to a polars frame of the pool's curves) and
the notebook-style example in docs/examples run as they are written."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"<!-- python-example:start -->\s*```python\n(.*?)```\s*<!-- python-example:end -->", text, re.S)
    assert block, "README.md has no python-example block"
    return block.group(1)


def test_the_readme_example_is_five_lines_from_import_to_a_frame_of_the_curves():
    lines = [line for line in readme_example().splitlines() if line.strip()]
    assert lines[0] == "import asyncevo" and len(lines) <= 5
    assert any("pool_stats()" in line for line in lines)


@pytest.mark.slow
def test_the_readme_example_runs(tmp_path):
    shutil.copytree(ROOT / "scenarios", tmp_path / "scenarios")
    code = readme_example() + "\nimport polars\nassert isinstance(curves, polars.DataFrame) and curves.height > 0\n"
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr
    assert "mean_fitness" in result.stdout and (tmp_path / "runs" / "quick-kinematic" / "robots.parquet").is_file()


@pytest.mark.slow
def test_the_notebook_example_runs(tmp_path):
    script = ROOT / "docs" / "examples" / "first_study.py"
    assert "# %%" in script.read_text()  # percent cells: it opens as a notebook
    result = subprocess.run([sys.executable, str(script), str(tmp_path / "out")], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out" / "run" / "report.html").is_file() and (tmp_path / "out" / "sweep" / "report.html").is_file()
    assert "final_fitness_median" in result.stdout and "figures written" in result.stdout
