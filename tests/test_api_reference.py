"""The API reference (docs/api, pdoc from the docstrings) builds without warnings and is current."""

from pathlib import Path

import pytest

from asyncevo.api_reference import DEFAULT_OUT, build

pytest.importorskip("pdoc", reason="the test extra installs pdoc")


def files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_the_api_reference_builds_without_warnings_and_matches_docs_api(tmp_path):
    assert build(tmp_path / "api") == []
    built = files(tmp_path / "api")
    assert "asyncevo.html" in built and "asyncevo/results.html" in built
    assert built == files(DEFAULT_OUT), "docs/api is stale: run  python -m asyncevo.api_reference"
