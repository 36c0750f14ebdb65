"""The house rules, checked on the source: no import circle, no arrow up the layers, no private names
imported across modules nor private attributes of other objects or modules written, no name registered
twice, SimPy only in the engine, small modules and functions.

The layer order enforced (``LAYERS``, lowest first; a module imports its own layer and those below,
never one above; docs/architecture.md "Layers" says the same):
0 ground floor (errors, interrupts, settings, registry, plugins, seeding, protocols, trace) <
1 the robot and its task (body, control, task) < 2 learning and evolution < 3 plug-ins that compute
(evaluators, costs) < 4 config and records (config, profiles, limits, record) < 5 running (engine,
executors) < 6 the application (runner, sweep, replay, verify, report, benchmarks, ...) < 7 the
interfaces (the asyncevo namespace, api, commands, cli, __main__)."""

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
    "asyncevo.evaluators.kinematic_jit_lanes._lanes": "the lane control loop, one function for _run_member's measured reason",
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


# -- layers ----------------------------------------------------------------------------------------
# The layer order, lowest first: a module may import its own layer and the layers below, never one
# above (top-level package or module of asyncevo -> layer). docs/architecture.md "Layers" says the same.
LAYERS: dict[str, int] = {
    # 0 ground floor: the contract (request/result types, protocols), settings, registries, seeds, errors
    "errors": 0, "arguments": 0, "interrupts": 0, "settings": 0, "registry": 0, "seeding": 0, "protocols": 0, "schedule_trace": 0,
    "plugins": 0, "lazy": 0,
    # 1 the robot and its task: body-plans, controllers, arenas and scoring
    "body": 1, "control": 1, "task": 1,
    # 2 learning and evolution
    "learning": 2, "evolution": 2,
    # 3 plug-ins that compute: evaluators and cost models
    "evaluators": 3, "costs": 3,
    # 4 the config and the records
    "config": 4, "config_tables": 4, "overrides": 4, "profiles": 4, "limits": 4, "record": 4,
    # 5 running: the virtual cluster (engine) and real compute (executors)
    "engine": 5, "executors": 5,
    # 6 the application: runs, sweeps, replay/verify, reports, benchmarks
    "runner": 6, "sweep": 6, "retime": 6, "verify": 6, "report": 6, "progress": 6, "benchmarks": 6,
    "config_reference": 6, "design": 6, "sweep_jobs": 6, "results": 6, "estimate": 6, "executor_choice": 6,
    "sweep_overrides": 6, "sweep_plan": 6, "sweep_progress": 6, "sweep_checks": 6, "sweep_record": 6, "api_reference": 6,
    # 7 the interfaces: the package's own namespace, the command line
    "asyncevo": 7, "api": 7, "commands": 7, "cli": 7, "__main__": 7,
}
# Arrows allowed to run up the layers, each with its reason (none today: keep it that way).
BACK_ARROWS: dict[tuple[str, str], str] = {}


def _top(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def test_every_module_has_a_layer():
    unplaced = sorted({_top(m) for m in MODULES} - set(LAYERS))
    assert unplaced == [], f"give {unplaced} a layer in LAYERS (tests/test_architecture.py) and docs/architecture.md"


def test_no_arrow_runs_up_the_layers():
    up = sorted(
        (a, b) for a, b in import_graph().edges
        if LAYERS.get(_top(a), 99) < LAYERS.get(_top(b), 99) and (_top(a), _top(b)) not in BACK_ARROWS
    )
    assert up == [], f"imports that run up the layers (importer, imported): {up}"


def test_the_layer_checker_sees_a_back_arrow():
    graph = import_graph()
    graph.add_edge("asyncevo.task.scoring", "asyncevo.evaluators")  # what it was before protocols held the types
    assert any(LAYERS[_top(a)] < LAYERS[_top(b)] for a, b in graph.edges)


# -- private attributes ----------------------------------------------------------------------------
MUTATORS = {"append", "extend", "update", "setdefault", "pop", "popitem", "clear", "add", "remove", "discard", "insert"}


def private_writes(source: str) -> list[str]:
    """Writes to a private attribute (``_name``) of an object that is not ``self``/``cls``: assignment,
    augmented assignment or ``del`` (also of an item of it), a mutating method call on it,
    ``setattr(obj, "_name", ...)`` / ``object.__setattr__(obj, "_name", ...)`` and
    ``obj.__dict__["_name"] = ...``. The module's own classes may write the private attributes they
    define (``self._name = ...`` somewhere in the module), but never those of an imported module or of
    a name imported from one (``plan._cache[...]`` with ``plan`` imported is always foreign)."""
    tree = ast.parse(source)
    own = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute) and isinstance(n.ctx, ast.Store)
           and isinstance(n.value, ast.Name) and n.value.id in ("self", "cls")}
    imported = {(a.asname or a.name).split(".")[0] for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom)) for a in n.names}

    def private(name: object) -> bool:
        return isinstance(name, str) and name.startswith("_") and not name.startswith("__")

    def foreign_owner(value: ast.AST, attr: str) -> bool:
        if isinstance(value, ast.Name) and value.id in ("self", "cls"):
            return False
        return (isinstance(value, ast.Name) and value.id in imported) or attr not in own

    def foreign(node: ast.AST) -> bool:
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Attribute) and node.value.attr == "__dict__" \
                and isinstance(node.slice, ast.Constant) and private(node.slice.value):
            return foreign_owner(node.value.value, str(node.slice.value))
        return isinstance(node, ast.Attribute) and private(node.attr) and foreign_owner(node.value, node.attr)

    found = []
    for node in ast.walk(tree):
        targets: list[ast.AST] = []
        if isinstance(node, (ast.Assign, ast.Delete)):
            targets = list(node.targets)
        elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
            targets = [node.target]
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in MUTATORS:
            targets = [ast.Subscript(value=node.func.value, slice=ast.Constant(0))]
        elif isinstance(node, ast.Call) and ast.unparse(node.func) in ("setattr", "object.__setattr__") and len(node.args) >= 2 \
                and isinstance(node.args[1], ast.Constant) and private(node.args[1].value):
            targets = [ast.Attribute(value=node.args[0], attr=node.args[1].value)]
        for target in targets:
            if any(foreign(t) for t in _written(target)):
                found.append(f"line {node.lineno}: {ast.unparse(target)}")
    return found


