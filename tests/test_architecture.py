"""The house rules, checked on the source: no import circle, no private names across modules, SimPy
only in the engine, small modules and functions."""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1] / "asyncevo"


def _modules() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _imports(path: Path) -> list[tuple[str, str | None]]:
    """(module, imported name or None) of every import in the file, function-level ones included,
    ``if TYPE_CHECKING:`` blocks excluded."""
    found: list[tuple[str, str | None]] = []

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                continue
            if isinstance(child, ast.Import):
                found.extend((a.name, None) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and child.module and child.level == 0:
                found.extend((child.module, a.name) for a in child.names)
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8")))
    return found


def import_graph() -> nx.DiGraph:
    """Module -> module it imports (a submodule import also runs its packages' ``__init__``)."""
    graph = nx.DiGraph()
    for module, path in MODULES.items():
        graph.add_node(module)
        for target, name in _imports(path):
            if not target.startswith("asyncevo"):
                continue
            resolved = _resolve(f"{target}.{name}") if name else None
            resolved = resolved if resolved and resolved != _resolve(target) else _resolve(target)
            while resolved and resolved != "asyncevo":
                if resolved != module and not module.startswith(resolved + "."):
                    graph.add_edge(module, resolved)
                resolved = resolved.rpartition(".")[0]
    return graph


def test_the_checker_sees_a_circle():
    graph = import_graph()
    assert graph.has_edge("asyncevo.engine.driver", "asyncevo.config")  # it reads real edges
    graph.add_edge("asyncevo.config", "asyncevo.engine.driver")
    assert any(len(c) > 1 for c in nx.simple_cycles(graph))


def test_no_import_circle():
    cycles = [c for c in nx.simple_cycles(import_graph()) if len(c) > 1]
    assert cycles == []


def test_no_module_imports_another_modules_private_name():
    private = [
        (module, target, name)
        for module, path in MODULES.items()
        for target, name in _imports(path)
        if target.startswith("asyncevo") and name and name.startswith("_") and not name.startswith("__")
    ]
    assert private == []


def test_the_engine_is_the_only_simpy_importer():
    users = sorted(m for m, path in MODULES.items() if any(t == "simpy" or t.startswith("simpy.") for t, _ in _imports(path)))
    assert users and all(m.startswith("asyncevo.engine.") for m in users), users


# Functions allowed past 80 lines, each with the measured reason (see its docstring).
LONG_FUNCTIONS = {
    "asyncevo.evaluators.kinematic_jit._run_member": "the compiled control loop: split into per-step functions it ran 20-25 % slower",
}


@pytest.mark.parametrize("module", sorted(MODULES))
def test_modules_and_functions_stay_small(module):
    source = MODULES[module].read_text(encoding="utf-8")
    assert len(source.splitlines()) <= 400, f"{module} has more than 400 lines"
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            assert length <= 80 or f"{module}.{node.name}" in LONG_FUNCTIONS, f"{module}.{node.name} has {length} lines"


def test_every_allowed_long_function_still_needs_its_exception():
    for qualified in LONG_FUNCTIONS:
        module, _, name = qualified.rpartition(".")
        tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
        lengths = [n.end_lineno - n.lineno + 1 for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name == name]
        assert lengths and max(lengths) > 80, f"{qualified} is gone or short now: drop it from LONG_FUNCTIONS"
