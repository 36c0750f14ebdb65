"""Write the API reference (HTML, from the docstrings, with pdoc): ``python -m asyncevo.api_reference [DIR]``.

The documented modules are :data:`MODULES`, the researcher's interface; the default output is
``docs/api``. A test builds it and compares it with the committed copy, so it cannot go stale.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

MODULES = [
    "asyncevo",
    "asyncevo.api",
    "asyncevo.results",
    "asyncevo.config",
    "asyncevo.sweep_overrides",
    "asyncevo.estimate",
    "asyncevo.executor_choice",
    "asyncevo.record.rundir",
    "asyncevo.report.metrics",
]
DEFAULT_OUT = Path(__file__).resolve().parent.parent / "docs" / "api"


def build(out: Path) -> list[str]:
    """Write the reference into ``out``; returns pdoc's warnings (none expected)."""
    import pdoc
    import pdoc.render

    pdoc.render.configure(search=False, show_source=False, docformat="restructuredtext")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc(*MODULES, output_directory=Path(out))
    return [str(w.message) for w in caught]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else DEFAULT_OUT
    problems = build(out)
    for problem in problems:
        print(f"pdoc: {problem}", file=sys.stderr)
    print(f"API reference written to {out}")
    return 1 if problems else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