def _written(target: ast.AST) -> list[ast.AST]:
    """The attributes a target writes: itself, the container of an item, each element of a tuple."""
    if isinstance(target, (ast.Tuple, ast.List)):
        return [w for elt in target.elts for w in _written(elt)]
    if isinstance(target, ast.Subscript):
        return [target, *_written(target.value)]
    return [target]


def test_the_private_write_checker_sees_the_old_body_memo():
    old = 'def body_features(plan):\n    plan._cache["cost_features"] = 1\n    plan._seen.add(2)\n    plan._n += 1\n'
    assert len(private_writes(old)) == 3
    assert private_writes("class A:\n    def f(self, other):\n        self._x = 1\n        other._x = 2\n") == []


def test_the_private_write_checker_sees_every_way_of_writing():
    writes = [
        "setattr(robot, '_state', 1)", "object.__setattr__(plan, '_memo', {})", "plan.__dict__['_memo'] = 1",
        "del plan._memo", "plan._memo['k'] += 1", "plan._memo.setdefault('k', 1)", "a, plan._n = 1, 2",
    ]
    for line in writes:
        assert len(private_writes(f"def f(plan, robot):\n    {line}\n")) == 1, line
    # a module's own private attribute, written on an imported module, is still another module's
    assert private_writes("import asyncevo.body.plan as plan\n\n\nclass A:\n    def __init__(self):\n        self._cache = {}\n\n\n"
                          "def f():\n    plan._cache['x'] = 1\n") == ["line 10: plan._cache['x']"]
    assert private_writes("class A:\n    def __init__(self):\n        setattr(self, '_x', 1)\n        object.__setattr__(self, '_y', 2)\n") == []
    assert private_writes("def f(obj):\n    setattr(obj, 'public', 1)\n    obj.__dict__['name'] = 2\n") == []


def test_no_module_writes_another_objects_private_attribute():
    writes = {m: w for m, path in MODULES.items() if (w := private_writes(path.read_text(encoding="utf-8")))}
    assert writes == {}


# -- registrations ---------------------------------------------------------------------------------
def registrations(source: str) -> list[tuple[str, str]]:
    """(registry variable, name) of every registration in a module: ``@REG.register("name")``,
    ``REG.add("name", ...)`` and the keys of ``REG = Registry("kind", {...})``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in ("register", "add") \
                and isinstance(node.func.value, ast.Name) and node.func.value.id.isupper() and node.args \
                and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
            found.append((node.func.value.id, node.args[0].value))
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Call) and ast.unparse(node.value.func).endswith("Registry") \
                and len(node.value.args) > 1 and isinstance(node.value.args[1], ast.Dict):
            found.extend((ast.unparse(node.targets[0]), ast.literal_eval(k)) for k in node.value.args[1].keys if k is not None)
    return found


def test_no_name_is_registered_twice():
    seen: dict[tuple[str, str], str] = {}
    twice = []
    for module, path in MODULES.items():
        for key in registrations(path.read_text(encoding="utf-8")):
            if key in seen:
                twice.append(f"{key[0]}[{key[1]!r}]: {seen[key]} and {module}")
            seen[key] = module
    assert ("DISPATCH_ORDERS", "fifo") in seen and ("EVALUATORS", "kinematic") in seen  # it reads real registrations
    assert twice == []
